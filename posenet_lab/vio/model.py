"""The VIO's models: a quadrotor with linear rotor drag, and what its sensors read (pure numpy, no filter state).

State ``x = [u, v, w, h]``: the IMU's velocity in the body frame (front-right-down, m/s) and its height above the
floor (m). The attitude ``world_R_body`` comes from the attitude filter (Madgwick) and enters as a known input, as in
the paper's estimator. World z points down (``docs/conventions.md``), so the height falls as the world z velocity rises.

Process (Abeywardena et al. 2013, "Improved state estimation in quadrotor MAVs: a novel drift-free velocity
estimator"): the rotors drag the body by ``-k`` times its velocity in the body's x-y plane, thrust is along body z,
so in the body frame ``dv/dt = [-k u, -k v, f_z] + world_R_bodyᵀ g - ω × v`` (``f_z`` the accelerometer's z, ``ω``
the gyro) and ``dh/dt = -(world_R_body v)_z``.

Measurements:

- accelerometer x, y (:func:`accel_model`): ``[-k u, -k v]``, the drag itself: what makes velocity observable
  without vision;
- range finder along body z (:func:`range_model`): ``h / world_R_body[2, 2]``;
- a translation between two frames (:func:`translation_model`, the paper's Eq. 2): current image as image 1, the
  previous as image 2, so ``t = cam2_R_world (C_1 - C_2) / d_1`` with camera centres ``C`` and the *current*
  camera height ``d_1``. The displacement over the frame interval ``Δt`` is predicted from the current state with
  the mean velocity ``v - Δt/2 · a`` (``a`` from the process model) and the lever arm of the camera.

Every Jacobian is analytic; ``tests/vio/test_vio.py`` checks each against finite differences.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from posenet_lab.baselines.motion import skew

GRAVITY = np.array([0.0, 0.0, 9.81])  # m/s², world z down
E3 = np.array([0.0, 0.0, 1.0])
STATE = ("u", "v", "w", "h")  # the order of the state vector


@dataclass(frozen=True)
class DragModel:
    """``drag_per_s``: the linear rotor drag over mass, ``k`` (1/s)."""

    drag_per_s: float

    @property
    def D(self) -> np.ndarray:
        """The drag's acceleration per body velocity, ``diag(-k, -k, 0)``."""
        return np.diag([-self.drag_per_s, -self.drag_per_s, 0.0])

    def body_acceleration(self, x: np.ndarray, f_z: float, world_R_body: np.ndarray) -> np.ndarray:
        """The IMU's acceleration in the body frame without the rotating-frame term: drag + thrust + gravity."""
        return self.D @ x[:3] + f_z * E3 + world_R_body.T @ GRAVITY

    def derivative(self, x: np.ndarray, gyro: np.ndarray, f_z: float, world_R_body: np.ndarray) -> np.ndarray:
        """``dx/dt`` of the process model."""
        v = x[:3]
        dv = self.body_acceleration(x, f_z, world_R_body) - np.cross(gyro, v)
        return np.concatenate([dv, [-(world_R_body[2] @ v)]])

    def propagate(self, x: np.ndarray, dt: float, gyro: np.ndarray, f_z: float,
                  world_R_body: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One Euler step of ``dt`` seconds: the new state and its Jacobian ``F`` (4 x 4) with respect to ``x``."""
        A = np.zeros((4, 4))
        A[:3, :3] = self.D - skew(gyro)
        A[3, :3] = -world_R_body[2]
        return x + dt * self.derivative(x, gyro, f_z, world_R_body), np.eye(4) + dt * A


def accel_model(x: np.ndarray, model: DragModel) -> tuple[np.ndarray, np.ndarray]:
    """Accelerometer x, y (m/s²) and their Jacobian ``(2, 4)``."""
    H = np.zeros((2, 4))
    H[0, 0] = H[1, 1] = -model.drag_per_s
    return H @ x, H


def range_model(x: np.ndarray, world_R_body: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The range finder's distance along body z to the floor (m) and its Jacobian ``(1, 4)``."""
    cos_tilt = float(world_R_body[2, 2])
    return np.array([x[3] / cos_tilt]), np.array([[0.0, 0.0, 0.0, 1.0 / cos_tilt]])


@dataclass(frozen=True)
class PairGeometry:
    """What the translation between the previous and the current frame depends on besides the state.

    Attributes:
        dt: the frame interval (s).
        world_R_body: the body's attitude at the current frame.
        cam_R_body: the camera's mounting (``cam_T_imu``'s rotation).
        body_p_cam: the camera's centre in the body frame (m).
        cam_prev_R_world: the camera's attitude at the previous frame (image 2).
        gyro: the body rates at the current frame (rad/s).
        f_z: the accelerometer's z at the current frame (m/s²).
    """

    dt: float
    world_R_body: np.ndarray
    cam_R_body: np.ndarray
    body_p_cam: np.ndarray
    cam_prev_R_world: np.ndarray
    gyro: np.ndarray
    f_z: float

    @property
    def cam_R_world(self) -> np.ndarray:
        """The camera's attitude at the current frame (image 1)."""
        return self.cam_R_body @ self.world_R_body.T


def camera_mean_velocity_body(x: np.ndarray, pair: PairGeometry, model: DragModel) -> np.ndarray:
    """The camera centre's mean velocity over the frame interval, in the current body frame (m/s)."""
    R = pair.world_R_body
    mean_v = x[:3] - 0.5 * pair.dt * model.body_acceleration(x, pair.f_z, R)
    return mean_v + np.cross(pair.gyro, pair.body_p_cam)


def camera_height(x: np.ndarray, pair: PairGeometry) -> float:
    """The current camera centre's height above the floor (m)."""
    return float(x[3] - (pair.world_R_body @ pair.body_p_cam)[2])


def translation_model(x: np.ndarray, pair: PairGeometry, model: DragModel) -> tuple[np.ndarray, np.ndarray]:
    """The network's target ``t`` (current image as image 1, the previous as image 2) and its Jacobian ``(3, 4)``."""
    M = pair.cam_prev_R_world @ pair.world_R_body  # body (current) -> previous camera
    height = camera_height(x, pair)
    displacement = pair.dt * (M @ camera_mean_velocity_body(x, pair, model))
    t = displacement / height
    H = np.zeros((3, 4))
    H[:, :3] = pair.dt * M @ (np.eye(3) - 0.5 * pair.dt * model.D) / height
    H[:, 3] = -t / height
    return t, H


__all__ = ["DragModel", "GRAVITY", "PairGeometry", "STATE", "accel_model", "camera_height",
           "camera_mean_velocity_body", "range_model", "translation_model"]
