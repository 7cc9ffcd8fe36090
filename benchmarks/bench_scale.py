"""Benchmark: the map's cost per sample as samples (n) and candidates (c) grow, and its quality.

Three ways to keep a map, fed the same stream of measurements:

- ``exact refit``: the fast backend re-learning its hyperparameters after every
  sample (the reference study's setting; O(n^3) a fit, O(c n^2) a posterior);
- ``exact incremental``: the fast backend re-learning every ``--refit-every``
  samples (and on a surprising measurement), its factor and the candidates'
  posterior updated by rank-one steps in between (O(n^2 + c n) a sample);
- ``sparse``: the sparse backend on ``--inducing`` inducing points, its
  hyperparameters learned as ``--learn`` says (``configs/large.yaml``'s
  choice, the collapsed bound, by default), on the same schedule (O(M^2 + M cx
  + ny c) a sample between fits; a bound evaluation O(M^3 + M^2 u_y)).

The stream is a seeded sequence of uniformly drawn candidates (replicates
included) measured on the Wi-Fi field with its noise, over a square area at
1 m spacing (``--sides``: c = (side + 1)^2 candidates). A sample's cost is the
wall time of ``add``, ``refit`` and ``predict`` over the candidates. The
incremental and sparse maps take the whole stream sample by sample; the cost
quoted at ``n`` is the mean over the ``--window`` samples up to ``n`` (their
scheduled refits included) and its median. Refitted every sample, a long
stream is out of reach, so the exact map is measured at each checkpoint
alone: fed ``n - 3`` samples, fitted once (untimed), then timed over three
samples. Map RMSE is against the true field over the candidates; each map's
ratio is to the exact-refit map's on the same samples.

Then ``configs/large.yaml``'s MaxVar run end to end (five robots, 10,201
candidates, the auto backend): ms per sample (from one measurement reaching
the map to the next, records and acquisitions included) at samples 2,500 to
3,000, the whole run's wall time, its peak resident memory (sampled every
millisecond, above the level before the run) and its final map RMSE against
an exact map re-learned on exactly the run's samples.

Run as ``python benchmarks/bench_scale.py`` (``--help`` for options); it
writes a PNG of the curves (``--png``) and every figure as JSON (``--json``).
"""

from __future__ import annotations

import argparse
import gc
import json
import platform
import statistics
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, get_args

import matplotlib
import torch
from threadpoolctl import threadpool_limits
from torch import Tensor

from adaptsamp.metrics import rmse
from adaptsamp.models import FieldMap, GPMap, ModelSettings, SparseGPMap
from adaptsamp.models.sparse.sparse_map import Learning
from adaptsamp.runs import model_setup
from adaptsamp.study import build, execute, expand, load_study, parse_study

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_engine import PeakRSS, TimedMap  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.ticker import NullFormatter  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
SEED = 2026
SOURCE_FRACTION = (0.3, 0.6)  # where the source sits, as a fraction of each side
#: Targets of the large run (ms per sample at its end, whole run, peak memory, RMSE ratio).
TARGETS = {"end_ms": 20.0, "wall_s": 120.0, "peak_gib": 2.0, "rmse_ratio": 1.03}
METHODS = ("exact refit", "exact incremental", "sparse")


# The stream ---------------------------------------------------------------------
@dataclass
class Stream:
    """A seeded measurement stream over a square area, and what a map needs to take it."""

    side: int
    bounds: torch.Tensor
    candidates: torch.Tensor
    truth: torch.Tensor
    points: torch.Tensor
    values: list[float]


def make_stream(side: int, samples: int) -> Stream:
    """``samples`` measurements at uniformly drawn candidates of a ``side`` x ``side`` m area."""
    source = [round(side * SOURCE_FRACTION[0]), round(side * SOURCE_FRACTION[1])]
    cfg = {
        "name": "scale",
        "seed": SEED,
        "workspace": {"x": [0, side], "y": [0, side], "spacing": 1},
        "field": {"name": "wifi", "path_loss_exponent": 3, "log_base": "e"},
        "sweep": {"scenarios": ["RW"], "variants": ["MaxVar"], "sources": [source]},
    }
    sim = build(expand(parse_study(cfg))[0])
    gen = torch.Generator().manual_seed(SEED)
    index = torch.randint(sim.candidates.shape[0], (samples,), generator=gen)
    points = sim.candidates[index]
    values = [float(sim.setup.field(p, generator=gen)) for p in points]
    return Stream(side, sim.setup.workspace.bounds, sim.candidates, sim.truth, points, values)


