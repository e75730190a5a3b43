"""Texture-poor indoor floors (``textures=indoor``): where feature methods run out of corners.

The embedded textures are rich everywhere; an indoor arena's floor is not. Three floor kinds, each a grey-level
image in [0, 255] drawn from a random generator, with two knobs shared by all:

* ``concrete``: a smooth grey with faint mottling, fine grain and a few stains.
* ``mats``: interlocking foam mats of one colour each (nearly uniform, a faint pebble grain), their seams a few
  pixels dark: the floor of a drone arena.
* ``tiles``: square tiles of one size with grout lines and little variation between them: a repetitive pattern,
  ambiguous by whole tiles.

``contrast`` scales every pattern's amplitude (1: the strongest an indoor floor has; 0.1: barely visible), and
``markings_per_mpx`` is the mean number of tape markings (strips, crosses and corner marks of full contrast) per
million texture pixels (100 m² at the flights' 100 px per metre): the sparse features an arena's floor does have.

Example:
    >>> source = IndoorTextures(contrast=0.2, markings_per_mpx=0.0)
    >>> texture = source.draw(np.random.default_rng(0), 0, 0, (128, 160))
    >>> texture.name.startswith("indoor:"), texture.image.shape, texture.image.dtype
    (True, (128, 160), dtype('float32'))
    >>> bool(texture.image.std() < 20)  # texture-poor: far below a photograph's 50-70 grey levels
    True
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import cv2
import numpy as np

from posenet_lab.registry import Registry

from .procedural import fractal_noise
from .sources import TEXTURE_SOURCES, Texture

INDOOR_FLOORS: Registry[Callable[[np.random.Generator, int, int, float], np.ndarray]] = Registry(
    "indoor floor", setting="textures.floors"
)


def _grain(rng: np.random.Generator, height: int, width: int, sigma_px: float) -> np.ndarray:
    """Zero-mean, unit-deviation noise smoothed over ``sigma_px`` pixels."""
    noise = rng.standard_normal((height, width)).astype(np.float32)
    if sigma_px > 0:
        noise = cv2.GaussianBlur(noise, (0, 0), sigma_px)
    return noise / max(float(noise.std()), 1e-6)


@INDOOR_FLOORS.register("concrete")
def concrete(rng: np.random.Generator, height: int, width: int, contrast: float) -> np.ndarray:
    """Smooth grey concrete: faint large-scale mottling, fine grain, a few soft stains."""
    image = np.full((height, width), rng.uniform(100, 170), np.float32)
    mottling = fractal_noise(rng, height, width) / 255.0 - 0.5
    image += contrast * 60.0 * mottling + contrast * 6.0 * _grain(rng, height, width, 0.7)
    for _ in range(int(rng.poisson(3 * height * width / 65536))):
        stain = np.zeros((height, width), np.float32)
        centre = (int(rng.integers(0, width)), int(rng.integers(0, height)))
        axes = (int(rng.integers(5, 40)), int(rng.integers(5, 40)))
        cv2.ellipse(stain, centre, axes, float(rng.uniform(0, 180)), 0, 360, 1.0, -1)
        image += contrast * rng.uniform(-40, 20) * cv2.GaussianBlur(stain, (0, 0), 6.0)
    return image


@INDOOR_FLOORS.register("mats")
def mats(rng: np.random.Generator, height: int, width: int, contrast: float) -> np.ndarray:
    """Foam mats of one grey each, a faint pebble grain, dark seams between them (a drone arena's floor)."""
    period = int(rng.integers(80, 130))  # a 1 m mat at 80-130 texture px per metre
    grey = rng.uniform(60, 180)
    rows, cols = np.arange(height) // period, np.arange(width) // period
    shade = rng.uniform(-1, 1, (rows[-1] + 1, cols[-1] + 1)).astype(np.float32)
    image = grey + contrast * 8.0 * shade[rows][:, cols]
    image = image + contrast * 5.0 * _grain(rng, height, width, 1.0)
    offset = rng.integers(0, period, 2)
    seam = contrast * rng.uniform(20, 50)
    for x in range(int(offset[0]), width, period):
        image[:, x:x + 2] -= seam
    for y in range(int(offset[1]), height, period):
        image[y:y + 2, :] -= seam
    return image


@INDOOR_FLOORS.register("tiles")
def tiles(rng: np.random.Generator, height: int, width: int, contrast: float) -> np.ndarray:
    """Square tiles of one size with grout lines and little variation between them: repetitive and ambiguous."""
    period = int(rng.integers(20, 61))
    grey = rng.uniform(90, 200)
    rows, cols = np.arange(height) // period, np.arange(width) // period
    shade = rng.uniform(-1, 1, (rows[-1] + 1, cols[-1] + 1)).astype(np.float32)
    image = grey + contrast * 10.0 * shade[rows][:, cols] + contrast * 3.0 * _grain(rng, height, width, 0.7)
    grout = int(rng.integers(2, 4))
    in_grout = ((np.arange(height) % period) < grout)[:, None] | ((np.arange(width) % period) < grout)[None, :]
    return np.where(in_grout, image - contrast * rng.uniform(40, 90), image).astype(np.float32)


def markings(rng: np.random.Generator, image: np.ndarray, per_mpx: float) -> np.ndarray:
    """Tape markings of full contrast, Poisson in number (``per_mpx`` per million pixels): strips, crosses and
    corner marks, 4-8 px wide."""
    height, width = image.shape
    tape = float(rng.choice([20.0, 235.0]))  # dark or white tape, one colour per texture
    for _ in range(int(rng.poisson(per_mpx * height * width / 1e6))):
        x, y = int(rng.integers(0, width)), int(rng.integers(0, height))
        length, thick = int(rng.integers(15, 60)), int(rng.integers(4, 9))
        kind = int(rng.integers(3))
        angle = rng.uniform(0, np.pi)
        dx, dy = int(length * np.cos(angle)), int(length * np.sin(angle))
        if kind == 0:    # a strip
            cv2.line(image, (x - dx, y - dy), (x + dx, y + dy), tape, thick, cv2.LINE_AA)
        elif kind == 1:  # a cross
            cv2.line(image, (x - dx, y - dy), (x + dx, y + dy), tape, thick, cv2.LINE_AA)
            cv2.line(image, (x + dy, y - dx), (x - dy, y + dx), tape, thick, cv2.LINE_AA)
        else:            # a corner mark
            cv2.line(image, (x, y), (x + dx, y + dy), tape, thick, cv2.LINE_AA)
            cv2.line(image, (x, y), (x - dy, y + dx), tape, thick, cv2.LINE_AA)
    return image


def _all_floors() -> tuple[str, ...]:
    return tuple(INDOOR_FLOORS.available())


@TEXTURE_SOURCES.register("indoor")
@dataclass
class IndoorTextures:
    """Texture-poor indoor floors (this module's notes): one of ``floors`` per draw, with ``contrast`` and
    ``markings_per_mpx``."""

    floors: tuple[str, ...] = field(default_factory=_all_floors)
    contrast: float = 0.5
    markings_per_mpx: float = 40.0

    def __post_init__(self) -> None:
        unknown = [f for f in self.floors if f not in INDOOR_FLOORS]
        if unknown or not self.floors:
            raise ValueError(f"textures.floors={list(self.floors)}: expected some of {INDOOR_FLOORS.available()}")
        if not 0.0 < self.contrast <= 1.0:
            raise ValueError(f"textures.contrast={self.contrast} must lie in (0, 1]")
        if not self.markings_per_mpx >= 0.0:
            raise ValueError(f"textures.markings_per_mpx={self.markings_per_mpx} must be >= 0")

    @classmethod
    def from_config(cls, cfg, seed: int) -> IndoorTextures:
        """From ``conf/textures/indoor.yaml``: ``floors``, ``contrast``, ``markings_per_mpx``."""
        return cls(floors=tuple(cfg.floors), contrast=float(cfg.contrast),
                   markings_per_mpx=float(cfg.markings_per_mpx))

    def draw(self, rng: np.random.Generator, index: int, attempt: int, hw: tuple[int, int]) -> Texture:
        floor = self.floors[int(rng.integers(len(self.floors)))]
        image = INDOOR_FLOORS.get(floor)(rng, *hw, self.contrast)
        image = markings(rng, np.ascontiguousarray(image, dtype=np.float32), self.markings_per_mpx)
        return Texture(f"indoor:{floor}", np.clip(image, 0, 255).astype(np.float32))


__all__ = ["INDOOR_FLOORS", "IndoorTextures", "concrete", "markings", "mats", "tiles"]
