"""Simulated flights (``python -m data_gen.simulate``): written, read back by the project's own readers, and checked.

Tiny flights (a second or less, 10 fps, few renders per exposure) keep these fast; the presets' speeds are
checked over their full minute from the trajectory alone (no rendering).
"""

from __future__ import annotations

import hashlib
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

from data_gen import simulate as fly
from data_gen.config import ConfigError
from data_gen.flights.camera_rig import CAMERA_TILTS_DEG, cam_R_body
from data_gen.flights.sensors import true_range
from data_gen.flights.settings import validate_flight
from data_gen.flights.trajectory import GRAVITY
from posenet_lab.configs import compose
from posenet_lab.geometry import (
    Intrinsics,
    homography_from_rtn,
    pixel_homography,
    relative_pose,
    rotation_to_euler,
    warp_by_homography,
)
from posenet_lab.sequences import open_sequence

REPO = Path(__file__).resolve().parents[2]
PAPER_FLIGHTS = {"flight1": (0.3, 1.3), "flight2": (0.6, 2.5), "flight3": (1.2, 3.2), "flight4": (1.4, 3.9)}
PRESETS = ["hover", "figure8", "shuttle", *PAPER_FLIGHTS]
# One second of the preset's own motion: no hover at the start (start.*), so every pair moves.
TINY = ["duration_s=1.0", "camera_timing.fps=10", "render.renders_per_exposure=4", "progress=false",
        "floor.tile_px=128", "start.hover_s=0", "start.ramp_s=0"]


def tiny_cfg(out: Path, *overrides: str):
    return compose("fly", [f"out={out}", *TINY, *overrides])


def file_digests(root: Path) -> dict[str, str]:
    return {str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob("*")) if p.is_file()}


# --------------------------------------------------------------------------------------------- trajectory


@pytest.mark.parametrize("preset", list(PAPER_FLIGHTS))
def test_presets_match_the_papers_distance_scaled_speeds(preset):
    """Mean / max |v|/h over the full minute, from the trajectory alone, within 10 % of the paper's table."""
    cfg = compose("fly", [f"flight={preset}", "out=unused"])
    trajectory = validate_flight(cfg.flight)
    t = np.arange(0.0, float(cfg.duration_s), 1.0 / float(cfg.imu.rate_hz))
    position, velocity, _ = trajectory.kinematics(t)
    ratio = np.linalg.norm(velocity, axis=1) / -position[:, 2]
    mean, peak = PAPER_FLIGHTS[preset]
    assert ratio.mean() == pytest.approx(mean, rel=0.10)
    assert ratio.max() == pytest.approx(peak, rel=0.10)
    assert 1.0 <= (-position[:, 2]).min() and (-position[:, 2]).max() <= 3.0  # heights of 1-3 m


def test_a_flight_starts_with_a_still_hover_and_eases_into_its_preset():
    """start.hover_s still (zero velocity and body rates: the gyro reads its bias alone), then start.ramp_s with
    continuous acceleration, then the preset itself, shifted by hover_s + ramp_s / 2."""
    started = compose("fly", ["flight=flight3", "out=unused", "start.hover_s=2", "start.ramp_s=2"])
    plan = fly.simulate(started, check_out=False).plan
    s, t = plan.states, plan.states.t
    hover = t < 2.0
    assert np.abs(s.velocity[hover]).max() == 0 and np.abs(s.body_rates[hover]).max() < 1e-12
    np.testing.assert_allclose(s.specific_force[hover], [[0, 0, -GRAVITY]] * hover.sum(), atol=1e-12)
    jumps = np.abs(np.diff(s.acceleration, axis=0)).max()
    assert jumps < 0.1, jumps  # m/s^2 per 5 ms sample (the preset's own largest: 0.054; leaving a hover at the
    # preset's first speed, 3.9 m/s, in one sample would be a step of 780)
    preset = validate_flight(started.flight, float(started.vehicle.drag_per_s))
    after = t > 4.0
    np.testing.assert_allclose(s.position[after], preset.positions(t[after] - 3.0), atol=1e-9)
    turning = fly.simulate(compose("fly", ["flight=hover", "out=unused", "flight.yaw_rate_deg_s=20", "duration_s=6"]),
                           check_out=False).plan.states
    assert np.abs(turning.body_rates[turning.t < 2.0]).max() == 0  # a yaw rate starts with the preset's clock
    assert np.degrees(turning.body_rates[turning.t > 4.0, 2]).mean() == pytest.approx(20, abs=1e-3)
    with pytest.raises(ConfigError, match="start.hover_s=1.0 needs start.ramp_s > 0"):
        fly.simulate(compose("fly", ["out=unused", "start.hover_s=1.0", "start.ramp_s=0"]), check_out=False)


