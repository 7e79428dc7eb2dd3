"""bench/bench_ab: two builds timed against each other in one process.

A build against itself is one library opened twice: both simulations must
take the same steps (they share nothing but the code), every round's ratio
must be a positive finite number, and bad arguments and builds must fail
with a message and their exit status."""
import json
import math
import subprocess

from conftest import BUILD, ROOT

EXE = BUILD / "bench" / "bench_ab"
MODEL = "data/engines/we2011/we2011.yaml"
CYCLE = "data/cycles/we2011_steps.csv"


def run(*args):
    return subprocess.run([str(EXE), *map(str, args)], capture_output=True, text=True, cwd=ROOT, timeout=300)


def test_a_build_against_itself_takes_the_same_steps():
    p = run(BUILD, BUILD, MODEL, "--cycle", CYCLE, "--t-end", 120, "--chunk", 7, "--rounds", 3,
            "--rtol", 2e-4, "--atol", 2e-4, "--error-norm", "max", "--max-order", 2)
    assert p.returncode == 0, p.stderr
    r = json.loads(p.stdout)
    assert r["steps_a"] == r["steps_b"] > 100
    assert len(r["ratios"]) == 3
    assert all(math.isfinite(x) and x > 0 for x in r["ratios"])
    assert sorted(r["ratios"])[1] == r["median_b_over_a"]
    assert r["t1"] == 120 and r["cpu_a_s"] > 0 and r["cpu_b_s"] > 0


def test_usage_and_a_missing_build_fail_with_a_message():
    p = run(BUILD, MODEL, "--cycle", CYCLE)
    assert p.returncode == 2 and "usage" in p.stderr
    p = run(BUILD, ROOT / "no-such-build", MODEL, "--cycle", CYCLE)
    assert p.returncode == 1 and "no-such-build" in p.stderr
    p = run(BUILD, BUILD, MODEL, "--cycle", CYCLE, "--rounds")
    assert p.returncode == 2 and "--rounds" in p.stderr
