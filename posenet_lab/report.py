"""Review runs: ``python -m posenet_lab.report runs=DIR1,DIR2 out=DIR``.

Collects every run's config, ``metrics.json``, evaluations (``RUN_DIR/eval/*/metrics.json``), parameter count and
receptive fields into ``report.md`` and a self-contained ``report.html`` (tables in the shape of the paper's Tables
I-III, one row per run, and the evaluation plots embedded). A sweep folder stands for all its jobs; each run's
status says whether it finished (its final ``metrics.json``), failed (the error its sweep recorded in ``FAILED``)
or is incomplete (killed, or still running), and the jobs of a sweep that never started are listed too. A result
file that is not valid JSON (cut short) is skipped, with a note naming it.
"""

from __future__ import annotations

import base64
import html
import json
import sys
from pathlib import Path

import yaml
from hydra.errors import HydraException
from hydra.utils import instantiate
from omegaconf import OmegaConf
from omegaconf.errors import OmegaConfBaseException

from posenet_lab.cli import FAILED_FILE, check_writable, parse_options, reports_errors
from posenet_lab.models.describe import count_parameters
from posenet_lab.models.paper import format_millions, format_receptive_fields
from posenet_lab.runs import Run, find_runs, is_run, loss_name


def layers_text(model_cfg) -> str:
    """The tables' "Num. Conv. / Kernel / Stride" for each block, e.g. ``5/ 7,5/ 4,2`` (``; `` between blocks)."""
    blocks = model_cfg.get("blocks") or [model_cfg.get("block")]
    parts = []
    for block in blocks:
        if block.get("kind", "conv") == "conv":
            k, s = block["kernels"], block["strides"]
            text = f"{len(k) + (1 if block.get('head') == 'mean' else 0)}/ {k[0]},{k[1] if len(k) > 1 else '-'}/ " \
                   f"{s[0]},{s[1] if len(s) > 1 else '-'}"
        else:
            text = block["kind"]
        parts += [text] * int(block.get("repeat", 1))
    prefix = ""
    if model_cfg.get("extractor"):
        e = model_cfg["extractor"]
        prefix = (f"[FPE: {len(e['kernels'])}/ {e['kernels'][0]},{e['kernels'][1]}/ "
                  f"{e['strides'][0]},{e['strides'][1]}] + ")
    return prefix + "; ".join(parts)


def run_status(path: Path, summary: dict) -> str:
    """``finished`` (the final ``metrics.json``), ``failed: <the error's first line>`` (the ``FAILED`` file a failed
    sweep job leaves) or ``incomplete (...)`` (killed, or still running: no final metrics)."""
    failed = path / FAILED_FILE
    if failed.is_file():
        lines = failed.read_text(errors="replace").strip().splitlines()
        # "job N (overrides) failed: error: <message>"
        reason = lines[0].split(" failed: ", 1)[-1].removeprefix("error: ") if lines else ""
        return f"failed: {reason}" if reason else "failed"
    if "metrics" in summary:
        return "finished"
    if (path / "metrics.json").exists():
        return "incomplete (metrics.json unreadable or without final metrics)"
    return "incomplete (no final metrics.json)"


def collect(path: Path, notes: list[str] | None = None) -> dict:
    """One run's row of the tables; a result file that is not valid JSON is left out, with a note in ``notes``."""
    notes = [] if notes is None else notes
    run = Run(path)
    cfg = run.config
    summary = run.metrics(notes)  # RUN_DIR/metrics.json, read once
    status = run_status(path, summary)
    try:
        net = instantiate(cfg.model)
    except (HydraException, OmegaConfBaseException, TypeError, ValueError) as error:
        if status == "finished":
            raise
        notes.append(f"{path} ({status}): left out of the tables, its network does not build ({error})")
        return {"run": str(path), "status": status, "tabled": False, "plots": []}
    return {
        "run": str(path),
        "status": status,
        "tabled": True,
        "model": cfg.model.get("name"),
        "loss": loss_name(cfg.loss),
        "weights": cfg.loss.get("weights"),
        "target": cfg.data.get("target"),
        "seed": cfg.get("seed"),
        "train_pairs": (cfg.data.get("num_pairs") or {}).get("train"),
        "epochs": summary.get("epochs"),
        "steps": summary.get("global_step"),
        "minutes": summary.get("wall_s") and summary["wall_s"] / 60,
        "blocks": len(net.blocks),
        "layers": layers_text(cfg.model),
        "params": count_parameters(net),
        "receptive_fields": format_receptive_fields(net.receptive_fields()),
        "metrics": summary.get("metrics", {}),
        "evaluations": run.evaluations(notes),
        "flights": run.flights(notes),
        "plots": [str(p) for p in sorted((path / "eval").glob("*/*.png"))],
    }