def make_map(
    method: str, stream: Stream, refit_every: int, inducing: int, learn: Learning = "bound"
) -> FieldMap:
    """A map of ``method`` over the stream's candidates."""
    if method == "exact refit":
        return GPMap(stream.bounds, stream.candidates, ModelSettings())
    settings = ModelSettings(refit_every=refit_every, surprise_residual=4.0)
    if method == "exact incremental":
        return GPMap(stream.bounds, stream.candidates, settings)
    return SparseGPMap(stream.bounds, stream.candidates, settings, inducing=inducing, learn=learn)


def step(m: FieldMap, x: torch.Tensor, y: float) -> float:
    """One sample: add, refit, predict; its wall time in ms."""
    start = time.perf_counter()
    m.add(x, y)
    m.refit()
    m.predict()
    return 1e3 * (time.perf_counter() - start)


@dataclass
class Point:
    """One method at one (c, n): cost per sample and map quality."""

    method: str
    candidates: int
    samples: int
    mean_ms: float
    median_ms: float
    rmse: float
    rmse_ratio: float | None = None  # over the exact-refit map's on the same samples


def exact_refit_point(stream: Stream, n: int, timed: int = 3) -> tuple[Point, torch.Tensor]:
    """The exact map refitted every sample, measured over the ``timed`` samples up to ``n``."""
    m = make_map("exact refit", stream, 1, 0)
    for x, y in zip(stream.points[: n - timed], stream.values[: n - timed], strict=True):
        m.add(x, y)
    m.refit()
    m.predict()
    times = [
        step(m, x, y)
        for x, y in zip(stream.points[n - timed : n], stream.values[n - timed : n], strict=True)
    ]
    mean = m.predict().mean
    c = stream.candidates.shape[0]
    point = Point(
        "exact refit",
        c,
        n,
        statistics.fmean(times),
        statistics.median(times),
        rmse(mean, stream.truth),
        1.0,
    )
    return point, mean


def streamed_points(
    method: str,
    stream: Stream,
    checkpoints: list[int],
    window: int,
    refit_every: int,
    inducing: int,
    learn: Learning,
) -> list[Point]:
    """``method`` fed the whole stream sample by sample; one point per checkpoint."""
    m = make_map(method, stream, refit_every, inducing, learn)
    times: list[float] = []
    out = []
    for i, (x, y) in enumerate(zip(stream.points, stream.values, strict=True), start=1):
        times.append(step(m, x, y))
        if i in checkpoints:
            recent = times[-window:]
            out.append(
                Point(
                    method,
                    stream.candidates.shape[0],
                    i,
                    statistics.fmean(recent),
                    statistics.median(recent),
                    rmse(m.predict().mean, stream.truth),
                )
            )
        if i >= checkpoints[-1]:
            break
    return out


def curves(args: argparse.Namespace) -> list[Point]:
    """Every method at every checkpoint of every area."""
    points: list[Point] = []
    for side in args.sides:
        stream = make_stream(side, max(args.checkpoints))
        c = stream.candidates.shape[0]
        exact: dict[int, Point] = {}
        for n in args.checkpoints:
            if n <= args.exact_max:
                exact[n], _ = exact_refit_point(stream, n)
                points.append(exact[n])
                print(f"  c={c:>6,} n={n:>5} exact refit  {exact[n].mean_ms:9.1f} ms", flush=True)
        for method in METHODS[1:]:
            limit = args.incremental_max if method == "exact incremental" else None
            marks = [n for n in args.checkpoints if limit is None or n <= limit]
            for p in streamed_points(
                method, stream, marks, args.window, args.refit_every, args.inducing, args.learn
            ):
                if p.samples in exact:
                    p.rmse_ratio = p.rmse / exact[p.samples].rmse
                points.append(p)
                print(f"  c={c:>6,} n={p.samples:>5} {method:<18} {p.mean_ms:9.1f} ms", flush=True)
    return points


# The large run -------------------------------------------------------------------
@dataclass
class LargeRun:
    """``configs/large.yaml``'s MaxVar run, timed."""

    samples: int
    candidates: int
    wall_s: float
    end_median_ms: float
    end_mean_ms: float
    overall_ms: float
    peak_gib: float
    switched_at: int | None
    final_rmse: float
    exact_rmse: float
    rmse_ratio: float
    exact_s: float
    end_window: tuple[int, int] = (2500, 3000)
    sample_ms: list[float] = field(default_factory=list, repr=False)


