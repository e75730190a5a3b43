"""Two flights whose folders share a name (``p1/seq``, ``p2/seq``) never mix their results: ``fly`` and ``vio``
refuse to write the second into the first one's default folder, naming both (each case a command)."""

from __future__ import annotations

import json
import subprocess
import sys

from data_gen import simulate
from posenet_lab.configs import compose

TINY = ["flight=shuttle", "format=euroc", "camera=down", "duration_s=0.5", "camera_timing.fps=10",
        "render.renders_per_exposure=2", "progress=false", "floor.tile_px=128"]


def run(app: str, *args: str, cwd):
    return subprocess.run([sys.executable, "-m", app, *args, f"hydra.run.dir={cwd / 'hydra'}"], cwd=cwd,
                          capture_output=True, text=True, timeout=600)


def test_fly_and_vio_refuse_to_mix_two_flights_of_one_name(tmp_path):
    for seed, parent in ((1, "p1"), (2, "p2")):
        simulate.fly(compose("fly", [f"out={tmp_path / parent / 'seq'}", f"seed={seed}", *TINY]))
    commands = {"posenet_lab.fly": ["baselines=[]", "plots=false"],
                "posenet_lab.vio": ["measurement=none", "baselines=[]", "plots=false", "progress=false"]}
    for app, args in commands.items():
        first = run(app, f"sequence={tmp_path / 'p1' / 'seq'}", *args, cwd=tmp_path)
        assert first.returncode == 0, first.stderr[-2000:]
        written = sorted(tmp_path.glob(f"outputs/{app.rsplit('.', 1)[-1]}/seq/**/metrics.json"))
        assert len(written) == 1
        before = written[0].read_text()
        second = run(app, f"sequence={tmp_path / 'p2' / 'seq'}", *args, cwd=tmp_path)
        assert second.returncode != 0
        message = second.stderr.strip().splitlines()[-1]
        assert "holds" in message and "another flight" in message and str(tmp_path / "p1" / "seq") in message
        assert "pass out= to keep both" in message
        assert written[0].read_text() == before  # the first flight's results, untouched
        assert json.loads(before)["sequence"] == str(tmp_path / "p1" / "seq")
        again = run(app, f"sequence={tmp_path / 'p1' / 'seq'}", *args, cwd=tmp_path)  # the same flight: replaced
        assert again.returncode == 0, again.stderr[-2000:]
