"""fair_points on dense noisy closed curves (issue 28: "no inflection the data does not
need"): 2000 points with Gaussian noise in both coordinates about 2.6 x below their
spacing, tol = 3 x noise.  There the points stray along the curve too (about 6 % of the
chords go backwards), and the sign projection, moving points along the normals only,
folded the polygon: 144 sign changes were left on the limacon.  The census is
``python -m benchmarks --only fairing_guarantees`` (dense noisy closed curves)."""

import numpy as np
import pytest

from benchmarks.bench_fairing_guarantees import dense_closed, half_ellipse
from geomspline.core.turns import count_inflections, crossing_chords
from geomspline.fairing import fair_points

SIGMA, TOL = 2e-3, 6e-3


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize("shape", ["dimpled limacon", "ellipse 2:1"])
def test_dense_closed_curve_within_tol_of_its_truth_keeps_only_its_inflections(shape):
    """Noise cut at 0.95 tol, so the clean curve lies within tol of every point: no more
    sign changes than it has (limacon 2, ellipse 0; before 46 and 120), every move within
    the radius, no crossing."""
    q, p = dense_closed(shape, 2000, SIGMA, cut=0.95 * TOL)
    res = fair_points(q, TOL, closed=True)
    assert res.inflections_after <= count_inflections(p, closed=True), res.inflections_after
    assert res.max_displacement <= res.radius
    assert len(crossing_chords(res.points, True)) == 0


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_a_smoother_fits_own_sign_changes_are_not_kept():
    """Noise seed 3 of the limacon (cut at 0.95 tol): the smoothest fit tried (8 x n
    sigma^2) has 4 sign changes, the next (4 x) the dimple's 2, and the discs allow both;
    the fewer are kept (before 4)."""
    q, p = dense_closed("dimpled limacon", 2000, SIGMA, cut=0.95 * TOL, seed=3)
    res = fair_points(q, TOL, closed=True)
    assert res.inflections_after == count_inflections(p, closed=True) == 2
    assert res.max_displacement <= res.radius and len(crossing_chords(res.points, True)) == 0


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_dense_limacon_with_uncut_noise_keeps_only_its_dimple():
    """The lead's draw (seed 1, noise not cut): the dimple's 2 sign changes remain, no
    more (before 144)."""
    q, p = dense_closed("dimpled limacon", 2000, SIGMA)
    res = fair_points(q, TOL, closed=True)
    assert res.inflections_after == count_inflections(p, closed=True) == 2
    assert res.max_displacement <= res.radius


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_dense_flower_within_tol_of_its_truth_keeps_only_its_inflections():
    """The five-lobed flower of 5000 points (spacing about 1 noise), noise cut at 0.95 tol:
    its 10 sign changes, no more (before 28: no margin of the projection was met with the
    points slid to chords of 0.1 x the mean chord, whose turns swing with the least move
    along the normals; it now retries with 0.3 x)."""
    q, p = dense_closed("flower", 5000, SIGMA, cut=0.95 * TOL)
    res = fair_points(q, TOL, closed=True)
    assert res.inflections_after == count_inflections(p, closed=True) == 10
    assert res.max_displacement <= res.radius
    assert len(crossing_chords(res.points, True)) == 0


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize("n", [5000, 20000])
def test_dense_open_half_ellipse_within_tol_of_its_truth_comes_out_convex(n):
    """The open half ellipse 100 x 30 of 5000 / 20,000 points (noise 0.01 in both
    coordinates, 2.5 / 0.6 x the spacing, cut at 0.95 tol), free ends: convex, as its truth
    is (before 394 / 1916 sign changes, and 619 crossing chords at 20,000: above 2000
    points the sign projection's linear programs failed where the fits, parametrised by
    noisy chords, left the discs; the points are now put on a fit held to the discs, in
    order along it), every move within the radius, no crossing."""
    q, p = half_ellipse(n, 0.01, cut=0.95 * 0.03)
    res = fair_points(q, 0.03)
    assert count_inflections(p) == 0
    assert res.inflections_after == 0, res.inflections_after
    assert res.max_displacement <= res.radius
    assert len(crossing_chords(res.points, False)) == 0
