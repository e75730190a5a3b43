"""What a built network is: parameters, receptive fields, convolutions, MACs and block output shapes.

Everything is computed from the module itself (counted parameters, receptive fields derived from the layers,
MACs counted by ``torch.utils.flop_counter``); the paper's figures are only put beside them.
"""

from __future__ import annotations

import torch
from torch import nn
from torch.utils.flop_counter import FlopCounterMode

from .paper import format_millions, format_receptive_fields, paper_row


def count_parameters(model: nn.Module) -> int:
    """Trainable parameters, each shared tensor counted once."""
    return sum(p.numel() for p in model.parameters() if p.requires_grad)


def count_macs(model: nn.Module, batch: int = 1) -> int:
    """Multiply-accumulates of one forward pass at the model's image size (convolutions, matrix products)."""
    from .deploy import example_inputs

    inputs = example_inputs(model, batch=batch)
    counter = FlopCounterMode(display=False)
    with torch.no_grad(), counter:
        model.eval()(*inputs)
    return int(counter.get_total_flops() // 2)


def describe(model: nn.Module, config_name: str) -> dict:
    """A JSON-ready description of ``model`` (built from ``conf/model/<config_name>.yaml``)."""
    params = count_parameters(model)
    fields = model.receptive_fields()
    convs = model.block_convs()
    paper = paper_row(config_name)
    description = {
        "model": config_name,
        "class": type(model).__name__,
        "image_size": list(model.image_hw),
        "params": params,
        "params_millions": format_millions(params),
        "receptive_fields": fields,
        "receptive_fields_text": format_receptive_fields(fields),
        "block_convs": convs,
        "block_output_shapes": [list(shape) for shape in model.block_output_shapes()],
        "macs": count_macs(model),
        "paper": paper,
    }
    if paper is not None:
        description["matches_paper"] = {
            "params": paper["params"] is None or paper["params"] == format_millions(params),
            "receptive_fields": paper["receptive_fields"] == fields,
            "convs": paper["convs"] == convs,
        }
    return description
