"""``python -m data_gen.import_planar root=DIR2 out=DIR3``: PoseNet_Planar folders (including the paper's
published ones) into the native format. Quantities the folders do not record (velocity, body rates, exposure,
seeds) are stored as NaN / -1."""

from __future__ import annotations

from pathlib import Path

import hydra
import numpy as np
from omegaconf import DictConfig
from tqdm import tqdm

from posenet_lab.cli import reports_errors
from posenet_lab.data import store
from posenet_lab.data.formats import PlanarPairs
from posenet_lab.geometry import Intrinsics

from .pairs import PairRecord, mean_gradient


def import_planar(cfg: DictConfig) -> Path:
    pairs = PlanarPairs(cfg.root, skip_incomplete=bool(cfg.skip_incomplete))
    intrinsics = Intrinsics(**cfg.intrinsics)
    first = pairs.pair(0)[0]
    if first.shape != (intrinsics.height, intrinsics.width):
        raise ValueError(
            f"{pairs.bases[0]}-img_1.png is {first.shape[1]}x{first.shape[0]} but intrinsics are for "
            f"{intrinsics.width}x{intrinsics.height}; set intrinsics.width/height (and fx, fy, cx, cy)"
        )
    names = [str(b.relative_to(pairs.root)) for b in pairs.bases]
    config = {"imported_from": str(Path(cfg.root).resolve()), "num_pairs": len(names),
              "names_digest": store.config_digest({"names": names})}
    digest = store.config_digest(config)
    chunk = int(cfg.chunk_size)
    group = store.create_or_resume(
        cfg.out, config, digest, len(pairs), chunk, first.shape,
        {k: getattr(intrinsics, k) for k in ("fx", "fy", "cx", "cy")}, bool(cfg.overwrite),
    )
    nan3 = np.full(3, np.nan)
    for c in tqdm(store.pending_chunks(group), unit="chunk", disable=not cfg.progress,
                  desc=f"importing into {cfg.out}"):
        records = []
        for index in range(c * chunk, min((c + 1) * chunk, len(pairs))):
            img1, img2, poses = pairs.pair(index)
            if img1.shape != first.shape:
                raise ValueError(f"{pairs.bases[index]}: images are {img1.shape}, expected {first.shape}")
            records.append(
                PairRecord(
                    index=index, img1=img1, img2=img2, poses=poses, velocity_heading=nan3, body_rates=nan3,
                    exposure_s=np.nan, renders=np.array([-1, -1]),
                    mean_gradient=np.array([mean_gradient(img1), mean_gradient(img2)]),
                    texture=str(pairs.bases[index].relative_to(pairs.root)), seed_key=np.full(4, -1),
                )
            )
        store.write_chunk(group, c * chunk, records, {"imported": len(records)})
    print(f"data_gen.import_planar: {len(pairs)} pairs from {cfg.root} written to {cfg.out}")
    return Path(cfg.out)


@hydra.main(version_base="1.3", config_path="../conf", config_name="data_import")
@reports_errors
def main(cfg: DictConfig) -> None:
    import_planar(cfg)


if __name__ == "__main__":
    main()
