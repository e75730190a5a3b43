"""Where plane textures come from: the embedded default (photographs shipped with scikit-image plus procedural
textures) or any folder of images. Every texture is a float32 grey-level image in [0, 255].

A source is one class registered in :data:`TEXTURE_SOURCES` under the name that ``textures.kind`` selects (one
config ``conf/textures/<name>.yaml`` per source), with a ``from_config(cfg, seed)`` class method that checks its
settings and builds it, and ``draw(rng, index, attempt, hw) -> Texture``. A source added in a new module of this
package registers itself: the package imports all of its modules.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np
from PIL import Image, UnidentifiedImageError

from posenet_lab.registry import Registry

from .procedural import PROCEDURAL_KINDS

TEXTURE_SOURCES: Registry[type] = Registry("texture source", setting="textures.kind")

IMAGE_SUFFIXES = {".jpg", ".jpeg", ".png", ".bmp", ".tif", ".tiff", ".webp", ".pgm", ".ppm", ".gif"}

# Photographs of scikit-image's data folder that are real scenes with texture (not masks, text pages or
# mostly empty or dark frames such as rocket, retina, cell or moon).
SKIMAGE_PHOTOS = (
    "astronaut.png", "brick.png", "camera.png", "chelsea.png", "coffee.png", "coins.png", "grass.png",
    "gravel.png", "hubble_deep_field.jpg", "ihc.png", "motorcycle_left.png",
    "motorcycle_right.png",
)


class UnreadableTexture(Exception):
    """A texture file that cannot be used; ``reason`` is one of ``unreadable``, ``truncated``, ``too_small``."""

    def __init__(self, path: str, reason: str):
        super().__init__(f"{path}: {reason}")
        self.path = path
        self.reason = reason


@dataclass
class Texture:
    name: str
    image: np.ndarray  # (H, W) float32 grey levels in [0, 255]


def load_grey(path: str | os.PathLike, min_size: int = 0) -> np.ndarray:
    """Read any RGB, RGBA, palette, 16-bit or grey image as float32 grey levels in [0, 255].

    Raises:
        UnreadableTexture: the file cannot be decoded, is truncated, or is smaller than ``min_size`` pixels.
    """
    path = str(path)
    try:
        with Image.open(path) as img:
            img.load()
            if img.mode in ("I;16", "I;16B", "I;16L", "I;16N", "I"):
                array = np.asarray(img, dtype=np.float64)
                array = array * (255.0 / 65535.0) if array.max() > 255 else array
            elif img.mode == "F":
                array = np.asarray(img, dtype=np.float64)
                span = float(array.max() - array.min())
                array = 255.0 * (array - array.min()) / (span if span > 0 else 1.0)
            else:
                array = np.asarray(img.convert("L"), dtype=np.float64)
    except (OSError, UnidentifiedImageError, ValueError, SyntaxError) as err:
        truncated = "truncated" in str(err).lower() or "premature" in str(err).lower()
        raise UnreadableTexture(path, "truncated" if truncated else "unreadable") from err
    if min(array.shape[:2]) < min_size:
        raise UnreadableTexture(path, "too_small")
    return np.ascontiguousarray(array, dtype=np.float32)


def _augment(rng: np.random.Generator, image: np.ndarray) -> np.ndarray:
    """Random quarter turn, mirror and gamma of a uint8 photograph: one photograph, many distinct planes."""
    image = np.rot90(image, int(rng.integers(4)))
    if rng.random() < 0.5:
        image = image[:, ::-1]
    gamma = rng.uniform(0.7, 1.4)
    lut = (255.0 * (np.arange(256) / 255.0) ** gamma).astype(np.float32)
    return cv2.LUT(np.ascontiguousarray(image), lut)


def _all_kinds() -> tuple[str, ...]:
    return tuple(PROCEDURAL_KINDS.available())


@TEXTURE_SOURCES.register("embedded")
@dataclass
class EmbeddedTextures:
    """Photographs from scikit-image's data folder (augmented) and procedural textures."""

    photo_fraction: float = 0.5
    kinds: tuple[str, ...] = field(default_factory=_all_kinds)
    _photos: list[tuple[str, np.ndarray]] = field(default_factory=list, repr=False)

    def __post_init__(self) -> None:
        unknown = [k for k in self.kinds if k not in PROCEDURAL_KINDS]
        if unknown:
            raise ValueError(
                f"{PROCEDURAL_KINDS.setting}: unknown kind(s) {unknown}; "
                f"expected some of {PROCEDURAL_KINDS.available()}"
            )
        if not 0.0 <= self.photo_fraction <= 1.0:
            raise ValueError(f"textures.photo_fraction must be in [0, 1], got {self.photo_fraction}")

    @classmethod
    def from_config(cls, cfg, seed: int) -> EmbeddedTextures:
        """From ``conf/textures/embedded.yaml``: ``photo_fraction`` and ``procedural_kinds``."""
        return cls(photo_fraction=float(cfg.photo_fraction), kinds=tuple(cfg.procedural_kinds))

    def _load_photos(self) -> list[tuple[str, np.ndarray]]:
        if not self._photos:
            import skimage

            data_dir = Path(skimage.__file__).parent / "data"
            for name in SKIMAGE_PHOTOS:
                if (data_dir / name).exists():
                    grey = np.rint(load_grey(data_dir / name)).astype(np.uint8)
                    self._photos.append((f"skimage:{name}", grey))
        return self._photos

    def draw(self, rng: np.random.Generator, index: int, attempt: int, hw: tuple[int, int]) -> Texture:
        photos = self._load_photos() if self.photo_fraction > 0 else []
        if photos and (not self.kinds or rng.random() < self.photo_fraction):
            name, image = photos[int(rng.integers(len(photos)))]
            return Texture(name, _augment(rng, image))
        kind = self.kinds[int(rng.integers(len(self.kinds)))]
        return Texture(f"procedural:{kind}", PROCEDURAL_KINDS.get(kind)(rng, *hw))


