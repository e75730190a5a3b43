"""``data_gen.generate``: the same bytes for any number of workers, each sample from its seed and index, bad
settings refused before any work, texture sources and rejections, the renderers, the presets (resume, locks
and damaged data sets: test_generate_resume.py; PoseNet_Planar export and import: test_planar_export.py)."""

import numpy as np
import pytest
import torch
import zarr
from PIL import Image

from posenet_lab.data import store
from data_gen.config import ConfigError
from posenet_lab.data.formats import NativePairs
from data_gen.generate import generate
from data_gen.pairs import PairGenerator
from data_gen.statistics import dataset_statistics
from posenet_lab.configs import compose as compose_config
from posenet_lab.geometry import Intrinsics

from .helpers import read_all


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


def test_in_process_generation_keeps_the_callers_threads(generate_cfg):
    import torch

    from data_gen.generate import generate

    before = torch.get_num_threads()
    generate(generate_cfg("num_pairs=4"))
    assert torch.get_num_threads() == before


@pytest.mark.skipif(torch.cuda.is_available(), reason="checks the message of a machine without CUDA")
def test_a_cuda_renderer_without_cuda_fails_before_anything_is_created(generate_cfg, tmp_path):
    cfg = generate_cfg("renderer=torch", "device=cuda", out=tmp_path / "data")
    with pytest.raises(ConfigError, match="device='cuda', but this torch has no usable CUDA device"):
        generate(cfg)
    assert not (tmp_path / "data").exists()
    with pytest.raises(ConfigError, match="device='gpu0' is not a torch device"):
        generate(generate_cfg("renderer=torch", "device=gpu0", out=tmp_path / "data"))