def test_a_random_heading_turns_the_whole_flight_about_its_start():
    """start.heading=random: path and heading turned by one angle drawn from the seed; speeds, heights and tilts,
    which a turn about the vertical leaves alone, unchanged."""
    base = ["flight=flight3", "out=unused", "seed=1", "duration_s=20"]
    preset = fly.simulate(compose("fly", base), check_out=False).plan.states
    turned = fly.simulate(compose("fly", [*base, "start.heading=random"]), check_out=False).plan.states

    def yaw(s):
        return np.arctan2(s.world_R_body[:, 1, 0], s.world_R_body[:, 0, 0])

    angle = float(np.angle(np.exp(1j * (yaw(turned)[0] - yaw(preset)[0]))))
    assert abs(angle) > 0.1
    np.testing.assert_allclose(np.angle(np.exp(1j * (yaw(turned) - yaw(preset) - angle))), 0.0, atol=1e-9)
    c, s = np.cos(angle), np.sin(angle)
    d = preset.position[:, :2] - preset.position[0, :2]
    np.testing.assert_allclose(turned.position[:, :2] - turned.position[0, :2], d @ np.array([[c, -s], [s, c]]).T,
                               atol=1e-9)
    for field in ("height", "tilt_deg"):
        np.testing.assert_allclose(getattr(turned, field), getattr(preset, field), atol=1e-9)
    np.testing.assert_allclose(turned.body_rates[:, 2], preset.body_rates[:, 2], atol=1e-9)


def test_the_imu_draws_its_turn_on_biases_per_seed_and_imu_ideal_has_none():
    """imu=mems (the default): biases drawn per flight with imu.*_turn_on_std; imu=ideal: they start at the fixed
    offsets, and the noise streams are the same draws either way."""
    base = ["flight=hover", "out=unused", "duration_s=1"]
    draws = np.array([fly.simulate(compose("fly", [*base, f"seed={seed}"]), check_out=False).imu.gyro_bias[0]
                      for seed in range(40)])
    assert 0.007 < draws.std() < 0.013 and len(np.unique(draws[:, 0])) == 40  # imu.gyro_turn_on_std 0.01 rad/s
    mems = fly.simulate(compose("fly", base), check_out=False).imu
    ideal = fly.simulate(compose("fly", [*base, "imu=ideal"]), check_out=False).imu
    np.testing.assert_array_equal(ideal.gyro_bias[0], 0.0)
    np.testing.assert_allclose(mems.gyro - mems.gyro_bias, ideal.gyro - ideal.gyro_bias, atol=1e-12)
    assert np.abs(mems.accel_bias[0]).max() > 1e-3


@pytest.mark.parametrize("preset", PRESETS)
def test_every_preset_is_flyable(preset, tmp_path):
    """Height, tilt and heading checks pass over the full minute (at a coarser rate to stay quick)."""
    sim = fly.simulate(compose("fly", [f"flight={preset}", f"out={tmp_path / 'x'}", "imu.rate_hz=25",
                                       "range_finder.rate_hz=5"]))
    assert sim.plan.states.tilt_deg.max() < 45 and sim.plan.states.height.min() > 0.5
    assert len(sim.plan.frame_ns) == 1800 and not (tmp_path / "x").exists()  # one minute at 30 fps, nothing written


