"""edl-run and edl-inspect: bad input gets one clear message and a non-zero
exit, a failed run keeps its results, plugins are found and documented."""
import json
import math
import re
import subprocess
from pathlib import Path

import pytest

from conftest import BLOWDOWN, BUILD, ROOT, read_rows, run_tool

FAULT = """
components:
  f: {plugin: test.PLUGIN, tau: 0.5, t_fault: 1.0}
outputs:
  y: f.y
"""


def write(path, text):
    path.write_text(text)
    return path


def test_inspect_lists_parameters_with_units():
    p = run_tool("edl-inspect", "--all", check=True)
    descs = json.loads(p.stdout)
    ids = {d["id"] for d in descs}
    assert {"edl.volume", "edl.orifice", "edl.ambient"} <= ids
    for d in descs:
        for prm in d["parameters"]:
            assert prm["unit"], f"{d['id']}.{prm['symbol']} has no unit"
            if prm["type"] == "real":
                assert prm["min"] <= prm["default"] <= prm["max"]


def test_inspect_unknown_component_fails():
    p = run_tool("edl-inspect", "edl.no_such_thing")
    assert p.returncode != 0 and "unknown component 'edl.no_such_thing'" in p.stderr


def test_blowdown_runs_and_conserves(tmp_path):
    model = write(tmp_path / "bd.yaml", BLOWDOWN)
    cyc = write(tmp_path / "c.csv", "# area ramp\ntime,u_area\r\n0,0.2\r\n1,1\r\n3,1\r\n")
    out, stats = tmp_path / "out.csv", tmp_path / "st.json"
    run_tool("edl-run", model, "--cycle", cyc, "--out", out, "--dt-out", 0.5, "--stats-json", stats,
             "--init-given", check=True)
    head, rows = read_rows(out)
    assert head == ["time", "p_a", "p_b"]
    assert [r[0] for r in rows] == [0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0]
    # pressure-weighted volume (isothermal-equivalent mass) cannot grow; tank a falls, b rises
    assert rows[-1][1] < rows[0][1] and rows[-1][2] > rows[0][2]
    st = json.loads(stats.read_text())
    for k in ("wall_time_s", "sim_time_s", "steps", "rhs_evals", "jac_evals"):
        assert k in st
    assert st["sim_time_s"] == pytest.approx(3.0) and st["steps"] > 0


@pytest.mark.parametrize("cycle, needle", [
    ("time,other\n0,1\n1,1\n", "missing column 'u_area'"),
    ("time,u_area\n0,0.5\n1,nan\n", ":3:"),
    ("time,u_area\n0,0.5\n1,abc\n", "'abc' is not a number"),
    ("time,u_area\n0,0.5\n2,0.5\n1,0.5\n", "not increasing"),
])
def test_bad_cycle_files(tmp_path, cycle, needle):
    model = write(tmp_path / "bd.yaml", BLOWDOWN)
    cyc = write(tmp_path / "c.csv", cycle)
    p = run_tool("edl-run", model, "--cycle", cyc, "--out", tmp_path / "o.csv", "--init-given")
    assert p.returncode != 0
    assert needle in p.stderr, p.stderr
    assert "c.csv" in p.stderr


@pytest.mark.parametrize("edit, needle", [
    (("edl.orifice", "edl.orifize"), "unknown plugin 'edl.orifize'"),
    (("[o.b, b.port]", "[o.b, b.prt]"), "has no port, output or input 'prt'"),
    (("  - [o.b, b.port]\n", ""), "port 'o.b'"),
    (("V: 0.01", "V: -0.01"), "parameter 'a.V' = -0.01"),
    (("V: 0.01", "V: ten"), "expected a number"),
    (("u_area: o.u", "u_area: o.nothing"), "no port, output or input 'nothing'"),
    (("u_area: o.u", "u_area: {to: o.u, range: [1, 0]}"), "range must be [min, max]"),
])
def test_bad_model_files(tmp_path, edit, needle):
    model = write(tmp_path / "bd.yaml", BLOWDOWN.replace(*edit))
    cyc = write(tmp_path / "c.csv", "time,u_area\n0,0.5\n1,0.5\n")
    p = run_tool("edl-run", model, "--cycle", cyc, "--out", tmp_path / "o.csv", "--init-given")
    assert p.returncode != 0
    assert needle in p.stderr, p.stderr
    assert "bd.yaml:" in p.stderr  # file:line


