"""The Python package `edl` over libedl (ctypes): importable without environment variables,
structs laid out exactly as the C headers, plugins and descriptors as edl-inspect shows them,
models (errors with file:line, parameters, write back), runs that give what edl-run gives,
step-wise co-simulation, partial results of a failed run, the library's log in Python's
logging, plots."""
import json
import logging
import os
import subprocess
import sys
import threading

import numpy as np
import pandas as pd
import pytest

import conftest
from conftest import BUILD, ROOT, run_tool

import edl
from edl import _lib

BLOWDOWN = conftest.BLOWDOWN + "  T_a: a.T\n"
WE2011 = ROOT / "data" / "engines" / "we2011" / "we2011.yaml"


@pytest.fixture
def blowdown(tmp_path):
    path = tmp_path / "bd.yaml"
    path.write_text(BLOWDOWN)
    return path


# ---- finding the library ------------------------------------------------------------------------
def clean_env(**extra):
    e = {k: v for k, v in os.environ.items() if not k.startswith("EDL_") and k != "PYTHONPATH"}
    e.update(extra)
    return e


def test_import_without_environment_variables(tmp_path):
    p = subprocess.run([sys.executable, "-c", "import edl; print(edl.LIB_PATH); print(len(edl.plugins()))"],
                       capture_output=True, text=True, env=clean_env(), cwd=tmp_path, timeout=60)
    assert p.returncode == 0, p.stderr
    lib_path, n = p.stdout.split()
    assert lib_path == str(ROOT / "build" / "lib" / "libedl.so") and int(n) >= 3


def test_edl_lib_is_honoured(tmp_path):
    code = "import edl; print(edl.LIB_PATH)"
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60,
                       env=clean_env(EDL_LIB=str(BUILD / "lib")), cwd=tmp_path)
    assert p.returncode == 0 and p.stdout.strip() == str(BUILD / "lib" / "libedl.so"), p.stderr
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60,
                       env=clean_env(EDL_LIB=str(tmp_path / "nowhere.so")), cwd=tmp_path)
    assert p.returncode != 0 and "libedl.so not found" in p.stderr and "nowhere.so" in p.stderr


# ---- struct layouts against the headers --------------------------------------------------------------
STRUCTS = {  # C type: (ctypes class, fields)
    "edl_sim_options": (_lib.SimOptions, [f for f, _ in _lib.SimOptions._fields_]),
    "edl_sim_stats": (_lib.SimStats, [f for f, _ in _lib.SimStats._fields_]),
    "edl_log": (_lib.Log, ["fn", "user", "nerrors"]),
    "edl_port_desc": (_lib.PortDesc, ["symbol", "kind", "role", "flags", "description"]),
    "edl_param_desc": (_lib.ParamDesc, ["symbol", "unit", "type", ("def", "default"), "min", "max", "def_string",
                                        "flags", "description"]),
    "edl_state_desc": (_lib.StateDesc, ["symbol", "unit", "nominal", "flags", "description"]),
    "edl_signal_desc": (_lib.SignalDesc, ["symbol", "unit", "description", ("def", "default")]),
    "edl_component_desc": (_lib.ComponentDesc, [f for f, _ in _lib.ComponentDesc._fields_]),
}


def test_struct_layouts_match_the_c_headers(tmp_path):
    lines = ["#include <stdio.h>", "#include <stddef.h>", '#include "edl/sim.h"', "int main(void) {"]
    for cname, (_, fields) in STRUCTS.items():
        lines.append(f'printf("{cname} size %zu\\n", sizeof({cname}));')
        for f in fields:
            cf = f[0] if isinstance(f, tuple) else f
            lines.append(f'printf("{cname} {cf} %zu\\n", offsetof({cname}, {cf}));')
    lines += ["return 0; }"]
    src = tmp_path / "layout.c"
    src.write_text("\n".join(lines))
    exe = tmp_path / "layout"
    subprocess.run(["cc", "-std=c99", "-I", str(ROOT / "libedl" / "include"), str(src), "-o", str(exe)], check=True)
    got = {}
    for line in subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.splitlines():
        c, f, v = line.split()
        got[(c, f)] = int(v)
    for cname, (cls, fields) in STRUCTS.items():
        assert got[(cname, "size")] == ctypes_sizeof(cls), cname
        for f in fields:
            cf, pf = f if isinstance(f, tuple) else (f, f)
            assert got[(cname, cf)] == getattr(cls, pf).offset, f"{cname}.{cf}"


