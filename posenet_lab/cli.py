"""What the command-line apps share.

* :func:`reports_errors`: a foreseen error is one line naming the setting or file, not a traceback. Every app's
  errors for bad settings and inputs are ``ValueError`` subclasses (``ConfigError``, ``DatasetError``,
  ``SequenceError``, ...), ``RunError``, or a missing / existing file; such an error prints ``error: <message>``
  on stderr and exits with status 1. So does an error of the file system that is no bug (no permission, a read-only
  or full disk: :func:`file_system_error`), naming the path and its folder. ``HYDRA_FULL_ERROR=1`` shows the
  whole traceback instead, as Hydra does. Anything else (a bug) keeps its traceback.
* :func:`parse_options`: ``key=value`` arguments of the small command-line tools (summary, export, report).
"""

from __future__ import annotations

import errno
import functools
import os
import sys
from collections.abc import Callable
from pathlib import Path

from hydra.experimental.callback import Callback

from posenet_lab.errors import CheckpointNotWritten, RunError

# FloatingPointError: training's NonFiniteLossError (a loss that became NaN or inf, with the step and a remedy).
FORESEEN = (ValueError, RunError, FileNotFoundError, FileExistsError, NotADirectoryError, FloatingPointError,
            CheckpointNotWritten)


# Errors of the file system that say nothing of the program: the folder's permissions, a read-only or full disk.
FILE_SYSTEM_ERRNOS = {errno.EACCES: "permission denied", errno.EPERM: "operation not permitted",
                      errno.EROFS: "read-only file system", errno.ENOSPC: "no space left on the device",
                      errno.EDQUOT: "disk quota exceeded"}


def file_system_error(error: OSError) -> str | None:
    """The one line for an ``OSError`` of :data:`FILE_SYSTEM_ERRNOS`, naming the path and, where the path does not
    exist yet (a file or folder being made), the folder it was to be made in; ``None`` for any other error.

    Example:
        >>> file_system_error(PermissionError(13, "Permission denied", "/proc/made/here"))
        "cannot write '/proc/made/here' into the folder '/proc' (permission denied): make it writable, or choose \
another output folder"
        >>> file_system_error(ConnectionResetError(104, "Connection reset by peer")) is None
        True
    """
    if isinstance(error, PermissionError) and error.errno is None:
        return str(error)  # raised with a message of its own (check_writable)
    reason = FILE_SYSTEM_ERRNOS.get(error.errno)
    if reason is None:
        return None
    if error.filename is None:
        return f"{error.strerror or error} ({reason})"
    path = Path(os.fsdecode(error.filename))
    if path.exists():
        return f"{str(path)!r}: {reason}"
    folder = next((p for p in path.parents if p.exists()), path.parent)
    return (f"cannot write {str(path)!r} into the folder {str(folder)!r} ({reason}): make it writable, or choose "
            "another output folder")


def check_writable(folder: Path, setting: str) -> None:
    """Refuse, before any work, an output ``folder`` that cannot be made or written (a read-only folder above it, a
    file in its place), naming the setting and the folder that refuses."""
    folder = Path(folder)
    existing = next(p for p in (folder, *folder.parents) if p.exists())
    if not existing.is_dir():
        where = "is" if existing == folder else f"lies under {str(existing)!r}, which is"
        raise NotADirectoryError(f"{setting}={str(folder)!r} {where} a file, not a folder: choose another {setting}=")
    if not os.access(existing, os.W_OK | os.X_OK):
        what = "is" if existing == folder else f"would be made in {str(existing)!r}, which is"
        raise PermissionError(f"{setting}={str(folder)!r} {what} not writable (read-only, or another user's): "
                              f"choose another {setting}= or make it writable")


class JobFailed(RuntimeError):
    """A foreseen error in one job of a ``-m`` sweep: the job fails alone (Hydra records it and runs the others),
    and :class:`FailedJobs` names it when the sweep ends."""


def _in_a_sweep() -> bool:
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    return HydraConfig.initialized() and HydraConfig.get().mode == RunMode.MULTIRUN


def reports_errors(app: Callable) -> Callable:
    """Decorate a Hydra task function (below ``@hydra.main``) so that foreseen errors print one line; in a ``-m``
    sweep the job fails alone (:class:`JobFailed`) and the sweep goes on with the other jobs."""

    @functools.wraps(app)
    def task(*args, **kwargs):
        try:
            return app(*args, **kwargs)
        except FORESEEN as error:
            failure, message = error, str(error)
        except OSError as error:
            failure, message = error, file_system_error(error)
            if message is None:
                raise
        if os.environ.get("HYDRA_FULL_ERROR") == "1":
            raise failure
        if _in_a_sweep():
            raise JobFailed(f"error: {message}") from None
        raise SystemExit(f"error: {message}") from None

    return task


FAILED_FILE = "FAILED"  # written into a failed sweep job's folder: the job's overrides and its error


class FailedJobs(Callback):
    """Hydra callback (``hydra.callbacks``, ``conf/hydra/default.yaml``): a failed job of a sweep writes ``FAILED``
    into its folder and prints one line naming its number, overrides and error, as it fails (with any launcher,
    in the job's own process); the other jobs run on, and the sweep exits with Hydra's error for the first one."""

    def on_job_end(self, config, job_return, **kwargs) -> None:
        from hydra.core.utils import JobStatus

        if job_return.status != JobStatus.FAILED:
            return
        line = f"job {config.hydra.job.num} ({' '.join(job_return.overrides or [])}) failed: {job_return._return_value}"
        # the exception itself is _return_value: reading return_value would raise it
        (Path(config.hydra.runtime.output_dir) / FAILED_FILE).write_text(line + "\n")
        print(f"sweep {config.hydra.sweep.dir}: {line}", file=sys.stderr, flush=True)


SWEPT_KEYS_ENV = "POSENET_SWEPT_KEYS"


class SweptKeys(Callback):
    """Hydra callback (``conf/hydra/default.yaml``): at the start of a ``-m`` sweep, the keys it varies (the
    overrides with a sweep value: ``a,b``, ``range(...)``, ``choice(...)``) go into ``$POSENET_SWEPT_KEYS``, which
    every job reads (launchers start their workers after this), so that a job's W&B run is named by what sets it
    apart (:func:`posenet_lab.training.loggers.run_name`)."""

    def on_multirun_start(self, config, **kwargs) -> None:
        from hydra.core.override_parser.overrides_parser import OverridesParser

        parsed = OverridesParser.create().parse_overrides(list(config.hydra.overrides.task))
        os.environ[SWEPT_KEYS_ENV] = ",".join(o.get_key_element().lstrip("+~") for o in parsed
                                              if o.is_sweep_override())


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
