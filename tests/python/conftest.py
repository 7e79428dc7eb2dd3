"""Shared fixtures: paths of the build tree and a runner for the tools."""
import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BUILD = ROOT / os.environ.get("EDL_BUILD", "build")
BIN = BUILD / "bin"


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
