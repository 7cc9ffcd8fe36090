"""Which map fits real terrain: RMSE and NLPD against samples for each model config.

The study is ``configs/models.yaml`` (one UAV, the HT sweep then MaxVar or
Alpha0.25, exactly ``max(--samples)`` samples a run). For each dataset of
:data:`DATASETS` (a window of each of matplotlib's two real elevation grids,
the Wi-Fi field with walls, and the reference study's Wi-Fi field) and each
model of :data:`MODELS` (a ``model:`` block, by name), the script sets the
config's field and model, runs it with :func:`adaptsamp.run_study` into
``--out DIR/studies/<dataset>/<model>`` (a rerun resumes there) and scores the
posterior maps the runs keep against the noise-free field on the candidates:

- RMSE of the posterior mean, and NLPD (:func:`adaptsamp.metrics.nlpd`: the
  mean negative log density of the truth under the posterior of ``f``), at
  each of ``--samples``;
- ms per sample: the run's wall time (fits, posteriors, acquisitions) over its
  samples, as the study's manifest records it.

A model the code it runs against does not have (its kernel or field not in the
registries, or an option the config refuses) is reported "not available" with
the reason, and the rest run. Writes ``DIR/models.json`` (every figure),
``DIR/models.md`` (the tables) and one figure per dataset, ``DIR/<dataset>.png``
(the truth; RMSE and NLPD against samples, per model and variant).

    python benchmarks/bench_models.py --out out/models
    python benchmarks/bench_models.py --out /tmp/m --datasets jacksboro --models SE "Matern-5/2"
    python benchmarks/bench_models.py --choose-windows     # the windows' rule, from the grids alone

The terrain windows are chosen by :func:`most_nonstationary_window` from the
grids alone, before any map is fitted: among the square windows of the
configured size (on a stride of a sixth of it), the one whose 4 x 4 blocks'
mean slopes differ most (largest over smallest): plains beside ridges.
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import re
import statistics
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "models.yaml"

#: Each dataset: what it sets in the config (merged over it, key by key at the top).
DATASETS: dict[str, dict[str, Any]] = {
    "jacksboro": {},  # the config's own: the Jacksboro fault window
    "topobathy": {
        "field": {
            "name": "terrain",
            "dataset": "topobathy",
            "row": 0,  # the same rule's window: 61 x 61 of the 91 x 120 cells
            "col": 50,
            "rows": 61,
            "cols": 61,
            "noise_variance": 1.0,
        },
    },
    "wifi_walls": {  # the access point at (4, 7) behind three drywall walls of 3 to 4 dB
        "workspace": {"x": [0, 9], "y": [0, 14], "spacing": 1},
        "field": {
            "name": "wifi_walls",
            "source": [4, 7],
            "path_loss_exponent": 3,
            "log_base": "e",
            "noise_variance": 0.65,
            "walls": [
                {"from": [0, 10], "to": [6, 10], "loss_db": 3},
                {"from": [7, 0], "to": [7, 9], "loss_db": 3},
                {"from": [2, 3], "to": [5, 3], "loss_db": 4},
            ],
        },
        "scenarios": {"HT": {"team": {"starts": [[4.5, 0]]}}},
    },
    "wifi": {  # the reference study's field (no walls), the access point in the middle
        "workspace": {"x": [0, 9], "y": [0, 14], "spacing": 1},
        "field": {"name": "wifi", "source": [4, 7], "path_loss_exponent": 3, "log_base": "e"},
        "scenarios": {"HT": {"team": {"starts": [[4.5, 0]]}}},
    },
}
#: Each model: the ``model:`` block it is (over the config's other model keys).
MODELS: dict[str, dict[str, Any]] = {
    "SE": {"kernel": "se"},
    "Matern-5/2": {"kernel": {"name": "matern", "nu": 2.5}},
    "Matern-3/2": {"kernel": {"name": "matern", "nu": 1.5}},
    "Matern-1/2": {"kernel": {"name": "matern", "nu": 0.5}},
    "RQ": {"kernel": {"name": "rational_quadratic"}},
    "ARD Matern-5/2": {"kernel": {"name": "matern", "nu": 2.5, "ard": True}},
    "ARD Matern-3/2": {"kernel": {"name": "matern", "nu": 1.5, "ard": True}},
    "SE + Matern-3/2": {
        "kernel": {"name": "sum", "kernels": ["se", {"name": "matern", "nu": 1.5}]}
    },
    "RQ + Matern-3/2": {
        "kernel": {"name": "sum", "kernels": ["rational_quadratic", {"name": "matern", "nu": 1.5}]}
    },
    "Gibbs": {"kernel": {"name": "gibbs"}},
    "Gibbs 2x2": {"kernel": {"name": "gibbs", "centres": 2}},
    "AK": {"kernel": {"name": "attentive"}},
    "Matern-3/2 + Matern-1/2": {
        "kernel": {
            "name": "sum",
            "kernels": [{"name": "matern", "nu": 1.5}, {"name": "matern", "nu": 0.5}],
        }
    },
    # The path-loss mean is the botorch backend's (BoTorch's fits, seconds each: re-learned
    # every 10 samples, the posterior updated in between); "SE, botorch" is the squared
    # exponential there, to tell the backend from the model, and "Gibbs, botorch" the same
    # kernel fitted by BoTorch.
    "Gibbs, botorch": {
        "kernel": {"name": "gibbs"},
        "backend": {"name": "botorch"},
        "refit_every": 10,
    },
    "SE, botorch": {"kernel": "se", "backend": {"name": "botorch"}, "refit_every": 10},
    "path-loss mean": {
        "kernel": "se",
        "backend": {"name": "botorch", "mean": "path_loss"},
        "refit_every": 10,
    },
}
#: Models that are for some datasets only (the rest are for every dataset).
ONLY_ON: dict[str, set[str]] = {"path-loss mean": {"wifi_walls", "wifi"}}
#: The model every other is compared with.
REFERENCE = "SE"
VARIANTS = ["MaxVar", "Alpha0.25"]
SAMPLES = [50, 100, 200, 300]


@dataclass
class Outcome:
    """One (dataset, model): its runs' figures, or why it did not run."""

    dataset: str
    model: str
    field_name: str
    config: dict[str, Any]
    unavailable: str | None = None
    failed: dict[str, str] = field(default_factory=dict)
    #: variant -> {"samples": [...], "rmse": [...], "nlpd": [...], "ms_per_sample": float}:
    #: the means over the trials (each trial's own in "rmse_trials", "nlpd_trials")
    runs: dict[str, dict[str, Any]] = field(default_factory=dict)


