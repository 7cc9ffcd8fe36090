"""Hypothesis strategies of study configs for the fuzz tests: valid ones, and invalid ones
that say which key (or which place of the file) their message must name.

Valid configs are short on purpose (small workspaces, batteries of tens of seconds,
one or two trials) so that running them in the suite stays cheap; they cover every
scenario, variants with options, sources inside the workspace, teams changed in part,
openings and partitions with options, map backends and the installed plugins'
components. Invalid ones are a valid config with one thing broken, or a file that is
not a config at all.
"""

from __future__ import annotations

import copy
import re
from dataclasses import dataclass
from typing import Any

import yaml
from hypothesis import strategies as st

from adaptsamp.acquisition import VARIANTS
from adaptsamp.acquisition.standard import MAX_DRAWS, MAX_FANTASIES
from adaptsamp.config.schema import MAX_RUNS
from adaptsamp.fields import FIELDS
from adaptsamp.options import MAX_COUNT
from adaptsamp.partition import PARTITIONS
from adaptsamp.robots import MOTION_MODELS
from adaptsamp.robots.team import MAX_ROBOTS

SCENARIOS = ["HT", "RW", "FVP", "DVP"]
#: Robots of each scenario's default team (a team of another size is made of copies).
TEAM_SIZE = {"HT": 1, "RW": 1, "FVP": 3, "DVP": 3}


def installed(registry: Any, name: str) -> bool:
    """Whether a plugin's component is installed (and loads) here."""
    return name in registry and name not in registry.problems()


# Valid configs ---------------------------------------------------------------------------
def _half(lo: float, hi: float) -> st.SearchStrategy[float]:
    """Numbers on a half-metre lattice in [lo, hi] (short YAML, no rounding surprises)."""
    return st.integers(int(2 * lo), int(2 * hi)).map(lambda k: k / 2)


def _points(w: float, h: float, n: int) -> st.SearchStrategy[list[list[float]]]:
    point = st.tuples(_half(0, w), _half(0, h)).map(list)
    return st.lists(point, min_size=n, max_size=n, unique_by=tuple)


@st.composite
def variants(draw: st.DrawFn) -> list[Any]:
    """One to three variants of distinct titles, some with options."""
    choices: list[st.SearchStrategy[Any]] = [
        st.sampled_from(["MaxMean", "Alpha0.75", "Alpha0.5", "Alpha0.25", "MaxVar", "baseline"]),
        st.sampled_from(["MaxVarMaxMean", "UCB", "PosteriorStdDev"]),
        st.builds(
            lambda a, b, s: {"name": "weighted", "alpha": a, "beta": b, "scale": s},
            _half(0, 2),
            _half(0, 2),
            st.sampled_from(["raw", "minmax"]),
        ),
        st.builds(lambda b: {"name": "UCB", "beta": b}, _half(0.5, 8)),
        st.builds(lambda t: {"name": "MaxVarMaxMean", "threshold": t}, _half(0.5, 20)),
    ]
    if installed(VARIANTS, "TravelCost"):
        choices.append(
            st.builds(
                lambda inner, m, form: {
                    "name": "TravelCost",
                    "inner": inner,
                    "per_metre": m,
                    "form": form,
                },
                st.sampled_from(["MaxVar", "Alpha0.5", "UCB"]),
                _half(0, 1),
                st.sampled_from(["exponential", "ratio"]),
            )
        )
    if installed(VARIANTS, "qUCB"):
        choices.append(st.builds(lambda b: {"name": "qUCB", "beta": b, "samples": 32}, _half(1, 4)))
    picked = draw(st.lists(st.one_of(choices), min_size=1, max_size=3))
    out, seen = [], set()
    for i, v in enumerate(picked):
        title = v if isinstance(v, str) else f"{v['name']}#{i}"
        same = v if isinstance(v, str) else v["name"]
        if same in seen:  # one of each: the same variant twice (labels aside) is refused
            continue
        seen.add(same)
        if isinstance(v, dict):
            v = {**v, "label": title}
        out.append(v)
    return out


