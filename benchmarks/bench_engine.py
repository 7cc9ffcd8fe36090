"""Benchmark: adaptsamp's engine against a scikit-learn and a plain BoTorch refit loop.

Every implementation runs the same runs through ``adaptsamp.study.execute``
with its own ``map_factory``, so field, candidates, cost model, random walk and
measurement noise are shared by construction; only the GP differs:

- ``adaptsamp``: the engine's :class:`~adaptsamp.models.GPMap` (fast path);
- ``sklearn``: :class:`SklearnLoopMap` (``benchmarks/sklearn_map.py``)
  (``GaussianProcessRegressor`` refitted on every sample);
- ``botorch``: :class:`~adaptsamp.models.botorch_loop.BoTorchLoopMap` (a new
  ``SingleTaskGP`` and ``fit_gpytorch_mll`` on every sample).

Time per sample is the wall time (and the process CPU time, which other load
on the machine disturbs less) from one measurement reaching the map to the
next one (refit, records, next target, travel bookkeeping), pooled over seeds.
Peak memory is the peak resident set size above the one before the run,
sampled every millisecond from ``/proc/self/statm`` (``ru_maxrss`` is a
high-water mark that imports already set), over the first seed's run, in a
fresh spawned process after a warm-up run.

The final-RMSE target compares runs whose paths diverge once the maps differ
slightly (exploitation amplifies it), so a same-data check is printed too: a
fresh BoTorch fit on exactly the samples of adaptsamp's run against adaptsamp's
own final map.

Run as ``python benchmarks/bench_engine.py`` (``--help`` for options).
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import platform
import statistics
import sys
import threading
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field
from multiprocessing import get_context
from pathlib import Path
from typing import Any

import botorch
import sklearn
import torch
from gpytorch.mlls import ExactMarginalLogLikelihood
from threadpoolctl import threadpool_limits
from torch import Tensor

from adaptsamp.metrics import rmse
from adaptsamp.models import (
    FieldMap,
    GPMap,
    Hyperparameters,
    MapFactory,
    MapPrediction,
    ModelSettings,
    build_gp,
    set_hyperparameters,
)
from adaptsamp.models.botorch_loop import BoTorchLoopMap
from adaptsamp.models.exact.likelihood import log_posterior_density
from adaptsamp.models.single_task import set_mean_constant
from adaptsamp.study import RunSpec, build, execute, expand, load_study, parse_study

sys.path.insert(0, str(Path(__file__).resolve().parent))
from sklearn_map import SklearnLoopMap  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent

#: The implementations, in table order.
IMPLEMENTATIONS: dict[str, MapFactory] = {
    "adaptsamp": GPMap,
    "sklearn": SklearnLoopMap,
    "botorch": BoTorchLoopMap,
}
LABELS = {"adaptsamp": "adaptsamp", "sklearn": "sklearn loop", "botorch": "botorch loop"}

#: The fixed run kinds: (scenario, variant, single robot?).
KINDS: dict[str, tuple[str, str, bool]] = {
    "RW-MaxVar": ("RW", "MaxVar", True),
    "RW-Alpha0.5": ("RW", "Alpha0.5", True),
    "DVP-Alpha0.25": ("DVP", "Alpha0.25", False),
}
SOURCE = [4.0, 7.0]
STUDY_SEED = 2026
TARGETS = {"sklearn": 5.0, "botorch": 30.0}
RMSE_TOLERANCE = 0.05
#: Two fits whose MAP loss per datum differs by less than this are the same optimum
#: (BoTorch's L-BFGS-B stops on a relative reduction of about 2e-9 per step).
SAME_OPTIMUM = 1e-4
#: Long enough to get past the opening, so the adaptive path (acquisitions) is warm too.
WARM_UP_BATTERY = 80.0


# Runs --------------------------------------------------------------------------
def kind_runs(kind: str, seeds: int, battery: float | None) -> list[RunSpec]:
    """The runs of one kind: source (4, 7), paper field, faithful refit, ``seeds`` trials."""
    scenario, variant, _ = KINDS[kind]
    cfg: dict[str, Any] = {
        "name": "bench",
        "seed": STUDY_SEED,
        "field": {"name": "wifi", "path_loss_exponent": 3, "log_base": "e"},
        "model": {"refit_every": 1},
        "sweep": {
            "scenarios": [scenario],
            "variants": [variant],
            "sources": [SOURCE],
            "trials": seeds,
        },
    }
    if battery is not None:
        cfg["scenarios"] = {scenario: {"team": {"battery_s": battery}}}
    return expand(parse_study(cfg))


class TimedMap(FieldMap):
    """Delegates to a map and stamps the wall clock whenever a measurement arrives.

    Args:
        inner: The map under test.
        stamps: List the ``(perf_counter, process_time)`` stamps are appended to.
    """

    def __init__(self, inner: FieldMap, stamps: list[tuple[float, float]]) -> None:
        self.inner, self.stamps = inner, stamps

    @property
    def num_samples(self) -> int:
        """All measurements taken so far."""
        return self.inner.num_samples

    def add(self, x: Tensor, y: float) -> None:
        """Stamp, then add the measurement."""
        self.stamps.append((time.perf_counter(), time.process_time()))
        self.inner.add(x, y)

    def refit(self) -> bool:
        """The inner map's refit."""
        return self.inner.refit()

    def predict(self) -> MapPrediction:
        """The inner map's prediction."""
        return self.inner.predict()

    def model(self) -> Any:
        """The inner map's model."""
        return self.inner.model()

    def hyperparameters(self) -> Hyperparameters:
        """The inner map's hyperparameters."""
        return self.inner.hyperparameters()


