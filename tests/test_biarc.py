"""Biarc spline interpolation with optimal tangents (seed 6.1)."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy.optimize import minimize

from geomspline import ArcSpline, biarc_interpolate, chord_angles, optimal_tangents


def cross(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def joint_mismatch(spline):
    """Largest angle (rad) between the end tangent of a segment and the next start."""
    a, b = spline.end_tangents[:-1], spline.start_tangents[1:]
    if spline.closed:
        a, b = spline.end_tangents, np.roll(spline.start_tangents, -1, axis=0)
    return np.abs(np.arctan2(cross(a, b), (a * b).sum(axis=1))).max()


def position_gaps(spline):
    a, b = spline.end_points[:-1], spline.start_points[1:]
    if spline.closed:
        a, b = spline.end_points, np.roll(spline.start_points, -1, axis=0)
    return np.linalg.norm(a - b, axis=1).max()


def assert_interpolates(spline, points, tol=1e-9):
    extent = np.ptp(points, axis=0).max()
    n = len(points)
    assert len(spline) == 2 * (n if spline.closed else n - 1)
    np.testing.assert_allclose(spline.start_points[0::2], points[: len(spline) // 2], atol=tol * extent, rtol=0)
    ends = spline.end_points[1::2]
    expect = np.roll(points, -1, axis=0) if spline.closed else points[1:]
    np.testing.assert_allclose(ends, expect, atol=tol * extent, rtol=0)
    assert position_gaps(spline) <= tol * extent
    assert joint_mismatch(spline) < 1e-9


def ellipse(t, a=3.0, b=1.0):
    return np.c_[a * np.cos(t), b * np.sin(t)], np.c_[-a * np.sin(t), b * np.cos(t)]


def distance_to_ellipse(q, a=3.0, b=1.0):
    """Exact distance from points to the ellipse (Newton on the foot parameter)."""
    t = np.arctan2(a * q[:, 1], b * q[:, 0])
    for _ in range(40):
        c, s = np.cos(t), np.sin(t)
        dx, dy = a * c - q[:, 0], b * s - q[:, 1]
        f = -a * s * dx + b * c * dy
        fp = (a * s) ** 2 + (b * c) ** 2 - a * c * dx - b * s * dy
        t = t - f / fp
    return np.hypot(a * np.cos(t) - q[:, 0], b * np.sin(t) - q[:, 1])


def spiral(t):
    """Archimedean-like spiral r = 1 + t, with its tangent."""
    r = 1.0 + t
    p = np.c_[r * np.cos(t), r * np.sin(t)]
    d = np.c_[np.cos(t) - r * np.sin(t), np.sin(t) + r * np.cos(t)]
    return p, d


def distance_to_spiral(q, t_lo, t_hi):
    """Distance to the spiral by bounded minimisation started from a dense table."""
    tt = np.linspace(t_lo, t_hi, 20001)
    table, _ = spiral(tt)
    i = np.argmin(((q[:, None, :] - table[None, ::10, :]) ** 2).sum(-1), axis=1) * 10
    t = tt[i]
    for _ in range(30):  # Newton on (p(t) - q) . p'(t) = 0
        r = 1 + t
        c, s = np.cos(t), np.sin(t)
        p = np.c_[r * c, r * s]
        d1 = np.c_[c - r * s, s + r * c]
        d2 = np.c_[-2 * s - r * c, 2 * c - r * s]
        g = ((p - q) * d1).sum(1)
        h = (d1 * d1).sum(1) + ((p - q) * d2).sum(1)
        t = np.clip(t - g / h, t_lo, t_hi)
    return np.linalg.norm(spiral(t)[0] - q, axis=1)


def angle_error(t, exact):
    e = exact / np.linalg.norm(exact, axis=1)[:, None]
    return np.abs(np.arctan2(cross(t, e), (t * e).sum(1))).max()


def orders(errors):
    e = np.asarray(errors)
    return np.log2(e[:-1] / e[1:])


# -- interpolation and continuity -------------------------------------------------------

@pytest.mark.parametrize("closed", [False, True])
def test_interpolates_and_is_g1(closed):
    rng = np.random.default_rng(1)
    t = np.sort(rng.uniform(0, 2 * np.pi, 60)) if closed else np.sort(rng.uniform(0, 4, 60))
    pts = ellipse(t)[0] if closed else np.c_[t, np.sin(2 * t)]
    s = biarc_interpolate(pts, closed=closed)
    assert_interpolates(s, pts)
    assert s.closed is closed


def test_end_tangents_are_honoured():
    pts = np.c_[np.linspace(0, 3, 12), np.cos(np.linspace(0, 3, 12))]
    t0, t1 = np.array([0.0, 1.0]), np.array([1.0, -1.0]) / np.sqrt(2)
    s = biarc_interpolate(pts, t0, t1)
    np.testing.assert_allclose(s.start_tangents[0], t0, atol=1e-12)
    np.testing.assert_allclose(s.end_tangents[-1], t1, atol=1e-12)
    tan = optimal_tangents(pts, [0, 5], [3, -3])
    np.testing.assert_allclose(tan[0], t0, atol=1e-12)
    np.testing.assert_allclose(tan[-1], t1, atol=1e-12)


def test_explicit_tangents_override_optimal_ones():
    pts, d = ellipse(np.linspace(0, 2, 9))
    s = biarc_interpolate(pts, tangents=d)
    unit = d / np.linalg.norm(d, axis=1)[:, None]
    np.testing.assert_allclose(s.start_tangents[0::2], unit[:-1], atol=1e-12)
    np.testing.assert_allclose(s.end_tangents[-1], unit[-1], atol=1e-12)


def test_closed_seam_is_like_any_other_point():
    t = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    pts = ellipse(t)[0]
    tan = optimal_tangents(pts, closed=True)
    shifted = optimal_tangents(np.roll(pts, 7, axis=0), closed=True)
    np.testing.assert_allclose(np.roll(tan, 7, axis=0), shifted, atol=1e-12)
    # a last point equal to the first is accepted and dropped
    s = biarc_interpolate(np.vstack([pts, pts[:1]]), closed=True)
    assert len(s) == 2 * len(pts)
    assert_interpolates(s, pts)


def test_tangents_solve_the_seed_energy():
    """The linear system is the stationary point of U (6.1.3): minimise U directly."""
    rng = np.random.default_rng(3)
    x = np.cumsum(rng.uniform(0.5, 1.5, 9))
    pts = np.c_[x, 0.3 * np.sin(x)]
    lam = 1.5
    t0 = np.array([1.0, 0.2])
    t1 = np.array([1.0, -0.1])
    alpha, beta, length = chord_angles(pts, optimal_tangents(pts, t0, t1, lam=lam, shape_preserving=False))
    d = np.diff(pts, axis=0)
    psi = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    dtheta = np.diff(psi)

    def energy(a_free):  # alpha_2..alpha_n, (6.1.3) with beta_i = dtheta_i - alpha_{i+1}
        a = np.concatenate([[alpha[0]], a_free])
        b = np.concatenate([dtheta - a[1:], [beta[-1]]])
        return ((b[:-1] ** 2 / length[:-1] + a[1:] ** 2 / length[1:]).sum()
                + lam * ((a - b) ** 2 / length).sum())

    best = minimize(energy, np.zeros(len(alpha) - 1), method="BFGS", options={"gtol": 1e-12})
    np.testing.assert_allclose(alpha[1:], best.x, atol=1e-6)


# -- convergence -----------------------------------------------------------------------

@pytest.mark.parametrize("closed", [False, True])
def test_third_order_convergence_on_an_ellipse(closed):
    dev, tan_err = [], []
    for n in (20, 40, 80, 160, 320):
        t = np.linspace(0, 2 * np.pi, n, endpoint=False) if closed else np.linspace(0.3, 2.5, n)
        pts, d = ellipse(t)
        s = biarc_interpolate(pts, closed=closed)
        dev.append(distance_to_ellipse(s.sample(20 * n)).max())
        tan_err.append(angle_error(optimal_tangents(pts, closed=closed), d))
    assert orders(dev)[-3:].min() >= 2.7, dev
    assert orders(tan_err)[-3:].min() >= 1.8, tan_err


def test_third_order_convergence_on_a_spiral():
    dev, tan_err = [], []
    for n in (20, 40, 80, 160):
        t = np.linspace(0, 3 * np.pi, n)
        pts, d = spiral(t)
        s = biarc_interpolate(pts)
        dev.append(distance_to_spiral(s.sample(30 * n), 0, 3 * np.pi).max())
        tan_err.append(angle_error(optimal_tangents(pts), d))
    assert orders(dev)[-2:].min() >= 2.7, dev
    assert orders(tan_err)[-2:].min() >= 1.8, tan_err


# -- invariance ------------------------------------------------------------------------

@pytest.mark.parametrize("scale", [1e-6, 1e-3, 1.0, 1e3, 1e6])
def test_similarity_invariance(scale):
    rng = np.random.default_rng(5)
    pts = np.cumsum(rng.normal(size=(30, 2)), axis=0)
    base = biarc_interpolate(pts)
    a = 0.7
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    shift = np.array([12.5, -3.0]) * scale
    moved = biarc_interpolate(scale * pts @ rot.T + shift)
    np.testing.assert_allclose(moved.start_points, scale * base.start_points @ rot.T + shift,
                               atol=1e-9 * scale * np.ptp(pts))
    np.testing.assert_allclose(moved.start_tangents, base.start_tangents @ rot.T, atol=1e-9)
    np.testing.assert_allclose(moved.curvatures * scale, base.curvatures, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(moved.lengths, scale * base.lengths, rtol=1e-9)


# -- degenerate geometry ---------------------------------------------------------------

def test_collinear_points_give_exact_lines():
    a = 0.3
    direction = np.array([np.cos(a), np.sin(a)])
    pts = np.array([5.0, -2.0]) + np.linspace(0, 10, 25)[:, None] * direction
    s = biarc_interpolate(pts)
    assert (s.curvatures == 0).all()
    assert np.isinf(s.radii).all() and np.isnan(s.centers).all()
    assert_interpolates(s, pts)
    np.testing.assert_allclose(s.total_length, 10.0, rtol=1e-12)


def test_collinear_run_inside_a_curve_has_no_huge_radii():
    x = np.linspace(-3, 3, 31)
    pts = np.c_[x, np.where(np.abs(x) < 1, 0.0, (np.abs(x) - 1) ** 2)]
    s = biarc_interpolate(pts)
    assert_interpolates(s, pts)
    finite = np.isfinite(s.radii)
    assert np.all(s.radii[finite] < 1e6 * np.ptp(pts))
    assert np.isfinite(s.curvatures).all() and (s.lengths > 0).all()


@pytest.mark.parametrize("turn_deg", [90, 150, 170])
def test_sharp_turns_give_valid_biarcs(turn_deg):
    a = np.radians(turn_deg)
    pts = np.array([[-2, 0], [-1, 0], [0, 0], [np.cos(a), np.sin(a)], [2 * np.cos(a), 2 * np.sin(a)]])
    s = biarc_interpolate(pts)
    assert_interpolates(s, pts)
    assert (s.lengths > 0).all() and np.isfinite(s.curvatures).all()
    # total turning follows the data's: the spline turns left by about the given angle
    assert abs(s.sweep_angles.sum() - a) < 1e-9


@pytest.mark.parametrize("pts", [
    [(-2, 0), (5, 0), (1, 0)],  # a hairpin: the data double back on one line
    [(0, 0), (1, 0), (2, 0), (1.5, 0)],
])
def test_points_doubling_back_give_a_loop(pts):
    pts = np.array(pts, dtype=float)
    s = biarc_interpolate(pts)
    assert_interpolates(s, pts)
    assert np.isfinite(s.curvatures).all() and (s.lengths > 0).all()
    assert abs(s.sweep_angles.sum()) <= 2 * np.pi + 1e-9  # one loop, no spiralling


def test_c_and_s_type_biarcs():
    # C type: both chord angles of one sign; theta = alpha puts the junction tangent on the chord
    p0, p1 = np.array([0.0, 0.0]), np.array([1.0, 0.0])
    c = biarc_interpolate([p0, p1], [np.cos(0.4), -np.sin(0.4)], [np.cos(0.2), np.sin(0.2)])
    assert np.sign(c.curvatures[0]) == np.sign(c.curvatures[1]) == 1
    np.testing.assert_allclose(c.start_tangents[1], [1.0, 0.0], atol=1e-12)
    # S type: opposite signs -> an inflection at the junction, equal chords
    s = biarc_interpolate([p0, p1], [np.cos(0.4), np.sin(0.4)], [np.cos(0.3), np.sin(0.3)])
    assert s.curvatures[0] < 0 < s.curvatures[1]
    junction = s.start_points[1]
    np.testing.assert_allclose(np.linalg.norm(junction - p0), np.linalg.norm(p1 - junction), rtol=1e-12)
    for spline in (c, s):
        np.testing.assert_allclose(spline.end_points[-1], p1, atol=1e-14)
        assert joint_mismatch(spline) < 1e-12


point_sets = st.integers(3, 40).flatmap(lambda n: st.lists(
    st.tuples(st.floats(0.05, 3.0), st.floats(-2.6, 2.6)), min_size=n, max_size=n))


@settings(max_examples=60, deadline=None)
@given(point_sets, st.booleans())
def test_random_point_sets(steps, closed):
    """Random walks with bounded turns: always a finite, interpolating, G1 spline."""
    length, turn = np.array(steps).T
    heading = np.cumsum(turn)
    pts = np.cumsum(np.c_[length * np.cos(heading), length * np.sin(heading)], axis=0)
    if closed and np.linalg.norm(pts[-1] - pts[0]) < 1e-3:
        pts = pts[:-1]
    s = biarc_interpolate(pts, closed=closed)
    assert np.isfinite(s.curvatures).all() and (s.lengths > 0).all()
    assert_interpolates(s, pts)


def sign_changes(values):
    v = values[values != 0]
    return int((np.sign(v[1:]) != np.sign(v[:-1])).sum())


@settings(max_examples=60, deadline=None)
@given(st.integers(4, 40), st.integers(0, 3), st.integers(0, 10_000))
def test_shape_preserving_spline_has_the_polygon_inflections(n, waves, seed):
    """Tangents between the chords: every biarc is C type where the polygon turns one
    way, so the spline changes curvature sign exactly where the polygon does."""
    rng = np.random.default_rng(seed)
    x = np.cumsum(rng.uniform(0.3, 1.7, n))
    y = np.sin(waves * np.pi * x / x[-1] + 0.3) + 0.05 * rng.normal(size=n)
    pts = np.c_[x, y]
    d = np.diff(pts, axis=0)
    turns = cross(d[:-1], d[1:])
    assert np.abs(turns).min() > 0  # no straight points: a corner between lines forces S arcs
    s = biarc_interpolate(pts)
    assert sign_changes(s.curvatures) == sign_changes(turns)
    plain = biarc_interpolate(pts, shape_preserving=False)
    assert sign_changes(plain.curvatures) >= sign_changes(turns)
    assert_interpolates(s, pts)


def test_shape_preserving_pins_tangents_next_to_straight_runs():
    x = np.linspace(-3, 3, 31)
    pts = np.c_[x, np.where(x < 0, 0.0, x ** 2 / 3)]  # a line, then a convex arc
    s = biarc_interpolate(pts)
    assert (s.curvatures[: 2 * 15] == 0).all()  # the straight run stays exactly straight
    assert (s.curvatures[2 * 15:] >= 0).all()  # and the rest never bends the wrong way


# -- bad input -------------------------------------------------------------------------

@pytest.mark.parametrize("points, message", [
    ([[0, 0], [1, np.nan], [2, 0]], "non-finite.*index 1"),
    ([[0, 0], [1, np.inf]], "non-finite"),
    ([[0, 0, 0], [1, 1, 1]], "shape"),
    ([[0, 0]], "at least 2"),
    ([[0, 0], [1, 0], [1, 0], [2, 1]], "points 1 and 2 coincide"),
    ("abc", "cannot be read"),
])
def test_bad_points(points, message):
    with pytest.raises(ValueError, match=message):
        biarc_interpolate(points)


def test_bad_closed_and_tangents():
    with pytest.raises(ValueError, match="at least 3"):
        biarc_interpolate([[0, 0], [1, 0]], closed=True)
    with pytest.raises(ValueError, match="zero-length"):
        biarc_interpolate([[0, 0], [1, 0], [2, 1]], start_tangent=[0, 0])
    with pytest.raises(ValueError, match="zero-length vector at index 1"):
        biarc_interpolate([[0, 0], [1, 0], [2, 1]], tangents=[[1, 0], [0, 0], [1, 1]])
    with pytest.raises(ValueError, match="lam"):
        optimal_tangents([[0, 0], [1, 0], [2, 1]], lam=-1)
    with pytest.raises(ValueError, match="no end tangents"):
        optimal_tangents([[0, 0], [1, 0], [2, 1]], [1, 0], closed=True)


def test_two_points_give_a_line_or_a_biarc():
    s = biarc_interpolate([[0, 0], [2, 1]])
    assert (s.curvatures == 0).all()
    np.testing.assert_allclose(s.total_length, np.sqrt(5))
    assert isinstance(s, ArcSpline)


@pytest.mark.parametrize("scale", [1e16, 1e300])
def test_coordinates_that_would_overflow_are_refused_before_computing(scale):
    """One ValueError naming the coordinate, no numpy overflow warning (issue 31, item 9)."""
    import warnings

    from geomspline import approximate_arcs, fair_points
    from geomspline.scattered import ShepardInterpolator, ThinPlateSpline

    t = np.linspace(0, 2 * np.pi, 30, endpoint=False)
    p = np.column_stack([np.cos(t), np.sin(t)]) * scale
    calls = [lambda: biarc_interpolate(p, closed=True), lambda: fair_points(p, 0.01 * scale, closed=True),
             lambda: approximate_arcs(p, 0.01 * scale, closed=True), lambda: ThinPlateSpline(p, t),
             lambda: ShepardInterpolator(p / scale, t * scale)]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for call in calls:
            with pytest.raises(ValueError, match=r"(coordinate|value) at index \d+: [0-9.e+-]+ is beyond \+-1e\+15"):
                call()


def test_where_shape_preservation_cannot_hold_one_inflection_each_side():
    """The documented exception (issue 31, item 13): a point that turns between two straight
    runs gets exactly one added inflection on each side -- the fewest any G1 curve through
    the points can have -- and a smooth convex curve none."""
    line = np.column_stack([np.arange(7.0), np.zeros(7)])
    kinked = np.vstack([line, line[-1] + np.column_stack([np.arange(1.0, 6.0), 0.2 * np.arange(1.0, 6.0)])])
    from geomspline.inflections import count_inflections

    assert count_inflections(kinked) == 0
    spline = biarc_interpolate(kinked)
    assert spline.inflections == 2
    t = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    assert biarc_interpolate(np.column_stack([3 * np.cos(t), np.sin(t)]), closed=True).inflections == 0
