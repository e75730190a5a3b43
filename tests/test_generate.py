import json
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
import zarr
from PIL import Image

from data_gen import store
from data_gen.config import ConfigError
from data_gen.datasets import NativePairs
from data_gen.generate import generate
from data_gen.pairs import PairGenerator
from data_gen.statistics import dataset_statistics
from posenet_lab.configs import compose as compose_config
from posenet_lab.geometry import Intrinsics

from .conftest import REPO


def read_all(root):
    g = zarr.open_group(str(root), mode="r")
    return {name: g[name][:] for name in ("img1", "img2", "poses", "seed_key", "texture", "done")}


def test_same_bytes_for_any_number_of_workers(generate_cfg, tmp_path):
    generate(generate_cfg(out=tmp_path / "w1"))
    generate(generate_cfg("workers=2", out=tmp_path / "w2"))
    a, b = read_all(tmp_path / "w1"), read_all(tmp_path / "w2")
    assert a["done"].all() and b["done"].all()
    for name in a:
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)
    assert a["img1"].shape == (8, 224, 320) and a["img1"].dtype == np.uint8
    assert len({img.tobytes() for img in a["img1"]}) == 8  # distinct planes
    attrs = zarr.open_group(str(tmp_path / "w1"), mode="r").attrs
    assert attrs["format"] == store.FORMAT and attrs["config"]["seed"] == 0 and "package_version" in attrs


def test_sample_depends_only_on_seed_and_index(generate_cfg, tmp_path):
    generate(generate_cfg("num_pairs=8", out=tmp_path / "a"))
    generate(generate_cfg("num_pairs=12", out=tmp_path / "b"))
    a, b = read_all(tmp_path / "a"), read_all(tmp_path / "b")
    np.testing.assert_array_equal(a["img1"], b["img1"][:8])
    generate(generate_cfg("seed=1", out=tmp_path / "c"))
    assert not np.array_equal(a["img1"], read_all(tmp_path / "c")["img1"])
    generate(generate_cfg("split=val", out=tmp_path / "d"))
    assert not np.array_equal(a["img1"], read_all(tmp_path / "d")["img1"])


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


@pytest.mark.parametrize(
    "override, setting",
    [
        ("data_gen.timing.exposure_s=[0.01,0.05]", "exposure_s"),
        ("data_gen.attitude_deg.roll=[10,-10]", "attitude_deg.roll"),
        ("data_gen.velocity.z=[1,-1]", "velocity.z"),
        ("num_pairs=-1", "num_pairs"),
        ("data_gen.intrinsics.cx=300", "cx"),
        ("data_gen.image.width=640", "cx"),
        ("data_gen.timing.dt=0", "dt"),
        ("workers=0", "workers"),
        ("renderer=opengl", "renderer"),
        ("data_gen.attitude_deg.roll=[70,80]", "max_ray_angle_deg"),
        ("kill_after_chunks=0", "kill_after_chunks"),
        ("kill_after_chunks=-2", "kill_after_chunks"),
        ("kill_after_chunks=1.5", "kill_after_chunks"),
    ],
)
def test_bad_config_fails_before_any_work(generate_cfg, tmp_path, override, setting):
    out = tmp_path / "never"
    with pytest.raises(ConfigError, match=setting.replace(".", r"\.")):
        generate(generate_cfg(override, out=out))
    assert not out.exists()


