"""edl-fit: static calibration recovers known parameters, maps and tables from
noisy synthetic measurements; its outputs load where they are meant to (the
table CSV through the core's edl_table_load, the parameter snippet in a model
run by edl-run); bad input gets one clear line and a non-zero exit."""
import csv
import ctypes
import json
import re

import numpy as np
import pytest

from conftest import BUILD, run_tool

R_AIR = 287.0


def write_csv(path, names, cols):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(names)
        for row in zip(*cols):
            w.writerow([repr(float(v)) for v in row])
    return path


def snippet_values(path):
    """name -> value of the numeric entries of a YAML snippet written by edl-fit."""
    out = {}
    for line in path.read_text().splitlines():
        m = re.match(r"^\s+(\w+):\s*([-+0-9.eE]+)\s*(#.*)?$", line)
        if m:
            out[m.group(1)] = float(m.group(2))
    return out


def param_csv(path):
    with open(path, newline="") as f:
        rows = [r for r in csv.reader(f) if r and not r[0].startswith("#")]
    assert rows[0] == ["name", "value", "unit", "description"]
    return {r[0]: float(r[1]) for r in rows[1:]}


# ---- the core's table loader, through ctypes -------------------------------------------
class _Table:
    def __init__(self):
        lib = ctypes.CDLL(str(BUILD / "lib" / "libedl.so"))
        lib.edl_table_load.restype = ctypes.c_void_p
        lib.edl_table_load.argtypes = [ctypes.c_char_p, ctypes.c_void_p]
        for fn in ("edl_table_dims", "edl_table_nx", "edl_table_ny"):
            getattr(lib, fn).argtypes = [ctypes.c_void_p]
            getattr(lib, fn).restype = ctypes.c_int
        for fn in ("edl_table_x", "edl_table_y", "edl_table_z"):
            getattr(lib, fn).argtypes = [ctypes.c_void_p]
            getattr(lib, fn).restype = ctypes.POINTER(ctypes.c_double)
        lib.edl_table_eval1.argtypes = [ctypes.c_void_p, ctypes.c_double]
        lib.edl_table_eval1.restype = ctypes.c_double
        lib.edl_table_eval2.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double]
        lib.edl_table_eval2.restype = ctypes.c_double
        lib.edl_table_free.argtypes = [ctypes.c_void_p]
        self.lib = lib

    def load(self, path):
        """(x, y or None, z as array, eval function) of a table file."""
        lib = self.lib
        t = lib.edl_table_load(str(path).encode(), None)
        assert t, f"edl_table_load refused {path}"
        nx, ny, dims = lib.edl_table_nx(t), lib.edl_table_ny(t), lib.edl_table_dims(t)
        x = np.array(lib.edl_table_x(t)[:nx])
        if dims == 1:
            z = np.array(lib.edl_table_z(t)[:nx])
            y = None
            ev = [lib.edl_table_eval1(t, float(v)) for v in x]
        else:
            y = np.array(lib.edl_table_y(t)[:ny])
            z = np.array(lib.edl_table_z(t)[:nx * ny]).reshape(nx, ny)
            ev = [[lib.edl_table_eval2(t, float(a), float(b)) for b in y] for a in x]
        lib.edl_table_free(t)
        return x, y, z, np.array(ev)


@pytest.fixture(scope="module")
def table():
    return _Table()


# ---- restriction -------------------------------------------------------------------
F_TRUE, N_TRUE, AREA = 0.62, 1.85, 2.0e-3


def restriction_data(tmp_path, m=50, seed=11, noise=0.01):
    rng = np.random.default_rng(seed)
    W = np.linspace(0.03, 0.6, m)
    p = rng.uniform(1.05e5, 2.5e5, m)
    T = rng.uniform(290.0, 420.0, m)
    rho = p / (R_AIR * T)
    v = W / (rho * AREA)
    dp = F_TRUE * rho / 2 * v ** N_TRUE * (1 + noise * rng.standard_normal(m))
    return write_csv(tmp_path / "restriction.csv", ["dp", "W", "p", "T"], [dp, W, p, T])