def test_attitude_rates_and_specific_force_agree_with_the_motion(tmp_path):
    cfg = compose("fly", ["flight=figure8", f"out={tmp_path}", "duration_s=3", "imu.rate_hz=100",
                          "vehicle.drag_per_s=0", "start.hover_s=0.5", "start.ramp_s=1.0"])
    plan = fly.simulate(cfg).plan
    s = plan.states
    # Thrust along the body's up axis and no drag: the specific force has no body x / y component.
    np.testing.assert_allclose(s.specific_force[:, :2], 0.0, atol=1e-9)
    thrust = s.acceleration - np.array([0.0, 0.0, GRAVITY])
    np.testing.assert_allclose(np.einsum("nij,nj->ni", s.world_R_body, s.specific_force), thrust, atol=1e-9)
    # Yaw along the path (flight.yaw=velocity; the horizontal velocity once moving): the body's Z-Y-X yaw.
    euler = rotation_to_euler(torch.as_tensor(s.world_R_body.transpose(0, 2, 1))).numpy()
    path = plan.trajectory.path_velocity(s.t)
    heading = np.arctan2(path[:, 1], path[:, 0])
    moving = np.linalg.norm(s.velocity[:, :2], axis=1) > 0.05
    np.testing.assert_allclose(heading[moving], np.arctan2(s.velocity[moving, 1], s.velocity[moving, 0]), atol=1e-9)
    np.testing.assert_allclose(np.angle(np.exp(1j * (euler[:, 2] - heading))), 0.0, atol=1e-9)
    # Body rates: the attitude's derivative (central differences of the rotation).
    dt = 1e-5
    ahead = plan.trajectory.states(s.t + dt).world_R_body
    behind = plan.trajectory.states(s.t - dt).world_R_body
    skew = np.einsum("nji,njk->nik", s.world_R_body, (ahead - behind) / (2 * dt))
    rates = np.stack([skew[:, 2, 1], skew[:, 0, 2], skew[:, 1, 0]], axis=1)
    np.testing.assert_allclose(rates, s.body_rates, atol=1e-7)
    assert np.abs(s.body_rates).max() > 0.3  # the check is not vacuous
    # Velocity is the position's derivative.
    p = plan.trajectory.positions
    np.testing.assert_allclose((p(s.t + dt) - p(s.t - dt)) / (2 * dt), s.velocity, atol=1e-8)


def test_rotor_drag_is_what_the_accelerometer_reads_in_the_body_plane(tmp_path):
    """With drag k, the specific force's body x / y are -k times the body velocity's (the drag model), its z is the
    thrust, and the world acceleration is gravity + thrust + drag: the motion is unchanged, the attitude tilts."""
    k = 0.4
    base = ["flight=figure8", f"out={tmp_path}", "duration_s=3", "imu.rate_hz=100"]
    s = fly.simulate(compose("fly", [*base, f"vehicle.drag_per_s={k}"])).plan.states
    free = fly.simulate(compose("fly", [*base, "vehicle.drag_per_s=0"])).plan.states
    np.testing.assert_allclose(s.position, free.position, atol=1e-12)  # the same path, flown against drag
    body_v = np.einsum("nji,nj->ni", s.world_R_body, s.velocity)
    np.testing.assert_allclose(s.specific_force[:, :2], -k * body_v[:, :2], atol=1e-9)
    assert np.abs(body_v[:, :2]).max() > 1.0  # fast enough that the check means something
    thrust = s.world_R_body[:, :, 2] * s.specific_force[:, 2:]  # along body z: -T z_b
    drag = -k * np.einsum("nij,nj->ni", s.world_R_body[:, :, :2], body_v[:, :2])
    np.testing.assert_allclose(np.array([0.0, 0.0, GRAVITY]) + thrust + drag, s.acceleration, atol=1e-9)
    assert np.abs(s.tilt_deg - free.tilt_deg).max() > 1.0


