"""The README and the pages of docs/ do not rot: their study configs are valid, their
relative links lead to files, their Python imports exist, and the limits they quote
are the code's."""

from __future__ import annotations

import ast
import importlib
import re
from pathlib import Path

import pytest

from adaptsamp.config.yaml12 import parse_yaml
from adaptsamp.study import check, expand, parse_study

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
DOCS = ROOT / "docs"
#: Every page of the user documentation.
PAGES = [README, ROOT / "CHANGELOG.md", *sorted(DOCS.glob("*.md"))]
#: Every page whose links are checked: the documentation, the plugins' and examples' READMEs.
LINKED = [
    *PAGES,
    *sorted(ROOT.glob("plugins/*/README.md")),
    *sorted(ROOT.glob("examples/*/README.md")),
]
#: The page that holds the hard edges of a study, between these two markers.
HARD_EDGES = DOCS / "running.md"
HARD_EDGES_FROM, HARD_EDGES_TO = "**Hard edges, in short.**", "## From Python"


def name(page: Path) -> str:
    return str(page.relative_to(ROOT))


def blocks(page: Path, language: str) -> list[str]:
    return re.findall(rf"```{language}\n(.*?)```", page.read_text(), re.S)


#: (page, block) for every YAML study config (a block with a sweep) of every page.
STUDY_BLOCKS = [(p, b) for p in PAGES for b in blocks(p, "yaml") if "sweep:" in b]
#: (page, block) for every Python block of every page.
PYTHON_BLOCKS = [(p, b) for p in PAGES for b in blocks(p, "python")]


def test_the_readme_and_the_config_guide_have_a_study_config():
    pages = {page for page, _ in STUDY_BLOCKS}
    assert {README, DOCS / "configuration.md"} <= pages


@pytest.mark.parametrize(
    "page, block", STUDY_BLOCKS, ids=[f"{name(p)}:{b.splitlines()[0]}" for p, b in STUDY_BLOCKS]
)
def test_each_study_config_of_the_docs_is_valid(page, block):
    runs = expand(parse_study(parse_yaml(block, name(page))))
    check(runs)
    assert runs


#: A Markdown link or image whose target is a path: ``[text](target)``, ``![alt](target)``.
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")


def broken_links(page: Path, text: str) -> list[str]:
    """The relative links of ``text`` (the text of ``page``) that lead to no file."""
    broken = []
    for target in LINK.findall(text):
        if re.match(r"[a-z][a-z0-9+.-]*:", target) or target.startswith("#"):
            continue  # a URL or an anchor of the page itself
        path = target.split("#", 1)[0]
        if not (page.parent / path).exists():
            broken.append(f"{name(page)}: link to {target}, which does not exist")
    return broken


def test_the_readme_links_every_page_of_docs():
    linked = {(README.parent / t.split("#")[0]).resolve() for t in LINK.findall(README.read_text())}
    assert set(DOCS.glob("*.md")) - linked == set()


@pytest.mark.parametrize("page", LINKED, ids=name)
def test_every_relative_link_leads_to_a_file(page):
    assert broken_links(page, page.read_text()) == []


def test_every_page_of_the_documentation_links_to_another():
    assert [name(page) for page in PAGES if not LINK.findall(page.read_text())] == []


def test_a_broken_link_is_reported():
    text = "[ok](method.md), [gone](nowhere.md#part), ![fig](bench_scale.png), [web](https://x.org)"
    assert broken_links(DOCS / "index.md", text) == [
        "docs/index.md: link to nowhere.md#part, which does not exist"
    ]


def missing_imports(block: str) -> list[str]:
    """The names a Python block imports from adaptsamp that do not exist."""
    missing = []
    for node in ast.walk(ast.parse(block)):
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("adaptsamp"):
            module = importlib.import_module(node.module)
            missing += [
                f"{node.module}.{a.name}" for a in node.names if not hasattr(module, a.name)
            ]
    return missing


@pytest.mark.parametrize(
    "page, block", PYTHON_BLOCKS, ids=[f"{name(p)}:{b.splitlines()[0]}" for p, b in PYTHON_BLOCKS]
)
def test_each_python_block_parses_and_its_imports_exist(page, block):
    assert missing_imports(block) == []


def test_a_missing_import_is_reported():
    block = "from adaptsamp.recorded import map_figure, replay\n"
    assert missing_imports(block) == ["adaptsamp.recorded.map_figure"]


def hard_edges() -> str:
    text = HARD_EDGES.read_text()
    start = text.index(HARD_EDGES_FROM)
    return text[start : text.index(HARD_EDGES_TO, start)]


def test_the_docs_exit_codes_are_the_commands():
    from adaptsamp.cli.command import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK, EXIT_USAGE

    codes = [int(c) for c in re.findall(r"^\| (\d+) \|", hard_edges(), re.M)]
    assert codes == [EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED]


def test_the_docs_bounds_are_the_codes():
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
