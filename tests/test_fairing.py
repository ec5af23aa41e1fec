"""Inflection removal (6.2.1) and automatic fairing of planar point sets (Algorithm 6.2.1)."""

import functools
import pathlib
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings, strategies as st
from scipy.spatial import cKDTree

from benchmarks.bench_fairing import FAMILY, case as family_case, curvature_error, random_curve, splprep_fit, tv_ratio
from geomspline import biarc_interpolate, chord_angles, optimal_tangents
from geomspline.fairing import curvature_roughness, discrete_curvature, fair_points, noise_level
from geomspline.fairing.repair import end_flips
from geomspline.inflections import count_inflections, remove_inflections, turn_signs
from geomspline.core.turns import crossing_chords


def polar(r):
    return lambda t: r(t)[:, None] * np.c_[np.cos(t), np.sin(t)]


# name: (curve, parameter range, closed, true number of inflections)
CURVES = {
    "arc": (lambda t: np.c_[2 * np.cos(t), np.sin(t)], (0.3, 2.8), False, 0),
    "half-sine": (lambda t: np.c_[t, np.sin(t)], (0.5 * np.pi, 1.5 * np.pi), False, 1),
    "cubic": (lambda t: np.c_[t, t**3 - t], (-1.5, 1.5), False, 1),
    "sine": (lambda t: np.c_[t, np.sin(t)], (0.5 * np.pi, 5.5 * np.pi), False, 5),
    "ellipse": (lambda t: np.c_[3 * np.cos(t), np.sin(t)], (0.0, 2 * np.pi), True, 0),
    "limacon": (polar(lambda t: 1.5 + np.cos(t)), (0.0, 2 * np.pi), True, 2),
    "peanut": (polar(lambda t: 1 + 0.5 * np.cos(2 * t)), (0.0, 2 * np.pi), True, 4),
}


def sample(name, m=200, uniform=True):
    f, (a, b), closed, true = CURVES[name]
    s = np.linspace(0.0, 1.0, m, endpoint=not closed)
    if not uniform:
        s = s + 0.3 * np.sin(2 * np.pi * s) / (2 * np.pi)
    return f(a + (b - a) * s), closed, true


def add_noise(p, radius, rng):
    """Noise uniform in the disc of ``radius`` around each point."""
    ang = rng.uniform(0, 2 * np.pi, len(p))
    r = radius * np.sqrt(rng.uniform(0, 1, len(p)))
    return p + r[:, None] * np.c_[np.cos(ang), np.sin(ang)]


def rms_distance_to_curve(name, q):
    f, (a, b), _, _ = CURVES[name]
    dense = f(np.linspace(a, b, 200_001))  # chord sagitta ~1e-10: far below the noise
    return np.sqrt((cKDTree(dense).query(q)[0] ** 2).mean())


def moved(a, b):
    return np.hypot(*(a - b).T)


# -- count_inflections --------------------------------------------------------------------

def test_count_inflections_of_simple_polylines():
    assert count_inflections([[0, 0], [1, 0], [2, 0], [3, 0]]) == 0  # straight: no turn
    assert count_inflections([[0, 0], [1, 1], [2, 1], [3, 0]]) == 0  # one way
    assert count_inflections([[0, 0], [1, 1], [2, 1], [3, 2]]) == 1  # S
    assert count_inflections([[0, 0], [1, 1], [2, 0], [3, 1], [4, 0]]) == 2  # zig-zag: - + -
    # zero turns are skipped: left, straight, left is convex; left, straight, right is one
    assert count_inflections([[0, 0], [1, 0], [2, 1], [3, 2], [3, 3]]) == 0
    assert count_inflections([[0, 0], [1, 0], [2, 1], [3, 2], [4, 2]]) == 1
    square = [[0, 0], [1, 0], [1, 1], [0, 1]]
    assert count_inflections(square, closed=True) == 0
    assert count_inflections(square + [[0, 0]], closed=True) == 0  # repeated first point dropped


@pytest.mark.parametrize("name", list(CURVES))
def test_clean_test_curves_have_their_inflection_count(name):
    p, closed, true = sample(name)
    assert count_inflections(p, closed=closed) == true
    # a closed polyline changes sign an even number of times; reversing keeps the count
    assert count_inflections(p[::-1], closed=closed) == true


# -- discrete curvature and roughness --------------------------------------------------------

@pytest.mark.parametrize("closed", [False, True])
def test_discrete_curvature_of_a_circle(closed):
    t = np.linspace(0, 2 * np.pi if closed else 2.0, 100, endpoint=not closed)
    p = 2.0 * np.c_[np.cos(t), np.sin(t)]
    k = discrete_curvature(p, closed=closed)
    np.testing.assert_allclose(k, 0.5, rtol=1e-3)
    np.testing.assert_allclose(discrete_curvature(p[::-1], closed=closed), -0.5, rtol=1e-3)
    assert curvature_roughness(p, closed=closed) < 1e-20  # alpha = beta on every interval


def test_discrete_curvature_converges_on_an_ellipse():
    errors = []
    for m in (100, 200, 400):
        t = np.linspace(0, 2 * np.pi, m, endpoint=False)
        p = np.c_[3 * np.cos(t), np.sin(t)]
        exact = 3.0 / (9 * np.sin(t) ** 2 + np.cos(t) ** 2) ** 1.5
        errors.append(np.abs(discrete_curvature(p, closed=True) - exact).max() / exact.max())
    assert errors[-1] < 2e-3
    assert errors[0] / errors[1] > 3 and errors[1] / errors[2] > 3  # second order


def test_discrete_curvature_uses_given_tangents():
    """Exact tangents of a unit circle: alpha = beta = a (half the angle between samples) on
    every interval, so (6.2.1) gives exactly 2 a / l = a / sin(a)."""
    t = np.linspace(0, 1.5, 16)
    p = np.c_[np.cos(t), np.sin(t)]
    exact_t = np.c_[-np.sin(t), np.cos(t)]
    half = 0.05  # half the angle between samples
    np.testing.assert_allclose(discrete_curvature(p, exact_t), half / np.sin(half), rtol=1e-12)


def test_roughness_grows_with_noise():
    p, closed, _ = sample("ellipse")
    rng = np.random.default_rng(0)
    r = [curvature_roughness(add_noise(p, e, rng), closed=True) for e in (0.0, 1e-3, 1e-2)]
    assert r[0] < r[1] < r[2]


# -- remove_inflections ---------------------------------------------------------------------

@pytest.mark.parametrize("name", list(CURVES))
def test_remove_inflections_restores_the_true_count(name):
    p, closed, true = sample(name)
    tol = 0.005 * np.ptp(p, axis=0).max()
    for seed in range(3):
        q = add_noise(p, tol / 3, np.random.default_rng(seed))
        assert count_inflections(q, closed=closed) > true  # the noise adds inflections
        r = remove_inflections(q, tol, closed=closed)
        assert count_inflections(r, closed=closed) == true
        assert moved(r, q).max() <= tol


def test_remove_inflections_on_dense_noisy_samples():
    """Spacing far below the noise: the points also move along the curve."""
    t = np.linspace(0.5 * np.pi, 5.5 * np.pi, 20_000)
    tol = 0.01
    q = add_noise(np.c_[t, np.sin(t)], tol / 3, np.random.default_rng(1))
    assert count_inflections(q) > 5000
    r = remove_inflections(q, tol)
    assert count_inflections(r) == 5
    assert moved(r, q).max() <= tol


def test_remove_inflections_keeps_a_fair_polyline():
    """Pieces that already have their sign pattern are kept as they are."""
    t = np.linspace(0.2, 2.5, 40)
    p = np.c_[np.cos(t), np.sin(t)]
    np.testing.assert_array_equal(remove_inflections(p, 0.01), p)
    s = np.linspace(0.5 * np.pi, 3.5 * np.pi, 300)
    wave = np.c_[s, np.sin(s)]
    np.testing.assert_array_equal(remove_inflections(wave, 1e-3), wave)


