"""Identify a vehicle's rotor drag from a flight with ground truth: ``python -m posenet_lab.vio.drag sequence=DIR``.

The drag model says the accelerometer's x and y read ``-k`` times the body velocity's (:mod:`posenet_lab.vio.model`).
With the true velocity rotated into the body, ``k`` is the least-squares slope through the origin of every IMU sample,
``k = -sum(f_xy . v_xy) / sum(|v_xy|^2)``; the fit's residual and R² say how well the model holds.
"""

from __future__ import annotations

import sys

import numpy as np

from posenet_lab.sequences import Sequence, open_sequence

from .measurements import VioError


def identify_drag(sequence: Sequence) -> dict:
    """``drag_per_s`` (1/s), the residual's RMS (m/s²), R² and the number of IMU samples used."""
    imu, truth = sequence.imu, sequence.ground_truth
    if imu is None or truth is None:
        missing = "IMU samples" if imu is None else "ground truth"
        raise VioError(f"identifying the drag needs IMU samples and ground truth; sequence {sequence.name!r} has no "
                       f"{missing}")
    inside = (imu.t >= truth.t[0]) & (imu.t <= truth.t[-1])
    _, world_R_imu, velocity = truth.interpolate(imu.t[inside])
    v_body = np.einsum("nji,nj->ni", world_R_imu, velocity)[:, :2].reshape(-1)
    f = imu.accel[inside, :2].reshape(-1)
    energy = float(v_body @ v_body)
    if energy < 1e-6 * len(v_body):
        raise VioError(f"sequence {sequence.name!r} barely moves sideways (body x / y velocity RMS "
                       f"{np.sqrt(energy / len(v_body)):.4f} m/s): the drag cannot be identified from it")
    k = -float(f @ v_body) / energy
    residual = f + k * v_body
    total = float(((f - f.mean()) ** 2).sum())
    return {"drag_per_s": k, "residual_rms_m_s2": float(np.sqrt(np.mean(residual**2))),
            "r_squared": 1.0 - float((residual**2).sum()) / total if total > 0 else None,
            "samples": int(inside.sum())}


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    from posenet_lab.cli import parse_options

    usage = "python -m posenet_lab.vio.drag sequence=DIR [sequence_format=auto]"
    options, _ = parse_options(argv, usage, {"sequence", "sequence_format"}, required={"sequence"})
    try:
        result = identify_drag(open_sequence(options["sequence"], options.get("sequence_format", "auto")))
    except ValueError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    print(f"drag_per_s={result['drag_per_s']:.4f} 1/s (residual RMS {result['residual_rms_m_s2']:.4f} m/s^2, "
          f"R^2 {result['r_squared']:.3f}, {result['samples']} IMU samples): pass vio.drag_per_s="
          f"{result['drag_per_s']:.4f}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