@st.composite
def _field(draw: st.DrawFn, w: float, h: float) -> tuple[dict[str, Any], bool]:
    """A field and whether its runs take the sweep's sources (Wi-Fi's access point)."""
    kinds = ["wifi"] + [n for n in ("plume", "radiation") if installed(FIELDS, n)]
    kind = draw(st.sampled_from(kinds))
    if kind == "wifi":
        options = draw(
            st.fixed_dictionaries(
                {},
                optional={
                    "path_loss_exponent": _half(0, 4),
                    "noise_variance": st.sampled_from([0.01, 0.1, 0.65, 2.0]),
                    "log_base": st.sampled_from(["e", "10"]),
                    "tx_power_dbm": _half(-30, 30),
                },
            )
        )
        return {"name": "wifi", **options}, True
    n = draw(st.integers(1, 2))
    sources = draw(_points(w, h, n))
    if kind == "plume":
        rates = draw(st.lists(_half(0.5, 3), min_size=n, max_size=n))
        return {"name": "plume", "sources": sources, "release_rates": rates}, False
    strengths = draw(st.lists(_half(10, 100), min_size=n, max_size=n))
    return {"name": "radiation", "sources": sources, "strengths": strengths}, False


@st.composite
def _team(draw: st.DrawFn, scenario: str, w: float, h: float) -> dict[str, Any]:
    """A team changed in part: a short battery always, some other keys."""
    size = TEAM_SIZE[scenario]
    if scenario in ("FVP", "DVP"):
        size = draw(st.integers(2, 3))
    team: dict[str, Any] = {"starts": draw(_points(w, h, size))}
    per_robot = st.lists(_half(10, 30), min_size=size, max_size=size)
    cost = draw(st.sampled_from(["time_budget", "time_budget", "energy", "distance_budget"]))
    if cost == "time_budget":
        # Now and then a battery that cannot pay for one measurement: a run of no sample.
        team["battery_s"] = draw(st.one_of(_half(12, 30), per_robot, st.just(0.5)))
    elif cost == "energy":
        team.update(cost="energy", capacity_j=draw(_half(60, 200)), j_per_m=1.0, j_per_sample=4.0)
    else:
        team.update(cost="distance_budget", max_m=draw(_half(10, 30)), m_per_sample=1.0)
    if draw(st.booleans()):
        team["speed"] = draw(_half(0.5, 4))
    if draw(st.booleans()):
        team["sample_time_s"] = draw(_half(1, 3))
    if installed(MOTION_MODELS, "grid") and draw(st.integers(0, 4)) == 0:
        team.update(motion="grid", speed=1.0, cell=1.0)
    return team


@st.composite
def _scenario(draw: st.DrawFn, scenario: str, w: float, h: float) -> dict[str, Any]:
    change: dict[str, Any] = {"team": draw(_team(scenario, w, h))}
    if scenario == "HT" and draw(st.booleans()):
        change["opening"] = {"rows": draw(st.integers(2, 3)), "cols": draw(st.integers(2, 3))}
    elif scenario != "HT" and draw(st.booleans()):
        change["opening"] = {"samples": draw(st.integers(1, 4)), "step": draw(_half(0.5, 3))}
    if scenario in ("FVP", "DVP") and draw(st.booleans()):
        if installed(PARTITIONS, "weighted_voronoi") and draw(st.booleans()):
            change["partition"] = {"name": "weighted_voronoi", "by": "speed"}
        else:
            change["partition"] = {"fixed": draw(st.booleans())}
    return change


