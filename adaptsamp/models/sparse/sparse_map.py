"""The scalable map backend: a sparse GP on a lattice of inducing points, O(M^2) a sample."""

from __future__ import annotations

import functools
import math
from dataclasses import replace
from functools import cached_property
from typing import Literal

import numpy as np
import torch
from numpy.typing import NDArray
from torch import Tensor

from adaptsamp.models.candidates import CandidateIndex, CandidatePosterior
from adaptsamp.models.exact.fitting import (
    COLD_START_FIRST,
    JUMP_TOLERANCE,
    MAX_ITERATIONS,
    RIVAL_MARGIN,
    FitHistory,
    FitOptions,
)
from adaptsamp.models.exact.likelihood import Standardized, log_posterior_density, log_prior
from adaptsamp.models.exact.replicated_data import ReplicatedData
from adaptsamp.models.interface import (
    BackendOptionError,
    FieldMap,
    MapPrediction,
    ModelSettings,
    check_measurement,
    refuse_kernel,
)
from adaptsamp.models.kernels import MapKernel, separable_kernels
from adaptsamp.models.priors import Hyperparameters
from adaptsamp.models.single_task import normalising_cube
from adaptsamp.models.sparse.collapsed_bound import (
    SparseData,
    SparsePosterior,
    at_measured_points,
    log_bound,
)
from adaptsamp.models.sparse.lattice import AxisIndex, Lattice
from adaptsamp.models.sparse.sparse_model import SparseGP
from adaptsamp.options import Count, NonNegativeCount

Array = NDArray[np.float64]
#: How the sparse map learns its hyperparameters (see :class:`SparseGPMap`).
Learning = Literal["subset", "bound"]
#: The sparse map's defaults, which the ``auto`` backend shares: how it learns (the
#: collapsed bound of all the data: with a lattice of two points per lengthscale its
#: map is the exact map's to 0.2 %, where the exact likelihood of a 1,000-point subset
#: on 400 points was 11 % off; docs/benchmarks.md, "Scale") and the most distinct
#: points a ``subset`` fit sees.
LEARN: Learning = "bound"
SUBSET = 1000
#: Inducing points per lengthscale along each axis, when their count is not set.
INDUCING_PER_LENGTHSCALE = 2
#: The most inducing points a lattice that follows the lengthscale may have (40 x 40).
MAX_INDUCING = 1600
#: A lattice that follows the lengthscale is kept while it is at most this much finer
#: than two points per lengthscale (and not coarser): a lengthscale that moves a little
#: between fits leaves it, and the posterior it holds, as they are.
COARSEN_MARGIN = 1.25
#: The most hyperparameter fits of one refit while the lattice follows the lengthscale:
#: a fit whose lengthscale asks for a finer lattice is repeated on it.
LATTICE_ROUNDS = 3
#: The most memory a sparse map may plan for its `M x M` arrays, in bytes.
MEMORY_LIMIT = 4 * 2**30
#: `M x M` float64 arrays a sparse map holds at its peak (a refit's ``B``, its factor
#: and inverse, the gram's product; an update's ``B^{-1}`` and its successor).
MATRICES = 6


def check_inducing_memory(inducing: int, key: str = "inducing") -> None:
    """Refuse an inducing-point count whose :data:`MATRICES` `M x M` arrays pass
    :data:`MEMORY_LIMIT`.

    Raises:
        BackendOptionError: Naming ``key``.
    """
    need = MATRICES * 8 * inducing**2
    if need > MEMORY_LIMIT:
        raise BackendOptionError(
            key,
            f"{inducing:,} inducing points need {need / 2**30:.1f} GiB for their "
            f"{inducing:,} x {inducing:,} matrices, more than {MEMORY_LIMIT / 2**30:.0f} GiB: "
            "fewer inducing points",
            inducing,
        )


