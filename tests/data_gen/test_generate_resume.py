"""An interrupted or damaged data set: a run killed (in process or for real) resumes to the same bytes, another
config or a foreign folder is not written into, a second writer is refused, incomplete, truncated and older
data sets are named."""

import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import zarr
from PIL import Image

from posenet_lab.data import store
from posenet_lab.data.formats import NativePairs
from data_gen.generate import generate
from posenet_lab.configs import compose as compose_config

from ..conftest import REPO
from .helpers import read_all, run_module


def test_killed_run_resumes_to_identical_data(generate_cfg, tmp_path):
    reference = tmp_path / "ref"
    generate(generate_cfg(out=reference))
    partial = tmp_path / "partial"
    generate(generate_cfg(out=partial))
    group = zarr.open_group(str(partial), mode="r+")
    # Simulate a kill in the middle of chunk 1: its images half written, its done flags never set.
    group["done"][4:8] = False
    group["img1"][4:6] = 0
    summary = generate(generate_cfg(out=partial))
    assert summary["generated_now"] == 4 and summary["already_done"] == 4
    a, b = read_all(reference), read_all(partial)
    for name in a:
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)
    assert generate(generate_cfg(out=partial))["generated_now"] == 0


def test_other_config_refused_unless_overwrite(generate_cfg, tmp_path):
    out = tmp_path / "data"
    generate(generate_cfg(out=out))
    with pytest.raises(store.DatasetError, match="another config"):
        generate(generate_cfg("seed=3", out=out))
    assert read_all(out)["done"].all()  # nothing lost
    (out / "notes.txt").write_text("mine")  # not the generator's: overwrite=true must leave it
    generate(generate_cfg("seed=3", "overwrite=true", out=out))
    assert zarr.open_group(str(out), mode="r").attrs["config"]["seed"] == 3
    assert (out / "notes.txt").read_text() == "mine" and read_all(out)["done"].all()


def test_never_writes_into_a_foreign_folder(generate_cfg, tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("precious")
    with pytest.raises(store.DatasetError, match="not a posenet_lab.native"):
        generate(generate_cfg("overwrite=true", out=out))
    assert (out / "notes.txt").read_text() == "precious"


def test_resumed_generation_reports_the_whole_data_sets_rejections(generate_cfg, tmp_path):
    """The summary of a run that finished an interrupted data set counts every chunk's rejected draws and skipped
    files, not only those of the chunks it generated itself."""
    folder = tmp_path / "textures"
    folder.mkdir()
    noise = (np.random.default_rng(0).random((300, 400)) * 255).astype(np.uint8)
    Image.fromarray(noise).save(folder / "good.png")
    Image.fromarray(np.full((300, 400), 128, np.uint8)).save(folder / "flat.png")  # always texture-poor
    (folder / "broken.png").write_bytes(b"not an image")
    cfg = generate_cfg("textures=folder", f"textures.root={folder}", "num_pairs=16", "chunk_size=4",
                       "data_gen.rejection.min_mean_gradient=3.0", "data_gen.rejection.max_attempts=200")
    whole = generate(cfg)
    assert whole["rejected_texture_poor"] > 0 and whole["skipped_texture_files"] == {"unreadable": 1}
    group = zarr.open_group(str(cfg.out), mode="r+")
    group["done"][8:] = False  # as if killed after two of four chunks
    kept, _ = store.read_chunk_logs(group)
    assert sum(log["rejected_texture_poor"] for log in kept) > 0  # the kept chunks have rejections of their own
    resumed = generate(cfg)
    assert resumed["generated_now"] == 8
    for key in ("rejected_texture_poor", "rejected_horizon", "skipped_texture_files"):
        assert resumed[key] == whole[key], key
    assert resumed["chunks_without_log"] == 0


def test_incomplete_data_set_is_a_clear_error(generate_cfg, tmp_path):
    cfg = generate_cfg()
    generate(cfg)
    zarr.open_group(str(cfg.out), mode="r+")["done"][0:4] = False
    with pytest.raises(store.DatasetError, match="incomplete"):
        NativePairs(cfg.out)
    with pytest.raises(store.DatasetError, match="does not exist"):
        NativePairs(tmp_path / "nowhere")


def test_really_killed_process_resumes_with_every_sample_once(generate_cfg, tmp_path):
    """A command-line run SIGKILLs itself after two chunks (kill_after_chunks: no polling, no race with the run);
    the same command without it finishes, and the data set equals an uninterrupted run's."""
    out = tmp_path / "killed"
    command = ["data_gen.generate", "data_gen=quick", "num_pairs=40", "chunk_size=4", "workers=1", "progress=false",
               f"out={out}", f"hydra.run.dir={tmp_path / 'hydra'}"]
    killed = subprocess.run([sys.executable, "-m", *command, "kill_after_chunks=2"], cwd=REPO, capture_output=True,
                            text=True, timeout=1800)
    assert killed.returncode == -signal.SIGKILL, (killed.returncode, killed.stderr[-3000:])
    group = zarr.open_group(str(out), mode="r")
    assert int(group["done"][:].sum()) == 8 and "summary" not in group.attrs
    resumed = run_module(*command)
    assert "32 generated now, 8 already done" in resumed.stdout
    reference = tmp_path / "reference"
    generate(generate_cfg("data_gen=quick", "num_pairs=40", out=reference))
    a, b = read_all(reference), read_all(out)
    for name in a:
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)
    # Byte for byte: every stored (compressed) chunk and array description; only the group's attributes differ
    # (the summary's timings).
    files = sorted(str(p.relative_to(reference)) for p in reference.rglob("*") if p.is_file())
    assert files == sorted(str(p.relative_to(out)) for p in out.rglob("*") if p.is_file())
    for rel in files:
        if rel != "zarr.json":
            assert (reference / rel).read_bytes() == (out / rel).read_bytes(), rel
    attrs = [dict(zarr.open_group(str(root), mode="r").attrs) for root in (reference, out)]
    for group_attrs in attrs:
        group_attrs.pop("summary")
    assert attrs[0] == attrs[1]


