"""Shipped networks: ``run=pretrained/<name>`` becomes a run folder under outputs/ (never written into the package),
checked against its manifest; ``export pack=NAME`` writes one from a run."""

from __future__ import annotations

import json

import pytest
import torch
from hydra.utils import instantiate
from omegaconf import OmegaConf

from posenet_lab import runs
from posenet_lab.configs import compose
from posenet_lab.export import main as export_main


def _tiny_run(tmp_path):
    cfg = OmegaConf.create({"model": compose("train", ["model=table1_row8", "model.uncertainty=gaussian"]).model,
                            "data": {"root": "unused", "target": "mid"}})
    net = instantiate(cfg.model)
    run = tmp_path / "run"
    runs.write_config(run, cfg)
    (run / "checkpoints").mkdir()
    state = {f"net.{k}": v for k, v in net.state_dict().items()}
    torch.save({"state_dict": state, "optimizer_states": [{"state": {0: torch.zeros(1000)}}]},
               run / "checkpoints" / "epoch_000.ckpt")
    (run / "metrics.json").write_text(json.dumps({"metrics": {"val/epe_norm": 0.5, "train/loss": 1.0}}))
    return run, net


def test_a_packed_network_is_used_by_name_and_materialised_outside_the_package(tmp_path, monkeypatch, tiny_data):
    run, net = _tiny_run(tmp_path)
    shipped, materialised = tmp_path / "shipped", tmp_path / "outputs_runs_pretrained"
    monkeypatch.setattr(runs, "PRETRAINED_DIR", shipped)
    monkeypatch.setattr(runs, "PRETRAINED_RUNS", materialised)
    assert export_main([f"run={run}", "pack=tiny", f"out={shipped}"]) == 0
    (shipped / "tiny" / "README.md").write_text("# tiny\n")
    manifest = json.loads((shipped / "tiny" / "manifest.json").read_text())
    assert manifest["metrics"] == {"val/epe_norm": 0.5} and manifest["model"] == "table1_row8"
    weights = torch.load(shipped / "tiny" / "weights.pt", weights_only=True)
    assert set(weights) == {"state_dict"}  # no optimizer state
    assert runs.pretrained_names() == ["tiny"]

    folder = runs.resolve_run("pretrained/tiny")
    assert folder == materialised / "tiny"
    loaded, checkpoint = runs.load_network(folder)
    for key, value in net.state_dict().items():
        assert torch.equal(loaded.state_dict()[key], value)

    from posenet_lab.evaluate import evaluate

    result = evaluate(compose("evaluate", ["run=pretrained/tiny", f"data.root={tiny_data / 'test'}", "plots=false"]))
    assert result["run"] == str(materialised / "tiny")
    assert (materialised / "tiny" / "eval").is_dir() and not (shipped / "tiny" / "eval").exists()

    # A damaged materialised copy is replaced; a damaged shipped file is refused, naming it.
    (folder / "checkpoints" / "pretrained.ckpt").write_bytes(b"truncated")
    runs.resolve_run("pretrained/tiny")
    runs.load_network(folder)
    (shipped / "tiny" / "weights.pt").write_bytes(b"damaged")
    (folder / "checkpoints" / "pretrained.ckpt").unlink()
    with pytest.raises(runs.RunError, match=r"weights.pt' does not match its manifest's SHA-256"):
        runs.resolve_run("pretrained/tiny")
    with pytest.raises(runs.RunError, match=r"run=pretrained/nothing: no such shipped network; available: "
                                            r"\['pretrained/tiny'\]"):
        runs.resolve_run("pretrained/nothing")


def test_the_shipped_networks_load_with_weights_only(tmp_path):
    names = runs.pretrained_names()
    assert names, "the package ships at least one network"
    for name in names:
        folder = runs.materialise_pretrained(name, into=tmp_path)
        net, _ = runs.load_network(folder)
        manifest = json.loads((runs.PRETRAINED_DIR / name / "manifest.json").read_text())
        assert net.name == manifest["model"]
        assert (runs.PRETRAINED_DIR / name / "README.md").read_text().strip()


def test_an_edited_unpacked_config_is_replaced_by_the_shipped_one(tmp_path):
    folder = runs.materialise_pretrained("cpu_selfsup", into=tmp_path)
    shipped = (runs.PRETRAINED_DIR / "cpu_selfsup" / runs.CONFIG_FILE).read_bytes()
    edited = shipped.replace(b"lr: 0.001", b"lr: 0.5")
    assert edited != shipped
    (folder / runs.CONFIG_FILE).write_bytes(edited)  # changed by hand in the copy
    assert runs.materialise_pretrained("cpu_selfsup", into=tmp_path) == folder
    assert (folder / runs.CONFIG_FILE).read_bytes() == shipped


def test_a_run_config_that_builds_something_else_than_a_network_is_refused_before_it_runs(tmp_path):
    victim = tmp_path / "written_by_the_config.txt"
    run = tmp_path / "run"
    run.mkdir()
    (run / runs.CONFIG_FILE).write_text(
        f"model:\n  _target_: pathlib.Path.write_text\n  self: {victim}\n  data: gotcha\n"
        "loss:\n  _target_: posenet_lab.losses.SupervisedLoss\n")
    with pytest.raises(runs.RunError, match=r"config.yaml: model._target_='pathlib.Path.write_text' is not one of "
                                            r"this project's posenet_lab.models.\* classes"):
        runs.load_network(run)
    assert not victim.exists()
    (run / runs.CONFIG_FILE).write_text("model:\n  _target_: posenet_lab.models.PoseNet\n"
                                        "loss:\n  _target_: os.system\n  command: 'touch x'\n")
    with pytest.raises(runs.RunError, match=r"loss._target_='os.system'"):
        runs.run_config(run)


def test_a_module_of_ones_own_is_trusted_when_named(tmp_path, monkeypatch):
    run = tmp_path / "run"
    run.mkdir()
    (run / runs.CONFIG_FILE).write_text("model:\n  _target_: posenet_lab.models.PoseNet\n"
                                        "loss:\n  _target_: mylab.losses.EndpointL1\n")
    with pytest.raises(runs.RunError, match="POSENET_TRUSTED_TARGETS"):
        runs.run_config(run)
    monkeypatch.setenv(runs.TRUSTED_TARGETS_ENV, "mylab.losses.")
    assert runs.run_config(run).loss._target_ == "mylab.losses.EndpointL1"