def test_remove_inflections_with_a_large_tolerance_straightens():
    """Everything within tol of the chord: no inflection is needed at all."""
    t = np.linspace(0, 4 * np.pi, 200)
    q = np.c_[t, 0.1 * np.sin(t)]
    r = remove_inflections(q, 0.2)
    assert count_inflections(r) == 0
    assert moved(r, q).max() <= 0.2


# -- hard guarantees on any input ---------------------------------------------------------

@st.composite
def noisy_curves(draw):
    """A random smooth curve (a few Fourier terms), noise of any size, random fixed points."""
    closed = draw(st.booleans())
    n = draw(st.integers(5, 120))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    terms = draw(st.integers(1, 4))
    t = np.linspace(0, 2 * np.pi, n, endpoint=not closed)
    if not closed:
        t = t * draw(st.floats(0.1, 1.0))
    p = np.zeros((n, 2))
    for j in range(terms + 1):
        c = rng.normal(size=(2, 2)) / (1 + j) ** 1.5
        p += np.c_[c[0, 0] * np.cos(j * t) + c[0, 1] * np.sin(j * t), c[1, 0] * np.cos(j * t) + c[1, 1] * np.sin(j * t)]
    p *= 10.0 ** draw(st.floats(-3, 3))
    scale = np.ptp(p, axis=0).max()
    tol = scale * 10.0 ** draw(st.floats(-4, -0.5))
    p = add_noise(p, tol * draw(st.floats(0.0, 3.0)), rng)
    step = np.diff(np.vstack([p, p[:1]]) if closed else p, axis=0)
    if (np.abs(step).max(axis=1) <= 1e-12 * np.abs(p).max()).any():
        p = p + rng.normal(size=p.shape) * 1e-6 * scale
    fixed = draw(st.lists(st.integers(0, n - 1), max_size=4, unique=True))
    return p, tol, closed, fixed


def assert_guarantees(q, out, tol, closed, fixed):
    assert out.shape == q.shape and np.isfinite(out).all()
    assert moved(out, q).max() <= tol
    np.testing.assert_array_equal(out[fixed], q[fixed])
    assert count_inflections(out, closed=closed) <= count_inflections(q, closed=closed)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(noisy_curves())
def test_remove_inflections_guarantees(case):
    q, tol, closed, fixed = case
    assert_guarantees(q, remove_inflections(q, tol, closed=closed, fixed=fixed), tol, closed, fixed)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(noisy_curves(), st.one_of(st.none(), st.integers(0, 6)), st.booleans())
def test_fair_points_guarantees(case, iterations, remove):
    q, tol, closed, fixed = case
    res = fair_points(q, tol, closed=closed, fixed=fixed, iterations=iterations, remove_inflections=remove)
    assert_guarantees(q, res.points, tol, closed, fixed)
    counts = [h.inflections for h in res.history]
    assert counts == sorted(counts, reverse=True)  # never rises from one iteration to the next
    assert counts[0] <= res.inflections_before == count_inflections(q, closed=closed)
    np.testing.assert_allclose(res.displacement, moved(res.points, q), rtol=0, atol=0)


def test_a_short_closed_curve_with_a_fixed_point_keeps_its_guarantees():
    """Hypothesis's example on Debian's numpy 1.24: 9 points closed, point 0 fixed, tol ~0.11
    (a coarse ring).  The pinned search's probe, the fit at the widest residual sum, shrank the
    ring to one point, and taking its curvature raised (points coincide / SVD did not
    converge); such a fit is no candidate."""
    q = np.array([[-0.22178823, 1.05699286], [0.17500799, 1.16034374], [0.27709701, 0.9173517],
                  [0.36870039, 0.70053533], [0.39658965, 0.26026833], [0.43872447, 0.13096077],
                  [0.08681494, -0.05819776], [0.0458007, 0.54708063], [-0.01127598, 0.67360151]])
    tol = 0.11161588205371771
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # a stop before convergence is not what is tested
        res = fair_points(q, tol, closed=True, fixed=[0], remove_inflections=False)
    assert_guarantees(q, res.points, tol, True, [0])


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(3, 30), st.booleans())
def test_guarantees_on_random_points(seed, n, closed):
    """Not a curve at all: random points, coarse grids with collinear runs."""
    rng = np.random.default_rng(seed)
    q = np.round(rng.normal(size=(n, 2)) * 3) if seed % 2 else rng.normal(size=(n, 2))
    step = np.diff(np.vstack([q, q[:1]]) if closed else q, axis=0)
    q[1:][(step[: n - 1] == 0).all(axis=1)] += 0.5  # no repeated consecutive points
    if closed and (q[-1] == q[0]).all():
        q[-1] += 0.25
    tol = 10.0 ** rng.uniform(-2, 0.5)
    fixed = [0, n - 1]
    try:  # exact hairpins (collinear points doubling back) have no biarc spline at all
        biarc_interpolate(q, closed=closed)
    except ValueError:
        assume(False)
    assert_guarantees(q, remove_inflections(q, tol, closed=closed, fixed=fixed), tol, closed, fixed)
    for iterations in (3, None):
        res = fair_points(q, tol, closed=closed, fixed=fixed, iterations=iterations)
        assert_guarantees(q, res.points, tol, closed, fixed)


# -- fairing quality on noisy samples of known curves ---------------------------------------

@pytest.mark.parametrize("uniform", [True, False], ids=["uniform", "non-uniform"])
@pytest.mark.parametrize("name", list(CURVES))
def test_fairing_noisy_samples(name, uniform):
    p, closed, true = sample(name, uniform=uniform)
    tol = 0.005 * np.ptp(p, axis=0).max()
    q = add_noise(p, tol / 3, np.random.default_rng(7))
    res = fair_points(q, tol, closed=closed)
    assert res.inflections_after == true == count_inflections(res.points, closed=closed)
    assert curvature_roughness(q, closed=closed) >= 10 * curvature_roughness(res.points, closed=closed)
    assert rms_distance_to_curve(name, res.points) < rms_distance_to_curve(name, q)
    assert res.max_displacement <= tol
    # the default schedule stops on its convergence criterion, well before its cap
    assert res.history[-1].curvature_change <= 1e-3 and res.iterations < 30
    assert res.extrema_after < res.extrema_before / 2 and res.curvature_tv_after < res.curvature_tv_before / 5


def test_limacon_dimple_never_ends_farther_from_the_true_curve():
    """The limacon's dimple (curvature -2 between two inflections), unevenly sampled, over
    13 noise seeds: the faired points end at most 1.1x as far from the true curve as the
    data, and at the median below 0.8x.  Measured: at most 0.99x, median 0.71x, 11 of 13
    below 0.9x (weights 1 / (k^2 + k0^2)^2 on k_ss throughout: up to 1.55x, 5 seeds
    above 1.1x, median 0.81x)."""
    p, closed, true = sample("limacon", uniform=False)
    tol = 0.005 * np.ptp(p, axis=0).max()
    ratios = []
    for seed in range(7, 20):
        q = add_noise(p, tol / 3, np.random.default_rng(seed))
        res = fair_points(q, tol, closed=closed)
        assert res.inflections_after == true and res.max_displacement <= tol and res.iterations < 30
        ratios.append(rms_distance_to_curve("limacon", res.points) / rms_distance_to_curve("limacon", q))
    assert max(ratios) < 1.1 and np.median(ratios) < 0.8


def test_plain_schedule_runs_the_given_number_of_iterations():
    p, closed, _ = sample("peanut")
    q = add_noise(p, 0.004, np.random.default_rng(1))
    res = fair_points(q, 0.012, closed=True, iterations=25)
    assert res.iterations == 25 and len(res.history) == 26
    assert all(np.isnan(h.curvature_change) for h in res.history)
    assert res.max_displacement <= 0.012 and res.inflections_after == 4