@dataclass
class RunResult:
    """One run of one implementation: per-sample wall times and final map quality."""

    seed: int
    samples: int
    sample_ms: list[float]
    sample_cpu_ms: list[float]
    final_rmse: float
    final_variance: float
    failed_fits: int
    wall_s: float


def timed_run(spec: RunSpec, factory: MapFactory) -> tuple[RunResult, Any, FieldMap]:
    """Execute ``spec`` with ``factory``'s map, timing every sample.

    Returns:
        The timings and final metrics, the run's sample table, and its final map.
    """
    stamps: list[tuple[float, float]] = []
    maps: list[FieldMap] = []

    def timed_factory(*, bounds: Tensor, candidates: Tensor, settings: ModelSettings) -> FieldMap:
        maps.append(factory(bounds=bounds, candidates=candidates, settings=settings))
        return TimedMap(maps[-1], stamps)

    gc.collect()
    start = time.perf_counter()
    frame = execute(spec, timed_factory)
    end = time.perf_counter()
    stamps.append((end, time.process_time()))
    # Interval i: refit after sample i, its records, the next choice, up to sample i + 1.
    pairs = list(zip(stamps[:-1], stamps[1:], strict=True))
    result = RunResult(
        seed=spec.seed,
        samples=len(frame),
        sample_ms=[1e3 * (b[0] - a[0]) for a, b in pairs],
        sample_cpu_ms=[1e3 * (b[1] - a[1]) for a, b in pairs],
        final_rmse=float(frame["rmse"].iloc[-1]),
        final_variance=float(frame["variance"].iloc[-1]),
        failed_fits=int((~frame["fit_ok"]).sum()),
        wall_s=end - start,
    )
    return result, frame, maps[-1]


@dataclass
class SameData:
    """adaptsamp's final map vs one fresh BoTorch fit on exactly the same samples.

    The losses are BoTorch's own ``-(log marginal likelihood + log prior) / N``
    of that data at each one's hyperparameters (adaptsamp's with the
    ``ConstantMean`` at 0, its fixed prior mean; BoTorch's with the constant it
    learned): lower is the better optimum of BoTorch's model.
    """

    adaptsamp_rmse: float
    botorch_rmse: float
    max_mean_diff: float
    adaptsamp_lengthscale: float
    botorch_lengthscale: float
    adaptsamp_loss: float
    botorch_loss: float
    botorch_mean_constant: float
    data_mean: float


