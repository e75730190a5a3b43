"""Export a trained run: ``python -m posenet_lab.export run=RUN_DIR [ckpt=best|last|calibrated|PATH] [out=DIR]``.

The network is rebuilt from the run's own ``config.yaml`` (never from the current defaults) and loaded
from its checkpoint with ``weights_only=True``; the files go to ``RUN_DIR/export`` unless ``out`` says otherwise.
``pack=NAME`` instead ships the checkpoint's weights with the package as ``run=pretrained/NAME``
(:func:`posenet_lab.runs.pack_pretrained`; ``out`` is then the folder of shipped networks).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from posenet_lab.cli import parse_options
from posenet_lab.runs import RunError, export_network, load_network, pack_pretrained, resolve_run


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    options, _ = parse_options(argv, "python -m posenet_lab.export run=RUN_DIR [ckpt=best|last|calibrated|PATH] "
                               "[out=DIR] [pack=NAME]", allowed={"run", "ckpt", "out", "pack"}, required={"run"})
    try:
        run_dir = resolve_run(options["run"])
        if "pack" in options:
            out = pack_pretrained(run_dir, options.get("ckpt", "best"), options["pack"],
                                  Path(options["out"]) if "out" in options else None)
            print(f"PACKED {out} (write its README.md: how it was trained, what it scores)")
            return 0
        net, checkpoint = load_network(run_dir, options.get("ckpt", "best"))
        io = export_network(net, Path(options.get("out", run_dir / "export")), checkpoint)
    except RunError as error:
        raise SystemExit(f"error: {error}") from None
    print(json.dumps({"checkpoint": str(checkpoint), "out": str(options.get("out", run_dir / "export")),
                      "max_abs_difference_to_eager": io["max_abs_difference_to_eager"]}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
