"""Components registered at run time in the calling process reach the workers, or the
study refuses to start, saying what to do (never a silent success with nothing run)."""

import dataclasses
import json
import os
import pickle
import subprocess
import sys
import textwrap

import pytest

from adaptsamp.acquisition import VARIANTS, WeightedVariant
from adaptsamp.study import ConfigError
from adaptsamp.study.registrations import Registration, install, registrations
from tests.conftest import small_study

#: A variant made of a built-in class: its registration travels by reference.
PORTABLE = 'VARIANTS.add("UCB4", WeightedVariant, alpha=0.3, beta=0.7)'
#: A variant whose class exists only in the calling script.
LOCAL = """
class Greedy(WeightedVariant):
    pass
VARIANTS.add("UCB4", Greedy, alpha=1.0, beta=0.0)
"""

SCRIPT = """
import json, sys
from adaptsamp import run_study
from adaptsamp.acquisition import VARIANTS, WeightedVariant
from adaptsamp.study import ConfigError
{register}
cfg, out, executor = json.loads(sys.argv[1]), sys.argv[2], sys.argv[3]
try:
    results = run_study(cfg, out, jobs=2, executor=executor, progress=False)
except ConfigError as err:
    print(err, file=sys.stderr)
    sys.exit(2)
print(json.dumps(dict(ok=results.ok, failed=len(results.failed), pending=len(results.pending),
                      errors=sorted({{str(r.error) for r in results.manifest.runs}}))))
"""


def study() -> str:
    cfg = small_study(["RW"], ["MaxMean", "UCB4"], battery=20.0)
    cfg["sweep"]["sources"] = [[4, 7], [0, 14]]
    return json.dumps(cfg)


def run_script(how, register, out, executor="process"):
    code = textwrap.dedent(SCRIPT.format(register=register))
    args = [study(), str(out), executor]
    if how == "python -c":
        cmd, stdin = [sys.executable, "-c", code, *args], None
    else:  # a script piped on standard input
        cmd, stdin = [sys.executable, "-", *args], code
    return subprocess.run(cmd, input=stdin, capture_output=True, text=True, timeout=240)


@pytest.mark.slow
def test_a_registration_made_with_python_c_reaches_the_pool_workers(tmp_path):
    res = run_script("python -c", PORTABLE, tmp_path / "out")
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout) == {"ok": True, "failed": 0, "pending": 0, "errors": ["None"]}
    assert len(list((tmp_path / "out" / "runs").glob("*.parquet"))) == 4


@pytest.mark.slow
def test_a_class_defined_with_python_c_is_refused_before_anything_is_written(tmp_path):
    res = run_script("python -c", LOCAL, tmp_path / "out")
    assert res.returncode == 2, res.stderr
    (line,) = res.stderr.strip().splitlines()
    assert line.startswith("variant 'UCB4' cannot reach the worker processes: it is defined in ")
    assert "importable" not in line and "executor='serial'" in line
    assert "a module the workers can import" in line
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_a_class_defined_with_python_c_runs_with_the_serial_executor(tmp_path):
    res = run_script("python -c", LOCAL, tmp_path / "out", executor="serial")
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout)["ok"] is True


@pytest.mark.slow
@pytest.mark.parametrize("register", [PORTABLE, LOCAL], ids=["portable", "local"])
def test_a_script_piped_on_stdin_cannot_start_pool_workers_and_is_told_so(register, tmp_path):
    res = run_script("stdin", register, tmp_path / "out")
    assert res.returncode == 2, res.stderr
    (line,) = res.stderr.strip().splitlines()
    assert "standard input" in line and "executor='serial'" in line
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_a_script_piped_on_stdin_runs_with_the_serial_executor(tmp_path):
    res = run_script("stdin", LOCAL, tmp_path / "out", executor="serial")
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout)["ok"] is True


