"""Fuzzing the study commands: random valid configs run to the end with finite tables;
random invalid ones exit 2 with every message line naming a key or the file's place,
never a traceback, never a file written, each within a bounded time.

The CLI is called in-process through :func:`adaptsamp.cli.main` (and a few times as
``python -m adaptsamp`` in a subprocess). The default suite runs a few hundred cases,
mostly ``validate``; the slow one (``-m slow``) runs thousands.
"""

from __future__ import annotations

import contextlib
import io
import math
import re
import signal
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path
from typing import Any

import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from adaptsamp import load_results
from adaptsamp.cli import main
from tests.cli.fuzz_configs import (
    TOP_KEYS,
    Broken,
    alias_bomb,
    dump,
    duplicated,
    expensive,
    huge_finite,
    invalid_configs,
    nested,
    valid_configs,
)

#: Longest an invalid config may take in-process (it is refused before any run; ~2 s at
#: most on an idle machine, the bound leaves room for a loaded one).
CASE_TIMEOUT_S = 30.0
#: Longest a valid study of a few short runs may take (the botorch backend is slow).
RUN_TIMEOUT_S = 120.0
#: A key path as messages write it: ``scenarios.RW.team.starts[0][1]``.
KEY_PATH = re.compile(r"^[^\s:.\[\]][^:.\[\]]*(?:\.[^:.\[\]]+|\[\d+\])*$")

#: How many cases each test ran, by outcome (the report quotes them).
COUNTS: Counter[str] = Counter()


class CaseTimeout(BaseException):
    """A case ran past :data:`CASE_TIMEOUT_S` (a BaseException: no handler swallows it)."""


@contextlib.contextmanager
def time_limit(seconds: float):
    def expire(signum: int, frame: Any) -> None:
        raise CaseTimeout(f"past {seconds:g} s")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def call(*argv: str, limit: float = CASE_TIMEOUT_S) -> tuple[int, str, str, float]:
    """``adaptsamp ARGV`` in this process: exit code, stdout, stderr, seconds."""
    out, err = io.StringIO(), io.StringIO()
    start = time.perf_counter()
    try:
        with (
            time_limit(limit),
            contextlib.redirect_stdout(out),
            contextlib.redirect_stderr(err),
        ):
            code = main(list(argv))
    except CaseTimeout as late:  # an Exception, so hypothesis reports and shrinks the case
        raise AssertionError(f"adaptsamp {' '.join(argv)}: {late}") from None
    return code, out.getvalue(), err.getvalue(), time.perf_counter() - start


MORE_PROBLEMS = re.compile(r"adaptsamp: error: \.\.\. and \d+ more problems$")


def message_key(line: str, config: Path, roots: set[str]) -> str:
    """What an error line names: a key path, or ``FILE`` (with its place, if any).

    Fails the test if the line is not ``adaptsamp: error: WHERE: what is wrong``
    with WHERE the config file or a key path of the config.
    """
    assert line.startswith("adaptsamp: error: "), line
    body = line.removeprefix("adaptsamp: error: ")
    if body.startswith(f"{config}: "):
        return str(config)
    where, sep, what = body.partition(": ")
    assert sep and what.strip(), f"no key in {line!r}"
    assert KEY_PATH.match(where), f"{where!r} is not a key path ({line!r})"
    assert re.split(r"[.\[]", where)[0] in roots, f"{where!r} is not a config key ({line!r})"
    return where


def names(key: str, named: list[str]) -> bool:
    """Whether one of the message keys is ``key`` or a key inside it."""
    return any(k == key or k.startswith((key + ".", key + "[")) for k in named)


def assert_refused(case: Broken, root: Path) -> None:
    """``validate`` and ``run`` of a broken config: exit 2, one line per problem naming its
    key (or the file), nothing written, no traceback."""
    config = root / "study.yaml"
    config.write_bytes(case.text)
    code, out, err, seconds = call("validate", str(config))
    assert code == 2, f"exit {code} for {case!r}:\n{out}{err}"
    assert "Traceback" not in err and out == "", err
    # The count of problems past the listed ones names no key of its own.
    lines = [line for line in err.splitlines() if not MORE_PROBLEMS.match(line)]
    assert lines, "no message"
    roots = {*TOP_KEYS, *(re.split(r"[.\[]", k)[0] for k in case.places if k)}
    named = [message_key(line, config, roots) for line in lines]
    if named == [str(config)]:
        assert None in case.places, f"the file named, not {case.key}:\n{err}"
    else:
        keys = [k for k in case.places if k is not None]
        assert any(names(k, named) for k in keys), f"{case.key} not named by:\n{err}"
    COUNTS["invalid validate"] += 1
    COUNTS["max seconds x1000"] = max(COUNTS["max seconds x1000"], int(seconds * 1000))
    run_code, _, run_err, _ = call("run", str(config), "--out", str(root / "out"), "--quiet")
    assert run_code == 2 and run_err == err, run_err
    assert sorted(p.name for p in root.iterdir()) == ["study.yaml"], "a file was written"
    COUNTS["invalid run"] += 1


