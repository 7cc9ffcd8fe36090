"""The README's study configs are valid (so the documentation never rots)."""

import re
from pathlib import Path

import pytest

from adaptsamp.config.yaml12 import parse_yaml
from adaptsamp.study import check, expand, parse_study

README = Path(__file__).resolve().parent.parent / "README.md"
BLOCKS = [b for b in re.findall(r"```yaml\n(.*?)```", README.read_text(), re.S) if "sweep:" in b]


def test_the_readme_has_a_study_config():
    assert BLOCKS


@pytest.mark.parametrize("block", BLOCKS, ids=lambda b: b.splitlines()[0])
def test_each_study_config_of_the_readme_is_valid(block):
    runs = expand(parse_study(parse_yaml(block, "README.md")))
    check(runs)
    assert runs


def hard_edges() -> str:
    text = README.read_text()
    start = text.index("**Hard edges, in short.**")
    return text[start : text.index("**From Python**", start)]


def test_the_readmes_exit_codes_are_the_commands():
    from adaptsamp.cli.command import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK, EXIT_USAGE

    codes = [int(c) for c in re.findall(r"^\| (\d+) \|", hard_edges(), re.M)]
    assert codes == [EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED]


def test_the_readmes_bounds_are_the_codes():
    from adaptsamp.config.loading import MAX_BYTES
    from adaptsamp.config.schema import MAX_CANDIDATES, MAX_RUNS
    from adaptsamp.config.yaml12 import MAX_DEPTH, MAX_NODES
    from adaptsamp.scenarios.openings import MAX_SWEEP_POINTS

    text = " ".join(hard_edges().split())
    for quoted in (
        f"{MAX_RUNS:,} runs",
        f"{MAX_CANDIDATES:,} candidates",
        f"a sweep opening of {MAX_SWEEP_POINTS:,} points",
        f"a file of {MAX_BYTES >> 20} MiB",
        f"{MAX_NODES:,} values once aliases are expanded",
        f"{MAX_DEPTH} levels of nesting",
    ):
        assert quoted in text, quoted
