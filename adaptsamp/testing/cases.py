"""Conformance test mixins: what every field, motion, cost model, acquisition and map must do."""

from __future__ import annotations

import math
import unittest
from abc import abstractmethod
from typing import Any

import torch
from botorch.acquisition import AcquisitionFunction, PosteriorMean
from botorch.models.model import Model
from botorch.optim import optimize_acqf_discrete
from botorch.sampling.normal import SobolQMCNormalSampler
from torch import Tensor

from adaptsamp.acquisition.standard import (
    UCB,
    IntegratedVariance,
    MaxValueEntropy,
    PosteriorStdDev,
)
from adaptsamp.fields import Field, WiFiPathLoss
from adaptsamp.models import FieldMap, GPMap, ModelSettings
from adaptsamp.robots import Battery, CostModel, Leg, MotionModel
from adaptsamp.workspace import DTYPE, Workspace

D = DTYPE
WORKSPACE = Workspace()


class FieldTestCase:
    """Mix into ``unittest.TestCase``; implement :meth:`create_field`."""

    assertEqual: Any
    assertTrue: Any

    @abstractmethod
    def create_field(self) -> Field:
        """The field under test, over :data:`WORKSPACE`."""

    def test_truth_shape_dtype_and_finiteness(self) -> None:
        field = self.create_field()
        X = WORKSPACE.candidates()
        values = field.evaluate_true(X)
        self.assertEqual(values.shape, (X.shape[0],))
        self.assertEqual(values.dtype, D)
        self.assertTrue(bool(torch.isfinite(values).all()))
        self.assertEqual(field.evaluate_true(X.reshape(10, 15, 2)).shape, (10, 15))

    def test_noise_is_seeded_and_has_its_variance(self) -> None:
        field = self.create_field()
        X = torch.full((4000, 2), 3.0, dtype=D)
        a = field(X, generator=torch.Generator().manual_seed(0))
        b = field(X, generator=torch.Generator().manual_seed(0))
        self.assertTrue(torch.equal(a, b))
        resid = a - field.evaluate_true(X)
        if field.noise_variance > 0:
            ratio = resid.var().item() / field.noise_variance
            self.assertTrue(0.85 < ratio < 1.15, f"noise variance ratio {ratio}")

    def test_sources_lie_in_the_workspace(self) -> None:
        sources = self.create_field().sources
        self.assertEqual(sources.shape[-1], 2)
        if sources.numel():
            self.assertTrue(bool(WORKSPACE.contains(sources).all()))

    def test_declares_the_unit_of_its_values(self) -> None:
        field = self.create_field()
        declared = "unit" in vars(field) or any(
            "unit" in vars(c) for c in type(field).__mro__ if c not in (Field, object)
        )
        self.assertTrue(
            declared,
            f"{type(field).__name__} does not declare its unit: set the class attribute "
            "unit = 'dBm' (or whatever its values are in; '' for a quantity without one), "
            "so the report labels its figures",
        )
        self.assertTrue(isinstance(field.unit, str), f"unit must be text, got {field.unit!r}")


class MotionModelTestCase:
    """Mix into ``unittest.TestCase``; implement :meth:`create_motion_model`."""

    assertEqual: Any
    assertTrue: Any

    @abstractmethod
    def create_motion_model(self) -> MotionModel:
        """The motion model under test."""

    def test_legs_start_and_end_where_asked(self) -> None:
        motion = self.create_motion_model()
        a, b = torch.tensor([1.0, 2.0], dtype=D), torch.tensor([4.0, 6.0], dtype=D)
        leg = motion.leg(a, b)
        self.assertTrue(leg.length >= 5.0 - 1e-9, "a leg is never shorter than the straight line")
        self.assertTrue(leg.duration > 0)
        self.assertTrue(torch.allclose(motion.position(leg, 0.0), a))
        self.assertTrue(torch.allclose(motion.position(leg, leg.duration), b))
        self.assertTrue(torch.allclose(motion.position(leg, leg.duration * 10), b))

    def test_staying_put_is_free(self) -> None:
        motion = self.create_motion_model()
        a = torch.tensor([1.0, 2.0], dtype=D)
        leg = motion.leg(a, a)
        self.assertEqual((leg.length, leg.duration), (0.0, 0.0))


