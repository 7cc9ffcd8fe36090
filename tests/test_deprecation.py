"""Old import paths and renamed names keep working for one release, each with a warning."""

import importlib
import pickle
import subprocess
import sys

import pytest

from adaptsamp.deprecation import MOVED_MODULES


@pytest.mark.slow
def test_an_old_module_path_warns_and_gives_the_module():
    # A fresh interpreter: every old path must be found, not taken from sys.modules.
    code = (
        "import importlib, warnings\n"
        "from adaptsamp.deprecation import MOVED_MODULES\n"
        "for old, new in sorted(MOVED_MODULES.items()):\n"
        "    with warnings.catch_warnings(record=True) as caught:\n"
        "        warnings.simplefilter('always')\n"
        "        module = importlib.import_module(old)\n"
        "    assert module is importlib.import_module(new), old\n"
        "    said = [str(w.message) for w in caught if w.category is DeprecationWarning]\n"
        "    assert f'{old} is deprecated; import {new}' in said, (old, said)\n"
        "print(len(MOVED_MODULES))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], check=True, timeout=300, capture_output=True, text=True
    )
    assert int(out.stdout) == len(MOVED_MODULES) > 40


def test_every_new_path_exists():
    for new in MOVED_MODULES.values():
        importlib.import_module(new)


@pytest.mark.parametrize(
    ("module", "old", "new"),
    [
        ("adaptsamp.engine", "Session", "adaptsamp.engine.team_session.TeamSession"),
        ("adaptsamp.engine.team_session", "Session", "adaptsamp.engine.team_session.TeamSession"),
        ("adaptsamp.report", "Selection", "adaptsamp.report.writer.MapSelection"),
        ("adaptsamp.config.errors", "Problem", "adaptsamp.located.LocatedError"),
        ("adaptsamp.models.exact", "log_prior", "adaptsamp.models.exact.likelihood.log_prior"),
        (
            "adaptsamp.models.sparse",
            "SparseData",
            "adaptsamp.models.sparse.collapsed_bound.SparseData",
        ),
    ],
)
def test_a_renamed_name_warns_and_gives_the_object(module, old, new):
    home, _, name = new.rpartition(".")
    with pytest.warns(DeprecationWarning, match=new.replace(".", r"\.")):
        obj = getattr(importlib.import_module(module), old)
    assert obj is getattr(importlib.import_module(home), name)


def test_an_unknown_name_is_still_an_attribute_error():
    with pytest.raises(AttributeError):
        importlib.import_module("adaptsamp.engine").NoSuchThing  # noqa: B018


def test_a_pickle_made_under_an_old_path_loads():
    from adaptsamp.models.interface import ModelSettings

    settings = ModelSettings(refit_every=3)
    text = pickle.dumps(settings, protocol=0)  # protocol 0 names the module as plain text
    assert b"adaptsamp.models.interface" in text
    old = text.replace(b"adaptsamp.models.interface", b"adaptsamp.models.base")
    with pytest.warns(DeprecationWarning, match="adaptsamp.models.base is deprecated"):
        assert pickle.loads(old) == settings