def _map_loss(
    data: tuple[Tensor, Tensor, Tensor, ModelSettings], hp: Hyperparameters, constant: float
) -> float:
    X, Y, bounds, settings = data
    # A fresh model: eval() stores transformed inputs, which train() would transform again.
    gp = build_gp(X, Y, bounds, use_priors=settings.use_priors)
    set_hyperparameters(gp, hp)
    set_mean_constant(gp, constant)
    mll = ExactMarginalLogLikelihood(gp.likelihood, gp)
    with torch.no_grad():
        return -float(mll(gp(*gp.train_inputs), gp.train_targets))


def same_data_check(spec: RunSpec, frame: Any, final: FieldMap) -> SameData:
    """Feed the run's measurements to a :class:`BoTorchLoopMap`, fit it once, compare."""
    sim = build(spec)
    ref = BoTorchLoopMap(sim.setup.workspace.bounds, sim.candidates, sim.setup.model)
    xy = torch.tensor(frame[["x", "y"]].to_numpy(), dtype=torch.float64)
    for x, value in zip(xy, frame["value"], strict=True):
        ref.add(x, float(value))
    ref.refit()
    fast, slow = final.predict(), ref.predict()
    fast_hp, slow_hp = final.hyperparameters(), ref.hyperparameters()
    # Back to the model's units: the raw figures over the cube side and Standardize's std^2.
    y_var = slow_hp.noise / ref.hp.noise
    fast_unit = fast_hp.to_model_units(ref.extent, y_var)
    data = (xy, torch.tensor(frame["value"].to_numpy()).unsqueeze(-1), ref.bounds, ref.settings)
    y_mean, y_std = float(frame["value"].mean()), float(frame["value"].std())
    return SameData(
        adaptsamp_rmse=rmse(fast.mean, sim.truth),
        botorch_rmse=rmse(slow.mean, sim.truth),
        max_mean_diff=float((fast.mean - slow.mean).abs().max()),
        adaptsamp_lengthscale=fast_hp.lengthscale,
        botorch_lengthscale=slow_hp.lengthscale,
        adaptsamp_loss=_map_loss(data, fast_unit, 0.0),
        botorch_loss=_map_loss(data, ref.hp, ref.mean_constant),
        botorch_mean_constant=y_mean + y_std * ref.mean_constant,
        data_mean=y_mean,
    )


@dataclass
class PathCheck:
    """Where adaptsamp's run and the BoTorch loop's run of one seed part, and why.

    Both runs share the walk and the measurement noise, so their paths are
    identical until one picks a different target. The losses are the MAP loss
    per datum (lower is better) of each one's hyperparameters on the samples
    both had when they chose differently.
    """

    seed: int
    diverged_at: int | None  # 1-based sample after which the targets differed
    adaptsamp_loss: float | None = None
    botorch_loss: float | None = None


def path_check(spec: RunSpec, fast: Any, slow: Any) -> PathCheck:
    """Compare the two runs' paths; at the first difference, compare their fits."""
    xy_fast, xy_slow = fast[["x", "y"]].to_numpy(), slow[["x", "y"]].to_numpy()
    n = min(len(xy_fast), len(xy_slow))
    differs = (xy_fast[:n] != xy_slow[:n]).any(axis=1)
    if not differs.any() and len(fast) == len(slow):
        return PathCheck(spec.seed, None)
    k = int(differs.argmax()) if differs.any() else n  # rows 0..k-1 are shared
    sim = build(spec)
    shared = GPMap(sim.setup.workspace.bounds, sim.candidates, sim.setup.model)
    for x, value in zip(torch.tensor(xy_fast[:k]), fast["value"][:k], strict=True):
        shared.add(x, float(value))
    data = shared.standardized()
    losses = []
    for frame in (fast, slow):
        row = frame.iloc[k - 1]
        raw = Hyperparameters(row.lengthscale, row.outputscale, row.noise)
        hp = raw.to_model_units(shared.extent, data.y_std**2)
        value, _ = log_posterior_density(hp, data, sim.setup.model.use_priors)
        losses.append(float(-value / data.num_observations))
    return PathCheck(spec.seed, k, losses[0], losses[1])