def test_kill_after_chunks_is_not_part_of_the_identity(generate_cfg):
    from data_gen.config import identity

    config, digest = identity(generate_cfg(), 8)
    assert "kill_after_chunks" not in config
    assert identity(generate_cfg("kill_after_chunks=3"), 8)[1] == digest


def test_an_unwritable_out_is_named(generate_cfg, tmp_path):
    """(Tests run as root, whom permissions do not stop: a path below a file is unwritable for everyone.)"""
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    with pytest.raises(NotADirectoryError, match="a_file/data' lies under .*a_file', which is a file, not a folder: "
                                                 "choose another out="):
        generate(generate_cfg(out=blocker / "data"))
    assert blocker.read_text() == "not a folder"


def test_a_truncated_chunk_is_named_not_decoded(generate_cfg, tmp_path):
    """A copy cut short used to crash the process inside Blosc (exit 139): the chunk is checked against its own
    header first, by every reader, and data_gen.verify lists it (issue 13 item 1)."""
    from data_gen.inspect import inspect
    from data_gen.verify import main as verify_main
    from data_gen.verify import verify
    from posenet_lab.data import PairDataset

    cfg = generate_cfg("num_pairs=8", "chunk_size=4")
    generate(cfg)
    assert verify(cfg.out) == [] and verify_main([f"root={cfg.out}"]) == 0
    chunk = store.chunk_file(cfg.out, "img1", 1)
    data = chunk.read_bytes()
    chunk.write_bytes(data[: len(data) // 2])
    message = f"chunk '{chunk}' of array 'img1' is corrupt: the file holds {len(data) // 2} bytes but its header"
    dataset = PairDataset(cfg.out, "native")
    assert dataset[0]["img1"].shape == (1, 224, 320)  # the whole chunk 0 still reads
    with pytest.raises(store.CorruptChunkError, match=message):
        dataset[5]
    with pytest.raises(store.CorruptChunkError, match=message):
        inspect(compose_config("data_inspect", [f"root={cfg.out}", f"out={tmp_path / 'stats'}"]))
    problems = verify(cfg.out)
    assert len(problems) == 1 and "img1" in problems[0] and verify_main([f"root={cfg.out}"]) == 1
    # The command line: one line and exit 1, not a segmentation fault (139).
    result = subprocess.run([sys.executable, "-m", "data_gen.inspect", f"root={cfg.out}", f"out={tmp_path / 's2'}",
                             f"hydra.run.dir={tmp_path / 'hydra'}"], cwd=REPO, capture_output=True, text=True,
                            timeout=1800)
    assert result.returncode == 1 and "is corrupt" in result.stderr.strip().splitlines()[-1]


def test_a_second_writer_on_the_same_out_is_refused_and_a_dead_ones_lock_is_taken_over(generate_cfg, tmp_path):
    cfg = generate_cfg(out=tmp_path / "data")
    lock = tmp_path / ".data.lock"
    writer = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])  # a live process id
    try:
        lock.write_text(str(writer.pid))
        with pytest.raises(store.DatasetError, match=f"is being written by process {writer.pid}"):
            generate(cfg)
        assert not (tmp_path / "data").exists()
    finally:
        writer.kill()
        writer.wait()
    generate(cfg)  # the same lock, its process gone: taken over
    assert not lock.exists() and len(NativePairs(cfg.out)) == 8


def test_data_set_from_before_chunk_logs_resumes_and_says_what_it_cannot_count(generate_cfg):
    import shutil

    cfg = generate_cfg("num_pairs=16", "chunk_size=4")
    generate(cfg)
    shutil.rmtree(Path(cfg.out) / "chunk_log")  # as an older version wrote it
    zarr.open_group(str(cfg.out), mode="r+")["done"][8:] = False
    resumed = generate(cfg)
    assert resumed["generated_now"] == 8 and resumed["chunks_without_log"] == 2
