"""Fairing with pinned ends (``fixed``) on dense, cosine-spaced sections (issue 28)."""

import warnings

import numpy as np

from benchmarks.bench_fairing import tv_ratio
from geomspline.fairing import discrete_curvature, fair_points
from geomspline.fairing.floor import smoothing, smoothing_floor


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
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # a stop before convergence is not what is tested
            res = fair_points(q, 3e-3, fixed=(0, -1))
        np.testing.assert_array_equal(res.points[[0, -1]], q[[0, -1]])
        assert res.max_displacement <= res.radius <= 3e-3
        ratios.append(tv_ratio(discrete_curvature(res.points), k_true, False))
    assert np.median(ratios) <= 1.15, ratios
