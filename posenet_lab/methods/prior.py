"""The translation prior a method is given in its input pose (``prior=``), one type for every app."""

from __future__ import annotations

from enum import Enum

from .base import MethodError


class Prior(str, Enum):
    """Where the input pose's translation comes from.

    * ``zero``: no prior (the paper's default input);
    * ``previous``: the previous pair's estimate carried to this pair at constant world velocity (flights only);
    * ``truth``: the ground truth (with optional noise): an upper bound, a prior-pose experiment.

    Example:
        >>> Prior.parse("previous", allowed=(Prior.ZERO, Prior.PREVIOUS)).value
        'previous'
    """

    ZERO = "zero"
    PREVIOUS = "previous"
    TRUTH = "truth"

    @classmethod
    def parse(cls, value: object, allowed: tuple[Prior, ...] | None = None, setting: str = "prior") -> Prior:
        """``value`` as a :class:`Prior`, checked against ``allowed`` (the message names ``setting``).

        Args:
            value: a :class:`Prior` or its name.
            allowed: the priors that apply (``None``: all).
            setting: the setting named in the error.

        Returns:
            the :class:`Prior` (``MethodError`` for an unknown one or one not allowed).

        Example:
            >>> Prior.parse("truth").value
            'truth'
            >>> Prior.parse("previous", allowed=(Prior.ZERO, Prior.TRUTH), setting="evaluate.prior")
            Traceback (most recent call last):
                ...
            posenet_lab.methods.base.MethodError: evaluate.prior=previous does not apply here; expected one of ...
        """
        allowed = tuple(cls) if allowed is None else allowed
        names = [p.value for p in allowed]
        try:
            prior = value if isinstance(value, cls) else cls(str(value))
        except ValueError:
            raise MethodError(f"{setting}={value!r} is unknown; expected one of {names}") from None
        if prior not in allowed:
            raise MethodError(f"{setting}={prior.value} does not apply here; expected one of {names}")
        return prior


__all__ = ["Prior"]