def most_nonstationary_window(dataset: str, size: int, blocks: int = 4) -> tuple[int, int, float]:
    """The ``size x size`` window of ``dataset`` whose blocks' mean slopes differ most.

    Windows start on a stride of ``(size - 1) // 6`` cells; each is cut into
    ``blocks x blocks`` blocks and scored by its largest block mean slope (m a
    cell) over its smallest.

    Returns:
        The window's row, col and score.
    """
    from adaptsamp.fields.terrain import heights

    grid = heights(dataset)
    stride, b = max((size - 1) // 6, 1), size // blocks
    best = (0, 0, -math.inf)
    for row in range(0, grid.shape[0] - size + 1, stride):
        for col in range(0, grid.shape[1] - size + 1, stride):
            gy, gx = np.gradient(grid[row : row + size, col : col + size])
            slope = np.hypot(gx, gy)
            means = [
                slope[i * b : (i + 1) * b, j * b : (j + 1) * b].mean()
                for i in range(blocks)
                for j in range(blocks)
            ]
            score = max(means) / max(min(means), 1e-9)
            if score > best[2]:
                best = (row, col, float(score))
    return best


def dataset_config(base: dict[str, Any], dataset: str, model: dict[str, Any], args: Any) -> dict:
    """The study of one (dataset, model): ``base`` with the dataset's and model's keys set."""
    data = copy.deepcopy(base)
    for key, value in DATASETS[dataset].items():
        if key == "scenarios":
            for name, own in value.items():
                team = data.setdefault("scenarios", {}).setdefault(name, {}).setdefault("team", {})
                team.update(own.get("team", {}))
        else:
            data[key] = copy.deepcopy(value)
    kept = {k: v for k, v in data.get("model", {}).items() if k not in ("kernel", "backend")}
    data["model"] = {**kept, **copy.deepcopy(model)}
    data.setdefault("workspace", {})["spacing"] = args.spacing or data["workspace"].get("spacing")
    ht = data.setdefault("scenarios", {}).setdefault("HT", {})
    ht["team"]["capacity_j"] = max(args.samples)
    if args.opening:
        ht["opening"] = {"rows": args.opening, "cols": args.opening}
    data["record"] = {"maps_every": math.gcd(*args.samples)}
    data["sweep"]["variants"] = list(args.variants)
    data["sweep"]["trials"] = args.trials
    data["name"] = f"models-{dataset}-{slug(model_name(model))}"
    return data


def model_name(model: dict[str, Any]) -> str:
    """The name :data:`MODELS` gives ``model``."""
    return next(name for name, m in MODELS.items() if m == model)


def slug(name: str) -> str:
    """A directory name for a model's name."""
    return re.sub(r"[^a-z0-9]+", "_", name.lower()).strip("_")


def unavailable(data: dict[str, Any]) -> str | None:
    """Why the code at hand cannot run ``data`` (a kernel or field it lacks, a key it
    refuses), or None."""
    from adaptsamp.fields import FIELDS
    from adaptsamp.models.kernels import KERNELS
    from adaptsamp.study import ConfigError, check, expand, parse_study

    kernel = data["model"].get("kernel", "se")
    kernel = kernel if isinstance(kernel, str) else kernel.get("name")
    if kernel not in KERNELS:
        return f"no kernel {kernel!r} (kernels: {', '.join(KERNELS.names())})"
    if data["field"]["name"] not in FIELDS:
        return f"no field {data['field']['name']!r} (fields: {', '.join(FIELDS.names())})"
    try:
        study = parse_study(data)
        check(expand(study), study)
    except ConfigError as err:
        return "; ".join(err.messages)
    return None


def truth_on_candidates(data: dict[str, Any]) -> tuple[np.ndarray, Any]:
    """The noise-free field on the study's candidates (`c`), and its field."""
    from adaptsamp.fields import FIELDS
    from adaptsamp.study import expand, parse_study

    spec = expand(parse_study(data))[0]
    ws = spec.workspace.grid()
    built = FIELDS.build(spec.field, bounds=ws.bounds)
    return built.evaluate_true(ws.candidates()).numpy(), ws


def run_one(data: dict[str, Any], out: Path, jobs: int, outcome: Outcome) -> None:
    """Run the study ``data`` into ``out`` and score its maps into ``outcome``."""
    import torch

    from adaptsamp import run_study
    from adaptsamp.metrics import nlpd, rmse
    from adaptsamp.study.storage import maps_path, read_maps

    results = run_study(data, out, jobs=jobs, progress=False)
    truth, _ = truth_on_candidates(data)
    t = torch.from_numpy(truth)
    trials: dict[str, list[dict[str, Any]]] = {}
    for entry in results.manifest.runs:
        if entry.status != "done":
            outcome.failed[entry.variant] = entry.error or entry.status
            continue
        samples, means, variances = read_maps(maps_path(out, entry.run_id))
        rows: dict[str, Any] = {"samples": [], "rmse": [], "nlpd": []}
        for k, n in enumerate(samples.tolist()):
            mean = torch.from_numpy(means[k].astype(np.float64))
            variance = torch.from_numpy(variances[k].astype(np.float64))
            rows["samples"].append(int(n))
            rows["rmse"].append(rmse(mean, t))
            rows["nlpd"].append(nlpd(mean, variance, t))
        rows["ms_per_sample"] = 1000 * (entry.seconds or math.nan) / max(entry.samples or 1, 1)
        trials.setdefault(entry.variant, []).append(rows)
    for variant, runs in trials.items():
        if variant in outcome.failed:
            continue  # a variant with a failed trial has no mean over its trials
        common = sorted(set.intersection(*(set(r["samples"]) for r in runs)))
        combined: dict[str, Any] = {"samples": common, "trials": len(runs)}
        for metric in ("rmse", "nlpd"):
            each = [[at(r, metric, n) for r in runs] for n in common]
            combined[metric] = [statistics.fmean(values) for values in each]
            combined[f"{metric}_trials"] = each
        combined["ms_per_sample"] = statistics.fmean(r["ms_per_sample"] for r in runs)
        outcome.runs[variant] = combined


def at(rows: dict[str, Any], metric: str, n: int) -> float:
    """``metric`` after sample ``n`` (NaN if the run kept no map there)."""
    return rows[metric][rows["samples"].index(n)] if n in rows["samples"] else math.nan


def tables(outcomes: list[Outcome], samples: list[int]) -> str:
    """The results as Markdown: one table per dataset."""
    lines: list[str] = []
    for dataset in dict.fromkeys(o.dataset for o in outcomes):
        lines += [f"### {dataset}", ""]
        head = ["model", "variant", "trials"]
        head += [f"RMSE@{n}" for n in samples] + [f"NLPD@{n}" for n in samples] + ["ms/sample"]
        lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for o in (o for o in outcomes if o.dataset == dataset):
            if o.unavailable is not None:
                cells = [o.model, "", "", "not available: " + o.unavailable.replace("|", "/")]
                lines.append("| " + " | ".join(cells) + " |" + " |" * (len(head) - 4))
                continue
            for variant, why in o.failed.items():
                lines.append(f"| {o.model} | {variant} | | failed: {why.splitlines()[0]} |")
            for variant, rows in o.runs.items():
                cells = [o.model, variant, str(rows["trials"])]
                cells += [f"{at(rows, 'rmse', n):.3g}" for n in samples]
                cells += [f"{at(rows, 'nlpd', n):.3f}" for n in samples]
                cells.append(f"{rows['ms_per_sample']:.0f}")
                lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines)