def test_texture_folder_reads_every_kind_and_skips_bad_files(generate_cfg, tmp_path):
    folder = tmp_path / "textures" / "nested"
    folder.mkdir(parents=True)
    rng = np.random.default_rng(0)
    noise = (rng.random((300, 400)) * 255).astype(np.uint8)
    Image.fromarray(noise).save(folder / "grey.png")
    Image.fromarray(np.stack([noise] * 3, -1)).save(folder / "rgb.jpg")
    Image.fromarray(np.stack([noise] * 4, -1)).save(folder / "rgba.png")
    Image.fromarray(noise.astype(np.uint16) * 257).save(folder / "sixteen.png")
    Image.fromarray(noise[:20, :20]).save(folder / "tiny.png")
    (folder / "broken.png").write_bytes(b"not an image at all")
    full = (folder / "rgb.jpg").read_bytes()
    (folder / "truncated.jpg").write_bytes(full[: len(full) // 3])
    cfg = generate_cfg("textures=folder", f"textures.root={tmp_path / 'textures'}", "num_pairs=16")
    summary = generate(cfg)
    used = set(read_all(cfg.out)["texture"])
    assert used <= {"nested/grey.png", "nested/rgb.jpg", "nested/rgba.png", "nested/sixteen.png"}
    assert len(used) == 4
    # Each bad file is counted once, however often it was drawn (7 good and bad files, 16 pairs: many draws).
    assert summary["skipped_texture_files"] == {"too_small": 1, "truncated": 1, "unreadable": 1}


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


def test_texture_folder_without_readable_image_fails_early(generate_cfg, tmp_path):
    folder = tmp_path / "bad"
    folder.mkdir()
    (folder / "a.png").write_bytes(b"garbage")
    with pytest.raises(ValueError, match="none of its 1 image files"):
        generate(generate_cfg("textures=folder", f"textures.root={folder}", out=tmp_path / "o"))
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(ValueError, match="holds no image file"):
        generate(generate_cfg("textures=folder", f"textures.root={empty}", out=tmp_path / "o"))
    assert not (tmp_path / "o").exists()


def test_texture_poor_pairs_are_rejected_and_counted(generate_cfg):
    summary = generate(generate_cfg("data_gen.rejection.min_mean_gradient=3.0", "data_gen.rejection.max_attempts=200"))
    gradients = zarr.open_group(summary["out"], mode="r")["mean_gradient"][:]
    assert summary["rejected_texture_poor"] > 0
    assert gradients.min() >= 3.0


def test_a_texture_poor_image_1_rejects_its_pair_before_image_2_is_rendered(generate_cfg, monkeypatch):
    from data_gen import render
    from data_gen.pairs import ChunkResult

    renders = []
    plain = render.render_cv2
    monkeypatch.setattr(render, "render_cv2", lambda *args: renders.append(1) or plain(*args))
    pending = [(index, 0) for index in range(4)]
    poor = ChunkResult(records=[])
    outcomes = list(PairGenerator(generate_cfg("data_gen.rejection.min_mean_gradient=1.0e9"))._attempt(pending, poor))
    assert outcomes == [None] * 4 and poor.rejected_texture_poor + poor.rejected_horizon == 4
    assert len(renders) == poor.rejected_texture_poor > 0  # one image each
    renders.clear()
    usual = ChunkResult(records=[])
    kept = [r for r in PairGenerator(generate_cfg())._attempt(pending, usual) if r is not None]
    poor_pairs = usual.rejected_texture_poor  # one image each when image 1 is poor, two when only image 2 is
    assert kept and 2 * len(kept) + poor_pairs <= len(renders) <= 2 * (len(kept) + poor_pairs)


def test_integration_gives_the_rotation_matrix_forms_poses_to_the_bit():
    """``kinematics.integrate`` writes R_z(yaw)^T v out; the poses are those of the matrix product, for any batch."""
    from data_gen import kinematics
    from data_gen.pairs import plain_settings
    from posenet_lab.geometry import euler_rates_from_body_rates, euler_to_rotation

    def with_matrices(motions, dt, steps):
        euler = torch.tensor(np.stack([m.euler0 for m in motions]), dtype=torch.float64)
        velocity = torch.tensor(np.stack([m.velocity_heading for m in motions]), dtype=torch.float64)
        rates = torch.tensor(np.stack([m.body_rates for m in motions]), dtype=torch.float64)
        position = torch.tensor([[0.0, 0.0, -1.0]], dtype=torch.float64).repeat(len(motions), 1)
        poses = []
        for _ in range(steps):
            poses.append(torch.cat([euler, position], dim=-1))
            heading = torch.cat([torch.zeros_like(euler[:, :2]), euler[:, 2:]], dim=-1)
            position = position + dt * (euler_to_rotation(heading).transpose(-1, -2) @ velocity[..., None])[..., 0]
            euler = euler + dt * euler_rates_from_body_rates(euler, rates)
        return torch.stack(poses, dim=1).numpy()

    preset = plain_settings(compose_config("generate", ["data_gen=paper"]).data_gen)
    for size in (1, 3, 8, 33):
        motions = [kinematics.sample_motion(np.random.default_rng([size, i]), preset) for i in range(size)]
        assert np.array_equal(kinematics.integrate(motions, 1.0e-3, 60), with_matrices(motions, 1.0e-3, 60))



def test_torch_trigonometry_gives_an_element_the_same_bits_in_any_tensor():
    """What ``kinematics.integrate`` relies on to take the sines and cosines of a step's angles and of all headings at
    once: torch's float64 sin, cos and tan of an element do not depend on its tensor's shape, strides or position."""
    angles = (torch.rand(1001, 3, generator=torch.Generator().manual_seed(0), dtype=torch.float64) - 0.5) * 3.0
    for fn in (torch.sin, torch.cos, torch.tan):
        whole = fn(angles)
        assert torch.equal(torch.stack([fn(angles[:, j]) for j in range(3)], dim=-1), whole)  # strided columns
        assert torch.equal(fn(angles.T.contiguous()).T, whole)
        assert torch.equal(torch.cat([fn(angles[i : i + 1]) for i in range(0, 50)]), whole[:50])  # one row each

def test_torch_renderer_matches_cv2_within_one_grey_level(generate_cfg, tmp_path):
    cfg = generate_cfg("num_pairs=4")
    a = PairGenerator(cfg).generate(range(4)).records
    b = PairGenerator(generate_cfg("num_pairs=4", "renderer=torch")).generate(range(4)).records
    for ra, rb in zip(a, b):
        for x, y in ((ra.img1, rb.img1), (ra.img2, rb.img2)):
            diff = np.abs(x.astype(int) - y.astype(int))
            assert diff.max() <= 1, diff.max()


@pytest.mark.gpu
@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA device")
def test_torch_renderer_on_cuda_matches_cv2(generate_cfg):
    a = PairGenerator(generate_cfg("num_pairs=2")).generate(range(2)).records
    b = PairGenerator(generate_cfg("num_pairs=2", "renderer=torch", "device=cuda")).generate(range(2)).records
    for ra, rb in zip(a, b):
        assert np.abs(ra.img1.astype(int) - rb.img1.astype(int)).max() <= 1


def psnr(a: np.ndarray, b: np.ndarray) -> float:
    mse = np.mean((a.astype(np.float64) - b.astype(np.float64)) ** 2)
    return float("inf") if mse == 0 else 10 * np.log10(255.0**2 / mse)


def test_adaptive_blur_is_close_to_full_integration(generate_cfg):
    full = PairGenerator(generate_cfg()).generate(range(6)).records
    adaptive = PairGenerator(generate_cfg("data_gen.blur.adaptive=true")).generate(range(6)).records
    assert sum(r.renders.sum() for r in adaptive) < sum(r.renders.sum() for r in full)
    for rf, ra in zip(full, adaptive):
        assert (rf.renders == 100).all()
        assert psnr(rf.img1, ra.img1) >= 40 and psnr(rf.img2, ra.img2) >= 40


@pytest.mark.parametrize("preset", ["paper", "quick", "blur_sweep", "disparity_sweep", "tilted45"])
def test_ground_truth_explains_every_preset(generate_cfg, preset):
    cfg = generate_cfg(f"data_gen={preset}", "num_pairs=8")
    generate(cfg)
    stats = dataset_statistics(NativePairs(cfg.out), Intrinsics())
    assert stats["photometric_error_gt"] < stats["photometric_error_derotated"] / 5


def test_presets_carry_the_papers_settings():
    paper = compose_config("generate", ["data_gen=paper"]).data_gen
    assert dict(paper.split_sizes) == {"train": 82172, "val": 9948, "test": 30565}
    assert paper.timing.dt == 1e-4 and paper.timing.fps == 30 and list(paper.timing.exposure_s) == [0.01, 0.01]
    blur = compose_config("generate", ["data_gen=blur_sweep"]).data_gen
    assert list(blur.timing.exposure_s) == [0.0002, 0.02] and blur.velocity.norm == 5.0
    assert all(list(v) == [0, 0] for v in blur.body_rates_deg.values())
    disparity = compose_config("generate", ["data_gen=disparity_sweep"]).data_gen
    assert list(disparity.timing.exposure_s) == [0.0002, 0.0002] and disparity.velocity.mode == "box"


def test_tilted45_pairs_look_as_far_off_the_nadir_as_a_45_degree_mount(generate_cfg):
    cfg = generate_cfg("data_gen=tilted45", "num_pairs=8")
    generate(cfg)
    poses = zarr.open_group(str(cfg.out), mode="r")["poses"][:]
    roll, pitch = np.degrees(poses[:, 0, 0]), np.degrees(poses[:, 0, 1])
    assert ((30 <= roll) & (roll <= 52)).all() and (np.abs(pitch) <= 15).all()
    off_nadir = np.degrees(np.arccos(np.cos(np.radians(roll)) * np.cos(np.radians(pitch))))
    assert off_nadir.min() >= 30  # the paper's envelope (tilt <= 25 deg per axis) never gets there


def test_blur_sweep_velocity_norm_and_exposures(generate_cfg):
    cfg = generate_cfg("data_gen=blur_sweep", "num_pairs=8")
    generate(cfg)
    g = zarr.open_group(str(cfg.out), mode="r")
    np.testing.assert_allclose(np.linalg.norm(g["velocity_heading"][:], axis=1), 5.0)
    exposures = g["exposure_s"][:]
    assert exposures.min() >= 0.0002 and exposures.max() <= 0.02 and np.ptp(exposures) > 0
    np.testing.assert_array_equal(g["renders"][:, 0], np.rint(exposures / 1e-4))


def run_module(*args, cwd=REPO):
    result = subprocess.run([sys.executable, "-m", *args], cwd=cwd, capture_output=True, text=True, timeout=1800)
    assert result.returncode == 0, result.stderr[-3000:]
    return result


def test_command_line_generate_export_import_inspect(tmp_path):
    """The README's commands end to end: generate, export to PoseNet_Planar folders, import, inspect."""
    native = tmp_path / "native"
    out = run_module(
        "data_gen.generate", "data_gen=quick", "split=train", "num_pairs=6", "seed=5", "workers=2",
        f"out={native}", "chunk_size=4", f"hydra.run.dir={tmp_path / 'hydra'}",
    )
    assert "6 pairs" in out.stdout
    planar = tmp_path / "planar"
    run_module("data_gen.export", f"root={native}", f"out={planar}", "format=posenet_planar", "progress=false",
               f"hydra.run.dir={tmp_path / 'hydra'}")
    files = sorted(p.name for p in (planar / "train" / "quick").iterdir())
    assert len(files) == 18 and files[0].endswith("-absolutePose.txt")
    reimported = tmp_path / "reimported"
    run_module("data_gen.import_planar", f"root={planar}", f"out={reimported}", "progress=false",
               f"hydra.run.dir={tmp_path / 'hydra'}")
    a, b = read_all(native), read_all(reimported)
    np.testing.assert_array_equal(a["img1"], b["img1"])
    np.testing.assert_allclose(a["poses"], b["poses"], atol=1e-8)
    for root, fmt in ((native, "native"), (planar, "posenet_planar")):
        run_module("data_gen.inspect", f"root={root}", f"format={fmt}", f"hydra.run.dir={tmp_path / 'hydra'}")
        stats = json.loads((Path(root) / "stats.json").read_text())
        assert stats["num_pairs"] == 6 and len(stats["mean_flow_px"]) == 2 and len(stats["max_flow_px"]) == 2
        assert stats["photometric_error_gt"] < stats["photometric_error_derotated"] / 5
        assert (Path(root) / "preview.png").stat().st_size > 0


def test_import_of_published_fixture_pairs(planar_fixture_root, tmp_path):
    from data_gen.import_planar import import_planar

    cfg = compose_config("data_import", [f"root={planar_fixture_root}", f"out={tmp_path / 'n'}", "progress=false"])
    import_planar(cfg)
    pairs = NativePairs(tmp_path / "n")
    assert len(pairs) == 3
    stats = dataset_statistics(pairs, Intrinsics())
    assert stats["photometric_error_derotated"] > 10 * stats["photometric_error_gt"]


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


def test_in_process_generation_keeps_the_callers_threads(generate_cfg):
    import torch

    from data_gen.generate import generate

    before = torch.get_num_threads()
    generate(generate_cfg("num_pairs=4"))
    assert torch.get_num_threads() == before


def test_export_overwrite_replaces_the_earlier_export_and_keeps_other_files(generate_cfg, tmp_path):
    """Exporting 4 pairs over a 12-pair export leaves 4 pairs (not 16); a file the exporter did not write stays,
    and without overwrite=true the earlier export is left as it was."""
    from data_gen import planar
    from data_gen.export import export

    big, small = generate_cfg("num_pairs=12", out=tmp_path / "big"), generate_cfg("num_pairs=4", out=tmp_path / "small")
    generate(big)
    generate(small)
    out = tmp_path / "planar"

    def export_cfg(root, overwrite):
        return compose_config("data_export", [f"root={root}", f"out={out}", f"overwrite={overwrite}", "progress=false"])

    folder = export(export_cfg(big.out, False))
    (folder / "notes.txt").write_text("mine")
    before = sorted(p.name for p in folder.iterdir())
    with pytest.raises(FileExistsError, match="pass overwrite=true"):
        export(export_cfg(small.out, False))
    assert sorted(p.name for p in folder.iterdir()) == before
    export(export_cfg(small.out, True))
    assert len(planar.find_pairs(out)) == 4 and len(planar.pair_files(folder)) == 12
    assert (folder / "notes.txt").read_text() == "mine"
    assert not any(p.name.endswith(".partial") for p in folder.parent.iterdir())


def test_a_planar_pair_missing_a_file_is_named_unless_skipped(generate_cfg, tmp_path):
    """import_planar, inspect and evaluate refuse a PoseNet_Planar folder with a pair missing an image, naming
    it; with skip_incomplete=true they leave that pair out (issue 13 item 5)."""
    from data_gen import planar
    from data_gen.datasets import open_pairs
    from data_gen.export import export
    from data_gen.import_planar import import_planar
    from posenet_lab.data import PairDataset

    cfg = generate_cfg("num_pairs=6")
    generate(cfg)
    folder = export(compose_config("data_export", [f"root={cfg.out}", f"out={tmp_path / 'planar'}",
                                                   "progress=false"]))
    victim = sorted(folder.glob("*-img_2.png"))[2]
    victim.unlink()
    message = f"1 incomplete PoseNet_Planar pair.*{victim.name}.*skip_incomplete=true"
    with pytest.raises(ValueError, match=message):
        open_pairs(tmp_path / "planar", "posenet_planar")
    with pytest.raises(ValueError, match=message):
        PairDataset(tmp_path / "planar", "posenet_planar")
    imported = tmp_path / "imported"
    with pytest.raises(ValueError, match=message):
        import_planar(compose_config("data_import", [f"root={tmp_path / 'planar'}", f"out={imported}",
                                                     "progress=false"]))
    assert not imported.exists()
    assert len(open_pairs(tmp_path / "planar", "posenet_planar", skip_incomplete=True)) == 5
    assert len(PairDataset(tmp_path / "planar", "posenet_planar", skip_incomplete=True)) == 5
    assert len(planar.find_pairs(tmp_path / "planar", skip_incomplete=True)) == 5


@pytest.mark.skipif(torch.cuda.is_available(), reason="checks the message of a machine without CUDA")
def test_a_cuda_renderer_without_cuda_fails_before_anything_is_created(generate_cfg, tmp_path):
    cfg = generate_cfg("renderer=torch", "device=cuda", out=tmp_path / "data")
    with pytest.raises(ConfigError, match="device='cuda', but this torch has no usable CUDA device"):
        generate(cfg)
    assert not (tmp_path / "data").exists()
    with pytest.raises(ConfigError, match="device='gpu0' is not a torch device"):
        generate(generate_cfg("renderer=torch", "device=gpu0", out=tmp_path / "data"))


def test_a_planar_pair_of_another_size_is_named(generate_cfg, tmp_path):
    from data_gen.datasets import open_pairs
    from data_gen.export import export
    from posenet_lab.data import PairDataset

    cfg = generate_cfg("num_pairs=4")
    generate(cfg)
    folder = export(compose_config("data_export", [f"root={cfg.out}", f"out={tmp_path / 'planar'}", "progress=false"]))
    small = sorted(folder.glob("*-img_1.png"))[2]
    for k in (1, 2):
        path = Path(str(small).replace("-img_1.png", f"-img_{k}.png"))
        Image.fromarray(np.asarray(Image.open(path))[:112, :160]).save(path)
    pairs = open_pairs(tmp_path / "planar", "posenet_planar")
    name = small.name[: -len("-img_1.png")]
    with pytest.raises(ValueError, match=f"{name}.* are 112x160 but the first pair .* is 224x320"):
        pairs.batch(0, 4)
    dataset = PairDataset(tmp_path / "planar", "posenet_planar")
    with pytest.raises(ValueError, match="are 112x160 but the first pair"):
        dataset[2]


def test_an_unwritable_out_is_named(generate_cfg, tmp_path):
    """(Tests run as root, whom permissions do not stop: a path below a file is unwritable for everyone.)"""
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    with pytest.raises(store.DatasetError, match="a_file/data' cannot be written .*choose a writable out="):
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