def exact_on(spec: Any, frame: Any) -> tuple[float, float]:
    """An exact map re-learned on exactly a run's samples -> its map RMSE and the seconds taken.

    Its hyperparameters are re-learned along the way (warm starts) at doubling
    sample counts, as a map refitted every sample would have them at the end.
    """
    sim = build(spec)
    m = GPMap(sim.setup.workspace.bounds, sim.candidates, ModelSettings())
    xy = torch.tensor(frame[["x", "y"]].to_numpy(), dtype=torch.float64)
    start, stop = time.perf_counter(), 50
    for i, (x, value) in enumerate(zip(xy, frame["value"], strict=True), start=1):
        m.add(x, float(value))
        if i == stop or i == len(frame):
            m.refit()
            stop *= 2
    value = rmse(m.predict().mean, sim.truth)
    return value, time.perf_counter() - start


def large_run(config: Path, variant: str, battery: float | None) -> LargeRun:
    """Run ``config``'s ``variant`` run with every sample timed and memory sampled."""
    overrides = [f"sweep.variants=[{variant}]"]
    if battery is not None:
        overrides.append(f"scenarios.DVP.team.battery_s={battery:g}")
    (spec,) = expand(load_study(config, overrides))
    stamps: list[tuple[float, float]] = []
    maps: list[FieldMap] = []
    sizes: list[int] = []
    _, configured = model_setup(spec.model)

    def timed_factory(*, bounds: Tensor, candidates: Tensor, settings: ModelSettings) -> FieldMap:
        maps.append(configured(bounds=bounds, candidates=candidates, settings=settings))
        sizes.append(candidates.shape[0])
        return TimedMap(maps[-1], stamps)

    gc.collect()
    with PeakRSS() as probe:
        start = time.perf_counter()
        frame = execute(spec, timed_factory)
        end = time.perf_counter()
    stamps.append((end, time.process_time()))
    inner, candidates = maps[-1], sizes[-1]
    ms = [1e3 * (b[0] - a[0]) for a, b in zip(stamps[:-1], stamps[1:], strict=True)]
    lo, hi = 2500, min(3000, len(ms))
    if hi - lo < 50:  # a shorter run (a smaller battery): its last sixth
        lo = len(ms) - max(1, len(ms) // 6)
        hi = len(ms)
    end_ms = ms[lo:hi]
    exact_rmse, exact_s = exact_on(spec, frame)
    final = float(frame["rmse"].iloc[-1])
    return LargeRun(
        samples=len(frame),
        candidates=candidates,
        wall_s=end - start,
        end_median_ms=statistics.median(end_ms),
        end_mean_ms=statistics.fmean(end_ms),
        overall_ms=1e3 * (end - start) / len(frame),
        peak_gib=probe.growth_mib / 1024,
        switched_at=getattr(inner, "switched_at", None),
        final_rmse=final,
        exact_rmse=exact_rmse,
        rmse_ratio=final / exact_rmse,
        exact_s=exact_s,
        end_window=(lo + 1, hi),
        sample_ms=ms,
    )


# Output ---------------------------------------------------------------------------
def print_curves(points: list[Point]) -> None:
    print("\n== ms per sample against n (samples) and c (candidates) ==")
    print(
        f"{'c':>7} {'n':>6} {'method':<18} {'mean ms':>9} {'median ms':>10} "
        f"{'map RMSE':>9} {'vs exact':>9}"
    )
    for p in points:
        ratio = "-" if p.rmse_ratio is None else f"{p.rmse_ratio:.3f}"
        print(
            f"{p.candidates:>7,} {p.samples:>6} {p.method:<18} {p.mean_ms:>9.1f} "
            f"{p.median_ms:>10.1f} {p.rmse:>9.3f} {ratio:>9}"
        )
    by = {(p.method, p.candidates, p.samples): p for p in points}
    print("\nratios (mean ms per sample, exact refit over each):")
    for (method, c, n), p in by.items():
        ref = by.get(("exact refit", c, n))
        if method != "exact refit" and ref is not None:
            print(f"  c={c:>6,} n={n:>5} {method:<18} {ref.mean_ms / p.mean_ms:7.1f}x")


def print_large(run: LargeRun) -> None:
    lo, hi = run.end_window
    head = f"{run.samples:,} samples, {run.candidates:,} candidates"
    print(f"\n== configs/large.yaml, MaxVar: {head} ==")
    print(f"map turned sparse at sample {run.switched_at}")
    verdict = {True: "ok", False: "MISSED"}
    rows = [
        (f"median ms/sample, samples {lo}-{hi}", run.end_median_ms, TARGETS["end_ms"], "<="),
        (f"mean ms/sample, samples {lo}-{hi}", run.end_mean_ms, TARGETS["end_ms"], "<="),
        ("whole run (s)", run.wall_s, TARGETS["wall_s"], "<="),
        ("peak memory above start (GiB)", run.peak_gib, TARGETS["peak_gib"], "<"),
        ("final map RMSE / exact re-learned", run.rmse_ratio, TARGETS["rmse_ratio"], "<="),
    ]
    for label, value, target, op in rows:
        ok = value <= target if op == "<=" else value < target
        print(f"  {label:<40} {value:>9.3f}  target {op} {target:g}  {verdict[ok]}")
    print(
        f"  whole run / samples: {run.overall_ms:.1f} ms; final RMSE {run.final_rmse:.3f} "
        f"vs exact {run.exact_rmse:.3f} (exact map: {run.exact_s:.0f} s)"
    )


def plot(points: list[Point], run: LargeRun | None, path: Path) -> None:
    """Log-log ms per sample against n, one panel per c; the large run's trace beside."""
    sizes = sorted({p.candidates for p in points})
    panels = len(sizes) + (run is not None)
    fig, axes = plt.subplots(1, panels, figsize=(4.2 * panels, 3.6), squeeze=False)
    for ax, c in zip(axes[0], sizes, strict=False):
        for method in METHODS:
            ps = [p for p in points if p.candidates == c and p.method == method]
            if ps:
                ax.plot([p.samples for p in ps], [p.mean_ms for p in ps], "o-", label=method)
        ax.set(xscale="log", yscale="log", xlabel="samples n", ylabel="ms per sample")
        marks = sorted({p.samples for p in points if p.candidates == c})
        ax.xaxis.set_minor_formatter(NullFormatter())  # the checkpoints' own labels only
        ax.set_xticks(marks, [f"{n:,}" for n in marks])
        ax.set_title(f"c = {c:,} candidates")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    if run is not None:
        ax = axes[0][-1]
        ax.plot(range(1, len(run.sample_ms) + 1), run.sample_ms, lw=0.4, alpha=0.6)
        ax.axhline(TARGETS["end_ms"], color="k", ls="--", lw=0.8, label="20 ms target")
        if run.switched_at is not None:
            ax.axvline(run.switched_at, color="r", lw=0.8, label="exact -> sparse")
        ax.set(yscale="log", xlabel="sample", ylabel="ms per sample")
        ax.set_title(f"large.yaml MaxVar ({run.candidates:,} candidates)")
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--sides", type=int, nargs="+", default=[30, 100], help="area sides in m")
    p.add_argument(
        "--checkpoints",
        type=int,
        nargs="+",
        default=[250, 500, 1000, 2000, 3000],
        help="sample counts n to measure at",
    )
    p.add_argument("--exact-max", type=int, default=1000, help="largest n refitted every sample")
    p.add_argument(
        "--incremental-max", type=int, default=2000, help="largest n of the exact incremental map"
    )
    p.add_argument("--window", type=int, default=100, help="samples averaged up to a checkpoint")
    p.add_argument("--refit-every", type=int, default=100)
    p.add_argument("--inducing", type=int, default=900)
    p.add_argument("--learn", choices=get_args(Learning), default="bound")
    p.add_argument("--large-config", type=Path, default=ROOT / "configs" / "large.yaml")
    p.add_argument("--large-battery", type=float, default=None, help="battery_s of the large run")
    p.add_argument("--skip-curves", action="store_true")
    p.add_argument("--skip-large", action="store_true")
    p.add_argument("--png", type=Path, default=ROOT / "docs" / "bench_scale.png")
    p.add_argument("--json", type=Path, default=None, help="write every figure to this file")
    args = p.parse_args(argv)
    args.checkpoints = sorted(args.checkpoints)
    print(f"python {platform.python_version()}, torch {torch.__version__}, one thread")
    figures: dict[str, Any] = {}
    points: list[Point] = []
    run = None
    with threadpool_limits(1):
        torch.set_num_threads(1)
        if not args.skip_curves:
            points = curves(args)
            print_curves(points)
            figures["curves"] = [asdict(q) for q in points]
        if not args.skip_large:
            run = large_run(args.large_config, "MaxVar", args.large_battery)
            print_large(run)
            figures["large"] = asdict(run)
    if points or run is not None:
        args.png.parent.mkdir(parents=True, exist_ok=True)
        plot(points, run, args.png)
        print(f"\nwrote {args.png}")
    if args.json is not None:
        args.json.write_text(json.dumps(figures, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
