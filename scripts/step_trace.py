#!/usr/bin/env python3
"""Summarise a per-attempt step trace of the Radau integrator (README, "Where the
attempts go, and how far the targets are").

    FOXTAIL_STEP_TRACE=trace.csv foxtail simulate SCENARIO --out DIR
    python3 scripts/step_trace.py trace.csv [--after 1e-4] [--run RUN] [--summary DIR/summary.json]
    FOXTAIL_STEP_TRACE=trace.csv FOXTAIL_STEP_TRACE_GROUPS=groups.csv foxtail simulate ...
    python3 scripts/step_trace.py trace.csv --groups groups.csv

The trace (crates/foxtail-dynamics/src/radau/trace.rs) has one line per step attempt
and per located event, tagged with the integration it belongs to (`run`). Each
integration is summarised on its own (--run picks one): the attempts by outcome; how
they fall between events (the stretches a restart begins); how many come within
--after seconds of an event; how many there would be if every stretch were crossed at
the largest step accepted in it (a bound on what any restart rule could save); which
states set the error (positions or velocities, and the most frequent indices); and
the accepted step sizes. With --summary (the simulate run's summary.json, whose
contact_events list every bristle tip's switches), each event is matched by its time to
the tip switch it is (stick, slip forward or backward, at the friction limit,
touch-down, lift-off; `other`: a joint, a body corner or two bristles), and the
attempts are counted by the kind of event that began their stretch.

With --groups (the per-group errors FOXTAIL_STEP_TRACE_GROUPS wrote: the RMS scaled
error of the body and of each bristle at every attempt), it says which group set the
error, and bounds what a multirate method could save (README, "Would a multirate
method reach it"): each group stepping on its own with the integrator's controller
(error ~ h^4, so over an accepted step of error err a group of error e needs
(e / err)^(1/4) steps of its own, at least 1/8: a step may grow 8x), at a cost proportional to its size,
with as many rejections in proportion as the run had, and nothing paid for coupling
the groups. The group's error is taken relative to the step's own error (a group with
the step's error takes the step's steps: the steps the error did not limit, at an
event or a growth limit, stay as they were, and one group covering every state gives
1x). "own norm" compares the group's RMS error with the run's (which keeps the run's
tolerance: every group within it, the whole within it); "share" its part of the run's
norm, sqrt(size / nd) e, which lets the whole reach sqrt(groups) times the run's error
(optimistic).
"""
import argparse
import bisect
import collections
import csv
import json
import statistics
import sys


def quantiles(v, qs=(0.1, 0.25, 0.5, 0.75, 0.9)):
    s = sorted(v)
    return [s[min(len(s) - 1, int(q * len(s)))] for q in qs] if s else []


def summarise(rows, after, tips=None):
    segments = [[]]
    starts = [float(rows[0]["t_s"])]
    for r in rows:
        if r["kind"] == "event":
            segments.append([])
            starts.append(float(r["t_s"]))
        else:
            segments[-1].append(r)
    att = [r for s in segments for r in s]
    if not att:
        print("no attempts")
        return
    last = max(float(r["t_s"]) + float(r["h_s"]) for r in att if r["outcome"] == "accepted") \
        if any(r["outcome"] == "accepted" for r in att) else starts[-1]
    ends = starts[1:] + [last]
    out = collections.Counter(r["outcome"] for r in att)
    first_rej = sum(1 for r in att if r["outcome"] == "rejected" and r["first"] == "1")
    print(f"attempts {len(att)}: accepted {out['accepted']}, rejected {out['rejected']} "
          f"({first_rej} of them first steps after a start or an event), Newton failures {out['newton']}")
    lens = [len(s) for s in segments]
    print(f"events {len(segments) - 1}; attempts per stretch between events: mean {statistics.mean(lens):.1f}, "
          f"median {statistics.median(lens):.0f}")
    gaps = [e - s for s, e in zip(starts, ends)]
    print("stretch durations, s (10/25/50/75/90 %):", " ".join(f"{g:.3g}" for g in quantiles(gaps)))
    near = sum(1 for s, seg in zip(starts, segments) for r in seg if float(r["t_s"]) - s < after)
    print(f"attempts within {after:g} s after an event (or the start): {near} ({100 * near / len(att):.0f} %)")
    bound = 0.0
    for s, e, seg in zip(starts, ends, segments):
        hs = [float(r["h_s"]) for r in seg if r["outcome"] == "accepted"]
        if hs:
            bound += max(1.0, (e - s) / max(hs))
    if bound > 0:
        print(f"attempts if every stretch were crossed at its largest accepted step: {bound:.0f} "
              f"({len(att) / bound:.2f}x fewer)")
    acc = [r for r in att if r["outcome"] == "accepted"]
    half = next((int(r["half"]) for r in acc if r["half"]), None)
    if half is not None:
        kinds = collections.Counter("velocity" if int(r["worst"]) >= half else "position" for r in acc)
        print(f"largest scaled error on accepted steps: {dict(kinds)} (states 0..{half - 1} positions)")
    top = collections.Counter(int(r["worst"]) for r in acc).most_common(3)
    print("most frequent largest-error states (index: steps):", ", ".join(f"{i}: {n}" for i, n in top))
    hs = [float(r["h_s"]) for r in acc]
    print("accepted steps, s (10/25/50/75/90 %):", " ".join(f"{h:.3g}" for h in quantiles(hs)))
    if tips is not None:
        times = [t for t, _ in tips]
        by = collections.defaultdict(lambda: [0, 0, 0])  # events, attempts after, first rejected
        for s, seg in list(zip(starts, segments))[1:]:
            i = bisect.bisect_left(times, s - 1e-12 * max(1.0, abs(s)))
            kind = next((tips[j][1] for j in range(max(0, i - 2), min(len(tips), i + 3))
                         if abs(times[j] - s) <= 1e-12 * max(1.0, abs(s))), "other")
            b = by[kind]
            b[0] += 1
            b[1] += len(seg)
            b[2] += bool(seg) and seg[0]["outcome"] != "accepted"
        print("by the event that began the stretch (kind: events, attempts until the next event, "
              "first attempt not accepted):")
        for kind, (n, m, r) in sorted(by.items(), key=lambda kv: -kv[1][1]):
            print(f"  {kind}: {n} events, {m} attempts ({100 * m / len(att):.0f} %, {m / n:.1f} per event), "
                  f"{r} first attempts not accepted")


