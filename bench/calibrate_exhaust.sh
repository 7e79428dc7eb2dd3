#!/usr/bin/env bash
# Benchmark (not a test): how long edl-calibrate takes for the three thermal
# parameters of the exhaust-path example (data/examples/exhaust_path) over
# 10 minutes of data (the calibration window 0-600 s, 10 Hz: 6001 samples),
# from the shipped start values 50 % off.  Target: under 30 s on one core.
#   bench/calibrate_exhaust.sh [BUILD_DIR]      (default: build; run `make build` first)
# Prints one line per figure and a closing summary line; exit 0 also when the
# target is missed (a benchmark reports, it does not judge), 1 when the run fails.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-${EDL_BUILD:-build}}
bin="$build/bin/edl-calibrate"
[ -x "$bin" ] || { echo "calibrate_exhaust: $bin not found: run make build" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# one core: the tool is single-threaded; pin it where taskset exists
pin=()
command -v taskset >/dev/null && pin=(taskset -c 0)
TIMEFORMAT='%R %U %S'
{ time "${pin[@]}" "$bin" data/examples/exhaust_path/calibrate.yaml --quiet \
    --out-model "$tmp/calibrated.yaml" --report-json "$tmp/report.json" 2> "$tmp/stderr" \
  || { cat "$tmp/stderr" >&2; echo "calibrate_exhaust: edl-calibrate failed" >&2; exit 1; }; } 2> "$tmp/time"
python3 - "$tmp/report.json" $(cat "$tmp/time") <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
total, cpu = float(sys.argv[2]), float(sys.argv[3]) + float(sys.argv[4])
truth = {"pipe.C_w": 4000.0, "pipe.hA_gw": 40.0, "loss.G": 12.0}
w = r["windows"]["calibration"]
opt = r["wall_time_s"]
n = r["evaluations"]
print(f"calibrate_exhaust: window {w[0]:g}-{w[1]:g} s, {r['algorithm']}, {r['status']}")
print(f"calibrate_exhaust: optimisation {opt:.2f} s for {n} evaluations ({1000 * opt / max(n, 1):.1f} ms each)")
print(f"calibrate_exhaust: whole run incl. start-up and before/after report simulations {total:.2f} s wall, "
      f"{cpu:.2f} s CPU" + (" (wall well above CPU: the core was shared)" if total > 1.3 * cpu else ""))
for p in r["parameters"]:
    t = truth.get(p["name"])
    err = f", {100 * (p['final'] / t - 1):+.2f} % from the true {t:g}" if t else ""
    print(f"calibrate_exhaust:   {p['name']:<12} {p['start']:g} -> {p['final']:.5g}{err}")
print(f"calibrate_exhaust: {opt:.2f} s (target < 30 s: {'met' if opt < 30 else 'MISSED'})")
PY
