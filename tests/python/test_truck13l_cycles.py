"""truck13l with its EECU over the whole WHTC and WHSC (issue 4).  WHTC, from
its steady state at the first row (idle): mass and energy balances close to
1e-6 relative over the cycle, torque follows the demand within 5 % RMS of
rated torque outside motoring, the run starts at a steady state.  WHSC: the
whole cycle runs and the torque settles on the demand at every mode."""
import csv

import numpy as np
import pytest

import edl
from conftest import ROOT
from test_truck13l import balances

EECU = ROOT / "data/engines/truck13l/truck13l_eecu.yaml"
WHTC = ROOT / "data/cycles/whtc_truck13l.csv"
WHSC = ROOT / "data/cycles/whsc_truck13l.csv"
FULL_LOAD = ROOT / "data/engines/we2011/full_load.csv"  # the curve whtc_truck13l.csv was made from


def load(path):
    with open(path) as f:
        rows = list(csv.DictReader(l for l in f if not l.startswith("#")))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


@pytest.fixture(scope="module")
def whtc():
    """(model, state names, states at t0, states at the end, outputs at 1 Hz, cycle)."""
    model = edl.Model(EECU)
    cyc = load(WHTC)
    first = {k: float(v[0]) for k, v in cyc.items() if k != "time"}
    start = edl.Simulation(model)
    start.initialize(first, t0=float(cyc["time"][0]))  # the same solve run() makes
    x0 = np.array(start.states)
    sim = edl.Simulation(model)
    out = sim.run(str(WHTC), dt_out=1.0)
    return model, sim.state_names, x0, np.array(sim.states), out, cyc


def test_whole_whtc_is_run(whtc):
    _, _, _, _, out, cyc = whtc
    assert out["time"].iloc[0] == cyc["time"][0] and out["time"].iloc[-1] == pytest.approx(cyc["time"][-1])
    assert np.all(np.isfinite(out.to_numpy()))


def test_mass_balance_closes_over_the_whtc(whtc):
    model, names, x0, x1, out, _ = whtc
    dm, throughput, _, _ = balances(model, names, x0, x1, out.iloc[-1])
    assert throughput > 100.0  # kg of air over the cycle: the balance is not trivially closed
    assert abs(dm) <= 1e-6 * throughput


def test_energy_balance_closes_over_the_whtc(whtc):
    model, names, x0, x1, out, _ = whtc
    _, _, dE, scale = balances(model, names, x0, x1, out.iloc[-1])
    assert abs(dE) <= 1e-6 * scale


def test_torque_follows_the_demand_outside_motoring(whtc):
    """RMS of M_e - M_demand over the 1 Hz rows that are not motoring, against
    the rated (largest full-load) torque."""
    _, _, _, _, out, cyc = whtc
    rated = load(FULL_LOAD)["torque_Nm"].max()
    motoring = np.interp(out["time"], cyc["time"], cyc["motoring"]) > 0.5
    err = (out["M_e"] - out["M_demand"])[~motoring]
    assert 0.7 * len(out) < len(err) < len(out)  # the WHTC motors about a fifth of its rows
    rms = np.sqrt(np.mean(err ** 2)) / rated
    assert rms < 0.05, rms
    # and the demand is really followed, not met on average by luck: the bulk of the rows
    assert np.median(np.abs(err)) < 0.01 * rated


def test_run_starts_at_the_steady_state_of_the_first_row(whtc):
    """State derivatives at t0 below 1e-6 of the nominal scales: over 1 s with
    the first row's inputs held the states move less than that."""
    model, names, _, _, _, cyc = whtc
    comps = {c: model.component_descriptor(c) for c in model.components}
    acc = {(c, st["symbol"]) for c, d in comps.items() for st in d["states"] if st["accumulator"]}
    dynamic = np.array([tuple(n.split(".", 1)) not in acc for n in names])
    first = {k: float(v[0]) for k, v in cyc.items() if k != "time"}
    sim = edl.Simulation(model)
    sim.initialize(first, t0=float(cyc["time"][0]))
    x0, nom = np.array(sim.states), np.array(sim.nominal)
    sim.step(1.0, first)
    moved = np.max((np.abs(np.array(sim.states) - x0) / nom)[dynamic])
    assert moved < 1e-6, moved


def test_whole_whsc_runs_and_torque_settles_at_every_mode():
    """At the last second of each mode (a plateau of speed and torque demand
    of 20 s or more, not motoring) the torque is within 1 % of rated torque of
    the demand, or, where the ECU's smoke limiter or fuel cap holds the fuel,
    below the demand; most modes are met."""
    cyc = load(WHSC)
    out = edl.Simulation(edl.Model(EECU)).run(str(WHSC), dt_out=1.0)
    assert out["time"].iloc[-1] == pytest.approx(cyc["time"][-1])
    rated = load(FULL_LOAD)["torque_Nm"].max()
    t, n, M = cyc["time"], cyc["n_e"], cyc["M_demand"]
    ends, start = [], 0
    for i in range(1, len(t) + 1):
        if i == len(t) or n[i] != n[start] or M[i] != M[start]:
            if t[i - 1] - t[start] >= 20.0 and cyc["motoring"][i - 1] < 0.5:
                ends.append(t[i - 1])
            start = i
    assert len(ends) >= 10  # the WHSC's 13 modes, less motoring
    met = 0
    for te in ends:
        row = out.iloc[int(np.argmin(np.abs(out["time"] - te)))]
        if row["fuel_limit"] in (1, 2):  # smoke limiter or u_delta_max
            assert row["M_e"] < row["M_demand"], (te, row["M_e"], row["M_demand"])
        else:
            assert abs(row["M_e"] - row["M_demand"]) < 0.01 * rated, (te, row["M_e"], row["M_demand"])
            met += 1
    assert met >= 0.75 * len(ends), (met, len(ends))


def test_steady_state_with_a_frozen_controller_integrator():
    """At 1200 rpm / 500 N m the EECU runs its EGR valve on the schedule and
    holds the EGR integrator x_egr_I (its derivative is identically zero): the
    steady-state Jacobian has a zero row there, which the solver must treat as
    a held state, not fail on; the run then starts at rest."""
    model = edl.Model(EECU)
    comps = {c: model.component_descriptor(c) for c in model.components}
    acc = {(c, st["symbol"]) for c, d in comps.items() for st in d["states"] if st["accumulator"]}
    point = {"n_e": 1200.0, "M_demand": 500.0, "motoring": 0.0}
    sim = edl.Simulation(model)
    sim.initialize(point)
    x0, nom = np.array(sim.states), np.array(sim.nominal)
    dynamic = np.array([tuple(n.split(".", 1)) not in acc for n in sim.state_names])
    sim.step(1.0, point)
    moved = np.max((np.abs(np.array(sim.states) - x0) / nom)[dynamic])
    assert moved < 1e-6, moved
    assert sim.output_values()["M_e"] == pytest.approx(500.0, abs=0.01 * 2157.26)
