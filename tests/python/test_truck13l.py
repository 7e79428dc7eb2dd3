"""truck13l: mass and energy balances over a transient, the published
dynamic properties of this engine class (shared with we2011), steady
agreement with we2011, and steady initialisation at the WHSC points."""
import csv

import numpy as np
import pytest

import edl
from conftest import ROOT, run_tool

TRUCK = ROOT / "data/engines/truck13l/truck13l.yaml"
WE = ROOT / "data/engines/we2011/we2011.yaml"


def load(path):
    with open(path) as f:
        rows = list(csv.DictReader(l for l in f if not l.startswith("#")))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def excitation():
    """Steps and ramps of speed, fuel, EGR and VGT over 120 s."""
    t = [0, 10, 10.5, 30, 40, 40.2, 60, 75, 90, 90.3, 120]
    n = [1200, 1200, 1500, 1500, 1800, 1800, 1400, 1400, 1100, 1100, 1300]
    f = [80, 80, 120, 120, 180, 150, 100, 60, 60, 140, 140]
    e = [20, 20, 20, 50, 50, 0, 0, 30, 30, 30, 10]
    v = [60, 60, 50, 50, 40, 40, 70, 70, 55, 55, 80]
    return {"time": t, "n_e": n, "u_delta": f, "u_egr": e, "u_vgt": v}


def totals(model, names, x):
    """Mass in the volumes and energy stored in gas, walls, block and rotor."""
    comps = {c: model.component_descriptor(c)["id"] for c in model.components}
    m = E = 0.0
    for name, v in zip(names, x):
        comp, sym = name.split(".", 1)
        pid = comps[comp]
        if pid.startswith("edl.volume"):
            if sym.startswith("m_"):  # species masses
                m += v
            elif sym == "U":
                E += v
            elif sym == "T_w":
                E += model.get(f"{comp}.C_w") * v
        elif pid == "edl.coolant.path" and sym == "T_block":
            E += model.get(f"{comp}.C_block") * v
        elif pid == "edl.mech.inertia" and sym == "w":
            E += 0.5 * model.get(f"{comp}.J") * v * v
    return m, E


@pytest.fixture(scope="module")
def transient():
    """truck13l stepped through the excitation from its steady state:
    (model, state names, states before, states after, outputs after)."""
    model = edl.Model(TRUCK)
    cyc = excitation()
    at = lambda t: {k: float(np.interp(t, cyc["time"], v)) for k, v in cyc.items() if k != "time"}
    sim = edl.Simulation(model)
    sim.initialize(at(0.0))
    names, x0 = sim.state_names, np.array(sim.states)
    for t in np.arange(0.5, cyc["time"][-1] + 1e-9, 0.5):
        sim.step(0.5, at(t))
    return model, names, x0, np.array(sim.states), dict(zip(sim.outputs, sim.output_array()))


def balances(model, names, x0, x1, last):
    """Mass and energy balance residuals between states x0 and x1, each with
    its scale: (mass residual, throughput [kg], energy residual, sum of
    |terms| [J]).  Stored energy (gas, walls, block, rotor) changes by what
    crosses the boundaries: enthalpy at the ambients, the fuel's enthalpy,
    shaft work from the dynamometer, heat from the bay, heat to coolant and
    coolers; the outputs `last` hold the bookkeeping integrals at x1."""
    m0, E0 = totals(model, names, x0)
    m1, E1 = totals(model, names, x1)
    idx = {n: i for i, n in enumerate(names)}
    acc = lambda n: x1[idx[n]] - x0[idx[n]]
    m_in = acc("amb.m_out") + acc("amb_out.m_out") + last["m_fuel"]
    throughput = abs(acc("amb.m_out")) + abs(acc("amb_out.m_out")) + last["m_fuel"]
    terms = [acc("amb.H_out"), acc("amb_out.H_out"), last["E_fuel"], acc("dyno.E"), acc("bay.Q_int"),
             -last["E_cool"], -last["E_ic"], -last["E_egrc"]]
    return (m1 - m0) - m_in, throughput, (E1 - E0) - sum(terms), sum(abs(t) for t in terms)


def test_mass_balance_closes_over_a_transient(transient):
    model, names, x0, x1, last = transient
    dm, throughput, _, _ = balances(model, names, x0, x1, last)
    assert abs(dm) <= 1e-6 * throughput


def test_energy_balance_closes_over_a_transient(transient):
    model, names, x0, x1, last = transient
    _, _, dE, scale = balances(model, names, x0, x1, last)
    assert abs(dE) <= 1e-6 * scale


