"""A simulated flight is written whole or not at all: ``overwrite=true`` replaces only a flight this simulator
wrote, a run that dies mid-way leaves no folder that reads as a flight (and the earlier flight intact), and two
writers of one ``out=`` are refused."""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import pytest

from data_gen import simulate
from data_gen.flights.writers import EurocWriter
from posenet_lab.configs import ConfigError, compose
from posenet_lab.data.store import DatasetError

TINY = ["flight=shuttle", "format=euroc", "camera=down", "seed=3", "duration_s=0.25", "camera_timing.fps=10",
        "render.renders_per_exposure=2", "progress=false", "floor.tile_px=128"]


def digests(root: Path) -> dict[str, str]:
    return {str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob("*")) if p.is_file()}


def test_overwrite_refuses_a_folder_that_is_not_a_simulated_flight(tmp_path):
    out = tmp_path / "thesis"
    (out / "sub").mkdir(parents=True)
    (out / "thesis.txt").write_text("four years")
    (out / "sub" / "results.csv").write_text("1,2,3")
    before = digests(out)
    with pytest.raises(ConfigError, match=r"not a flight written by data_gen.simulate \(e.g. 'sub/results.csv'"):
        simulate.fly(compose("fly", [f"out={out}", "overwrite=true", *TINY]))
    assert digests(out) == before  # nothing deleted, nothing added


def test_a_run_that_dies_mid_way_leaves_the_earlier_flight_and_no_flight_of_its_own(tmp_path, monkeypatch):
    out = tmp_path / "flight"
    simulate.fly(compose("fly", [f"out={out}", *TINY]))
    earlier = digests(out)
    write_frame = EurocWriter.write_frame

    def dies_at_the_second_frame(self, k, *args):
        if k == 1:
            raise KeyboardInterrupt  # as a kill would stop it
        return write_frame(self, k, *args)

    monkeypatch.setattr(EurocWriter, "write_frame", dies_at_the_second_frame)
    with pytest.raises(KeyboardInterrupt):
        simulate.fly(compose("fly", [f"out={out}", "overwrite=true", "seed=4", *TINY[:3], *TINY[4:]]))
    assert digests(out) == earlier  # the earlier flight, whole
    assert (tmp_path / ".flight.partial").exists()  # what the dead run wrote, beside it, never at out=
    with pytest.raises(KeyboardInterrupt):
        simulate.fly(compose("fly", [f"out={tmp_path / 'fresh'}", *TINY]))
    assert not (tmp_path / "fresh").exists()

    monkeypatch.setattr(EurocWriter, "write_frame", write_frame)
    simulate.fly(compose("fly", [f"out={tmp_path / 'fresh'}", *TINY]))  # the same command again: a whole flight
    assert (tmp_path / "fresh" / "provenance.yaml").exists() and not (tmp_path / ".fresh.partial").exists()
    assert digests(tmp_path / "fresh") == earlier


def test_a_second_writer_of_the_same_out_is_refused(tmp_path):
    out = tmp_path / "flight"
    (tmp_path / ".flight.lock").write_text(str(os.getppid()))  # a live process holds it
    with pytest.raises(DatasetError, match=r"is being written by process \d+"):
        simulate.fly(compose("fly", [f"out={out}", *TINY]))
    assert not out.exists()