def test_imu_at_rest_reads_minus_g_along_body_down_plus_noise(tmp_path):
    still = ["flight=hover", "flight.terms=[]", f"out={tmp_path}", "duration_s=20", "flight.yaw_deg=30", "imu=ideal"]
    exact = fly.simulate(compose("fly", [*still, "imu.gyro_noise_density=0", "imu.gyro_random_walk=0",
                                         "imu.accel_noise_density=0", "imu.accel_random_walk=0"]))
    np.testing.assert_allclose(exact.imu.accel, np.tile([0.0, 0.0, -GRAVITY], (len(exact.imu.accel), 1)),
                               atol=1e-12)
    np.testing.assert_allclose(exact.imu.gyro, 0.0, atol=1e-12)
    cfg = compose("fly", still)
    noisy = fly.simulate(cfg)
    rate = float(cfg.imu.rate_hz)
    accel_sigma = float(cfg.imu.accel_noise_density) * np.sqrt(rate)
    gyro_sigma = float(cfg.imu.gyro_noise_density) * np.sqrt(rate)
    residual = noisy.imu.accel - noisy.imu.accel_bias - [0.0, 0.0, -GRAVITY]
    np.testing.assert_allclose(residual.std(axis=0), accel_sigma, rtol=0.05)
    np.testing.assert_allclose((noisy.imu.gyro - noisy.imu.gyro_bias).std(axis=0), gyro_sigma, rtol=0.05)
    np.testing.assert_allclose(noisy.imu.accel.mean(axis=0), [0.0, 0.0, -GRAVITY], atol=0.05)
    # The biases random-walk from their initial values with Kalibr's sqrt(t) growth (loose: one sample path).
    drift = noisy.imu.accel_bias[-1] - noisy.imu.accel_bias[0]
    assert np.all(np.abs(drift) < 5 * float(cfg.imu.accel_random_walk) * np.sqrt(20.0))
    assert np.any(drift != 0)
    # The range finder at rest reads the height along the body's down axis.
    np.testing.assert_allclose(noisy.range_m.mean(), 1.0, atol=3 * float(cfg.range_finder.noise_m))


# --------------------------------------------------------------------------------------------- settings


@pytest.mark.parametrize(
    ("override", "setting"),
    [
        ("format=kitti", "format"),
        ("seed=-1", "seed"),
        ("camera=sideways", "camera"),
        ("camera_timing.exposure_s=0.2", "camera_timing.exposure_s"),
        ("render.renders_per_exposure=0", "render.renders_per_exposure"),
        ("render.renderer=vulkan", "render.renderer"),
        ("imu.gyro_noise_density=-1", "imu.gyro_noise_density"),
        ("imu.rate_hz=0", "imu.rate_hz"),
        ("range_finder.noise_m=-0.1", "range_finder.noise_m"),
        ("mount.lever_arm_m=[0,0]", "mount.lever_arm_m"),
        ("flight.yaw=sideways", "flight.yaw"),
        ("flight.terms.0.period_s=0", "flight.terms[0].period_s"),
        ("flight.terms.0.axis=w", "flight.terms[0].axis"),
        ("flight.height_m=0.1", "limits.min_height_m"),
        ("flight=shuttle flight.yaw=velocity duration_s=10", "flight.yaw=velocity"),
        ("flight=figure8 flight.terms.0.period_s=2", "limits.max_tilt_deg"),
        ("format=uzh_fpv uzh_fpv.distortion_coeffs=[0.1]", "uzh_fpv.distortion_coeffs"),
        ("euroc.intrinsics.fx=-159.5", "euroc.intrinsics.fx must be positive, got -159.5"),
        ("format=uzh_fpv uzh_fpv.intrinsics=[-275,275,315,242]",
         "uzh_fpv.intrinsics=[-275, 275, 315, 242] must start with positive focal lengths fu, fv"),
        ("format=uzh_fpv uzh_fpv.intrinsics=[275,275,315]",
         "uzh_fpv.intrinsics must be a list of 4 finite numbers, got [275, 275, 315]"),
        ("duration_s=1e9", "duration_s=1e+09 would need about"),  # refused before allocating
        ("format=euroc camera=tilted45 flight=figure8", "render.max_ray_angle_deg"),
        *([("render.renderer=torch render.device=cuda", "render.device='cuda', but this torch has no usable CUDA")]
          if not torch.cuda.is_available() else []),
    ],
)
def test_bad_settings_fail_before_any_work_naming_the_setting(tmp_path, override, setting):
    out = tmp_path / "flight"
    cfg = tiny_cfg(out, *override.split())
    with pytest.raises(ConfigError, match=re.escape(setting)):
        fly.fly(cfg)
    assert not out.exists()


def test_an_existing_flight_is_not_overwritten_by_default(tmp_path):
    (tmp_path / "keep.txt").write_text("x")
    with pytest.raises(ConfigError, match="overwrite=true"):
        fly.fly(tiny_cfg(tmp_path))
    with pytest.raises(ConfigError, match="out must be set"):
        fly.fly(compose("fly", TINY))


# --------------------------------------------------------------------------------------------- round trips


