"""Shared fixtures: paths of the build tree, a runner for the tools, a small
model and a reader of result CSVs."""
import csv
import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BUILD = ROOT / os.environ.get("EDL_BUILD", "build")
BIN = BUILD / "bin"


# Two vessels blowing down through an orifice: the small model the tool and
# binding tests share.
BLOWDOWN = """
components:
  a: {plugin: edl.volume, V: 0.01, p_init: 5.0e5, T_init: 300}
  b: {plugin: edl.volume, V: 0.02, p_init: 1.0e5, T_init: 300}
  o: {plugin: edl.orifice, A: 1.0e-5, Cd: 0.8}
connections:
  - [a.port, o.a]
  - [o.b, b.port]
inputs:
  u_area: o.u
outputs:
  p_a: a.p
  p_b: b.p
"""



def read_rows(path):
    """A result CSV of edl-run: its header and its rows as numbers."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], [[float(v) for v in r] for r in rows[1:]]

def run_tool(tool, *args, env=None, timeout=600, check=False):
    """Run build/bin/TOOL with args; returns CompletedProcess (text)."""
    e = dict(os.environ)
    if env:
        e.update(env)
    p = subprocess.run([str(BIN / tool), *map(str, args)], capture_output=True, text=True,
                       env=e, timeout=timeout, cwd=ROOT)
    if check and p.returncode != 0:
        raise AssertionError(f"{tool} failed ({p.returncode}): {p.stderr}")
    return p


@pytest.fixture
def tool():
    return run_tool
