"""What a run or a benchmark ran on: the CPU's model and vector instructions, the GPUs, torch, and native bf16.

Figures from these machines compare only within one kind of machine, and one config resolves differently on
different kinds (``${bf16_where_native:...}`` is bf16 on an AVX512-BF16 CPU and float32 on an AVX2 one). So every
training run adds this to ``RUN_DIR/machine.json`` next to its config, and the benchmarks print
:func:`machine_line` first: a note about a run can then say what it ran on from the run itself.
"""

from __future__ import annotations

import json
import os
import platform
from datetime import datetime, timezone
from pathlib import Path

import torch

from posenet_lab.precision import cpu_has_bf16

MACHINE_FILE = "machine.json"


def cpu_model(cpuinfo: str | Path = "/proc/cpuinfo") -> str:
    """The CPU's model name (Linux's ``/proc/cpuinfo``), else what :mod:`platform` knows."""
    try:
        for line in Path(cpuinfo).read_text(errors="replace").splitlines():
            key, _, value = line.partition(":")
            if key.strip() == "model name" and value.strip():
                return value.strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown"


def usable_cores() -> int:
    """The cores this process may run on (its affinity, as a container or ``taskset`` sets it)."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def describe_machine() -> dict:
    """The machine as a dict of plain values (JSON)."""
    gpus = [torch.cuda.get_device_name(i) for i in range(torch.cuda.device_count())] if torch.cuda.is_available() \
        else []
    return {"cpu": cpu_model(), "cpu_capability": torch.backends.cpu.get_cpu_capability(),
            "cpu_bf16_native": cpu_has_bf16(), "cores": usable_cores(), "torch_threads": torch.get_num_threads(),
            "gpus": gpus, "torch": torch.__version__, "python": platform.python_version(),
            "platform": platform.platform()}


def machine_line(machine: dict | None = None) -> str:
    """One line for a log or a benchmark's header, e.g. ``AMD EPYC (AVX2, bf16 emulated), 2 cores, no GPU, torch
    2.13.0+cpu``."""
    m = describe_machine() if machine is None else machine
    bf16 = "bf16 native" if m["cpu_bf16_native"] else "bf16 emulated"
    gpus = ", ".join(m["gpus"]) if m["gpus"] else "no GPU"
    return f"{m['cpu']} ({m['cpu_capability']}, {bf16}), {m['cores']} cores, {gpus}, torch {m['torch']}"


def write_machine(run_dir: str | Path, machine: dict | None = None) -> Path:
    """Add this start's :func:`describe_machine` (with the time, UTC) to ``RUN_DIR/machine.json``, a list: a run
    resumed from its checkpoint on another machine keeps the first machine's entry. A file that is not such a list
    is kept as ``machine.json.unreadable`` rather than overwritten."""
    path = Path(run_dir) / MACHINE_FILE
    path.parent.mkdir(parents=True, exist_ok=True)
    starts: list = []
    if path.exists():
        try:
            starts = json.loads(path.read_text())
        except (OSError, ValueError):
            starts = None
        if not isinstance(starts, list):
            path.replace(path.with_name(MACHINE_FILE + ".unreadable"))
            starts = []
    entry = {"started_utc": datetime.now(timezone.utc).isoformat(timespec="seconds")}
    entry.update(describe_machine() if machine is None else machine)
    path.write_text(json.dumps(starts + [entry], indent=2) + "\n")
    return path
