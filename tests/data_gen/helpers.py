"""Shared by the data generation tests: a native data set's arrays, and a ``python -m`` module run in the repository
root."""

from __future__ import annotations

import subprocess
import sys

import zarr

from ..conftest import REPO


def read_all(root):
    g = zarr.open_group(str(root), mode="r")
    return {name: g[name][:] for name in ("img1", "img2", "poses", "seed_key", "texture", "done")}


def run_module(*args, cwd=REPO):
    result = subprocess.run([sys.executable, "-m", *args], cwd=cwd, capture_output=True, text=True, timeout=1800)
    assert result.returncode == 0, result.stderr[-3000:]
    return result
