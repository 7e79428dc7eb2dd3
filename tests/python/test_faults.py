"""Numerical and plugin faults (issue 9): a component that returns NaN or
Inf, a positive state driven negative, a solver that cannot converge.  Each
run must stop with one message naming the time, the component and the
state, exit non-zero (4: solver failure) and keep the results up to the
failure as a valid CSV.  Plugins that cannot be loaded are refused with one
line naming the file, and loading goes on.

The fault plugins are tests/plugins/fault_*.c (built into build/test-plugins).
Cases marked xfail document core bugs not fixed yet (docs/reliability.md);
they are not strict, so a fix shows as XPASS: then drop the marker."""
import csv
import math
import os
import re
import subprocess

import pytest

from conftest import BUILD, ROOT, run_tool

TEST_PLUGINS = {"EDL_PLUGIN_PATH": str(BUILD / "test-plugins")}
TAU, T_FAULT = 0.5, 1.0


def fault_model(tmp_path, plugin, **params):
    params = {"tau": TAU, "t_fault": T_FAULT, **params}
    extra = ", ".join(f"{k}: {v}" for k, v in params.items())
    p = tmp_path / "f.yaml"
    p.write_text(f"components:\n  f: {{plugin: test.{plugin}, {extra}}}\n"
                 f"outputs:\n  y: f.y\n")
    return p


def read_valid_csv(path, ncols):
    """The results file is a valid CSV: a header, then complete numeric rows
    with strictly increasing time, every line ending in a newline."""
    raw = path.read_bytes()
    assert raw.endswith(b"\n"), "last line truncated"
    assert b"\0" not in raw
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    assert rows and rows[0][0] == "time" and len(rows[0]) == ncols
    data = []
    for r in rows[1:]:
        assert len(r) == ncols, f"incomplete row {r}"
        v = [float(c) for c in r]
        assert all(math.isfinite(c) for c in v), r
        data.append(v)
    t = [r[0] for r in data]
    assert all(b > a for a, b in zip(t, t[1:])), "time not increasing"
    return rows[0], data


def run_fault(tmp_path, model, *opts, timeout=10):
    cyc = tmp_path / "c.csv"
    cyc.write_text("time\n0\n3\n")
    out = tmp_path / "o.csv"
    p = run_tool("edl-run", model, "--cycle", cyc, "--out", out, "--dt-out", 0.1, "--init-given",
                 *opts, env=TEST_PLUGINS, timeout=timeout)
    return p, out


def error_lines(stderr):
    return [l for l in stderr.splitlines() if "refused" not in l and l.strip()]


def assert_named(stderr, state):
    """One 'edl: error:' line with time, component and state, plus the
    tool's closing line."""
    errs = [l for l in error_lines(stderr) if l.startswith("edl: error:")]
    assert len(errs) == 1, stderr
    m = re.search(r"t = ([0-9.e+-]+) s", errs[0])
    assert m, errs[0]
    assert "component 'f'" in errs[0], errs[0]
    assert f"state '{state}'" in errs[0], errs[0]
    assert "results up to there are in" in stderr
    return float(m.group(1))


def assert_partial(out, t_fail):
    _, rows = read_valid_csv(out, 2)
    assert len(rows) >= 10 and rows[0][0] == 0.0
    assert rows[-1][0] <= t_fail + 1e-9
    for t, y in rows:
        if t < T_FAULT - 1e-9:  # before the fault the results are right: y = exp(-t/tau)
            assert y == pytest.approx(math.exp(-t / TAU), rel=2e-3)
    return rows


# ---- NaN / Inf --------------------------------------------------------------
@pytest.mark.parametrize("plugin, params", [
    ("fault_nan", {}),
    ("fault_inf", {"mode": 0}),
], ids=["nan", "inf"])
@pytest.mark.parametrize("solver", [(), ("--fixed-step", "0.01"), ("--fixed-step", "0.01", "--jac-async-steps", "4")],
                         ids=["cvode", "fixed", "fixed_async"])
def test_non_finite_derivative_is_named(tmp_path, plugin, params, solver):
    p, out = run_fault(tmp_path, fault_model(tmp_path, plugin, **params), *solver)
    assert p.returncode == 4, p.stderr
    t = assert_named(p.stderr, "x")
    assert t == pytest.approx(T_FAULT, abs=0.02)
    assert "not finite" in p.stderr
    assert_partial(out, t)


