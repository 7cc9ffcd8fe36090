"""Binning: at most max_points positions, every measurement kept, centroids, no-op when few."""

from __future__ import annotations

import numpy as np

from adaptsamp.recorded.binning import bin_positions


def test_few_distinct_positions_are_left_alone():
    pts = np.array([[0.0, 0.0], [1.0, 1.0], [0.0, 0.0], [2.0, 0.5]])
    out = bin_positions(pts, np.zeros(2), max_points=3)
    assert out.cell is None and (out.distinct, out.locations) == (3, 3)
    assert out.points is pts


def test_many_positions_snap_to_the_centroids_of_at_most_max_points_cells():
    rng = np.random.default_rng(0)
    pts = rng.uniform([0.0, 0.0], [9.0, 14.0], size=(3000, 2))
    out = bin_positions(pts, np.zeros(2), max_points=400)
    assert out.distinct == 3000 and out.cell is not None
    snapped = np.unique(out.points, axis=0)
    assert len(snapped) == out.locations <= 400
    assert out.locations > 300  # the finest lattice within budget, not a coarse one
    assert out.points.shape == pts.shape  # every measurement kept
    cells = np.floor(pts / out.cell)
    for centroid in snapped[:50]:
        members = (out.points == centroid).all(axis=1)
        np.testing.assert_allclose(pts[members].mean(axis=0), centroid, rtol=0, atol=1e-12)
        assert len(np.unique(cells[members], axis=0)) == 1  # one cell each
    # Moved by less than a cell's diagonal; deterministic.
    assert np.linalg.norm(out.points - pts, axis=1).max() < out.cell * np.sqrt(2)
    again = bin_positions(pts, np.zeros(2), max_points=400)
    assert again.cell == out.cell and np.array_equal(again.points, out.points)