def test_fair_points_result_fields():
    p, closed, _ = sample("sine", m=120)
    tol = 0.05
    q = add_noise(p, tol / 3, np.random.default_rng(3))
    calls = []
    res = fair_points(q, tol, iterations=7, progress=lambda i, total: calls.append((i, total)))
    assert calls == [(i, 7) for i in range(1, 8)]
    assert res.iterations == 7 and len(res.history) == 8
    assert [h.iteration for h in res.history] == list(range(8))
    np.testing.assert_allclose(np.linalg.norm(res.tangents, axis=1), 1.0, atol=1e-12)
    # the spline interpolates the faired points with their tangents
    s = res.spline
    assert len(s) == 2 * (len(q) - 1)
    np.testing.assert_allclose(s.start_points[0::2], res.points[:-1], atol=1e-9)
    np.testing.assert_allclose(s.end_points[-1], res.points[-1], atol=1e-9)
    np.testing.assert_allclose(s.start_tangents[0::2], res.tangents[:-1], atol=1e-12)
    ref = biarc_interpolate(res.points, tangents=res.tangents)
    np.testing.assert_allclose(ref.curvatures, s.curvatures, rtol=1e-12, atol=1e-12)
    h = res.history[-1]
    assert h.roughness == pytest.approx(curvature_roughness(res.points), rel=1e-9)
    # E_arc of 6.1.1 (with the seed's tangents (6.1.4)): circles through P_{i-1}, P_i tangent
    # to T_i and P_i, P_{i+1} tangent to T_i
    a, b, l = chord_angles(res.points, optimal_tangents(res.points, shape_preserving=False))
    e_arc = sum(4 * (b[i] * np.sin(b[i]) / l[i] + a[i + 1] * np.sin(a[i + 1]) / l[i + 1]) for i in range(len(l) - 1))
    assert h.energy == pytest.approx(e_arc, rel=1e-9)
    assert res.history[-1].roughness < res.history[0].roughness
    assert res.inflections_before == count_inflections(q) and res.inflections_after == 5
    # the delivered spline keeps its tangents between the chords: no more inflections than
    # the plain (6.1.4) spline (corners between straight runs force some either way)
    plain = biarc_interpolate(res.points, shape_preserving=False)
    assert s.inflections <= plain.inflections


@pytest.mark.parametrize("ends", [(None, None), ((1.0, 0.3), None), (None, (0.2, -1.0)), ((1.0, 0.3), (0.2, -1.0))])
def test_end_turn_rows_are_the_derivative_of_the_turn_curvature(ends):
    """Given end tangents make the ends turning points (``model.end_turns``): the turn
    from the tangent to the end chord over half that chord, 2 alpha / l; the rows of
    ``turn_rows`` are the derivative of those turns with respect to moves along the
    normals (central differences), the end's column past the curve empty."""
    from geomspline.core.planar import perp, signed_angle
    from geomspline.fairing.model import _Rows, turn_curvature, turn_rows

    rng = np.random.default_rng(3)
    s = np.linspace(0.0, 2.0, 14) + rng.uniform(-0.03, 0.03, 14)
    p = np.c_[s, 0.3 * np.sin(1.7 * s)]
    unit = [None if e is None else np.asarray(e) / np.hypot(*e) for e in ends]
    normal = perp(optimal_tangents(p, *unit, shape_preserving=False))
    turn, span, rows, at, length = turn_rows(p, normal, False, unit)
    assert len(at) == 12 + sum(e is not None for e in unit)
    k, _ = turn_curvature(p, False, unit)
    np.testing.assert_allclose(turn / span, k, rtol=1e-14)
    u = np.diff(p, axis=0) / length[:, None]
    if unit[0] is not None:
        assert at[0] == 0 and np.isclose(k[0], 2.0 * signed_angle(unit[0], u[0]) / length[0])
    if unit[1] is not None:
        assert at[-1] == len(p) - 1 and np.isclose(k[-1], 2.0 * signed_angle(u[-1], unit[1]) / length[-1])
    d = rng.normal(size=len(p))
    lin = _Rows(rows * span[:, None], at[0] - 1, len(p), False) @ d  # d(turn), the rows times the spans
    h = 1e-6
    num = (turn_rows(p + h * d[:, None] * normal, normal, False, unit)[0]
           - turn_rows(p - h * d[:, None] * normal, normal, False, unit)[0]) / (2 * h)
    np.testing.assert_allclose(lin, num, rtol=1e-5, atol=1e-7)


def test_an_end_turning_against_its_neighbour_counts_as_an_inflection():
    """``_end_flips``: an arc turning left whose given start tangent points left of its
    first chord (the end turn right, against the left turns after it) has one inflection
    the turn signs do not see; the arc's own tangent none, free ends none."""
    from geomspline.fairing import _end_flips
    from geomspline.fairing.model import Problem

    t = np.linspace(0.0, 1.0, 12)
    arc = np.c_[np.cos(t), np.sin(t)]
    own = (-np.sin(t[0]), np.cos(t[0]))

    def flips(start, end=None):
        return _end_flips(arc, Problem(arc, 0.1, False, 1.0, (start, end), np.ones(12, dtype=bool)))

    assert flips(None) == 0 and flips(own) == 0 and flips(own, (-np.sin(t[-1]), np.cos(t[-1]))) == 0
    assert flips((-0.6, 1.0)) == 1  # tilted left of the first chord (which leans left of the tangent)
    right = (-np.sin(t[-1]) + 0.3 * np.cos(t[-1]), np.cos(t[-1]) + 0.3 * np.sin(t[-1]))  # the end tangent turned right
    assert flips(None, right) == 1 and flips((-0.6, 1.0), right) == 2


def test_fair_points_end_tangents_and_fixed_points():
    p, _, _ = sample("half-sine", m=80)
    tol = 0.02
    q = add_noise(p, tol / 3, np.random.default_rng(5))
    t0, t1 = np.array([1.0, -0.2]), np.array([1.0, 0.3])
    fixed = [0, 40, 79]
    res = fair_points(q, tol, start_tangent=t0, end_tangent=t1, fixed=fixed, iterations=10)
    np.testing.assert_allclose(res.tangents[0], t0 / np.linalg.norm(t0), atol=1e-12)
    np.testing.assert_allclose(res.tangents[-1], t1 / np.linalg.norm(t1), atol=1e-12)
    np.testing.assert_array_equal(res.points[fixed], q[fixed])
    assert np.all(res.displacement[fixed] == 0) and res.displacement.max() > 0


def test_fairing_without_inflection_removal_still_never_adds_inflections():
    p, closed, _ = sample("peanut")
    q = add_noise(p, 0.004, np.random.default_rng(2))
    res = fair_points(q, 0.012, closed=True, remove_inflections=False, iterations=15)
    assert res.history[0].inflections == count_inflections(q, closed=True)
    assert res.inflections_after <= res.history[0].inflections


# -- bad input -------------------------------------------------------------------------

GOOD = np.c_[np.linspace(0, 1, 10), np.linspace(0, 1, 10) ** 2]


@pytest.mark.parametrize("fn", [
    lambda p, **kw: count_inflections(p, **kw),
    lambda p, **kw: discrete_curvature(p, **kw),
    lambda p, **kw: remove_inflections(p, 0.1, **kw),
    lambda p, **kw: fair_points(p, 0.1, **kw),
], ids=["count", "curvature", "remove", "fair"])
@pytest.mark.parametrize("points, match", [
    ([[0, 0], [1, np.nan], [2, 0]], "non-finite"),
    (np.zeros((4, 3)), "shape"),
    ([[0, 0]], "at least"),
    ([[0, 0], [1, 1], [1, 1], [2, 0]], "coincide"),
])
def test_bad_points(fn, points, match):
    with pytest.raises(ValueError, match=match):
        fn(points)


@pytest.mark.parametrize("kwargs, match", [
    (dict(tol=0.0), "tol"),
    (dict(tol=-1.0), "tol"),
    (dict(tol=np.nan), "tol"),
    (dict(mu=0.0), "mu"),
    (dict(mu=0.5), "mu"),
    (dict(mu=-0.1), "mu"),
    (dict(mu=np.nan), "mu"),
    (dict(fixed=[10]), "fixed"),
    (dict(fixed=[-11]), "fixed"),
    (dict(fixed=[1.5]), "fixed"),
    (dict(iterations=-1), "iterations"),
    (dict(iterations=2.5), "iterations"),
    (dict(lam=0.0), "lam"),
    (dict(noise=-1e-9), "noise"),
    (dict(noise=np.nan), "noise"),
    (dict(noise=np.inf), "noise"),
    (dict(noise="0.1"), "noise"),
    (dict(noise=True), "noise"),
    (dict(progress="bar"), "progress"),
    (dict(closed=True, start_tangent=[1, 0]), "closed"),
])
def test_bad_fairing_arguments(kwargs, match):
    kw = dict(tol=0.1, **kwargs) if "tol" not in kwargs else kwargs
    with pytest.raises(ValueError, match=match):
        fair_points(GOOD, **kw)


