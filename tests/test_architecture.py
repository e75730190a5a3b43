"""The shape of the repository: every app is a console script, no module imports an app, the conventions and the
prose stay inside the project."""

from __future__ import annotations

import ast
import importlib
import re
from pathlib import Path

import pytest

tomllib = pytest.importorskip("tomllib")  # Python 3.11+

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("posenet_lab", "data_gen")


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def package_modules() -> dict[str, Path]:
    return {module_name(p): p for package in PACKAGES for p in sorted((ROOT / package).rglob("*.py"))}


def console_scripts() -> dict[str, str]:
    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    return {name: target for name, target in scripts.items()}


def app_modules() -> set[str]:
    """The modules with a ``main`` an app runs: those of the console scripts."""
    return {target.split(":")[0] for target in console_scripts().values()}


def imported_modules(path: Path, name: str) -> set[str]:
    """Every module ``path`` imports, anywhere in it (relative imports resolved, ``from X import y`` as ``X`` and
    ``X.y``)."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                base = ".".join(anchor + ([base] if base else []))
            found.add(base)
            found.update(f"{base}.{alias.name}" for alias in node.names)
    return found


def test_every_app_is_a_console_script_that_imports():
    modules = package_modules()
    with_main = {name for name, path in modules.items()
                 if re.search(r"^def main\(", path.read_text(), flags=re.M) and not name.endswith("cli")}
    assert with_main == app_modules()
    for script, target in console_scripts().items():
        module, function = target.split(":")
        assert callable(getattr(importlib.import_module(module), function)), script


def test_no_module_imports_an_app():
    apps = app_modules()
    shims = {"posenet_lab.vio.__main__": {"posenet_lab.vio.run"}}  # python -m posenet_lab.vio
    offenders = {}
    for name, path in package_modules().items():
        reached = (imported_modules(path, name) & apps) - {name} - shims.get(name, set())
        if reached:
            offenders[name] = sorted(reached)
    assert not offenders, f"modules importing an app: {offenders}"


def test_the_import_scan_sees_relative_and_nested_imports(tmp_path):
    path = tmp_path / "example.py"
    path.write_text("def f():\n    from .run import main\n    from .. import fly\n    import data_gen.simulate\n")
    found = imported_modules(path, "posenet_lab.vio.example")
    assert {"posenet_lab.vio.run", "posenet_lab.fly", "data_gen.simulate"} <= found


SESSION_PROSE = re.compile(
    r"\b(this|that|a|an|the|one|each|every|previous|earlier|later|next|last|first|second|third|fourth|fifth|sixth"
    r"|seventh|eighth|ninth|tenth|current)\s+sessions?\b|\bsessions?\s+(before|after|ago|earlier)\b", re.I)


def text_files() -> list[Path]:
    files = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")), *sorted((ROOT / "conf").rglob("*.yaml"))]
    for folder in (*PACKAGES, "benchmarks", "tests"):
        files += sorted((ROOT / folder).rglob("*.py")) + sorted((ROOT / folder).rglob("*.md"))
    return [f for f in files if f.resolve() != Path(__file__).resolve()]


@pytest.mark.parametrize("pattern,where", [(SESSION_PROSE, "prose about sessions"),
                                           (re.compile(r"shared/spec|CONVENTIONS\.md"), "a path outside the repo")])
def test_the_repository_speaks_of_the_project_alone(pattern, where):
    hits = [f"{f.relative_to(ROOT)}:{i}: {line.strip()[:80]}" for f in text_files()
            for i, line in enumerate(f.read_text(errors="replace").splitlines(), 1) if pattern.search(line)]
    assert not hits, f"{where}: {hits[:10]}"
    example = " ".join(["as a fourth", "session", "found"])  # joined: the file itself holds no such prose
    assert SESSION_PROSE.search(example) and not SESSION_PROSE.search('scope="session"')


def test_the_conventions_live_in_the_repository():
    text = (ROOT / "docs" / "conventions.md").read_text()
    assert "homo8" in text and "t_cam2" in text


# What the data generator may use of posenet_lab: the geometry, the registries, the on-disk formats it writes and
# the small common core.
GENERATOR_CORE = ("posenet_lab.geometry", "posenet_lab.registry", "posenet_lab.configs", "posenet_lab.cli",
                  "posenet_lab.errors", "posenet_lab.machine", "posenet_lab.sequences.sequence",
                  "posenet_lab.data.store", "posenet_lab.data.planar", "posenet_lab.data.formats")


def test_the_generator_depends_on_the_core_of_posenet_lab_only():
    offenders = {}
    for name, path in package_modules().items():
        if not name.startswith("data_gen"):
            continue
        used = {m for m in imported_modules(path, name) if m.startswith("posenet_lab.")}
        # posenet_lab.data itself: its package file imports nothing until a loader is asked for (PEP 562)
        outside = sorted(m for m in used if not m.startswith(GENERATOR_CORE)
                         and m not in ("posenet_lab.__version__", "posenet_lab.data"))
        if outside:
            offenders[name] = outside
    assert not offenders, f"data_gen modules reaching beyond posenet_lab's core: {offenders}"


def test_the_generator_apps_load_no_network():
    import subprocess
    import sys

    apps = sorted(m for m in app_modules() if m.startswith("data_gen"))
    code = (f"import sys\nfor m in {apps!r}: __import__(m)\n"
            "print(sorted(m for m in sys.modules if m.startswith(('posenet_lab.models', 'posenet_lab.training',\n"
            "                                                    'posenet_lab.data.datamodule', 'lightning'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True)
    assert out.stdout.strip() == "[]", out.stdout


# Module names used more than once, each for the same concept in another layer.
SHARED_NAMES = {
    "__init__.py": "packages",
    "base.py": "the interface of its package (losses.base: Loss; methods.base: Method; models.bodies.base: Body)",
    "errors.py": "the error types of its package",
    "uncertainty.py": "predicted sigma: the network's head (models) and its scores (metrics)",
    "evaluate.py": "the evaluate app and its benchmark", "fly.py": "the fly app and its benchmark",
    "warp.py": "the warp and its benchmark",
}


def test_no_two_modules_share_a_name_for_different_things():
    seen: dict[str, list[str]] = {}
    for folder in (*PACKAGES, "benchmarks"):
        for path in (ROOT / folder).rglob("*.py"):
            seen.setdefault(path.name, []).append(str(path.relative_to(ROOT)))
    shared = {name: sorted(paths) for name, paths in seen.items() if len(paths) > 1}
    assert set(shared) <= set(SHARED_NAMES), {n: p for n, p in shared.items() if n not in SHARED_NAMES}
