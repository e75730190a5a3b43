"""The single source of truth for frames, homographies and warping (``docs/conventions.md``).

Used by the data generator, the networks, the losses and the evaluation alike.
"""

from .camera import (
    IMAGE_HEIGHT,
    IMAGE_WIDTH,
    Intrinsics,
    intrinsics_at_stride,
    pixel_homography,
)
from .homo8 import (
    homo8_attitude,
    homo8_rotation,
    homo8_tilt,
    homo8_translation,
    make_homo8,
    with_translation,
    without_prior,
)
from .homography import (
    camera_H_plane,
    compose_translation,
    homo8_from_poses,
    homography_from_homo8,
    homography_from_rtn,
    inverse_3x3,
    invert_homo8,
    invert_rtn,
    propagate_translation,
    relative_pose,
    residual_homography,
    rtn_from_homo8,
)
from .rotations import (
    euler_rates_from_body_rates,
    euler_rates_from_trig,
    euler_to_rotation,
    plane_normal_in_camera,
    rotation_to_euler,
    tilt_from_plane_normal,
    wrap_angle,
)
from .targets import DIRECTIONS, TARGETS, both_directions, exposure_poses, pair_homo8
from .warp import motion_flow, pixel_grid, transform_pixels, warp_by_homography

__all__ = [
    "DIRECTIONS",
    "IMAGE_HEIGHT",
    "IMAGE_WIDTH",
    "TARGETS",
    "Intrinsics",
    "both_directions",
    "camera_H_plane",
    "compose_translation",
    "euler_rates_from_body_rates",
    "euler_rates_from_trig",
    "euler_to_rotation",
    "exposure_poses",
    "homo8_attitude",
    "homo8_from_poses",
    "homo8_rotation",
    "homo8_tilt",
    "homo8_translation",
    "homography_from_homo8",
    "homography_from_rtn",
    "intrinsics_at_stride",
    "inverse_3x3",
    "invert_homo8",
    "invert_rtn",
    "make_homo8",
    "motion_flow",
    "pair_homo8",
    "pixel_grid",
    "pixel_homography",
    "plane_normal_in_camera",
    "propagate_translation",
    "relative_pose",
    "residual_homography",
    "rotation_to_euler",
    "rtn_from_homo8",
    "tilt_from_plane_normal",
    "transform_pixels",
    "warp_by_homography",
    "with_translation",
    "without_prior",
    "wrap_angle",
]