def targets(outcomes: list[Outcome], n: int) -> list[dict[str, Any]]:
    """Per terrain dataset: the best model's RMSE and NLPD after ``n`` MaxVar samples
    against the squared exponential's (the target: 10% lower RMSE, NLPD no worse)."""
    found = []
    for dataset in dict.fromkeys(o.dataset for o in outcomes if o.field_name == "terrain"):
        scored = {
            o.model: (at(o.runs["MaxVar"], "rmse", n), at(o.runs["MaxVar"], "nlpd", n))
            for o in outcomes
            if o.dataset == dataset and "MaxVar" in o.runs
        }
        scored = {m: s for m, s in scored.items() if not math.isnan(s[0])}
        if REFERENCE not in scored:
            continue
        best = min(scored, key=lambda m: scored[m][0])
        (se_rmse, se_nlpd), (b_rmse, b_nlpd) = scored[REFERENCE], scored[best]
        change = b_rmse / se_rmse - 1
        found.append(
            {
                "dataset": dataset,
                "samples": n,
                "best": best,
                "best_rmse": b_rmse,
                "se_rmse": se_rmse,
                "rmse_change": change,
                "best_nlpd": b_nlpd,
                "se_nlpd": se_nlpd,
                "rmse_met": change <= -0.10,
                "nlpd_met": b_nlpd <= se_nlpd,
            }
        )
    return found


