#!/usr/bin/env bash
# Runs every C test program and the pytest suite; prints one closing line
# "N passed, N failed" counting test programs/cases.
set -u
build=${1:-build}
cd "$(dirname "$0")/.."
pass=0; fail=0; failed=()
for t in "$build"/tests/test_*; do
  [ -x "$t" ] || continue
  name=$(basename "$t")
  if out=$(EDL_BUILD="$build" timeout 600 "$t" 2>&1); then
    pass=$((pass+1)); echo "PASS $name  ($(echo "$out" | tail -n1))"
  else
    fail=$((fail+1)); failed+=("$name"); echo "FAIL $name"; echo "$out" | tail -n 30 | sed 's/^/    /'
  fi
done
if ls tests/python/test_*.py >/dev/null 2>&1; then
  EDL_BUILD="$build" .venv/bin/python -m pytest -q -p no:cacheprovider tests/python > "$build/pytest.log" 2>&1
  rc=$?
  tail -n 40 "$build/pytest.log"
  summary=$(grep -E '^[=]* ?[0-9]+ (passed|failed)' "$build/pytest.log" | tail -n1)
  p=$(echo "$summary" | grep -oE '[0-9]+ passed' | grep -oE '[0-9]+'); p=${p:-0}
  f=$(echo "$summary" | grep -oE '[0-9]+ (failed|errors?)' | awk '{s+=$1} END {print s+0}')
  pass=$((pass+p)); fail=$((fail+f))
  if [ $rc -ne 0 ] && [ $rc -ne 5 ] && [ "$f" = 0 ]; then fail=$((fail+1)); failed+=("pytest(rc=$rc)"); fi
fi
echo
[ ${#failed[@]} -gt 0 ] && echo "failed: ${failed[*]}"
echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