def photometric_errors(image1: np.ndarray, image2: np.ndarray, pose1: np.ndarray, pose2: np.ndarray, K,
                       mask1: np.ndarray | None = None, mask2: np.ndarray | None = None) -> tuple[float, float]:
    """Mean |I1 - warped I2| (images in [0, 1]) after warping image 2 into camera 1 with the ground-truth plane
    homography, and after the rotation alone (derotated); both over the pixels valid in both warps."""
    R, t, n = relative_pose(torch.as_tensor(pose1[None]), torch.as_tensor(pose2[None]))
    K = torch.as_tensor(K, dtype=torch.float64)
    img1 = torch.as_tensor(image1, dtype=torch.float64)[None, None] / 255.0
    img2 = torch.as_tensor(image2, dtype=torch.float64)[None, None] / 255.0
    src = img2 if mask2 is None else torch.cat([img2, torch.as_tensor(mask2, dtype=torch.float64)[None, None]], 1)
    warped = {}
    for name, translation in (("full", t), ("derotated", torch.zeros_like(t))):
        H = pixel_homography(homography_from_rtn(R, translation, n), K)
        out, valid = warp_by_homography(src, H)
        if mask2 is not None:
            valid = valid * (out[:, 1:] > 0.999)
        warped[name] = (out[:, :1], valid)
    valid = warped["full"][1] * warped["derotated"][1]
    if mask1 is not None:
        valid = valid * torch.as_tensor(mask1, dtype=torch.float64)[None, None]
    assert valid.mean() > 0.3, "too few pixels seen by both frames"
    return tuple(float(((img1 - warped[k][0]).abs() * valid).sum() / valid.sum()) for k in ("full", "derotated"))


def pose_rows(sequence, t: np.ndarray) -> np.ndarray:
    cam_R_world, centres = sequence.camera_poses(t)
    return np.concatenate([rotation_to_euler(torch.as_tensor(cam_R_world)).numpy(), centres], axis=1)


def check_ground_truth(sequence, plan, velocity_atol: float) -> None:
    truth, s = sequence.ground_truth, plan.states
    np.testing.assert_array_equal(truth.t, plan.imu_ns * 1e-9)
    np.testing.assert_allclose(truth.position, s.position, rtol=0, atol=1e-12)
    np.testing.assert_allclose(truth.world_R_imu, s.world_R_body, rtol=0, atol=1e-12)
    inner = slice(20, -20)
    np.testing.assert_allclose(truth.velocity[inner], s.velocity[inner], rtol=0, atol=velocity_atol)
    np.testing.assert_allclose(sequence.cam_T_imu, plan.cam_T_imu, rtol=0, atol=1e-12)


def test_euroc_down_camera_flight_reads_back_and_its_homography_explains_the_frames(tmp_path):
    out = tmp_path / "sim_euroc"
    cfg = tiny_cfg(out, "flight=figure8", "format=euroc", "camera=down", "seed=3")
    summary = fly.fly(cfg)
    sim = fly.simulate(cfg, check_out=False)  # what was simulated (the same seed: the same readings)
    plan = sim.plan
    sequence = open_sequence(out)
    assert sequence.format == "euroc" and summary["frames"] == len(sequence.frames) == 10
    assert (sequence.camera.width, sequence.camera.height) == (320, 224)
    assert (sequence.camera.fx, sequence.camera.cx, sequence.camera.cy) == (159.5, 159.5, 111.5)
    np.testing.assert_array_equal(sequence.frames.t, plan.frame_ns * 1e-9)
    check_ground_truth(sequence, plan, velocity_atol=1e-12)  # EuRoC stores the velocity: exact
    np.testing.assert_array_equal(sequence.imu.gyro, sim.imu.gyro)
    np.testing.assert_array_equal(sequence.imu.accel, sim.imu.accel)
    ranges = np.loadtxt(out / "mav0" / "range0" / "data.csv", delimiter=",", comments="#")
    np.testing.assert_array_equal(ranges[:, 1], sim.range_m)
    np.testing.assert_array_equal(sequence.range_finder.distance, sim.range_m)  # read back by the reader
    np.testing.assert_array_equal(sequence.range_finder.t, plan.range_ns * 1e-9)
    range_states = plan.trajectory.states(plan.relative(plan.range_ns))
    assert np.abs(ranges[:, 1] - true_range(range_states)).max() < 5 * float(cfg.range_finder.noise_m)
    gt = np.loadtxt(out / "mav0" / "state_groundtruth_estimate0" / "data.csv", delimiter=",", comments="#")
    np.testing.assert_array_equal(gt[:, 11:14], sim.imu.gyro_bias)

    # The down camera's optical axis is the body's down axis.
    np.testing.assert_allclose(sequence.cam_R_imu[2], [0.0, 0.0, 1.0], atol=1e-15)
    K = Intrinsics().matrix().numpy()
    ratios = []
    for k in range(len(sequence.frames) - 1):
        t = sequence.frames.t[k : k + 2]
        poses = pose_rows(sequence, t)
        full, derotated = photometric_errors(sequence.frames[k], sequence.frames[k + 1], poses[0], poses[1], K)
        ratios.append(full / derotated)
    print(f"euroc down: photometric error ratio (homography / derotated) mean {np.mean(ratios):.3f} "
          f"max {np.max(ratios):.3f}")
    assert max(ratios) < 0.2


