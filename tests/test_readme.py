"""The README's study configs are valid (so the documentation never rots)."""

import re
from pathlib import Path

import pytest

from adaptsamp.study import check, expand, parse_study
from adaptsamp.study.loading import parse_yaml

README = Path(__file__).resolve().parent.parent / "README.md"
BLOCKS = [b for b in re.findall(r"```yaml\n(.*?)```", README.read_text(), re.S) if "sweep:" in b]


def test_the_readme_has_a_study_config():
    assert BLOCKS


@pytest.mark.parametrize("block", BLOCKS, ids=lambda b: b.splitlines()[0])
def test_each_study_config_of_the_readme_is_valid(block):
    runs = expand(parse_study(parse_yaml(block, "README.md")))
    check(runs)
    assert runs
