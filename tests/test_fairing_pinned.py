"""Fairing with pinned ends (``fixed``), and with free dense ends, on dense, cosine-spaced
sections (issue 28)."""

import warnings

import numpy as np

from benchmarks.bench_fairing import tv_ratio
from geomspline.fairing import discrete_curvature, fair_points
from geomspline.fairing.floor import smoothest_within, smoothing, smoothing_floor
from geomspline.fairing.results import curvature_tv
from geomspline.inflections import count_inflections
from geomspline.fairing.model import DENSE_END_FIDELITY, Problem


def naca0012_upper(m):
    """NACA 0012 upper surface, chord 1, cosine spacing, leading edge (its first point
    after the nose) to trailing edge: the spacing at the nose ~1e-3 of the chord."""
    x = 0.5 * (1 - np.cos(np.linspace(0, np.pi, m)))[1:]
    y = 0.6 * (0.2969 * np.sqrt(x) - 0.126 * x - 0.3516 * x**2 + 0.2843 * x**3 - 0.1036 * x**4)
    return np.c_[x, y]


def noisy(p, sigma, seed):
    d = np.gradient(p, axis=0)
    d /= np.hypot(*d.T)[:, None]
    return p + np.random.default_rng(seed).normal(scale=sigma, size=len(p))[:, None] * np.c_[-d[:, 1], d[:, 0]]


def pinned_fair(q, tol=3e-3):
    """``fair_points`` with both ends fixed, checked: the ends stay, no point leaves its disc."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # a stop before convergence is not what is tested
        res = fair_points(q, tol, fixed=(0, -1))
    np.testing.assert_array_equal(res.points[[0, -1]], q[[0, -1]])
    assert res.max_displacement <= res.radius <= tol
    return res


def test_the_floor_passes_through_the_fixed_points():
    """The smoothing fit under the fair state goes through the points not ``movable``
    and, held, keeps every other point within its disc."""
    q = noisy(naca0012_upper(60), 1e-3, 0)
    movable = np.ones(len(q), dtype=bool)
    movable[[0, -1]] = False
    f = smoothing(q, False, movable)(len(q) * 1e-6)
    np.testing.assert_array_equal(f[~movable], q[~movable])
    assert np.hypot(*(f - q)[movable].T).max() > 0
    floor = smoothing_floor(q, 3e-3, 1e-3, False, movable)[0]
    assert floor is not None and np.hypot(*(floor - q).T).max() <= 3e-3
    np.testing.assert_array_equal(floor[~movable], q[~movable])


def test_pinned_ends_of_a_cosine_spaced_section_come_out_fair():
    """Noise 1e-3 of the chord, tol 3 x noise, both ends fixed, seeds 0-5: the ends stay,
    no point leaves its disc, and the median curvature TV is within 1.15 x the clean
    section's (before the floor's fit went through the fixed points: 11x)."""
    p = naca0012_upper(60)
    k_true = discrete_curvature(p)
    ratios = []
    for seed in range(6):
        q = noisy(p, 1e-3, seed)
        res = pinned_fair(q)
        ratios.append(tv_ratio(discrete_curvature(res.points), k_true, False))
    assert np.median(ratios) <= 1.15, ratios


def test_a_dense_free_end_is_held_near_its_data_and_keeps_its_nose():
    """Free ends, noise 1e-3 of the chord, tol 3 x noise, seeds 0-9: the end point at the
    dense leading edge (first chord ~1e-3, the median 0.03) moves by at most half the noise
    (median), and the curvature over the first three points stays within 0.25 of the clean
    section's there (median relative error).  Before its fidelity was weighted the end point
    moved 0.87 noise deviations (median; 1.35 on the clean points with the noise given) to
    straighten the curvature's rise to the nose, the error 0.34."""
    p = naca0012_upper(60)
    k_true = discrete_curvature(p)
    moves, errors = [], []
    for seed in range(10):
        q = noisy(p, 1e-3, seed)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # a stop before convergence is not what is tested
            res = fair_points(q, 3e-3)
        assert res.max_displacement <= res.radius <= 3e-3
        moves.append(res.displacement[0])
        k = discrete_curvature(res.points)
        errors.append(np.abs(k[:3] - k_true[:3]).mean() / np.abs(k_true[:3]).mean())
    assert np.median(moves) <= 0.5e-3, moves
    assert np.median(errors) <= 0.25, errors


def test_only_a_dense_free_end_weighs_its_fidelity():
    """``Problem.fidelity``: the end points of the cosine-spaced section (end chords 0.26 and
    0.04 x the median) weigh ``DENSE_END_FIDELITY``, every other point 1; an end whose chord
    is near the median, a pinned end, an end with a given tangent and a closed curve weigh 1."""
    q = naca0012_upper(60)
    n, movable = len(q), np.ones(len(q), dtype=bool)
    w = Problem(q, 3e-3, False, 1.0, (None, None), movable).fidelity
    assert w[0] == w[-1] == DENSE_END_FIDELITY and (w[1:-1] == 1).all()
    w = Problem(q[8:], 3e-3, False, 1.0, (None, None), movable[8:]).fidelity  # first chord 0.63 x the median
    assert w[-1] == DENSE_END_FIDELITY and (w[:-1] == 1).all()
    pinned = movable.copy()
    pinned[[0, -1]] = False
    assert (Problem(q, 3e-3, False, 1.0, (None, None), pinned).fidelity == 1).all()
    w = Problem(q, 3e-3, False, 1.0, ((1.0, 0.0), None), movable).fidelity
    assert w[0] == 1 and w[-1] == DENSE_END_FIDELITY
    t = np.linspace(0, 2 * np.pi, n, endpoint=False) ** 2 / (2 * np.pi)  # dense near t = 0
    ring = np.c_[np.cos(t), np.sin(t)]
    assert (Problem(ring, 3e-3, True, 1.0, (None, None), movable).fidelity == 1).all()


def naca0012_nose(m):
    """NACA 0012 upper surface from its nose (x = 0) to the trailing edge, spaced by
    x = 1 - cos(theta): dense at the nose only, as published sections are."""
    x = 1 - np.cos(np.linspace(0, np.pi / 2, m))
    return np.c_[x, 0.6 * (0.2969 * np.sqrt(x) - 0.126 * x - 0.3516 * x**2 + 0.2843 * x**3 - 0.1036 * x**4)]


def test_pinned_dense_nose_is_no_spikier_than_the_smoothest_fit_through_its_ends():
    """Both ends fixed, the first chords about the noise (200 points, noise 1e-3 of the
    chord, tol 3 x noise), seeds 0-9: the result's curvature TV is within 8 x that of the
    smoothest fit held within the discs through the fixed points, wherever that fit has no
    more inflections; the fixed points stay.  Before, the floor kept that fit out (its own
    fit through the noisy fixed nose bends there too): seed 0 at 35 x the fit's TV, 11.6 x
    the clean section's."""
    p = naca0012_nose(200)
    movable = np.ones(len(p), dtype=bool)
    movable[[0, -1]] = False
    compared = 0
    for seed in range(10):
        q = noisy(p, 1e-3, seed)
        res = pinned_fair(q)
        fit = smoothing_floor(q, res.radius, res.noise, False, movable)[2]
        widest = smoothest_within(q, res.radius, res.noise, fit)
        if widest is None or count_inflections(widest) > count_inflections(res.points):
            continue
        compared += 1
        tv, bar = (curvature_tv(discrete_curvature(r), False) for r in (res.points, widest))
        assert tv <= 8 * bar, (seed, tv / bar)
    assert compared >= 5