def test_restriction_recovers_f_and_n(tmp_path):
    data = restriction_data(tmp_path)
    out = tmp_path / "pipe.yaml"
    p = run_tool("edl-fit", "restriction", data, "--out", out, "--area", AREA, "--component", "egr_pipe",
                 check=True)
    # the fit and its statistics are printed
    for needle in ("linear start", "Levenberg-Marquardt", "f = ", "n = ", "+-", "RMS", "max", "R^2"):
        assert needle in p.stdout, p.stdout
    f = float(re.search(r"^\s+f = ([-0-9.e+]+) \+-", p.stdout, re.M).group(1))
    n = float(re.search(r"^\s+n = ([-0-9.e+]+) \+-", p.stdout, re.M).group(1))
    assert abs(f / F_TRUE - 1) < 0.01 and abs(n / N_TRUE - 1) < 0.01, (f, n)
    # written in edl.pipe's names; with L = d the pipe's f is the lumped coefficient
    text = out.read_text()
    assert "  egr_pipe:\n    plugin: edl.pipe\n" in text
    vals = snippet_values(out)
    assert set(vals) == {"f", "n", "A", "d", "L"}
    assert vals["f"] * vals["L"] / vals["d"] == pytest.approx(f, rel=1e-5)  # printed to 6 digits
    assert vals["n"] == pytest.approx(n, rel=1e-5) and vals["A"] == pytest.approx(AREA)


def test_restriction_parameters_drive_the_pipe_plugin(tmp_path):
    """The snippet pasted into a model file: edl.pipe then follows the fitted law."""
    data = restriction_data(tmp_path)
    out = tmp_path / "pipe.yaml"
    run_tool("edl-fit", "restriction", data, "--out", out, "--area", AREA, "--L", 0.8, "--d", 0.04,
             "--quiet", check=True)
    vals = snippet_values(out)
    assert vals["L"] == 0.8 and vals["d"] == 0.04
    f_fit, n_fit = vals["f"] * 0.8 / 0.04, vals["n"]
    model = tmp_path / "m.yaml"
    model.write_text(out.read_text() + (
        "  up: {plugin: edl.ambient, p: 2.0e5, T: 350}\n"
        "  down: {plugin: edl.ambient, p: 1.0e5, T: 300}\n"
        "connections:\n  - [up.port, pipe.a]\n  - [pipe.b, down.port]\n"
        "inputs:\n  p_up: up.p_set\noutputs:\n  W: pipe.W\n  dp: pipe.dp\n"))
    cyc = tmp_path / "c.csv"
    cyc.write_text("time,p_up\n0,1.2e5\n1,2.4e5\n")
    res = tmp_path / "o.csv"
    run_tool("edl-run", model, "--cycle", cyc, "--out", res, "--dt-out", 0.25, "--init-given", "--quiet",
             check=True)
    d = np.loadtxt(res, delimiter=",", skiprows=1)
    t, W, dp = d[:, 0], d[:, 1], d[:, 2]
    rho = (1.2e5 + 1.2e5 * t) / (R_AIR * 350)  # the medium's R of air differs from 287 by < 0.1 %
    v = W / (rho * AREA)
    np.testing.assert_allclose(f_fit * rho / 2 * v ** n_fit, dp, rtol=3e-3)


@pytest.mark.parametrize("kind, extra, plugin, names", [
    ("valve", [], "edl.valve.measured", {"zeta", "n", "A"}),
    ("hx_channel", ["--side", "cold"], "edl.hx.eps_map", {"f_cold", "n_cold", "A_cold"}),
])
def test_restriction_kinds_write_the_component_names(tmp_path, kind, extra, plugin, names):
    data = restriction_data(tmp_path)
    out = tmp_path / "params.csv"
    run_tool("edl-fit", "restriction", data, "--out", out, "--area", AREA, "--kind", kind, *extra,
             "--quiet", check=True)
    vals = param_csv(out)
    assert set(vals) == names
    text = out.read_text()
    assert f"plugin {plugin}" in text
    desc = json.loads(run_tool("edl-inspect", plugin, check=True).stdout)[0]
    symbols = {p["symbol"]: p for p in desc["parameters"]}
    for k, v in vals.items():
        assert symbols[k]["min"] <= v <= symbols[k]["max"]
    if kind == "hx_channel":
        assert "friction_cold: power_law" in text
        assert vals["f_cold"] == pytest.approx(F_TRUE, rel=0.01)
    else:
        assert vals["zeta"] == pytest.approx(F_TRUE, rel=0.01)