def test_non_finite_output_is_refused_row_by_row(tmp_path):
    """An output (not a state) turning Inf: the row is not written, the run
    stops naming the column; the rows before stay valid."""
    p, out = run_fault(tmp_path, fault_model(tmp_path, "fault_inf", mode=1))
    assert p.returncode == 4, p.stderr
    assert "column 'y' is not finite" in p.stderr
    m = re.search(r"run failed at t = ([0-9.e+-]+) s", p.stderr)
    assert m
    rows = assert_partial(out, float(m.group(1)))
    assert rows[-1][0] == pytest.approx(T_FAULT)


# ---- a positive state driven negative ---------------------------------------
def test_negative_state_is_named_cvode(tmp_path):
    p, out = run_fault(tmp_path, fault_model(tmp_path, "fault_negative", rate=2.0))
    assert p.returncode == 4, p.stderr
    t = assert_named(p.stderr, "m")
    assert "below zero" in p.stderr
    assert T_FAULT < t < T_FAULT + math.exp(-T_FAULT / TAU) / 2.0 + 0.05
    assert_partial(out, t)


@pytest.mark.parametrize("solver", [(), ("--jac-async-steps", "4")], ids=["fixed", "fixed_async"])
def test_negative_state_is_named_fixed_step(tmp_path, solver):
    """Also with the matrix made on the worker: the step that fails is retaken with a fresh
    matrix on the stepping thread, then named; the worker ends with the simulation."""
    p, out = run_fault(tmp_path, fault_model(tmp_path, "fault_negative", rate=2.0), "--fixed-step", "0.01", *solver)
    assert p.returncode == 4, p.stderr
    t = assert_named(p.stderr, "m")
    rows = assert_partial(out, t)
    assert min(y for _, y in rows) >= 0


# ---- a solver that cannot converge ------------------------------------------
def test_solver_that_cannot_converge_is_named(tmp_path):
    """Derivative chaotic in x after t_fault: Newton never settles."""
    p, out = run_fault(tmp_path, fault_model(tmp_path, "fault_stiff_fail", mode=1))
    assert p.returncode == 4, p.stderr
    t = assert_named(p.stderr, "x")
    assert "CV_CONV_FAILURE" in p.stderr or "CV_ERR_FAILURE" in p.stderr
    assert t >= T_FAULT
    assert_partial(out, t)


@pytest.mark.parametrize("plugin, params, state", [
    ("fault_stiff_fail", {"mode": 0}, "x"),   # chaotic in t: only t + h == t passes the error test
    ("fault_nan", {"t_fault": 1.05}, "x"),    # NaN from a time between two output/stop times:
    ("fault_inf", {"t_fault": 1.05}, "x"),    # CVODE creeps up to it with ever smaller steps
], ids=["chaos_t", "nan_between_stops", "inf_between_stops"])
def test_solver_whose_step_collapses_stops(tmp_path, plugin, params, state):
    """A bounded run must stop by itself (the core's step floor); here it is
    killed after 3 s.  (Before the floor, these ran for ever.)"""
    try:
        p, out = run_fault(tmp_path, fault_model(tmp_path, plugin, **params), timeout=3)
    except subprocess.TimeoutExpired:
        pytest.fail("edl-run still running after 3 s")
    assert p.returncode == 4, p.stderr
    t = assert_named(p.stderr, state)
    assert_partial(out, t)


def test_discard_then_success_keeps_going(tmp_path):
    """DISCARD is recoverable: retried with a smaller step (stats count it)."""
    stats = tmp_path / "s.json"
    p, out = run_fault(tmp_path, fault_model(tmp_path, "fault_discard"), "--stats-json", stats)
    assert p.returncode == 0, p.stderr
    import json
    assert json.loads(stats.read_text())["discards"] >= 1
    _, rows = read_valid_csv(out, 2)
    assert rows[-1][0] == pytest.approx(3.0)


