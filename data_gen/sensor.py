"""The camera's sensor: how a rendered exposure becomes the 8-bit frame a real camera writes.

The renderer returns, per pixel, the floor's radiance averaged over the exposure, in the texture's grey levels
(0..255). The ideal sensor (``sensor=ideal``, every paper row's data) rounds that to 8 bits. A real sensor, in this
order (the photon-transfer model of EMVA 1288):

1. **Light and exposure.** The photo-electrons a pixel collects are
   ``e = radiance / 255 * full_well_e * light * vignette(pixel) * exposure_s / reference_exposure_s``: a pixel of
   grey 255 in the scene's reference light (``light=1``) fills the well at the reference exposure. The renders'
   grey levels are taken as linear in light.
2. **Vignetting**, the irradiance lost towards the corners: ``vignette = 1 - vignetting * (r / r_corner)^2``, ``r``
   the distance from the image centre.
3. **Shot noise**, Poisson in the electrons, and **read noise**, Gaussian of ``read_noise_e`` electrons.
4. **Analogue gain**: ``signal = gain * e / full_well_e``, clipped to the ADC's range [0, 1].
5. **Response**: ``signal ** (1 / gamma)``, then **8-bit quantisation** ``rint(255 * signal)``.

**Exposure by the scene's light** (``exposure: auto``): the camera keeps its mean level, first by exposing longer
(``reference_exposure_s / light``, at most ``max_exposure_s``: more motion blur), then by raising the gain (at most
``max_gain``: more noise). ``exposure: fixed`` keeps the exposure it is given (the pair preset's or the flight's
``camera_timing.exposure_s``) and the set ``gain``, so a dark scene gives a dark frame.

A sensor's settings are numbers, or ``[low, high]`` ranges (``sensor=random``): :meth:`SensorSpec.draw` draws one
:class:`Sensor` per pair from a random stream of its own (:data:`SENSOR_STREAM`), so the pair's motion and texture
are the same as with any other sensor.

Example:
    >>> sensor = SensorSpec.from_config({"name": "dark", "light": 0.25, "exposure": "auto", "max_exposure_s": 0.02,
    ...                                  "reference_exposure_s": 0.01, "max_gain": 8.0, "full_well_e": 6000.0,
    ...                                  "read_noise_e": 5.0}).draw(np.random.default_rng(0))
    >>> sensor.exposure_and_gain(0.01)  # 4x darker: twice the exposure (its maximum), then twice the gain
    (0.02, 2.0)
    >>> radiance = np.full((40, 60), 128.0)
    >>> frame = sensor.capture(radiance, *sensor.exposure_and_gain(0.01), np.random.default_rng(1))
    >>> frame.dtype, bool(120 < frame.mean() < 136), bool(frame.std() > 1)  # the same mean level, with noise
    (dtype('uint8'), True, True)
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields

import numpy as np

from .render import to_uint8

SENSOR_STREAM = 7  # the sensor's random stream: appended to a pair's seed key, or [seed, SENSOR_STREAM, frame]
EXPOSURES = ("fixed", "auto")


class SensorError(ValueError):
    """A sensor setting out of its range (the message names it: ``sensor.<key>=<value> ...``)."""


@dataclass(frozen=True)
class Sensor:
    """One camera sensor (all numbers); :class:`SensorSpec` checks and draws them.

    Attributes:
        light: the scene's light relative to the renders' (1: as rendered).
        exposure: ``fixed`` or ``auto`` (see the module's notes).
        reference_exposure_s: the exposure at which ``light=1`` and ``gain=1`` give the renders' grey levels.
        max_exposure_s: ``auto``: the longest exposure it sets before raising the gain.
        gain: analogue gain (``fixed``; ``auto`` starts from 1).
        max_gain: ``auto``: the highest gain.
        full_well_e: electrons at the full scale at gain 1 (``inf``: no shot noise).
        read_noise_e: read noise, electrons (standard deviation).
        gamma: response ``signal ** (1 / gamma)`` (1: linear).
        vignetting: the share of irradiance lost at the image corners (0: none).
    """

    light: float = 1.0
    exposure: str = "fixed"
    reference_exposure_s: float = 0.01
    max_exposure_s: float = 0.02
    gain: float = 1.0
    max_gain: float = 1.0
    full_well_e: float = math.inf
    read_noise_e: float = 0.0
    gamma: float = 1.0
    vignetting: float = 0.0

    @property
    def is_ideal(self) -> bool:
        """The frame is the render rounded: no light change, noise, response or vignetting.

        Example:
            >>> Sensor().is_ideal, Sensor(read_noise_e=2.0, full_well_e=6000.0).is_ideal
            (True, False)
        """
        return (self.light == 1.0 and self.exposure == "fixed" and self.gain == 1.0 and self.gamma == 1.0
                and self.vignetting == 0.0 and self.read_noise_e == 0.0 and math.isinf(self.full_well_e))

    def exposure_and_gain(self, exposure_s: float) -> tuple[float, float]:
        """The exposure (s) and gain a frame is taken with, given the exposure the preset asks for.

        ``fixed``: ``(exposure_s, gain)``. ``auto``: the exposure that keeps the mean level in this light, at most
        ``max_exposure_s``, then the gain that makes up the rest, at most ``max_gain``.

        Example:
            >>> Sensor(exposure="auto", light=0.5, max_exposure_s=0.04, max_gain=4.0).exposure_and_gain(0.01)
            (0.02, 1.0)
            >>> Sensor(exposure="auto", light=0.05, max_exposure_s=0.04, max_gain=4.0).exposure_and_gain(0.01)
            (0.04, 4.0)
        """
        if self.exposure == "fixed":
            return float(exposure_s), float(self.gain)
        exposure = min(self.reference_exposure_s / self.light, self.max_exposure_s)
        gain = min(max(1.0, self.reference_exposure_s / (self.light * exposure)), self.max_gain)
        return float(exposure), float(gain)

    def vignette(self, height: int, width: int) -> np.ndarray:
        """``(height, width)`` irradiance factors: 1 at the centre, ``1 - vignetting`` at the corners.

        Example:
            >>> v = Sensor(vignetting=0.4).vignette(3, 5)
            >>> float(v[1, 2]), round(float(v[0, 0]), 3)
            (1.0, 0.6)
        """
        y, x = np.mgrid[0:height, 0:width].astype(np.float64)
        cy, cx = (height - 1) / 2.0, (width - 1) / 2.0
        r2 = ((x - cx) ** 2 + (y - cy) ** 2) / max(cx * cx + cy * cy, 1e-12)
        return 1.0 - self.vignetting * r2

    def capture(self, radiance: np.ndarray, exposure_s: float, gain: float,
                rng: np.random.Generator | None) -> np.ndarray:
        """The 8-bit frame of a rendered exposure.

        Args:
            radiance: ``(H, W)`` the render (grey levels, 0..255, float).
            exposure_s, gain: from :meth:`exposure_and_gain`.
            rng: the frame's random stream (unused, and may be ``None``, for a noise-free sensor).

        Returns:
            ``(H, W)`` uint8. The ideal sensor returns ``rint(radiance)`` clipped, byte for byte as before.
        """
        if self.is_ideal:
            return to_uint8(radiance)
        scale = self.light * exposure_s / self.reference_exposure_s
        irradiance = np.asarray(radiance, dtype=np.float64) / 255.0 * scale
        if self.vignetting:
            irradiance = irradiance * self.vignette(*irradiance.shape)
        if math.isfinite(self.full_well_e):
            electrons = rng.poisson(np.clip(irradiance, 0.0, None) * self.full_well_e).astype(np.float64)
            if self.read_noise_e:
                electrons += rng.normal(0.0, self.read_noise_e, electrons.shape)
            signal = electrons / self.full_well_e
        else:
            signal = irradiance
        signal = np.clip(gain * signal, 0.0, 1.0)
        if self.gamma != 1.0:
            signal = signal ** (1.0 / self.gamma)
        return np.rint(255.0 * signal).astype(np.uint8)


# the settings a range may replace, with the smallest value each may take (None: no bound) and whether it is inclusive
_NUMBERS = {"light": (0.0, False), "reference_exposure_s": (0.0, False), "max_exposure_s": (0.0, False),
            "gain": (0.0, False), "max_gain": (1.0, True), "full_well_e": (1.0, True), "read_noise_e": (0.0, True),
            "gamma": (0.0, False), "vignetting": (0.0, True)}


@dataclass(frozen=True)
class SensorSpec:
    """A ``sensor`` config checked: each number fixed, or a ``(low, high)`` range drawn per pair or flight.

    Example:
        >>> spec = SensorSpec.from_config({"name": "random", "light": [0.2, 1.0], "read_noise_e": [1, 8],
        ...                                "full_well_e": 6000})
        >>> spec.varies, 0.2 <= spec.draw(np.random.default_rng(3)).light <= 1.0
        (True, True)
        >>> SensorSpec.from_config({"name": "x", "gamma": -1})
        Traceback (most recent call last):
            ...
        data_gen.sensor.SensorError: sensor.gamma=-1.0 must be > 0
    """

    name: str
    values: tuple[tuple[str, object], ...]

    @staticmethod
    def from_config(node: Mapping) -> SensorSpec:
        """Check a ``sensor`` config (``conf/sensor/*.yaml``); raises :class:`SensorError` naming the setting.

        Args:
            node: a mapping of :class:`Sensor`'s attributes (numbers or ``[low, high]``) and ``name``.
        """
        node = dict(node)
        name = str(node.pop("name", "custom"))
        known = {f.name for f in fields(Sensor)}
        unknown = sorted(set(node) - known)
        if unknown:
            raise SensorError(f"sensor.{unknown[0]} is not a sensor setting; the settings are {sorted(known)}")
        values = []
        for key, value in node.items():
            if key == "exposure":
                if value not in EXPOSURES:
                    raise SensorError(f"sensor.exposure={value!r} is unknown; expected one of {list(EXPOSURES)}")
                values.append((key, str(value)))
                continue
            bounds = list(value) if isinstance(value, Sequence) and not isinstance(value, str) else [value]
            try:
                numbers = [float(v) for v in bounds]
            except (TypeError, ValueError):
                raise SensorError(f"sensor.{key}={value!r} must be a number or [low, high]") from None
            if len(numbers) not in (1, 2) or (len(numbers) == 2 and numbers[0] > numbers[1]):
                raise SensorError(f"sensor.{key}={value!r} must be a number or [low, high] with low <= high")
            low, inclusive = _NUMBERS[key]
            for number in numbers:
                if math.isnan(number) or (number < low if inclusive else number <= low):
                    raise SensorError(f"sensor.{key}={number} must be {'>=' if inclusive else '>'} {low:g}")
            if key == "vignetting" and max(numbers) >= 1.0:
                raise SensorError(f"sensor.vignetting={max(numbers)} must be below 1 (the corners keep some light)")
            values.append((key, tuple(numbers) if len(numbers) == 2 else numbers[0]))
        spec = SensorSpec(name, tuple(values))
        probe = spec.draw(np.random.default_rng(0))
        if probe.read_noise_e and math.isinf(probe.full_well_e):
            raise SensorError("sensor.read_noise_e needs a finite sensor.full_well_e (electrons at full scale)")
        return spec

    @property
    def varies(self) -> bool:
        """Whether some setting is a range (drawn per pair or flight)."""
        return any(isinstance(value, tuple) for _, value in self.values)

    @property
    def is_ideal(self) -> bool:
        """Every draw is the ideal sensor (so a data set's bytes and identity are those without a sensor)."""
        return not self.varies and self.draw(None).is_ideal

    def draw(self, rng: np.random.Generator | None) -> Sensor:
        """One :class:`Sensor`: each range drawn uniformly, in the order of the config (``rng`` may be ``None``
        when nothing varies)."""
        chosen = {}
        for key, value in self.values:
            chosen[key] = float(rng.uniform(*value)) if isinstance(value, tuple) else value
        return Sensor(**chosen)


def sensor_rng(seed_key) -> np.random.Generator:
    """The sensor's random stream for a pair (its seed key) or a flight's frame (``[seed, frame]``)."""
    return np.random.default_rng([*map(int, seed_key), SENSOR_STREAM])


__all__ = ["EXPOSURES", "SENSOR_STREAM", "Sensor", "SensorError", "SensorSpec", "sensor_rng"]