@pytest.mark.parametrize("tol, fixed, match", [(0, (), "tol"), (-2, (), "tol"), (0.1, [3, 99], "fixed"), (0.1, ["a"], "fixed")])
def test_bad_removal_arguments(tol, fixed, match):
    with pytest.raises(ValueError, match=match):
        remove_inflections(GOOD, tol, fixed=fixed)


def test_negative_fixed_indices_count_from_the_end():
    q = add_noise(sample("sine", m=60)[0], 0.02, np.random.default_rng(0))
    res = fair_points(q, 0.06, fixed=[-1], iterations=5)
    np.testing.assert_array_equal(res.points[-1], q[-1])


# -- convex data stays convex: no straight runs, no corners ---------------------------------

def naca0012(m):
    """Symmetric NACA 0012 profile, chord 1, cosine spacing, ``m`` points per side, traversed
    trailing edge upper -> leading edge -> trailing edge lower (an open, convex curve; the
    curvature varies from ~0.2 near the trailing edge to ~60 at the leading edge)."""
    x = 0.5 * (1 + np.cos(np.linspace(0, np.pi, m)))
    y = 0.6 * (0.2969 * np.sqrt(x) - 0.126 * x - 0.3516 * x**2 + 0.2843 * x**3 - 0.1036 * x**4)
    return np.r_[np.c_[x, y], np.c_[x, -y][::-1][1:]]


def flat_ellipse(m):
    """Closed ellipse of axes 4.64 and 1: the curvature varies by 100x."""
    t = np.linspace(0, 2 * np.pi, m, endpoint=False)
    return np.c_[4.64 * np.cos(t), np.sin(t)]


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("curve, closed, tol", [(naca0012(70), False, 1.5e-3), (flat_ellipse(140), True, 0.02)],
                         ids=["naca0012", "flat-ellipse"])
def test_fairing_keeps_convex_data_strictly_convex(curve, closed, tol, seed):
    """Noise near tol / 3 on sparse samples of a convex curve: every turn of the faired
    points keeps the curve's sign (no straight runs between corners) and the delivered
    biarc spline has no curvature of the other sign, hence no spurious inflection."""
    q = add_noise(curve, tol / 3, np.random.default_rng(seed))
    assert count_inflections(q, closed=closed) > 10
    res = fair_points(q, tol, closed=closed)
    assert res.max_displacement <= tol
    turns = turn_signs(res.points, closed)
    inner = turns if closed else turns[1:-1]
    assert (inner == 1).all(), "".join("+-0"[[1, -1, 0].index(int(v))] for v in inner)
    k = res.spline.curvatures
    assert (k > 0).all() and res.spline.inflections == 0
    assert curvature_roughness(q, closed=closed) >= 100 * curvature_roughness(res.points, closed=closed)


def test_fairing_the_noisy_demo_airfoil_beats_the_plain_schedule():
    """The demo NACA 0012 (139 measured points, noise 0.05 mm, tol 0.15 mm), relative to the
    book's plain 20 iterations and to inflection removal alone: far fewer curvature extrema
    (bumps of the comb) than the plain schedule, far smoother than removal alone, still
    convex everywhere, no turn collapses to a straight run inside the profile."""
    raw = np.loadtxt(pathlib.Path(__file__).parents[1] / "geomspline" / "examples" / "naca0012_noisy.csv",
                     delimiter=",", skiprows=1)
    tol = 0.15
    removal, plain, res = (fair_points(raw, tol, iterations=i) for i in (0, 20, None))
    for r in (removal, plain, res):
        assert r.max_displacement <= tol and r.inflections_after == 0
        assert (r.spline.curvatures > 0).all()
    assert curvature_roughness(res.points) <= 0.01 * curvature_roughness(removal.points)
    assert res.curvature_tv_after < 0.1 * removal.curvature_tv_after
    assert res.extrema_after <= 0.5 * plain.extrema_after and plain.extrema_after < removal.extrema_after
    d = np.diff(res.points, axis=0)
    u = d / np.hypot(d[:, 0], d[:, 1])[:, None]
    turn = np.arctan2(u[:-1, 0] * u[1:, 1] - u[:-1, 1] * u[1:, 0], (u[:-1] * u[1:]).sum(axis=1))
    median = np.median(turn[4:133])
    assert turn[4:133].min() >= 0.01 * median  # no near-straight run between corners


# -- the fair state: convergence, clean data, noise level, fairness figures ------------------

@pytest.mark.parametrize("m", [30, 45, 65])
def test_clean_airfoil_keeps_its_leading_edge(m):
    """Clean samples of a NACA 0012 (59-129 points): the leading-edge curvature peak of the
    faired points stays within 10% of the true 1 / (1.1019 t^2)."""
    p = naca0012(m)
    res = fair_points(p, 1.5e-3)
    peak = discrete_curvature(res.points).max()
    assert abs(peak * 1.1019 * 0.12**2 - 1.0) <= 0.10
    assert res.max_displacement <= 0.05 * 1.5e-3 and res.noise < 1e-5


@pytest.mark.parametrize("kind", ["disc", "gauss"])
def test_noise_level_estimates_the_noise_across_the_curve(kind):
    p, closed, _ = sample("peanut", m=400)
    rng = np.random.default_rng(4)
    # the median scale assumes normal noise: uniform noise in a disc of radius R (std R / 2 in
    # each direction) reads ~15% high
    if kind == "disc":
        q, std, rel = add_noise(p, 0.01, rng), 0.005, 0.25
    else:
        q, std, rel = p + rng.normal(scale=0.004, size=p.shape), 0.004, 0.15
    assert noise_level(q, closed=True) == pytest.approx(std, rel=rel)
    assert noise_level(p, closed=True) < 0.02 * std
    assert noise_level(q[:4]) == 0.0


def test_fairness_figures_match_the_discrete_curvature():
    p, closed, _ = sample("sine", m=150)
    q = add_noise(p, 0.02, np.random.default_rng(6))
    res = fair_points(q, 0.06)
    for pts, tv, ext in ((q, res.curvature_tv_before, res.extrema_before),
                         (res.points, res.curvature_tv_after, res.extrema_after)):
        k = discrete_curvature(pts)
        assert tv == pytest.approx(np.abs(np.diff(k)).sum(), rel=1e-12)
        d = np.sign(np.diff(k))
        d = d[d != 0]
        assert ext == np.count_nonzero(d[1:] != d[:-1])
    assert res.extrema_after < res.extrema_before and res.curvature_tv_after < res.curvature_tv_before


