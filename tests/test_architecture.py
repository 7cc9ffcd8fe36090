"""The floors of docs/architecture.md hold: no module of adaptsamp imports upward.

The floors are read from docs/architecture.md's floors table (the one place they
are written down). Every module of the package is parsed with :mod:`ast`, and each
of its imports of adaptsamp, at any depth (inside functions, under
``TYPE_CHECKING``, relative ones), must be of its own folder or of a folder on a
lower floor. Imports by a string (``importlib.import_module``) are not seen: the
package's lazy names are mirrored under ``TYPE_CHECKING``, which is.
"""

from __future__ import annotations

import ast
import re
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "adaptsamp"
ARCHITECTURE = ROOT / "docs" / "architecture.md"
#: The floors table lies between these two lines of docs/architecture.md.
BEGIN, END = "<!-- floors: begin -->", "<!-- floors: end -->"


@dataclass(frozen=True)
class Floor:
    """One floor of the house: its name and the folders (rooms) on it."""

    name: str
    rooms: tuple[str, ...]


def read_floors(text: str) -> list[Floor]:
    """The floors table of ``text``, lowest floor first (the table lists them top down).

    Each row is ``| name | `room`, `room`, ... | ...``: a room is a folder of adaptsamp/
    (``models/``) or a module beside them (``options.py``, ``__init__.py``).
    """
    table = text[text.index(BEGIN) + len(BEGIN) : text.index(END)]
    floors = []
    for line in table.strip().splitlines()[2:]:  # past the header and its rule
        cells = [cell.strip() for cell in line.strip().strip("|").split("|")]
        floors.append(Floor(cells[0], tuple(re.findall(r"`([^`]+)`", cells[1]))))
    return floors[::-1]


def room_of(module: str) -> str:
    """The room of a dotted module name: ``adaptsamp.models.exact.cholesky`` -> ``models/``."""
    parts = module.split(".")
    if len(parts) == 1:
        return "__init__.py"
    return f"{parts[1]}/" if (PACKAGE / parts[1]).is_dir() else f"{parts[1]}.py"


def module_names() -> dict[str, Path]:
    """Every module of the package by its dotted name."""
    names = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        names[".".join(parts)] = path
    return names


@dataclass(frozen=True)
class Import:
    """One import of a module of adaptsamp by another."""

    importer: str
    imported: str
    line: int


def imports_of(module: str, source: str, is_package: bool, known: set[str]) -> list[Import]:
    """Every import of adaptsamp in ``source`` (the text of ``module``), at any depth.

    ``from X import name`` imports the module ``X.name`` where there is one
    (in ``known``), else the module ``X``.
    """
    package = module if is_package else module.rpartition(".")[0]
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, base] if base else anchor)
            targets = [
                f"{base}.{a.name}" if f"{base}.{a.name}" in known else base for a in node.names
            ]
        else:
            continue
        for target in dict.fromkeys(targets):
            if target == "adaptsamp" or target.startswith("adaptsamp."):
                found.append(Import(module, target, node.lineno))
    return found


def problems(imports: list[Import], floors: list[Floor]) -> list[str]:
    """One line for each import that runs up, or sideways to another room of its floor."""
    level = {room: i for i, floor in enumerate(floors) for room in floor.rooms}
    lines = []
    for imp in imports:
        here, there = room_of(imp.importer), room_of(imp.imported)
        if here == there:
            continue
        if here not in level or there not in level:
            unplaced = here if here not in level else there
            lines.append(f"{imp.importer}: {unplaced} is on no floor of docs/architecture.md")
            continue
        if level[there] < level[here]:
            continue
        way = "up" if level[there] > level[here] else "sideways"
        lines.append(
            f"{imp.importer} (floor '{floors[level[here]].name}', {here}) imports "
            f"{imp.imported} (floor '{floors[level[there]].name}', {there}) at line "
            f"{imp.line}: an import running {way}"
        )
    return lines


FLOORS = read_floors(ARCHITECTURE.read_text())
MODULES = module_names()


def package_imports() -> list[Import]:
    known = set(MODULES)
    return [
        imp
        for name, path in MODULES.items()
        for imp in imports_of(name, path.read_text(), path.name == "__init__.py", known)
    ]


