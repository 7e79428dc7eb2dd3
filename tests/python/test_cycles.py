"""Test-cell tools: GTR No. 4 denormalisation (edl-cycle), the full-load
curve (edl-fullload), identification excitation (edl-excite) and figures
(edl-plot).  Fast: the model is only solved at a few points."""
import csv
import importlib.util
import math

import numpy as np
import pytest

from conftest import ROOT, run_tool

MODEL = ROOT / "data/engines/we2011/we2011.yaml"
WHTC = ROOT / "data/cycles/whtc_normalized.csv"
WHSC = ROOT / "data/cycles/whsc_modes.csv"


def load(path):
    with open(path) as f:
        rows = list(csv.DictReader(ln for ln in f if not ln.startswith("#")))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def module(name):
    spec = importlib.util.spec_from_file_location(name.replace("-", "_"), ROOT / "cli" / f"{name}.py")
    m = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(m)
    return m


# ---------------------------------------------------------------------------
# A synthetic full-load curve with closed-form reference speeds:
#   M = M0 (0.5 + (n - 600)/800)   600 .. 1000 rpm   (rising from M0/2)
#   M = M0                        1000 .. 1500 rpm
#   M = M0 (2000 - n)/500         1500 .. 2000 rpm   (governor)
# P = M n is largest at 1500 rpm (P falls on the governor line beyond n = 1000).
# ---------------------------------------------------------------------------
M0, N_IDLE = 2000.0, 600.0
CURVE = [(600, 0.5 * M0), (1000, M0), (1500, M0), (2000, 0.0)]


def M_synth(n):
    n = np.asarray(n, float)
    return np.where(n <= 1000, M0 * (0.5 + (n - 600) / 800),
                    np.where(n <= 1500, M0, M0 * (2000 - n) / 500))


def reference_speeds():
    Pmax = 1500 * M0                                    # in N m rpm
    # 55 %, rising part: n (0.5 + (n-600)/800) = 0.55 * 1500  ->  n^2 - 200 n - 660000 = 0
    n_lo = 100 + math.sqrt(100 ** 2 + 0.55 * 1500 * 800)
    # governor part: n (2000 - n)/500 = f 1500  ->  n = 1000 + sqrt(1e6 - 750000 f)
    n_hi = 1000 + math.sqrt(1e6 - 750000 * 0.70)
    n_95h = 1000 + math.sqrt(1e6 - 750000 * 0.95)
    # torque integral from n_idle: 300 M0 over the rise, then M0 per rpm, then the governor part
    gov = (2000 * (n_95h - 1500) - (n_95h ** 2 - 1500 ** 2) / 2) / 500
    total = 300 + 500 + gov                              # in units of M0 rpm
    target = 0.51 * total
    assert 300 < target < 800, "the 51 % point lies on the flat part"
    n_pref = 1000 + (target - 300)
    n_100 = (0.45 * n_lo + 0.45 * n_pref + 0.1 * n_hi - N_IDLE) * 2.0327 + N_IDLE
    return dict(n_lo=n_lo, n_hi=n_hi, n_95h=n_95h, n_pref=n_pref, n_100=n_100, P=Pmax)


@pytest.fixture
def synth_curve(tmp_path):
    p = tmp_path / "fl.csv"
    # fuel: a Willans line M = 10 (fuel - 20) at every speed (for --open-loop)
    p.write_text("# synthetic\nspeed_rpm,torque_Nm,fuel,lambda,fuel_zero_torque,u_vgt\n" + "".join(
        f"{n},{M},{20 + M / 10},1.5,20,{50 + n / 100}\n" for n, M in CURVE))
    return p


def test_reference_speeds_closed_form():
    cyc = module("edl-cycle")
    ref = reference_speeds()
    sp = cyc.gtr_speeds([c[0] for c in CURVE], [c[1] for c in CURVE], N_IDLE)
    for k in ("n_lo", "n_hi", "n_95h", "n_pref", "n_100"):
        assert sp[k] == pytest.approx(ref[k], rel=1e-9), k
    assert sp["n_Pmax"] == pytest.approx(1500)
    assert sp["P_max_kW"] == pytest.approx(ref["P"] * math.pi / 30 / 1000)


def test_reference_speeds_on_a_fine_grid_of_the_same_curve():
    """The same curve sampled every 5 rpm (the interior points are on the lines)."""
    cyc = module("edl-cycle")
    n = np.arange(600, 2001, 5.0)
    sp = cyc.gtr_speeds(n, M_synth(n), N_IDLE)
    ref = reference_speeds()
    for k in ("n_lo", "n_hi", "n_95h", "n_pref"):
        assert sp[k] == pytest.approx(ref[k], rel=1e-9), k


