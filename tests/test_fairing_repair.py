"""``fairing.repair.despiked``: the local repair of curvature spikes (issue 28) on a curve
with a spike put in by hand: the curvature TV falls, every point stays within its disc
(and within the largest move already made), no inflection is added, held points stay."""

import numpy as np
import pytest

from geomspline.core.turns import crossing_chords, sign_changes, turn_signs
from geomspline.fairing import discrete_curvature
from geomspline.fairing.repair import despiked
from geomspline.fairing.results import curvature_tv


def _spiked_circle(n=120, at=(40, 41), push=0.02):
    """A unit circle's n points (the discs' centres) and the same points with two
    neighbours pushed out by ``push``: a curvature spike."""
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    p0 = np.c_[np.cos(t), np.sin(t)]
    p = p0.copy()
    p[list(at)] *= 1 + push
    return p0, p


@pytest.mark.parametrize("closed", [True, False])
def test_a_spike_is_smoothed_within_the_discs(closed):
    p0, p = _spiked_circle()
    radius = 0.03
    movable = np.ones(len(p), dtype=bool)
    k_before = discrete_curvature(p, closed=closed)
    q = despiked(p0, p, radius, closed, movable)
    k_after = discrete_curvature(q, closed=closed)
    tv_true = curvature_tv(discrete_curvature(p0, closed=closed), closed)
    assert curvature_tv(k_after, closed) <= tv_true + 1e-3 * curvature_tv(k_before, closed)  # measured 3e-6 of 72
    moved = np.hypot(*(q - p0).T)
    assert moved.max() <= np.hypot(*(p - p0).T).max() * (1 + 1e-12)  # never further than the largest move
    changes = lambda x: sign_changes(turn_signs(x, closed), closed)
    assert changes(p) == 4 and changes(q) == 0  # the spike's inflections gone
    assert not len(crossing_chords(q, closed))


def test_held_points_stay_and_a_curve_without_room_is_returned_as_it_is():
    p0, p = _spiked_circle()
    movable = np.ones(len(p), dtype=bool)
    movable[30:52] = False  # the spike and every point near it held
    q = despiked(p0, p, 0.03, True, movable)
    np.testing.assert_array_equal(q[30:52], p[30:52])
    assert curvature_tv(discrete_curvature(q, closed=True), True) <= curvature_tv(discrete_curvature(p, closed=True), True)
    np.testing.assert_array_equal(despiked(p0, p, 0.0, True, np.ones(len(p), dtype=bool)), p)  # no disc: nothing moves


def test_the_window_solver_meets_bounded_least_squares():
    """``_box_least_squares`` on the normal equations reaches the optimum of scipy's
    bounded least squares (bvls) within rounding, inside the box, on random small problems."""
    from scipy.optimize import lsq_linear

    from geomspline.fairing.repair import _box_least_squares

    rng = np.random.default_rng(3)
    for _ in range(200):
        m = int(rng.integers(4, 40))
        n = int(rng.integers(1, m))
        a = rng.normal(size=(m, n)) * np.exp(rng.normal(size=n))
        b = rng.normal(size=m) * 3
        lo, hi = -rng.uniform(0, 1, n), rng.uniform(0, 1, n)
        best = lsq_linear(a, b, bounds=(lo, hi), method="bvls").x
        x, _ = _box_least_squares(a.T @ a, a.T @ b, lo, hi, np.zeros(n, dtype=np.int8))
        assert np.all((lo <= x) & (x <= hi))
        cost = lambda y: float(np.sum((a @ y - b) ** 2))
        assert cost(x) <= cost(best) * (1 + 1e-9) + 1e-12


@pytest.mark.parametrize("push", [0.002, 0.004, 0.008])
def test_a_zigzag_beside_a_fixed_end_of_a_short_curve_is_repaired(push):
    """A quarter ellipse of 30 points from its sharp vertex (curvature 2 -> 0.25), too short
    for the ``_REACHES`` windows, both ends fixed, the two points beside the vertex pushed
    apart along the normals: the curvature zigzags there (airfoil census, pinned ends:
    pmc19sm lower 162, 221, 37, 6 at its nose).  The pinned end's windows run on it (they
    did not below 41 points): the curvature TV comes back within 10 % of the true curve's,
    the spike's inflections go, the fixed ends stay and no point leaves its disc; the clean
    curve, whose curvature only falls from the vertex, comes back as it is."""
    n = 30
    t = np.linspace(0, np.pi / 2, n)
    p0 = np.c_[2 * np.cos(t), np.sin(t)]
    normal = p0 / np.hypot(*p0.T)[:, None]
    p = p0.copy()
    p[1] += push * normal[1]
    p[2] -= push * normal[2]
    movable = np.ones(n, dtype=bool)
    movable[[0, -1]] = False
    radius = 0.01
    q = despiked(p0, p, radius, False, movable)
    tv = lambda x: curvature_tv(discrete_curvature(x, closed=False), False)
    assert tv(p) > 10 * tv(p0) and tv(q) <= 1.1 * tv(p0), (tv(p), tv(q), tv(p0))  # measured 1.854 / 1.855 / 1.858 of 1.744
    changes = lambda x: sign_changes(turn_signs(x, False), False)
    assert changes(p) == 2 and changes(q) == 0
    np.testing.assert_array_equal(q[[0, -1]], p[[0, -1]])
    assert np.hypot(*(q - p0).T).max() <= min(radius, np.hypot(*(p - p0).T).max()) * (1 + 1e-12)
    assert not len(crossing_chords(q, False))
    np.testing.assert_array_equal(despiked(p0, p0.copy(), radius, False, movable), p0)
