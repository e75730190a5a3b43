"""``${bf16_where_native:<accelerator>}``: bf16 autocast only on devices with bf16 arithmetic."""

import pytest
import torch

from posenet_lab.configs import compose
from posenet_lab import precision


@pytest.mark.parametrize("amx, avx512_bf16, expected", [(True, False, "bf16-mixed"), (False, True, "bf16-mixed"),
                                                         (False, False, "32-true")])
def test_cpu_runs_bf16_only_with_amx_or_avx512_bf16(monkeypatch, amx, avx512_bf16, expected):
    monkeypatch.setattr(torch.cpu, "_is_amx_tile_supported", lambda: amx, raising=False)
    monkeypatch.setattr(torch.cpu, "_is_avx512_bf16_supported", lambda: avx512_bf16, raising=False)
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    assert precision.precision_where_native("cpu") == expected
    assert precision.precision_where_native("auto") == expected


def test_cpu_without_the_probes_falls_back_to_float32(monkeypatch):
    for probe in ("_is_amx_tile_supported", "_is_avx512_bf16_supported"):
        monkeypatch.delattr(torch.cpu, probe, raising=False)
    assert precision.precision_where_native("cpu") == "32-true"


@pytest.mark.parametrize("capability, expected", [((9, 0), "bf16-mixed"), ((8, 0), "bf16-mixed"),
                                                  ((7, 0), "32-true")])
def test_cuda_runs_bf16_from_compute_capability_8(monkeypatch, capability, expected):
    monkeypatch.setattr(torch.cuda, "is_available", lambda: True)
    monkeypatch.setattr(torch.cuda, "get_device_capability", lambda *a: capability)
    monkeypatch.setattr(torch.cpu, "_is_amx_tile_supported", lambda: True, raising=False)  # the GPU decides
    assert precision.precision_where_native("gpu") == expected
    assert precision.precision_where_native("auto") == expected


def test_the_recipes_resolve_to_what_the_device_runs(monkeypatch):
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    for probe, value in (("_is_amx_tile_supported", False), ("_is_avx512_bf16_supported", False)):
        monkeypatch.setattr(torch.cpu, probe, lambda value=value: value, raising=False)
    native = ["experiment=cpu_fast", "trainer.precision=${bf16_where_native:cpu}"]
    assert compose("train", native).trainer.precision == "32-true"
    monkeypatch.setattr(torch.cpu, "_is_amx_tile_supported", lambda: True, raising=False)
    assert compose("train", native).trainer.precision == "bf16-mixed"
    # cpu_fast itself runs float32 on every CPU (the bf16 runs of 2026-12-22 missed its target; its config says why)
    assert compose("train", ["experiment=cpu_fast"]).trainer.precision == "32-true"
    assert compose("train", ["experiment=gpu_paper/table2_row6"]).trainer.precision == "32-true"  # no GPU here
    assert compose("train", ["experiment=cpu_fast", "trainer.precision=bf16-mixed"]).trainer.precision == "bf16-mixed"


def test_the_command_line_form_of_the_readme_resolves(monkeypatch):
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    monkeypatch.setattr(torch.cpu, "_is_amx_tile_supported", lambda: False, raising=False)
    monkeypatch.setattr(torch.cpu, "_is_avx512_bf16_supported", lambda: False, raising=False)
    assert compose("train", ["trainer.precision=${bf16_where_native:auto}"]).trainer.precision == "32-true"