def ctypes_sizeof(cls):
    import ctypes
    return ctypes.sizeof(cls)


# ---- plugins ----------------------------------------------------------------------------------------------
def test_plugins_and_descriptors_are_those_of_edl_inspect():
    cli = {d["id"]: d for d in json.loads(run_tool("edl-inspect", "--all", check=True).stdout)}
    py = {d["id"]: d for d in edl.plugins()}
    assert set(py) == set(cli) and {"edl.volume", "edl.orifice", "edl.ambient"} <= set(py)
    for cid, d in cli.items():
        p = py[cid]
        for key in ("version", "description", "feedthrough", "ports", "parameters", "inputs", "outputs"):
            assert p[key] == d[key], f"{cid}: {key}"
        assert [{k: s[k] for k in d["states"][0]} for s in p["states"]] == d["states"] if d["states"] else not p["states"]
    v = edl.describe("edl.volume")
    assert v["id"] == "edl.volume" and any(q["symbol"] == "V" and q["unit"] == "m3" for q in v["parameters"])
    with pytest.raises(KeyError, match="unknown component 'edl.nope'"):
        edl.describe("edl.nope")


# ---- models ---------------------------------------------------------------------------------------------------
def test_model_errors_name_file_and_line_and_reach_logging(blowdown, caplog):
    caplog.set_level(logging.ERROR, logger="edl.lib")
    bad = blowdown.parent / "bad.yaml"
    bad.write_text(BLOWDOWN.replace("edl.orifice", "edl.orifize").replace("V: 0.01", "V: -0.01"))
    with pytest.raises(edl.EdlError) as e:
        edl.Model(bad)
    msg = str(e.value)
    assert "bad.yaml:" in msg and "unknown plugin 'edl.orifize'" in msg and "parameter 'a.V' = -0.01" in msg
    assert len(e.value.messages) >= 2
    assert any("unknown plugin 'edl.orifize'" in r.getMessage() and r.name == "edl.lib" for r in caplog.records)
    with pytest.raises(edl.EdlError, match="text.yaml:"):
        edl.Model.parse("components: [1, 2\n", name="text.yaml")


def test_parameters_get_set_range_and_write_back(blowdown, tmp_path):
    m = edl.Model(blowdown)
    assert m.name == "bd" and m.components == {"a": "edl.volume", "b": "edl.volume", "o": "edl.orifice"}
    assert m.inputs == ["u_area"] and m.outputs == ["p_a", "p_b", "T_a"]
    assert m["a.V"] == 0.01 and m["o.Cd"] == 0.8
    params = m.parameters()
    assert params["b.p_init"] == 1.0e5 and isinstance(params["a.composition"], str)
    m["a.V"] = 0.03
    assert m.get("a.V") == 0.03
    with pytest.raises(ValueError, match="a.V"):
        m["a.V"] = -1.0
    assert m["a.V"] == 0.03
    with pytest.raises((ValueError, KeyError)):
        m["a.no_such"] = 1.0
    with pytest.raises(KeyError):
        m.get("a.no_such")
    out = tmp_path / "written.yaml"
    m.save(out)
    m2 = edl.Model(out)
    assert m2.parameters() == m.parameters() and m2.outputs == m.outputs
    assert m.component_descriptor("o")["id"] == "edl.orifice"


def test_held_input_survives_save_and_error_norm_option(tmp_path):
    """interpolation: hold is written back by save(); the integral of the held column
    1, 3, 3 over 2 s is 4 (rectangles; linear interpolation would give 5)."""
    p = tmp_path / "hold.yaml"
    p.write_text("components:\n  a: {plugin: edl.signal.integrator}\n"
                 "inputs:\n  u: {to: a.u, interpolation: hold}\noutputs:\n  y: a.y_out\n")
    m = edl.Model(p)
    m.save(tmp_path / "written.yaml")
    cyc = pd.DataFrame({"time": [0.0, 1.0, 2.0], "u": [1.0, 3.0, 3.0]})
    for mm in (m, edl.Model(tmp_path / "written.yaml")):
        df = mm.run(cyc, dt_out=0.5, init="given", rtol=1e-10, atol=1e-10, error_norm="max")
        assert df["y"].iloc[-1] == pytest.approx(4.0, rel=1e-9)
    with pytest.raises(ValueError, match="error_norm"):
        m.simulate(error_norm="l2")
    with pytest.raises(ValueError, match="max_order"):
        m.simulate(max_order=6)
    assert m.simulate(max_order=2).options["max_order"] == 2