@pytest.mark.parametrize("fixed_step", [None, 1e-3])
def test_cycle_leaving_an_input_range_stops_at_that_row(tmp_path, fixed_step):
    """A cycle value outside the model's declared range (here a speed beyond
    the maps of truck13l) stops the run at the row that brings it, naming the
    cycle's line and the model's range; the results before are kept."""
    cyc = write(tmp_path / "c.csv", "time,n_e,M_demand\n0,1200,500\n2,1200,500\n3,2600,500\n4,1200,500\n")
    out = tmp_path / "o.csv"
    extra = ["--fixed-step", fixed_step] if fixed_step else []
    p = run_tool("edl-run", ROOT / "data/engines/truck13l/truck13l_eecu.yaml", "--cycle", cyc,
                 "--out", out, "--dt-out", 0.5, "--init-given", *extra)
    assert p.returncode != 0
    assert "c.csv:4: input 'n_e' = 2600 is outside the model's range [500, 2500]" in p.stderr, p.stderr
    assert "truck13l_eecu.yaml:" in p.stderr
    head, rows = read_rows(out)
    assert [r[0] for r in rows] == [0, 0.5, 1.0, 1.5, 2.0]  # up to the row before the bad one
    assert all(r[head.index("n_e")] == pytest.approx(1200) for r in rows)


def test_failed_run_keeps_partial_results(tmp_path):
    model = write(tmp_path / "f.yaml", FAULT.replace("PLUGIN", "fault_nan"))
    cyc = write(tmp_path / "c.csv", "time\n0\n3\n")
    out = tmp_path / "o.csv"
    p = run_tool("edl-run", model, "--cycle", cyc, "--out", out, "--dt-out", 0.1, "--init-given",
                 env={"EDL_PLUGIN_PATH": str(BUILD / "test-plugins")})
    assert p.returncode == 4
    assert "component 'f'" in p.stderr and "state 'x'" in p.stderr and "t = " in p.stderr
    head, rows = read_rows(out)  # a valid CSV: every row complete and numeric
    assert head == ["time", "y"] and len(rows) >= 10
    assert all(len(r) == 2 for r in rows)
    assert rows[-1][0] <= 1.0 + 1e-9
    for t, y in rows:  # results before the fault are right: y = exp(-t/tau)
        assert y == pytest.approx(math.exp(-t / 0.5), rel=1e-4)


def test_discard_makes_solver_retry(tmp_path):
    model = write(tmp_path / "f.yaml", FAULT.replace("PLUGIN", "fault_discard"))
    cyc = write(tmp_path / "c.csv", "time\n0\n3\n")
    out, stats = tmp_path / "o.csv", tmp_path / "s.json"
    run_tool("edl-run", model, "--cycle", cyc, "--out", out, "--init-given", "--stats-json", stats,
             "--rtol", 1e-8, "--atol", 1e-10, env={"EDL_PLUGIN_PATH": str(BUILD / "test-plugins")}, check=True)
    assert json.loads(stats.read_text())["discards"] >= 1
    _, rows = read_rows(out)
    assert rows[-1][0] == pytest.approx(3.0)
    for t, y in rows:
        assert y == pytest.approx(math.exp(-t / 0.5), rel=1e-5)


def test_other_abi_is_refused_with_one_line():
    p = run_tool("edl-inspect", "--list", env={"EDL_PLUGIN_PATH": str(BUILD / "test-plugins")})
    lines = [l for l in p.stderr.splitlines() if "abi_major2.so" in l]
    minor = re.search(r"#define EDL_ABI_MINOR (\d+)", (ROOT / "libedl/include/edl/plugin.h").read_text()).group(1)
    assert len(lines) == 1 and f"built for EDL ABI 2.0, this host speaks 1.{minor}" in lines[0]
    assert "test.good_decay" in p.stdout  # loading went on


def test_out_of_tree_plugin_builds_with_one_cc_command(tmp_path):
    so = tmp_path / "lag.so"
    subprocess.run(["cc", "-std=c99", "-shared", "-fPIC", "-I", str(ROOT / "libedl/include"),
                    str(ROOT / "docs/examples/first_order_lag.c"), "-o", str(so)], check=True)
    env = {"EDL_PLUGIN_PATH": str(tmp_path)}
    model = write(tmp_path / "lag.yaml", "components:\n  l: {plugin: example.lag, T: 0.2}\n"
                  "inputs:\n  u: l.u\noutputs:\n  y: l.y_out\n")
    cyc = write(tmp_path / "c.csv", "time,u\n0,1\n2,1\n")
    out = tmp_path / "o.csv"
    run_tool("edl-run", model, "--cycle", cyc, "--out", out, "--init-given", "--rtol", 1e-9, "--atol", 1e-10, env=env,
             check=True)
    _, rows = read_rows(out)
    for t, y in rows:
        assert y == pytest.approx(1 - math.exp(-t / 0.2), abs=1e-6)
