"""Describe model configs: ``python -m posenet_lab.summary model=<name> [out=FILE.json] [model.<key>=...]``.

``model=all`` prints a Markdown table of every config in ``conf/model/`` beside the paper's figures (and writes
all descriptions to ``out`` when given). Values are computed from the built modules, never copied.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from hydra.errors import HydraException
from hydra.utils import instantiate

from posenet_lab.cli import parse_options
from posenet_lab.configs import CONF_DIR, compose
from posenet_lab.models.describe import describe
from posenet_lab.models.paper import format_receptive_fields


def model_names() -> list[str]:
    """Every config of the ``model`` group."""
    return sorted(path.stem for path in (CONF_DIR / "model").glob("*.yaml"))


def build(name: str, overrides: list[str] | None = None):
    """Compose the training config with ``model=<name>`` and instantiate the model."""
    if name not in model_names():
        raise SystemExit(f"error: unknown model config {name!r}; available: {', '.join(model_names())}")
    cfg = compose("train", [f"model={name}", *(overrides or [])])
    return instantiate(cfg.model)


def markdown_table(rows: list[dict]) -> str:
    lines = [
        "| config | params | paper | RF | paper | conv layers | paper | MMACs | matches |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        paper = row["paper"] or {}
        match = row.get("matches_paper")
        lines.append(
            ("| {model} | {params} | {paper_params} | {rf} | {paper_rf} | {convs} | {paper_convs} | "
             "{macs:.0f} | {ok} |").format(
                model=row["model"],
                params=row["params_millions"],
                paper_params=paper.get("params") or "–",
                rf=row["receptive_fields_text"],
                paper_rf=format_receptive_fields(paper["receptive_fields"]) if paper else "–",
                convs="; ".join(map(str, row["block_convs"])),
                paper_convs="; ".join(map(str, paper["convs"])) if paper else "–",
                macs=row["macs"] / 1e6,
                ok="–" if match is None else ("yes" if all(match.values()) else "NO"),
            )
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    options, overrides = parse_options(argv, "python -m posenet_lab.summary model=<name|all> [out=FILE.json]",
                                       allowed={"model", "out"}, passthrough="model.")
    name = options.get("model", "icstn3")
    out = Path(options["out"]) if options.get("out") else None
    try:
        if name == "all":
            rows = [describe(build(n, overrides), n) for n in model_names()]
            print(markdown_table(rows))
            result: object = rows
        else:
            result = describe(build(name, overrides), name)
            print(json.dumps(result, indent=2))
    except HydraException as error:
        raise SystemExit(f"error: {error}") from None
    if out is not None:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps(result, indent=2) + "\n")
        print(f"wrote {out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