@st.composite
def valid_configs(draw: st.DrawFn, max_runs: int = 4) -> dict[str, Any]:
    """A valid study of at most ``max_runs`` short runs."""
    w, h = draw(st.sampled_from([(9.0, 14.0), (4.0, 4.0), (6.0, 10.0), (12.0, 8.0), (1.0, 1.0)]))
    cfg: dict[str, Any] = {"name": "fuzz", "seed": draw(st.integers(0, 2**31))}
    if (w, h) == (1.0, 1.0):
        cfg["workspace"] = {"x": [0, w], "y": [0, h], "spacing": draw(st.sampled_from([0.25, 0.5]))}
    elif (w, h) != (9.0, 14.0) or draw(st.booleans()):
        cfg["workspace"] = {"x": [0, w], "y": [0, h], "spacing": draw(st.sampled_from([1, 2]))}
    field, takes_sources = draw(_field(w, h))
    cfg["field"] = field
    if draw(st.booleans()):
        cfg["model"] = draw(
            st.fixed_dictionaries(
                {},
                optional={
                    "priors": st.booleans(),
                    "refit_every": st.integers(1, 3),
                    "kernel": st.sampled_from(["se", "matern32", {"name": "matern", "nu": 0.5}]),
                    "backend": st.sampled_from(
                        ["fast", {"rival_margin": 0}, {"name": "botorch", "kernel": "matern52"}]
                    ),
                },
            )
        )
    if draw(st.booleans()):
        cfg["acquisition"] = {"scale": draw(st.sampled_from(["raw", "minmax"]))}
    if draw(st.booleans()):
        cfg["run"] = {"on_bad_measurement": draw(st.sampled_from(["fail", "skip"]))}
    scenarios = draw(st.lists(st.sampled_from(SCENARIOS), min_size=1, max_size=2, unique=True))
    # Changes to scenarios outside the sweep too: they are checked all the same.
    changed = draw(st.lists(st.sampled_from(SCENARIOS), max_size=2, unique=True))
    cfg["scenarios"] = {s: draw(_scenario(s, w, h)) for s in dict.fromkeys(scenarios + changed)}
    sweep: dict[str, Any] = {"scenarios": scenarios, "variants": draw(variants())}
    runs = len(scenarios) * len(sweep["variants"])
    if takes_sources:
        n = 1 if runs * 2 > max_runs else draw(st.integers(1, 2))
        sweep["sources"] = draw(_points(w, h, n))
        runs *= n
    if runs * 2 <= max_runs and draw(st.booleans()):
        sweep["trials"] = 2
    while runs > max_runs:  # keep the study short: fewer variants
        sweep["variants"].pop()
        runs = len(scenarios) * len(sweep["variants"]) * len(sweep.get("sources", [None]))
        if not sweep["variants"]:
            sweep["variants"], scenarios[:] = ["MaxMean"], scenarios[:1]
            break
    cfg["sweep"] = sweep
    return cfg


# Invalid configs -------------------------------------------------------------------------
@dataclass(frozen=True)
class Broken:
    """A config broken in one way.

    Args:
        text: The file's bytes.
        key: The key path one message must name (``scenarios.RW.team.speed``), or None
            when the problem is the file's (its messages name the file).
        why: What was broken, for the failure report.
    """

    text: bytes
    key: str | None
    why: str
    #: Other places a message may name instead (None: the file).
    also: tuple[str | None, ...] = ()

    def __repr__(self) -> str:  # hypothesis prints it when a case fails
        return f"Broken({self.why!r}, key={self.key!r}, text={self.text[:300]!r})"

    @property
    def places(self) -> tuple[str | None, ...]:
        """Every place one of the messages may name."""
        return (self.key, *self.also)


def dump(cfg: Any) -> bytes:
    return yaml.safe_dump(cfg, sort_keys=False, allow_unicode=True).encode()


def _set(cfg: dict[str, Any], path: list[Any], value: Any) -> None:
    node = cfg
    for part in path[:-1]:
        node = node[part]
    node[path[-1]] = value


def _dotted(path: list[Any]) -> str:
    text = ""
    for part in path:
        text += f"[{part}]" if isinstance(part, int) else ("." if text else "") + str(part)
    return text


NAN, INF = float("nan"), float("inf")
#: Bad values for a number that must be > 0, >= 0 or finite, by kind of number.
NOT_A_NUMBER = ["three", True, False, None, [], {}, "1:30", "yes", "0x", [1, "a"]]
NOT_FINITE = [NAN, INF, -INF]
BAD = {
    "positive": [0, 0.0, -1, -1e-9, -INF, *NOT_FINITE, *NOT_A_NUMBER],
    "nonnegative": [-1, -1e-300, *NOT_FINITE, *NOT_A_NUMBER],
    "finite": [*NOT_FINITE, *NOT_A_NUMBER],
    "positive_int": [0, -3, 1.5, 2.0, "3", NAN, INF, True, None, [], "1:30"],
    "count": [0, -3, 1.5, "3", NAN, True, None, MAX_COUNT + 1, 10**11, 10**400],
    "int": [1.5, "3", NAN, INF, True, None, [], "1:30"],
    "switch": ["yes", "no", 1, 0, "true", None, []],
    "choice": ["nope", 3, None, True, []],
    "point": [[1], [1, 2, 3], [NAN, 1], [1, INF], ["a", 1], 5, "ab", {}, None],
    "points": [[], 5, "ab", [[1]], [[NAN, 2]], [[1, 2, 3]]],
    "name": [3, None, True, [], {}, "", "NoSuchThing"],
}


#: Keys whose null is valid: not set.
OPTIONAL = {
    ("acquisition", "scale"),
    ("acquisition", "threshold"),
    ("run", "max_samples"),
    ("run", "max_time_s"),
}