def scan_folder(root: str | os.PathLike) -> list[str]:
    """Sorted paths (relative to ``root``) of every file with an image suffix below ``root``, recursively."""
    root = Path(root)
    if not root.is_dir():
        raise FileNotFoundError(f"textures.root={str(root)!r} is not a folder")
    files = sorted(
        str(p.relative_to(root)) for p in root.rglob("*") if p.suffix.lower() in IMAGE_SUFFIXES and p.is_file()
    )
    if not files:
        raise ValueError(f"textures.root={str(root)!r} holds no image file ({', '.join(sorted(IMAGE_SUFFIXES))})")
    return files


@TEXTURE_SOURCES.register("folder")
@dataclass
class FolderTextures:
    """Every image below ``root`` (e.g. MS-COCO ``train2017``); sample ``i`` first tries file ``perm[i mod n]``
    of a seeded permutation, so that up to ``n`` pairs use distinct images; retries draw at random."""

    root: str
    files: list[str]
    seed: int
    min_size: int = 64

    def __post_init__(self) -> None:
        self._perm = np.random.default_rng([self.seed, 7]).permutation(len(self.files))

    @classmethod
    def from_config(cls, cfg, seed: int) -> FolderTextures:
        """From ``conf/textures/folder.yaml``: ``root`` (scanned now) and ``min_size``; fails early when not a
        single file of the folder can be used."""
        if not cfg.get("root"):
            raise ValueError("textures=folder needs textures.root=PATH (a folder of images, searched recursively)")
        source = cls(str(cfg.root), scan_folder(cfg.root), seed, int(cfg.min_size))
        source.check_readable()
        return source

    def check_readable(self) -> None:
        """Fail early when not a single file of the folder can be used."""
        for rel in self.files:
            try:
                load_grey(Path(self.root) / rel, self.min_size)
                return
            except UnreadableTexture:
                continue
        raise ValueError(
            f"textures.root={self.root!r}: none of its {len(self.files)} image files is readable and at least "
            f"{self.min_size} px on each side"
        )

    def draw(self, rng: np.random.Generator, index: int, attempt: int, hw: tuple[int, int]) -> Texture:
        pick = self._perm[index % len(self.files)] if attempt == 0 else int(rng.integers(len(self.files)))
        rel = self.files[pick]
        return Texture(rel, load_grey(Path(self.root) / rel, self.min_size))


def build_texture_source(cfg, seed: int):
    """Instantiate the texture source of a ``textures`` config: the :data:`TEXTURE_SOURCES` entry named by its
    ``kind`` (``embedded``, ``folder``...)."""
    return TEXTURE_SOURCES.get(str(cfg.kind)).from_config(cfg, seed)
