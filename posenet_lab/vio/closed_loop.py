"""Fly a simulated quadrotor on the VIO: ``python -m posenet_lab.vio.closed_loop run=RUN_DIR
flight=hover|figure8|shuttle [duration_s=20] [state=vio|truth] [vio.*=...] [controller.*=...]``
(``conf/vio_closed_loop.yaml``).

The quadrotor of the flight simulator (:mod:`data_gen.flights`: linear rotor drag ``vehicle.drag_per_s``, its IMU
and range finder noise, the same floor and renderer) is integrated at the IMU rate. A PID position / velocity
controller with drag compensation commands thrust and attitude to follow the flight preset; the attitude follows
its command with a first-order lag. The controller sees only the VIO's estimate (``state=vio``: Madgwick attitude,
EKF velocity and height, x / y integrated from the velocity) or the true state (``state=truth``, the reference).
Frames are rendered as it flies, with exposure blur, and the network refines the filter's prior on each.

A frame is rendered once its exposure has ended and fused then (half an exposure, 10 ms, after its timestamp): the
filter uses its state at that moment, as a flight computer would. A run whose tracking error exceeds
``limits.max_tracking_error_m``, or whose height or tilt leaves the limits, stops with a message after writing what
it has. Writes ``RUN_DIR/vio/closed_loop/<flight>/``: ``metrics.json`` (tracking RMSE against the reference with the
VIO and with the true state in the loop, the estimate's error, time per frame), ``trajectory.png`` (the paper's Fig.
"trajectory": reference, true path and estimate, top view), ``tracking.png`` and TUM files.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import hydra
import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf

from data_gen.flights.quadrotor import Body, Controller, render_poses
from data_gen.flights.sensors import turn_on_biases
from data_gen.flights.simulator import STREAM_TURN_ON, all_render_poses, make_renderer, simulate
from data_gen.sensor import sensor_rng
from data_gen.textures import build_texture_source
from posenet_lab.cli import reports_errors
from posenet_lab.configs import CONF_DIR, is_number
from posenet_lab.methods import MethodError, MethodSettings
from posenet_lab.runs import resolve_run
from posenet_lab.flight.attitude import REST_S
from posenet_lab.geometry.frames import NED_R_ZUP, homo8_from_rotations, quaternion_to_rotation, rotation_to_quaternion

from .estimator import VioSettings, bias_std, settings_from
from .filter import DragVIO
from .measurements import VioError, build_vision, measure_with, measurement_names, needs_truth
from .metrics import plot_top_view, write_tum
from .model import GRAVITY, DragModel, PairGeometry

STATES = ("vio", "truth")


class Diverged(VioError):
    """The closed loop left its limits (the message says which, when and by how much)."""


def closed_loop(cfg: DictConfig) -> dict:
    """Fly ``cfg.flight`` with ``cfg.state`` in the loop (and, with ``compare_truth``, again with the true state)."""
    settings, controller_cfg = checked_settings(cfg)
    run_dir = resolve_run(cfg.run)
    fly_cfg = OmegaConf.merge(cfg, {"out": str(cfg.out or "unused"), "format": "euroc", "camera": "down"})
    sim = simulate(fly_cfg, check_out=False)  # validates the flight, vehicle, sensors and camera settings
    plan = sim.plan
    out = Path(cfg.out) if cfg.out else (run_dir or Path("outputs")) / "vio" / "closed_loop" / str(cfg.flight.name)
    name, method = build_measurement(cfg, run_dir, out, plan.camera)
    K = np.asarray(plan.camera.matrix(), dtype=np.float64)
    measure = None if method is None else measure_with(method, K, settings.predicted_sigma)
    textures = build_texture_source(fly_cfg.textures, int(cfg.seed))
    floor, renderer = make_renderer(plan, all_render_poses(plan), textures)

    runs = {str(cfg.state): fly_once(cfg, plan, renderer, measure, settings, use_truth=cfg.state == "truth")}
    if cfg.compare_truth and cfg.state != "truth":
        runs["truth"] = fly_once(cfg, plan, None, None, settings, use_truth=True)
    metrics = {"flight": str(cfg.flight.name), "duration_s": float(cfg.duration_s), "measurement": str(cfg.measurement),
               "vehicle_drag_per_s": float(cfg.vehicle.drag_per_s), "vio": OmegaConf.to_container(cfg.vio),
               "controller": controller_cfg,
               "provenance": {name: method.provenance} if method is not None and method.provenance else {}}
    write_outputs(out, runs, metrics, str(cfg.state), str(cfg.flight.name))
    print_summary(out, runs)
    diverged = [f"{name}: {r['metrics']['diverged']}" for name, r in runs.items() if r["metrics"].get("diverged")]
    if diverged:
        raise Diverged(f"the closed loop diverged ({'; '.join(diverged)}); what it flew is in {out}")
    return metrics


def checked_settings(cfg: DictConfig) -> tuple[VioSettings, dict]:
    """The filter's settings and the controller's, each checked before anything is simulated."""
    if str(cfg.state) not in STATES:
        raise VioError(f"state={cfg.state!r} is unknown; expected one of {list(STATES)}")
    settings = settings_from(cfg)
    controller_cfg = OmegaConf.to_container(cfg.controller)
    unknown = set(controller_cfg) - (set(Controller.__dataclass_fields__) - {"integral"})
    if unknown:
        raise VioError(f"controller has unknown settings {sorted(unknown)}")
    for key, value in controller_cfg.items():
        if not is_number(value) or value < 0:
            raise VioError(f"controller.{key}={value!r} must be a number >= 0")
    if not controller_cfg.get("attitude_time_constant_s", 1.0) > 0:
        raise VioError("controller.attitude_time_constant_s must be positive")
    return settings, controller_cfg


def build_measurement(cfg: DictConfig, run_dir: Path | None, out: Path, camera):
    """The vision measurement's name and method (``None`` for ``measurement=none``), refused where it cannot fly
    here: the oracle (no ground-truth pairs in a closed loop) or a network of another camera than the simulated
    one."""
    try:
        names = measurement_names(cfg.measurement, [])
        method_settings = MethodSettings.from_config(cfg, run_dir, out / "work")
    except MethodError as error:
        raise VioError(str(error)) from None
    method = build_vision(names[0], method_settings)
    if needs_truth(method):
        raise VioError("measurement=oracle needs ground-truth pairs, which the closed loop does not give; use network, "
                       "a feature method or none")
    takes = getattr(method, "camera", None)
    K = np.asarray(camera.matrix(), dtype=np.float64)
    if takes is not None and ((takes.height, takes.width) != (camera.height, camera.width)
                              or not np.allclose(takes.matrix().numpy(), K)):
        raise VioError(f"the network takes {takes.width}x{takes.height} images with K={takes.matrix().tolist()}"
                       f", the simulated camera is {camera.width}x{camera.height} (euroc.*): set euroc.* to "
                       "the network's camera")
    return names[0], method


def write_outputs(out: Path, runs: dict, metrics: dict, state: str, flight: str) -> None:
    """Each run's true path (and estimate) in TUM format, ``metrics.json`` and the two figures."""
    out.mkdir(parents=True, exist_ok=True)
    for name, result in runs.items():
        metrics[f"{name}_in_the_loop"] = result["metrics"]
        write_tum(out / f"{name}_in_the_loop_true.tum", result["t"], result["p"], result["R"])
        if name != "truth":
            write_tum(out / f"{name}_in_the_loop_estimate.tum", result["t"], result["p_est"], result["R_est"])
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
    main_run = runs[state]
    tracks = {f"true path, {state} in the loop": main_run["p"]}
    if state != "truth":
        tracks["VIO estimate"] = main_run["p_est"]
        if "truth" in runs:
            tracks["true path, truth in the loop"] = runs["truth"]["p"]
    plot_top_view(out / "trajectory.png", tracks, main_run["p_ref"], f"closed loop, {flight}: reference "
                  "and flown", truth_label="reference")
    plot_tracking(out / "tracking.png", runs)


