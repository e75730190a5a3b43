"""Logger factories that need a decision at run time."""

from __future__ import annotations

import logging
import os
from pathlib import Path

log = logging.getLogger(__name__)


def wandb_configured() -> bool:
    """An API key in the environment or a ``wandb login`` entry in ``~/.netrc``."""
    if os.environ.get("WANDB_API_KEY"):
        return True
    netrc = Path.home() / ".netrc"
    return netrc.exists() and "api.wandb.ai" in netrc.read_text(errors="ignore")


def wandb_logger(save_dir: str, project: str, name: str | None = None, group: str | None = None,
                 tags: list | None = None, offline: bool | None = None, **kwargs):
    """A Lightning ``WandbLogger``, offline when no API key is configured (``offline: null``)."""
    from lightning.pytorch.loggers import WandbLogger

    if offline is None:
        offline = not wandb_configured()
    if offline:
        os.environ.setdefault("WANDB_MODE", "offline")
        log.info("W&B runs offline (no API key configured); upload later with: wandb sync %s/wandb/offline-run-*",
                 save_dir)
    Path(save_dir).mkdir(parents=True, exist_ok=True)
    return WandbLogger(save_dir=save_dir, project=project, name=name, group=group, tags=list(tags or []),
                       offline=offline, **kwargs)