def step_run(tmp_path, name, before, after, t_step=2.0, t_end=40.0):
    cols = ["n_e", "u_delta", "u_egr", "u_vgt"]
    cyc = tmp_path / f"{name}.csv"
    rows = [(0.0, before), (t_step, before), (t_step + 1e-3, after), (t_end, after)]
    cyc.write_text("time," + ",".join(cols) + "\n" +
                   "".join(f"{t}," + ",".join(str(v) for v in u) + "\n" for t, u in rows))
    out = tmp_path / f"{name}_out.csv"
    run_tool("edl-run", TRUCK, "--cycle", cyc, "--out", out, "--dt-out", 0.01, "--quiet", check=True)
    return load(out)


def test_vgt_gain_reverses_sign_and_is_non_minimum_phase(tmp_path):
    r = step_run(tmp_path, "vgt75", (1500, 110, 80, 75), (1500, 110, 80, 65))
    t, W = r["time"], r["W_c"]
    W0 = W[t < 2.0][-1]
    assert W[(t > 2.0) & (t < 4.0)].min() < W0 - 1e-3, "W_c first dips"
    assert W[-1] > W0 + 1e-3, "negative DC gain at 75 %"
    r = step_run(tmp_path, "vgt30", (1500, 110, 80, 30), (1500, 110, 80, 25))
    t, W = r["time"], r["W_c"]
    assert W[-1] < W[t < 2.0][-1] - 1e-3, "positive DC gain at 30 %"


def test_egr_opening_moves_p_im_the_wrong_way_first(tmp_path):
    r = step_run(tmp_path, "egr", (1500, 110, 40, 60), (1500, 110, 50, 60))
    t, p = r["time"], r["p_im"]
    p0, pend = p[t < 2.0][-1], p[-1]
    first = p[(t > 2.0) & (t < 3.0)]
    wrong = first.max() - p0 if pend < p0 else p0 - first.min()
    assert abs(pend - p0) > 100 and wrong > 100


# points where the steady agreement is open work (docs/engines/truck13l.md)
POINTS = [(1500, 110, 80, 75), (1500, 110, 80, 30), (1200, 80, 40, 60), (1000, 60, 10, 70),
          (1800, 150, 20, 50), (1500, 150, 50, 40)]


@pytest.fixture(scope="module")
def steady_pair(tmp_path_factory):
    d = tmp_path_factory.mktemp("agree")
    pts = d / "pts.csv"
    pts.write_text("n_e,u_delta,u_egr,u_vgt\n" + "".join(",".join(map(str, p)) + "\n" for p in POINTS))
    run_tool("edl-steady", WE, "--points", pts, "--out", d / "we.csv", check=True)
    run_tool("edl-steady", TRUCK, "--points", pts, "--out", d / "tr.csv", check=True)
    return load(d / "we.csv"), load(d / "tr.csv")


@pytest.mark.parametrize("i", range(len(POINTS)))
def test_steady_agreement_with_we2011(steady_pair, i):
    we, tr = steady_pair
    for k in ("p_im", "W_c", "n_t"):
        assert tr[k][i] == pytest.approx(we[k][i], rel=0.10), k


def whsc_points():
    """The WHSC's operating points (the plateaus of the we2011 denormalisation)."""
    c = load(ROOT / "data/cycles/whsc_we2011.csv")
    keys = ("n_e", "u_delta", "u_egr", "u_vgt")
    rows = np.stack([c[k] for k in keys], axis=1)
    plateau = np.all(rows[1:] == rows[:-1], axis=1)
    pts = []
    for r in rows[1:][plateau]:
        if not any(np.allclose(r, p) for p in pts):
            pts.append(r)
    return [dict(zip(keys, p)) for p in pts]


@pytest.mark.parametrize("engine", [WE, TRUCK], ids=["we2011", "truck13l"])
def test_runs_start_at_the_steady_state_of_every_whsc_point(engine):
    """From the initialisation the states move less than 1e-6 of their
    nominal scales in 1 s: the state derivatives are below 1e-6/s there."""
    pts = whsc_points()
    assert len(pts) >= 12
    model = edl.Model(engine)
    comps = {c: model.component_descriptor(c) for c in model.components}
    dynamic = None
    for p in pts:
        sim = edl.Simulation(model)
        sim.initialize(p)
        x0, nom = sim.states, sim.nominal
        if dynamic is None:  # accumulators (bookkeeping integrals) have no steady state
            acc = {(c, st["symbol"]) for c, d in comps.items() for st in d["states"] if st["accumulator"]}
            dynamic = np.array([tuple(n.split(".", 1)) not in acc for n in sim.state_names])
        sim.step(1.0, p)
        moved = np.max((np.abs(sim.states - x0) / nom)[dynamic])
        assert moved < 1e-6, (p, moved)