# ---- plugin faults --------------------------------------------------------------
GOOD = "docs/examples/first_order_lag.c"
BAD_PLUGINS = {
    # dlopen fails: a symbol no library provides (resolved at load, RTLD_NOW)
    "undefined_symbol": ("""#include "edl/plugin.h"
extern int edl_no_such_variable;
int edl_no_such_function(void);
EDL_EXPORT int touch(void) { return edl_no_such_variable + edl_no_such_function(); }
""", "undefined symbol: edl_no_such_"),
    "null_descriptor": ("""#include "edl/plugin.h"
static uint32_t n(void) { return 1; }
static const edl_component_desc *g(uint32_t i) { return NULL; }
EDL_EXPORT const edl_plugin_entry_t edl_plugin_entry = {EDL_ABI_MAJOR, EDL_ABI_MINOR,
    sizeof(edl_plugin_entry_t), "null_descriptor", n, g};
""", "NULL component descriptor"),
    "short_entry": ("""#include "edl/plugin.h"
EDL_EXPORT const edl_plugin_entry_t edl_plugin_entry = {EDL_ABI_MAJOR, EDL_ABI_MINOR, 8,
    "short_entry", 0, 0};
""", "malformed plugin entry"),
    "no_derivatives": ("""#include "edl/plugin.h"
static edl_status su(void *s, const edl_host_t *h, void *c, const double *r, const char *const *t) { return EDL_OK; }
static edl_status out(void *s, const edl_eval *e) { return EDL_OK; }
static const edl_state_desc st[] = {{"x", "-", 1.0, 0, ""}};
static const edl_component_desc d = {sizeof(edl_component_desc), "bad.no_derivatives", "1", "",
    0, 8, 0, 0, 0, 0, 1, st, 0, 0, 0, 0, su, 0, out, 0, 0, 0, 0};
static const edl_component_desc *all[] = {&d};
EDL_DECLARE_PLUGIN("no_derivatives", all);
""", "has states but no initial_state/derivatives"),
    "zero_nominal": ("""#include "edl/plugin.h"
static edl_status su(void *s, const edl_host_t *h, void *c, const double *r, const char *const *t) { return EDL_OK; }
static edl_status in(void *s, double *x, double *n) { return EDL_OK; }
static edl_status out(void *s, const edl_eval *e) { return EDL_OK; }
static const edl_state_desc st[] = {{"x", "-", 0.0, 0, ""}};
static const edl_component_desc d = {sizeof(edl_component_desc), "bad.zero_nominal", "1", "",
    0, 8, 0, 0, 0, 0, 1, st, 0, 0, 0, 0, su, in, out, out, 0, 0, 0};
static const edl_component_desc *all[] = {&d};
EDL_DECLARE_PLUGIN("zero_nominal", all);
""", "state 'x' nominal must be > 0"),
    "old_descriptor": ("""#include "edl/plugin.h"
static edl_status su(void *s, const edl_host_t *h, void *c, const double *r, const char *const *t) { return EDL_OK; }
static edl_status out(void *s, const edl_eval *e) { return EDL_OK; }
static const edl_component_desc d = {16, "bad.old_descriptor", "1", "", 0, 8, 0, 0, 0, 0, 0, 0,
    0, 0, 0, 0, su, 0, out, 0, 0, 0, 0};
static const edl_component_desc *all[] = {&d};
EDL_DECLARE_PLUGIN("old_descriptor", all);
""", "component descriptor struct_size 16 <"),
    "dup_component": ("""#include "edl/plugin.h"
static edl_status su(void *s, const edl_host_t *h, void *c, const double *r, const char *const *t) { return EDL_OK; }
static edl_status out(void *s, const edl_eval *e) { return EDL_OK; }
static const edl_component_desc d = {sizeof(edl_component_desc), "bad.twice", "1", "", 0, 8, 0, 0,
    0, 0, 0, 0, 0, 0, 0, 0, su, 0, out, 0, 0, 0, 0};
static const edl_component_desc *all[] = {&d, &d};
EDL_DECLARE_PLUGIN("dup_component", all);
""", "duplicate component id 'bad.twice'"),
}