def test_curve_that_stops_before_n_hi_is_refused(tmp_path):
    p = tmp_path / "short.csv"
    p.write_text("speed_rpm,torque_Nm\n600,1000\n1000,2000\n1500,2000\n")
    r = run_tool("edl-cycle", "--full-load", p, "--n-idle", 600, "--out", tmp_path / "x.csv")
    assert r.returncode == 1 and "beyond n_hi" in r.stderr


def test_whtc_denormalised_speed_torque_and_motoring(tmp_path, synth_curve):
    out = tmp_path / "whtc.csv"
    run_tool("edl-cycle", "--full-load", synth_curve, "--cycle", "whtc", "--n-idle", N_IDLE,
             "--out", out, "--open-loop", "--schedule", "u_vgt=60@0,fl@1", check=True)
    with open(WHTC) as f:
        src = list(csv.DictReader(ln for ln in f if not ln.startswith("#")))
    c = load(out)
    assert len(c["time"]) == len(src) == 1800
    ref = reference_speeds()
    n_pct = np.array([float(r["speed_pct"]) for r in src])
    motoring = np.array([r["torque_pct"] == "m" for r in src])
    t_pct = np.array([0.0 if m else float(r["torque_pct"]) for r, m in zip(src, motoring)])
    n = n_pct / 100 * (0.45 * ref["n_lo"] + 0.45 * ref["n_pref"] + 0.1 * ref["n_hi"] - N_IDLE) * 2.0327 + N_IDLE
    assert c["time"] == pytest.approx([float(r["time_s"]) for r in src])
    assert c["n_e"] == pytest.approx(n, abs=0.006)            # written with 2 decimals
    assert c["M_demand"] == pytest.approx(t_pct / 100 * M_synth(n), abs=0.006)
    # motoring: a flag, zero torque demand, fuel cut
    assert motoring.sum() > 100
    assert np.array_equal(c["motoring"] == 1, motoring)
    assert np.all(c["M_demand"][motoring] == 0)
    assert np.all(c["u_delta"][motoring] == 0)
    # open loop: on the Willans line fuel = 20 + M/10 of the synthetic curve
    firing = ~motoring
    assert c["u_delta"][firing] == pytest.approx(20 + c["M_demand"][firing] / 10, abs=2e-3)
    # schedule: 60 % at no load to the curve's u_vgt at full load
    L = np.where(firing, t_pct / 100, 0)
    assert c["u_vgt"] == pytest.approx(60 + L * (50 + n / 100 - 60), abs=2e-3)
    text = out.read_text()
    assert text.startswith("#") and "GTR No. 4" in text.splitlines()[0]
    assert f"n_lo = {ref['n_lo']:.1f}" in text and f"n_pref = {ref['n_pref']:.1f}" in text


def test_whsc_modes_ramps_and_length(tmp_path, synth_curve):
    out = tmp_path / "whsc.csv"
    run_tool("edl-cycle", "--full-load", synth_curve, "--cycle", "whsc", "--n-idle", N_IDLE,
             "--out", out, check=True)
    with open(WHSC) as f:
        text = f.read()
        modes = list(csv.DictReader(ln for ln in text.splitlines() if not ln.startswith("#")))
    assert "include the 20 s ramp" in text
    lengths = [float(m["length_s"]) for m in modes]
    assert sum(lengths) == 1895
    c = load(out)
    t = c["time"]
    assert t[0] == 0 and t[-1] == 1895 and len(t) == 1896 and np.all(np.diff(t) == 1)
    assert np.all(c["motoring"] == 0)
    ref = reference_speeds()
    k100 = (0.45 * ref["n_lo"] + 0.45 * ref["n_pref"] + 0.1 * ref["n_hi"] - N_IDLE) * 2.0327
    n_set = [N_IDLE + float(m["speed_pct"]) / 100 * k100 for m in modes]
    M_set = [float(m["load_pct"]) / 100 * float(M_synth(n)) for m, n in zip(modes, n_set)]
    T = np.concatenate([[0], np.cumsum(lengths)])
    for k in range(len(modes)):
        t_hold = T[k] + (20 if k else 0)
        hold = (t >= t_hold) & (t <= T[k + 1])
        assert c["n_e"][hold] == pytest.approx(n_set[k], abs=0.006), f"mode {k + 1} speed"
        assert c["M_demand"][hold] == pytest.approx(M_set[k], abs=0.006), f"mode {k + 1} torque"
        if k:
            # the ramp into the mode: linear from the previous set point over 20 s
            for s in (5, 10, 15):
                i = int(np.where(t == T[k] + s)[0][0])
                assert c["n_e"][i] == pytest.approx(n_set[k - 1] + s / 20 * (n_set[k] - n_set[k - 1]), abs=0.006)
                assert c["M_demand"][i] == pytest.approx(M_set[k - 1] + s / 20 * (M_set[k] - M_set[k - 1]),
                                                         abs=0.006)


