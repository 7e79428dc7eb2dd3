"""Many runs (issue 8): edl-run over a list of cycles or a design of
experiments, one process per job through edl-batch.  Each job's results are
those of the same run made alone; a bad job fails alone; the blowdown's
physics orders the jobs (a larger opening or orifice empties the vessel
sooner), so swapped inputs or results would show.  The runs start from the
model's given states (--init-given): its steady state is the equalised one."""
import csv
import os

from conftest import BLOWDOWN, read_rows, run_tool


def p_a_at(path, t):
    """p_a at the output row at time t (the blowdown still under way at 0.2 s;
    by 2 s both vessels sit at the common 233 kPa)."""
    head, data = read_rows(path)
    return next(r[head.index("p_a")] for r in data if abs(r[0] - t) < 1e-9)


def summary(out_dir):
    with open(os.path.join(out_dir, "summary.csv"), newline="") as f:
        return {r["name"]: r for r in csv.DictReader(f)}


def setup_files(tmp_path):
    model = tmp_path / "blowdown.yaml"
    model.write_text(BLOWDOWN)
    cycles = {}
    for name, u in (("half_open", 0.5), ("open", 1.0)):
        c = tmp_path / f"{name}.csv"
        c.write_text(f"time,u_area\n0,{u}\n2,{u}\n")
        cycles[name] = c
    return model, cycles


def test_edl_run_over_cycles_matches_single_runs(tmp_path):
    model, cycles = setup_files(tmp_path)
    out = tmp_path / "batch"
    p = run_tool("edl-run", model, "--cycles", cycles["half_open"], cycles["open"], "--out-dir", out,
                 "--jobs", "2", "--rtol", "1e-7", "--init-given")
    assert p.returncode == 0, p.stderr
    assert "2 jobs, 2 ok, 0 failed" in p.stdout
    s = summary(out)
    assert {k: s[k]["status"] for k in s} == {"half_open": "ok", "open": "ok"}
    ends = {}
    for name, cyc in cycles.items():
        alone = tmp_path / f"{name}_alone.csv"
        run_tool("edl-run", model, "--cycle", cyc, "--out", alone, "--rtol", "1e-7", "--init-given", "--quiet", check=True)
        # the same run, bit for bit, whether alone or in the batch
        assert (out / f"{name}.csv").read_bytes() == alone.read_bytes()
        ends[name] = p_a_at(alone, 0.2)
    assert ends["open"] < ends["half_open"] < 5.0e5


def test_edl_run_design_of_experiments(tmp_path):
    model, cycles = setup_files(tmp_path)
    doe = tmp_path / "doe.csv"
    doe.write_text("name,o.A\nsmall,1.0e-5\nlarge,2.0e-5\nbad,-1\n")
    out = tmp_path / "doe"
    p = run_tool("edl-run", model, "--design", doe, "--cycle", cycles["open"], "--out-dir", out,
                 "--rtol", "1e-7", "--init-given")
    # the bad row fails its job and the batch's exit status, not the others
    assert p.returncode == 1, p.stdout + p.stderr
    assert f"on {os.cpu_count()} processes" in p.stdout  # every local core by default
    s = summary(out)
    assert s["small"]["status"] == "ok" and s["large"]["status"] == "ok"
    assert s["bad"]["status"] == "failed" and "o.A" in s["bad"]["error"]
    end = {name: p_a_at(out / f"{name}.csv", 0.2) for name in ("small", "large")}
    alone = tmp_path / "small_alone.csv"
    run_tool("edl-run", model, "--cycle", cycles["open"], "--out", alone, "--rtol", "1e-7", "--init-given", "--quiet", check=True)
    assert abs(end["small"] - p_a_at(alone, 0.2)) <= 1e-9 * end["small"]  # the model's own A
    assert end["large"] < end["small"] < 5.0e5


def test_edl_run_list_needs_its_files(tmp_path):
    model, _ = setup_files(tmp_path)
    p = run_tool("edl-run", model, "--cycles", "--out-dir", tmp_path / "x")
    assert p.returncode != 0
    assert "--cycles" in p.stderr
