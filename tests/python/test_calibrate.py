"""edl-calibrate: recovers the exhaust path's thermal parameters from a start
50 % off, the validation error falls, bad calibration files get one clear
message each (file:line) and a non-zero exit, SIGTERM leaves the best
parameters so far in a valid model file, and the figures are made."""
import json
import math
import re
import signal
import subprocess
import time
from pathlib import Path

import pytest

from conftest import BIN, BUILD, ROOT, run_tool

EX = ROOT / "data/examples/exhaust_path"
CALIB = EX / "calibrate.yaml"
TRUE = {"pipe.C_w": 4000.0, "pipe.hA_gw": 40.0, "loss.G": 12.0}  # the shipped measurement's


def model_params(path):
    """component.parameter -> value of a model file written by libedl."""
    out, comp = {}, None
    for line in Path(path).read_text().splitlines():
        m = re.match(r"^  (\w+):\s*$", line)
        if m:
            comp = m.group(1)
            continue
        m = re.match(r"^    (\w+):\s*([-+0-9.eE]+)\s*$", line)
        if m and comp:
            out[f"{comp}.{m.group(1)}"] = float(m.group(2))
    return out


def test_recovers_exhaust_parameters_from_50_percent_off(tmp_path):
    out, rep, md, fig = tmp_path / "cal.yaml", tmp_path / "r.json", tmp_path / "r.md", tmp_path / "fig"
    p = run_tool("edl-calibrate", CALIB, "--out-model", out, "--report-json", rep, "--report-md", md,
                 "--figures", fig, timeout=300)
    assert p.returncode == 0, p.stderr
    r = json.loads(rep.read_text())
    for prm in r["parameters"]:
        t = TRUE[prm["name"]]
        assert abs(prm["start"] / t - 1) == pytest.approx(0.5, abs=0.01), "start 50 % off"
        assert prm["final"] == pytest.approx(t, rel=0.05), prm["name"]
    # the written model holds the tuned values and runs
    mp = model_params(out)
    for prm in r["parameters"]:
        assert mp[prm["name"]] == pytest.approx(prm["final"], rel=1e-12)
    run_tool("edl-inspect", out, check=True)
    # the validation window (never seen by the optimiser) improves, as does calibration
    sig = r["signals"][0]
    for w in ("calibration", "validation"):
        assert sig["after"][w]["nrmse"] < sig["before"][w]["nrmse"]
    assert sig["after"]["validation"]["rmse"] < 1.5  # the sensor noise is 1 K
    assert r["objective_windows"]["after"]["validation"] < r["objective_windows"]["before"]["validation"]
    assert r["normalisation"] == "std" and r["algorithm"] == "LN_NELDERMEAD"
    h = r["history"]
    assert len(h["eval"]) == r["evaluations"] == len(h["objective"]) == len(h["parameters"])
    assert h["best"][-1] == pytest.approx(r["objective"]["final"]) and min(h["objective"]) == h["best"][-1]
    assert "validation" in md.read_text() and "pipe.hA_gw" in md.read_text()
    for png in ("T_exh_1m.png", "objective.png", "parameters.png"):
        assert (fig / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # one progress line per evaluation on stderr
    assert len(re.findall(r"eval +\d+ +J = ", p.stderr)) == r["evaluations"]


def test_fresh_data_set_other_values_and_algorithm(tmp_path):
    """A freshly generated, shorter data set (2 Hz) with other true values,
    start 50 % off, calibrated by BOBYQA; the validation window defaults to
    the rest after the calibration window."""
    true = {"pipe.C_w": 2500.0, "pipe.hA_gw": 60.0, "loss.G": 8.0}
    data = tmp_path / "meas.csv"
    subprocess.run([str(ROOT / ".venv/bin/python"), str(ROOT / "tools/make_exhaust_measurement.py"),
                    "--out", str(data), "--duration", "600", "--rate", "2", "--seed", "7",
                    *[f"--param={k}={v}" for k, v in true.items()]], check=True, cwd=ROOT, capture_output=True)
    start = {"pipe.C_w": 1.5, "pipe.hA_gw": 0.5, "loss.G": 1.5}
    calib = tmp_path / "cal.yaml"
    calib.write_text(
        f"model: {EX / 'exhaust.yaml'}\ndata: meas.csv\nparameters:\n"
        + "".join(f"  {k}: {{start: {true[k] * f}, lower: 0.5, upper: 60000, log: true}}\n" for k, f in start.items())
        + "signals: {T_exh_1m: 1}\nwindows: {calibration: [0, 400]}\nalgorithm: LN_BOBYQA\n")
    rep = tmp_path / "r.json"
    p = run_tool("edl-calibrate", calib, "--report-json", rep, "--quiet", timeout=300)
    assert p.returncode == 0, p.stderr
    r = json.loads(rep.read_text())
    assert r["windows"]["validation"] == [400, 600]
    for prm in r["parameters"]:
        assert prm["final"] == pytest.approx(true[prm["name"]], rel=0.05), prm["name"]
    assert r["objective_windows"]["after"]["validation"] < r["objective_windows"]["before"]["validation"]


BASE = f"""model: {EX / 'exhaust.yaml'}
data: {EX / 'exhaust_measured.csv'}
parameters:
  pipe.C_w: {{start: 6000, lower: 300, upper: 60000, log: true}}
  pipe.hA_gw: {{start: 20, lower: 1, upper: 1000}}
signals:
  T_exh_1m: 1.0
stop: {{max_evals: 2}}
"""


@pytest.mark.parametrize("edit, needle, line", [
    (("pipe.C_w", "pipe.C_x"), "unknown parameter 'pipe.C_x'", 4),
    (("pipe.C_w", "pipo.C_w"), "the model has no component 'pipo'", 4),
    (("start: 6000", "start: 90000"), "start 90000 is outside the bounds [300, 60000]", 4),
    (("stop:", "windows: {calibration: [0, 2000]}\nstop:"), "calibration window [0, 2000] s is outside the data", 8),
    (("stop:", "windows: {validation: [500, 1300]}\nstop:"), "validation window [500, 1300] s is outside the data", 8),
    (("T_exh_1m: 1.0", "T_exh_2m: 1.0"), "signal 'T_exh_2m' is not an output of the model", 7),
    (("lower: 300, ", ""), "parameter 'pipe.C_w': missing key 'lower'", 4),
    (("upper: 1000", "uper: 1000"), "unknown key 'uper'", 5),
    ((f"model: {EX / 'exhaust.yaml'}\n", ""), "missing key 'model'", 1),
    (("signals:\n  T_exh_1m: 1.0\n", ""), "missing key 'signals'", 1),
    (("stop:", "algorithm: LN_FOO\nstop:"), "algorithm: expected LN_NELDERMEAD, LN_SBPLX or LN_BOBYQA", 8),
    (("lower: 300", "lower: 0"), "log scaling needs lower > 0", 4),
    (("T_exh_1m: 1.0", "T_exh_1m: -1"), "the weight must be > 0", 7),
])
def test_bad_calibration_files(tmp_path, edit, needle, line):
    assert edit[0] in BASE
    calib = tmp_path / "bad.yaml"
    calib.write_text(BASE.replace(*edit))
    t0 = time.monotonic()
    p = run_tool("edl-calibrate", calib, "--out-model", tmp_path / "o.yaml", timeout=60)
    assert p.returncode == 1, p.stderr
    msgs = [m for m in p.stderr.splitlines() if m.startswith("edl-calibrate:")]
    assert len(msgs) == 1, p.stderr  # one clear message
    assert needle in msgs[0] and f"bad.yaml:{line}:" in msgs[0], p.stderr
    assert "eval" not in p.stderr and not (tmp_path / "o.yaml").exists()
    assert time.monotonic() - t0 < 10  # refused before any optimisation


def test_the_good_base_file_runs(tmp_path):
    p = run_tool("edl-calibrate", write_base(tmp_path), "--quiet", timeout=120)
    assert p.returncode == 0, p.stderr


def write_base(tmp_path):
    calib = tmp_path / "good.yaml"
    calib.write_text(BASE)
    return calib


def test_sigterm_leaves_the_best_parameters_so_far(tmp_path):
    out, rep = tmp_path / "cal.yaml", tmp_path / "r.json"
    proc = subprocess.Popen([str(BIN / "edl-calibrate"), str(CALIB), "--out-model", str(out), "--report-json",
                             str(rep)], stderr=subprocess.PIPE, text=True, cwd=ROOT)
    lines, evals = [], 0
    deadline = time.monotonic() + 120
    while evals < 12 and time.monotonic() < deadline:
        line = proc.stderr.readline()
        if not line:
            break
        lines.append(line)
        evals += bool(re.search(r"eval +\d+ ", line))
    assert evals >= 12, "".join(lines)
    proc.send_signal(signal.SIGTERM)
    rest = proc.stderr.read()
    rc = proc.wait(timeout=60)
    assert rc == 130, rest
    assert "interrupted" in rest
    # the best of the evaluations printed so far is what the model file holds
    r = json.loads(rep.read_text())
    assert r["interrupted"] is True and r["status"] == "interrupted"
    done = r["evaluations"]
    assert done >= 12 and done < 400
    k = min(range(done), key=lambda i: r["history"]["objective"][i])
    best = dict(zip([p["name"] for p in r["parameters"]], r["history"]["parameters"][k]))
    mp = model_params(out)
    for name, v in best.items():
        assert mp[name] == pytest.approx(v, rel=1e-12), name
        assert [p["final"] for p in r["parameters"] if p["name"] == name][0] == pytest.approx(v, rel=1e-12)
    assert r["history"]["best"][-1] < r["history"]["objective"][0]  # it did improve on the start
    run_tool("edl-inspect", out, check=True)  # a valid model file
    assert not Path(str(out) + ".tmp").exists()


def test_failed_simulations_score_a_finite_penalty(tmp_path):
    """test.fault_nan's derivative turns NaN after t_fault: the start (t_fault
    inside the window) and some evaluations fail; they get a finite penalty
    that shrinks with the simulated fraction, and the optimiser finds tau."""
    (tmp_path / "m.yaml").write_text("components:\n  f: {plugin: test.fault_nan, tau: 1.0, t_fault: 100}\n"
                                     "outputs:\n  y: f.y\n")
    (tmp_path / "d.csv").write_text("time,y\n" + "".join(f"{i / 10:.1f},{math.exp(-i / 10 / 0.5):.9g}\n"
                                                         for i in range(31)))
    calib = tmp_path / "c.yaml"
    calib.write_text("model: m.yaml\ndata: d.csv\nparameters:\n"
                     "  f.tau: {start: 2, lower: 0.1, upper: 10, log: true}\n"
                     "  f.t_fault: {start: 2, lower: 0, upper: 20}\n"
                     "signals: {y: 1}\ninitial: given\n")
    rep = tmp_path / "r.json"
    p = run_tool("edl-calibrate", calib, "--report-json", rep, "--quiet",
                 env={"EDL_PLUGIN_PATH": str(BUILD / "test-plugins")}, timeout=120)
    assert p.returncode == 0, p.stderr
    assert "start parameters could not be simulated" in p.stderr
    r = json.loads(rep.read_text())
    assert r["failed_evaluations"] >= 1
    J = r["history"]["objective"]
    assert all(math.isfinite(j) for j in J) and 1000 <= J[0] <= 2000
    final = {q["name"]: q["final"] for q in r["parameters"]}
    assert final["f.tau"] == pytest.approx(0.5, rel=0.01) and final["f.t_fault"] > 3