def check_inducing(inducing: int, num_candidates: int) -> None:
    """Refuse an inducing-point count that makes no sense for the candidates.

    Raises:
        BackendOptionError: More inducing points than candidates (the map
            would hold more than it describes: use the exact backend), or
            :data:`MATRICES` `M x M` arrays beyond :data:`MEMORY_LIMIT`.
    """
    if inducing > num_candidates:
        raise BackendOptionError(
            "inducing",
            f"{inducing:,} inducing points for {num_candidates:,} candidates: a sparse map "
            "needs fewer inducing points than candidates (the fast backend is exact)",
            inducing,
        )
    check_inducing_memory(inducing)


def check_lattice_options(inducing: int | None, max_inducing: int, num_candidates: int) -> None:
    """Refuse a fixed count (:func:`check_inducing`) or a bound on a following lattice
    (:func:`check_inducing_memory`) that makes no sense."""
    if inducing is not None:
        check_inducing(inducing, num_candidates)
    else:
        check_inducing_memory(max_inducing, "max_inducing")


def _sqdist(A: Array, B: Array, kernel: MapKernel) -> Array:
    """`a x b` squared distances between the rows of ``A`` and ``B`` (`a x b x d` per axis,
    for a kernel that takes them so)."""
    return kernel.reduce_axes((A[:, None, :] - B[None, :, :]) ** 2)


def _normalised(lattice: Lattice, lower: Array, extent: float) -> Lattice:
    """A lattice in metres in the GP's units."""
    low = torch.from_numpy(lower)
    xs, ys = (lattice.xs - low[0]) / extent, (lattice.ys - low[1]) / extent
    return Lattice(xs, ys, lattice.kernel)


def product_kernels_only(backend: str, kernel: MapKernel) -> str | None:
    """Why a lattice backend cannot take ``kernel`` (not a product over axes), or None."""
    if kernel.separable:
        return None
    names = ", ".join(separable_kernels())
    return (
        f"the {backend} backend takes only kernels that are products over axes ({names}, "
        "with or without ard, and products of those)"
    )


