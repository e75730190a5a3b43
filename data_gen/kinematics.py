"""The simulated camera's motion (paper section II-C, ``docs/conventions.md``).

Per pair we draw an initial attitude, a distance-scaled velocity in the heading frame (the world frame rotated
by the current yaw) and body rates, both constant over the pair, and integrate with forward Euler at ``dt``.
Camera 1 starts at height 1 (``z = -1``), so velocities are in distances per second. Image 1 integrates the
renders at steps ``0 .. n_exp - 1``, image 2 those at ``n_int .. n_int + n_exp - 1``, where
``n_exp = round(exposure / dt)`` and ``n_int = round(1 / (fps dt))``. An image's *start* and *end* poses are
its first and last render.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from posenet_lab.geometry import euler_rates_from_trig


@dataclass
class Motion:
    """One pair's random draw: ``(3,)`` arrays in radians, distances per second and rad/s; exposure in s."""

    euler0: np.ndarray
    velocity_heading: np.ndarray
    body_rates: np.ndarray
    exposure_s: float


def _uniform(rng: np.random.Generator, ranges) -> np.ndarray:
    low = np.array([r[0] for r in ranges], dtype=np.float64)
    high = np.array([r[1] for r in ranges], dtype=np.float64)
    return low + (high - low) * rng.random(len(ranges))


def sample_motion(rng: np.random.Generator, cfg) -> Motion:
    """Draw one pair's motion from a ``data_gen`` preset (``cfg.attitude_deg``, ``velocity``, ...)."""
    att = cfg.attitude_deg
    euler0 = np.deg2rad(_uniform(rng, [att.roll, att.pitch, att.yaw]))
    vel = cfg.velocity
    if vel.mode == "box":
        velocity = _uniform(rng, [vel.x, vel.y, vel.z])
    else:  # "norm": a uniformly random direction with a fixed norm
        direction = rng.standard_normal(3)
        velocity = float(vel.norm) * direction / np.linalg.norm(direction)
    rates = cfg.body_rates_deg
    body_rates = np.deg2rad(_uniform(rng, [rates.x, rates.y, rates.z]))
    exposure = cfg.timing.exposure_s
    exposure_s = float(_uniform(rng, [exposure])[0])
    return Motion(euler0, velocity, body_rates, exposure_s)


def exposure_steps(exposure_s: float, dt: float) -> int:
    return max(1, int(round(exposure_s / dt)))


def interval_steps(fps: float, dt: float) -> int:
    return int(round(1.0 / (fps * dt)))


def integrate(motions: list[Motion], dt: float, num_steps: int) -> np.ndarray:
    """Integrate a batch of motions from camera 1's start pose ``[euler0, 0, 0, -1]``.

    The attitude is a recurrence, stepped one step at a time: its sines, cosines and tangents by torch, whose
    functions give an element the same bits whatever the shape and strides of its tensor (numpy's differ from them in
    the last bit for 0.1-0.2 % of arguments), and its arithmetic in numpy, the same IEEE operations at a fraction
    of torch's cost per call on a few numbers. The position then follows from every step's heading at once: the
    heading frame's velocity in the world, ``R_z(yaw)^T @ v`` written out, summed step after step in order.

    Returns:
        ``(B, num_steps, 6)`` float64 pose rows ``[roll, pitch, yaw, x, y, z]`` at steps ``0 .. num_steps - 1``.
    """
    euler = np.stack([m.euler0 for m in motions]).astype(np.float64)
    body_rates = np.stack([m.body_rates for m in motions]).astype(np.float64).T  # p, q, r: (B,) each
    eulers = np.empty((len(motions), num_steps, 3))
    for k in range(num_steps):
        eulers[:, k] = euler
        sin_roll = torch.sin(torch.from_numpy(euler[:, 0])).numpy()
        cos_roll, cos_pitch = torch.cos(torch.from_numpy(euler[:, :2])).numpy().T
        tan_pitch = torch.tan(torch.from_numpy(euler[:, 1])).numpy()
        rates = euler_rates_from_trig(sin_roll, cos_roll, tan_pitch, cos_pitch, *body_rates)
        euler = euler + dt * np.stack(rates, axis=-1)
    yaw = torch.from_numpy(eulers[..., 2])
    cos_yaw, sin_yaw = torch.cos(yaw).numpy(), torch.sin(yaw).numpy()  # (B, num_steps)
    velocity_heading = np.stack([m.velocity_heading for m in motions]).astype(np.float64)[:, None]  # (B, 1, 3)
    vx, vy, vz = velocity_heading[..., 0], velocity_heading[..., 1], velocity_heading[..., 2]
    velocity_world = np.stack(
        [cos_yaw * vx - sin_yaw * vy, sin_yaw * vx + cos_yaw * vy, np.broadcast_to(vz, cos_yaw.shape)], axis=-1)
    start = np.broadcast_to(np.array([0.0, 0.0, -1.0]), (len(motions), 1, 3))
    positions = np.add.accumulate(np.concatenate([start, dt * velocity_world[:, :-1]], axis=1), axis=1)
    return np.concatenate([eulers, positions], axis=-1)


def render_steps(exposure_n: int, interval_n: int) -> tuple[np.ndarray, np.ndarray]:
    """Integration-step indices of image 1's and image 2's renders."""
    steps1 = np.arange(exposure_n)
    return steps1, steps1 + interval_n