def warm_up() -> None:
    """One tiny run per implementation, so lazy imports and first calls are not timed."""
    (spec,) = kind_runs("RW-MaxVar", 1, battery=WARM_UP_BATTERY)
    for factory in IMPLEMENTATIONS.values():
        execute(spec, factory)


# Memory ------------------------------------------------------------------------
def _rss_bytes() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


class PeakRSS:
    """Samples the current resident set size every millisecond while in the block."""

    def __init__(self) -> None:
        self.baseline = self.peak = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._poll, daemon=True)

    def _poll(self) -> None:
        while not self._stop.wait(1e-3):
            self.peak = max(self.peak, _rss_bytes())

    def __enter__(self) -> PeakRSS:
        self.baseline = self.peak = _rss_bytes()
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()
        self.peak = max(self.peak, _rss_bytes())

    @property
    def growth_mib(self) -> float:
        """Peak RSS above the RSS at entry, in MiB."""
        return (self.peak - self.baseline) / 2**20


def memory_probe(kind: str, impl: str, battery: float | None) -> float:
    """Peak-RSS growth (MiB) over the first seed's run, in this (fresh) process."""
    pin_threads()
    factory = IMPLEMENTATIONS[impl]
    (warm,) = kind_runs(kind, 1, battery=WARM_UP_BATTERY)
    execute(warm, factory)
    spec = kind_runs(kind, 1, battery)[0]
    gc.collect()
    with PeakRSS() as probe:
        execute(spec, factory)
    return probe.growth_mib


def measure_memory(kinds: list[str], battery: float | None) -> dict[tuple[str, str], float]:
    """Run every (kind, implementation) probe in its own spawned process."""
    tasks = [(k, i) for k in kinds for i in IMPLEMENTATIONS]
    workers = max(1, min(len(tasks), os.cpu_count() or 1))
    out: dict[tuple[str, str], float] = {}
    with ProcessPoolExecutor(workers, mp_context=get_context("spawn"), max_tasks_per_child=1) as ex:
        futures = {t: ex.submit(memory_probe, *t, battery) for t in tasks}
        for task, future in futures.items():
            out[task] = future.result()
    return out


# Summary -----------------------------------------------------------------------
@dataclass
class ImplSummary:
    """One implementation on one kind, over the seeds."""

    median_ms: float
    median_cpu_ms: float
    mean_ms: float
    mean_samples: float
    final_rmse: float
    final_variance: float
    failed_fits: int
    peak_rss_mib: float | None
    runs: list[RunResult] = field(default_factory=list)


def summarise(runs: list[RunResult]) -> ImplSummary:
    """Pool the per-sample times over seeds; average the final metrics over seeds."""
    return ImplSummary(
        median_ms=statistics.median(t for r in runs for t in r.sample_ms),
        median_cpu_ms=statistics.median(t for r in runs for t in r.sample_cpu_ms),
        mean_ms=1e3 * sum(r.wall_s for r in runs) / sum(r.samples for r in runs),
        mean_samples=statistics.fmean(r.samples for r in runs),
        final_rmse=statistics.fmean(r.final_rmse for r in runs),
        final_variance=statistics.fmean(r.final_variance for r in runs),
        failed_fits=sum(r.failed_fits for r in runs),
        peak_rss_mib=None,
        runs=runs,
    )


@dataclass
class KindResult:
    """Every implementation on one run kind, and the same-data check of each seed."""

    impls: dict[str, ImplSummary]
    same_data: list[SameData]
    paths: list[PathCheck] = field(default_factory=list)

    def ratio(self, impl: str, cpu: bool = False) -> float:
        """Median time per sample of ``impl`` over adaptsamp's."""
        key = "median_cpu_ms" if cpu else "median_ms"
        return getattr(self.impls[impl], key) / getattr(self.impls["adaptsamp"], key)


