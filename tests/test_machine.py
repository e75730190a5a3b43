"""``posenet_lab/machine.py``: what a run ran on, so that a note about it cannot mistake the machine."""

import json
import os

import pytest
import torch

from posenet_lab import machine
from posenet_lab.configs import compose


def test_the_cpu_model_comes_from_cpuinfo_and_falls_back_without_it(tmp_path):
    cpuinfo = tmp_path / "cpuinfo"
    cpuinfo.write_text("processor\t: 0\nvendor_id\t: AuthenticAMD\nmodel name\t: AMD EPYC 9R14\nflags\t\t: fpu avx2\n")
    assert machine.cpu_model(cpuinfo) == "AMD EPYC 9R14"
    assert machine.cpu_model(tmp_path / "absent") not in ("", "AMD EPYC 9R14")


def test_the_record_explains_what_the_recipes_resolve_to(monkeypatch):
    # A config that asks for ${bf16_where_native:...}: the machine's record says which way it went.
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    monkeypatch.setattr(torch.cpu, "_is_avx512_bf16_supported", lambda: False, raising=False)
    for amx, precision in ((False, "32-true"), (True, "bf16-mixed")):
        monkeypatch.setattr(torch.cpu, "_is_amx_tile_supported", lambda amx=amx: amx, raising=False)
        info = machine.describe_machine()
        assert info["cpu_bf16_native"] is amx and info["gpus"] == []
        assert compose("train", ["trainer.precision=${bf16_where_native:cpu}"]).trainer.precision == precision
        line = machine.machine_line(info)
        assert ("bf16 native" if amx else "bf16 emulated") in line and "no GPU" in line
    assert info["torch"] == torch.__version__ and info["cores"] >= 1
    assert info["cpu_capability"] == torch.backends.cpu.get_cpu_capability()


def test_every_start_is_added_and_an_unreadable_file_is_kept(tmp_path):
    first = machine.write_machine(tmp_path, {"cpu": "A"})
    machine.write_machine(tmp_path, {"cpu": "B"})
    starts = json.loads(first.read_text())
    assert [s["cpu"] for s in starts] == ["A", "B"] and all("started_utc" in s for s in starts)
    first.write_text("{not json")
    machine.write_machine(tmp_path, {"cpu": "C"})
    assert (tmp_path / "machine.json.unreadable").read_text() == "{not json"
    assert [s["cpu"] for s in json.loads(first.read_text())] == ["C"]


@pytest.mark.parametrize("allowed", [{0}, {0, 1, 2}])
def test_workers_follow_the_cores_this_process_may_use_not_the_machines(monkeypatch, tmp_path, allowed):
    from data_gen.generate import IN_PROCESS_BELOW_PAIRS, worker_count
    from posenet_lab.data import PairDataModule

    monkeypatch.setattr(os, "cpu_count", lambda: 16)  # the machine: 16 cores; this process may use len(allowed)
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: set(allowed), raising=False)
    many = IN_PROCESS_BELOW_PAIRS * 4
    assert worker_count(None, chunks=32, todo=many) == len(allowed)
    assert worker_count(None, chunks=2, todo=many) == min(2, len(allowed))  # at most one per pending chunk
    assert worker_count(None, chunks=32, todo=IN_PROCESS_BELOW_PAIRS - 1) == 1  # too few pairs to spawn for
    assert worker_count(5, chunks=32, todo=10) == 5  # workers= as asked
    assert PairDataModule(root=tmp_path, num_workers=None).num_workers == len(allowed) - 1  # one core for training