def test_registrations_ship_by_reference_and_install_what_is_missing():
    used = [("variant", "MaxMean"), ("field", "wifi"), ("partition", "voronoi")]
    shipped = registrations(used)
    assert [(r.kind, r.name) for r in shipped] == sorted(used)
    assert pickle.loads(pickle.dumps(shipped)) == shipped
    entry = VARIANTS.entry("MaxVar")
    new = dataclasses.replace(Registration.of("variant", entry), name="test_installed_variant")
    install([new, *shipped])  # adds the one it lacks, leaves the others
    assert VARIANTS.entry("test_installed_variant").defaults() == entry.defaults()
    assert VARIANTS.entry("MaxVar") is entry


def test_a_lambda_cannot_travel_and_a_study_using_it_is_refused():
    VARIANTS.add("test_lambda_variant", lambda: WeightedVariant(1.0, 0.0))
    registrations([("variant", "MaxMean")])  # a study that does not use it is not concerned
    with pytest.raises(ConfigError, match="variant 'test_lambda_variant' cannot reach"):
        registrations([("variant", "test_lambda_variant")])


#: A user's module, as the README's one-line registration has it: a BoTorch acquisition
#: class of the variants' constructor shape, registered with ``acquisition_variant``.
USER_MODULE = '''
from botorch.acquisition.analytic import PosteriorMean

from adaptsamp.acquisition import VARIANTS, acquisition_variant
from adaptsamp.options import Finite


class BestMeanPI(PosteriorMean):
    """The posterior mean shifted by ``offset`` (a made-up acquisition of the right shape).

    Args:
        offset: Added to the mean.
    """

    def __init__(self, model, candidates, pending=None, *, offset: Finite = 0.0):
        super().__init__(model)
        self.offset = offset

    def forward(self, X):
        return super().forward(X) + self.offset


VARIANTS.add("BestMeanPI", acquisition_variant(BestMeanPI))
'''

USER_SCRIPT = """
import json, sys
import my_acq  # registers BestMeanPI
from adaptsamp import run_study
from adaptsamp.study import ConfigError
if __name__ == "__main__":
    cfg, out = json.loads(sys.argv[1]), sys.argv[2]
    try:
        results = run_study(cfg, out, jobs=2, progress=False)
    except ConfigError as err:
        print(err, file=sys.stderr)
        sys.exit(2)
    print(json.dumps(dict(ok=results.ok, variants=sorted(set(results.steps["variant"])))))
"""


@pytest.mark.slow
def test_the_readme_one_line_registration_runs_on_the_process_pool(tmp_path):
    """``VARIANTS.add(name, acquisition_variant(Cls))`` in an importable module: the pool's
    workers get the variant by reference (the class's module and name)."""
    (tmp_path / "my_acq.py").write_text(USER_MODULE)
    (tmp_path / "script.py").write_text(textwrap.dedent(USER_SCRIPT))
    cfg = small_study(["RW"], [{"name": "BestMeanPI", "offset": 1.0}, "MaxMean"], battery=20.0)
    cfg["sweep"]["sources"] = [[4, 7], [0, 14]]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), *sys.path])}
    res = subprocess.run(
        [sys.executable, str(tmp_path / "script.py"), json.dumps(cfg), str(tmp_path / "out")],
        capture_output=True,
        text=True,
        timeout=240,
        env=env,
        cwd=tmp_path,
    )
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout) == {"ok": True, "variants": ["BestMeanPI(offset=1)", "MaxMean"]}
    assert len(list((tmp_path / "out" / "runs").glob("*.parquet"))) == 4


def test_an_acquisition_variant_pickles_by_reference_and_compares_equal():
    from adaptsamp.acquisition import UCB, acquisition_variant

    factory = acquisition_variant(UCB)
    copy = pickle.loads(pickle.dumps(factory))
    assert copy == factory and hash(copy) == hash(factory)
    assert b"UCB" in pickle.dumps(factory)  # the class by its module and name
    assert copy(beta=4.0).options == {"beta": 4.0}
    assert VARIANTS.entry("UCB").options.model_fields["beta"].default == 2.0