def print_kind(kind: str, seeds: int, battery: float | None, res: KindResult) -> None:
    scenario, variant, _ = KINDS[kind]
    bat = "the study's battery" if battery is None else f"battery {battery:g} s"
    print(f"\n== {kind}: {scenario} with {variant}, source (4, 7), {seeds} seed(s), {bat} ==")
    print(
        f"{'implementation':<14} {'median ms/sample':>16} {'(CPU ms)':>9} {'mean ms/sample':>14} "
        f"{'samples':>8} {'final RMSE':>10} {'final var':>10} {'failed fits':>11} "
        f"{'peak RSS +MiB':>13}"
    )
    for impl, s in res.impls.items():
        mem = "-" if s.peak_rss_mib is None else f"{s.peak_rss_mib:.1f}"
        print(
            f"{LABELS[impl]:<14} {s.median_ms:>16.2f} {s.median_cpu_ms:>9.2f} {s.mean_ms:>14.2f} "
            f"{s.mean_samples:>8.1f} {s.final_rmse:>10.4f} {s.final_variance:>10.4f} "
            f"{s.failed_fits:>11d} {mem:>13}"
        )
    ratios = ", ".join(
        f"{i}/adaptsamp = {res.ratio(i):.1f}x (CPU {res.ratio(i, cpu=True):.1f}x)" for i in TARGETS
    )
    print(f"ratios (median per sample): {ratios}")
    sd = res.same_data
    fast = statistics.fmean(d.adaptsamp_rmse for d in sd)
    slow = statistics.fmean(d.botorch_rmse for d in sd)
    print(
        f"same data (adaptsamp's samples, one fresh BoTorch fit, mean over seeds):\n"
        f"  final RMSE {fast:.4f} vs {slow:.4f} ({100 * (fast - slow) / slow:+.1f}%), "
        f"max |mean diff| {max(d.max_mean_diff for d in sd):.3g}, lengthscale "
        f"{statistics.fmean(d.adaptsamp_lengthscale for d in sd):.2f} m vs "
        f"{statistics.fmean(d.botorch_lengthscale for d in sd):.2f} m,\n"
        f"  MAP loss per datum (lower is better) "
        f"{statistics.fmean(d.adaptsamp_loss for d in sd):.4f} vs "
        f"{statistics.fmean(d.botorch_loss for d in sd):.4f}; adaptsamp's optimum is "
        f"lower in {sum(d.adaptsamp_loss < d.botorch_loss for d in sd)}/{len(sd)} seeds,\n"
        f"  prior mean: BoTorch's learned ConstantMean "
        f"{statistics.fmean(d.botorch_mean_constant for d in sd):.2f} vs the data mean "
        f"{statistics.fmean(d.data_mean for d in sd):.2f} that adaptsamp's GP reverts to"
    )
    print_paths(res.paths)


def print_paths(paths: list[PathCheck]) -> None:
    """Which seeds' paths stay identical to the BoTorch loop's, and the fits where they part."""
    same = sum(p.diverged_at is None for p in paths)
    print(
        f"paths vs the botorch loop (same walk, same noise): identical in {same}/{len(paths)} seeds"
    )
    for i, p in enumerate(paths):
        if p.diverged_at is None or p.adaptsamp_loss is None or p.botorch_loss is None:
            continue
        gap = p.botorch_loss - p.adaptsamp_loss
        why = (
            "same optimum: a near-tie of the acquisition"
            if abs(gap) < SAME_OPTIMUM
            else ("botorch's fit is the worse optimum" if gap > 0 else "adaptsamp's fit is worse")
        )
        print(
            f"  seed #{i + 1}: parted after sample {p.diverged_at}; MAP loss per datum there "
            f"adaptsamp {p.adaptsamp_loss:.4f} vs botorch {p.botorch_loss:.4f} ({why})"
        )


