"""Benchmark: reading a large study config, libyaml's parser against the pure-Python one.

The config is the sweep of ``--variants`` labelled UCB variants (2,000 by default:
about 86 kB of YAML), written to a file. Each way of reading it is timed
``--repeats`` times and its median printed, all in one process:

- ``before``: what the loader did before it used libyaml, with PyYAML's own
  classes: the pure-Python parser's pass over the events (the checks), then
  PyYAML's pure-Python safe loader reading the text again;
- ``pure``: the loader's one pass on the pure-Python parser (what it does where
  PyYAML has no libyaml);
- ``libyaml``: the loader's one pass on libyaml's parser, the default;
- ``read``: ``read_yaml`` of the file (the default, with reading the bytes), and
  ``load``: ``load_study`` (reading and validating the config), for scale.

The data of every way is checked equal. Run as ``python benchmarks/bench_loading.py``
(``--help`` for options).
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import yaml

from adaptsamp.config import yaml12
from adaptsamp.config.loading import read_yaml
from adaptsamp.study import load_study


def config_text(variants: int) -> str:
    """A study of ``variants`` UCB variants with labels, as a person would write it."""
    lines = [
        "name: bench-loading",
        "seed: 3",
        "sweep:",
        "  scenarios: [HT, RW]",
        "  trials: 1",
        "  variants:",
    ]
    lines += [f"    - {{name: UCB, beta: {1 + i / 10}, label: u{i}}}" for i in range(variants)]
    return "\n".join(lines) + "\n"


def median_s(read: Callable[[], Any], repeats: int) -> tuple[float, Any]:
    times, data = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        data = read()
        times.append(time.perf_counter() - start)
    return statistics.median(times), data


def before(text: str) -> Any:
    """The two pure-Python passes of the loader before libyaml (PyYAML's classes)."""
    parser = yaml12._PureParser(text)
    while parser.check_event():
        parser.get_event()
    return yaml.load(text, Loader=yaml.SafeLoader)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--variants", type=int, default=2000, help="variants in the sweep (2000)")
    p.add_argument("--repeats", type=int, default=5, help="reads timed per way (5)")
    p.add_argument("--json", type=Path, help="also write the figures here")
    args = p.parse_args()
    if yaml12._CParser is None:
        raise SystemExit("bench_loading: this PyYAML has no libyaml; nothing to compare")

    text = config_text(args.variants)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "large.yaml"
        path.write_text(text)
        ways: dict[str, Callable[[], Any]] = {
            "before": lambda: before(text),
            "pure": lambda: yaml12._build(yaml12._PureParser(text)),
            "libyaml": lambda: yaml12._load(text),
            "read": lambda: read_yaml(path),
            "load": lambda: load_study(path).model_dump(mode="json")["sweep"]["variants"],
        }
        timed = {name: median_s(read, args.repeats) for name, read in ways.items()}
    reference = timed["libyaml"][1]
    for name in ("before", "pure", "read"):
        assert timed[name][1] == reference, f"{name} read other data"
    assert len(timed["load"][1]) == args.variants

    figures: dict[str, Any] = {
        "variants": args.variants,
        "bytes": len(text.encode()),
        "repeats": args.repeats,
        **{f"{name}_s_median": seconds for name, (seconds, _) in timed.items()},
    }
    figures["before_over_libyaml"] = figures["before_s_median"] / figures["libyaml_s_median"]
    figures["pure_over_libyaml"] = figures["pure_s_median"] / figures["libyaml_s_median"]
    print(
        f"== Reading a config of {args.variants:,} variants ({figures['bytes']:,} bytes), "
        f"median of {args.repeats}"
    )
    for name in ways:
        print(f"{name:>8}: {figures[f'{name}_s_median'] * 1e3:9.1f} ms")
    print(f"before / libyaml = {figures['before_over_libyaml']:.1f}x")
    print(f"pure / libyaml   = {figures['pure_over_libyaml']:.1f}x")
    if args.json is not None:
        args.json.write_text(json.dumps(figures, indent=2) + "\n")


if __name__ == "__main__":
    main()