def test_trace_coupling_option(blowdown):
    """trace_coupling reaches the library (the ctypes struct matches sim.h): 'full' and 'auto'
    give the same run on a model without trace masses worth leaving out; a bad value is refused."""
    m = edl.Model(blowdown)
    cyc = pd.DataFrame({"time": [0.0, 1.0, 3.0], "u_area": [0.2, 1.0, 1.0]})
    a = m.run(cyc, dt_out=0.5, init="given", trace_coupling="auto")
    f = m.run(cyc, dt_out=0.5, init="given", trace_coupling="full", rtol=1e-6)
    assert np.allclose(a.to_numpy(), f.to_numpy(), rtol=1e-4)
    assert m.simulate().options["trace_coupling"] == "auto"
    assert m.simulate(trace_coupling="full").options["trace_coupling"] == "full"
    with pytest.raises(ValueError, match="trace_coupling"):
        m.simulate(trace_coupling="none")


def test_jac_async_steps_option(blowdown):
    """jac_async_steps reaches the library (the ctypes structs match sim.h): the fixed step with
    its matrix made every 4 steps on the worker sets it up a quarter as often, gives the run of
    the matrix made every step to the W-method's accuracy, and is refused below 0."""
    m = edl.Model(blowdown)
    cyc = pd.DataFrame({"time": [0.0, 1.0, 3.0], "u_area": [0.2, 1.0, 1.0]})
    every = m.simulate(init="given", fixed_step=1e-3)
    a = every.run(cyc, dt_out=0.5)
    s = m.simulate(init="given", fixed_step=1e-3, jac_async_steps=4)
    b = s.run(cyc, dt_out=0.5)
    assert s.options["jac_async_steps"] == 4 and every.options["jac_async_steps"] == 0
    st, st0 = s.stats, every.stats
    assert st["steps"] == st0["steps"] == 3000 and st0["lin_setups"] == st0["klu_factorizations"] == 3000
    assert abs(st["lin_setups"] - 3000 / 4) <= 3, st
    assert st["dense_inversions"] + st["klu_factorizations"] == st["lin_setups"]
    assert "async_waits" in st
    assert np.allclose(a.to_numpy(), b.to_numpy(), rtol=1e-3)
    with pytest.raises(ValueError, match="jac_async_steps"):
        m.simulate(jac_async_steps=-1)


# ---- runs ---------------------------------------------------------------------------------------------------
def test_run_gives_what_edl_run_gives(blowdown, tmp_path):
    cyc = pd.DataFrame({"time": [0.0, 1.0, 3.0], "u_area": [0.2, 1.0, 1.0]})
    df = edl.Model(blowdown).run(cyc, dt_out=0.25, init="given")
    assert list(df.columns) == ["time", "p_a", "p_b", "T_a"]
    assert np.allclose(df["time"], np.arange(0, 3.0001, 0.25))
    cyc.to_csv(tmp_path / "c.csv", index=False)
    run_tool("edl-run", blowdown, "--cycle", tmp_path / "c.csv", "--out", tmp_path / "o.csv", "--dt-out", 0.25,
             "--init-given", check=True)
    ref = pd.read_csv(tmp_path / "o.csv")
    assert list(ref.columns) == list(df.columns)
    assert np.allclose(df.to_numpy(), ref.to_numpy(), rtol=1e-9, atol=0)   # CSV keeps 10 digits
    assert df["p_a"].iloc[-1] < df["p_a"].iloc[0] and df["p_b"].iloc[-1] > df["p_b"].iloc[0]
    # the same through a CSV path, and the module-level shortcut
    df2 = edl.run(str(blowdown), tmp_path / "c.csv", dt_out=0.25, init="given")
    assert np.array_equal(df.to_numpy(), df2.to_numpy())


