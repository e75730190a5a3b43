"""Bad inputs of the commands that used to end in a traceback or pass unnoticed: an output folder that cannot be
written (read-only, or a file in the way), and run folders that the report cannot read as they are (a result file
cut short, sweep jobs that failed, were killed or never ran)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
from omegaconf import OmegaConf, open_dict

from data_gen import simulate
from posenet_lab.cli import FAILED_FILE, reports_errors
from posenet_lab.configs import compose
from posenet_lab.report import main as report_main

from .conftest import REPO

TINY = ["flight=shuttle", "format=euroc", "camera=down", "duration_s=0.5", "camera_timing.fps=10",
        "render.renders_per_exposure=2", "progress=false", "floor.tile_px=128"]

# Each command with small inputs; {flight} is a tiny simulated flight.
COMMANDS = {
    "data_gen.generate": ["data_gen=quick", "num_pairs=4", "workers=1", "progress=false"],
    "data_gen.simulate": TINY,
    "posenet_lab.fly": ["sequence={flight}", "baselines=[]", "plots=false"],
    "posenet_lab.vio": ["sequence={flight}", "measurement=none", "baselines=[]", "plots=false", "progress=false"],
}


@pytest.fixture(scope="module")
def shared():
    """A folder any user may read, with a tiny flight in it and ``scratch/`` that any user may write (the commands
    of the read-only tests run as another user where the tests run as root)."""
    root = Path(tempfile.mkdtemp(prefix="posenet-bad-inputs-"))
    root.chmod(0o755)
    simulate.fly(compose("fly", [f"out={root / 'flight'}", *TINY]))
    (root / "scratch").mkdir()
    (root / "scratch").chmod(0o777)
    yield root
    for folder in root.rglob("*"):
        if folder.is_dir():
            folder.chmod(0o777)  # read-only folders of the tests, removable again
    shutil.rmtree(root, ignore_errors=True)


def as_a_user_bound_by_permissions() -> list[str]:
    """The prefix of a command that runs as a user whom a read-only folder stops: none for a regular user; for root
    (who writes into any folder), ``setpriv`` to ``nobody``, or a skip where Python cannot run so."""
    if os.geteuid() != 0:
        return []
    prefix = ["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups"]
    if shutil.which("setpriv") is None or subprocess.run([*prefix, sys.executable, "-c", "pass"], cwd=REPO,
                                                         capture_output=True).returncode != 0:
        pytest.skip("running as root, who writes into read-only folders, and Python cannot run as another user here")
    return prefix


def run_command(module: str, out: Path, shared: Path, prefix: list[str] = ()) -> subprocess.CompletedProcess:
    scratch = shared / "scratch"
    args = [a.replace("{flight}", str(shared / "flight")) for a in COMMANDS[module]]
    env = {k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"}
    env.update(HOME=str(scratch), MPLCONFIGDIR=str(scratch))
    return subprocess.run([*prefix, sys.executable, "-m", module, *args, f"out={out}",
                           f"hydra.run.dir={scratch / 'hydra' / module}"], cwd=REPO, env=env, capture_output=True,
                          text=True, timeout=600)


def last_line(result: subprocess.CompletedProcess) -> str:
    assert result.returncode == 1, result.stderr[-3000:]
    assert "Traceback" not in result.stderr, result.stderr[-3000:]
    return result.stderr.strip().splitlines()[-1]


@pytest.mark.parametrize("module", list(COMMANDS))
def test_a_read_only_output_folder_is_refused_before_any_work_naming_it(shared, module):
    """It used to be a PermissionError traceback, for fly and vio only after the whole flight had been run."""
    prefix = as_a_user_bound_by_permissions()
    folder = shared / f"read_only_{module}"
    folder.mkdir()
    folder.chmod(0o555)
    result = run_command(module, folder / "out", shared, prefix)
    assert last_line(result) == (f"error: out='{folder / 'out'}' would be made in '{folder}', which is not writable "
                                 "(read-only, or another user's): choose another out= or make it writable")
    assert not (folder / "out").exists()


@pytest.mark.parametrize("module", list(COMMANDS))
def test_an_output_folder_under_a_regular_file_is_refused_naming_the_file(shared, module, tmp_path):
    blocker = tmp_path / "notes.txt"
    blocker.write_text("not a folder")
    result = run_command(module, blocker / "out", shared)
    assert last_line(result) == (f"error: out='{blocker / 'out'}' lies under '{blocker}', which is a file, not a "
                                 "folder: choose another out=")


def test_a_file_system_error_anywhere_in_a_command_is_one_line_naming_the_folder(tmp_path):
    """Where no check comes first (a file inside a writable out= that refuses), a PermissionError, a read-only or a
    full disk is one line naming the path and its folder; any other OSError (a bug) keeps its traceback."""
    target = tmp_path / "run" / "metrics.json"

    @reports_errors
    def refused():
        raise PermissionError(13, "Permission denied", str(target))

    with pytest.raises(SystemExit) as caught:
        refused()
    assert str(caught.value) == (f"error: cannot write '{target}' into the folder '{tmp_path}' (permission denied): "
                                 "make it writable, or choose another output folder")

    @reports_errors
    def a_bug():
        raise ConnectionResetError(104, "Connection reset by peer")

    with pytest.raises(ConnectionResetError):
        a_bug()


# ---------------------------------------------------------------------------------------------------------------
# The report


def make_run(folder: Path, *overrides: str, metrics: dict | None = None, hydra_only: bool = False) -> Path:
    """A run folder as ``train`` leaves it: its config (with Hydra's copy), and ``metrics.json`` once finished."""
    config = compose("train", ["model=table1_row8", *overrides])
    (folder / ".hydra").mkdir(parents=True)
    OmegaConf.save(config, folder / ".hydra" / "config.yaml")
    if not hydra_only:
        OmegaConf.save(config, folder / "config.yaml")
    if metrics is not None:
        (folder / "metrics.json").write_text(json.dumps(metrics))
    return folder


def make_sweep(sweep: Path, task: list[str]) -> None:
    """The ``multirun.yaml`` Hydra writes into a sweep's folder as it starts."""
    config = compose("train", ["model=table1_row8"], return_hydra_config=True)
    with open_dict(config):
        config.hydra.overrides.task = task
    sweep.mkdir(parents=True)
    OmegaConf.save(config, sweep / "multirun.yaml")


def test_the_report_marks_finished_failed_killed_and_never_run_jobs_and_skips_a_cut_short_file(tmp_path, capsys):
    sweep = tmp_path / "sweep"
    make_sweep(sweep, ["model=table1_row8", "seed=0,1,2,3,4"])
    finished = make_run(sweep / "0", "seed=0", metrics={"epochs": 1, "global_step": 2, "wall_s": 60.0,
                                                        "metrics": {"test/epe_std_x": 0.01}})
    (finished / "eval" / "sharp").mkdir(parents=True)
    cut_short = finished / "eval" / "sharp" / "metrics.json"
    cut_short.write_text('{"network": {"inlier_rate": 0.9, "epe_st')
    failed = make_run(sweep / "1", "seed=1")
    (failed / FAILED_FILE).write_text("job 1 (model=table1_row8 seed=1) failed: error: data.batch_size must be at "
                                      "least 1, got 0\n")
    make_run(sweep / "2", "seed=2")  # killed: its config, no final metrics
    unbuildable = make_run(sweep / "4", "seed=4", "+model.no_such_argument=1", hydra_only=True)
    (unbuildable / FAILED_FILE).write_text("job 4 (seed=4) failed: error: model: no_such_argument\n")

    assert report_main([f"runs={sweep}", f"out={tmp_path / 'report'}"]) == 0
    markdown = (tmp_path / "report" / "report.md").read_text()
    table3 = markdown.split("## Table III shape")[1].split("##")[0]
    assert table3.splitlines()[2].endswith("| status |")
    for row, status in ((0, "finished"), (1, "failed: data.batch_size must be at least 1, got 0"),
                        (2, "incomplete (no final metrics.json)")):
        assert any(line.startswith(f"| {row} | table1_row8 |") and line.endswith(f"| {status} |")
                   for line in table3.splitlines()), table3
    runs = markdown.split("## Runs")[1]
    assert f"0. `{sweep / '0'}`: finished" in runs
    assert f"- `{sweep / '3'}`: not run (model=table1_row8 seed=3) (not in the tables)" in runs
    assert f"- `{sweep / '4'}`: failed: model: no_such_argument (not in the tables)" in runs
    notes = markdown.split("## Notes")[1]
    assert f"- skipped {cut_short}: not valid JSON, cut short or damaged" in notes
    assert f"{sweep / '4'} (failed: model: no_such_argument): left out of the tables" in notes
    assert f"note: skipped {cut_short}: not valid JSON" in capsys.readouterr().err


def test_report_into_an_existing_regular_file_is_one_line_naming_it(tmp_path):
    """It used to be a FileExistsError traceback, after every run had been read."""
    run = make_run(tmp_path / "run", metrics={"epochs": 1, "global_step": 2, "metrics": {}})
    blocker = tmp_path / "report.md"
    blocker.write_text("an earlier report")
    result = subprocess.run([sys.executable, "-m", "posenet_lab.report", f"runs={run}", f"out={blocker}"], cwd=REPO,
                            capture_output=True, text=True, timeout=600)
    assert last_line(result) == f"error: out='{blocker}' is a file, not a folder: choose another out="
    assert blocker.read_text() == "an earlier report"
