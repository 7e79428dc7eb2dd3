"""Interrupted runs (issue 9): SIGTERM or SIGINT during edl-run stops it
cleanly with exit status 130 and leaves a valid results CSV up to the last
output time: a header, complete numeric rows, never a truncated line."""
import csv
import math
import signal
import subprocess
import time

import pytest

from conftest import BIN, BUILD, ROOT

ENV_PLUGINS = str(BUILD / "test-plugins")


def start_run(tmp_path, component, dt_out=0.1, extra=()):
    model = tmp_path / "m.yaml"
    model.write_text(f"components:\n  f: {component}\noutputs:\n  y: f.y\n")
    cyc = tmp_path / "c.csv"
    cyc.write_text("time\n0\n100000\n")
    out = tmp_path / "o.csv"
    import os
    env = dict(os.environ, EDL_PLUGIN_PATH=ENV_PLUGINS)
    p = subprocess.Popen([str(BIN / "edl-run"), str(model), "--cycle", str(cyc), "--out", str(out),
                          "--dt-out", str(dt_out), "--init-given", *extra],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, cwd=ROOT)
    return p, out


def wait_for_rows(out, n, timeout=10.0):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if out.exists() and out.read_bytes().count(b"\n") > n:
            return
        time.sleep(0.02)
    raise AssertionError(f"{out} has not got {n} rows after {timeout} s")


def check_csv(out):
    raw = out.read_bytes()
    assert raw.endswith(b"\n") and b"\0" not in raw, "truncated or holed file"
    with open(out, newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["time", "y"]
    data = [[float(v) for v in r] for r in rows[1:]]
    assert data, "no rows"
    assert all(len(r) == 2 and all(math.isfinite(v) for v in r) for r in data)
    t = [r[0] for r in data]
    assert t[0] == 0 and all(b > a for a, b in zip(t, t[1:]))
    return data


SLOW = "{plugin: test.fault_slow, tau: 1000, sleep: 0.001}"


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
@pytest.mark.parametrize("delay", [0.3, 1.0])
def test_signal_leaves_valid_csv(tmp_path, sig, delay):
    p, out = start_run(tmp_path, SLOW, dt_out=0.1, extra=("--max-step", "0.01"))
    try:
        wait_for_rows(out, 1)
        time.sleep(delay)
        p.send_signal(sig)
        _, err = p.communicate(timeout=10)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    assert p.returncode == 130, err
    assert "interrupted at t = " in err and str(out) in err
    data = check_csv(out)
    assert len(data) >= 3
    for t, y in data:
        assert y == pytest.approx(math.exp(-t / 1000), rel=1e-5)
    t_int = float(err.split("interrupted at t = ")[1].split()[0])
    assert data[-1][0] <= t_int + 1e-9 and t_int - data[-1][0] < 0.1 + 1e-9  # up to the last output time


def test_signal_in_fixed_step_mode(tmp_path):
    p, out = start_run(tmp_path, SLOW, dt_out=0.05, extra=("--fixed-step", "0.005"))
    try:
        wait_for_rows(out, 2)
        time.sleep(0.5)
        p.send_signal(signal.SIGTERM)
        _, err = p.communicate(timeout=10)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    assert p.returncode == 130, err
    assert len(check_csv(out)) >= 3


def test_signal_stops_a_struggling_solver(tmp_path):
    """A solver taking ever smaller steps inside one output interval still
    honours the stop flag (polled after every step, not only per row)."""
    p, out = start_run(tmp_path, "{plugin: test.fault_stiff_fail, tau: 0.5, t_fault: 0.25, mode: 0}",
                       dt_out=0.1)
    try:
        wait_for_rows(out, 2)
        time.sleep(1.0)
        p.send_signal(signal.SIGTERM)
        _, err = p.communicate(timeout=10)
    except subprocess.TimeoutExpired:
        pytest.fail("edl-run ignored SIGTERM for 10 s")
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    assert p.returncode in (130, 4), err  # 4 once the solver gives up by itself (bug 4 fixed)
    check_csv(out)
