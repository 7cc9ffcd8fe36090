"""A bad kernel in a config, or one its backend cannot take, is refused at its key (exit 2,
one line, nothing written)."""

from pathlib import Path

import pytest

from adaptsamp.cli import main
from adaptsamp.study import expand, load_study

QUICK = Path(__file__).resolve().parents[2] / "configs" / "quick.yaml"
KNOWN = (
    "known: attentive, gibbs, matern, matern12, matern32, matern52, product, "
    "rational_quadratic, se, sum"
)


@pytest.mark.parametrize(
    ("override", "expected"),
    [
        ("model.kernel=rbf", f"model.kernel: unknown kernel 'rbf'; {KNOWN}"),
        (
            "model.kernel={name: sum, kernels: [se, {name: nope}]}",
            "model.kernel.kernels[1]: unknown kernel 'nope'",
        ),
        (
            "model.kernel={name: matern, nu: 2, ard: true}",
            "model.kernel.nu: must be 0.5, 1.5 or 2.5, got 2",
        ),
        (
            "model.kernel={name: sum, kernels: [se, {name: matern, nu: 3}]}",
            "model.kernel.kernels[1].nu: must be 0.5, 1.5 or 2.5, got 3",
        ),
        ("model.kernel={name: sum, kernels: [se]}", "model.kernel.kernels: must have at least 2"),
        ("model.kernel={name: se, ard: 1}", "model.kernel.ard: must be true or false, got 1"),
        ("model.kernel={name: rational_quadratic, alpha: -1}", "model.kernel.alpha: must be > 0"),
        (
            "model.kernel={name: rational_quadratic, alpha: .nan}",
            "model.kernel.alpha: must be a finite number, got .nan",
        ),
        (
            "model={kernel: {name: gibbs, centres: 1}, backend: botorch}",
            "model.kernel.centres: must be >= 2, got 1",
        ),
        (
            "model.backend.hyperparameters={lengthscale: -1, outputscale: 1, noise: 1}",
            "model.backend.hyperparameters.lengthscale: must be > 0, got -1",
        ),
        (
            "model={kernel: {name: se, ard: true}, "
            "backend: {hyperparameters: {lengthscale: [1, .nan], outputscale: 1, noise: 1}}}",
            "model.backend.hyperparameters.lengthscale[1]: must be a finite number, got .nan",
        ),
        (
            "model={kernel: {name: se, ard: true}, "
            "backend: {hyperparameters: {lengthscale: [1, 2, 3], outputscale: 1, noise: 1}}}",
            "model.backend.hyperparameters.lengthscale: needs one lengthscale per axis (2), got 3",
        ),
        (
            "model.backend.hyperparameters={lengthscale: [1, 2], outputscale: 1, noise: 1}",
            "model.backend.hyperparameters.lengthscale: a list of lengthscales (one per axis) "
            "needs a kernel with ard: true",
        ),
        (
            "model={kernel: {name: sum, kernels: [se, matern]}, backend: {hyperparameters: libgp}}",
            "model.backend.hyperparameters: fixed values give a lengthscale, a signal variance "
            "and the noise; this kernel also has k2.lengthscale, k2.outputscale: learn them",
        ),
        (
            "model={kernel: {name: sum, kernels: [se, se]}, backend: sparse}",
            "model.kernel: the sparse backend takes only kernels that are products over axes",
        ),
        (
            "scenarios.RW.model={kernel: gibbs, backend: auto}",
            "scenarios.RW.model.kernel: the auto backend takes only kernels that are products",
        ),
        (
            "model={kernel: {name: product, kernels: [se, matern32]}, backend: sparse}",
            "model.kernel: the sparse backend takes only kernels that are products over axes",
        ),
    ],
)
def test_a_bad_kernel_exits_2_naming_its_key(override, expected, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", str(QUICK), "--set", override, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert expected in err, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not out.exists()


@pytest.mark.parametrize(
    "override",
    [
        "model.kernel={name: rational_quadratic, alpha: 2.0, ard: true}",
        "model={kernel: {name: product, kernels: [se, {name: se, ard: true}]}, backend: sparse}",
        "model={kernel: {name: sum, kernels: [se, matern12]}, backend: botorch}",
        "model={kernel: {name: gibbs, centres: 3}, backend: botorch}",
        "model={kernel: {name: matern, nu: 1.5, ard: true}, "
        "backend: {hyperparameters: {lengthscale: [2, 3], outputscale: 10, noise: 1}}}",
    ],
)
def test_a_kernel_its_backend_takes_is_accepted(override):
    study = load_study(QUICK, [override])
    assert expand(study)
