"""Name -> factory tables for the platform's extension points (block kinds, baselines, backends, data formats...).

One :class:`Registry` per extension point. Entries register themselves where they are defined::

    BODIES = Registry("block kind", setting="model.blocks[k].kind")

    @BODIES.register("conv")
    class ConvStack(nn.Module): ...

``available()`` is derived from the table (never kept by hand beside it), and ``get(name)`` fails with a message
that names the setting and lists what would be accepted. A package whose modules register entries can be
imported as a whole with :func:`import_submodules`, so that adding an entry is adding one file.
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Callable, Sequence
from typing import Generic, TypeVar

T = TypeVar("T")


class UnknownEntryError(ValueError):
    """A name that no entry of a registry carries (the message names the setting and the accepted names)."""


class Registry(Generic[T]):
    """A table of named factories.

    Args:
        what: what an entry is, for messages (``"block kind"``).
        setting: the config setting that picks an entry, for messages (``"model.blocks[k].kind"``).
    """

    def __init__(self, what: str, setting: str | None = None) -> None:
        self.what = what
        self.setting = setting
        self._entries: dict[str, T] = {}
        self._available: dict[str, Callable[[], bool]] = {}
        self._absent_reason: dict[str, str] = {}

    def register(self, name: str, available: Callable[[], bool] | None = None,
                 absent_reason: str = "") -> Callable[[T], T]:
        """Decorator adding ``obj`` under ``name``; ``available`` (optional) says whether it works here (e.g. a
        detector missing from this OpenCV build), ``absent_reason`` what to tell the user when it does not."""

        def add(obj: T) -> T:
            if name in self._entries and self._entries[name] is not obj:
                raise ValueError(f"{self.what} {name!r} is registered twice ({self._entries[name]!r} and {obj!r})")
            self._entries[name] = obj
            if available is not None:
                self._available[name] = available
                self._absent_reason[name] = absent_reason
            return obj

        return add

    def add(self, name: str, obj: T, **kwargs) -> T:
        """``register`` without the decorator syntax."""
        return self.register(name, **kwargs)(obj)

    def remove(self, name: str) -> None:
        """Take ``name`` out of the table (e.g. an entry a test registered)."""
        self._entries.pop(name, None)
        self._available.pop(name, None)
        self._absent_reason.pop(name, None)

    def absent_reason(self, name: str) -> str:
        """Why ``name`` is not usable on this machine (empty where it is, or no reason was registered)."""
        return self._absent_reason.get(name, "")

    def __contains__(self, name: object) -> bool:
        return name in self._entries and self._available.get(name, lambda: True)()

    def names(self) -> list[str]:
        """Every registered name, available here or not, in registration order."""
        return list(self._entries)

    def available(self) -> list[str]:
        """The names that can be used on this machine, in registration order."""
        return [n for n in self._entries if n in self]

    def get(self, name: str, where: str | None = None) -> T:
        """The entry called ``name``; ``where`` overrides the setting named in the error."""
        setting = where or self.setting
        label = f"{setting}={name!r}" if setting else f"{self.what} {name!r}"
        if name not in self._entries:
            raise UnknownEntryError(f"{label} is unknown; expected one of {self.available()}")
        if name not in self:
            reason = self._absent_reason.get(name) or "it is not available on this machine"
            raise UnknownEntryError(f"{label}: {reason}; available: {self.available()}")
        return self._entries[name]

    def __repr__(self) -> str:
        return f"Registry({self.what!r}, {self.names()})"


class RegistryNames(Sequence[str]):
    """The names of a registry's entries usable here, read at each use (so an entry registered later is listed
    too); indexes, compares and prints like the tuple of those names."""

    def __init__(self, registry: Registry) -> None:
        self._registry = registry

    def __getitem__(self, index):
        return tuple(self._registry.available())[index]

    def __len__(self) -> int:
        return len(self._registry.available())

    def __contains__(self, name: object) -> bool:
        return name in self._registry

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Sequence) and tuple(self) == tuple(other)

    def __repr__(self) -> str:
        return repr(tuple(self))


def import_submodules(package: str) -> list[str]:
    """Import every module of ``package`` (so their ``@REGISTRY.register`` lines run); returns their names."""
    module = importlib.import_module(package)
    names = []
    for info in pkgutil.iter_modules(module.__path__, prefix=f"{package}."):
        importlib.import_module(info.name)
        names.append(info.name)
    return names


__all__ = ["Registry", "UnknownEntryError", "import_submodules"]