def _leaves(cfg: dict[str, Any]) -> list[tuple[list[Any], str]]:
    """The keys of a valid config that take a checked value, with the kind of value."""
    leaves: list[tuple[list[Any], str]] = [
        (["seed"], "int"),
        (["sweep", "trials"], "positive_int"),
        (["sweep", "scenarios"], "points"),
        (["workspace", "spacing"], "positive"),
        (["workspace", "x"], "point"),
        (["workspace", "y"], "point"),
        (["model", "priors"], "switch"),
        (["model", "refit_every"], "positive_int"),
        (["run", "max_samples"], "positive_int"),
        (["run", "max_time_s"], "positive"),
        (["run", "on_bad_measurement"], "choice"),
        (["record", "maps_every"], "positive_int"),
        (["record", "mcap"], "switch"),
        (["acquisition", "scale"], "choice"),
        (["acquisition", "threshold"], "positive"),
        (["field", "name"], "name"),
    ]
    field = cfg["field"]
    if field["name"] == "wifi":
        leaves += [
            (["field", "path_loss_exponent"], "nonnegative"),
            (["field", "noise_variance"], "positive"),
            (["field", "tx_power_dbm"], "finite"),
            (["field", "frequency_hz"], "positive"),
            (["field", "reference_distance"], "positive"),
            (["field", "log_base"], "choice"),
        ]
    else:
        leaves += [(["field", "sources"], "points"), (["field", "noise_variance"], "positive")]
    if "sources" in cfg["sweep"]:
        leaves += [(["sweep", "sources", 0], "point")]
    for i, v in enumerate(cfg["sweep"]["variants"]):
        name = v if isinstance(v, str) else v["name"]
        leaves.append((["sweep", "variants", i, "name"], "name"))
        if name == "weighted":
            leaves += [(["sweep", "variants", i, k], "finite") for k in ("alpha", "beta")]
        if name in ("UCB", "qUCB"):
            leaves.append((["sweep", "variants", i, "beta"], "positive"))
        if name == "qUCB":
            leaves.append((["sweep", "variants", i, "samples"], "count"))
        if name == "MaxVarMaxMean":
            leaves.append((["sweep", "variants", i, "threshold"], "positive"))
        if name == "TravelCost":
            leaves.append((["sweep", "variants", i, "per_metre"], "nonnegative"))
    for s, change in cfg["scenarios"].items():
        team = change["team"]
        at = ["scenarios", s, "team"]
        leaves += [
            ([*at, "sample_time_s"], "positive"),
            ([*at, "starts"], "points"),
            ([*at, "starts", 0], "point"),
        ]
        for key in ("battery_s", "speed", "capacity_j", "max_m", "m_per_sample"):
            if key in team or key == "speed":
                leaves.append(([*at, key], "positive"))
        for key in ("j_per_m", "j_per_sample"):
            if key in team:
                leaves.append(([*at, key], "nonnegative"))
        if s == "HT":
            leaves += [(["scenarios", s, "opening", k], "positive_int") for k in ("rows", "cols")]
        else:
            leaves += [
                (["scenarios", s, "opening", "samples"], "count"),
                (["scenarios", s, "opening", "step"], "positive"),
            ]
        if s in ("FVP", "DVP"):
            leaves.append((["scenarios", s, "partition", "fixed"], "switch"))
    return leaves


def _ensure(cfg: dict[str, Any], path: list[Any]) -> None:
    """Create the mappings on ``path`` (all but its last key) that the config lacks."""
    node = cfg
    for part in path[:-1]:
        if isinstance(part, str) and part not in node:
            node[part] = {}
        node = node[part]
        if isinstance(node, str):  # a component by name: a mapping of its options instead
            raise LookupError


@st.composite
def bad_value(draw: st.DrawFn, base: st.SearchStrategy[dict[str, Any]]) -> Broken:
    """A valid config with one checked key given a value it refuses."""
    cfg = copy.deepcopy(draw(base))
    path, kind = draw(st.sampled_from(_leaves(cfg)))
    bad = BAD[kind]
    if tuple(path) in OPTIONAL:  # null means "unset" there
        bad = [v for v in bad if v is not None]
    value = draw(st.sampled_from(bad))
    if kind == "points" and path == ["sweep", "scenarios"]:
        value = draw(st.sampled_from([[], "HT", [1], [None], ["XX"], ["HT", "HT"], {}]))
    if path[-1] in ("rows", "cols") and value in (2.0,):
        value = 1
    try:
        _ensure(cfg, path)
    except LookupError:
        path = path[:-1]
    if isinstance(path[-1], int) and not isinstance(cfg_get(cfg, path[:-1]), list):
        path = path[:-1]
    _set(cfg, path, value)
    key = _dotted(path)
    # A component's bad name is named at the component (``field: needs a 'name'``).
    also = (_dotted(path[:-1]),) if path[-1] == "name" else ()
    return Broken(dump(cfg), key, f"{key} = {value!r}", also)


