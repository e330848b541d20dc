#!/usr/bin/env python3
"""Summarise a per-attempt step trace of the Radau integrator (README, "Where the
attempts go").

    FOXTAIL_STEP_TRACE=trace.csv foxtail simulate SCENARIO --out DIR
    python3 scripts/step_trace.py trace.csv [--after 1e-4]

The trace (crates/foxtail-dynamics/src/radau/trace.rs) has one line per step attempt
and per located event. Printed: the attempts by outcome; how they fall between events
(the segments a restart begins); how many come within --after seconds of an event;
how many there would be if every segment were crossed at the largest step accepted
in it (a bound on what any restart rule could save); which states set the error
(positions or velocities, and the most frequent indices); and the accepted step
sizes.
"""
import argparse
import collections
import csv
import statistics
import sys


def quantiles(v, qs=(0.1, 0.25, 0.5, 0.75, 0.9)):
    s = sorted(v)
    return [s[min(len(s) - 1, int(q * len(s)))] for q in qs] if s else []


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("trace")
    ap.add_argument("--after", type=float, default=1e-4,
                    help="count the attempts within this many seconds after an event")
    a = ap.parse_args()
    try:
        with open(a.trace) as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        sys.exit(f"{a.trace}: {e.strerror}")
    if not rows:
        sys.exit(f"{a.trace}: empty trace")
    segments = [[]]
    starts = [float(rows[0]["t_s"])]
    for r in rows:
        if r["kind"] == "event":
            segments.append([])
            starts.append(float(r["t_s"]))
        else:
            segments[-1].append(r)
    ends = starts[1:] + [max(float(r["t_s"]) + float(r["h_s"] or 0) for r in rows if r["kind"] == "attempt")]
    att = [r for s in segments for r in s]
    out = collections.Counter(r["outcome"] for r in att)
    first_rej = sum(1 for r in att if r["outcome"] == "rejected" and r["first"] == "1")
    print(f"attempts {len(att)}: accepted {out['accepted']}, rejected {out['rejected']} "
          f"({first_rej} of them first steps after a start or an event), Newton failures {out['newton']}")
    lens = [len(s) for s in segments]
    print(f"events {len(segments) - 1}; attempts per segment between events: mean {statistics.mean(lens):.1f}, "
          f"median {statistics.median(lens):.0f}")
    gaps = [e - s for s, e in zip(starts, ends)]
    print("segment durations, s (10/25/50/75/90 %):", " ".join(f"{g:.3g}" for g in quantiles(gaps)))
    near = sum(1 for s, seg in zip(starts, segments) for r in seg if float(r["t_s"]) - s < a.after)
    print(f"attempts within {a.after:g} s after an event (or the start): {near} ({100 * near / len(att):.0f} %)")
    bound = 0.0
    for s, e, seg in zip(starts, ends, segments):
        hs = [float(r["h_s"]) for r in seg if r["outcome"] == "accepted"]
        if hs:
            bound += max(1.0, (e - s) / max(hs))
    print(f"attempts if every segment were crossed at its largest accepted step: {bound:.0f} "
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


if __name__ == "__main__":
    main()
