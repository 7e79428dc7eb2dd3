"""The we2011 engine: the published steady states and the published
dynamic properties (non-minimum phase, the sign reversal of the VGT to
compressor-flow DC gain), as stated in docs/we2011_reference_model.md."""
import csv

import numpy as np
import pytest

from conftest import ROOT, run_tool

MODEL = ROOT / "data/engines/we2011/we2011.yaml"

TABLE = [  # n_e, u_delta, u_egr, u_vgt -> published steady state
    ((1500, 110, 80, 75), dict(p_im=149592, p_em=153648, X_Oim=0.225074, X_Oem=0.113782, w_t=6260.05,
                               W_c=0.244467, W_egr=0.0138962, M_e=793.313)),
    ((1500, 110, 80, 30), dict(p_im=184986, p_em=212412, X_Oim=0.199724, X_Oem=0.108976, w_t=7151.55,
                               W_c=0.234544, W_egr=0.0818693, M_e=769.620)),
]


def load(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def test_published_steady_states(tmp_path):
    pts = tmp_path / "pts.csv"
    pts.write_text("n_e,u_delta,u_egr,u_vgt\n" + "".join(",".join(map(str, p)) + "\n" for p, _ in TABLE))
    run_tool("edl-steady", MODEL, "--points", pts, "--out", tmp_path / "ss.csv", check=True)
    ss = load(tmp_path / "ss.csv")
    for i, (_, ref) in enumerate(TABLE):
        for k, v in ref.items():
            assert ss[k][i] == pytest.approx(v, rel=1e-3), f"point {i + 1} {k}"


def step_run(tmp_path, name, before, after, t_step=2.0, t_end=40.0):
    """Start at the steady state of `before`, step to `after` at t_step."""
    cols = ["n_e", "u_delta", "u_egr", "u_vgt"]
    cyc = tmp_path / f"{name}.csv"
    rows = [(0.0, before), (t_step, before), (t_step + 1e-3, after), (t_end, after)]
    cyc.write_text("time," + ",".join(cols) + "\n" +
                   "".join(f"{t}," + ",".join(str(v) for v in u) + "\n" for t, u in rows))
    out = tmp_path / f"{name}_out.csv"
    run_tool("edl-run", MODEL, "--cycle", cyc, "--out", out, "--dt-out", 0.01, "--rtol", 1e-8, check=True)
    return load(out)


def test_vgt_closing_at_75_is_non_minimum_phase_with_negative_gain(tmp_path):
    r = step_run(tmp_path, "vgt75", (1500, 110, 80, 75), (1500, 110, 80, 65))
    t, W = r["time"], r["W_c"]
    W0, Wend = W[t < 2.0][-1], W[-1]
    dip = W[(t > 2.0) & (t < 4.0)].min()
    assert dip < W0 - 1e-3, "W_c first dips"
    assert Wend > W0 + 1e-3, "then settles above: DC gain dW_c/du_vgt < 0"


def test_vgt_closing_at_30_has_positive_gain(tmp_path):
    r = step_run(tmp_path, "vgt30", (1500, 110, 80, 30), (1500, 110, 80, 25))
    t, W = r["time"], r["W_c"]
    W0, Wend = W[t < 2.0][-1], W[-1]
    assert Wend < W0 - 1e-3, "W_c settles lower: DC gain > 0 (the sign reversal)"
    assert W[(t > 2.0)].min() < Wend - 1e-4, "with an undershoot below the final value"


def test_egr_opening_moves_p_im_the_wrong_way_first(tmp_path):
    r = step_run(tmp_path, "egr", (1500, 110, 40, 60), (1500, 110, 50, 60))
    t, p = r["time"], r["p_im"]
    p0, pend = p[t < 2.0][-1], p[-1]
    first = p[(t > 2.0) & (t < 3.0)]
    assert np.sign(first.max() - p0 if pend < p0 else first.min() - p0) == -np.sign(pend - p0)
    assert abs(pend - p0) > 100 and max(abs(first - p0)) > 100


def test_slow_vgt_sweep_gives_non_monotonic_compressor_flow(tmp_path):
    cyc = tmp_path / "sweep.csv"
    cyc.write_text("time,n_e,u_delta,u_egr,u_vgt\n0,1500,110,80,100\n10,1500,110,80,100\n"
                   "410,1500,110,80,20\n")
    out = tmp_path / "sweep_out.csv"
    run_tool("edl-run", MODEL, "--cycle", cyc, "--out", out, "--dt-out", 1.0, check=True)
    r = load(out)
    W = r["W_c"][r["time"] >= 10]
    i = int(np.argmax(W))
    assert 0 < i < len(W) - 1, "W_c has an interior maximum over the sweep"
    assert W[i] - W[0] > 1e-3 and W[i] - W[-1] > 1e-3
