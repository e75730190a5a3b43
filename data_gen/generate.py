"""Generate a data set: ``python -m data_gen.generate data_gen=paper split=train num_pairs=N seed=S workers=K
out=DIR`` (``textures=folder textures.root=PATH`` for real images).

A killed run, started again with the same command, resumes and finishes with every sample exactly once
(``kill_after_chunks=K`` kills a run on purpose after K chunks, to test that).
"""

from __future__ import annotations

import logging

import hydra
from omegaconf import DictConfig, OmegaConf

from posenet_lab.cli import reports_errors

from .pipeline import IN_PROCESS_BELOW_PAIRS, generate, open_output, worker_count

log = logging.getLogger(__name__)


@hydra.main(version_base="1.3", config_path="../conf", config_name="generate")
@reports_errors
def main(cfg: DictConfig) -> None:
    log.debug(OmegaConf.to_yaml(cfg))
    generate(cfg)


__all__ = ["IN_PROCESS_BELOW_PAIRS", "generate", "main", "open_output", "worker_count"]

if __name__ == "__main__":
    main()
