"""What the command-line apps share.

* :func:`reports_errors`: a foreseen error is one line naming the setting or file, not a traceback. Every app's
  errors for bad settings and inputs are ``ValueError`` subclasses (``ConfigError``, ``DatasetError``,
  ``SequenceError``, ...), ``RunError``, or a missing / existing file; such an error prints ``error: <message>``
  on stderr and exits with status 1. ``HYDRA_FULL_ERROR=1`` shows the whole traceback instead, as Hydra does.
  Anything else (a bug) keeps its traceback.
* :func:`parse_options`: ``key=value`` arguments of the small command-line tools (summary, export, report).
"""

from __future__ import annotations

import functools
import os
from collections.abc import Callable

from posenet_lab.errors import RunError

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


def parse_options(argv: list[str], usage: str, allowed: set[str], required: set[str] = frozenset(),
                  passthrough: str | None = None) -> tuple[dict[str, str], list[str]]:
    """``argv`` -> ``(options, passed)``: ``key=value`` pairs and, when ``passthrough`` is a prefix such as
    ``model.``, the arguments that start with it (kept verbatim, e.g. for Hydra overrides). Unknown keys, bare
    words and missing required keys exit with ``usage``."""
    options, passed, bad = {}, [], []
    for arg in argv:
        if passthrough and arg.startswith(passthrough):
            passed.append(arg)
        elif "=" in arg and arg.split("=", 1)[0] in allowed:
            key, value = arg.split("=", 1)
            options[key] = value
        else:
            bad.append(arg)
    missing = sorted(required - set(options))
    if bad or missing:
        problems = ([f"unknown arguments {bad}"] if bad else []) + ([f"missing {missing}"] if missing else [])
        raise SystemExit(f"error: {'; '.join(problems)}; usage: {usage}")
    return options, passed