def test_fullload_we2011_smoke_limit_and_torque_rising_with_fuel(tmp_path):
    """At 1000 and 1100 rpm with the VGT open the smoke limit binds below the fuel cap.
    (Lower speeds at part load are avoided: there WE2011 has points without a
    steady state, where the turbocharger speed oscillates, e.g. 800 rpm, 93 mg.)"""
    fl = tmp_path / "fl.csv"
    run_tool("edl-fullload", MODEL, "--out", fl, "--speeds", "1000,1100", "--hold", "u_egr=0,u_vgt=100",
             "--quiet", check=True, timeout=120)
    text = fl.read_text()
    assert "lambda_O >= 1.2" in text and "u_egr = 0, u_vgt = 100" in text and "we2011.yaml" in text
    header = [ln for ln in text.splitlines() if not ln.startswith("#")][0]
    assert header.startswith("speed_rpm,torque_Nm,fuel,lambda,")
    c = load(fl)
    assert list(c["speed_rpm"]) == [1000, 1100]
    assert c["lambda"] == pytest.approx(1.2, abs=1e-3)
    assert np.all(c["fuel"] < 250 - 1)
    # below the limit: torque rises with fuel, lambda stays above 1.2
    pts = tmp_path / "pts.csv"
    fr = [0.4, 0.6, 0.8, 0.95, 1.0]
    rows = [(n, f * u) for n, u in zip(c["speed_rpm"], c["fuel"]) for f in fr]
    rows += [(n, u) for n, u in zip(c["speed_rpm"], c["fuel_zero_torque"])]
    pts.write_text("n_e,u_delta,u_egr,u_vgt\n" + "".join(f"{n},{u},0,100\n" for n, u in rows))
    run_tool("edl-steady", MODEL, "--points", pts, "--out", tmp_path / "ss.csv", check=True, timeout=120)
    ss = load(tmp_path / "ss.csv")
    assert len(ss["point"]) == len(rows)
    for i, n in enumerate(c["speed_rpm"]):
        M = ss["M_e"][i * len(fr):(i + 1) * len(fr)]
        lam = ss["lambda_O"][i * len(fr):(i + 1) * len(fr)]
        assert np.all(np.diff(M) > 0), f"{n} rpm: torque rises with fuel"
        assert np.all(lam[:-1] > 1.2 + 1e-3) and lam[-1] == pytest.approx(1.2, abs=1e-3)
        assert M[-1] == pytest.approx(c["torque_Nm"][i], rel=1e-4)
    assert ss["M_e"][-2:] == pytest.approx([0, 0], abs=0.5), "fuel_zero_torque gives zero torque"


def test_fullload_fuel_cap_binds(tmp_path):
    fl = tmp_path / "fl.csv"
    run_tool("edl-fullload", MODEL, "--out", fl, "--speeds", "1500", "--hold", "u_egr=0,u_vgt=100",
             "--fuel-cap", 150, "--no-zero-torque", "--quiet", check=True, timeout=60)
    c = load(fl)
    assert c["fuel"][0] == 150 and c["lambda"][0] > 1.3


def test_fullload_bad_input_name(tmp_path):
    r = run_tool("edl-fullload", MODEL, "--out", tmp_path / "x.csv", "--speeds", "1000", "--hold", "u_nope=1")
    assert r.returncode == 1 and "no input 'u_nope'" in r.stderr


def test_shipped_full_load_and_cycles_agree():
    """The shipped cycles are what edl-cycle makes of the shipped full-load curve."""
    fl = load(ROOT / "data/engines/we2011/full_load.csv")
    assert fl["speed_rpm"][0] == 500 and fl["speed_rpm"][-1] == 2000
    assert np.all(fl["lambda"] >= 1.2 - 1e-3) and np.all(fl["fuel"] <= 250)
    for name, n_rows in (("whtc", 1800), ("whsc", 1896)):
        c = load(ROOT / f"data/cycles/{name}_we2011.csv")
        assert len(c["time"]) == n_rows
        assert {"n_e", "u_delta", "u_egr", "u_vgt", "M_demand", "motoring"} <= set(c)
        assert np.all((c["n_e"] >= 500) & (c["n_e"] <= 2000))
        assert np.all((c["u_egr"] >= 0) & (c["u_egr"] <= 100) & (c["u_vgt"] >= 20) & (c["u_vgt"] <= 100))