def cfg_get(cfg: Any, path: list[Any]) -> Any:
    node = cfg
    for part in path:
        node = node[part]
    return node


HUGE = [10**9, 10**12, 10**30, 10**400]
#: Counts past the bound of every count option (:data:`adaptsamp.options.MAX_COUNT`).
HUGE_COUNTS = [MAX_COUNT + 1, 10**11, 10**30, 10**400]


@st.composite
def huge_size(draw: st.DrawFn, base: st.SearchStrategy[dict[str, Any]]) -> Broken:
    """A size far past what a config may ask for: trials, candidates, team size, a sweep,
    a component's count of samples."""
    cfg = copy.deepcopy(draw(base))
    kinds = ["trials", "spacing", "sweep", "starts", "runs", "sources", "count"]
    kind = draw(st.sampled_from(kinds))
    if kind == "count":
        return _huge_count(draw, cfg)
    if kind == "trials":
        cfg["sweep"]["trials"] = draw(st.sampled_from(HUGE))
        key = "sweep"
    elif kind == "spacing":
        cfg.setdefault("workspace", {})["spacing"] = draw(st.sampled_from([1e-3, 1e-6, 5e-324]))
        key = "workspace.spacing"
    elif kind == "sweep":
        cfg["scenarios"].setdefault("HT", {})["opening"] = {
            "rows": draw(st.sampled_from(HUGE)),
            "cols": draw(st.sampled_from(HUGE)),
        }
        key = "scenarios.HT.opening"
    elif kind == "starts":
        n = draw(st.sampled_from([10**4, 5 * 10**4]))
        s = draw(st.sampled_from(["FVP", "DVP"]))
        cfg["scenarios"].setdefault(s, {})["team"] = {"starts": [[1, 1]] * n}
        # 50,000 points are more values than a config file may hold: the file's error.
        return Broken(dump(cfg), f"scenarios.{s}.team", "huge starts", (None,))
    elif kind == "sources":
        cfg["field"] = {"name": "wifi"}
        cfg["sweep"]["sources"] = [[1, 1]] * 20_000
        cfg["sweep"]["trials"] = 100
        key = "sweep"
    else:
        # Many runs from a text of 2,000 variants (read in tens of milliseconds by
        # libyaml's parser; PyYAML's pure-Python one took seconds).
        cfg["sweep"]["variants"] = [
            {"name": "UCB", "beta": 1 + i, "label": f"u{i}"} for i in range(2000)
        ]
        cfg["sweep"]["trials"] = 10_000
        key = "sweep"
    return Broken(dump(cfg), key, f"huge {kind}")


def _variant_name(v: Any) -> str:
    return v if isinstance(v, str) else v["name"]


def _huge_count(draw: st.DrawFn, cfg: dict[str, Any]) -> Broken:
    """A valid config with one component asking for more samples than a count may be."""
    n = draw(st.sampled_from(HUGE_COUNTS))
    counts = [("MaxValueEntropy", k) for k in ("num_mv_samples", "num_y_samples", "num_fantasies")]
    if installed(VARIANTS, "qUCB"):
        counts.append(("qUCB", "samples"))
    where = draw(st.sampled_from(["opening", *counts]))
    if where == "opening":
        s = draw(st.sampled_from(["RW", "FVP", "DVP"]))
        change = cfg["scenarios"].setdefault(s, {})
        opening = change.get("opening")
        change["opening"] = {**(opening if isinstance(opening, dict) else {}), "samples": n}
        key = f"scenarios.{s}.opening.samples"
    else:
        name, option = where
        variants = [v for v in cfg["sweep"]["variants"] if _variant_name(v) != name]
        i = draw(st.integers(0, len(variants)))
        variants.insert(i, {"name": name, option: n, "label": "counted"})
        cfg["sweep"]["variants"] = variants
        key = f"sweep.variants[{i}].{option}"
    return Broken(dump(cfg), key, f"huge count {key} = {n}")


TOP_KEYS = [
    "name",
    "seed",
    "workspace",
    "field",
    "model",
    "acquisition",
    "run",
    "scenarios",
    "sweep",
    "record",
]