def check_targets(results: dict[str, KindResult]) -> list[dict[str, Any]]:
    """The issue's targets on every single-robot kind: speed ratios and RMSE agreement."""
    checks = []
    for kind, res in results.items():
        if not KINDS[kind][2]:
            continue
        for impl, target in TARGETS.items():
            ratio = res.ratio(impl)
            checks.append(
                {
                    "kind": kind,
                    "target": f"{impl}/adaptsamp per sample >= {target:g}x",
                    "value": f"{ratio:.1f}x",
                    "met": ratio >= target,
                }
            )
        # The whole run per sample (set-up, openings and records included) against the
        # scikit-learn loop's median fit-and-predict per sample.
        whole = res.impls["sklearn"].median_ms / res.impls["adaptsamp"].mean_ms
        checks.append(
            {
                "kind": kind,
                "target": f"sklearn median / adaptsamp whole run >= {TARGETS['sklearn']:g}x",
                "value": f"{res.impls['sklearn'].median_ms:.2f} / "
                f"{res.impls['adaptsamp'].mean_ms:.2f} ms = {whole:.1f}x",
                "met": whole >= TARGETS["sklearn"],
            }
        )
        fast, ref = res.impls["adaptsamp"].final_rmse, res.impls["botorch"].final_rmse
        rel = (fast - ref) / ref
        checks.append(
            {
                "kind": kind,
                "target": f"mean final RMSE within {100 * RMSE_TOLERANCE:g}% of botorch loop",
                "value": f"{fast:.4f} vs {ref:.4f} ({100 * rel:+.1f}%)",
                "met": abs(rel) <= RMSE_TOLERANCE,
            }
        )
        parted = [p for p in res.paths if p.diverged_at is not None and p.botorch_loss is not None]
        worse = int(sum(p.adaptsamp_loss - p.botorch_loss > SAME_OPTIMUM for p in parted))  # type: ignore[operator]
        checks.append(
            {
                "kind": kind,
                "target": "(diagnostic) where paths part, adaptsamp's fit no worse",
                "value": f"{len(parted) - worse}/{len(parted)} parted seeds",
                "met": worse == 0,
            }
        )
    return checks


def print_targets(checks: list[dict[str, Any]]) -> None:
    print("\n== Targets (single-robot runs; speed on median wall ms/sample) ==")
    if not checks:
        print("(no single-robot kind was run)")
    for c in checks:
        verdict = "MET" if c["met"] else "NOT MET"
        print(f"{c['kind']:<14} {c['target']:<52} {c['value']:<28} {verdict}")


def run_quick(path: Path) -> dict[str, Any]:
    """Wall time of a whole study, every run in this process, one after another."""
    runs = expand(load_study(path))
    start = time.perf_counter()
    samples = sum(len(execute(spec)) for spec in runs)
    wall = time.perf_counter() - start
    return {"config": str(path), "runs": len(runs), "samples": samples, "wall_s": wall}


def print_quick(q: dict[str, Any]) -> None:
    print(f"\n== Study wall time: {q['config']} ==")
    print("mode: in-process, sequential (adaptsamp.study: load_study, expand, execute), 1 thread")
    print(
        f"runs: {q['runs']}, samples: {q['samples']}, wall: {q['wall_s']:.1f} s "
        f"({q['wall_s'] / max(q['runs'], 1):.2f} s per run)"
    )


# Main ----------------------------------------------------------------------------
def pin_threads() -> None:
    """One torch thread and one BLAS thread, for the whole process."""
    torch.set_num_threads(1)
    threadpool_limits(1)


def environment() -> dict[str, Any]:
    """What the figures were measured on."""
    return {
        "python": platform.python_version(),
        "torch": torch.__version__,
        "botorch": botorch.__version__,
        "sklearn": sklearn.__version__,
        "machine": platform.processor() or platform.machine(),
        "cpus": os.cpu_count(),
        "torch_threads": torch.get_num_threads(),
        "load_average_at_start": _load(),
    }