def test_the_floors_table_names_each_room_once():
    rooms = [room for floor in FLOORS for room in floor.rooms]
    assert len(FLOORS) >= 5 and all(floor.rooms for floor in FLOORS)
    assert len(rooms) == len(set(rooms)), rooms


def test_every_room_of_the_package_is_on_a_floor():
    placed = {room for floor in FLOORS for room in floor.rooms}
    unplaced = sorted({room_of(name) for name in MODULES} - placed)
    assert not unplaced, f"rooms of adaptsamp/ on no floor of docs/architecture.md: {unplaced}"


def test_every_room_has_its_line_in_the_map():
    text = ARCHITECTURE.read_text()
    section = text[text.index("## The rooms") :]
    section = section[: section.index("\n## ", 1)]
    rooms = re.findall(r"^\| `([^`]+)` \|", section, re.M)
    assert sorted(rooms) == sorted(room for floor in FLOORS for room in floor.rooms)


def test_the_package_is_parsed_and_imports_across_floors():
    imports = package_imports()
    assert len(MODULES) > 100
    lazy = ("adaptsamp", "adaptsamp.session.session")  # inside __getattr__ and TYPE_CHECKING
    assert any((i.importer, i.imported) == lazy for i in imports)
    assert any(room_of(i.importer) != room_of(i.imported) for i in imports)


def test_no_import_runs_up_or_sideways():
    found = problems(package_imports(), FLOORS)
    assert not found, "\n".join(found)


#: Upward imports in a module of the map's floor (models/), in every form an import takes.
UPWARD = {
    "top level": "from adaptsamp.report.writer import write_report\n",
    "plain import": "import adaptsamp.study.runner\n",
    "inside a function": "def f():\n    from adaptsamp.engine import Simulation\n",
    "under TYPE_CHECKING": (
        "from typing import TYPE_CHECKING\n"
        "if TYPE_CHECKING:\n    from adaptsamp.cli.command import Parser\n"
    ),
    "relative": "from ...report import writer\n",
    "a submodule by from": "from adaptsamp import recorded\n",
}


@pytest.mark.parametrize("source", UPWARD.values(), ids=list(UPWARD))
def test_an_upward_import_is_reported_with_both_modules_and_floors(source):
    found = problems(
        imports_of("adaptsamp.models.exact.cholesky", source, False, set(MODULES)), FLOORS
    )
    assert len(found) == 1, found
    (line,) = found
    assert line.startswith("adaptsamp.models.exact.cholesky (floor 'the map', models/) imports ")
    assert "an import running up" in line
    higher = {floor.name for floor in FLOORS if not {"models/"} & set(floor.rooms)}
    assert any(f"(floor '{name}', " in line for name in higher), line


def test_a_sideways_import_is_reported():
    source = "from adaptsamp.robots import RobotState\n"
    (line,) = problems(imports_of("adaptsamp.fields.wifi", source, False, set(MODULES)), FLOORS)
    assert "adaptsamp.fields.wifi (floor " in line and "adaptsamp.robots (floor " in line
    assert line.endswith("an import running sideways")


def test_imports_down_and_within_a_room_pass():
    source = (
        "from adaptsamp.options import Count\nfrom adaptsamp.models.priors import Hyperparameters\n"
        "from . import likelihood\nfrom adaptsamp import registry\n"
    )
    imports = imports_of("adaptsamp.models.exact.cholesky", source, False, set(MODULES))
    assert [i.imported for i in imports] == [
        "adaptsamp.options",
        "adaptsamp.models.priors",
        "adaptsamp.models.exact.likelihood",
        "adaptsamp.registry",
    ]
    assert problems(imports, FLOORS) == []


def test_a_room_on_no_floor_is_reported():
    floors = [Floor(f.name, tuple(r for r in f.rooms if r != "metrics/")) for f in FLOORS]
    source = "from adaptsamp.metrics import rmse\n"
    found = problems(imports_of("adaptsamp.engine.simulation", source, False, set(MODULES)), floors)
    assert found == ["adaptsamp.engine.simulation: metrics/ is on no floor of docs/architecture.md"]