# ---- surface -----------------------------------------------------------------------
def eta(x, y):
    return 0.8 + 0.1 * np.sin(x / 500) + 0.05 * (y / 100) ** 2


def surface_data(tmp_path, seed=5, noise=0.001, k=2, xr=(800, 2000), yr=(20, 200), cells=(12, 9),
                 hole=None):
    """Scattered samples, stratified: k x k jittered points in every grid cell."""
    rng = np.random.default_rng(seed)
    gx = np.linspace(*xr, cells[0] * k + 1)
    gy = np.linspace(*yr, cells[1] * k + 1)
    X, Y = np.meshgrid(gx[:-1], gy[:-1], indexing="ij")
    x = (X + rng.uniform(0, 1, X.shape) * (gx[1] - gx[0])).ravel()
    y = (Y + rng.uniform(0, 1, Y.shape) * (gy[1] - gy[0])).ravel()
    if hole:
        keep = ~((x > hole[0]) & (x < hole[1]) & (y > hole[2]) & (y < hole[3]))
        x, y = x[keep], y[keep]
    z = eta(x, y) + noise * rng.standard_normal(x.size)
    return write_csv(tmp_path / "map_points.csv", ["n_e", "u_delta", "eta"], [x, y, z])


def test_surface_reproduces_known_surface(tmp_path, table):
    data = surface_data(tmp_path)  # 432 points, noise 0.27 % of the range
    out = tmp_path / "eta.csv"
    p = run_tool("edl-fit", "surface", data, "--x", "n_e", "--y", "u_delta", "--z", "eta",
                 "--xgrid", "800:2000:13", "--ygrid", "20:200:10", "--out", out, check=True)
    m = re.search(r"smoothness ([0-9.e+-]+) \(cross-validated\), CV RMS ([0-9.e+-]+)", p.stdout)
    assert m, p.stdout
    assert 1e-3 < float(m.group(1)) < 1e3 and float(m.group(2)) < 0.003
    assert "SPQR" in p.stdout
    x, y, z, ev = table.load(out)  # as the plugins load it
    np.testing.assert_allclose(x, np.linspace(800, 2000, 13))
    np.testing.assert_allclose(y, np.linspace(20, 200, 10))
    np.testing.assert_allclose(ev, z)
    X, Y = np.meshgrid(x, y, indexing="ij")
    truth = eta(X, Y)
    err = np.abs(z - truth).max() / (truth.max() - truth.min())
    assert err < 0.01, f"max error {100 * err:.2f} % of the range"
    assert "# extrapolation: clamp" in out.read_text()


def test_surface_given_smoothness_and_laplacian(tmp_path, table):
    data = surface_data(tmp_path)
    out = tmp_path / "eta.csv"
    p = run_tool("edl-fit", "surface", data, "--x", "n_e", "--y", "u_delta", "--z", "eta",
                 "--xgrid", "800,900,1000,1200,1400,1600,1800,2000", "--ygrid", "20:200:7",
                 "--smoothness", 0.5, "--regularizer", "laplacian", "--extrapolation", "linear",
                 "--out", out, check=True)
    assert "smoothness 0.5 (given)" in p.stdout and "laplacian" in p.stdout
    x, y, z, _ = table.load(out)
    X, Y = np.meshgrid(x, y, indexing="ij")
    truth = eta(X, Y)
    assert np.abs(z - truth).max() / (truth.max() - truth.min()) < 0.03