def jobs_not_run(paths: list[Path], notes: list[str]) -> list[dict]:
    """The jobs of each sweep among ``paths`` without a run folder (the sweep was stopped before they started): from
    the sweep's ``multirun.yaml``, for Hydra's basic sweeper (whose jobs are known in advance), in job order."""
    missing = []
    for sweep in paths:
        path = sweep / "multirun.yaml"
        if is_run(sweep) or not path.is_file():
            continue
        try:
            hydra_cfg = OmegaConf.load(path).hydra
            if not str(hydra_cfg.sweeper.get("_target_", "")).endswith("BasicSweeper"):
                continue  # e.g. Optuna's: its jobs are chosen as the sweep goes
            from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
            from hydra.core.override_parser.overrides_parser import OverridesParser

            params = [f"{key}={value}" for key, value in (hydra_cfg.sweeper.get("params") or {}).items()]
            overrides = OverridesParser.create().parse_overrides(params + list(hydra_cfg.overrides.task))
            jobs = [job for batch in BasicSweeper.split_arguments(overrides, None) for job in batch]
        except (yaml.YAMLError, HydraException, OmegaConfBaseException, ValueError) as error:
            notes.append(f"{path}: its jobs could not be read ({error}); jobs that never ran are not listed")
            continue
        for number, job in enumerate(jobs):  # job folders are named by number (conf/hydra/default.yaml)
            if not is_run(sweep / str(number)):
                missing.append({"run": str(sweep / str(number)), "status": f"not run ({' '.join(job)})"})
    return missing


def is_self_supervised(loss: str) -> bool:
    """Whether a loss trains without labels: the photometric family (``photometric``, ``photometric_paper``,
    ``photometric_ssim``, ``photometric_endpoint``; ``photometric_nll`` also learns its sigma from the images)."""
    return loss.startswith("photometric")


def _or_dash(value) -> str:
    return "–" if value is None else f"{value:,}" if isinstance(value, int) else str(value)


def _triple(values, scale=1e3) -> str:
    return "(" + ", ".join(f"{v * scale:.2f}" for v in values) + ")" if values else "–"


def _network_stats(row: dict) -> tuple[str, str, str]:
    """Inlier rate, EPE std and median |EPE| (×1e-3): the first evaluation's network entry, else the test metrics."""
    for evaluation in row["evaluations"].values():
        if "network" in evaluation:
            n = evaluation["network"]
            return f"{100 * n['inlier_rate']:.2f}", _triple(n["epe_std"]), _triple(n["epe_median_abs"])
    m = row["metrics"]
    std = [m.get(f"test/epe_std_{a}") for a in "xyz"]
    median = [m.get(f"test/epe_median_abs_{a}") for a in "xyz"]
    return "–", _triple(std) if None not in std else "–", _triple(median) if None not in median else "–"


def _cell(text: str) -> str:
    """``text`` as one table cell (no ``|``, one line)."""
    return " ".join(str(text).replace("|", "/").split())


