#!/usr/bin/env bash
# Runs the nine section-4 gait scenarios into results/gait-*/ and prints the README's
# results table (wall time, steps, travel per cycle). Usage: scripts/run_gaits.sh [JOBS]
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --profile ci -q
jobs=${1:-2}
names="horizontal-force horizontal-force-backward vertical-force pipe-height-uniform pipe-height-graded inchworm inchworm-heavy phase-difference carangiform"
printf '%s\n' $names | xargs -P "$jobs" -I{} sh -c \
  './target/ci/foxtail simulate configs/scenarios/gait-{}.json --out results/gait-{} > results/gait-{}.log 2>&1 || echo "gait-{} failed" >&2'
echo "| scenario | wall time (s) | steps | travel per cycle (mm) | mean speed (mm/s) |"
echo "|---|---|---|---|---|"
for n in $names; do
  python3 - "$n" <<'PY'
import json, sys
n = sys.argv[1]
s = json.load(open(f"results/gait-{n}/summary.json"))
r = s["report"]
cyc = ", ".join(f"{x * 1e3:.3f}" for x in s["travel_per_cycle_m"])
print(f"| gait-{n} | {r['wall_time_s']:.1f} | {r['steps']} | {cyc} | {s['mean_speed_m_s'] * 1e3:.3f} |")
PY
  rm -f "results/gait-$n.log"
done
