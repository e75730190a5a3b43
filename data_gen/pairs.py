"""Generating image pairs: motion -> poses -> texture placement -> blurry renders -> texture check.

Sample ``i`` of a data set depends only on its seed key ``[seed, split stream, i, attempt]``; the first attempt
that passes the checks is kept. Work is done a storage chunk at a time (chunk composition is fixed by the
index, never by the number of workers), so the same command writes the same bytes with any ``workers``.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from types import SimpleNamespace

import cv2
import numpy as np
import torch
from omegaconf import OmegaConf

from posenet_lab.data import store

from . import kinematics, render
from .config import SPLIT_STREAM, intrinsics_of, sensor_of
from .sensor import sensor_rng
from .textures import UnreadableTexture, build_texture_source


@dataclass
class PairRecord:
    """One generated pair and its labels (what the native format stores per sample)."""

    index: int
    img1: np.ndarray          # (H, W) uint8
    img2: np.ndarray          # (H, W) uint8
    poses: np.ndarray         # (4, 6): image 1 start, image 1 end, image 2 start, image 2 end
    velocity_heading: np.ndarray  # (3,) distance-scaled, 1/s
    body_rates: np.ndarray    # (3,) rad/s
    exposure_s: float
    renders: np.ndarray       # (2,) renders integrated per image
    mean_gradient: np.ndarray  # (2,) grey levels / px
    texture: str
    seed_key: np.ndarray      # (4,) [seed, split stream, index, attempt]
    texture_hw: tuple[int, int] = (0, 0)  # size of the placed texture (diagnostics; not stored)


@dataclass
class ChunkResult:
    records: list[PairRecord]
    pairs: int = 0
    rejected_texture_poor: int = 0
    rejected_horizon: int = 0
    skipped_files: dict[str, set[str]] = field(default_factory=dict)  # reason -> the distinct files skipped

    def log(self) -> dict:
        """What the data set keeps of this chunk (``store.write_chunk``): counts, and each skipped file once."""
        return {
            "rejected_texture_poor": self.rejected_texture_poor,
            "rejected_horizon": self.rejected_horizon,
            "skipped_texture_files": {reason: sorted(paths) for reason, paths in sorted(self.skipped_files.items())},
        }


def plain_settings(node) -> SimpleNamespace:
    """A config node as nested namespaces of plain Python values, read with the same attribute paths. The render
    loop reads the preset thousands of times per chunk; an OmegaConf attribute costs tens of microseconds."""
    def convert(value):
        if isinstance(value, dict):
            return SimpleNamespace(**{key: convert(item) for key, item in value.items()})
        return [convert(item) for item in value] if isinstance(value, list) else value
    return convert(OmegaConf.to_container(node, resolve=True))


def mean_gradient(image: np.ndarray) -> float:
    """Mean Sobel gradient magnitude in grey levels per pixel."""
    img = image.astype(np.float32)
    gx = cv2.Sobel(img, cv2.CV_32F, 1, 0, ksize=3) / 8.0
    gy = cv2.Sobel(img, cv2.CV_32F, 0, 1, ksize=3) / 8.0
    return float(np.sqrt(gx * gx + gy * gy).mean())


def render_step_subset(num_steps: int, max_disp_px: float, spacing_px: float) -> np.ndarray:
    """Adaptive blur: evenly spread integration steps so that consecutive renders are <= ``spacing_px`` apart."""
    count = int(np.clip(np.ceil(max_disp_px / spacing_px) + 1, min(2, num_steps), num_steps))
    return np.unique(np.rint(np.linspace(0, num_steps - 1, count)).astype(int))


class PairGenerator:
    """Everything a worker needs to turn sample indices into :class:`PairRecord` s."""

    def __init__(self, cfg, textures=None):
        """``textures``: an already built texture source (saves re-scanning a folder); built from ``cfg`` if None."""
        self.cfg = cfg
        self.preset = plain_settings(cfg.data_gen)
        self.intrinsics = intrinsics_of(cfg.data_gen)
        self.K = self.intrinsics.matrix().numpy()
        self.height, self.width = self.intrinsics.height, self.intrinsics.width
        self.stream = SPLIT_STREAM[cfg.split]
        self.renderer, self.device, self.seed = str(cfg.renderer), str(cfg.device), int(cfg.seed)
        self.textures = textures if textures is not None else build_texture_source(cfg.textures, int(cfg.seed))
        self.sensor = sensor_of(cfg)  # conf/sensor/: ideal (the render rounded), a camera, or drawn per pair
        self.sensor_is_ideal = self.sensor.is_ideal  # then no sensor stream is drawn from

    def seed_key(self, index: int, attempt: int) -> np.ndarray:
        return np.array([self.seed, self.stream, index, attempt], dtype=np.int64)

    def generate(self, indices) -> ChunkResult:
        result = ChunkResult(records=[])
        pending = [(int(i), 0) for i in indices]
        max_attempts = int(self.preset.rejection.max_attempts)
        while pending:
            retry = []
            for (index, attempt), outcome in zip(pending, self._attempt(pending, result)):
                if outcome is not None:
                    result.records.append(outcome)
                elif attempt + 1 >= max_attempts:
                    raise RuntimeError(
                        f"sample {index}: no usable pair after {max_attempts} attempts; lower "
                        f"data_gen.rejection.min_mean_gradient or check the textures (skipped so far: "
                        f"{ {reason: len(paths) for reason, paths in result.skipped_files.items()} })"
                    )
                else:
                    retry.append((index, attempt + 1))
            pending = retry
        result.records.sort(key=lambda r: r.index)
        return result

    def _attempt(self, pending, result: ChunkResult):
        preset = self.preset
        dt = float(preset.timing.dt)
        rngs = [np.random.default_rng(self.seed_key(i, a)) for i, a in pending]
        motions = [kinematics.sample_motion(rng, preset) for rng in rngs]
        # the sensor, drawn from each sample's own stream (nothing is drawn for a fixed one); an auto-exposing
        # sensor sets the exposure, hence the blur, from the scene's light
        cameras = []
        for k, (index, attempt) in enumerate(pending):
            camera_rng = None if self.sensor_is_ideal else sensor_rng(self.seed_key(index, attempt))
            sensor = self.sensor.draw(camera_rng)
            exposure_s, gain = sensor.exposure_and_gain(motions[k].exposure_s)
            motions[k] = replace(motions[k], exposure_s=exposure_s)
            cameras.append((sensor, gain, camera_rng))
        n_int = kinematics.interval_steps(float(preset.timing.fps), dt)
        n_exp = [kinematics.exposure_steps(m.exposure_s, dt) for m in motions]
        trajectories = kinematics.integrate(motions, dt, n_int + max(n_exp))
        for (index, attempt), rng, motion, n, poses, camera in zip(pending, rngs, motions, n_exp, trajectories,
                                                                   cameras):
            try:
                yield self._render_pair(index, attempt, rng, motion, n, n_int, poses, result, camera)
            except UnreadableTexture as err:
                result.skipped_files.setdefault(err.reason, set()).add(err.path)
                yield None
            except render.HorizonInView:
                result.rejected_horizon += 1
                yield None

    def _render_pair(self, index, attempt, rng, motion, n_exp, n_int, poses, result, camera):
        preset = self.preset
        steps1, steps2 = kinematics.render_steps(n_exp, n_int)
        placement = preset.placement
        render_poses = np.concatenate([poses[steps1], poses[steps2]])
        plane_H_img = render.plane_H_image(render_poses, self.K)
        box = render.footprint(render_poses, plane_H_img, self.height, self.width, float(placement.max_ray_angle_deg))
        low, high = placement.texture_px_per_image_px
        density = float(rng.uniform(low, high)) * self.intrinsics.fx
        density = render.fit_density(box, density, int(placement.max_texture_px))
        texture = self.textures.draw(rng, index, attempt, render.required_texture_size(box, density))
        min_density = float(placement.min_texture_px_per_image_px) * self.intrinsics.fx
        image, texture_H_plane = render.place_texture(rng, texture.image, box, density, min_density)

        images, counts, gradients = [], [], []
        min_gradient = float(preset.rejection.min_mean_gradient)
        for steps, rows in ((steps1, slice(0, n_exp)), (steps2, slice(n_exp, 2 * n_exp))):
            tex_H_img = texture_H_plane @ plane_H_img[rows]
            if preset.blur.adaptive and len(steps) > 2:
                disp = render.max_displacement_px(tex_H_img[0], tex_H_img[-1], self.height, self.width)
                keep = render_step_subset(len(steps), disp, float(preset.blur.max_render_spacing_px))
                tex_H_img = tex_H_img[keep]
            if self.renderer == "torch":
                blurry = render.render_torch(image, tex_H_img, self.height, self.width, self.device)
            else:
                blurry = render.render_cv2(image, tex_H_img, self.height, self.width)
            sensor, gain, camera_rng = camera
            images.append(sensor.capture(blurry, motion.exposure_s, gain, camera_rng))
            counts.append(len(tex_H_img))
            gradients.append(mean_gradient(images[-1]))
            if gradients[-1] < min_gradient:  # a texture-poor image 1 rejects the pair: image 2 is not rendered
                result.rejected_texture_poor += 1
                return None
        return PairRecord(
            index=index,
            img1=images[0],
            img2=images[1],
            poses=np.stack([poses[steps1[0]], poses[steps1[-1]], poses[steps2[0]], poses[steps2[-1]]]),
            velocity_heading=motion.velocity_heading,
            body_rates=motion.body_rates,
            exposure_s=motion.exposure_s,
            renders=np.array(counts),
            mean_gradient=np.array(gradients),
            texture=texture.name,
            seed_key=self.seed_key(index, attempt),
            texture_hw=image.shape,
        )


_WORKER: tuple[PairGenerator, object] | None = None


def init_worker(cfg, textures=None) -> None:
    """Process-pool initializer: one thread per worker, one generator and one open data set per process."""
    global _WORKER
    cv2.setNumThreads(1)
    torch.set_num_threads(1)
    _WORKER = (PairGenerator(cfg, textures), store.open_for_chunks(cfg.out))


def generate_in_worker(indices) -> ChunkResult:
    """Generate one chunk and write it (compression runs in the workers, in parallel); returns the counts."""
    generator, group = _WORKER
    result = generator.generate(indices)
    store.write_chunk(group, result.records[0].index, result.records, result.log())
    return ChunkResult(records=[], pairs=len(result.records), rejected_texture_poor=result.rejected_texture_poor,
                       rejected_horizon=result.rejected_horizon, skipped_files=result.skipped_files)