def tables(rows: list[dict], others: list[dict] = (), notes: list[str] = ()) -> str:
    """The report's tables of ``rows`` (collected runs), then every run with its status (``others``: those not in
    the tables: sweep jobs never run, or whose network does not build) and the ``notes``."""
    out = ["## Table I shape: networks", "",
           "| run | network | blocks | conv/ kernel/ stride | params | RF | loss (weights) | inlier rate (%) | "
           "EPE std (1e-3) | median abs EPE (1e-3) |", "|---|---|---|---|---|---|---|---|---|---|"]
    for i, r in enumerate(rows):
        inl, std, med = _network_stats(r)
        out.append(f"| {i} | {r['model']} | {r['blocks']} | {r['layers']} | {format_millions(r['params'])} | "
                   f"{r['receptive_fields']} | {r['loss']} ({r['weights']}) | {inl} | {std} | {med} |")
    out += ["", "## Table II shape: pyramids", "",
            "| run | network | layers/ kernel/ stride | params | receptive field | "
            "EPE std (1e-3) |", "|---|---|---|---|---|---|"]
    for i, r in enumerate(rows):
        out.append(f"| {i} | {r['model']} | {r['layers']} | {format_millions(r['params'])} | {r['receptive_fields']} | "
                   f"{_network_stats(r)[1]} |")
    out += ["", "## Table III shape: supervision, with each run's budget", "",
            "| run | network | learning (loss) | labels | seed | training pairs | epochs | steps | minutes | "
            "inlier rate (%) | EPE std (1e-3) | median abs EPE (1e-3) | status |", "|---" * 13 + "|"]
    for i, r in enumerate(rows):
        inl, std, med = _network_stats(r)
        selfsup = is_self_supervised(r["loss"])
        learning = f"{'self-supervised' if selfsup else 'supervised'} ({r['loss']})"
        budget = [_or_dash(r.get(k)) for k in ("seed", "train_pairs", "epochs", "steps")]
        minutes = f"{r['minutes']:.1f}" if r.get("minutes") else "–"
        out.append(f"| {i} | {r['model']} | {learning} | {'none' if selfsup else r['target']} | {' | '.join(budget)} | "
                   f"{minutes} | {inl} | {std} | {med} | {_cell(r['status'])} |")
    comparisons = [(r, name, e) for r in rows for name, e in r["evaluations"].items()]
    if comparisons:
        out += ["", "## Evaluations: network against baselines", "", "| run | data | method | inlier rate (%) | "
                "failure rate (%) | EPE std (1e-3) | median abs EPE (1e-3) | RMSE (1e-3) | worst 1 % of pairs' share "
                "of the squared error (%) | pairs/s |",
                "|---|---|---|---|---|---|---|---|---|---|"]
        for r, name, e in comparisons:
            i = rows.index(r)
            for method, m in e.items():
                if isinstance(m, dict) and "epe_std" in m:
                    speed = f"{m['pairs_per_s']:.1f}" if m.get("pairs_per_s") else "–"
                    worst = m.get("error_budget", {}).get("worst_share")  # evaluations before the budget lack it
                    share = f"{100 * worst:.0f}" if worst is not None else "–"
                    out.append(f"| {i} | {name} | {method} | {100 * m['inlier_rate']:.1f} | "
                               f"{100 * m['failure_rate']:.1f} | {_triple(m['epe_std'])} | "
                               f"{_triple(m['epe_median_abs'])} | {_triple(m['rmse'])} | {share} | {speed} |")
    out += uncertainty_table(comparisons)
    out += flight_tables(rows)
    out += ["", "## Runs", ""] + [f"{i}. `{r['run']}`: {_cell(r['status'])}" for i, r in enumerate(rows)]
    out += [f"- `{r['run']}`: {_cell(r['status'])} (not in the tables)" for r in others]
    if notes:
        out += ["", "## Notes", ""] + [f"- {_cell(note)}" for note in notes]
    return "\n".join(out) + "\n"


def uncertainty_table(comparisons: list[tuple[dict, str, dict]]) -> list[str]:
    """The predicted sigma's scores, for the evaluations of networks with an uncertainty head."""
    scored = [(r, name, e["network"]["uncertainty"]) for r, name, e in comparisons
              if isinstance(e.get("network"), dict) and "uncertainty" in e["network"]]
    if not scored:
        return []
    out = ["", "## Predicted uncertainty (camera axes of t; a calibrated Gaussian covers 68.3 % / 95.4 %)", "",
           "| data | distribution | NLL | within 1 sigma (%) | within 2 sigma (%) | Spearman(sigma, abs error) | "
           "Spearman(abs sigma, motion) | EPE std, all / 10 % least confident dropped / 10 % by moving MAD (1e-3) |",
           "|---|---|---|---|---|---|---|---|"]
    for _, name, u in scored:
        cover = [", ".join(f"{100 * v:.1f}" for v in u[f"coverage_{n}sigma"]) for n in (1, 2)]
        spearman = ", ".join("–" if v is None else f"{v:.2f}" for v in u["corr_sigma_abs_error"]["spearman"])
        motion = u["corr_sigma_speed"]["spearman"]
        rejection = u["rejection"]
        stds = " / ".join(_triple(rejection[k]) for k in ("epe_std_all", "epe_std_sigma", "epe_std_moving_mad"))
        out.append(f"| {name} | {u['distribution']} | {u['nll']:.2f} | {cover[0]} | {cover[1]} | {spearman} | "
                   f"{'–' if motion is None else f'{motion:.2f}'} | {stds} |")
    return out


def _velocity_rmse(entry: dict) -> str:
    values = [entry.get(f"rmse_v_over_d_{a}") for a in "xyz"]
    return "(" + ", ".join(f"{v:.3f}" for v in values) + ")" if None not in values else "–"