class CostModelTestCase:
    """Mix into ``unittest.TestCase``; implement :meth:`create_cost_model`."""

    assertTrue: Any

    @abstractmethod
    def create_cost_model(self) -> CostModel:
        """The cost model under test."""

    def test_battery_never_overspends(self) -> None:
        battery = Battery(self.create_cost_model(), sample_time_s=1.0)
        leg = Leg(torch.zeros(2, dtype=D), torch.ones(2, dtype=D), math.sqrt(2), 1.0)
        spent = 0.0
        for _ in range(100_000):
            if not battery.can_afford(leg):
                break
            spent += battery.spend(leg)
        self.assertTrue(battery.remaining >= -1e-9)
        self.assertTrue(spent <= battery.model.budget + 1e-9)
        self.assertTrue(math.isfinite(battery.model.budget) and battery.model.budget > 0)

    def test_costs_are_finite_and_a_measurement_is_never_free(self) -> None:
        model = self.create_cost_model()
        here = torch.zeros(2, dtype=D)
        stay = Leg(here, here, 0.0, 0.0)
        move = Leg(here, torch.tensor([3.0, 4.0], dtype=D), 5.0, 2.0)
        self.assertTrue(model.cost(stay, 1.0) > 0, "measuring where one stands must cost")
        self.assertTrue(math.isfinite(model.cost(move, 1.0)))
        self.assertTrue(model.cost(move, 1.0) >= model.cost(stay, 1.0), "moving never refunds")
        self.assertTrue(isinstance(model.unit, str) and model.unit, "say the budget's unit")


class AcquisitionTestCase:
    """Mix into ``unittest.TestCase``; implement :meth:`create_acquisition`."""

    assertEqual: Any
    assertTrue: Any

    @abstractmethod
    def create_acquisition(self, model: Model) -> AcquisitionFunction:
        """The acquisition under test, on ``model``."""

    def _model(self) -> Model:
        m = GPMap(WORKSPACE.bounds, WORKSPACE.candidates())
        for x, y in [((1.0, 1.0), -50.0), ((8.0, 12.0), -60.0), ((4.0, 7.0), -30.0)]:
            m.add(torch.tensor(x, dtype=D), y)
        m.refit()
        return m.model()

    def test_batch_shape_and_discrete_optimisation(self) -> None:
        acqf = self.create_acquisition(self._model())
        C = WORKSPACE.candidates()
        values = acqf(C.unsqueeze(-2))
        self.assertEqual(values.shape, (C.shape[0],))
        self.assertTrue(bool(torch.isfinite(values).all()))
        best, _ = optimize_acqf_discrete(acqf, q=1, choices=C)
        self.assertTrue(torch.equal(best[0], C[int(values.argmax())]))