def print_summary(out: Path, runs: dict) -> None:
    """``CLOSED_LOOP_DIR`` and one line per run: tracking error, estimate error, time per frame, divergence."""
    print(f"CLOSED_LOOP_DIR {out}")
    for name, result in runs.items():
        m = result["metrics"]
        line = (f"  {name:5s} in the loop: tracking RMSE {m['tracking_rmse_m']:.3f} m (x, y, z "
                f"{np.round(m['tracking_rmse_m_xyz'], 3).tolist()})")
        if "estimate_rmse_m" in m:
            line += f", estimate error {m['estimate_rmse_m']:.3f} m"
        if m.get("time_per_frame_ms") is not None:
            line += f", time/frame {m['time_per_frame_ms']:.1f} ms (median {m['time_per_frame_ms_median']:.1f})"
        print(line + (f"; DIVERGED: {m['diverged']}" if m.get("diverged") else ""))


def fly_once(cfg: DictConfig, plan, renderer, measure, settings: VioSettings, use_truth: bool) -> dict:
    """One closed-loop flight; returns its history and metrics (a divergence ends it early, recorded)."""
    from ahrs.filters import Madgwick

    rng = np.random.default_rng([int(cfg.seed), 11])
    imu_cfg, dt = cfg.imu, 1.0 / float(cfg.imu.rate_hz)
    ref = plan.states  # the reference at the IMU times
    yaw_ref = np.arctan2(ref.world_R_body[:, 1, 0], ref.world_R_body[:, 0, 0])
    drag = float(cfg.vehicle.drag_per_s)
    controller = Controller(**OmegaConf.to_container(cfg.controller))
    body = Body(ref.position[0].copy(), ref.velocity[0].copy(), ref.world_R_body[0].copy())
    model = DragModel(settings.drag_per_s)
    cam_T_body = plan.cam_T_imu
    cam_R_body, body_p_cam = cam_T_body[:3, :3], -cam_T_body[:3, :3].T @ cam_T_body[:3, 3]
    # The VIO starts from the true initial state (the drone is switched on where it is), with its usual uncertainty.
    x0 = np.concatenate([body.R.T @ body.v, [-body.p[2]]])
    ekf = DragVIO(model, settings.noise, x0,
                  np.diag([settings.init_velocity_std**2] * 3 + [settings.init_height_std**2]),
                  settings.gate_probability, bias_std(settings, measure is not None))
    madgwick = Madgwick(gain=0.0005, frequency=float(cfg.imu.rate_hz))
    q = rotation_to_quaternion(NED_R_ZUP.T @ body.R)
    p_est = body.p.copy()
    # The IMU's biases at switch-on, drawn as the simulator draws them; the attitude filter subtracts the gyro's
    # mean over the first REST_S seconds (the hover before the manoeuvres), as the flight evaluation does.
    gyro_bias, accel_bias = turn_on_biases(imu_cfg, np.random.default_rng([int(cfg.seed), STREAM_TURN_ON]))
    gyro_sum, gyro_count, gyro_offset = np.zeros(3), 0, np.zeros(3)
    rest_s = min(REST_S, float(cfg.start.hover_s))  # no hover, no bias estimate
    range_every = max(1, int(round(float(cfg.imu.rate_hz) / float(cfg.range_finder.rate_hz))))
    fps, exposure = float(cfg.camera_timing.fps), plan.exposure_s  # the sensor's (sensor.exposure=auto: the light's)
    renders = int(cfg.render.renders_per_exposure)
    history = {k: [] for k in ("t", "p", "R", "p_est", "R_est", "p_ref", "v", "v_est")}
    pose_log: list[tuple[float, np.ndarray, np.ndarray]] = []  # (t, p, R) for rendering exposures
    next_frame, previous, frame_seconds = 0, None, []
    diverged = None
    limit = float(cfg.limits.max_tracking_error_m)
    for i in range(len(ref.t)):
        t = ref.t[i]
        R_est = NED_R_ZUP @ quaternion_to_rotation(q)
        v_est_world = R_est @ ekf.x[:3, 0]
        p_state, v_state = ((body.p, body.v) if use_truth
                            else (np.array([p_est[0], p_est[1], -ekf.x[3, 0]]), v_est_world))
        thrust, R_cmd = controller.command(dt, p_state, v_state, ref.position[i], ref.velocity[i], ref.acceleration[i],
                                           yaw_ref[i], drag)
        for key, value in (("t", t), ("p", body.p.copy()), ("R", body.R.copy()), ("p_est", p_state.copy()),
                           ("R_est", R_est), ("p_ref", ref.position[i]), ("v", body.v.copy()),
                           ("v_est", v_state.copy())):
            history[key].append(value)
        error = float(np.linalg.norm(body.p - ref.position[i]))
        tilt = float(np.degrees(np.arccos(np.clip(body.R[2, 2], -1, 1))))
        if error > limit or -body.p[2] < float(cfg.limits.min_height_m) or tilt > float(cfg.limits.max_tilt_deg):
            diverged = (f"at t={t:.2f} s: tracking error {error:.2f} m (limits.max_tracking_error_m={limit}), height "
                        f"{-body.p[2]:.2f} m, tilt {tilt:.1f} deg")
            break
        if i + 1 == len(ref.t):
            break
        a = body.step(dt, thrust, R_cmd, drag, float(controller.attitude_time_constant_s))
        pose_log.append((t + dt, body.p.copy(), body.R.copy()))
        if use_truth:
            continue
        # Sensors at the new time (the simulator's noise model).
        gyro_bias += float(imu_cfg.gyro_random_walk) * np.sqrt(dt) * rng.standard_normal(3)
        accel_bias += float(imu_cfg.accel_random_walk) * np.sqrt(dt) * rng.standard_normal(3)
        gyro = body.omega + gyro_bias + float(imu_cfg.gyro_noise_density) / np.sqrt(dt) * rng.standard_normal(3)
        accel = body.R.T @ (a - GRAVITY) + accel_bias + float(imu_cfg.accel_noise_density) / np.sqrt(dt) * \
            rng.standard_normal(3)
        tick = time.perf_counter()
        if t + dt < ref.t[0] + rest_s:  # still at rest: the bias estimate is the running mean
            gyro_sum, gyro_count = gyro_sum + gyro, gyro_count + 1
            gyro_offset = gyro_sum / gyro_count
        q = madgwick.updateIMU(q, gyr=gyro - gyro_offset, acc=accel, dt=dt)
        R_est = NED_R_ZUP @ quaternion_to_rotation(q)
        p_est[:2] += dt * (R_est @ ekf.x[:3, 0])[:2]
        ekf.propagate(dt, gyro, accel[2], R_est)
        ekf.update_accel(accel[:2])
        if (i + 1) % range_every == 0:
            distance = -body.p[2] / body.R[2, 2] + float(cfg.range_finder.noise_m) * rng.standard_normal()
            ekf.update_range(distance, R_est)
        filter_s = time.perf_counter() - tick
        # A frame whose exposure has ended: render it from the poses flown, fuse it.
        frame_t = next_frame / fps + exposure / 2
        if t + dt >= frame_t + exposure / 2 and measure is not None:
            times = frame_t - exposure / 2 + (np.arange(renders) + 0.5) * exposure / renders
            frame_rng = None if plan.sensor.is_ideal else sensor_rng([int(cfg.seed), next_frame])
            image = plan.sensor.capture(renderer(render_poses(pose_log, times, cam_T_body)), exposure,
                                        plan.sensor_gain, frame_rng)
            cam_R_world = cam_R_body @ R_est.T
            tick = time.perf_counter()
            if previous is not None:
                geometry = PairGeometry(1.0 / fps, R_est, cam_R_body, body_p_cam, previous[1], gyro, float(accel[2]))
                prior = ekf.predict_translation(geometry)
                pose = homo8_from_rotations(torch.as_tensor(cam_R_world), torch.as_tensor(previous[1]),
                                            torch.as_tensor(prior))[None]
                t_net, sigma, ok = measure(image, previous[0], pose)
                if ok:
                    ekf.update_translation(str(cfg.measurement), t_net, geometry, sigma)
                else:
                    ekf.skipped[str(cfg.measurement)] += 1
                frame_seconds.append(time.perf_counter() - tick + filter_s)
            previous = (image, cam_R_world)
            next_frame += 1
            pose_log = [entry for entry in pose_log if entry[0] >= frame_t + 1.0 / fps - exposure]
        if not np.isfinite(ekf.x).all():
            diverged = f"at t={t:.2f} s: the filter's state is not finite ({ekf.state})"
            break
    result = {k: np.asarray(v) for k, v in history.items()}
    error = result["p"] - result["p_ref"]
    metrics = {"seconds_flown": float(result["t"][-1] - result["t"][0]), "completed": diverged is None,
               "diverged": diverged, "tracking_rmse_m": float(np.sqrt(np.mean(np.sum(error**2, axis=1)))),
               "tracking_rmse_m_xyz": np.sqrt(np.mean(error**2, axis=0)).tolist(),
               "tracking_max_m": float(np.linalg.norm(error, axis=1).max())}
    if not use_truth:
        estimate_error = result["p_est"] - result["p"]
        metrics.update({"estimate_rmse_m": float(np.sqrt(np.mean(np.sum(estimate_error**2, axis=1)))),
                        "velocity_estimate_rmse_m_s": float(np.sqrt(np.mean(np.sum((result["v_est"] - result["v"])**2,
                                                                                   axis=1)))),
                        "time_per_frame_ms": float(np.mean(frame_seconds) * 1e3) if frame_seconds else None,
                        "time_per_frame_ms_median": float(np.median(frame_seconds) * 1e3) if frame_seconds else None,
                        "frames": len(frame_seconds) + (previous is not None),
                        "updates": {"accepted": dict(ekf.accepted), "rejected_by_gate": dict(ekf.rejected),
                                    "skipped_nan": dict(ekf.skipped)}})
    result["metrics"] = metrics
    return result


def plot_tracking(path: Path, runs: dict) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(10, 4))
    for name, result in runs.items():
        error = np.linalg.norm(result["p"] - result["p_ref"], axis=1)
        ax.plot(result["t"] - result["t"][0], error, lw=0.9, label=f"{name} in the loop")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("|position - reference| (m)")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


@hydra.main(version_base="1.3", config_path=str(CONF_DIR), config_name="vio_closed_loop")
@reports_errors
def main(cfg: DictConfig) -> None:
    closed_loop(cfg)


if __name__ == "__main__":
    main()