def test_step_wise_cosimulation_matches_a_run(blowdown):
    m = edl.Model(blowdown)
    tol = dict(rtol=1e-10, atol=1e-12)   # two integration paths: compare them tightly
    ref = m.run({"time": [0.0, 3.0], "u_area": [0.6, 0.6]}, dt_out=0.5, init="given", **tol)
    sim = m.simulate(init="given", **tol)
    y0 = sim.initialize({"u_area": 0.6})
    assert y0["p_a"] == pytest.approx(5e5) and sim.time == 0.0
    rows = [dict(time=0.0, **y0)]
    for _ in range(6):
        y = sim.step(0.5, {"u_area": 0.6})
        rows.append(dict(time=sim.time, **y))
    got = pd.DataFrame(rows)
    assert np.allclose(got["time"], ref["time"])
    for c in ("p_a", "p_b", "T_a"):
        assert np.allclose(got[c], ref[c], rtol=1e-7, atol=0), c
    assert sim.get_inputs() == {"u_area": 0.6}
    st = sim.stats
    assert st["steps"] > 0 and st["sim_time_s"] == pytest.approx(3.0)
    assert len(sim.states) == len(sim.state_names) > 0
    with pytest.raises(KeyError, match="no input 'u_nope'"):
        sim.step(0.1, {"u_nope": 1.0})
    with pytest.raises(ValueError, match="not finite"):
        sim.step(0.1, {"u_area": float("nan")})


def test_a_real_time_loop_waits_warm_without_changing_the_run(blowdown):
    """Simulation.wait_until (edl_sim_wait_until) on time.monotonic()'s clock: back no earlier
    than the deadline, the model evaluated meanwhile if warm (not if polling), and the fixed
    steps' states and statistics those of the same steps without waits, bit for bit."""
    import time
    m = edl.Model(blowdown)
    runs = []
    for wait in (None, True, False):
        sim = m.simulate(init="given", fixed_step=1e-3, jac_async_steps=4)
        sim.initialize({"u_area": 0.6})
        states, warm, early = [], 0, 0
        for k in range(1, 101):
            sim.advance(k * 1e-3)
            states.append(np.array(sim.states))
            if wait is not None:
                due = time.monotonic() + 3e-4
                warm += sim.wait_until(due, warm=wait)
                early += time.monotonic() < due
        st = {k: v for k, v in sim.stats.items() if k not in ("async_waits", "wall_time_s")}
        runs.append((np.array(states), st, warm, early))
    (x0, st0, _, _), (x1, st1, w1, e1), (x2, st2, w2, e2) = runs
    assert w1 > 0 and w2 == 0 and e1 == e2 == 0
    assert np.array_equal(x0, x1) and np.array_equal(x0, x2)
    assert st0 == st1 == st2


def test_output_units_are_those_of_their_targets(tmp_path):
    # an output may name a component output, a state or a component input; its unit is the
    # one that component's descriptor gives that symbol
    path = tmp_path / "units.yaml"
    path.write_text(BLOWDOWN.replace("  T_a: a.T\n", "  T_a: a.T\n  U_a: a.U\n  area: o.u\n"))
    m = edl.Model(path)
    units = m.output_units
    assert list(units) == m.outputs == ["p_a", "p_b", "T_a", "U_a", "area"]
    assert (units["p_a"], units["p_b"], units["T_a"], units["U_a"]) == ("Pa", "Pa", "K", "J")
    o = m.component_descriptor("o")
    assert units["area"] == next(x["unit"] for x in o["inputs"] if x["symbol"] == "u")


def test_inputs_are_set_by_their_index():
    # set_inputs passes each value by the input's index (edl_sim_set_input_at): every
    # value must reach the input of its own name, whatever the order they come in
    m = edl.Model(WE2011)
    assert len(m.inputs) >= 3
    sim = m.simulate(init="given")
    vals = {n: 10.0 + k for k, n in enumerate(reversed(m.inputs))}
    sim.set_inputs(vals)
    assert sim.get_inputs() == vals
    sim.set_inputs({m.inputs[0]: -1.0})
    assert sim.get_inputs() == dict(vals, **{m.inputs[0]: -1.0})


def test_fixed_step_jacobian_refresh_option(blowdown):
    m = edl.Model(blowdown)
    cyc = {"time": [0.0, 1.0], "u_area": [0.6, 0.6]}
    r1 = m.run(cyc, dt_out=0.1, init="given", fixed_step=1e-3)
    r8 = m.run(cyc, dt_out=0.1, init="given", fixed_step=1e-3, jac_refresh_steps=8)
    for c in ("p_a", "p_b"):
        assert np.allclose(r8[c], r1[c], rtol=1e-3, atol=0), c
    sim = m.simulate(init="given", fixed_step=1e-3, jac_refresh_steps=8)
    assert sim.options["jac_refresh_steps"] == 8 and m.simulate().options["jac_refresh_steps"] == 1
    sim.initialize({"u_area": 0.6})
    sim.step(0.1, {"u_area": 0.6})
    assert sim.stats["steps"] == 100 and "fixed_retries" in sim.stats
    with pytest.raises(ValueError, match="jac_refresh_steps"):
        m.simulate(jac_refresh_steps=0)


