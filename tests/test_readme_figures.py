"""The numbers the README and docs/ quote are what the commands they name produce.

Run counts, quoted on any page, are checked by expanding the configs (fast). The
plugin studies' figures (``benchmarks/plugin_figures.py`` on
``configs/acquisitions.yaml`` and ``configs/robots.yaml``, quoted in
docs/plugins.md) run the two studies, 22 runs, and are marked slow. Whole numbers
(runs, samples) must be the page's exactly. A float must lie within half a unit of
the page's last digit, plus :data:`REL_TOL` of its value: float bits differ across
CPUs and BLAS kernels, and a quoted figure is rounded.
"""

from __future__ import annotations

import importlib.util
import re
import sys
from pathlib import Path

import pytest

from adaptsamp import run_study
from adaptsamp.study import expand, load_study

ROOT = Path(__file__).resolve().parent.parent
#: Every page that may quote a config's run count.
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
#: The page that quotes the plugin studies' figures.
PLUGINS_PAGE = ROOT / "docs" / "plugins.md"
CONFIGS = ROOT / "configs"
#: Relative tolerance of a quoted float, beyond its rounding.
REL_TOL = 0.01
#: The plugin each config needs, if any.
PLUGIN = {
    "terrain": "adaptsamp_terrain",
    "plume": "adaptsamp_plume",
    "acquisitions": "adaptsamp_acquisitions",
    "robots": "adaptsamp_robots",
}


def text(page: Path = PLUGINS_PAGE) -> str:
    """``page`` with its line breaks and runs of spaces as one space."""
    return " ".join(page.read_text().split())


def quoted_run_counts() -> list[tuple[str, int]]:
    """Every ``NAME.yaml (... N runs`` of every page: the config and the count it quotes."""
    pattern = r"`?(?:configs/)?(\w+)\.yaml`? \(([^()]{0,200}?)(\d[\d,]*) runs"
    found = [match for page in PAGES for match in re.findall(pattern, text(page))]
    return list(dict.fromkeys((name, int(n.replace(",", ""))) for name, _, n in found))


def test_the_docs_quote_the_run_counts_of_their_configs():
    counts = quoted_run_counts()
    assert {name for name, _ in counts} >= {"quick", "paper", "terrain", "plume", "acquisitions"}


@pytest.mark.parametrize("name, runs", quoted_run_counts(), ids=lambda v: str(v))
def test_each_quoted_run_count_is_the_configs(name, runs):
    plugin = PLUGIN.get(name)
    if plugin is not None and importlib.util.find_spec(plugin) is None:
        pytest.skip(f"needs the plugin package {plugin} (make install installs it)")
    assert len(expand(load_study(CONFIGS / f"{name}.yaml"))) == runs


def _numbers(pattern: str) -> list[str]:
    match = re.search(pattern, text())
    assert match is not None, f"{PLUGINS_PAGE.name} no longer says {pattern!r}"
    return list(match.groups())


def _close(quoted: str, value: float) -> bool:
    decimals = len(quoted.split(".")[1]) if "." in quoted else 0
    return abs(float(quoted) - value) <= 0.5 * 10.0**-decimals + REL_TOL * abs(value)


def _figures(study: str, config: str, tmp_path_factory) -> dict[str, float]:
    for plugin in (PLUGIN[study],):
        if importlib.util.find_spec(plugin) is None:
            pytest.skip(f"needs the plugin package {plugin}")
    sys.path.insert(0, str(ROOT / "benchmarks"))
    try:
        import plugin_figures
    finally:
        sys.path.remove(str(ROOT / "benchmarks"))
    out = tmp_path_factory.mktemp(study)
    run_study(CONFIGS / config, out=out, jobs=2, progress=False)
    return plugin_figures.STUDIES[study](out)


@pytest.fixture(scope="module")
def acquisitions(tmp_path_factory):
    return _figures("acquisitions", "acquisitions.yaml", tmp_path_factory)


@pytest.fixture(scope="module")
def robots(tmp_path_factory):
    return _figures("robots", "robots.yaml", tmp_path_factory)


@pytest.mark.slow
def test_travel_cost_figures(acquisitions):
    f = acquisitions
    per_sample = _numbers(
        r"travels ([\d.]+) m per sample against Alpha0\.25's ([\d.]+) m \(RW\) and "
        r"([\d.]+) m against ([\d.]+) m \(DVP\)"
    )
    keys = ["RW travel", "RW alpha", "DVP travel", "DVP alpha"]
    for quoted, key in zip(per_sample, keys, strict=True):
        assert _close(quoted, f[f"{key} m per sample"]), (key, quoted, f[f"{key} m per sample"])
    samples = _numbers(r"more samples from the same battery \((\d+) vs (\d+), (\d+) vs (\d+)\)")
    assert [int(s) for s in samples] == [f[f"{k} samples"] for k in keys]
    assert all(f[f"{k} localised %"] == f[f"{k.split()[0]} alpha localised %"] for k in keys)
    travel, alpha = _numbers(r"mean variance ([\d.]+) vs ([\d.]+) dBm\^2 in RW")
    assert _close(travel, f["RW travel variance"]) and _close(alpha, f["RW alpha variance"])


@pytest.mark.slow
def test_batch_ucb_figures(acquisitions):
    f = acquisitions
    gaps = _numbers(
        r"is ([\d.]+) and ([\d.]+) m \(two trials\) for `qUCB` against ([\d.]+) and "
        r"([\d.]+) m for `UCB`"
    )
    keys = [f"DVP {v} trial {t} median gap m" for v in ("qUCB", "UCB") for t in (0, 1)]
    for quoted, key in zip(gaps, keys, strict=True):
        assert _close(quoted, f[key]), (key, quoted, f[key])
    rmse_q, rmse_u, var_q, var_u = _numbers(
        r"RMSE ([\d.]+) vs ([\d.]+) dBm, mean variance ([\d.]+) vs ([\d.]+) dBm\^2"
    )
    assert _close(rmse_q, f["DVP qUCB rmse"]) and _close(rmse_u, f["DVP UCB rmse"])
    assert _close(var_q, f["DVP qUCB variance"]) and _close(var_u, f["DVP UCB variance"])


@pytest.mark.slow
def test_unequal_robots_figures(robots):
    quoted = _numbers(r"take (\d+), (\d+) and (\d+) samples \(Alpha0\.5[;)]")
    assert [int(q) for q in quoted] == [robots[f"DVP Alpha0.5 robot {r} samples"] for r in range(3)]