@pytest.mark.parametrize("args, hole, needle", [
    (["--xgrid", "800:2600:19", "--ygrid", "20:200:10"], None,
     "no data support for n_e in [2000, 2600]: the grid reaches beyond the data"),
    (["--xgrid", "600:2000:15", "--ygrid", "20:200:10"], None,
     "no data support for n_e in [600, 800]"),
    (["--xgrid", "800:2000:25", "--ygrid", "20:200:19"], (1250, 1750, 70, 170),
     # a hole of 10 x 10 cells: the 4 x 4 cells more than 3 cells from the data
     "no data support for n_e in [1400, 1600], u_delta in [100, 140]: 16 grid cells"),
])
def test_surface_refuses_grid_without_data(tmp_path, args, hole, needle):
    data = surface_data(tmp_path, hole=hole)
    out = tmp_path / "eta.csv"
    p = run_tool("edl-fit", "surface", data, "--x", "n_e", "--y", "u_delta", "--z", "eta", *args,
                 "--out", out)
    assert p.returncode == 1
    errors = [l for l in p.stderr.splitlines() if "warning" not in l]
    assert len(errors) == 1 and needle in errors[0], p.stderr
    assert not out.exists()


# ---- 1-D table ----------------------------------------------------------------------
def test_table_reproduces_known_curve(tmp_path, table):
    rng = np.random.default_rng(3)
    u = np.sort(rng.uniform(0, 1, 120))
    u[0], u[-1] = 0.0, 1.0
    phi = 1 - np.cos(u * np.pi / 2) + 0.003 * rng.standard_normal(u.size)
    data = write_csv(tmp_path / "throttle.csv", ["u", "phi"], [u, phi])
    out = tmp_path / "phi.csv"
    p = run_tool("edl-fit", "table", data, "--x", "u", "--y", "phi", "--grid", "0:1:21", "--out", out,
                 check=True)
    assert "cross-validated" in p.stdout
    x, y, z, ev = table.load(out)
    assert y is None
    np.testing.assert_allclose(ev, z)
    truth = 1 - np.cos(x * np.pi / 2)
    assert np.abs(z - truth).max() < 0.01  # range is 1


# ---- emissions ----------------------------------------------------------------------
SIGNALS = ["u_delta", "phi_inj", "theta_needle", "x_CO2_im", "lambda_inv", "n_e"]
SCALE = {"u_delta": 220, "phi_inj": 8, "theta_needle": 40, "x_CO2_im": 0.05, "lambda_inv": 1, "n_e": 2000}


def emission_data(tmp_path, noise, seed=7, duration=1200.0, dt=0.1):
    """Transient signals of a drive cycle (filtered random walks with the
    couplings of a diesel: needle duration and 1/lambda follow the fuel), NOx
    and soot from a known theta."""
    rng = np.random.default_rng(seed)
    t = np.arange(0, duration, dt)
    N = t.size

    def walk(lo, hi, tau):
        w = rng.standard_normal(N)
        y = np.zeros(N)
        a = dt / tau
        for i in range(1, N):
            y[i] = y[i - 1] + a * (3 * w[i] - y[i - 1])
        y = (y - y.min()) / (y.max() - y.min())
        return lo + (hi - lo) * y

    s = {"n_e": walk(600, 2000, 8), "u_delta": walk(10, 220, 3), "phi_inj": walk(-4, 8, 10)}
    s["theta_needle"] = 5 + 0.12 * s["u_delta"] + walk(0, 6, 5)
    s["x_CO2_im"] = walk(0, 0.05, 12)
    s["lambda_inv"] = np.clip(0.25 + 0.0022 * s["u_delta"] + walk(-0.05, 0.05, 4), 0.1, 0.95)
    a_nox = {"u_delta": (600, -200, 80), "phi_inj": (150, 40, -10), "theta_needle": (100, -30, 20),
             "x_CO2_im": (-300, -100, 50), "lambda_inv": (400, -200, 100), "n_e": (200, -80, 30)}
    a_soot = {"u_delta": (5, 3, 1), "phi_inj": (-2, 1, 0.5), "theta_needle": (3, -1, 0.5),
              "x_CO2_im": (4, 2, 1), "lambda_inv": (-6, 10, 8), "n_e": (-3, 1, 0.4)}

    def theta(a, c0):
        return np.array([c0] + [a[k][p] / SCALE[k] ** (p + 1) for k in SIGNALS for p in range(3)])

    th_nox, th_soot = theta(a_nox, 200.0), theta(a_soot, 2.0)
    Phi = np.column_stack([np.ones(N)] + [s[k] ** p for k in SIGNALS for p in (1, 2, 3)])
    nox, soot = Phi @ th_nox, Phi @ th_soot
    nox = nox + noise * nox.std() * rng.standard_normal(N)
    soot = soot + noise * soot.std() * rng.standard_normal(N)
    path = write_csv(tmp_path / "transient.csv", ["time"] + SIGNALS + ["NOx_ppm", "soot_mg_m3"],
                     [t] + [s[k] for k in SIGNALS] + [nox, soot])
    return path, th_nox, th_soot


