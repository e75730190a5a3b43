"""``python -m data_gen.export_planar root=DIR out=DIR2 format=posenet_planar``: a native data set as PoseNet_Planar
folders ``DIR2/<split>/<preset>/<index>_<texture>-img_1.png`` ... (the published layout)."""

from __future__ import annotations

import shutil
from pathlib import Path

import hydra
from omegaconf import DictConfig
from tqdm import tqdm

from posenet_lab.cli import reports_errors
from posenet_lab.data import planar
from posenet_lab.data.formats import NativePairs


def export(cfg: DictConfig) -> Path:
    if cfg.format != "posenet_planar":
        raise ValueError(f"format={cfg.format!r} is not an export format; use 'posenet_planar'")
    pairs = NativePairs(cfg.root)
    config = pairs.group.attrs.get("config", {})
    folder = Path(cfg.out) / str(config.get("split", "train")) / str(config.get("data_gen", {}).get("name", "pairs"))
    if folder.exists() and any(folder.iterdir()) and not cfg.overwrite:
        raise FileExistsError(f"out={cfg.out!r}: {folder} is not empty; pass overwrite=true or choose another out=")
    # Written beside the folder first: a failed export leaves an earlier one as it was, and overwrite=true
    # replaces the earlier export's pairs only once the new one is complete (other files stay).
    staging = folder.parent / f".{folder.name}.partial"
    if staging.exists():
        shutil.rmtree(staging)
    for index in tqdm(range(len(pairs)), unit="pair", disable=not cfg.progress, desc=f"exporting to {cfg.out}"):
        img1, img2, poses = pairs.pair(index)
        planar.write_pair(staging, pairs.name(index), img1, img2, poses)
    staging.mkdir(parents=True, exist_ok=True)  # an empty data set exports an empty folder
    folder.mkdir(parents=True, exist_ok=True)
    for old in planar.pair_files(folder):
        old.unlink()
    for new in staging.iterdir():
        new.replace(folder / new.name)
    staging.rmdir()
    print(f"data_gen.export_planar: {len(pairs)} pairs written to {folder}")
    return folder


@hydra.main(version_base="1.3", config_path="../conf", config_name="data_export")
@reports_errors
def main(cfg: DictConfig) -> None:
    export(cfg)


if __name__ == "__main__":
    main()