def test_uzh_fpv_tilted_fisheye_flight_reads_back_and_undistorts_to_the_network_camera(tmp_path):
    from posenet_lab.sequences.undistort import Resampler

    out = tmp_path / "indoor_45_sim"
    overrides = ["flight=flight3", "format=uzh_fpv", "camera=tilted45", "duration_s=0.6"]
    cfg = tiny_cfg(out, *overrides)
    fly.fly(cfg)
    sim = fly.simulate(cfg, check_out=False)
    plan = sim.plan
    sequence = open_sequence(out)
    camera = sequence.camera
    assert sequence.format == "uzh_fpv" and camera.distortion == "equidistant"
    assert (camera.width, camera.height) == (640, 480) and camera.fx == 275.46015578667294
    assert camera.coefficients == (-6.545154718304953e-06, -0.010379525898159981, 0.014935312423953146,
                                   -0.005639061406567785)
    assert sequence.timeshift_cam_imu == -0.01484888826656275
    np.testing.assert_allclose(sequence.frames.t, plan.frame_ns * 1e-9, rtol=0, atol=1e-12)
    # UZH-FPV has no velocity column: the reader differentiates and smooths the positions.
    check_ground_truth(sequence, plan, velocity_atol=0.02)
    np.testing.assert_allclose(sequence.imu.gyro, sim.imu.gyro, rtol=0, atol=1e-15)  # FLU in the file, FRD back
    np.testing.assert_allclose(sequence.imu.accel, sim.imu.accel, rtol=0, atol=1e-13)
    # The camera looks 45 deg forward of the body's down axis.
    optical_axis = sequence.cam_R_imu[2]
    assert np.degrees(np.arccos(optical_axis[2])) == pytest.approx(CAMERA_TILTS_DEG["tilted45"])
    assert optical_axis[0] > 0
    np.testing.assert_allclose(sequence.cam_R_imu, cam_R_body("tilted45"), atol=1e-15)

    target = Intrinsics()
    resampler = Resampler(camera, target)
    mask = resampler.valid_mask().astype(np.float64)
    K = target.matrix().numpy()
    ratios = []
    for k in range(len(sequence.frames) - 1):
        poses = pose_rows(sequence, sequence.frames.t[k : k + 2])
        image1, image2 = resampler(sequence.frames[k]), resampler(sequence.frames[k + 1])
        full, derotated = photometric_errors(image1, image2, poses[0], poses[1], K, mask, mask)
        ratios.append(full / derotated)
    print(f"uzh_fpv tilted45: photometric error ratio (homography / derotated) mean {np.mean(ratios):.3f} "
          f"max {np.max(ratios):.3f}")
    assert max(ratios) < 0.2