@st.composite
def wrong_keys(draw: st.DrawFn, base: st.SearchStrategy[dict[str, Any]]) -> Broken:
    """An unknown (misspelt or extra) key, or a required one missing."""
    cfg = copy.deepcopy(draw(base))
    kind = draw(st.sampled_from(["extra", "typo", "missing"]))
    mappings: list[list[Any]] = [
        [],
        ["sweep"],
        ["field"],
        *([["scenarios", s], ["scenarios", s, "team"]] for s in cfg["scenarios"]),
    ]
    mappings = [
        m
        for group in mappings
        for m in (group if group and isinstance(group[0], list) else [group])
    ]
    at = draw(st.sampled_from(mappings))
    node = cfg_get(cfg, at)
    if kind == "missing":
        options = [["sweep"], ["sweep", "scenarios"]]
        path = draw(st.sampled_from(options))
        del cfg_get(cfg, path[:-1])[path[-1]]
        return Broken(dump(cfg), _dotted(path), f"missing {path}")
    keys = [k for k in node if k != "name"]
    if kind == "typo" and keys:
        key = draw(st.sampled_from(keys))
        new = key[:-1] if len(key) > 2 else key + "x"
        node[new] = node.pop(key)
    else:
        new = draw(st.sampled_from(["colour", "Seed", "trial", "extra", "x y", "sources_"]))
        if new in node:
            new += "_"
        node[new] = draw(st.sampled_from([1, "a", None, [1]]))
    path = [*at, new]
    # A misspelt required key also leaves it missing; the unknown key must be named.
    return Broken(dump(cfg), _dotted(path), f"unknown key {path}")


@st.composite
def unknown_names(draw: st.DrawFn, base: st.SearchStrategy[dict[str, Any]]) -> Broken:
    """A component, scenario or variant name that is not registered."""
    cfg = copy.deepcopy(draw(base))
    name = draw(st.sampled_from(["MaxMeen", "wify", "XX", "Voronoi", "sweeep", "solar", "ÜCB"]))
    s = draw(st.sampled_from(SCENARIOS))
    where = draw(
        st.sampled_from(
            [
                "variant",
                "scenario",
                "field",
                "opening",
                "partition",
                "motion",
                "cost",
                "backend",
                "scenario_key",
            ]
        )
    )
    change = cfg["scenarios"].setdefault(s, {})
    if where == "variant":
        cfg["sweep"]["variants"].append(name)
        key = f"sweep.variants[{len(cfg['sweep']['variants']) - 1}]"
    elif where == "scenario":
        cfg["sweep"]["scenarios"].append(name)
        key = f"sweep.scenarios[{len(cfg['sweep']['scenarios']) - 1}]"
    elif where == "scenario_key":
        cfg["scenarios"][name] = {"team": {"battery_s": 10}}
        key = f"scenarios.{name}"
    elif where == "field":
        cfg["field"] = {"name": name}
        key = "field"
    elif where == "backend":
        cfg["model"] = {"backend": name}
        key = "model.backend"
    elif where in ("opening", "partition"):
        change[where] = name
        key = f"scenarios.{s}.{where}"
    else:
        change.setdefault("team", {})[where] = name
        key = f"scenarios.{s}.team.{where}"
    return Broken(dump(cfg), key, f"unknown {where} {name!r}")


@st.composite
def outside(draw: st.DrawFn, base: st.SearchStrategy[dict[str, Any]]) -> Broken:
    """A source or a start outside the workspace, or two robots at one start."""
    cfg = copy.deepcopy(draw(base))
    far = draw(st.sampled_from([[100, 100], [-1, 0], [0, -0.5], [1e300, 1]]))
    s = draw(st.sampled_from(SCENARIOS))
    kind = draw(st.sampled_from(["source", "scenario_source", "start", "same_start"]))
    if kind == "source":
        cfg["field"] = {"name": "wifi"}
        cfg["sweep"]["sources"] = [far]
        key = "sweep.sources[0]"
    elif kind == "scenario_source":
        cfg["field"] = {"name": "wifi"}
        cfg["sweep"].pop("sources", None)
        cfg["scenarios"].setdefault(s, {})["field"] = {"source": far}
        key = f"scenarios.{s}.field.source"
    elif kind == "start":
        team = cfg["scenarios"].setdefault(s, {}).setdefault("team", {})
        team["starts"] = [far] * TEAM_SIZE[s] if s in ("HT", "RW") else [[1, 1], far]
        key = f"scenarios.{s}.team.starts"
    else:
        team = cfg["scenarios"].setdefault("DVP", {}).setdefault("team", {})
        team["starts"] = [[1, 1], [2, 2], [1, 1]]
        for k in list(team):
            if isinstance(team[k], list) and k != "starts":
                del team[k]
        key = "scenarios.DVP.team.starts"
    return Broken(dump(cfg), key, f"outside: {kind} {far}")