def flight_tables(rows: list[dict]) -> list[str]:
    """Tables V (methods along each flight, zero prior) and VI (prior pose against zero input) in their shape."""
    flights = [(i, f) for i, r in enumerate(rows) for f in r.get("flights", [])]
    if not flights:
        return []
    methods = ["network"] + sorted({m for _, f in flights if f.get("prior") == "zero" for m, e in f.items()
                                    if isinstance(e, dict) and "failure_rate" in e and m not in ("network", "zero")})
    methods.append("zero")
    out = ["", "## Table V shape: along flights (RMSE of v/d per world axis, 1/s; prior zero)", "",
           "| run | flight | mean / max ‖v‖/d | attitude (tilt RMS °) | " + " | ".join(methods) + " |",
           "|---|---|---|---|" + "---|" * len(methods)]
    merged: dict[tuple, dict] = {}  # a flight's zero-prior runs with and without equalisation are one row
    for i, f in flights:
        if f.get("prior") == "zero":
            row = merged.setdefault((i, f["name"], f["attitude"]["source"]), dict(f))
            row.update({m: e for m, e in f.items() if m not in row})
    for (i, _, _), f in merged.items():
        truth = f.get("ground_truth", {})
        speeds = f"{truth['mean_speed_over_d']:.2f} / {truth['max_speed_over_d']:.2f}" if truth else "–"
        attitude = f["attitude"]
        tilt = f"{attitude['source']} ({attitude['tilt_rms_deg']:.2f})" if "tilt_rms_deg" in attitude \
            else attitude["source"]
        cells = [_velocity_rmse(f[m]) if m in f else "–" for m in methods]
        out.append(f"| {i} | {f['name']} | {speeds} | {tilt} | " + " | ".join(cells) + " |")
    by_flight: dict[tuple, dict] = {}
    for i, f in flights:
        if "network" in f:
            by_flight.setdefault((i, f["name"], f["attitude"]["source"]), {})[f["prior"]] = f["network"]
    paired = {k: v for k, v in by_flight.items() if "zero" in v and len(v) > 1}
    if paired:
        out += ["", "## Table VI shape: prior pose against zero input (network, RMSE of v/d, 1/s)", "",
                "| run | flight | attitude | zero input | previous prediction | ground-truth prior |",
                "|---|---|---|---|---|---|"]
        for (i, name, attitude), priors in paired.items():
            cells = [_velocity_rmse(priors[p]) if p in priors else "–" for p in ("zero", "previous", "truth")]
            out.append(f"| {i} | {name} | {attitude} | " + " | ".join(cells) + " |")
    return out


def markdown_to_html(markdown: str, plots: list[str]) -> str:
    body, in_table = [], False
    for line in markdown.splitlines():
        if line.startswith("|"):
            cells = [html.escape(c.strip()) for c in line.strip("|").split("|")]
            if set("".join(cells)) <= set("-"):
                continue
            if not in_table:
                body.append("<table>")
                in_table = True
                body.append("<tr>" + "".join(f"<th>{c}</th>" for c in cells) + "</tr>")
            else:
                body.append("<tr>" + "".join(f"<td>{c}</td>" for c in cells) + "</tr>")
            continue
        if in_table:
            body.append("</table>")
            in_table = False
        if line.startswith("## "):
            body.append(f"<h2>{html.escape(line[3:])}</h2>")
        elif line.startswith("# "):
            body.append(f"<h1>{html.escape(line[2:])}</h1>")
        elif line.strip():
            body.append(f"<p>{html.escape(line)}</p>")
    if in_table:
        body.append("</table>")
    for plot in plots:
        data = base64.b64encode(Path(plot).read_bytes()).decode()
        body.append(f"<h3>{html.escape(plot)}</h3><img src='data:image/png;base64,{data}' style='max-width:100%'>")
    style = "body{font-family:sans-serif;margin:2em} table{border-collapse:collapse} td,th{border:1px solid #ccc;" \
            "padding:3px 8px;font-size:13px}"
    return f"<!doctype html><html><head><meta charset='utf-8'><title>posenet_lab report</title><style>{style}" \
           f"</style></head><body>{''.join(body)}</body></html>\n"


@reports_errors
def main(argv: list[str] | None = None) -> int:
    """``python -m posenet_lab.report runs=DIR[,DIR...] out=DIR``: a bad input is one line naming it."""
    argv = sys.argv[1:] if argv is None else argv
    options, _ = parse_options(argv, "python -m posenet_lab.report runs=DIR[,DIR...] out=DIR",
                               allowed={"runs", "out"}, required={"runs", "out"})
    paths = [Path(p.strip()) for p in options["runs"].strip("[]").split(",") if p.strip()]
    out = Path(options["out"])
    check_writable(out, "out")  # an out= that is a file, or read-only, fails before any run is read
    notes: list[str] = []
    collected = [collect(run, notes) for run in find_runs(paths)]
    rows = [r for r in collected if r["tabled"]]
    others = [r for r in collected if not r["tabled"]] + jobs_not_run(paths, notes)
    for note in notes:
        print(f"note: {note}", file=sys.stderr)
    out.mkdir(parents=True, exist_ok=True)
    markdown = "# posenet_lab report\n\n" + tables(rows, others, notes)
    (out / "report.md").write_text(markdown)
    (out / "report.html").write_text(markdown_to_html(markdown, [p for r in rows for p in r["plots"]]))
    (out / "runs.json").write_text(json.dumps(rows, indent=2) + "\n")
    unfinished = sum(r["status"] != "finished" for r in collected + others)
    print(f"wrote {out / 'report.md'} and {out / 'report.html'} ({len(rows)} runs"
          + (f"; {unfinished} not finished: see their status" if unfinished else "") + ")")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
