"""The docstrings of ``posenet_lab.geometry``, ``losses`` and ``methods``: every public function and class documents
its arguments (with shapes), what it returns and a runnable example, and ``pytest`` runs those examples.

The examples themselves run as doctests of the packages (``--doctest-modules`` and ``testpaths`` in
``pyproject.toml``); this file checks that the documentation stays complete and that the examples stay collected.
"""

from __future__ import annotations

import enum
import importlib
import inspect
import pkgutil
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PACKAGES = ("posenet_lab.geometry", "posenet_lab.losses", "posenet_lab.methods")


def _modules() -> list[str]:
    names = []
    for package in PACKAGES:
        module = importlib.import_module(package)
        names += [info.name for info in pkgutil.iter_modules(module.__path__, prefix=f"{package}.")]
    return names


def _missing(obj) -> list[str]:
    """The sections ``obj``'s docstring lacks: ``Args:`` (or ``Attributes:``), ``Returns:`` and an example."""
    doc = inspect.getdoc(obj) or ""
    missing = [] if ">>>" in doc else ["an example (>>>)"]
    if inspect.isclass(obj):
        # an exception or an enum takes no settings of its own
        takes_settings = not issubclass(obj, (BaseException, enum.Enum))
        if takes_settings and "Args:" not in doc and "Attributes:" not in doc:
            missing.append("Args: or Attributes:")
        return missing
    if inspect.signature(obj).parameters and "Args:" not in doc:
        missing.append("Args:")
    if "Returns:" not in doc:
        missing.append("Returns:")
    return missing


@pytest.mark.parametrize("module_name", _modules())
def test_public_functions_and_classes_have_args_returns_and_an_example(module_name):
    module = importlib.import_module(module_name)
    public = {name: obj for name, obj in vars(module).items()
              if not name.startswith("_") and (inspect.isfunction(obj) or inspect.isclass(obj))
              and obj.__module__ == module_name}
    incomplete = {name: missing for name, obj in public.items() if (missing := _missing(obj))}
    assert not incomplete, f"{module_name}: docstrings without {incomplete}"


def test_the_test_command_runs_the_docstring_examples():
    tomllib = pytest.importorskip("tomllib")  # Python 3.11+
    options = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["pytest"]["ini_options"]
    assert "--doctest-modules" in options["addopts"]
    assert "-m 'not slow'" in options["addopts"]
    for package in PACKAGES:
        assert package.replace(".", "/") in options["testpaths"]
