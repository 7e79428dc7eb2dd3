#!/usr/bin/env bash
# Benchmark (not a test): how long edl-diagnose takes on 20 minutes of we2011 data at
# 2 Hz (data/cycles/we2011_steps.csv, made by edl-synth with an undeclared boost leak in
# the intake manifold, sensor noise and an anti-alias filter), calibrating on the first
# 10 minutes and validating on the last 10.  Target: under one minute on one core.
#   bench/diagnose_we2011.sh [BUILD_DIR] [RATE_HZ]   (default: build, 2; run `make build` first)
# Prints the figures and a closing summary line; exit 0 also when the target is missed
# (a benchmark reports, it does not judge), 1 when a tool fails.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-${EDL_BUILD:-build}}
rate=${2:-2}
for t in edl-synth edl-diagnose; do
  [ -x "$build/bin/$t" ] || { echo "diagnose_we2011: $build/bin/$t not found: run make build" >&2; exit 1; }
done
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
printf 'effects:\n  - {category: leak, location: im, parameters: {A: 2.5e-5}}\n' > "$tmp/spec.yaml"
"$build/bin/edl-synth" data/engines/we2011/we2011.yaml --cycle data/cycles/we2011_steps.csv \
  --effects "$tmp/spec.yaml" --signals p_im,p_em,W_c,W_egr,n_t,M_e,lambda_O,T_em --rate "$rate" \
  --out "$tmp/measured.csv" --seed 1
pin=()
command -v taskset >/dev/null && pin=(taskset -c 0)
TIMEFORMAT='%R %U %S'
{ time "${pin[@]}" "$build/bin/edl-diagnose" data/engines/we2011/we2011.yaml --data "$tmp/measured.csv" \
    --calibrate 0:600 --validate 600:1200 --report-json "$tmp/r.json" --report-md "$tmp/r.md" \
    --out-model "$tmp/new.yaml" --jobs 1 --quiet 2> "$tmp/stderr" \
  || { cat "$tmp/stderr" >&2; echo "diagnose_we2011: edl-diagnose failed" >&2; exit 1; }; } 2> "$tmp/time"
.venv/bin/python - "$tmp/r.json" "$rate" $(cat "$tmp/time") <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
rate, total, cpu = float(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4]) + float(sys.argv[5])
a = r["accepted"]
print(f"data:            20 min of we2011 at {rate:g} Hz, {len(r['signals'])} signals")
print(f"accepted:        {a['category']} at {a['location']} {a['parameters']}" if a else "accepted:        none")
print(f"hypotheses:      {len(r['hypotheses'])} calibrated, {len(r['pruned'])} pruned")
print(f"simulations:     {r['simulations']} ({r['simulation_time_s']:.1f} s in libedl)")
print(f"wall time:       {total:.1f} s (cpu {cpu:.1f} s; diagnosis itself {r['wall_time_s']:.1f} s)")
print(f"diagnose_we2011: {total:.1f} s on one core (target < 60 s): {'met' if total < 60 else 'MISSED'}")
PY
