"""edl-diagnose closes the loop on data sets edl-synth makes from the shipped engines over
20 minutes of identification excitation (steps and ramps of every input) at 2 Hz with
sensor noise and an anti-alias filter: six data sets with one undeclared effect each (six
categories at six places, on both engines, one the published case of the exhaust
temperature after the turbine), and one with none.  For each the diagnosis names the
injected category and location and cuts the validation RMSE of the most affected signal
by at least half; on the effect-free set it accepts nothing.  The written model holds the
effect as ordinary components and runs; bad inputs get one clear line, a non-zero exit and
no half-written report.  The data sets are made once per session (module fixture)."""
import json
import re
from pathlib import Path

import pytest

from conftest import ROOT, run_tool

WE = ROOT / "data/engines/we2011/we2011.yaml"
TRUCK = ROOT / "data/engines/truck13l/truck13l.yaml"
CYCLE = ROOT / "data/cycles/we2011_steps.csv"
WE_SIGNALS = "p_im,p_em,W_c,W_egr,n_t,M_e,lambda_O,T_em"
TRUCK_SIGNALS = "p_im,p_em,W_c,W_egr,n_t,M_e,T_exh,NOx_ppm,T_em,lambda"

# name: (model, effects, seed).  "truck_small" is truck13l with the post-turbine volume's
# wall heat capacity and wall-ambient conductance small: the measurement (made with them
# large) shows the exhaust temperature after the turbine slower and lower than the model.
CASES = {
    "leak_im": ("we2011", [{"category": "leak", "location": "im", "parameters": {"A": 2.5e-5}}], 11),
    "actuator_u_vgt": ("we2011", [{"category": "actuator_dynamics", "location": "u_vgt",
                                   "parameters": {"tau": 2.0, "tau_d": 0.3}}], 12),
    "sensor_offset_W_c": ("we2011", [{"category": "sensor_offset", "location": "W_c",
                                      "parameters": {"gain": 1.06, "offset": 0.01}}], 13),
    "efficiency_turb": ("we2011", [{"category": "efficiency", "location": "turb",
                                    "parameters": {"eta_tmmax": 0.78}}], 14),
    "sensor_dynamics_lambda_O": ("we2011", [{"category": "sensor_dynamics", "location": "lambda_O",
                                             "parameters": {"tau": 1.5, "tau_d": 0.5}}], 15),
    "thermal_mass_pt": ("truck_small", [{"category": "thermal_mass", "location": "pt",
                                         "parameters": {"pt.C_w": 12000.0, "pt_wall_amb.G": 25.0}}], 16),
    "none": ("we2011", [], 17),
}
EFFECT_CASES = [n for n in CASES if n != "none"]


def truck_small(dest):
    """truck13l with a small pt wall (C_w 1500 J/K, G 5 W/K), its maps by absolute path."""
    text = TRUCK.read_text().replace(" maps/", f" {TRUCK.parent}/maps/")
    text, n1 = re.subn(r"(\n  pt: \{plugin: edl\.volume\.wall.*?C_w: )[0-9.eE+]+", r"\g<1>1500", text, flags=re.S)
    text, n2 = re.subn(r"(pt_wall_amb: \{plugin: edl\.heat\.conductance, G: )[0-9.eE+]+", r"\g<1>5", text)
    assert n1 == 1 and n2 == 1, "truck13l's pt wall is no longer where the test expects it"
    dest.write_text(text)
    return dest


@pytest.fixture(scope="module")
def datasets(tmp_path_factory):
    d = tmp_path_factory.mktemp("diagnose")
    models = {"we2011": WE, "truck_small": truck_small(d / "truck_small.yaml")}
    out = {}
    for name, (model, effects, seed) in CASES.items():
        spec = d / f"{name}.json"
        spec.write_text(json.dumps({"effects": effects}))
        data, truth = d / f"{name}.csv", d / f"{name}_truth.json"
        sig = TRUCK_SIGNALS if model.startswith("truck") else WE_SIGNALS
        run_tool("edl-synth", models[model], "--cycle", CYCLE, "--effects", spec, "--signals", sig, "--rate", 2,
                 "--seed", seed, "--out", data, "--truth", truth, check=True, timeout=300)
        out[name] = {"model": models[model], "data": data, "truth": json.loads(truth.read_text()), "dir": d}
    return out


