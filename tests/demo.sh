#!/usr/bin/env bash
# make demo: run the default engine over a cycle and say where the results are.
set -euo pipefail
build=${1:-build}
cd "$(dirname "$0")/.."
out=out/demo
mkdir -p "$out"
if [ -f data/engines/truck13l/truck13l_eecu.yaml ] && [ -f data/cycles/whtc_truck13l.csv ]; then
  # truck13l with its EECU over the WHTC, from its steady state at the first row (idle)
  model=data/engines/truck13l/truck13l_eecu.yaml; cycle=data/cycles/whtc_truck13l.csv
elif [ -f data/engines/we2011/we2011.yaml ] && [ -f data/cycles/we2011_steps.csv ]; then
  model=data/engines/we2011/we2011.yaml; cycle=data/cycles/we2011_steps.csv
else
  model=data/examples/blowdown.yaml; cycle=data/examples/blowdown_cycle.csv
fi
"$build/bin/edl-run" "$model" --cycle "$cycle" --out "$out/results.csv" --stats-json "$out/stats.json"
if [ -x "$build/bin/edl-plot" ]; then
  "$build/bin/edl-plot" "$out/results.csv" -o "$out/results.png" && echo "demo: figure in $out/results.png"
fi
echo "demo: $model over $cycle -> results in $out/results.csv, run statistics in $out/stats.json"