def nested(depth: int, mapping: bool) -> str:
    return ("{a: " * depth + "1" + "}" * depth) if mapping else "[" * depth + "]" * depth


def alias_bomb(levels: int) -> str:
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    for i in range(1, levels):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]")
    return "\n".join(lines) + "\n"


@st.composite
def bad_text(draw: st.DrawFn, base: st.SearchStrategy[dict[str, Any]]) -> Broken:
    """A file that is not a readable config: its messages name the file (and the place)."""
    text = dump(draw(base))
    kind = draw(
        st.sampled_from(
            [
                "syntax",
                "top_level",
                "binary",
                "not_utf8",
                "bomb",
                "self_alias",
                "deep",
                "duplicate",
                "control",
                "tag",
                "too_large",
                "long_number",
                "empty",
                "nul_key",
            ]
        )
    )
    if kind == "syntax":
        junk = draw(
            st.sampled_from(
                [
                    b"sweep: [\n",
                    b"\tkey: 1\n",
                    b"a: b: c\n",
                    b"- x\ny: 1\n",
                    b"{\n",
                    b"sweep: {trials: 1\n",
                    b"'unterminated\n",
                ]
            )
        )
        at = draw(st.integers(0, len(text)))
        at = text.rfind(b"\n", 0, at) + 1
        out = text[:at] + junk + text[at:]
    elif kind == "top_level":
        out = draw(
            st.sampled_from(
                [b"- 1\n- 2\n", b"3\n", b"just text\n", b"[a, b]\n", b"null\n", b"---\n", b"''\n"]
            )
        )
    elif kind == "empty":
        out = draw(st.sampled_from([b"", b"\n\n", b"# only a comment\n", b"   \n"]))
    elif kind == "binary":
        out = draw(st.binary(min_size=1, max_size=200)) + b"\x00"
    elif kind == "not_utf8":
        at = draw(st.integers(0, len(text)))
        out = (
            text[:at] + draw(st.sampled_from([b"\xff", b"\xc3\x28", b"\xe9", b"\x80"])) + text[at:]
        )
    elif kind == "bomb":
        out = alias_bomb(draw(st.integers(6, 9))).encode()
    elif kind == "self_alias":
        out = draw(st.sampled_from([b"name: &a [*a]\n", b"a: &a {b: *a}\n", b"x: *nowhere\n"]))
    elif kind == "deep":
        depth = draw(st.sampled_from([65, 200, 5000, 20000]))
        out = ("name: " + nested(depth, draw(st.booleans())) + "\n").encode()
    elif kind == "duplicate":
        lines = text.splitlines(keepends=True)
        top = [ln for ln in lines if ln[:1].isalpha()]
        out = text + draw(st.sampled_from(top))
    elif kind == "control":
        # As the character itself, or escaped in a quoted string (a C1 control: escaped).
        ch = draw(st.sampled_from(["\x00", "\x1b", "\x07", "\x7f", "\x9b", "\x0c"]))
        out = text.replace(b"name: fuzz", f"name: fu{ch}zz".encode(), 1)
        if ch == "\x9b" or draw(st.booleans()):
            out = text.replace(b"name: fuzz", f'name: "fu\\x{ord(ch):02x}zz"'.encode(), 1)
    elif kind == "tag":
        tag = draw(
            st.sampled_from(
                [
                    "!!set {a, b}",
                    "!!python/object:os.system {}",
                    "!!binary aGk=",
                    "!custom 3",
                    "!!float 3",
                    "!!timestamp 2024-01-01",
                ]
            )
        )
        out = text.replace(b"name: fuzz", f"name: {tag}".encode(), 1)
    elif kind == "too_large":
        out = text + b"# " + b"x" * (1 << 20) + b"\n"
    elif kind == "long_number":  # more digits than Python turns into an int
        out = re.sub(rb"^seed: .*$", b"seed: " + b"9" * 5000, text, count=1, flags=re.M)
    else:  # a key that is not a name
        out = text + draw(st.sampled_from([b"1: 2\n", b"null: 1\n", b"[a]: 1\n", b"true: x\n"]))
    return Broken(out, None, f"bad text: {kind}")


