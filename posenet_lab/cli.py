"""``key=value`` arguments of the small command-line tools (summary, export, report)."""

from __future__ import annotations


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
