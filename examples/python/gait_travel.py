"""Run a gait and plot the body's travel against time, with the gait cycles
marked and the travel of each cycle printed.

    pip install ./crates/foxtail-py matplotlib
    python examples/python/gait_travel.py [SCENARIO] [--cycles 3] [--out gait_travel.png]

Run it from the repository root. The default, the paper's pipe-height gait with
graded bristles (section 4.1.3), takes about ten seconds for three cycles.
"""

import argparse
import json

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import foxtail


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario", nargs="?", default="configs/scenarios/gait-pipe-height-graded.json")
    ap.add_argument("--cycles", type=int, default=3, help="gait cycles to simulate")
    ap.add_argument("--out", default="gait_travel.png", help="image to write")
    args = ap.parse_args()

    with open(args.scenario) as f:
        period = json.load(f)["simulation"]["gait_period_s"]
    r = foxtail.simulate(args.scenario, **{"simulation.duration_s": args.cycles * period})
    ts = r.timeseries
    body = r.summary["reference_body"]
    x = ts[f"{body}_x_mm"] - ts[f"{body}_x_mm"][0]

    fig, ax = plt.subplots(figsize=(7.0, 3.8))
    ax.plot(ts["t_s"], x, "k-", label=f"{body} x")
    for k in range(1, args.cycles):
        ax.axvline(k * period, color="0.7", lw=0.8)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("body travel (mm)")
    per_cycle = np.array(r.summary["travel_per_cycle_m"]) * 1e3
    ax.set_title("Body travel, per cycle: " + ", ".join(f"{t:.3f}" for t in per_cycle) + " mm")
    ax.legend(loc="upper left")
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    rep = r.summary["report"]
    print(f"wrote {args.out}: {rep['steps']} steps in {rep['wall_time_s']:.1f} s; "
          f"travel per cycle (mm): {per_cycle.round(4).tolist()}")


if __name__ == "__main__":
    main()