@st.composite
def duplicated(draw: st.DrawFn, base: st.SearchStrategy[dict[str, Any]]) -> Broken:
    """A list entry given again, up to tens of thousands of times: found before the sweep
    is expanded, named at the list."""
    cfg = copy.deepcopy(draw(base))
    copies = draw(st.sampled_from([2, 3, 100, 5_000, 30_000]))
    kind = draw(st.sampled_from(["sources", "variants", "scenarios", "starts"]))
    if kind == "sources":
        cfg["field"] = {"name": "wifi"}
        cfg["sweep"]["sources"] = [[1, 1]] * copies
        key = "sweep.sources"
    elif kind == "variants":
        cfg["sweep"]["variants"] = ["MaxVar"] * min(copies, 5_000)
        key = "sweep.variants"
    elif kind == "scenarios":
        cfg["sweep"]["scenarios"] = ["HT"] * min(copies, 5_000)
        key = "sweep.scenarios"
    else:
        s = draw(st.sampled_from(["FVP", "DVP"]))
        cfg["scenarios"].setdefault(s, {})["team"] = {"starts": [[1, 1]] * min(copies, 5_000)}
        key = f"scenarios.{s}.team"
    return Broken(dump(cfg), key, f"{copies} copies in {kind}")


@st.composite
def expensive(draw: st.DrawFn, base: st.SearchStrategy[dict[str, Any]]) -> Broken:
    """Options each valid in type that would make one sample (or the study) cost hours:
    refused at validation, named at their key."""
    cfg = copy.deepcopy(draw(base))
    kind = draw(st.sampled_from(["draws", "fantasies", "robots", "runs"]))
    if kind in ("draws", "fantasies"):
        if kind == "draws":
            option = draw(st.sampled_from(["num_y_samples", "num_mv_samples"]))
            n = draw(st.sampled_from([MAX_DRAWS + 1, 10 * MAX_DRAWS, MAX_COUNT]))
        else:
            option, n = "num_fantasies", draw(st.sampled_from([MAX_FANTASIES + 1, 10_000]))
        cfg["sweep"]["variants"] = [{"name": "MaxValueEntropy", option: n}]
        key = f"sweep.variants[0].{option}"
    elif kind == "robots":
        n = draw(st.sampled_from([MAX_ROBOTS + 1, 100, 1_000]))
        s = draw(st.sampled_from(["FVP", "DVP"]))
        starts = [[(i % 40) / 4, (i // 40) / 4] for i in range(n)]
        cfg["workspace"] = {"x": [0, 12], "y": [0, 14], "spacing": 1}  # holds every base
        cfg["scenarios"].setdefault(s, {})["team"] = {"starts": starts}
        key = f"scenarios.{s}.team.starts"
    else:
        cfg["sweep"]["trials"] = MAX_RUNS + draw(st.sampled_from([1, 7, 10**6]))
        key = "sweep"
    return Broken(dump(cfg), key, f"expensive {kind}")


#: Finite numbers at the ends of what a float holds.
HUGE_FINITE = [1e308, -1e308, 1.7976931348623157e308, 1e300, -1e300, 1e200, 5e-324, -5e-324]


@st.composite
def huge_finite(draw: st.DrawFn, base: st.SearchStrategy[dict[str, Any]]) -> tuple[bytes, str]:
    """A valid config with one numeric key at a finite extreme: valid or not, ``validate``
    must answer without a traceback (naming the key if it refuses)."""
    cfg = copy.deepcopy(draw(base))
    leaves = [(p, k) for p, k in _leaves(cfg) if k in ("positive", "nonnegative", "finite")]
    path, _ = draw(st.sampled_from(leaves))
    try:
        _ensure(cfg, path)
    except LookupError:
        path = path[:-1]
    _set(cfg, path, draw(st.sampled_from(HUGE_FINITE)))
    return dump(cfg), _dotted(path)


def invalid_configs(base: st.SearchStrategy[dict[str, Any]] | None = None) -> Any:
    """Configs broken in one way each, of every kind above."""
    base = base or valid_configs()
    return st.one_of(
        bad_value(base),
        bad_value(base),
        bad_value(base),
        huge_size(base),
        wrong_keys(base),
        unknown_names(base),
        outside(base),
        bad_text(base),
        bad_text(base),
        duplicated(base),
        expensive(base),
    )