@pytest.mark.parametrize("preset,overrides", [
    *[(preset, ["format=euroc", "camera=down"]) for preset in PRESETS],
    ("flight3", ["format=uzh_fpv", "camera=tilted45", "duration_s=0.6"]),
])
def test_ground_truth_as_the_prediction_has_no_error_along_every_preset(tmp_path, preset, overrides):
    """Conventions along a flight, written and read back: the ground-truth translation (``prior=truth``'s
    ``oracle``) turned into v/d is the ground truth's v/d, with Madgwick's attitude as the network's input."""
    from posenet_lab.fly import fly as fly_eval

    out = tmp_path / "sim"
    fly.fly(tiny_cfg(out, f"flight={preset}", *overrides))
    metrics = fly_eval(compose("fly_eval", [f"sequence={out}", f"out={tmp_path / 'eval'}", "prior=truth",
                                            "attitude=madgwick", "+attitude_settings.gyro_bias=none",
                                            "plots=false"]))
    assert metrics["oracle"]["rmse_v_over_d"] < 1e-3 and metrics["oracle"]["failure_rate"] == 0
    assert metrics["zero"]["rmse_v_over_d"] > 10 * metrics["oracle"]["rmse_v_over_d"]
    # The check that can fail: the ground-truth homography explains the frames (every pair moves but hover's).
    check = metrics["conventions"]
    if preset == "hover":
        assert check["pairs"] == 0 and check["passed"] is None
    else:
        assert check["pairs"] >= 5 and check["ratio"] < 0.2 and check["passed"], check


def test_the_conventions_check_fails_where_the_oracle_cannot_see_a_wrong_extrinsic(tmp_path):
    """A camera calibration turned 180 degrees about the optical axis: the oracle's prediction and its score come
    from the same (wrong) ground truth and agree, but the ground-truth warp no longer explains the frames."""
    from posenet_lab.fly import fly as fly_eval

    out = tmp_path / "sim"
    fly.fly(tiny_cfg(out, "flight=flight3"))
    sensor = out / "mav0" / "cam0" / "sensor.yaml"
    right = "data: [0.0, -1.0, 0.0, 0.05, 1.0, 0.0, 0.0, 0.0,"
    assert right in sensor.read_text()
    sensor.write_text(sensor.read_text().replace(right, "data: [0.0, 1.0, 0.0, 0.05, -1.0, 0.0, 0.0, 0.0,"))
    metrics = fly_eval(compose("fly_eval", [f"sequence={out}", f"out={tmp_path / 'eval'}", "prior=truth",
                                            "+attitude_settings.gyro_bias=none", "plots=false"]))
    assert metrics["oracle"]["rmse_v_over_d"] < 1e-3
    assert metrics["conventions"]["ratio"] > 0.5 and metrics["conventions"]["passed"] is False


def test_same_command_same_bytes(tmp_path):
    """The command line writes byte for byte what an in-process run with the same settings writes."""
    out = tmp_path / "run"
    args = ["flight=shuttle", "format=uzh_fpv", "camera=down", "seed=7", "duration_s=0.25", "camera_timing.fps=10",
            "render.renders_per_exposure=2", "progress=false", "floor.tile_px=128"]
    fly.fly(compose("fly", [f"out={out}", *args]))
    first = file_digests(out)
    assert "provenance.yaml" in first and "left_images.txt" in first
    result = subprocess.run([sys.executable, "-m", "data_gen.simulate", f"out={out}", "overwrite=true", *args,
                             f"hydra.run.dir={tmp_path / 'hydra'}"], cwd=REPO,
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    assert file_digests(out) == first  # run settings (out, overwrite, progress) are not part of the provenance


def test_the_closed_loops_renders_interpolate_the_logged_poses():
    """Renders between two logged 200 Hz poses take the pose at their own time, not the next sample's."""
    from data_gen.flights import camera_rig as cam
    from data_gen.flights.quadrotor import render_poses

    cfg = compose("fly", ["flight=shuttle", "out=unused", "start.hover_s=0", "start.ramp_s=0", "duration_s=1"])
    plan = fly.simulate(cfg, check_out=False).plan
    s = plan.states
    log = [(t, p, R) for t, p, R in zip(s.t, s.position, s.world_R_body)]
    times = np.linspace(0.2, 0.3, 37)  # between the samples
    position, _, world_R_body = plan.trajectory.kinematics(times)
    truth = cam.camera_poses(position, world_R_body, plan.cam_T_imu)
    error = np.abs(render_poses(log, times, plan.cam_T_imu) - truth)[:, 3:].max()
    assert error < 1e-4, error  # m; the pose 0-5 ms later at up to 4 m/s is up to 2e-2 m off
