"""Every command-line app reports a foreseen error as one line naming the setting or file, without a traceback
(which ``HYDRA_FULL_ERROR=1`` brings back)."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from posenet_lab.configs import is_number, is_whole

from .conftest import REPO


def run_app(module: str, *args: str, full_error: bool = False) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"}
    if full_error:
        env["HYDRA_FULL_ERROR"] = "1"
    return subprocess.run([sys.executable, "-m", module, *args], cwd=REPO, capture_output=True, text=True, env=env,
                          timeout=1800)


@pytest.mark.parametrize("module,args,message", [
    ("data_gen.generate", ["data_gen.velocity.mode=spiral", "out={tmp}/data"], "data_gen.velocity.mode='spiral'"),
    ("data_gen.inspect", ["root={tmp}/nothing"], "nothing"),
    ("data_gen.export_planar", ["root={tmp}/nothing", "out={tmp}/planar"], "nothing"),
    ("data_gen.import_planar", ["root={tmp}/nothing", "out={tmp}/native"], "PoseNet_Planar folder"),
    ("data_gen.simulate", ["out={tmp}/flight", "imu.rate_hz=-5"], "imu.rate_hz"),
    ("data_gen.simulate", ["out={tmp}/flight", "duration_s=1e9"], "duration_s=1e+09 would need about 95.7 TiB"),
    ("posenet_lab.evaluate", ["data.root={tmp}/nothing", "window=0"], "window=0"),
    ("posenet_lab.fly", ["sequence={tmp}/nothing"], "nothing"),
    ("posenet_lab.train", ["optimizer.warmup_steps=-1", "data.root={tmp}/data"], "optimizer.warmup_steps=-1"),
])
def test_a_foreseen_error_is_one_line(tmp_path, module, args, message):
    args = [a.replace("{tmp}", str(tmp_path)) for a in args] + [f"hydra.run.dir={tmp_path / 'hydra'}"]
    result = run_app(module, *args)
    assert result.returncode == 1, result.stderr[-2000:]
    assert "Traceback" not in result.stderr, result.stderr[-2000:]
    last = result.stderr.strip().splitlines()[-1]
    assert last.startswith("error: ") and message in last, result.stderr[-2000:]


def test_hydra_full_error_shows_the_traceback(tmp_path):
    result = run_app("data_gen.simulate", f"out={tmp_path}/flight", "imu.rate_hz=-5",
                     f"hydra.run.dir={tmp_path / 'hydra'}", full_error=True)
    assert result.returncode == 1 and "Traceback" in result.stderr and "imu.rate_hz" in result.stderr


def test_one_except_catches_training_and_generation_config_errors():
    """A caller that catches ``posenet_lab.train.ConfigError`` also catches a bad data-generation setting."""
    from omegaconf import OmegaConf

    from data_gen.config import kill_after_chunks
    from posenet_lab.train import ConfigError

    with pytest.raises(ConfigError, match="kill_after_chunks"):
        kill_after_chunks(OmegaConf.create({"kill_after_chunks": 0}))


@pytest.mark.parametrize("value,number,whole", [
    (3, True, True), (2.5, True, False), (0, True, False), (-1.0, True, False),
    (True, False, False), (False, False, False), (float("nan"), False, False), (float("inf"), False, False),
    ("3", False, False), (None, False, False),
])
def test_settings_that_are_numbers(value, number, whole):
    """``is_number``: a finite int or float; ``is_whole``: an int of at least 1. A bool, which Python counts as an
    int, is neither."""
    assert is_number(value) is number
    assert is_whole(value) is whole
