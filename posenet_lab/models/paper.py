"""The paper's published figures for its networks, to compare the built modules against (never to build them).

``params`` is "Num. Params" at the table's precision, ``receptive_fields`` the "RF" / "Receptive Field" column as
``[rf, scale]`` per block, ``convs`` the convolution layers per block ("Num. Conv." / "Num. Layers").
Table IV reuses the blocks of Table I rows 2 and 3 and lists no parameter counts.
"""

from __future__ import annotations

PAPER_ROWS: dict[str, dict] = {
    "table1_row1": {"params": "1.583M", "receptive_fields": [[263, 1]], "convs": [8]},
    "table1_row2": {"params": "1.441M", "receptive_fields": [[759, 1]], "convs": [18]},
    "table1_row3": {"params": "1.477M", "receptive_fields": [[975, 1]], "convs": [21]},
    "table1_row4": {"params": "1.385M", "receptive_fields": [[647, 1]] * 2, "convs": [9] * 2},
    "table1_row5": {"params": "1.367M", "receptive_fields": [[71, 1]] * 3, "convs": [5] * 3},
    "table1_row6": {"params": "1.252M", "receptive_fields": [[135, 1]] * 3, "convs": [5] * 3},
    "table1_row7": {"params": "1.421M", "receptive_fields": [[55, 1]] * 4, "convs": [3] * 4},
    "table1_row8": {"params": "1.276M", "receptive_fields": [[105, 1]] * 4, "convs": [3] * 4},
    "table2_row1": {"params": "1.388M", "receptive_fields": [[23, 4], [39, 2], [71, 1]], "convs": [3, 4, 5]},
    "table2_row2": {"params": "1.272M", "receptive_fields": [[39, 4], [71, 2], [135, 1]], "convs": [3, 4, 5]},
    "table2_row3": {"params": "1.316M", "receptive_fields": [[39, 4], [71, 2], [119, 1]], "convs": [4, 4, 4]},
    "table2_row4": {
        "params": "1.386M", "receptive_fields": [[15, 8], [23, 4], [39, 2], [55, 1]], "convs": [2, 2, 3, 3],
    },
    "table2_row5": {"params": "1.455M", "receptive_fields": [[71, 1]] * 3, "convs": [2, 3, 4]},
    "table2_row6": {"params": "1.340M", "receptive_fields": [[135, 1]] * 3, "convs": [2, 3, 4]},
    "table4_row1": {"params": None, "receptive_fields": [[759, 1]], "convs": [18]},
    "table4_row2": {"params": None, "receptive_fields": [[975, 1]], "convs": [21]},
    # Appendix, "Networks with Shared Parameters" (Table I row 6 and its variants).
    "icstn3_share_all": {"params": "0.417M", "receptive_fields": [[135, 1]] * 3, "convs": [5] * 3},
    "icstn3_share_fc": {"params": "1.221M", "receptive_fields": [[135, 1]] * 3, "convs": [5] * 3},
    "icstn3_share_all_wide": {"params": "1.259M", "receptive_fields": [[135, 1]] * 3, "convs": [5] * 3},
}

ALIASES = {"icstn3": "table1_row6", "pyramid4": "table2_row4", "fpe3": "table2_row6", "densenet1": "table1_row2"}


def paper_row(config_name: str) -> dict | None:
    """The paper's figures for a model config (aliases resolved), or ``None`` for configs not in the paper."""
    return PAPER_ROWS.get(ALIASES.get(config_name, config_name))


def format_millions(params: int) -> str:
    """A parameter count at the tables' precision: ``1251897 -> '1.252M'``."""
    return f"{params / 1e6:.3f}M"


def format_receptive_fields(fields: list[list[int]]) -> str:
    """``[[15, 8], [23, 4], [55, 1]] -> '15×8; 23×4; 55'`` (the tables' notation)."""
    return "; ".join(f"{rf}×{scale}" if scale != 1 else f"{rf}" for rf, scale in fields)