FUZZ = settings(
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    print_blob=True,
)


def check_invalid(case: Broken) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        assert_refused(case, Path(tmp))


@pytest.mark.slow
@settings(FUZZ, max_examples=220)
@given(invalid_configs())
def test_invalid_configs_exit_2_naming_the_key_and_write_nothing(case):
    check_invalid(case)


@pytest.mark.slow
@settings(FUZZ, max_examples=2000)
@given(invalid_configs())
def test_thousands_of_invalid_configs_exit_2_naming_the_key(case):
    check_invalid(case)


@settings(FUZZ, max_examples=10)
@given(st.one_of(duplicated(valid_configs()), expensive(valid_configs())))
def test_duplicates_at_scale_and_expensive_options_are_refused_at_validation(case):
    check_invalid(case)


@pytest.mark.slow
@settings(FUZZ, max_examples=100)
@given(st.one_of(duplicated(valid_configs()), expensive(valid_configs())))
def test_many_duplicates_at_scale_and_expensive_options_are_refused(case):
    check_invalid(case)


@settings(FUZZ, max_examples=40)
@given(huge_finite(valid_configs()))
def test_huge_but_finite_values_validate_or_name_their_key(case):
    text, key = case
    with tempfile.TemporaryDirectory() as tmp:
        config = Path(tmp) / "study.yaml"
        config.write_bytes(text)
        code, out, err, _ = call("validate", str(config))
        assert code in (0, 2) and "Traceback" not in err, err
        if code == 2:
            named = [message_key(line, config, set(TOP_KEYS)) for line in err.splitlines()]
            assert names(key, named) or names(key.rsplit(".", 1)[0], named), err
        else:
            assert "valid;" in out
    COUNTS["huge finite validate"] += 1


def check_valid(cfg: dict[str, Any]) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        config = Path(tmp) / "study.yaml"
        config.write_bytes(dump(cfg))
        code, out, err, _ = call("validate", str(config))
        assert code == 0 and "valid;" in out, err
        assert err == "", err
    COUNTS["valid validate"] += 1


@pytest.mark.slow
@settings(FUZZ, max_examples=60)
@given(valid_configs())
def test_valid_configs_validate(cfg):
    check_valid(cfg)


@pytest.mark.slow
@settings(FUZZ, max_examples=300)
@given(valid_configs())
def test_many_valid_configs_validate(cfg):
    check_valid(cfg)


def assert_runs_to_finite_tables(cfg: dict[str, Any], root: Path, *executor: str) -> None:
    """``run`` of a valid config exits 0; its tables and run files hold finite numbers."""
    config = root / "study.yaml"
    config.write_bytes(dump(cfg))
    out_dir = root / "out"
    code, out, err, _ = call(
        "run", str(config), "--out", str(out_dir), "--quiet", *executor, limit=RUN_TIMEOUT_S
    )
    assert code == 0, f"{err}\n{dump(cfg).decode()}"
    assert "Traceback" not in err
    summary = pd.read_csv(out_dir / "summary.csv")
    runs = sum(1 for _ in (out_dir / "runs").glob("*.parquet"))
    assert summary["runs"].sum() == runs > 0
    # A run of no sample is counted (0 samples, no RMSE or variance), never a silent gap.
    sampled = summary[summary["samples_mean"] > 0]
    means = sampled[[c for c in summary if c.endswith("_mean")]]
    assert means.map(math.isfinite).all().all(), summary.to_string()
    empty = load_results(out_dir).manifest.with_status("done")
    if any(r.samples == 0 for r in empty):
        assert "took no sample" in err
        COUNTS["runs of no sample"] += sum(r.samples == 0 for r in empty)
    for path in (out_dir / "runs").glob("*.parquet"):
        frame = pd.read_parquet(path)
        valid = frame.loc[frame["valid"].astype(bool)]
        assert valid[["value", "rmse", "variance", "distance"]].map(math.isfinite).all().all()
    localization = pd.read_csv(out_dir / "localization.csv")
    assert localization["accuracy_pct"].between(0, 100).all()
    COUNTS["valid run"] += 1