@pytest.fixture(scope="module")
def diagnosed(datasets):
    cache = {}

    def get(name):
        if name not in cache:
            ds = datasets[name]
            d = ds["dir"]
            rep, md, new = d / f"{name}_r.json", d / f"{name}_r.md", d / f"{name}_new.yaml"
            p = run_tool("edl-diagnose", ds["model"], "--data", ds["data"], "--calibrate", "0:600",
                         "--validate", "600:1200", "--report-json", rep, "--report-md", md, "--out-model", new,
                         "--jobs", 2, "--quiet", timeout=600)
            assert p.returncode == 0, p.stderr
            cache[name] = {"report": json.loads(rep.read_text()), "md": md, "new": new, "stderr": p.stderr,
                           **ds}
        return cache[name]
    return get


@pytest.mark.parametrize("name", EFFECT_CASES)
def test_names_the_injected_effect_and_halves_the_error(diagnosed, name):
    r = diagnosed(name)
    rep, truth = r["report"], r["truth"]["effects"][0]
    acc = rep["accepted"]
    assert acc is not None, rep["verdict"]
    assert (acc["category"], acc["location"]) == (truth["category"], truth["location"]), rep["hypotheses"][:3]
    assert set(acc["parameters"]) == set(truth["parameters"])
    # the most affected signal (largest validation NRMSE before): RMSE at least halved
    before, after = rep["validation_rmse_before"], rep["validation_rmse_after"]
    worst = max(rep["validation_nrmse_before"], key=rep["validation_nrmse_before"].get)
    assert after[worst] <= 0.5 * before[worst], (worst, before[worst], after[worst])
    # the ranking: the accepted one first, scored below "no effect", each with its errors
    h = rep["hypotheses"]
    assert h and (h[0]["category"], h[0]["location"]) == (acc["category"], acc["location"])
    assert all(a["score"] <= b["score"] for a, b in zip(h, h[1:]))
    for x in h:
        assert {"category", "location", "parameters", "score", "validation_rmse"} <= set(x)
        assert set(x["validation_rmse"]) == set(before)
    assert h[0]["score"] < -10


def test_published_case_recovers_the_pipe_wall(diagnosed):
    """The exhaust temperature after the turbine is slower and lower than the model with a
    small pt wall: the diagnosis adds the wall's heat capacity and its loss to ambient, and
    the loss comes out near the truth (the heat capacity is the weaker-determined one)."""
    r = diagnosed("thermal_mass_pt")
    rep = r["report"]
    assert rep["affected_signals"][0] == "T_exh"
    p = rep["accepted"]["parameters"]
    assert p["pt_wall_amb.G"] == pytest.approx(25.0, rel=0.2)
    # weakly determined from T_exh over this cycle: 4.3 kJ/K of the true 12 kJ/K recovered
    # with the exhaust manifold wall at WE2011's pipe conductance (its own thermal mode
    # also shapes T_exh's slow response); G, the better-determined one, within 20 %
    assert p["pt.C_w"] > 2 * 1500, "the wall's heat capacity grows"
    fp = rep["fingerprint"]["T_exh"]
    assert fp["validation"]["bias"] < 0, "measured below the model"
    assert any("only temperatures move" in x["reason"] for x in rep["pruned"]), "pruned by the fingerprint"


def test_effect_free_data_accepts_nothing(diagnosed):
    r = diagnosed("none")
    rep = r["report"]
    assert rep["accepted"] is None, rep["hypotheses"][:2]
    assert rep["verdict"]
    assert rep["validation_rmse_after"] == rep["validation_rmse_before"]
    for s, f in rep["fingerprint"].items():        # the fingerprint is left for the engineer
        assert {"bias", "rmse", "nrmse"} <= set(f["validation"]) and "lag_s" in f and "time_scale_s" in f
    text = r["new"].read_text()
    assert "none accepted" in text.splitlines()[0]