def test_emissions_recover_known_theta(tmp_path):
    data, th_nox, th_soot = emission_data(tmp_path, noise=0.0)
    out = tmp_path / "theta.csv"
    run_tool("edl-fit", "emissions", data, "--out", out, "--quiet", check=True)
    vals = param_csv(out)
    assert len(vals) == 38
    got_nox = np.array([vals[f"theta_NOx_{k}"] for k in range(19)])
    got_soot = np.array([vals[f"theta_soot_{k}"] for k in range(19)])
    np.testing.assert_allclose(got_nox, th_nox, rtol=1e-6)
    np.testing.assert_allclose(got_soot, th_soot, rtol=1e-6)


def test_emissions_validate_on_noisy_transient(tmp_path):
    data, _, _ = emission_data(tmp_path, noise=0.1)  # noise 10 % of each signal's spread
    out = tmp_path / "theta.yaml"
    p = run_tool("edl-fit", "emissions", data, "--out", out, "--component", "emis", "--calib", 600,
                 check=True)
    assert "(6000 points)" in p.stdout
    val = [float(v) for v in re.findall(r"validation:\s+R\^2 = ([0-9.]+), NRMSE = ([0-9.]+)", p.stdout)
           for v in v[:1]]
    nrmse = [float(v[1]) for v in re.findall(r"validation:\s+R\^2 = ([0-9.]+), NRMSE = ([0-9.]+)", p.stdout)]
    assert len(val) == 2 and min(val) >= 0.95, p.stdout
    assert max(nrmse) < 0.05
    text = out.read_text()
    assert "  emis:\n    plugin: edl.emission.regression\n" in text
    assert set(snippet_values(out)) == {f"theta_{o}_{k}" for o in ("NOx", "soot") for k in range(19)}


# ---- figures -----------------------------------------------------------------------
def test_figures_are_written(tmp_path):
    png = b"\x89PNG\r\n\x1a\n"
    data = surface_data(tmp_path)
    fig = tmp_path / "surface.png"
    run_tool("edl-fit", "surface", data, "--x", "n_e", "--y", "u_delta", "--z", "eta", "--xgrid",
             "800:2000:13", "--ygrid", "20:200:10", "--smoothness", 1, "--out", tmp_path / "m.csv",
             "--figure", fig, "--quiet", check=True)
    assert fig.read_bytes()[:8] == png
    data = restriction_data(tmp_path)
    fig = tmp_path / "flow.png"
    pts = tmp_path / "points.csv"
    run_tool("edl-fit", "restriction", data, "--out", tmp_path / "p.csv", "--area", AREA, "--figure",
             fig, "--points", pts, "--quiet", check=True)
    assert fig.read_bytes()[:8] == png
    head = pts.read_text().splitlines()[0]
    assert head == "W,dp,dp_fit,rho,v"
    # the plot script also runs on its own on the CSV outputs
    fig2 = tmp_path / "flow2.png"
    run_tool("edl-fit-plot", "restriction", "--points", pts, "--out", fig2, check=True)
    assert fig2.read_bytes()[:8] == png