@pytest.mark.slow
@settings(FUZZ, max_examples=8)
@given(valid_configs(max_runs=3))
def test_valid_configs_run_to_finite_tables(cfg):
    with tempfile.TemporaryDirectory() as tmp:
        assert_runs_to_finite_tables(cfg, Path(tmp), "--executor", "serial")


@pytest.mark.slow
@settings(FUZZ, max_examples=60)
@given(valid_configs(max_runs=4))
def test_many_valid_configs_run_to_finite_tables(cfg):
    with tempfile.TemporaryDirectory() as tmp:
        assert_runs_to_finite_tables(cfg, Path(tmp), "--executor", "serial")


# Through a subprocess: the real entry point in its own interpreter, under a hard timeout --
def cli(*args: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "adaptsamp", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
    )


#: Inputs that once hung, blew the stack or filled memory: each in a fresh interpreter.
HARD_INPUTS = {
    "alias bomb": alias_bomb(9).encode(),
    "nesting 20,000 deep": ("name: " + nested(20_000, mapping=False) + "\n").encode(),
    "binary bytes": bytes(range(256)) * 4,
    "a sweep of 10^24 points": dump(
        {
            "scenarios": {"HT": {"opening": {"rows": 10**12, "cols": 10**12}}},
            "sweep": {"scenarios": ["HT"], "sources": [[4, 7]]},
        }
    ),
    "10^8 trials": dump({"sweep": {"scenarios": ["HT"], "trials": 10**8}}),
}
DEFAULT_HARD = ["alias bomb", "nesting 20,000 deep", "binary bytes"]


def check_hard_input(text: bytes, root: Path) -> None:
    config = root / "study.yaml"
    config.write_bytes(text)
    res = cli("run", str(config), "--out", str(root / "out"), "--set", "seed=.nan", timeout=60)
    assert res.returncode == 2, res.stderr
    assert "Traceback" not in res.stderr and res.stdout == ""
    for line in res.stderr.splitlines():
        message_key(line, config, set(TOP_KEYS))
    assert sorted(p.name for p in root.iterdir()) == ["study.yaml"]
    COUNTS["invalid subprocess"] += 1


@pytest.mark.slow
@pytest.mark.parametrize("name", DEFAULT_HARD)
def test_hard_inputs_exit_2_in_a_subprocess(name, tmp_path):
    check_hard_input(HARD_INPUTS[name], tmp_path)


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(set(HARD_INPUTS) - set(DEFAULT_HARD)))
def test_more_hard_inputs_exit_2_in_a_subprocess(name, tmp_path):
    check_hard_input(HARD_INPUTS[name], tmp_path)


def check_same_files_in_a_pool(cfg: dict[str, Any], root: Path) -> None:
    """A random valid study run in this process, one run at a time, and by the CLI in a
    subprocess on a pool of two workers: byte-identical run files."""
    serial, pool = root / "serial", root / "pool"
    serial.mkdir()
    assert_runs_to_finite_tables(cfg, serial, "--executor", "serial")
    res = cli("run", str(serial / "study.yaml"), "--out", str(pool), "--jobs", "2", "--quiet")
    assert res.returncode == 0, res.stderr
    mine = {p.name: p.read_bytes() for p in (serial / "out" / "runs").glob("*.parquet")}
    theirs = {p.name: p.read_bytes() for p in (pool / "runs").glob("*.parquet")}
    assert mine == theirs and mine
    COUNTS["valid subprocess"] += 1


@pytest.mark.slow
@settings(FUZZ, max_examples=1)
@given(valid_configs(max_runs=3))
def test_a_random_valid_study_gives_the_same_files_serially_and_on_a_pool(cfg):
    with tempfile.TemporaryDirectory() as tmp:
        check_same_files_in_a_pool(cfg, Path(tmp))


@pytest.mark.slow
@settings(FUZZ, max_examples=10)
@given(valid_configs(max_runs=4))
def test_random_valid_studies_give_the_same_files_serially_and_on_a_pool(cfg):
    with tempfile.TemporaryDirectory() as tmp:
        check_same_files_in_a_pool(cfg, Path(tmp))