def figure(dataset: str, outcomes: list[Outcome], data: dict[str, Any], path: Path) -> None:
    """The truth, and RMSE and NLPD against samples per model (solid MaxVar, dashed others)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    truth, ws = truth_on_candidates(data)
    candidates = ws.candidates().numpy()
    nx, ny = len(np.unique(candidates[:, 0])), len(np.unique(candidates[:, 1]))
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6))
    image = axes[0].imshow(
        truth.reshape(ny, nx),  # candidates row by row, y outer
        origin="lower",
        extent=(ws.x[0], ws.x[1], ws.y[0], ws.y[1]),
        cmap="terrain",
    )
    fig.colorbar(image, ax=axes[0], shrink=0.85)
    axes[0].set_title(f"{dataset}: the truth on the candidates")
    styles = ["-", "--", ":", "-."]
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, o in enumerate(o for o in outcomes if o.dataset == dataset and o.runs):
        for v, (variant, rows) in enumerate(o.runs.items()):
            kw = {"color": colours[k % len(colours)], "ls": styles[v % len(styles)]}
            label = f"{o.model}, {variant}"
            axes[1].plot(rows["samples"], rows["rmse"], label=label, **kw)
            axes[2].plot(rows["samples"], rows["nlpd"], label=label, **kw)
    axes[1].set(xlabel="samples", ylabel="RMSE", title="RMSE of the posterior mean")
    axes[2].set(xlabel="samples", ylabel="NLPD (nats)", title="NLPD of the truth")
    axes[1].set_yscale("log")
    axes[2].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def parse(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, help="directory for the studies, tables and figures")
    p.add_argument("--config", type=Path, default=CONFIG, help="the study (configs/models.yaml)")
    p.add_argument("--datasets", nargs="+", default=list(DATASETS), choices=list(DATASETS))
    p.add_argument("--models", nargs="+", default=list(MODELS), choices=list(MODELS))
    p.add_argument("--variants", nargs="+", default=VARIANTS)
    p.add_argument("--samples", nargs="+", type=int, default=SAMPLES, help="checkpoints")
    p.add_argument("--spacing", type=float, help="candidate spacing in m (default: the config's)")
    p.add_argument("--opening", type=int, help="the HT sweep's rows and columns (default 6)")
    p.add_argument("--trials", type=int, default=1, help="runs per variant (noise seeds)")
    p.add_argument("--jobs", type=int, default=2, help="worker processes (at most 2 here)")
    p.add_argument("--choose-windows", action="store_true", help="print the windows' rule")
    args = p.parse_args(argv)
    if not args.choose_windows and args.out is None:
        p.error("--out is required")
    if min(args.samples) < 1:
        p.error("--samples must be >= 1")
    if args.trials < 1:
        p.error("--trials must be >= 1")
    args.samples = sorted(set(args.samples))
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    if args.choose_windows:
        for dataset, size in (("jacksboro", 91), ("topobathy", 61)):
            row, col, score = most_nonstationary_window(dataset, size)
            print(f"{dataset}: rows {size}, cols {size}: row {row}, col {col} (score {score:.2f})")
        return 0
    from adaptsamp.config.loading import read_yaml

    base = read_yaml(args.config)
    args.out.mkdir(parents=True, exist_ok=True)
    outcomes: list[Outcome] = []
    for dataset in args.datasets:
        for name in args.models:
            if name in ONLY_ON and dataset not in ONLY_ON[name]:
                continue
            data = dataset_config(base, dataset, MODELS[name], args)
            outcome = Outcome(
                dataset, name, data["field"]["name"], data["model"], unavailable(data)
            )
            outcomes.append(outcome)
            if outcome.unavailable is not None:
                print(f"{dataset} / {name}: not available: {outcome.unavailable}", flush=True)
                continue
            run_one(data, args.out / "studies" / dataset / slug(name), args.jobs, outcome)
            for variant, rows in outcome.runs.items():
                print(
                    f"{dataset} / {name} / {variant}: RMSE {rows['rmse'][-1]:.4g}, "
                    f"NLPD {rows['nlpd'][-1]:.4g} after {rows['samples'][-1]} samples, "
                    f"{rows['ms_per_sample']:.0f} ms a sample",
                    flush=True,
                )
        ran = [o for o in outcomes if o.dataset == dataset and o.runs]
        if ran:
            data = dataset_config(base, dataset, MODELS[ran[0].model], args)
            figure(dataset, outcomes, data, args.out / f"{dataset}.png")
    markdown = tables(outcomes, args.samples)
    found = targets(outcomes, max(args.samples))
    print("\n" + markdown)
    for t in found:
        print(
            f"target ({t['dataset']}, MaxVar, {t['samples']} samples): best {t['best']} RMSE "
            f"{t['best_rmse']:.4g} vs SE {t['se_rmse']:.4g} ({100 * t['rmse_change']:+.1f}%; "
            f"target <= -10%: {'met' if t['rmse_met'] else 'not met'}), NLPD "
            f"{t['best_nlpd']:.4f} vs {t['se_nlpd']:.4f} "
            f"({'no worse' if t['nlpd_met'] else 'worse'})"
        )
    (args.out / "models.md").write_text(markdown)
    figures = {
        "samples": args.samples,
        "variants": args.variants,
        "outcomes": [vars(o) for o in outcomes],
        "targets": found,
    }
    (args.out / "models.json").write_text(json.dumps(figures, indent=1, default=str))
    print(f"wrote {args.out}/models.json, models.md and a figure per dataset")
    return 0


if __name__ == "__main__":
    sys.exit(main())
