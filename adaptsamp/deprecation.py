"""Old import paths of moved modules and renamed names: deprecated aliases for one release.

Importing a module by its old path (``adaptsamp.online.session``) warns with a
:class:`DeprecationWarning` naming the new one and gives the module itself, so
that code written against the old layout, and session snapshots pickled under it,
keep working. Renamed classes keep their old name through :func:`renamed`.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import sys
import warnings
from collections.abc import Callable, Mapping, Sequence
from types import ModuleType
from typing import Any

#: Old module path -> the module's path now.
MOVED_MODULES: dict[str, str] = {
    "adaptsamp.cli.base": "adaptsamp.cli.command",
    "adaptsamp.engine.records": "adaptsamp.engine.run_record",
    "adaptsamp.engine.session": "adaptsamp.engine.team_session",
    "adaptsamp.fields.base": "adaptsamp.fields.field",
    "adaptsamp.literals": "adaptsamp.config.literals",
    "adaptsamp.models.auto": "adaptsamp.models.auto_map",
    "adaptsamp.models.base": "adaptsamp.models.interface",
    "adaptsamp.models.choices": "adaptsamp.models.map_choices",
    "adaptsamp.models.cholesky": "adaptsamp.models.exact.cholesky",
    "adaptsamp.models.fitting": "adaptsamp.models.exact.fitting",
    "adaptsamp.models.gp": "adaptsamp.models.single_task",
    "adaptsamp.models.incremental": "adaptsamp.models.exact.incremental",
    "adaptsamp.models.kernel": "adaptsamp.models.kernels",
    "adaptsamp.models.lattice": "adaptsamp.models.sparse.lattice",
    "adaptsamp.models.map": "adaptsamp.models.exact.exact_map",
    "adaptsamp.models.quasi_newton": "adaptsamp.models.exact.quasi_newton",
    "adaptsamp.models.reference": "adaptsamp.models.botorch_loop",
    "adaptsamp.models.replicated": "adaptsamp.models.exact.replicated_data",
    "adaptsamp.models.replicated_gp": "adaptsamp.models.exact.replicated_model",
    "adaptsamp.models.sparse_gp": "adaptsamp.models.sparse.sparse_model",
    "adaptsamp.models.sparse_map": "adaptsamp.models.sparse.sparse_map",
    "adaptsamp.online": "adaptsamp.recorded",
    "adaptsamp.online.bags": "adaptsamp.recorded.ros_bags",
    "adaptsamp.online.mapping": "adaptsamp.recorded.survey_map",
    "adaptsamp.online.readers": "adaptsamp.recorded.readers",
    "adaptsamp.online.records": "adaptsamp.recorded.recording",
    "adaptsamp.online.replay": "adaptsamp.recorded.replay",
    "adaptsamp.online.resume": "adaptsamp.session.resume",
    "adaptsamp.online.session": "adaptsamp.session.session",
    "adaptsamp.online.survey": "adaptsamp.recorded.survey",
    "adaptsamp.online.tables": "adaptsamp.recorded.table_files",
    "adaptsamp.online.threads": "adaptsamp.engine.threads",
    "adaptsamp.partition.base": "adaptsamp.partition.partition",
    "adaptsamp.report.localization": "adaptsamp.report.localization_figure",
    "adaptsamp.report.tables": "adaptsamp.report.formatted_tables",
    "adaptsamp.study.components": "adaptsamp.study.registrations",
    "adaptsamp.study.config": "adaptsamp.config.schema",
    "adaptsamp.study.errors": "adaptsamp.config.errors",
    "adaptsamp.study.findings": "adaptsamp.fidelity.findings",
    "adaptsamp.study.loading": "adaptsamp.config.loading",
    "adaptsamp.study.runs": "adaptsamp.runs",
}


class _MovedLoader(importlib.abc.Loader):
    """Gives the module at its new path for an import of its old one."""

    def __init__(self, old: str, new: str) -> None:
        self.old, self.new = old, new

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType:
        warnings.warn(
            f"{self.old} is deprecated; import {self.new}", DeprecationWarning, stacklevel=2
        )
        return importlib.import_module(self.new)

    def exec_module(self, module: ModuleType) -> None:
        pass  # the module at its new path is already executed


class MovedModuleFinder(importlib.abc.MetaPathFinder):
    """Finds each module of :data:`MOVED_MODULES` by its old path."""

    def find_spec(
        self, fullname: str, path: Sequence[str] | None, target: ModuleType | None = None
    ) -> importlib.machinery.ModuleSpec | None:
        new = MOVED_MODULES.get(fullname)
        if new is None:
            return None
        return importlib.machinery.ModuleSpec(fullname, _MovedLoader(fullname, new))


def install() -> None:
    """Put the finder first on ``sys.meta_path`` (once)."""
    if not any(isinstance(f, MovedModuleFinder) for f in sys.meta_path):
        sys.meta_path.insert(0, MovedModuleFinder())


def renamed(module: str, names: Mapping[str, str]) -> Callable[[str], Any]:
    """A module ``__getattr__`` that gives each old name's object with a DeprecationWarning.

    Args:
        module: The module's name, for messages.
        names: Old name -> the dotted path of its object now
            (``"adaptsamp.engine.team_session.TeamSession"``), imported on first use.
    """

    def __getattr__(name: str) -> Any:
        new = names.get(name)
        if new is None:
            raise AttributeError(f"module {module!r} has no attribute {name!r}")
        home, _, attribute = new.rpartition(".")
        warnings.warn(f"{module}.{name} is deprecated; use {new}", DeprecationWarning, stacklevel=2)
        return getattr(importlib.import_module(home), attribute)

    return __getattr__
