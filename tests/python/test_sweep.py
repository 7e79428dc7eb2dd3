"""edl.sweep: a small design of experiments on a local Dask cluster gives the
same table as the cases run one by one (issue 8)."""
import numpy as np
import pandas as pd
import pytest

from conftest import ROOT

pytest.importorskip("dask.distributed")
import edl  # noqa: E402
import edl.sweep  # noqa: E402

MODEL = ROOT / "data" / "engines" / "we2011" / "we2011.yaml"
CYCLE = pd.DataFrame({"time": [0.0, 2.0, 2.1, 6.0], "n_e": 1500.0, "u_delta": [120.0, 120.0, 160.0, 160.0],
                      "u_egr": 30.0, "u_vgt": [60.0, 60.0, 50.0, 50.0]})
DESIGN = pd.DataFrame({"turb.K_t": [2.8, 2.9, 3.0], "cyl.eta_sc": [1.05, 1.10, 1.15]})


def individual(case, summary):
    m = edl.Model(MODEL)
    for k, v in case.items():
        m[k] = v
    df = m.run(CYCLE, dt_out=0.1)
    return df, edl.sweep._reduce(df, summary)


@pytest.fixture(scope="module")
def client():
    from dask.distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0")
    c = Client(cluster)
    yield c
    c.close()
    cluster.close()


def test_sweep_table_matches_individual_runs(client):
    table = edl.sweep.run(MODEL, DESIGN, CYCLE, summary=["mean", "last"], client=client)
    assert list(table["status"]) == ["ok"] * len(DESIGN)
    assert list(table.columns[:2]) == ["turb.K_t", "cyl.eta_sc"]
    for i, case in DESIGN.iterrows():
        _, ref = individual(case.to_dict(), ["mean", "last"])
        for k, v in ref.items():
            assert table.loc[i, k] == pytest.approx(v, rel=1e-12, abs=1e-300), (i, k)
    # the parameters act: a larger K_t changes the boost
    assert len(set(np.round(table["p_im_last"], 6))) == len(DESIGN)


def test_sweep_series_and_failed_case(client):
    design = pd.DataFrame({"turb.K_t": [2.9, -1.0]})  # -1 is outside the parameter's range
    long = edl.sweep.run(MODEL, design, CYCLE, series=True, client=client)
    assert set(long["case"]) == {0}  # the failed case has no rows
    df, _ = individual({"turb.K_t": 2.9}, "mean")
    got = long[long["case"] == 0].reset_index(drop=True)
    assert np.array_equal(got["p_im"].to_numpy(), df["p_im"].to_numpy())
    table = edl.sweep.run(MODEL, design, CYCLE, client=client)
    assert table.loc[0, "status"] == "ok"
    assert table.loc[1, "status"].startswith("ValueError")


def test_sweep_own_local_cluster_and_cycle_column(tmp_path):
    cyc = tmp_path / "c.csv"
    CYCLE.to_csv(cyc, index=False)
    design = pd.DataFrame({"turb.K_t": [2.9, 3.0], "cycle": [str(cyc), str(cyc)]})
    table = edl.sweep.run(MODEL, design, n_workers=2, summary="last")
    assert list(table["status"]) == ["ok", "ok"]
    _, ref = individual({"turb.K_t": 3.0}, "last")
    assert table.loc[1, "p_im"] == pytest.approx(ref["p_im"], rel=1e-12)
