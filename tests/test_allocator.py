"""``keep_freed_memory``: with glibc, a step's freed tensors are reused by the next without new page faults."""

from __future__ import annotations

import subprocess
import sys

import pytest

from posenet_lab.allocator import _glibc

from .conftest import REPO

# Allocate and free a training step's worth of large tensors (MB) a few times; print the minor page faults of the
# last six rounds. With the memory kept, the heap reaches its peak within a few rounds, though not always: on a
# loaded machine it still grew after five rounds in 1 run of 20 (26,000 faults, against 98,000-181,000 for the default
# over the same six rounds), which the test allows; measured over three rounds after three, such a growth was as
# large as half the default's faults.
STEPS = """
import resource, sys, torch
if sys.argv[1] == "keep":
    from posenet_lab.allocator import keep_freed_memory
    assert keep_freed_memory()
def step():
    live = [torch.ones(mb << 18) for mb in (4, 18, 9, 27, 9, 18, 4, 64)]
    del live
for _ in range(5):
    step()
start = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(6):
    step()
print(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - start)
"""


def page_faults(mode: str) -> int:
    run = subprocess.run([sys.executable, "-c", STEPS, mode], cwd=REPO, capture_output=True, text=True, check=True)
    return int(run.stdout.split()[-1])


@pytest.mark.skipif(_glibc() is None, reason="glibc's malloc only")
def test_kept_memory_is_reused_without_page_faults():
    default, kept = page_faults("default"), page_faults("keep")
    assert default > 6 * 153 * 256 / 4  # the default maps much of the 153 MB (in 4 kB pages) of each round afresh
    assert kept < default / 2


def test_training_config_keeps_freed_memory_by_default():
    from posenet_lab.configs import compose

    assert compose("train", []).keep_freed_memory is True
    assert compose("train", ["keep_freed_memory=false"]).keep_freed_memory is False
