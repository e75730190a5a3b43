"""Every command the README shows is run by a test exactly as printed.

The fast tests read the README's ```bash blocks and check that their commands are the list below (so a README
change without a test change fails) and that every page the README and the docs link to exists. The slow test runs
the ten-minute tour, command by command, in the repository root with this interpreter. ``make demo`` and
``make test`` are listed but not run here: CI and the fresh-clone check run them.
"""

from __future__ import annotations

import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
README = REPO / "README.md"

# The README's commands, in the order printed. Change this list together with the README.
MAKE_COMMANDS = ["make demo", "make test"]
TOUR = [
    "python -m posenet_lab.train experiment=quickstart",
    "python -m posenet_lab.evaluate run=pretrained/cpu_reference data.root=outputs/data/quickstart/test "
    '"baselines=[sift]"',
    "python -m data_gen.simulate flight=flight4 out=outputs/flights/flight4 overwrite=true",
    'python -m posenet_lab.fly run=pretrained/cpu_reference sequence=outputs/flights/flight4 "baselines=[sift]" '
    "frames.stop=301",
    "python -m posenet_lab.vio run=pretrained/cpu_reference sequence=outputs/flights/flight4 frames.stop=301",
]
EXPECTED = MAKE_COMMANDS + TOUR

# What each app prints when it has written its results (the marker the slow test looks for).
MARKERS = {
    "posenet_lab.train": "RUN_DIR",
    "posenet_lab.evaluate": "EVAL_DIR",
    "data_gen.simulate": "data_gen.simulate:",
    "posenet_lab.fly": "FLY_DIR",
    "posenet_lab.vio": "VIO_DIR",
}


def strip_comment(line: str) -> str:
    """``line`` without a trailing shell comment (a ``#`` outside quotes that starts a word)."""
    quote = None
    for i, ch in enumerate(line):
        if quote:
            if ch == quote:
                quote = None
        elif ch in "'\"":
            quote = ch
        elif ch == "#" and (i == 0 or line[i - 1].isspace()):
            return line[:i].rstrip()
    return line.rstrip()


def bash_commands(markdown: str) -> list[str]:
    """Every command line of the ```bash blocks of ``markdown``: continuations joined, comments stripped."""
    commands = []
    for block in re.findall(r"^```bash\n(.*?)^```", markdown, flags=re.S | re.M):
        pending = ""
        for raw in block.splitlines():
            line = strip_comment(raw) if not pending else strip_comment(" " + raw.strip())
            if line.endswith("\\"):
                pending += line[:-1].rstrip() + " "
                continue
            command = " ".join((pending + line).split())
            pending = ""
            if command:
                commands.append(command)
        if pending.strip():
            commands.append(" ".join(pending.split()))
    return commands


def readme_commands() -> list[str]:
    return bash_commands(README.read_text())


def argv_of(command: str) -> list[str]:
    """The command as printed, with a leading ``python`` replaced by this interpreter."""
    argv = shlex.split(command)
    if argv[0] == "python":
        argv[0] = sys.executable
    return argv


def test_the_parser_joins_continuations_and_strips_comments():
    text = "```bash\npython -m a x=1   # a comment\npython -m b \\\n    \"y=[1, 2]\" z='#not'  # c\n```\n"
    assert bash_commands(text) == ["python -m a x=1", "python -m b \"y=[1, 2]\" z='#not'"]


def test_the_readme_shows_exactly_the_commands_this_file_runs():
    assert readme_commands() == EXPECTED


def test_the_readme_stays_an_entrance():
    text = README.read_text()
    assert len(text.splitlines()) <= 250
    assert not re.search(r"\bsessions?\b", text, flags=re.I)


def _links(page: Path) -> list[str]:
    return [target for target in re.findall(r"\]\(([^)\s]+)\)", page.read_text())
            if not re.match(r"[a-z]+://", target) and not target.startswith("#")]


def _anchors(page: Path) -> set[str]:
    """GitHub's heading anchors: lower case, punctuation but ``-`` and ``_`` dropped, spaces as ``-``."""
    headings = re.findall(r"^#+ (.+)$", re.sub(r"^```.*?^```", "", page.read_text(), flags=re.S | re.M), flags=re.M)
    return {re.sub(r"[^\w\- ]", "", h.strip().lower()).replace(" ", "-") for h in headings}


@pytest.mark.parametrize("page", [README, *sorted((REPO / "docs").glob("*.md"))], ids=lambda p: p.name)
def test_every_link_resolves(page):
    missing = []
    for target in _links(page):
        path, _, anchor = target.partition("#")
        linked = (page.parent / path).resolve()
        if not linked.exists() or (anchor and linked.suffix == ".md" and anchor not in _anchors(linked)):
            missing.append(target)
    assert not missing, f"{page.name} links to missing files or headings: {missing}"


def test_every_docs_page_is_linked_from_the_readme():
    linked = {Path(t.split("#")[0]).name for t in _links(README)}
    pages = {p.name for p in (REPO / "docs").glob("*.md")}
    assert pages <= linked, f"not linked from the README: {sorted(pages - linked)}"


@pytest.mark.slow
def test_the_tour_runs_as_printed():
    """The tour in order (each step reads what the one before wrote): minutes on 2 cores."""
    for command in TOUR:
        module = shlex.split(command)[2]
        out = subprocess.run(argv_of(command), cwd=REPO, capture_output=True, text=True, timeout=1800)
        log = out.stdout + out.stderr
        assert out.returncode == 0, f"{command}\n{log[-3000:]}"
        assert MARKERS[module] in log, f"{command} printed no {MARKERS[module]}\n{log[-3000:]}"