class MapBackendTestCase:
    """Mix into ``unittest.TestCase``; implement :meth:`create_map`.

    The contract of a map backend: counts, schedule, shapes and dtypes,
    finite values, a BoTorch model that agrees with the predictions and
    stays a snapshot, non-finite measurements refused, and determinism. Its
    model conditions on observations and fantasises as BoTorch's models do
    (batch shapes included), which the acquisitions need for the team's
    pending points; a map whose model does not set
    :attr:`conditions_on_observations` to False.
    """

    #: Whether the map's BoTorch model conditions on observations and fantasises.
    conditions_on_observations = True

    assertEqual: Any
    assertTrue: Any
    assertRaises: Any
    assertFalse: Any

    @abstractmethod
    def create_map(self, bounds: Tensor, candidates: Tensor, settings: ModelSettings) -> FieldMap:
        """The backend's map over :data:`WORKSPACE` with ``settings``."""

    def _samples(self, n: int = 24, seed: int = 0) -> tuple[Tensor, Tensor]:
        """``n`` noisy Wi-Fi measurements at candidates, the first point measured thrice."""
        g = torch.Generator().manual_seed(seed)
        C = WORKSPACE.candidates()
        X = C[torch.randperm(len(C), generator=g)[: n - 2]]
        X = torch.cat([X, X[:1], X[:1]])
        field = WiFiPathLoss(WORKSPACE.bounds, source=(4.0, 7.0))
        return X, field(X, generator=g)

    def _filled(self, settings: ModelSettings | None = None, n: int = 24) -> FieldMap:
        m = self.create_map(WORKSPACE.bounds, WORKSPACE.candidates(), settings or ModelSettings())
        X, Y = self._samples(n)
        for x, y in zip(X, Y, strict=True):
            m.add(x, float(y))
        self.assertTrue(m.refit())
        return m

    def test_counts_every_measurement(self) -> None:
        m = self.create_map(WORKSPACE.bounds, WORKSPACE.candidates(), ModelSettings())
        self.assertEqual(m.num_samples, 0)
        X, Y = self._samples(8)
        for i, (x, y) in enumerate(zip(X, Y, strict=True)):
            m.add(x, float(y))
            self.assertEqual(m.num_samples, i + 1)  # replicates count too

    def test_refits_only_when_scheduled(self) -> None:
        m = self.create_map(WORKSPACE.bounds, WORKSPACE.candidates(), ModelSettings(refit_every=4))
        X, Y = self._samples(13)
        lengthscales = []
        for x, y in zip(X, Y, strict=True):
            m.add(x, float(y))
            self.assertTrue(m.refit())
            lengthscales.append(m.hyperparameters().lengthscale)
        for n, value in enumerate(lengthscales[1:], start=2):
            if not ModelSettings(refit_every=4).refit_due(n):
                self.assertEqual(value, lengthscales[n - 2], f"refit off schedule at {n}")
        self.assertTrue(lengthscales[-1] != lengthscales[0], "the scheduled fits learn")

    def test_prediction_shapes_dtypes_and_finite_values(self) -> None:
        m = self._filled()
        pred = m.predict()
        c = WORKSPACE.candidates().shape[0]
        for values in (pred.mean, pred.variance):
            self.assertEqual(values.shape, (c,))
            self.assertEqual(values.dtype, D)
            self.assertTrue(bool(torch.isfinite(values).all()))
        self.assertTrue(bool((pred.variance > 0).all()))
        hp = m.hyperparameters()
        for value in (hp.lengthscale, hp.outputscale, hp.noise):
            self.assertTrue(math.isfinite(value) and value > 0)

    def test_learns_the_field(self) -> None:
        m = self._filled(n=40)
        truth = WiFiPathLoss(WORKSPACE.bounds, source=(4.0, 7.0)).evaluate_true(
            WORKSPACE.candidates()
        )
        error = float((m.predict().mean - truth).pow(2).mean().sqrt())
        flat = float((truth - truth.mean()).pow(2).mean().sqrt())
        self.assertTrue(error < 0.5 * flat, f"map RMSE {error:.3f} vs flat {flat:.3f}")

    def test_model_agrees_with_predict_and_runs_botorch(self) -> None:
        m = self._filled()
        C = WORKSPACE.candidates()
        model, pred = m.model(), m.predict()
        self.assertEqual(model.num_outputs, 1)
        with torch.no_grad():
            post: Any = model.posterior(C.unsqueeze(-2))
            joint: Any = model.posterior(C[:3])
        self.assertEqual(post.mean.shape, (C.shape[0], 1, 1))
        torch.testing.assert_close(post.mean.reshape(-1), pred.mean, rtol=1e-6, atol=1e-6)
        torch.testing.assert_close(post.variance.reshape(-1), pred.variance, rtol=1e-6, atol=1e-6)
        cov = joint.distribution.covariance_matrix
        self.assertEqual(cov.shape, (3, 3))
        torch.testing.assert_close(cov, cov.T)
        self.assertTrue(bool((torch.linalg.eigvalsh(cov) > 0).all()))
        best, _ = optimize_acqf_discrete(PosteriorMean(model), q=1, choices=C)
        self.assertTrue(torch.equal(best[0], C[int(pred.mean.argmax())]))

    def test_model_is_a_snapshot(self) -> None:
        m = self._filled()
        C = WORKSPACE.candidates()
        model = m.model()

        def mean() -> Tensor:
            with torch.no_grad():
                post: Any = model.posterior(C.unsqueeze(-2))
            return post.mean

        before = mean()
        m.add(C[0], -20.0)
        m.refit()
        self.assertTrue(torch.equal(mean(), before))

    def _conditioning_model(self) -> tuple[Any, Tensor]:
        """A filled map's model and two of its candidates that were not measured."""
        if not self.conditions_on_observations:
            raise unittest.SkipTest("this map's model does not condition on observations")
        m = self._filled()
        X, _ = self._samples()
        C = WORKSPACE.candidates()
        unmeasured = [c for c in C if not bool((c == X).all(-1).any())]
        return m.model(), torch.stack([unmeasured[3], unmeasured[40]])

    def test_conditions_on_pending_points_as_a_kriging_believer(self) -> None:
        model, pending = self._conditioning_model()
        C = WORKSPACE.candidates()
        with torch.no_grad():
            before: Any = model.posterior(C.unsqueeze(-2))
            believed = model.posterior(pending).mean
            conditioned = model.condition_on_observations(pending, believed)
            after: Any = conditioned.posterior(C.unsqueeze(-2))
            joint: Any = conditioned.posterior(C[:3])
            again: Any = model.posterior(C.unsqueeze(-2))
            one_by_one = model.condition_on_observations(pending[:1], believed[:1])
            one_by_one = one_by_one.condition_on_observations(pending[1:], believed[1:])
            stepwise: Any = one_by_one.posterior(C.unsqueeze(-2))
        self.assertEqual(after.mean.shape, (C.shape[0], 1, 1))
        # Observing the posterior mean moves no mean and lowers variances, most at the points.
        torch.testing.assert_close(after.mean, before.mean, rtol=1e-6, atol=1e-6)
        self.assertTrue(bool((after.variance <= before.variance * (1 + 1e-9) + 1e-12).all()))
        at = [int((p == C).all(-1).nonzero()) for p in pending]
        self.assertTrue(bool((after.variance[at] < 0.9 * before.variance[at]).all()))
        # Conditioning twice is conditioning once on both; the model itself is unchanged.
        torch.testing.assert_close(stepwise.variance, after.variance, rtol=1e-6, atol=1e-9)
        self.assertTrue(torch.equal(again.variance, before.variance))
        cov = joint.distribution.covariance_matrix
        self.assertEqual(cov.shape, (3, 3))
        torch.testing.assert_close(cov, cov.T)
        self.assertTrue(bool((torch.linalg.eigvalsh(cov) > 0).all()))

    def test_fantasises_a_batch_of_models(self) -> None:
        model, pending = self._conditioning_model()
        C = WORKSPACE.candidates()
        X = torch.stack([pending, C[:2], C[10:12]])  # 3 x 2 x d
        sampler = SobolQMCNormalSampler(sample_shape=torch.Size([4]), seed=0)
        with torch.no_grad():
            fantasies: Any = model.fantasize(X, sampler)
            post: Any = fantasies.posterior(C[:15].reshape(3, 5, 2))
            single: Any = fantasies.posterior(C[:3].reshape(3, 1, 1, 1, 2))
            believed = model.posterior(X[0]).mean
            first: Any = model.condition_on_observations(X[0], believed).posterior(C[:5])
        self.assertEqual(tuple(fantasies.batch_shape), (4, 3))
        self.assertEqual(post.mean.shape, (4, 3, 5, 1))
        self.assertEqual(single.mean.shape, (3, 4, 3, 1, 1))
        self.assertTrue(bool(torch.isfinite(post.mean).all() and (post.variance > 0).all()))
        # The fantasised values move the means, never the variances (a Gaussian posterior).
        self.assertTrue(bool((post.mean[0] != post.mean[1]).any()))
        for k in range(4):
            torch.testing.assert_close(post.variance[k, 0], first.variance, rtol=1e-6, atol=1e-9)

    def test_acquisitions_take_pending_points(self) -> None:
        model, pending = self._conditioning_model()
        C = WORKSPACE.candidates()
        for make in (UCB, PosteriorStdDev, IntegratedVariance, MaxValueEntropy):
            options: dict[str, Any] = {"beta": 4.0} if make is UCB else {}
            if make is MaxValueEntropy:
                options = {"num_mv_samples": 4, "num_y_samples": 32, "num_fantasies": 4}
            with torch.no_grad():
                free = make(model, C, None, **options)(C.unsqueeze(-2))
                held = make(model, C, pending, **options)(C.unsqueeze(-2))
            name = make.__name__
            self.assertEqual(held.shape, (C.shape[0],), name)
            self.assertTrue(bool(torch.isfinite(held).all()), name)
            self.assertFalse(torch.equal(held, free), f"{name} ignores the pending points")
            if make in (UCB, PosteriorStdDev):
                # The pending points' own value falls: they are as good as measured.
                at = [int((p == C).all(-1).nonzero()) for p in pending]
                self.assertTrue(bool((held[at] < free[at]).all()), name)

    def test_refuses_non_finite_measurements(self) -> None:
        m = self._filled(n=6)
        x = WORKSPACE.candidates()[5]
        for bad in (math.nan, math.inf, -math.inf):
            with self.assertRaises(ValueError):
                m.add(x, bad)
        with self.assertRaises(ValueError):
            m.add(torch.tensor([math.nan, 1.0], dtype=D), -40.0)
        self.assertEqual(m.num_samples, 6)

    def test_deterministic(self) -> None:
        a, b = self._filled(), self._filled()
        pa, pb = a.predict(), b.predict()
        self.assertTrue(torch.equal(pa.mean, pb.mean) and torch.equal(pa.variance, pb.variance))
        self.assertEqual(a.hyperparameters(), b.hyperparameters())