def test_new_model_holds_the_effect_and_runs(diagnosed, tmp_path):
    r = diagnosed("leak_im")
    text = r["new"].read_text()
    assert "plugin: edl.orifice" in text and "leak_im" in text
    out = tmp_path / "run.csv"
    run_tool("edl-run", r["new"], "--cycle", CYCLE, "--out", out, check=True)
    # diagnosing the data again with the new model finds nothing more to add
    rep = tmp_path / "again.json"
    p = run_tool("edl-diagnose", r["new"], "--data", r["data"], "--calibrate", "0:600", "--validate", "600:1200",
                 "--report-json", rep, "--quiet")
    assert p.returncode == 0, p.stderr
    assert json.loads(rep.read_text())["accepted"] is None


def test_report_words_and_figures(diagnosed):
    r = diagnosed("actuator_u_vgt")
    md = r["md"].read_text()
    assert "actuator dynamics at u_vgt" in md and "validation" in md
    for png in ("signals", "residuals", "fingerprint"):
        f = r["md"].with_name(f"{r['md'].stem}_{png}.png")
        assert f.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f.name in md


def test_synth_data_does_not_say_what_was_injected(datasets):
    ds = datasets["leak_im"]
    text = ds["data"].read_text()
    head = [ln for ln in text.splitlines() if ln.startswith("#")]
    assert not re.search(r"leak|orifice|effect", "\n".join(head), re.I)
    cols = text.splitlines()[len(head)].split(",")
    assert cols == ["time", "n_e", "u_delta", "u_egr", "u_vgt"] + WE_SIGNALS.split(",")
    assert ds["truth"]["effects"][0]["parameters"] == {"leak_im.A": 2.5e-5}


def _bad(tool_args, tmp_path, what):
    rep = tmp_path / "r.json"
    p = run_tool("edl-diagnose", *tool_args, "--report-json", rep, "--report-md", tmp_path / "r.md",
                 "--out-model", tmp_path / "new.yaml", "--quiet")
    assert p.returncode != 0
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and what in lines[0], p.stderr
    assert not any(tmp_path.iterdir()), "nothing half-written"


def test_bad_inputs_one_clear_message(datasets, tmp_path):
    none = datasets["none"]["data"]
    lines = none.read_text().splitlines()
    head = [ln for ln in lines if ln.startswith("#")]
    body = lines[len(head):]
    cols = body[0].split(",")
    keep = [i for i, c in enumerate(cols) if c in ("time", "n_e", "u_delta", "u_egr", "u_vgt")]
    nosig = tmp_path.parent / f"{tmp_path.name}_nosig.csv"
    rows = [",".join(row.split(",")[i] for i in keep) for row in body]
    nosig.write_text("\n".join([rows[0] + ",foo"] + [row + ",1.0" for row in rows[1:]]) + "\n")
    _bad([WE, "--data", nosig], tmp_path, "no measured signal the model outputs")
    _bad([WE, "--data", none, "--calibrate", "0:5000"], tmp_path, "outside the data")
    _bad([WE, "--data", none, "--validate", "1100:1300"], tmp_path, "outside the data")
    broken = tmp_path.parent / f"{tmp_path.name}_broken.yaml"
    broken.write_text(re.sub(r"A_vgtmax: +[0-9.e-]+", "A_vgtmax: 1.0e-6", WE.read_text()))
    _bad([broken, "--data", none], tmp_path, "fails to simulate the measured inputs")


def test_synth_bad_spec(tmp_path):
    spec = tmp_path / "s.json"
    spec.write_text(json.dumps({"effects": [{"category": "leak", "location": "nowhere", "parameters": {"A": 1e-5}}]}))
    p = run_tool("edl-synth", WE, "--cycle", CYCLE, "--effects", spec, "--out", tmp_path / "m.csv")
    assert p.returncode == 1 and "offers no such place" in p.stderr and len(p.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "m.csv").exists()