@pytest.mark.skipif(not WE2011.exists(), reason="we2011 model missing")
def test_we2011_steady_state_and_a_vgt_step():
    m = edl.Model(WE2011)
    sim = m.simulate()
    u = {"n_e": 1500.0, "u_delta": 150.0, "u_egr": 0.0, "u_vgt": 60.0}
    y0 = sim.initialize(u)
    y1 = sim.step(0.5, u)                     # steady: nothing moves
    for k in ("p_im", "p_em", "n_t", "W_c", "M_e"):
        assert y1[k] == pytest.approx(y0[k], rel=1e-6), k
    for _ in range(300):                      # close the VGT: boost and turbo speed rise
        y = sim.step(0.01, dict(u, u_vgt=40.0))
    assert y["p_im"] > y0["p_im"] + 30e3 and y["n_t"] > y0["n_t"]
    assert sim.time == pytest.approx(3.5)


def test_failed_run_keeps_partial_results(caplog):
    reg = edl.Registry(files=[BUILD / "test-plugins" / "fault_nan.so"])
    m = edl.Model.parse("components:\n  f: {plugin: test.fault_nan, tau: 0.5, t_fault: 1.0}\noutputs:\n  y: f.y\n",
                        name="f.yaml", registry=reg)
    with pytest.raises(edl.EdlError) as e:
        m.run({"time": [0.0, 3.0]}, dt_out=0.1, init="given", timeout=20)
    msg = str(e.value)
    assert "component 'f'" in msg and "state 'x'" in msg
    df = e.value.results
    assert len(df) >= 10 and df["time"].iloc[-1] <= 1.0 + 1e-9
    assert np.allclose(df["y"], np.exp(-df["time"] / 0.5), rtol=1e-4)


def test_a_run_can_be_stopped_and_timed_out(blowdown):
    m = edl.Model(blowdown)
    long = {"time": [0.0, 1e7], "u_area": [1.0, 1.0]}       # far too long to finish: 1e10 rows
    with pytest.raises(edl.EdlError, match="timeout") as e:
        m.run(long, dt_out=1e-3, init="given", timeout=0.5)
    assert 0 < e.value.results["time"].iloc[-1] < 1e7
    sim = m.simulate(init="given")
    t = threading.Timer(0.5, sim.stop)
    t.start()
    df = sim.run(long, dt_out=1e-3)                          # stop() from another thread
    t.join()
    assert 0 < df["time"].iloc[-1] < 1e7 and np.all(np.diff(df["time"]) > 0)


def test_bad_cycles(blowdown):
    m = edl.Model(blowdown)
    with pytest.raises(ValueError, match="'time'"):
        m.run({"t": [0, 1], "u_area": [1, 1]})
    with pytest.raises(ValueError, match="non-finite"):
        m.run({"time": [0, 1], "u_area": [1, float("nan")]})
    with pytest.raises(edl.EdlError, match="missing column 'u_area'"):
        m.run({"time": [0, 1], "other": [1, 1]})
    with pytest.raises(edl.EdlError, match="not increasing"):
        m.run({"time": [0, 2, 1], "u_area": [1, 1, 1]})


# ---- plots ---------------------------------------------------------------------------------------------------------
def test_plots_are_written(blowdown, tmp_path):
    df = edl.Model(blowdown).run({"time": [0, 2], "u_area": [1, 1]}, dt_out=0.1, init="given")
    fig = edl.plot.plot_results(df, ["p_a", "p_b"], units={"p_a": "Pa"}, title="blow-down")
    assert [a.get_ylabel() for a in fig.axes] == ["p_a [Pa]", "p_b"]
    line = fig.axes[0].get_lines()[0]
    assert np.allclose(line.get_ydata(), df["p_a"])
    fig.savefig(tmp_path / "r.png")
    fig2 = edl.plot.plot_compare({"A": df, "B": df.assign(p_a=df.p_a * 0.9)}, "p_a")
    fig2.savefig(tmp_path / "c.png")
    timing = pd.DataFrame({"nominal_ms": [10, 500], "median_ms": [10.01, 499.9], "jitter_ms": [0.2, 0.3]},
                          index=["EEC1", "IC1"])
    edl.plot.plot_timing(timing).savefig(tmp_path / "t.png")
    for f in ("r.png", "c.png", "t.png"):
        assert (tmp_path / f).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(KeyError, match="nope"):
        edl.plot.plot_results(df, ["nope"])