def _load() -> str:
    # Other processes on the machine slow the wall-clock figures; say how busy it was.
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=5, help="trials per run kind (default 5)")
    p.add_argument(
        "--battery", type=float, default=None, help="battery in s for every robot (shrinks runs)"
    )
    p.add_argument(
        "--kinds",
        default=",".join(KINDS),
        help=f"comma-separated run kinds (default all: {','.join(KINDS)})",
    )
    p.add_argument("--skip-quick", action="store_true", help="skip the quick-study wall time")
    p.add_argument("--quick-config", type=Path, default=ROOT / "configs" / "quick.yaml")
    p.add_argument("--skip-memory", action="store_true", help="skip the peak-memory probes")
    p.add_argument("--json", type=Path, default=None, help="write every figure to this file")
    args = p.parse_args(argv)
    args.kinds = [k.strip() for k in args.kinds.split(",") if k.strip()]
    unknown = [k for k in args.kinds if k not in KINDS]
    if unknown:
        p.error(f"unknown kind(s) {', '.join(unknown)}; known: {', '.join(KINDS)}")
    if args.seeds < 1:
        p.error("--seeds must be at least 1")
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    pin_threads()
    env = environment()
    print("adaptsamp engine benchmark (issue 5)")
    print(", ".join(f"{k} {v}" for k, v in env.items()))
    print("BLAS threads pinned to 1 (threadpoolctl); faithful setting: refit after every sample")
    print("ms/sample: wall (and CPU) time from one measurement to the next, pooled over seeds;")
    print("  mean ms/sample: run wall time (setup included) / samples")
    print("peak RSS +MiB: peak resident set above the pre-run one (/proc/self/statm every 1 ms),")
    print("  over the first seed's run, in a fresh spawned process after a warm-up run")
    warm_up()

    results: dict[str, KindResult] = {}
    for kind in args.kinds:
        per_impl: dict[str, list[RunResult]] = {i: [] for i in IMPLEMENTATIONS}
        same: list[SameData] = []
        paths: list[PathCheck] = []
        for spec in kind_runs(kind, args.seeds, args.battery):
            # Implementations take turns seed by seed, so drifts in machine state hit all.
            frames = {}
            for impl, factory in IMPLEMENTATIONS.items():
                result, frames[impl], final = timed_run(spec, factory)
                per_impl[impl].append(result)
                if impl == "adaptsamp":
                    same.append(same_data_check(spec, frames[impl], final))
            paths.append(path_check(spec, frames["adaptsamp"], frames["botorch"]))
        results[kind] = KindResult({i: summarise(r) for i, r in per_impl.items()}, same, paths)

    if not args.skip_memory:
        for (kind, impl), mib in measure_memory(args.kinds, args.battery).items():
            results[kind].impls[impl].peak_rss_mib = mib

    for kind, res in results.items():
        print_kind(kind, args.seeds, args.battery, res)
    checks = check_targets(results)
    print_targets(checks)

    print(f"\nload average at the end of the engine comparison: {_load()}")
    quick = None
    if not args.skip_quick:
        quick = run_quick(args.quick_config)
        print_quick(quick)

    if args.json is not None:
        payload = {
            "environment": env,
            "settings": {
                "seeds": args.seeds,
                "battery": args.battery,
                "kinds": args.kinds,
                "source": SOURCE,
                "study_seed": STUDY_SEED,
                "memory": "peak RSS above pre-run RSS over one run (first seed), spawned process",
            },
            "results": {
                kind: {
                    "implementations": {
                        impl: asdict(s)
                        | {"ratio": res.ratio(impl), "cpu_ratio": res.ratio(impl, True)}
                        for impl, s in res.impls.items()
                    },
                    "same_data": [asdict(d) for d in res.same_data],
                    "paths": [asdict(p) for p in res.paths],
                }
                for kind, res in results.items()
            },
            "targets": checks,
            "quick": quick,
        }
        args.json.write_text(json.dumps(payload, indent=2))
        print(f"\nfigures written to {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