class SparseGPMap(FieldMap):
    """A sparse GP map of the field on a lattice of inducing points (backend ``sparse``).

    SGPR (:mod:`adaptsamp.models.sparse.collapsed_bound`): the posterior of all measurements
    through ``M`` inducing points on a lattice, and between fits every
    measurement is a rank-one update of it, O(M^2 + M cx + ny c) (``cx``
    distinct candidate ``x``, ``ny`` lattice rows), whatever the number of
    samples. A refit costs O(M^3 + M^2 (u_y + cx)) (``u_y`` distinct sampled
    ``y``), after the hyperparameters' fit.

    The hyperparameters are learned (with the fast backend's warm-started fit
    policy) either from the collapsed bound on all the distinct points
    (``learn: bound``, the default; O(M^3 + M^2 u_y) an evaluation, ``u_y``
    distinct sampled ``y``) or from the exact marginal likelihood of a subset
    of them (``learn: subset``: at most ``subset`` of them, every k-th in the
    order they were first sampled, so the subset spans the whole mission;
    O(s^3) a loss evaluation). The bound's optimum is known to be biased
    towards long lengthscales and large noise when the inducing points are
    coarser than the field's features (Bauer et al. 2016); with a fine
    enough lattice (two points per lengthscale) it is the exact one's, and
    the map the exact map's (docs/benchmarks.md, "Scale", has the figures).

    The lattice: ``inducing`` points if set (fixed for the run); by default
    it follows the lengthscale, :data:`INDUCING_PER_LENGTHSCALE` (two) points
    per lengthscale along each axis, edges included, at most
    ``max_inducing`` of them (then ``max_inducing`` points in near-square
    cells) and at most one per candidate. It starts from the cold-start
    lengthscale and is laid anew after a fit whose lengthscale it no longer
    suits (points further apart than half of it, or more than
    :data:`COARSEN_MARGIN` times closer); where a ``bound`` fit's
    lengthscale asks for a finer lattice the fit is repeated on it (at most
    :data:`LATTICE_ROUNDS` fits a refit), since the bound on too coarse a
    lattice prefers lengthscales too long.

    Its BoTorch model is a
    :class:`~adaptsamp.models.sparse.sparse_model.SparseGP`, answering queries at the
    candidates from the posterior the map keeps, and conditioning on new
    observations (pending points, fantasies) exactly. Memory: a few `M x M`
    arrays (:data:`MATRICES`; 900 inducing points: 39 MB, 1,600: 123 MB) and
    vectors of the candidates, which the lattice's product structure keeps from `M x c`.

    Args:
        bounds: `2 x d` Tensor of workspace bounds.
        candidates: `c x d` Tensor of candidate points.
        settings: What every backend shares (priors, refit schedule, surprises, and the
            kernel, which must be a product over axes: the squared exponential).
        inducing: About how many inducing points, on a lattice over the
            workspace, its boundary included (at most one per candidate, and
            their `M x M` matrices within :data:`MEMORY_LIMIT`); None (the
            default): two per lengthscale along each axis, following the fits.
        max_inducing: The most inducing points a lattice that follows the
            lengthscale may have (1,600: 40 x 40 on a square site; within
            :data:`MEMORY_LIMIT`; at most one per candidate whatever it says).
        learn: ``bound`` (the collapsed bound of all the distinct points, the
            default) or ``subset`` (the exact likelihood of at most ``subset`` of them).
        subset: The most distinct points the ``subset`` fits see.
        cold_start_every: Also fit from the cold-start values every ``k``-th
            refit (0: only on a loss jump, as the fast backend also does). A
            cold start from far away can take a hundred evaluations of an
            O(n M^2) bound; warm starts take four or five.

    Raises:
        BackendOptionError: If ``inducing`` makes no sense for the candidates.
        ValueError: If ``settings.kernel`` is not a product over axes.
    """

    @classmethod
    def kernel_refusal(cls, kernel: MapKernel) -> str | None:
        """Kernels that are not products over axes: the lattice's Kronecker structure needs one."""
        return product_kernels_only("sparse", kernel)

    def __init__(
        self,
        bounds: Tensor,
        candidates: Tensor,
        settings: ModelSettings = ModelSettings(),
        *,
        inducing: Count | None = None,
        max_inducing: Count = MAX_INDUCING,
        learn: Learning = LEARN,
        subset: Count = SUBSET,
        cold_start_every: NonNegativeCount = 0,
    ) -> None:
        check_lattice_options(inducing, max_inducing, candidates.shape[0])
        self.kernel = settings.map_kernel
        refuse_kernel(type(self), self.kernel)
        self.learn, self.subset = learn, subset
        self.bounds = bounds
        self.lower, self.extent = normalising_cube(bounds)
        self.candidates = candidates
        self.settings = settings
        self.fixed_inducing = inducing
        self.max_inducing = min(max_inducing, candidates.shape[0])
        lower = self.lower.numpy()
        self.hp = self.kernel.initial_hyperparameters(Hyperparameters.initial())
        self._lay_lattice()
        self.candidate_index = AxisIndex.of((candidates.numpy() - lower) / self.extent)
        options = FitOptions(settings.use_priors, MAX_ITERATIONS, JUMP_TOLERANCE, RIVAL_MARGIN)
        self.fits = FitHistory(options, cold_start_every, COLD_START_FIRST)
        self.data = ReplicatedData(lower, self.extent, np.zeros((0, 2)), pairwise=False)
        self._posterior: SparsePosterior | None = None
        self._pending: list[tuple[Array, float]] = []
        self._residual: float | None = None
        self._predicted: tuple[SparsePosterior, MapPrediction] | None = None
        # Distinct point i (of those looked up so far) is candidate measured[1][k] ...
        self._measured: tuple[list[int], list[int]] = ([], [])
        self._looked_up = 0

    def _lay_lattice(self) -> bool:
        """Lay the lattice the options and the lengthscale ask for; True if it changed."""
        bounds = self.bounds.numpy()
        if self.fixed_inducing is not None:
            lattice = Lattice.over(bounds, self.fixed_inducing, self.kernel)
        else:
            spacing = self.hp.lengthscale * self.extent / INDUCING_PER_LENGTHSCALE
            current = getattr(self, "lattice", None)
            if current is not None:
                gaps = [torch.diff(a).max() for a in (current.xs, current.ys) if len(a) > 1]
                gap = max((float(g) for g in gaps), default=math.inf)
                if spacing / COARSEN_MARGIN <= gap * self.extent <= spacing:
                    return False
            lattice = Lattice.spaced(bounds, spacing, self.max_inducing, self.kernel)
        lattice = _normalised(lattice, self.lower.numpy(), self.extent)
        old = getattr(self, "lattice", None)
        if old is not None and old.shape == lattice.shape:
            return False
        self.lattice = lattice
        self.inducing = lattice.points()
        return True

    @classmethod
    def adopt(
        cls,
        data: ReplicatedData,
        hp: Hyperparameters,
        fits: FitHistory,
        bounds: Tensor,
        candidates: Tensor,
        settings: ModelSettings,
        inducing: int | None,
        subset: int,
        learn: Learning = LEARN,
        max_inducing: int = MAX_INDUCING,
    ) -> SparseGPMap:
        """A sparse map taking over an exact map's data, hyperparameters and fit history
        (its lattice, unless fixed, from their lengthscale)."""
        new = cls(
            bounds,
            candidates,
            settings,
            inducing=inducing,
            max_inducing=max_inducing,
            learn=learn,
            subset=subset,
        )
        data.drop_distances()
        new.data, new.hp = data, hp
        new._lay_lattice()
        new.fits.last, new.fits.count = fits.last, fits.count
        new.fits.evaluations = fits.evaluations
        return new

    @property
    def num_samples(self) -> int:
        """All measurements taken so far."""
        return self.data.num_observations

    @property
    def num_inducing(self) -> int:
        """Inducing points of the grid."""
        return self.inducing.shape[0]

    def _normalise(self, x: Array) -> Array:
        return (x - self.data.lower) / self.data.extent

    def add(self, x: Tensor, y: float) -> None:
        """Add one measurement ``y`` at `d` location ``x``."""
        check_measurement(x, y)
        xs = x.numpy().astype(np.float64)
        self._residual = None
        if self.settings.surprise_residual is not None and self._posterior is not None:
            mean_sd = self.data.standardization()
            mean, var = self._current().predict_point(self._normalise(xs), *mean_sd)
            self._residual = (float(y) - mean) / (mean_sd[1] * np.sqrt(var + self.hp.noise))
        self.data.add(xs, float(y))
        self._pending.append((xs, float(y)))

    def _sparse_data(self) -> SparseData:
        data = self.data
        mean, std = data.standardization()
        return SparseData(
            self.lattice,
            AxisIndex.of(data.points),
            data.counts,
            (data.means - mean) / std,
            float(data.within_ss.sum()) / std**2,
            data.num_observations,
        )

    def _subset_data(self) -> Standardized:
        """The distinct points an exact ``subset`` fit sees, in the units of all the data.

        Every k-th point in the order of first sampling, at most ``subset`` of
        them, with all their measurements; standardised with the mean and std
        of all measurements, so that the hyperparameters mean the same in the
        sparse map.
        """
        data = self.data
        m = data.num_distinct
        keep = np.unique(np.linspace(0, m - 1, min(m, self.subset)).round().astype(int))
        mean, std = data.standardization()
        counts, points = data.counts[keep], data.points[keep]
        return Standardized(
            sqdist=_sqdist(points, points, self.kernel),
            counts=counts,
            means=(data.means[keep] - mean) / std,
            within_ss=float(data.within_ss[keep].sum()) / std**2,
            num_observations=int(counts.sum()),
            y_mean=mean,
            y_std=std,
            points=points,
        )

    def _loss(self) -> float:
        """The fit's loss per datum at the current hyperparameters (for the surprise rule)."""
        if self.learn == "subset":
            subset = self._subset_data()
            value, _ = log_posterior_density(self.hp, subset, self.settings.use_priors, self.kernel)
            return -value / subset.num_observations
        data, post = self.data, self._current()
        mean, std = data.standardization()
        sum_sq = float(data.within_ss.sum() + (data.counts * (data.means - mean) ** 2).sum())
        value = post.log_bound(mean, std, sum_sq / std**2)
        if self.settings.use_priors:
            value += log_prior(post.hp)[0]
        return -value / data.num_observations

    def refit(self) -> bool:
        """Re-learn the hyperparameters if the schedule or a surprise says so; False if the
        fit failed. Otherwise the posterior takes the new measurements as rank-one updates."""
        due = self.settings.refit_due(self.num_samples)
        last = self.fits.last
        if not due and last is not None:
            rise = self._loss() - last.loss if self.settings.surprise_loss is not None else None
            due = self.settings.surprised(self._residual, rise)
        if not due:
            return True
        initial = self.kernel.initial_hyperparameters(Hyperparameters.initial())
        if self.learn == "subset":
            density = functools.partial(log_posterior_density, kernel=self.kernel)
            result = self.fits.fit(self._subset_data(), density, initial=initial)
            if result.ok:
                self.hp = result.hp
                self._lay_lattice()
        else:
            for _ in range(LATTICE_ROUNDS):
                before = self.lattice.size
                result = self.fits.fit(self._sparse_data(), log_bound, initial=initial)
                if not result.ok:
                    break
                self.hp = result.hp
                if not self._lay_lattice() or self.lattice.size <= before:
                    break
        self._posterior, self._pending = None, []
        return result.ok

    def _current(self) -> SparsePosterior:
        """The posterior of all measurements: built after a fit, updated in between."""
        if self._posterior is None:
            self._posterior, self._pending = self._built(), []
        for x, y in self._pending:
            self._posterior = self._posterior.add(self._normalise(x), y)
        self._pending = []
        return self._posterior

    def _built(self) -> SparsePosterior:
        data = self.data
        args = (AxisIndex.of(data.points), data.counts, data.means, self.candidate_index)
        try:
            return SparsePosterior.build(self.hp, self.lattice, *args)
        except np.linalg.LinAlgError:
            # Only reachable with hand-set hyperparameters; nudge the noise up.
            hp = replace(self.hp, noise=self.hp.noise * 10)
            return SparsePosterior.build(hp, self.lattice, *args)

    def _measured_candidates(self) -> tuple[Array, Array]:
        """The distinct points that are candidates and their candidates' indices."""
        points, rows, cols = self.data.raw_points, *self._measured
        for i in range(self._looked_up, points.shape[0]):
            found = self.index.find(torch.from_numpy(points[i : i + 1]))
            if found is not None:
                rows.append(i)
                cols.append(int(found[0]))
        self._looked_up = points.shape[0]
        return np.asarray(rows, dtype=np.int64), np.asarray(cols, dtype=np.int64)

    def predict(self) -> MapPrediction:
        """Posterior mean and variance of ``f`` over the candidates (at the measured ones with
        their residual informed,
        :func:`~adaptsamp.models.sparse.collapsed_bound.at_measured_points`).
        """
        post = self._current()
        if self._predicted is None or self._predicted[0] is not post:
            y_mean, y_std = self.data.standardization()
            mean, var = post.predict(y_mean, y_std)
            rows, cols = self._measured_candidates()
            if rows.size:
                scale = y_std**2
                prior = post.lattice.kernel.prior_variance(post.hp)
                residual = scale * np.maximum(prior - post.prior_explained[cols], 0)
                mean[cols], var[cols] = at_measured_points(
                    mean[cols],
                    var[cols],
                    residual,
                    self.data.counts[rows],
                    self.data.means[rows],
                    scale * post.hp.noise,
                )
            self._predicted = post, MapPrediction(torch.from_numpy(mean), torch.from_numpy(var))
        return self._predicted[1]

    def hyperparameters(self) -> Hyperparameters:
        """The current hyperparameters in metres and raw units."""
        _, std = self.data.standardization()
        return self.hp.to_field_units(self.extent, std**2)

    def model(self) -> SparseGP:
        """The current posterior as a BoTorch model (for acquisition functions)."""
        prediction, post = self.predict(), self._current()
        kept = CandidatePosterior(self.index, prediction.mean, prediction.variance)
        mean, std = self.data.standardization()
        return SparseGP(post, self.lower, self.extent, mean, std, kept)

    @cached_property
    def index(self) -> CandidateIndex:
        """Where query points sit among the candidates (built on first use)."""
        return CandidateIndex(self.candidates)
