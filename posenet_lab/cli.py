"""What the command-line apps share: a foreseen error is one line naming the setting or file, not a traceback.

Every app's errors for bad settings and inputs are ``ValueError`` subclasses (``ConfigError``, ``DatasetError``,
``SequenceError``, ...), ``RunError``, or a missing / existing file; such an error prints ``error: <message>``
on stderr and exits with status 1. ``HYDRA_FULL_ERROR=1`` shows the whole traceback instead, as Hydra does.
Anything else (a bug) keeps its traceback.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Callable

from posenet_lab.runs import RunError

# FloatingPointError: training's NonFiniteLossError (a loss that became NaN or inf, with the step and a remedy).
FORESEEN = (ValueError, RunError, FileNotFoundError, FileExistsError, NotADirectoryError, FloatingPointError)


def reports_errors(app: Callable) -> Callable:
    """Decorate a Hydra task function (below ``@hydra.main``) so that foreseen errors print one line."""

    @functools.wraps(app)
    def task(*args, **kwargs):
        try:
            return app(*args, **kwargs)
        except FORESEEN as error:
            if os.environ.get("HYDRA_FULL_ERROR") == "1":
                raise
            raise SystemExit(f"error: {error}") from None

    return task