@pytest.fixture(scope="module")
def bad_plugin_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("plugins")
    cc = ["cc", "-std=c99", "-shared", "-fPIC", "-I", str(ROOT / "libedl/include")]
    for name, (src, _) in BAD_PLUGINS.items():
        (d / f"{name}.c").write_text(src)
        subprocess.run(cc + [str(d / f"{name}.c"), "-o", str(d / f"{name}.so")], check=True)
    (d / "not_elf.so").write_text("this is not a shared object\n" * 10)
    (d / "empty.so").write_bytes(b"")
    subprocess.run(cc + [str(ROOT / GOOD), "-o", str(d / "zz_good.so")], check=True)
    return d


@pytest.mark.parametrize("name", sorted(BAD_PLUGINS) + ["not_elf", "empty"])
def test_bad_plugin_refused_with_one_line(bad_plugin_dir, name):
    p = run_tool("edl-inspect", "--list", env={"EDL_PLUGIN_PATH": str(bad_plugin_dir)})
    lines = [l for l in p.stderr.splitlines() if f"/{name}.so" in l]
    assert len(lines) == 1, p.stderr
    assert lines[0].startswith("edl: error: plugin ") and "refused: " in lines[0]
    needle = BAD_PLUGINS[name][1] if name in BAD_PLUGINS else ("invalid ELF header" if name == "not_elf"
                                                                else "file too short")
    assert needle in lines[0], lines[0]
    assert "example.lag" in p.stdout  # loading went on


def test_run_goes_on_beside_refused_plugins(bad_plugin_dir, tmp_path):
    model = tmp_path / "lag.yaml"
    model.write_text("components:\n  l: {plugin: example.lag, T: 0.2}\ninputs:\n  u: l.u\n"
                     "outputs:\n  y: l.y_out\n")
    cyc = tmp_path / "c.csv"
    cyc.write_text("time,u\n0,1\n1,1\n")
    out = tmp_path / "o.csv"
    p = run_tool("edl-run", model, "--cycle", cyc, "--out", out, "--init-given",
                 env={"EDL_PLUGIN_PATH": str(bad_plugin_dir)})
    assert p.returncode == 0, p.stderr
    assert p.stderr.count("refused") == len(BAD_PLUGINS) + 2
    read_valid_csv(out, 2)


def test_model_naming_a_refused_plugin_fails_clearly(bad_plugin_dir, tmp_path):
    model = tmp_path / "bad.yaml"
    model.write_text("components:\n  z: {plugin: bad.zero_nominal}\noutputs:\n  y: z.x\n")
    cyc = tmp_path / "c.csv"
    cyc.write_text("time\n0\n1\n")
    p = run_tool("edl-run", model, "--cycle", cyc, "--out", tmp_path / "o.csv", "--init-given",
                 env={"EDL_PLUGIN_PATH": str(bad_plugin_dir)})
    assert p.returncode == 1
    assert "bad.yaml:2:" in p.stderr and "unknown plugin 'bad.zero_nominal'" in p.stderr


def test_message_stays_one_line_with_newline_in_a_name(tmp_path):
    model = tmp_path / "n.yaml"
    model.write_text('components:\n  a: {plugin: "edl.vol\\nume"}\n')
    cyc = tmp_path / "c.csv"
    cyc.write_text("time\n0\n1\n")
    p = run_tool("edl-run", model, "--cycle", cyc, "--out", tmp_path / "o.csv", "--init-given")
    assert p.returncode == 1
    lines = [l for l in p.stderr.splitlines() if l.strip()]
    assert len(lines) == 1 and "unknown plugin" in lines[0], p.stderr


# ---- the CAN frame decoder: fuzz regressions and a short bounded fuzz run ------
def test_can_fuzz_regressions_and_short_run(tmp_path):
    import sys
    script = ROOT / "tests/fuzz/fuzz_can.py"
    env = dict(os.environ, EDL_BUILD=str(BUILD))
    p = subprocess.run([sys.executable, str(script), "--replay", str(ROOT / "tests/fuzz-regressions/can")],
                       capture_output=True, text=True, timeout=120, env=env)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "0 failed" in p.stdout
    p = subprocess.run([sys.executable, str(script), "--engine", "random", "--seconds", "5", "--runs", "1500",
                        "--artifacts", str(tmp_path)], capture_output=True, text=True, timeout=120, env=env)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "crashes=0" in p.stdout