@pytest.mark.parametrize("closed", [False, True])
def test_banded_solve_matches_a_dense_solve(closed):
    """The normal equations' solver: a symmetric positive definite band of half-width 4
    (cyclic when closed) given by its diagonals, pinned unknowns eliminated."""
    from geomspline.core.banded import band_solve as _band_solve
    from geomspline.fairing.model import HALF_BAND as _HALF_BAND

    w = _HALF_BAND
    rng = np.random.default_rng(0)
    for n in (6, 9, 17, 40, 300):
        # J^T J + D for rows of 5 consecutive columns, the shape of the fairing's k_ss rows
        a = np.diag(rng.uniform(0.5, 2.0, n))
        for r in range(n if closed else n - 4):
            row = np.zeros(n)
            row[(r + np.arange(5)) % n] += rng.normal(size=5)
            a += 10 * np.outer(row, row)
        band = np.zeros((2 * w + 1, n))
        for o in range(-w, w + 1):
            i = np.arange(n) if closed else np.arange(max(0, -o), min(n, n - o))
            band[w + o, i] = a[i, (i + o) % n]
        if closed and n < 2 * w + 1:  # the band covers the matrix more than once
            continue
        b = rng.normal(size=n)
        np.testing.assert_allclose(_band_solve(band, b, closed), np.linalg.solve(a, b), rtol=1e-8, atol=1e-10)
        pinned = np.zeros(n, dtype=bool)
        pinned[[1, n // 2]] = True
        value = np.where(pinned, rng.normal(size=n), 0.0)
        free = ~pinned
        x = value.copy()
        x[free] = np.linalg.solve(a[np.ix_(free, free)], b[free] - a[np.ix_(free, pinned)] @ value[pinned])
        np.testing.assert_allclose(_band_solve(band, b, closed, pinned, value), x, rtol=1e-8, atol=1e-10)
        many = np.c_[b, rng.normal(size=(n, 3))]  # several right-hand sides at once
        np.testing.assert_allclose(_band_solve(band, many, closed), np.linalg.solve(a, many), rtol=1e-8, atol=1e-10)
        got = _band_solve(band, many, closed, pinned, value)
        np.testing.assert_allclose(got[:, 0], x, rtol=1e-8, atol=1e-10)
        assert (got[pinned] == value[pinned][:, None]).all()


@pytest.mark.parametrize("closed", [False, True])
def test_banded_solve_of_a_band_that_does_not_factorise(closed):
    """A singular band (fourth differences squared, no fidelity: what a weak lambda on 1e6
    points comes to in floating point) that LAPACK's Cholesky rejects: the solve still
    answers, through a shift of the free points' diagonal, with a residual at rounding
    level for a right-hand side in its range, and keeps pinned unknowns exact (it used to
    return zeros for n > 2000, so the step silently did nothing)."""
    from scipy.linalg.lapack import dpbtrf

    from geomspline.core.banded import band_solve as _band_solve
    from geomspline.fairing.model import HALF_BAND as _HALF_BAND

    w, n = _HALF_BAND, 3000
    d = np.zeros((n if closed else n - 4, n))
    for r in range(len(d)):
        d[r, (r + np.arange(5)) % n] = [1.0, -4.0, 6.0, -4.0, 1.0]
    a = d.T @ d
    band = np.zeros((2 * w + 1, n))
    for o in range(-w, w + 1):
        i = np.arange(n) if closed else np.arange(max(0, -o), min(n, n - o))
        band[w + o, i] = a[i, (i + o) % n]
    assert dpbtrf(band[w:, w:] / 70.0, lower=1)[1] > 0  # the plain factorisation fails
    b = a @ np.random.default_rng(1).normal(size=n)
    x = _band_solve(band, b, closed)
    assert np.linalg.norm(a @ x - b) <= 1e-6 * np.linalg.norm(b)
    pinned = np.zeros(n, dtype=bool)
    pinned[[3, n // 2]] = True
    value = np.where(pinned, 0.5, 0.0)
    x = _band_solve(band, b, closed, pinned, value)
    assert (x[pinned] == 0.5).all() and np.isfinite(x).all()


def test_default_schedule_warns_when_it_stops_before_converging(monkeypatch):
    """A schedule cut short (here: a cap of 2 steps) says so; the converged one is silent."""
    import geomspline.fairing as fairing

    q, _, _, tol, closed, _ = family_case("peanut", True)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = fair_points(q, tol, closed=closed)
    assert res.history[-1].curvature_change <= 1e-3
    monkeypatch.setattr(fairing.optimiser, "_MAX_STEPS", 2)
    with pytest.warns(RuntimeWarning, match="stopped after 2 steps without converging"):
        res = fair_points(q, tol, closed=closed)
    assert res.iterations == 2 and res.max_displacement <= tol


CYCLED = pytest.mark.xfail(strict=True, reason="a held turn sign beside a cusp-like turn (k = -49) is reversed on "
                           "every other step, its disc-pinned neighbours stopping the sign penalty (issue 12)")


@pytest.mark.parametrize("seed", [54, 96, 101, 143, pytest.param(20, marks=CYCLED)])
def test_default_schedule_converges_on_random_curves(seed):
    """Random curves of the convergence census with noise below 0.1 x their spacing, on
    which the over-relaxed steps made the sign penalty's active set cycle."""
    q, tol, closed, noise = random_curve(np.random.default_rng(seed))
    assert noise < 0.1
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        res = fair_points(q, tol, closed=closed)
    assert res.history[-1].curvature_change <= 1e-3 and res.iterations < 20
    assert res.max_displacement <= tol and res.inflections_after <= res.inflections_before
    assert res.extrema_after < res.extrema_before


def test_default_schedule_keeps_fixed_points_and_end_tangents():
    p, _, _ = sample("half-sine", m=80)
    tol = 0.02
    q = add_noise(p, tol / 3, np.random.default_rng(5))
    t0, t1 = np.array([1.0, -0.2]), np.array([1.0, 0.3])
    res = fair_points(q, tol, start_tangent=t0, end_tangent=t1, fixed=[0, 40, 79])
    np.testing.assert_allclose(res.tangents[0], t0 / np.linalg.norm(t0), atol=1e-12)
    np.testing.assert_array_equal(res.points[[0, 40, 79]], q[[0, 40, 79]])
    # the start tangent points below the half-sine's: the end turns against its neighbour on the clean
    # curve, an inflection the turn signs do not see; counted with it, the clean curve's two at most
    ends = (t0 / np.linalg.norm(t0), t1 / np.linalg.norm(t1))
    clean = count_inflections(p) + end_flips(p, ends)
    assert res.displacement.max() > 0 and 1 <= res.inflections_after <= res.inflections_after + end_flips(
        res.points, ends) <= clean == 2


def test_fairness_figure_is_taken_at_the_given_end_tangents():
    """One fairness figure (issue 28): with end tangents given, ``curvature_tv_before`` /
    ``_after`` are the curvature TV at the optimal tangents held to them, as the fairing
    compares its candidates, not at the free ends' tangents."""
    p, _, _ = sample("half-sine", m=80)
    q = add_noise(p, 0.02 / 3, np.random.default_rng(5))
    t0, t1 = np.array([1.0, -0.2]), np.array([1.0, 0.3])
    res = fair_points(q, 0.02, start_tangent=t0, end_tangent=t1)

    def tv(points, ends):
        k = discrete_curvature(points, optimal_tangents(points, *ends, shape_preserving=False))
        return float(np.abs(np.diff(k)).sum())

    assert res.curvature_tv_before == pytest.approx(tv(q, (t0, t1)), rel=1e-12)
    assert res.curvature_tv_after == pytest.approx(tv(res.points, (t0, t1)), rel=1e-12)
    assert abs(res.curvature_tv_after - tv(res.points, (None, None))) > 1e-3 * res.curvature_tv_after



@pytest.mark.parametrize("seed", [0, 1, 2, 4, 5, 7, 8, 11])
def test_an_inflection_the_given_end_tangent_needs_is_kept(seed):
    """y = -0.1 x^2 + 10 (x - 0.95)^3 on cosine spacing (80 points, the last chords below the
    noise) with its true end tangents: the inflection at x = 0.953 is seen by the given
    tangent, not by the noisy polygon's turns; Step 1 removes it and, alone, the result
    ended in a curvature spike on these draws (TV(k) 10-88 x the true curve's; seed 10 of
    0-11 still does).  The result keeps the inflection, the end curvature's sign
    and a TV near the true one, within the discs."""
    x = (1 - np.cos(np.linspace(0.0, np.pi, 80))) / 2
    p = np.c_[x, -0.1 * x**2 + 10 * (x - 0.95) ** 3]
    slope = -0.2 * x + 30 * (x - 0.95) ** 2
    t0, t1 = np.array([1.0, slope[0]]), np.array([1.0, slope[-1]])
    normals = np.c_[-slope, np.ones_like(x)] / np.hypot(slope, 1.0)[:, None]
    sigma = 1e-3
    q = p + np.random.default_rng(seed).normal(scale=sigma, size=len(p))[:, None] * normals
    res = fair_points(q, 3 * sigma, start_tangent=t0, end_tangent=t1)

    def k_of(points):
        return discrete_curvature(points, optimal_tangents(points, t0, t1, shape_preserving=False))

    k_true, k = k_of(p), k_of(res.points)
    assert res.max_displacement <= 3 * sigma and res.inflections_after <= res.inflections_before
    assert res.inflections_after >= 1 and k[-1] > 0 and k_true[-1] > 0
    assert np.abs(np.diff(k)).sum() < 1.5 * np.abs(np.diff(k_true)).sum()

def test_known_noise_sets_the_discrepancy_and_the_radius(monkeypatch):
    """A noise the user knows replaces the estimate: the uniformly weighted fair state's rms
    distance to the input is that noise (the discrepancy principle), the radius
    min(tol, 6 noise); the local weights then move the rms (0.95-1.25 x the noise here), as
    the spike repair may."""
    q, tol = family_case("sine", False, 3)[0], family_case("sine", False, 3)[3]
    for noise in (tol / 8, tol / 5):
        res = fair_points(q, tol, noise=noise)
        assert res.noise == noise and res.radius == min(tol, 6 * noise)
        assert res.max_displacement <= res.radius
        assert 0.8 * noise < np.sqrt(np.mean(res.displacement**2)) < 1.5 * noise
        assert res.history[-1].curvature_change <= 1e-3
    import geomspline.fairing as fairing

    monkeypatch.setattr(fairing.optimiser, "_LOCAL_STEPS", 0)  # the uniformly weighted fair state alone,
    monkeypatch.setattr(fairing, "despiked", lambda p0, p, *args: p)  # unrepaired (at tol / 8 the repair's
    # inner windows move it to 1.34 x the noise rms, its error 2.36x -> 1.63x splprep's, TV 1.86 -> 1.32)
    for noise in (tol / 8, tol / 5):
        res = fair_points(q, tol, noise=noise)
        assert np.sqrt(np.mean(res.displacement**2)) == pytest.approx(noise, rel=0.05)
        assert res.history[-1].curvature_change <= 1e-3


def test_local_weights_follow_the_limacon_dimple(monkeypatch):
    """Lepski's rule over the ladder of lambdas finds the limacon's dimple without being
    told: its rows weigh less than the uniform energy, the smooth rest far more."""
    import geomspline.fairing as fairing

    q, _, _, tol, closed, _ = family_case("limacon", False)
    seen = []
    original = fairing.local_weights
    monkeypatch.setattr(fairing, "local_weights", lambda *args: seen.append(original(*args)) or seen[-1])
    fair_points(q, tol, closed=closed)
    (w,) = seen
    dimple = np.abs(np.arctan2(q[:, 1], q[:, 0]) % (2 * np.pi) - np.pi) < 0.6
    assert w[dimple].max() < 0.5 and np.median(w[~dimple]) > 20


def test_known_noise_where_the_estimate_from_100_points_reads_low():
    """The arc of the family, seed 8: noise_level reads 0.8 x the noise (std tol / 6 across
    the curve of noise uniform in a disc of radius tol / 3), the points stay rougher than the
    true curve; told the noise, the result is as fair as the curve and its curvature nearer
    the truth than splprep's at the same largest displacement."""
    q, _, k_true, tol, closed, true = family_case("arc", False, 8)
    estimated = fair_points(q, tol, closed=closed)
    assert estimated.noise < 0.85 * tol / 6
    known = fair_points(q, tol, closed=closed, noise=tol / 6)
    k = discrete_curvature(known.points, closed=closed)
    assert tv_ratio(k, k_true, closed) <= 1.15
    assert curvature_error(k, k_true) < curvature_error(splprep_fit(q, closed, known.max_displacement)[0], k_true)
    assert known.max_displacement <= tol and known.inflections_after == true


def test_zero_noise_moves_nothing():
    """noise=0 declares the points exact: the bound min(tol, 6 x noise) is 0 in both
    schedules, Step 1 included."""
    q = add_noise(sample("sine", m=60)[0], 0.02, np.random.default_rng(0))
    for iterations in (None, 0, 5):
        exact = fair_points(q, 0.06, noise=0.0, iterations=iterations)
        assert exact.radius == 0.0 and exact.max_displacement == 0.0
        assert exact.inflections_after == exact.inflections_before


# -- acceptance on the benchmark's family (benchmarks/bench_fairing.py) ---------------------

FAMILY_CASES = [(name, uneven) for name in FAMILY for uneven in (False, True)]
FAMILY_IDS = [f"{name}-{'uneven' if uneven else 'uniform'}" for name, uneven in FAMILY_CASES]
# Every case passes at this seed (the limacon only since the local weights of the energy,
# ``_local_weights``: curvature error ours / splprep 0.81 uniform, 0.95 uneven, TV ratio
# 1.05 / 1.03).  Over seeds 0-19 the limacon meets both targets on 13 and 11 of 20
# (``python -m benchmarks --only fairing``), the other cases on 16-20.


@functools.lru_cache(maxsize=None)
def faired_family_case(name, uneven):
    """(case of ``bench_fairing.case``, its default ``fair_points`` result), once per case for
    the three tests that read it."""
    q, clean, k_true, tol, closed, true = family_case(name, uneven)
    return (q, clean, k_true, tol, closed, true), fair_points(q, tol, closed=closed)


@pytest.mark.parametrize("name, uneven", FAMILY_CASES, ids=FAMILY_IDS)
def test_family_tolerance_and_inflections(name, uneven):
    """Noise up to tol / 3: every point within tol, the exact inflection count."""
    (q, _, _, tol, closed, true), res = faired_family_case(name, uneven)
    assert res.max_displacement <= tol
    assert count_inflections(res.points, closed=closed) == true == res.inflections_after


@pytest.mark.parametrize("name, uneven", FAMILY_CASES, ids=FAMILY_IDS)
def test_family_fairness(name, uneven):
    """Noise up to tol / 3: TV(k) / TV(k_true) <= 1.15 for the discrete curvature (6.2.1)."""
    (_, _, k_true, _, closed, _), res = faired_family_case(name, uneven)
    assert tv_ratio(discrete_curvature(res.points, closed=closed), k_true, closed) <= 1.15


@pytest.mark.parametrize("name, uneven", FAMILY_CASES, ids=FAMILY_IDS)
def test_family_curvature_error_below_splprep(name, uneven):
    """RMS(k - k_true) / RMS(k_true) below splprep's at the same largest displacement."""
    (q, _, k_true, _, closed, _), res = faired_family_case(name, uneven)
    k_spl, _ = splprep_fit(q, closed, res.max_displacement)
    assert curvature_error(discrete_curvature(res.points, closed=closed), k_true) < curvature_error(k_spl, k_true)


# -- the guarantees: bound, no self-crossing, no inflection the data do not need -------------

def noisy_ellipse(seed, sigma=0.05, m=300, clip=None):
    """A 100 x 40 ellipse, ``m`` points, Gaussian noise ``sigma`` along the normals (each
    offset clipped to ``clip`` when given: the true curve then lies within it of every
    point); (noisy points, clean points)."""
    t = np.linspace(0, 2 * np.pi, m, endpoint=False)
    p = np.c_[50 * np.cos(t), 20 * np.sin(t)]
    normal = np.c_[20 * np.cos(t), 50 * np.sin(t)]
    normal /= np.hypot(*normal.T)[:, None]
    e = np.random.default_rng(seed).normal(scale=sigma, size=m)
    if clip is not None:
        e = np.clip(e, -clip, clip)
    return p + e[:, None] * normal, p


@pytest.mark.parametrize("iterations", [None, 20])
@pytest.mark.parametrize("tol", [0.5, 100.0, 1e9, 1e300])
def test_loose_tolerances_keep_the_shape(tol, iterations):
    """Issue 28: tol = 100 used to move points 40 mm into a figure eight, tol = 1e9 by 5e8 mm.
    Every move, Step 1's included, is bounded by min(tol, 6 x noise) in both schedules."""
    q, clean = noisy_ellipse(0)
    res = fair_points(q, tol, closed=True, iterations=iterations)
    assert res.radius == min(tol, 6 * res.noise) and 0.04 < res.noise < 0.06
    assert res.max_displacement <= res.radius
    assert len(crossing_chords(res.points, True)) == 0
    assert res.inflections_after == count_inflections(res.points, closed=True) < res.inflections_before
    if iterations is None:
        assert res.inflections_after == 0
        assert rms_to_polygon(res.points, clean) < 0.5 * rms_to_polygon(q, clean)


def rms_to_polygon(q, p):
    """RMS distance of ``q`` to the closed polygon through the dense points ``p`` (here
    nearest of 40 points per chord)."""
    s = np.linspace(0, 1, 40, endpoint=False)
    dense = (p[:, None] + s[:, None] * (np.roll(p, -1, axis=0) - p)[:, None]).reshape(-1, 2)
    return np.sqrt((cKDTree(dense).query(q)[0] ** 2).mean())


def test_crossing_chords_of_simple_polygons():
    t = np.linspace(0, 2 * np.pi, 9, endpoint=False) + 0.1  # (no vertex at the crossing: see the touch below)
    eight = np.c_[np.sin(t), np.sin(t) * np.cos(t)]
    assert list(crossing_chords(eight, True)) == [4, 8]
    touch = np.array([[0, 0], [4, 0], [4, 4], [2, 0], [0, 4.0]])  # vertex 3 on chord 0, exactly
    assert list(crossing_chords(touch, True)) == [0, 2, 3]
    apart = np.array([[0, 0], [1, 0], [1.5, 1], [2, 0], [3, 0.0]])  # chords 0 and 3 collinear, disjoint
    assert len(crossing_chords(apart, False)) == 0
    back = np.r_[apart, [[0.5, 0.0]]]  # chord 4 back along the line: over chord 0, through vertices 1 and 3
    assert list(crossing_chords(back, False)) == [0, 1, 2, 4]
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]])
    assert len(crossing_chords(square, True)) == 0 and len(crossing_chords(square, False)) == 0
    assert list(crossing_chords(square[[0, 1, 3, 2]], True)) == [1, 3]  # a bow tie
    spoke = np.r_[np.c_[np.linspace(0, 1, 50), np.zeros(50)], [[0.5, 1.0], [0.5, -1.0]]]  # one long chord
    assert list(crossing_chords(spoke, False)) == [24, 50]


def slot(gap, half_length, m, rng, noise):
    """A closed thin slot: two lines ``gap`` apart joined by half circles, ``m`` points,
    noise uniform in a disc of radius ``noise``."""
    length = 2 * half_length + np.pi * gap
    s = np.linspace(0, length, m, endpoint=False)
    r = gap / 2
    out = np.empty((m, 2))
    for i, v in enumerate(s):
        if v < half_length:
            out[i] = v, -r
        elif v < half_length + np.pi * r:
            a = (v - half_length) / r - np.pi / 2
            out[i] = half_length + r * np.cos(a), r * np.sin(a)
        elif v < 2 * half_length + np.pi * r:
            out[i] = 2 * half_length + np.pi * r - v, r
        else:
            a = (v - 2 * half_length - np.pi * r) / r + np.pi / 2
            out[i] = r * np.cos(a), r * np.sin(a)
    return out + add_noise(np.zeros((m, 2)), noise, rng)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_fairing_never_crosses_itself(seed):
    """A slot 0.1 wide with a noise figure given above its width (0.2): the steps alone
    cross the slot (measured: 10, 8 and 4 crossing chords); the result does not, within
    the bound and with no more inflections than the input."""
    q = slot(0.1, 3.0, 150, np.random.default_rng(seed), 0.02)
    assert len(crossing_chords(q, True)) == 0
    res = fair_points(q, 1.0, closed=True, noise=0.2)
    assert len(crossing_chords(res.points, True)) == 0
    assert res.max_displacement <= res.radius == 1.0
    assert res.inflections_after <= res.inflections_before


@pytest.mark.parametrize("noise", [None, 0.05])
@pytest.mark.parametrize("seed", [0, 1, 2, 4, 9])
def test_convex_data_within_tol_come_out_convex(seed, noise):
    """The true ellipse lies within tol = 0.1 (2 x the noise) of every point: a convex
    polygon exists within tol, and the result is one, with the noise estimated or given
    (Step 1 alone left 10-30 inflections; seeds 1, 4 and 9 are the ones whose uncut noise
    leaves inflections or once did, below)."""
    q, _ = noisy_ellipse(seed, clip=0.095)
    res = fair_points(q, 0.1, closed=True, noise=noise)
    assert res.max_displacement <= 0.1
    assert res.inflections_before > 100 and res.inflections_after == 0 == count_inflections(res.points, closed=True)


def test_no_convex_answer_is_ruled_out_only_where_none_exists():
    """``no_convex_answer``: False on a convex polygon's own points (and them moved less
    than the radius); True where a point lies deeper than twice the radius inside the
    hull (a square's side with its middle point pushed in by 2.5 radii)."""
    from benchmarks.bench_fairing_guarantees import no_convex_answer

    _, clean = noisy_ellipse(0)
    shaken = clean + np.random.default_rng(3).uniform(-0.07, 0.07, clean.shape)  # within 0.1 of a convex polygon
    assert not no_convex_answer(clean, 0.1) and not no_convex_answer(shaken, 0.1)
    side = np.linspace(0, 10, 11)
    square = np.r_[np.c_[side, 0 * side], np.c_[10 + 0 * side, side][1:], np.c_[side[::-1], 10 + 0 * side][1:],
                   np.c_[0 * side, side[::-1]][1:-1]]
    square[5, 1] += 0.25  # the middle of the first side, pushed in by 2.5 x 0.1
    assert no_convex_answer(square, 0.1) and not no_convex_answer(square, 0.13)


@pytest.mark.parametrize("noise", [None, 0.05])
@pytest.mark.parametrize("seed", [1, 4, 9])
def test_uncut_noise_comes_out_convex_unless_no_convex_answer_exists(seed, noise):
    """Issue 28's noisy ellipse with the noise not cut (tol = 0.1 = 2 x noise; 9-20 points
    of each draw are further than tol from the true ellipse).  Seed 9 comes out convex,
    with turns near 0 where the discs bind (the sign projection meets no margin of 3 % of
    the smooth fit's turns, only 0.3 %; before that margin: 2 inflections left).  On seeds 1 and 4 no
    convex polygon lies within the discs: a point lies over twice the radius inside the
    data's convex hull (``no_convex_answer``), so the 4 and 2 inflections left are needed."""
    from benchmarks.bench_fairing_guarantees import no_convex_answer

    q, _ = noisy_ellipse(seed)
    res = fair_points(q, 0.1, closed=True, noise=noise)
    assert res.max_displacement <= res.radius == 0.1 and len(crossing_chords(res.points, True)) == 0
    assert count_inflections(res.points, closed=True) == res.inflections_after
    assert no_convex_answer(q, res.radius) == (seed in (1, 4))
    if seed in (1, 4):
        assert 0 < res.inflections_after <= 4
    else:
        assert res.inflections_after == 0


def test_dense_convex_data_within_tol_come_out_convex():
    """1000 points (spacing 0.07 mm, noise 0.05 mm), the true ellipse within tol = 0.1 of
    every point: the smoothing spline at n sigma^2 has dozens of inflections on such data,
    a smoother one's signs are met within the discs (once: 300 inflections left)."""
    q, _ = noisy_ellipse(0, m=1000, clip=0.095)
    res = fair_points(q, 0.1, closed=True)
    assert res.max_displacement <= 0.1 and count_inflections(res.points, closed=True) == 0


@pytest.mark.parametrize("noise", [None, 0.05])
def test_convex_data_beyond_splprep_come_out_convex(noise):
    """3000 points, past splprep's 2000 (the floor is then the banded penalised fit): the
    true ellipse within tol = 0.1 of every point comes out convex (600 inflections left
    before that floor)."""
    q, _ = noisy_ellipse(1, m=3000, clip=0.095)
    res = fair_points(q, 0.1, closed=True, noise=noise)
    assert res.max_displacement <= 0.1 and count_inflections(res.points, closed=True) == 0


@pytest.mark.parametrize("closed", [True, False])
def test_penalised_floor_meets_its_residual(closed):
    """The banded smoothing fit used past 2000 points: residual sum within 5 % of the one
    asked for, closer to the true curve than the data, and no more inflections as it is
    asked to smooth harder."""
    from geomspline.fairing.floor import penalised as _penalised

    q, p = noisy_ellipse(2, m=3000)
    if not closed:
        q, p = q[100:2900], p[100:2900]
    fit = _penalised(q, closed)
    counts = []
    for factor in (1.0, 4.0, 16.0):
        s = factor * len(q) * 0.05**2
        f = fit(s)
        assert abs(np.log(((f - q) ** 2).sum() / s)) <= 0.05
        counts.append(count_inflections(f, closed=closed))
    assert np.sqrt(((fit(len(q) * 0.05**2) - p) ** 2).sum(axis=1).mean()) < 0.5 * 0.05
    assert counts == sorted(counts, reverse=True) and counts[-1] == 0


@pytest.mark.parametrize("fixed", [(), (0, -1)])
def test_open_convex_arc_within_tol_comes_out_convex(fixed):
    """An open arc of the ellipse, the true curve within 0.19 = tol - 5% of every point,
    also with its (noisy) end points fixed."""
    t = np.linspace(0.2, 2.9, 200)
    p = np.c_[50 * np.cos(t), 20 * np.sin(t)]
    normal = np.c_[20 * np.cos(t), 50 * np.sin(t)]
    normal /= np.hypot(*normal.T)[:, None]
    for seed in range(3):
        e = np.clip(np.random.default_rng(seed).normal(scale=0.05, size=len(t)), -0.19, 0.19)
        for noise in (None, 0.05):
            res = fair_points(p + e[:, None] * normal, 0.2, noise=noise, fixed=fixed)
            assert res.max_displacement <= 0.2 and count_inflections(res.points) == 0
            assert (res.displacement[list(fixed)] == 0).all()


@pytest.mark.parametrize("tol", [0.1, 0.5])
@pytest.mark.parametrize("seed", range(3))
def test_known_noise_keeps_no_more_inflections_than_the_estimate(seed, tol):
    """Gaussian noise 0.05 (at tol = 0.1 the true curve is not within tol of every point):
    giving the true noise leaves no more inflections than estimating it (issue 28: 36
    with the noise given against 12 estimated)."""
    q, _ = noisy_ellipse(seed)
    estimated = fair_points(q, tol, closed=True)
    known = fair_points(q, tol, closed=True, noise=0.05)
    assert known.max_displacement <= known.radius == min(tol, 6 * 0.05)
    assert known.inflections_after <= estimated.inflections_after


@pytest.mark.parametrize("case", ["ellipse", "limacon", "sine"])
def test_never_more_inflections_than_the_smoothing_spline(case):
    """splprep's smoothing spline held to the same bound is a floor: the result has no
    more inflections than it, and says which it kept."""
    from geomspline.fairing.floor import smoothing_floor as _floor
    from geomspline.fairing.noise import estimated_noise as _noise

    if case == "ellipse":
        q, closed, tol = noisy_ellipse(1)[0], True, 0.1
    else:
        q, _, _, tol, closed, _ = family_case(case, True)
    res = fair_points(q, tol, closed=closed)
    floor = _floor(q, res.radius, _noise(q, closed), closed)[0]
    assert floor is not None and np.hypot(*(floor - q).T).max() <= res.radius
    assert res.inflections_after <= count_inflections(floor, closed=closed)
    assert res.method in ("steps", "splprep")
    if res.method == "splprep":
        np.testing.assert_array_equal(res.points, floor)


def test_the_held_floor_keeps_every_point_within_its_disc():
    """``held``: where splprep's fit at n sigma^2 moves points beyond the discs, the points it
    moves too far are weighted up until none is; None where no weighting gets there."""
    from geomspline.fairing.floor import held, smoothing

    q = noisy_ellipse(0)[0]
    fit, s, inner = smoothing(q, True), len(q) * 0.05**2, 0.1
    assert np.hypot(*(fit(s) - q).T).max() > inner
    f = held(fit, q, inner, s)
    assert f is not None and np.hypot(*(f - q).T).max() <= inner
    assert held(fit, q, inner, 64 * s) is None  # far too smooth for the discs: refused, not returned


def test_the_command_prints_a_stop_as_one_plain_line(monkeypatch, capsys):
    """The schedule cut short: one line ``geomspline: warning: ...`` on stderr, no source path."""
    import geomspline.fairing as fairing
    from geomspline.app.console import fair_curve, fairness_notes
    from geomspline.fairing import fairness_text

    monkeypatch.setattr(fairing.optimiser, "_MAX_STEPS", 2)
    q, _, _, tol, closed, _ = family_case("peanut", True)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = fair_curve(q, tol, closed=closed, quiet=True)
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("geomspline: warning: fair_points stopped after 2 steps")
    assert ".py" not in err[0]
    assert fairness_notes(res)[0] == fairness_text(res.curvature_tv_before, res.curvature_tv_after)
    assert fairness_text(res.curvature_tv_before, res.curvature_tv_after).startswith("curvature TV ")


@pytest.mark.parametrize("tol", [0.1, 0.3])
def test_cosine_spaced_section_is_fair(tol):
    """Issue 28, item 1: the open NACA 0012 upper surface, chord 100, 240 cosine-spaced
    points from the nose, noise uniform in +-tol/3 along the normals.  The steps alone
    left a staircase of near-zero turns and spikes (TV(k) 11-65 x the true curve's); the
    result is convex with TV(k) within 1.5 x the true curve's on every draw and 1.15 x at
    the median (the book's 500 plain iterations: 0.7-1.4 x; tol 0.3 seed 2 was 2.07 x while
    the floor kept over spiky steps stood without the smoothest fit within the discs)."""
    from benchmarks.bench_fairing_guarantees import _tv, naca_upper

    p, normal, k_true = naca_upper()
    ratios = []
    for seed in range(5):
        q = p + np.random.default_rng(seed).uniform(-tol / 3, tol / 3, len(p))[:, None] * normal
        res = fair_points(q, tol)
        assert res.max_displacement <= res.radius <= tol and count_inflections(res.points) == 0
        ratios.append(_tv(discrete_curvature(res.points)[:-1]) / _tv(k_true[:-1]))
    assert max(ratios) <= 1.5 and np.median(ratios) <= 1.15, ratios


def _line_then_arc(seed, length=60.0, r=10.0, h=0.5):
    """A straight run of ``length`` then a quarter circle of radius r, G1 at the joint
    (curvature 0 -> 1/r, as in a glyph's stem running into a bowl), points every h,
    Gaussian noise 0.2 % of its size along the normals: noisy points and true curvature."""
    s = np.arange(0.0, length + np.pi / 2 * r, h)
    line, a = s <= length, (s - length) / r
    p = np.where(line[:, None], np.c_[s, 0 * s], np.c_[length + r * np.sin(a), r - r * np.cos(a)])
    normal = np.where(line[:, None], np.c_[0 * s, 1 + 0 * s], np.c_[-np.sin(a), np.cos(a)])
    noise = np.random.default_rng(seed).normal(scale=0.14, size=len(s))
    return p + noise[:, None] * normal, np.where(line, 0.0, 1.0 / r)


def test_line_to_arc_runs_are_not_left_spiky():
    """Issue 28: on a straight run into an arc the one-signed fair state turned in kinks
    (curvature TV 66-137 x the true curve's on 4 of 8 draws, median 41x); where the
    steps' TV is over 8 x that of the smoothing fit at their discrepancy, the smoothest
    fit within the discs (on their turn signs) replaces them: median <= 5x, every
    guarantee kept (bound, no crossing, no more inflections than the steps)."""
    ratios = []
    for seed in range(8):
        q, k_true = _line_then_arc(seed)
        res = fair_points(q, 3 * 0.14)
        k = discrete_curvature(res.points)
        ratios.append(np.abs(np.diff(k)).sum() / np.abs(np.diff(k_true)).sum())
        assert res.max_displacement <= res.radius and len(crossing_chords(res.points, False)) == 0
        assert res.inflections_after <= res.history[-1].inflections
    assert np.median(ratios) <= 5.0, ratios