# ---- bad input ----------------------------------------------------------------------
@pytest.mark.parametrize("cmd, content, extra, needle", [
    ("restriction", "dp,p,T\n100,1e5,300\n200,1e5,300\n300,1e5,300\n", ["--area", "1e-3"],
     "missing column 'W'"),
    ("restriction", "dp,W,rho\n100,0.1,1.2\n400,0.2,1.2\n", ["--area", "1e-3"],
     "2 points for 2 parameters (f, n): need at least 3"),
    ("restriction", "dp,W,rho\n100,0.1,1.2\n-400,0.2,1.2\n900,0.3,1.2\n", ["--area", "1e-3"],
     ":3: dp = -400, W = 0.2: both must be non-zero and of the same sign"),
    ("restriction", "dp,W,rho\n100,0.1,1.2\n400,0.2,1.2\n900,0.3,1.2\n", [],
     "no flow area"),
    ("restriction", "dp,W,rho\n100,0.1,1.2\n101,0.1,1.2\n99,0.1,1.2\n", ["--area", "1e-3"],
     "all points have the same velocity"),
    ("surface", "a,b,c\n1,2,3\n", ["--x", "a", "--y", "b", "--z", "eta", "--xgrid", "0:1:3",
                                   "--ygrid", "0:1:3"], "missing column 'eta'"),
    ("surface", "a,b,c\n1,2,3\n", ["--x", "a", "--y", "b", "--z", "c", "--xgrid", "0:1",
                                   "--ygrid", "0:1:3"], "--xgrid: expected a:b:n or a comma list"),
    ("table", "u,phi\n0,0\n1,1\n", ["--x", "u", "--y", "phi", "--grid", "0:1:5"],
     "2 points inside the grid: need at least 3"),
    ("table", "u,phi\n0,0\n0.2,0.1\n0.4,0.3\n1,1\n", ["--x", "u", "--y", "phi", "--grid", "0,0.5,0.4"],
     "grid not strictly increasing"),
    ("emissions", "time,u_delta,phi_inj,theta_needle,x_CO2_im,lambda_inv,n_e,NOx_ppm\n"
     + "".join(f"{i},{i},{i},{i},{i},{i},{i},{i}\n" for i in range(10)), [],
     "10 points in the calibration window (first 600 s) for 19 parameters"),
    ("emissions", "time,u_delta,phi_inj,theta_needle,x_CO2_im,n_e,NOx_ppm\n0,1,1,1,1,1,1\n", [],
     "missing column 'lambda_inv'"),
    ("emissions", "time,u_delta,phi_inj,theta_needle,x_CO2_im,lambda_inv,n_e\n0,1,1,1,1,1,1\n", [],
     "missing column 'NOx_ppm' and 'soot_mg_m3'"),
])
def test_bad_input_gets_one_clear_line(tmp_path, cmd, content, extra, needle):
    data = tmp_path / "bad.csv"
    data.write_text(content)
    p = run_tool("edl-fit", cmd, data, "--out", tmp_path / "out.csv", *extra)
    assert p.returncode in (1, 2), p.returncode
    lines = [l for l in p.stderr.splitlines() if "warning" not in l]
    assert len(lines) == 1, p.stderr
    assert needle in lines[0], p.stderr
    assert not (tmp_path / "out.csv").exists()


def test_emissions_constant_signal_is_named(tmp_path):
    data, _, _ = emission_data(tmp_path, noise=0.0, duration=700.0)
    rows = data.read_text().splitlines()
    head = rows[0].split(",")
    k = head.index("phi_inj")
    fixed = [rows[0]] + [",".join("2.5" if j == k else c for j, c in enumerate(r.split(","))) for r in rows[1:]]
    data.write_text("\n".join(fixed) + "\n")
    p = run_tool("edl-fit", "emissions", data, "--out", tmp_path / "t.csv")
    assert p.returncode == 1
    assert "linearly dependent" in p.stderr and "constant: phi_inj" in p.stderr, p.stderr


def test_usage_errors():
    p = run_tool("edl-fit")
    assert p.returncode == 2 and "usage: edl-fit" in p.stderr
    p = run_tool("edl-fit", "fly")
    assert p.returncode == 2 and "unknown command 'fly'" in p.stderr
    p = run_tool("edl-fit", "surface", "x.csv", "--out", "o.csv", "--x", "a", "--y", "b", "--z", "c",
                 "--xgrid", "0:1:3", "--ygrid", "0:1:3", "--smoothness", "-1")
    assert p.returncode == 2 and "--smoothness must be > 0" in p.stderr
