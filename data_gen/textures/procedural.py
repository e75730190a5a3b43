"""Procedural grey-level textures, each fully determined by a random generator.

Every kind returns a ``(height, width)`` float32 image in [0, 255]. Together with the photographs they give an
unbounded number of distinct planes without any download. A kind is one function registered in
:data:`PROCEDURAL_KINDS` under the name that ``textures.procedural_kinds`` lists.
"""

from __future__ import annotations

from collections.abc import Callable

import cv2
import numpy as np

from posenet_lab.registry import Registry

PROCEDURAL_KINDS: Registry[Callable[[np.random.Generator, int, int], np.ndarray]] = Registry(
    "procedural texture kind", setting="textures.procedural_kinds"
)


@PROCEDURAL_KINDS.register("dead_leaves")
def dead_leaves(rng: np.random.Generator, height: int, width: int) -> np.ndarray:
    """Occluding discs of random grey levels with power-law radii: natural-image-like edge statistics."""
    image = np.full((height, width), rng.uniform(0, 255), np.float32)
    size = max(height, width)
    count = int(rng.integers(300, 1500))
    # Radii ~ r^-3 between r_min and r_max (inverse-CDF sampling).
    r_min, r_max = 2.0, size / 6.0
    u = rng.random(count)
    radii = 1.0 / np.sqrt(u / r_max**2 + (1 - u) / r_min**2)
    centres = rng.random((count, 2)) * (width, height)
    greys = rng.uniform(0, 255, count)
    for (x, y), r, g in zip(centres, radii, greys):
        cv2.circle(image, (int(x), int(y)), int(r), float(g), thickness=-1, lineType=cv2.LINE_AA)
    return image


@PROCEDURAL_KINDS.register("fractal_noise")
def fractal_noise(rng: np.random.Generator, height: int, width: int) -> np.ndarray:
    """Multi-octave value noise, amplitude ~ 1 / frequency^beta, built coarse to fine (each octave upsampled
    by 2 and refined with fresh noise, so the cost stays near one full-size resize)."""
    beta = rng.uniform(0.2, 0.9)
    size = max(height, width)
    shape = (max(2, 2 * height // size + 1), 3)
    image = rng.standard_normal(shape).astype(np.float32)
    amplitude = 1.0
    while shape[1] < size:
        shape = (2 * shape[0], 2 * shape[1])
        amplitude /= 2**beta
        image = cv2.resize(image, shape[::-1], interpolation=cv2.INTER_LINEAR)
        image += amplitude * rng.standard_normal(shape).astype(np.float32)
    image = cv2.resize(image, (width, height), interpolation=cv2.INTER_AREA)
    image -= image.min()
    return 255.0 * image / max(float(image.max()), 1e-6)


@PROCEDURAL_KINDS.register("shapes")
def shapes(rng: np.random.Generator, height: int, width: int) -> np.ndarray:
    """Random filled rectangles, ellipses and lines over a smooth gradient: man-made, floor-like scenes."""
    yy, xx = np.mgrid[0:height, 0:width].astype(np.float32)
    angle = rng.uniform(0, 2 * np.pi)
    ramp = np.cos(angle) * xx / width + np.sin(angle) * yy / height
    image = (rng.uniform(40, 215) + rng.uniform(-60, 60) * ramp).astype(np.float32)
    for _ in range(int(rng.integers(40, 200))):
        grey = float(rng.uniform(0, 255))
        x, y = int(rng.integers(0, width)), int(rng.integers(0, height))
        s = int(rng.integers(4, max(height, width) // 5))
        kind = rng.integers(3)
        if kind == 0:
            cv2.rectangle(image, (x, y), (x + s, y + int(rng.integers(4, s + 5))), grey, -1)
        elif kind == 1:
            axes = (s, int(rng.integers(2, s + 3)))
            cv2.ellipse(image, (x, y), axes, float(rng.uniform(0, 180)), 0, 360, grey, -1, cv2.LINE_AA)
        else:
            end = (x + int(rng.integers(-s, s + 1)) * 3, y + int(rng.integers(-s, s + 1)) * 3)
            cv2.line(image, (x, y), end, grey, int(rng.integers(1, 6)), cv2.LINE_AA)
    return np.clip(image, 0, 255)


@PROCEDURAL_KINDS.register("gratings")
def gratings(rng: np.random.Generator, height: int, width: int) -> np.ndarray:
    """Superposed sinusoidal gratings of random period, direction and phase, modulated by fractal noise so that
    the pattern never repeats exactly (a periodic plane has no unique motion)."""
    x = np.arange(width, dtype=np.float32)
    y = np.arange(height, dtype=np.float32)
    image = np.zeros((height, width), np.float32)
    for _ in range(int(rng.integers(2, 5))):
        angle = rng.uniform(0, np.pi)
        period = rng.uniform(6, 80)
        phase = rng.uniform(0, 2 * np.pi)
        # sin(a x + b y + phase) as a sum of outer products of 1-D sines and cosines (no full-grid sin).
        ax = 2 * np.pi * np.cos(angle) * x / period
        by = 2 * np.pi * np.sin(angle) * y / period + phase
        image += np.outer(np.cos(by), np.sin(ax)) + np.outer(np.sin(by), np.cos(ax))
    image = image * (0.25 + fractal_noise(rng, height, width) / 255.0)
    image -= image.min()
    return 255.0 * image / max(float(image.max()), 1e-6)
