"""``python -m data_gen.inspect root=DIR [format=posenet_planar]``: writes ``DIR/stats.json`` and
``DIR/preview.png`` (pairs, derotated differences, differences after the ground-truth warp); ``out=DIR2``
writes them elsewhere (for a read-only data set)."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import hydra
from omegaconf import DictConfig

from posenet_lab.cli import reports_errors
from posenet_lab.data.formats import open_pairs
from posenet_lab.geometry import Intrinsics

from .statistics import dataset_statistics, preview


def inspect(cfg: DictConfig) -> dict:
    pairs = open_pairs(cfg.root, cfg.format, where="format", skip_incomplete=bool(cfg.skip_incomplete))
    stored = getattr(pairs, "intrinsics", None)  # readers of formats that record their camera
    intrinsics = stored() if stored is not None else Intrinsics(**cfg.intrinsics)
    stats = dataset_statistics(pairs, intrinsics, cfg.max_pairs, int(cfg.batch_size))
    root = Path(cfg.out or cfg.root)
    root.mkdir(parents=True, exist_ok=True)
    (root / "stats.json").write_text(json.dumps(stats, indent=2) + "\n")
    cv2.imwrite(str(root / "preview.png"), preview(pairs, intrinsics, int(cfg.preview_pairs)))
    print(f"data_gen.inspect: {root / 'stats.json'}: " + ", ".join(f"{k}={v}" for k, v in stats.items()))
    return stats


@hydra.main(version_base="1.3", config_path="../conf", config_name="data_inspect")
@reports_errors
def main(cfg: DictConfig) -> None:
    inspect(cfg)


if __name__ == "__main__":
    main()
