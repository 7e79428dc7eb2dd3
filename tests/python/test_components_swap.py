"""Components are swapped by naming another plugin in the model file (no
rebuild), and bad parameters are refused at load with file:line and the
parameter's name."""
import csv
import re

import pytest

from conftest import ROOT, run_tool

TRUCK = ROOT / "data/engines/truck13l/truck13l.yaml"
WE = ROOT / "data/engines/we2011/we2011.yaml"
MAPS = ROOT / "data/engines/truck13l/maps"


def steady(tmp_path, model_text, point, name):
    model = tmp_path / f"{name}.yaml"
    model.write_text(model_text)
    pts = tmp_path / f"{name}_pts.csv"
    pts.write_text("n_e,u_delta,u_egr,u_vgt\n" + ",".join(map(str, point)) + "\n")
    out = tmp_path / f"{name}_ss.csv"
    run_tool("edl-steady", model, "--points", pts, "--out", out, check=True)
    with open(out) as f:
        return {k: float(v) for k, v in next(csv.DictReader(f)).items()}


def replace_component(text, name, block):
    """Replace the component `name` (its key line and indented body) by block."""
    pat = re.compile(rf"^  {name}:.*?(?=^  \S)", re.S | re.M)
    assert pat.search(text), name
    return pat.sub(block, text, count=1)


def test_emission_model_swapped_without_rebuild(tmp_path):
    text = TRUCK.read_text().replace("thermo:", "# thermo:")
    text = text.replace("maps/", f"{MAPS}/")
    point = (1500, 110, 30, 60)
    reg = steady(tmp_path, text, point, "regression")
    swapped = replace_component(text, "nox", "  nox: {plugin: edl.emission.constant_ei, EI_NOx: 30, EI_soot: 0.5}\n")
    ei = steady(tmp_path, swapped, point, "constant_ei")
    # the emission model touches the engine only through its trace mass (which
    # displaces some O2 in the recirculated charge): 1e-3 is far above that effect
    # and far below any change of the gas path
    for k in ("p_im", "W_c", "n_t", "M_e"):
        assert ei[k] == pytest.approx(reg[k], rel=1e-3)
    # constant EI: NOx mass flow 30 g/kg of fuel, as ppm by volume (NO2) of the exhaust
    M_NO2, M_exh = 46.005, 28.9
    ppm = 30e-3 * ei["W_f"] / M_NO2 / ((ei["W_ei"] + ei["W_f"]) / M_exh) * 1e6
    assert ei["NOx_ppm"] == pytest.approx(ppm, rel=0.02)
    assert ei["NOx_ppm"] != pytest.approx(reg["NOx_ppm"], rel=1e-3)


def test_turbine_model_swapped_without_rebuild(tmp_path):
    point = (1500, 110, 80, 75)
    text = WE.read_text()
    ref = steady(tmp_path, text, point, "we_turbine")
    maps = "".join(f"    u_{i + 1}: {u}\n    map_flow_{i + 1}: {MAPS}/vgt_flow_{u}.csv\n"
                   f"    map_eta_{i + 1}: {MAPS}/vgt_eta_{u}.csv\n"
                   for i, u in enumerate((20, 35, 50, 65, 80, 100)))
    block = "  turb:\n    plugin: edl.turbine.vgt_map\n    T_ref: 900\n    p_ref: 101325\n    eta_m: 1.0\n" + maps
    swapped = replace_component(text, "turb", block)
    swapped = re.sub(r"^  (BSR|eta_tm|PI_t|P_t_eta_m): turb\.\w+\n", "", swapped, flags=re.M)
    swapped = swapped.replace("W_t: turb.W_t", "W_t: turb.W_t")
    alt = steady(tmp_path, swapped, point, "map_turbine")
    # the map turbine is generated from the same equations: the engine runs alike
    for k in ("p_im", "p_em", "W_c", "n_t"):
        assert alt[k] == pytest.approx(ref[k], rel=0.05), k


@pytest.mark.parametrize("edit, needles", [
    (("V: 0.022, p_init: 150000", "V: -0.022, p_init: 150000"), ["truck13l.yaml:", "'im.V' = -0.022"]),
    (("map_eta: maps/compressor_eta.csv", "map_eta: {bad}/eta_above_1.csv"), ["truck13l.yaml:", "map_eta", "(0, 1]"]),
    (("map_W: maps/compressor_W.csv", "map_W: {bad}/axis_not_increasing.csv"),
     ["axis_not_increasing.csv:", "not strictly increasing", "truck13l.yaml:", "parameter 'map_W'"]),
])
def test_bad_parameters_refused_at_load(tmp_path, edit, needles):
    bad = tmp_path / "maps"
    bad.mkdir()
    eta = (MAPS / "compressor_eta.csv").read_text().splitlines()
    eta[-1] = ",".join(eta[-1].split(",")[:-1] + ["1.2"])
    (bad / "eta_above_1.csv").write_text("\n".join(eta) + "\n")
    W = [l for l in (MAPS / "compressor_W.csv").read_text().splitlines()]
    i = next(k for k, l in enumerate(W) if l.startswith("20000,"))
    W[i] = "90000," + W[i].split(",", 1)[1]
    (bad / "axis_not_increasing.csv").write_text("\n".join(W) + "\n")
    text = TRUCK.read_text().replace("maps/", f"{MAPS}/").replace(f"{MAPS}/{{bad}}", "{bad}")
    old, new = edit
    text = text.replace(old.replace("maps/", f"{MAPS}/"), new.format(bad=bad))
    model = tmp_path / "truck13l.yaml"
    model.write_text(text)
    p = run_tool("edl-inspect", model)
    assert p.returncode != 0
    for n in needles:
        assert n in p.stderr, (n, p.stderr)
