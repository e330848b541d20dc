#!/usr/bin/env bash
# Runs the section 3.2.2 press-release studies into results/: the figure 19 study
# (1 to 5 bristles from 13 to 17 mm, results/press-release-count/) and the figure 18
# study (one bristle of 13, 15 or 17 mm pressed by 0.02 to 0.1 N, results/press-depth-L*/),
# one 3.2 s cycle each (0.2 s settling + one 3 s press-release).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --profile ci -q
fox=./target/ci/foxtail
$fox simulate-sweep configs/scenarios/press-release-n{1,2,3,4,5}.json \
  --set simulation.duration_s=3.2 --out results/press-release-count
# the body starts with the tip 0.05 mm above the ground: y = 4.25 + L cos(15 deg) + 0.05 mm
for L in 13 15 17; do
  y=$(python3 -c "import math; print(round(4.25 + $L * math.cos(math.radians(15)) + 0.05, 3))")
  $fox simulate-sweep configs/scenarios/press-release-single.json \
    --param root.y.force_n.pulse.peak --values=-0.02,-0.04,-0.06,-0.08,-0.1 \
    --set bristles.0.length_mm=$L --set root.initial_y_mm=$y --set simulation.duration_s=3.2 \
    --out results/press-depth-L$L
done
for d in results/press-release-count results/press-depth-L13 results/press-depth-L15 results/press-depth-L17; do
  echo "$d"; cat "$d/sweep.csv"
done