def test_shipped_cycles_are_reproducible(tmp_path):
    for name in ("whtc", "whsc"):
        shipped = ROOT / f"data/cycles/{name}_we2011.csv"
        cmd = [ln for ln in shipped.read_text().splitlines() if ln.startswith("# Command: edl-cycle ")][0]
        args = cmd.split("edl-cycle ", 1)[1].replace(" --note ...", "").split()
        args[args.index("--out") + 1] = str(tmp_path / "x.csv")
        run_tool("edl-cycle", *args, check=True)
        data = [ln for ln in (tmp_path / "x.csv").read_text().splitlines() if not ln.startswith("#")]
        assert data == [ln for ln in shipped.read_text().splitlines() if not ln.startswith("#")]


def test_shipped_steps_run():
    cyc = ROOT / "data/cycles/we2011_steps.csv"
    c = load(cyc)
    assert c["time"][-1] == 1200
    r = run_tool("edl-run", MODEL, "--cycle", cyc, "--out", "/dev/null", "--dt-out", 1, timeout=120)
    assert r.returncode == 0, r.stderr


RANGES = {"n_e": (1000, 1900), "u_delta": (60, 200), "u_egr": (0, 80), "u_vgt": (25, 100)}


def excite(tmp_path, seed, name):
    (tmp_path / name).mkdir()
    out = tmp_path / name / "excite.csv"
    run_tool("edl-excite", "--out", out, "--seed", seed, "--duration", 600,
             *[f"--range={k}={a}:{b}" for k, (a, b) in RANGES.items()], check=True)
    return out


def test_excite_deterministic_within_ranges(tmp_path):
    a, b, c = excite(tmp_path, 7, "a"), excite(tmp_path, 7, "b"), excite(tmp_path, 8, "c")
    def body(p):  # all but the comment line with the command (it names the output file)
        return [ln for ln in p.read_text().splitlines() if "Command:" not in ln]
    assert body(a) == body(b)
    assert body(a) != body(c)
    d = load(a)
    t = d["time"]
    assert t[0] == 0 and t[-1] == 600 and np.all(np.diff(t) > 0)
    for k, (lo, hi) in RANGES.items():
        v = d[k]
        assert v.min() >= lo - 1e-6 and v.max() <= hi + 1e-6, k
        assert v.max() - v.min() > 0.5 * (hi - lo), f"{k} explores its range"
        # levels are held for at least the shortest hold (6 s) between moves
        holds, start = [], None
        for i in range(len(t) - 1):
            if v[i + 1] == v[i]:
                start = t[i] if start is None else start
            elif start is not None:
                holds.append(t[i] - start)
                start = None
        assert len(holds) > 10 and min(holds) >= 6 - 1e-3, k
    rate = np.abs(np.diff(d["n_e"])) / np.diff(t)
    assert rate.max() <= 200 * 1.01, "speed moves within the dynamometer rate"


def test_excite_bad_range(tmp_path):
    r = run_tool("edl-excite", "--out", tmp_path / "x.csv", "--range", "n_e=1900:1000")
    assert r.returncode == 1 and "--range n_e" in r.stderr


@pytest.fixture
def results(tmp_path):
    p = tmp_path / "out.csv"
    t = np.arange(0, 20.01, 0.1)
    p.write_text("time,p_im,p_em,M_e,lambda_O,other\n" + "".join(
        f"{x},{1e5 + 5e4 * math.sin(x)},{1.2e5 + 5e4 * math.sin(x)},{800 + 100 * x},{2 + math.cos(x)},1\n"
        for x in t))
    return p


def test_plot_writes_png(tmp_path, results):
    meas = tmp_path / "meas.csv"
    meas.write_text("# measured\ntime,p_im,M_e\n0,1e5,800\n10,1.5e5,1800\n20,1e5,2800\n")
    fig = tmp_path / "fig.png"
    run_tool("edl-plot", results, "--measured", meas, "-o", fig, check=True)
    data = fig.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
    fig2 = tmp_path / "fig2.png"
    run_tool("edl-plot", results, "--signals", "M_e,other", "-o", fig2, check=True)
    assert fig2.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_plot_fails_clearly(tmp_path, results):
    r = run_tool("edl-plot", results, "--signals", "p_im,W_nope", "-o", tmp_path / "x.png")
    assert r.returncode == 1 and "no column 'W_nope'" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "x.png").exists()
    r = run_tool("edl-plot", tmp_path / "missing.csv", "-o", tmp_path / "x.png")
    assert r.returncode == 1 and "missing.csv: no such file" in r.stderr