def group_bound(path, run):
    """Print the --groups summary of `run` (None: the file's only run)."""
    try:
        with open(path) as f:
            lines = [l.rstrip("\n").split(",") for l in f if l.strip()]
    except OSError as e:
        sys.exit(f"{path}: {e.strerror}")
    heads = {l[1]: l[2:] for l in lines if l[0] == "groups"}
    if run is None:
        if len(heads) != 1:
            sys.exit(f"{path}: {len(heads)} runs; pick one with --run ({', '.join(heads)})")
        run = next(iter(heads))
    if run not in heads:
        sys.exit(f"{path}: no run {run} (runs: {', '.join(heads)})")
    names = [h.split("[")[0] for h in heads[run]]
    sizes = [int(h.split("[")[1].rstrip("]")) for h in heads[run]]
    rows = [l for l in lines if l[0] == "attempt" and l[1] == run]
    if not rows:
        sys.exit(f"{path}: run {run} has no attempts")
    nd = int(rows[0][6])
    # per accepted attempt: its error and the groups'
    acc = [(float(l[5]), [float(x) for x in l[7:]]) for l in rows if l[4] == "accepted"]
    if not acc:
        sys.exit(f"{path}: run {run} has no accepted attempts")
    per_acc = len(rows) / len(acc)
    dom = collections.Counter(max(range(len(names)), key=lambda g: sizes[g] * e[g] ** 2) for _, e in acc)
    print(f"groups of run {run}: {', '.join(f'{n} ({s})' for n, s in zip(names, sizes))} "
          f"of {nd} differential states")
    print("group with the largest part of the error, accepted steps:",
          ", ".join(f"{names[g]}: {k}" for g, k in dom.most_common()))
    ratios = sorted(sorted(e)[len(e) // 2] / max(e) for _, e in acc if max(e) > 0)
    if ratios:
        print("the median group's RMS error over the largest group's, accepted steps (25/50/75 %):",
              " ".join(f"{ratios[int(q * len(ratios))]:.3f}" for q in (0.25, 0.5, 0.75)))
    total = len(rows) * sum(sizes)
    for label, w in (("own norm", lambda g: 1.0), ("share", lambda g: (sizes[g] / nd) ** 0.5)):
        steps = [per_acc * sum(max((w(g) * e[g] / err) ** 0.25, 1 / 8) for err, e in acc if err > 0)
                 for g in range(len(names))]
        cost = sum(n * s for n, s in zip(steps, sizes))
        print(f"multirate bound, {label}: {cost / total:.3f} of the single-rate cost ({total / cost:.2f}x); "
              "attempts per group " + ", ".join(f"{n} {k:.0f}" for n, k in zip(names, steps)))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("trace")
    ap.add_argument("--after", type=float, default=1e-4,
                    help="count the attempts within this many seconds after an event")
    ap.add_argument("--run", help="summarise only this integration (the run column)")
    ap.add_argument("--summary", help="the run's summary.json: classify the events by its tip switches")
    ap.add_argument("--groups", help="the per-group errors (FOXTAIL_STEP_TRACE_GROUPS): the multirate bound")
    a = ap.parse_args()
    try:
        with open(a.trace) as f:
            # a header written twice (two processes starting one file) is skipped
            rows = [r for r in csv.DictReader(f) if r["kind"] != "kind"]
    except OSError as e:
        sys.exit(f"{a.trace}: {e.strerror}")
    runs = collections.OrderedDict()
    for r in rows:
        runs.setdefault(r["run"], []).append(r)
    if a.run is not None:
        if a.run not in runs:
            sys.exit(f"{a.trace}: no run {a.run} (runs: {', '.join(runs)})")
        runs = {a.run: runs[a.run]}
    if not runs:
        sys.exit(f"{a.trace}: empty trace")
    tips = None
    if a.summary:
        if len(runs) > 1:
            sys.exit(f"{a.trace}: --summary needs one run (--run; runs: {', '.join(runs)})")
        try:
            with open(a.summary) as f:
                events = json.load(f)["contact_events"]
        except (OSError, KeyError, ValueError) as e:
            sys.exit(f"{a.summary}: no contact_events ({e})")
        tips = sorted((t, k[:-2]) for per in events.values() for k, ts in per.items()
                      if k.endswith("_s") for t in ts)
    for i, (run, rs) in enumerate(runs.items()):
        if len(runs) > 1:
            print(("\n" if i else "") + f"run {run}:")
        summarise(rs, a.after, tips)
    if a.groups:
        group_bound(a.groups, a.run if a.run is not None else (next(iter(runs)) if len(runs) == 1 else None))


if __name__ == "__main__":
    main()
