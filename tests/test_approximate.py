"""Fewest-arcs G1 approximation within a tolerance (approximate_arcs).

Every result is checked independently of the certificate: the spline is sampled
densely and measured against the polyline by brute force, and the polyline is
sampled densely and measured with ArcSpline.distance_to.
"""

import functools
import pathlib

import numpy as np
import pytest
from hypothesis import example, given, settings, strategies as st
from scipy.spatial import cKDTree

from geomspline import biarc_segments, optimal_tangents
from geomspline.approximate import approximate_arcs
from geomspline.approximate.kernels import arc_to_segment as _arc_to_segment, segment_to_arc as _segment_to_arc
from geomspline.core.planar import arc_point as _arc_point


# -- curves ----------------------------------------------------------------------------

def limacon(n, e=0.6, closed=True):
    """Cardioid-like curve r = 1 + e cos t (e = 1 is the cardioid)."""
    t = np.linspace(0, 2 * np.pi, n, endpoint=not closed)
    r = 1 + e * np.cos(t)
    return np.c_[r * np.cos(t), r * np.sin(t)]


def ellipse(n, a=2.0, b=1.0, closed=True, span=2 * np.pi):
    t = np.linspace(0, span, n, endpoint=not closed)
    return np.c_[a * np.cos(t), b * np.sin(t)], np.c_[-a * np.sin(t), b * np.cos(t)]


def spiral(n):
    u = np.linspace(0, 6 * np.pi, n)
    return np.c_[(1 + 0.2 * u) * np.cos(u), (1 + 0.2 * u) * np.sin(u)]


def sine(n):
    x = np.linspace(0, 4 * np.pi, n)
    return np.c_[x, np.sin(x)]


CURVES = {
    "limacon-closed": (lambda: limacon(1500), True),
    "ellipse-closed": (lambda: ellipse(1200)[0], True),
    "spiral-open": (lambda: spiral(1500), False),
    "sine-open": (lambda: sine(1000), False),
    "limacon-open": (lambda: limacon(1500, e=0.9, closed=False), False),
}


# -- independent checks ------------------------------------------------------------------

def extent(p):
    return float(np.ptp(p, axis=0).max())


def polyline(p, closed):
    return np.vstack([p, p[:1]]) if closed else p


def distance_to_polyline(y, p, closed, k=16):
    """Distance from points y to the polyline: the k edges with the nearest midpoints,
    checked to be enough (no farther edge can be closer), else all edges."""
    q = polyline(p, closed)
    a, d = q[:-1], np.diff(q, axis=0)
    half = 0.5 * np.linalg.norm(d, axis=1).max()
    k = min(k, len(a))
    near, idx = cKDTree(a + 0.5 * d).query(y, k=k)
    idx = idx.reshape(len(y), k)
    out = segment_distance(y[:, None, :], a[idx], d[idx]).min(axis=1)
    unsure = np.flatnonzero(np.asarray(near).reshape(len(y), k)[:, -1] - half < out)
    for c in range(0, len(unsure), 64):
        rows = unsure[c:c + 64]
        out[rows] = segment_distance(y[rows, None, :], a[None], d[None]).min(axis=1)
    return out


def segment_distance(y, a, d):
    w = y - a
    t = np.clip((w * d).sum(-1) / (d * d).sum(-1), 0, 1)
    return np.linalg.norm(w - t[..., None] * d, axis=-1)


def dense_deviation(spline, p, closed, step):
    """Two-sided distance spline <-> polyline by dense sampling of both."""
    y = spline.sample(tol=step)
    q = polyline(p, closed)
    f = np.linspace(0, 1, 9, endpoint=False)
    x = (q[:-1, None, :] + f[None, :, None] * np.diff(q, axis=0)[:, None, :]).reshape(-1, 2)
    x = np.vstack([x, q[-1:]])
    return max(distance_to_polyline(y, p, closed).max(), spline.distance_to(x).max())


def joint_errors(spline):
    """(largest tangent angle, largest position gap) at the joints."""
    ta, tb = spline.end_tangents, np.roll(spline.start_tangents, -1, axis=0)
    pa, pb = spline.end_points, np.roll(spline.start_points, -1, axis=0)
    if not spline.closed:
        ta, tb, pa, pb = ta[:-1], tb[:-1], pa[:-1], pb[:-1]
    if len(ta) == 0:
        return 0.0, 0.0
    cross = ta[:, 0] * tb[:, 1] - ta[:, 1] * tb[:, 0]
    angle = np.abs(np.arctan2(cross, (ta * tb).sum(1))).max()
    return angle, np.linalg.norm(pa - pb, axis=1).max()


def assert_valid(spline, p, tol, closed):
    """G1, ends, certificate <= tol, and the certificate bounds (tightly) a dense check."""
    size = extent(p)
    angle, gap = joint_errors(spline)
    assert angle < 1e-9 and gap < 1e-9 * size
    assert spline.closed is closed
    if not closed:
        np.testing.assert_allclose(spline.start_points[0], p[0], atol=1e-12 * size)
        np.testing.assert_allclose(spline.end_points[-1], p[-1], atol=1e-9 * size)
    assert 0 <= spline.max_deviation <= tol
    dense = dense_deviation(spline, p, closed, step=1e-4 * tol)
    assert dense <= spline.max_deviation * (1 + 1e-9) + 1e-12 * size
    assert dense >= spline.max_deviation * (1 - 0.05)  # the bound is not loose (junction pieces: a few %)
    return dense


def greedy_count(p, tol, closed):
    """Baseline: biarcs on the same tangents, each reaching as far as a dense check
    allows from the end of the previous one (starting at point 0)."""
    n = len(p)
    t = optimal_tangents(p, closed=closed)
    q, tq = polyline(p, closed), np.vstack([t, t[:1]]) if closed else t
    last = len(q) - 1

    def fits(i, j):
        from geomspline import ArcSpline
        s = ArcSpline(*biarc_segments(q[i], tq[i], q[j], tq[j]))
        sub = q[i:j + 1]
        step = np.linspace(0, 1, 4, endpoint=False)
        x = (sub[:-1, None, :] + step[None, :, None] * np.diff(sub, axis=0)[:, None, :]).reshape(-1, 2)
        return max(s.distance_to(x).max(), distance_to_polyline(s.sample(tol=1e-2 * tol), sub, False).max()) <= tol

    count, i = 0, 0
    while i < last:
        good, bad = i + 1, last + 1  # gallop then bisect for the farthest fit
        step = 1
        while good + step < bad and fits(i, good + step):
            good += step
            step *= 2
        bad = min(bad, good + step)
        while bad - good > 1:
            mid = (good + bad) // 2
            good, bad = (mid, bad) if fits(i, mid) else (good, mid)
        count, i = count + 2, good
    assert n > 0
    return count


# -- dense smooth curves -----------------------------------------------------------------

@pytest.mark.parametrize("name", list(CURVES))
def test_dense_curves_are_certified_g1_and_short(name):
    make, closed = CURVES[name]
    p = make()
    tol = 1e-3 * extent(p)
    s = approximate_arcs(p, tol, closed=closed)
    assert_valid(s, p, tol, closed)
    assert len(s) <= greedy_count(p, tol, closed)


def test_closed_curves_choose_their_start_globally():
    """Greedy from the seam of this limacon needs 16 segments; the best start 12."""
    p = np.roll(limacon(1500), 600, axis=0)
    tol = 1e-3 * extent(p)
    s = approximate_arcs(p, tol, closed=True)
    assert_valid(s, p, tol, True)
    assert len(s) < greedy_count(p, tol, True)


def test_a_seam_segment_the_fit_shrinks_away_does_not_lose_the_fit():
    """The issue's 400-point curve: the polish shrinks the line at the seam to length 0;
    the chain then closes from the segment before it.  With OpenBLAS's rounding in
    FreeCAD 1.0/1.1's Python the Hermite pair over the vanished line failed, the fit
    was dropped and the finer runs gave 11 segments where 9 certify."""
    s = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    p = np.c_[3 * np.cos(s), np.sin(s) + 0.3 * np.cos(2 * s)]
    tol = 1e-3 * extent(p)
    arcs = approximate_arcs(p, tol, closed=True)
    assert_valid(arcs, p, tol, True)
    assert len(arcs) <= 9


def scan(n, tol=0.01):
    """The benchmark's scaling curve: a closed wavy contour with uniform noise of tol/4."""
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    r = 1 + 0.1 * np.cos(3 * t) + 0.05 * np.sin(7 * t)
    return np.c_[50 * r * np.cos(t), 30 * r * np.sin(t)] + np.random.default_rng(0).uniform(-1, 1, (n, 2)) * tol / 4


def test_long_scans_are_fitted_in_fewer_segments_than_the_greedy_chain(monkeypatch):
    """1,000 noisy points, 44 free runs: beyond the 24 segments whose systems are solved
    dense, the fit (band matrices) still certifies, in fewer segments than the greedy
    chain that long pieces used to get."""
    import geomspline.approximate as A
    p, tol = scan(1000), 0.01
    s = approximate_arcs(p, tol, closed=True)
    assert_valid(s, p, tol, True)
    monkeypatch.setattr(A, "MAX_FIT_SEGMENTS", 24)  # pieces of more runs: the greedy chain
    greedy = approximate_arcs(p, tol, closed=True)
    assert_valid(greedy, p, tol, True)
    assert len(s) < len(greedy)


@pytest.mark.parametrize("closed", [False, True])
def test_banded_kkt_solves_the_dense_system(closed, monkeypatch):
    """The shooting's KKT system in chain order as a band matrix (a closed lap's border
    by its Schur complement) gives the dense LU's solution, some variables held; the
    band's part of (H, mu) kept for the next joints gives the same band, bit for bit."""
    from geomspline.approximate import shooting as S
    rng = np.random.default_rng(3)
    m = 30
    z = np.column_stack([rng.normal(size=(m, 2)), rng.uniform(-3, 3, m), rng.normal(size=m), rng.normal(size=m) - 1])
    pts = rng.normal(size=(400, 2))
    seg = np.sort(rng.integers(0, m, 400))
    r, grad = S._points(z, pts, seg, 0.01, 1)
    H, g = S._normal(grad, r, seg, m)
    c, G = S._joints(z, closed, np.zeros(2), 1, 0.01)
    free = np.ones(S.VARS * m, dtype=bool)
    free[rng.choice(S.VARS * m, 12, replace=False)] = False
    if not closed:
        free[:2] = False
    idx = np.flatnonzero(free)
    rhs = rng.normal(size=len(idx) + len(c))
    banded = S._banded_kkt(H, 1e-3, G, idx, rhs, m, closed, free.tobytes())
    prep = {}
    assert S._banded_kkt(H, 1e-3, G, idx, rhs, m, closed, free.tobytes(), prep).tobytes() == banded.tobytes()
    moved = S._joints(z + 0.01 * rng.normal(size=z.shape), closed, np.zeros(2), 1, 0.01)[1]
    kept = S._banded_kkt(H, 1e-3, moved, idx, rhs, m, closed, free.tobytes(), prep)  # (from the part kept)
    assert kept.tobytes() == S._banded_kkt(H, 1e-3, moved, idx, rhs, m, closed, free.tobytes()).tobytes()
    plan = S._band_plan(m, closed, free.tobytes())
    assert plan["alone"]
    monkeypatch.setattr(S, "_band_plan", lambda *a: dict(plan, alone=False))  # every entry summed at once
    assert S._banded_kkt(H, 1e-3, moved, idx, rhs, m, closed, free.tobytes()).tobytes() == kept.tobytes()
    monkeypatch.undo()
    dense_h = np.zeros((m, S.VARS, m, S.VARS))  # J^T J from its blocks (the solver keeps those only)
    dense_h[np.arange(m), :4, np.arange(m), :4] = H
    flat, _, _, shape = S._joint_pattern(m, closed)  # the joints' Jacobian from its entries
    dense_g = np.zeros(shape)
    dense_g.flat[flat] = G
    H, G = dense_h.reshape(S.VARS * m, S.VARS * m), dense_g
    nf = len(idx)
    K = np.zeros((nf + len(c), nf + len(c)))
    K[:nf, :nf] = H[np.ix_(idx, idx)] + np.diag(1e-3 * np.maximum(np.diag(H)[idx], 1e-12))
    K[:nf, nf:], K[nf:, :nf] = G[:, idx].T, G[:, idx]
    dense = np.linalg.solve(K, rhs)
    assert np.abs(banded - dense).max() <= 1e-9 * np.abs(dense).max()
    restored = S._banded_kkt(None, 0.0, S._joints(z, closed, np.zeros(2), 1, 0.01)[1], idx,
                             np.concatenate([np.zeros(nf), -c]), m, closed, free.tobytes())
    assert np.abs(G[:, idx] @ restored[:nf] + c).max() <= 1e-9 * np.abs(c).max()  # onto the joints, linearised


def test_residuals_in_blocks_are_the_residuals():
    """``shooting.residuals`` measures many points in blocks: each point's residual is its own."""
    from geomspline.approximate import shooting as S
    rng = np.random.default_rng(8)
    m, n = 12, 3 * S._RESIDUAL_BLOCK + 17
    z = np.column_stack([rng.normal(size=(m, 2)), rng.uniform(-3, 3, m), rng.normal(size=m), rng.normal(size=m) - 1])
    pts, seg = rng.normal(size=(n, 2)), np.sort(rng.integers(0, m, n))
    whole = S._points(z, pts, seg, 0.01, 1)[0]
    assert S.residuals(z, pts, seg, 0.01).tobytes() == whole.tobytes()
    assert S.residuals(z, pts[:50], seg[:50], 0.01).tobytes() == whole[:50].tobytes()


def test_reach_in_narrow_blocks_is_the_reach(monkeypatch):
    """``search._reach`` reads a reach in blocks of columns (each state's prefix carried
    between them): blocks of any width give the same reaches, and the same intervals up
    to each reach (past it they are empty, however wide the blocks)."""
    from geomspline.approximate import search
    rng = np.random.default_rng(9)
    t = np.linspace(0, 2 * np.pi, 3000)
    q = np.c_[np.cos(t) + 0.3 * np.cos(3 * t), np.sin(t)] + rng.normal(0, 2e-4, (3000, 2))
    tol = 2e-3
    j = np.sort(rng.choice(2900, 120, replace=False))
    J = q[j] + rng.normal(0, 5e-4, (120, 2))
    a = np.arctan2(*(q[j + 1] - q[j])[:, ::-1].T) + rng.normal(0, 0.02, 120)
    T = np.c_[np.cos(a), np.sin(a)]
    limits = search.Limits(None, None, None, 0.0)
    for keep, stride, pinned in (("intervals", 1, False), ("line", 1, True), (None, 3, False), ("line", 2, False)):
        out = []
        for cells in (10 ** 12, 16):
            monkeypatch.setattr(search, "_REACH_CELLS", cells)
            r = search._reach(q, J, T, j, len(q) - 1, tol, limits, pinned, stride, keep=keep)
            out.append(r if isinstance(r, tuple) else (r,))
        assert len(out[0]) == len(out[1])
        np.testing.assert_array_equal(out[0][0], out[1][0])  # the reaches
        if keep == "line":
            np.testing.assert_array_equal(out[0][1], out[1][1])  # and a line's
        if keep == "intervals":
            r = out[0][0]
            for lo, hi in (out[0][1:], out[1][1:]):
                past = np.arange(lo.shape[1])[None] > (r - j - 1)[:, None]
                assert (lo[past] > hi[past]).all()  # empty past the reach
            width = min(out[0][1].shape[1], out[1][1].shape[1])
            upto = ~(np.arange(width)[None] > (r - j - 1)[:, None])
            for x, y in zip(out[0][1:], out[1][1:]):
                np.testing.assert_array_equal(np.where(upto, x[:, :width], 0), np.where(upto, y[:, :width], 0))
        assert (out[0][0] - j).max() > 64  # (some reach past the doubled windows)


def test_cardioid_like_curve_needs_fewer_arcs_than_freecad():
    """FreeCAD 0.20.2 Part.BSplineCurve.toBiArcs(tol) on the interpolating B-spline of
    these 1,500 points needs 20 arcs (r = 1 + 0.6 cos t and 1 + 0.7 cos t, measured by
    benchmarks/bench_approximate.py), and checks its error at two parameters per biarc."""
    for e in (0.6, 0.7):
        p = limacon(1500, e=e)
        tol = 1e-3 * extent(p)
        s = approximate_arcs(p, tol, closed=True)
        assert len(s) < 20
        assert s.max_deviation <= tol


def test_certificate_measures_the_edges_not_only_the_points():
    """Points exactly on a circle: the deviation is the polygon's sagitta."""
    t = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    p = np.c_[np.cos(t), np.sin(t)]
    s = approximate_arcs(p, 0.05, closed=True)
    assert len(s) == 1 and s.curvatures[0] == pytest.approx(1.0, rel=1e-9)
    assert s.max_deviation == pytest.approx(1 - np.cos(np.pi / 12), rel=1e-9)
    # below the sagitta no circle through the points will do; a circle between vertices and
    # edge midpoints (radius ~0.983) or lines with small fillets would: whatever comes back
    # is certified and valid
    try:
        s = approximate_arcs(p, 0.02, closed=True, corners=())
    except ValueError as exc:
        assert "no G1 arc spline" in str(exc)
    else:
        assert_valid(s, p, 0.02, True)


def test_lines_and_circles_are_recognised():
    x = np.linspace(0, 3, 200)
    s = approximate_arcs(np.c_[x, 0.5 * x + 1], 1e-4)
    assert len(s) == 1 and s.curvatures[0] == 0 and s.total_length == pytest.approx(np.hypot(3, 1.5))
    circle = ellipse(800, 2.0, 2.0)[0]
    s = approximate_arcs(circle, 1e-3, closed=True)
    assert len(s) == 1 and s.radii[0] == pytest.approx(2.0, rel=1e-9)
    assert_valid(s, circle, 1e-3, True)
    s = approximate_arcs([[0, 0], [1, 1]], 1e-6)
    assert len(s) == 1 and s.max_deviation == pytest.approx(0, abs=1e-15)
    triangle = np.array([[0, 0], [1, 0], [0.4, 0.8]])
    s = approximate_arcs(triangle, 1e-6, closed=True, corners=[0, 1, 2])  # three lines, three corners
    assert len(s) == 3 and (s.curvatures == 0).all() and s.corners.tolist() == [0, 1, 2]
    np.testing.assert_allclose(s.start_points, triangle, atol=1e-12)


def noisy_ellipse(n, noise, seed):
    """Clean ellipse samples and a copy moved by up to ``noise`` in random directions."""
    rng = np.random.default_rng(seed)
    clean, _ = ellipse(n)
    angle = rng.uniform(0, 2 * np.pi, n)
    step = noise * np.sqrt(rng.uniform(0, 1, n))[:, None] * np.c_[np.cos(angle), np.sin(angle)]
    return clean, clean + step


def test_noisy_samples_stay_within_tolerance_of_the_true_curve():
    tol = 4e-3
    clean, noisy = noisy_ellipse(2000, tol / 3, seed=7)
    s = approximate_arcs(noisy, tol, closed=True)
    assert_valid(s, noisy, tol, True)
    # the noise costs few segments (tangents of the raw points alone need five times more)
    assert len(s) <= len(approximate_arcs(clean, tol, closed=True)) + 4
    true_curve = ellipse(200_000)[0]
    y = s.sample(tol=1e-6)
    assert cKDTree(true_curve).query(y)[0].max() <= tol + tol / 3 + 1e-4


def test_similarity_invariance():
    p = spiral(800)
    tol = 1e-3 * extent(p)
    base = approximate_arcs(p, tol)
    a = 0.4
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    moved = approximate_arcs(1e3 * p @ rot.T + [5e3, -2e3], 1e3 * tol)
    assert len(moved) == len(base)
    # the same problem in the data's own frame: equal up to the optimiser's stopping tolerance
    assert moved.max_deviation == pytest.approx(1e3 * base.max_deviation, rel=1e-4)
    np.testing.assert_allclose(moved.curvatures, base.curvatures / 1e3, rtol=1e-4, atol=1e-9)


# -- limits ------------------------------------------------------------------------------

ELLIPSE_TOL = 4e-3  # 1e-3 of the 4 x 2 ellipse; its radii of curvature run from 0.5 to 4


@functools.lru_cache(maxsize=1)
def free_ellipse():
    return approximate_arcs(ellipse(1500)[0], ELLIPSE_TOL, closed=True)


@pytest.mark.parametrize("limits", [dict(min_radius=0.5), dict(max_radius=3.0), dict(min_length=0.4),
                                    dict(min_radius=0.5, max_radius=3.0), dict(min_radius=0.5, min_length=0.4)])
def test_radius_and_length_limits_are_respected(limits):
    p = ellipse(1500)[0]
    free = free_ellipse()
    s = approximate_arcs(p, ELLIPSE_TOL, closed=True, **limits)
    arcs = s.curvatures != 0
    assert (s.radii[arcs] >= limits.get("min_radius", 0)).all()
    assert (s.radii[arcs] <= limits.get("max_radius", np.inf)).all()
    assert (s.lengths >= limits.get("min_length", 0)).all()
    assert_valid(s, p, ELLIPSE_TOL, True)
    # the unconstrained result breaks the radius-above / length limits: they were active
    # (no arc of the free chain is tighter than the ellipse's own 0.5)
    broken = ((free.lengths < limits.get("min_length", 0)).any()
              or (free.radii[free.curvatures != 0] > limits.get("max_radius", np.inf)).any())
    assert broken or set(limits) == {"min_radius"}
    assert free.radii.min() >= 0.5


@pytest.mark.parametrize("min_length", [0.38, 0.41, 0.42, 0.43])
def test_minimum_lengths_the_fit_holds_at_its_bound_are_met(min_length):
    # segments fitted at the length bound: the chain rebuilt from the fit's states (the
    # closing Hermite pair) came out a rounding shorter than the limit and was refused
    # (0.41 / 0.43: "no G1 arc spline", though 0.44 has one; 0.38: 11 segments, not 10);
    # at 0.42 the bound-holding loop crashed (its mask no longer that of the step)
    p = ellipse(1500)[0]
    s = approximate_arcs(p, ELLIPSE_TOL, closed=True, min_length=min_length)
    assert (s.lengths >= min_length).all()
    assert len(s) <= (10 if min_length < 0.4 else 11)
    assert_valid(s, p, ELLIPSE_TOL, True)


@pytest.mark.parametrize("min_length", [0.5, 0.7])
def test_long_minimum_lengths_give_a_chain_or_a_refusal(min_length):
    p = ellipse(1500)[0]
    try:
        s = approximate_arcs(p, ELLIPSE_TOL, closed=True, min_length=min_length)
    except ValueError as exc:
        assert "no G1 arc spline" in str(exc)
    else:
        assert (s.lengths >= min_length).all()
        assert_valid(s, p, ELLIPSE_TOL, True)


def test_limits_that_cannot_be_met_raise():
    p = ellipse(1500)[0]
    with pytest.raises(ValueError, match="no G1 arc spline"):
        approximate_arcs(p, ELLIPSE_TOL, closed=True, min_radius=0.8)  # the ends have radius 0.5


# -- exact maxima of the certificate -------------------------------------------------------

def random_arcs(rng, m):
    a = rng.normal(size=(m, 2))
    phi = rng.uniform(0, 2 * np.pi, m)
    t = np.c_[np.cos(phi), np.sin(phi)]
    k = rng.choice([0.0, 1e-9, 1.0, -1.0, 3.0, -0.01], m) * rng.uniform(0.5, 2, m)
    length = rng.uniform(0.1, 5.0, m)  # some arcs sweep more than pi
    length = np.where(np.abs(k) > 0, np.minimum(length, 1.9 * np.pi / np.maximum(np.abs(k), 1e-300)), length)
    return a, t, k, length


def test_segment_and_arc_maxima_match_dense_sampling():
    rng = np.random.default_rng(11)
    m = 400
    a, t, k, length = random_arcs(rng, m)
    b = _arc_point(a, t, k, length)
    p, q = rng.normal(size=(m, 2)) * 2, rng.normal(size=(m, 2)) * 2
    lo, hi = np.sort(rng.uniform(0, 1, (2, m)), axis=0)
    s0, s1 = np.sort(rng.uniform(0, 1, (2, m)), axis=0) * length
    exact_a = _segment_to_arc(p, q, lo, hi, a, t, k, length, b)
    exact_b = _arc_to_segment(a, t, k, s0, s1, p, q)
    f = np.linspace(0, 1, 4001)
    # polyline side: points of the segment part against densely sampled arcs (and
    # the exact point-arc distance via a one-segment ArcSpline)
    from geomspline import ArcSpline
    for r in range(m):
        arc = ArcSpline(a[r:r + 1], t[r:r + 1], k[r:r + 1], length[r:r + 1])
        x = p[r] + (lo[r] + f[:, None] * (hi[r] - lo[r])) * (q[r] - p[r])
        sampled_a = arc.distance_to(x).max()
        y = arc.evaluate(s0[r] + f * (s1[r] - s0[r]))
        sampled_b = distance_to_polyline(y, np.array([p[r], q[r]]), False).max()
        assert sampled_a <= exact_a[r] + 1e-12 and exact_a[r] <= sampled_a + 1e-5, r
        assert sampled_b <= exact_b[r] + 1e-12 and exact_b[r] <= sampled_b + 1e-5, r


# -- property: the certificate holds on random smooth closed curves -----------------------

@settings(max_examples=12, deadline=None)
@given(coef=st.lists(st.floats(-0.15, 0.15), min_size=6, max_size=6),
       rel_tol=st.floats(1e-3, 2e-2), n=st.integers(300, 700))
@example(coef=[0.0, 0.0, 0.125, -0.125, 0.0, 0.125], rel_tol=0.0078125, n=300)  # a fitted segment vanished (L = 0)
@example(coef=[-0.0680, -0.0161, 0.0, -0.05, 0.0, 0.0], rel_tol=0.00879, n=627)  # greedy stuck from the first start
def test_certificate_holds_on_random_curves(coef, rel_tol, n):
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    c = np.asarray(coef)
    r = 1 + c[0] * np.cos(2 * t) + c[1] * np.sin(2 * t) + c[2] * np.cos(3 * t) + c[3] * np.sin(3 * t) \
        + c[4] * np.cos(4 * t) + c[5] * np.sin(5 * t)
    p = np.c_[r * np.cos(t), r * np.sin(t)] * [1.5, 1.0]
    tol = rel_tol * extent(p)
    s = approximate_arcs(p, tol, closed=True, corners=())  # G1 throughout, even at turns sharper than tol
    assert_valid(s, p, tol, True)
    from geomspline import count_inflections
    k = np.sign(s.curvatures[s.curvatures != 0])
    assert np.count_nonzero(np.diff(np.append(k, k[:1]))) <= count_inflections(p, closed=True)


def test_max_radius_below_the_curves_own_radius_ends_in_lines():
    """A quarter ellipse whose flat end (radius 107) is beyond max_radius=30: lines and
    tight arcs within tol, every arc within the bound, through both end points (this
    once cycled between two Hermite bridges at the end vertex)."""
    t = np.linspace(0, np.pi / 2, 60)
    p = np.c_[40 * np.cos(t), 15 * np.sin(t)]
    s = approximate_arcs(p, 0.05, max_radius=30.0)
    assert (s.radii[s.curvatures != 0] <= 30.0 * (1 + 1e-9)).all()
    assert_valid(s, p, 0.05, False)


# -- bad input ---------------------------------------------------------------------------

GOOD = ellipse(50)[0]


@pytest.mark.parametrize("kwargs, match", [
    (dict(points=np.where(np.arange(100).reshape(50, 2) == 7, np.nan, GOOD)), "non-finite"),
    (dict(points=np.zeros((5, 3))), "shape"),
    (dict(points=[[0.0, 0.0]], closed=False), "at least 2"),
    (dict(points=GOOD[:2], closed=True), "at least 3"),
    (dict(points=np.vstack([GOOD[:5], GOOD[4:]])), "coincide"),
    (dict(tol=0.0), "tol"),
    (dict(tol=-1e-3), "tol"),
    (dict(tol=np.nan), "tol"),
    (dict(min_radius=-1.0), "min_radius"),
    (dict(max_radius=0.0), "max_radius"),
    (dict(max_radius=-2.0), "max_radius"),
    (dict(min_radius=2.0, max_radius=1.0), "exceeds"),
    (dict(min_length=-0.1), "min_length"),
    (dict(min_radius=np.nan), "min_radius"),
    (dict(reference="bezier"), "reference"),
    (dict(corners=[1.5]), "corners"),
    (dict(corners=[50]), "corners"),
    (dict(corner_angle=0), "corner_angle"),
])
def test_bad_input_raises(kwargs, match):
    args = dict(points=GOOD, tol=1e-2, closed=True)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        approximate_arcs(args.pop("points"), args.pop("tol"), **args)


# -- shape: no inflections the data does not have --------------------------------------------

def sign_changes(spline):
    """Curvature sign changes of the segments, lines skipped (cyclic when closed)."""
    k = np.sign(spline.curvatures[spline.curvatures != 0])
    if spline.closed and len(k):
        k = np.append(k, k[0])
    return int(np.count_nonzero(np.diff(k)))


def test_convex_data_gives_curvature_of_one_sign():
    from geomspline import count_inflections, fair_points
    tol = 4e-3
    clean, noisy = noisy_ellipse(900, tol / 3, seed=3)
    assert count_inflections(noisy, closed=True) > 100  # the noise turns both ways ...
    s = approximate_arcs(noisy, tol, closed=True)
    assert_valid(s, noisy, tol, True)
    assert sign_changes(s) == 0 and (s.curvatures >= 0).all()  # ... the arcs do not
    for p, closed in ((clean, True), (spiral(800), False), (limacon(900, e=0.4), True)):
        s = approximate_arcs(p, 1e-3 * extent(p), closed=closed)
        assert sign_changes(s) == 0
    # the demo's airfoil: 139 measured points of a NACA 0012 half profile, faired
    raw = np.loadtxt(pathlib.Path(__file__).parents[1] / "geomspline" / "examples" / "naca0012_noisy.csv", delimiter=",", skiprows=1)
    faired = fair_points(raw, 0.15).points
    s = approximate_arcs(faired, 0.02)
    assert s.max_deviation <= 0.02
    assert sign_changes(s) <= count_inflections(faired)


@pytest.mark.parametrize("make, closed, k", [(lambda: sine(1000), False, 3), (lambda: limacon(1500), True, 2),
                                              (lambda: limacon(1500, e=0.9, closed=False), False, 2)])
def test_inflections_are_not_added(make, closed, k):
    from geomspline import count_inflections
    p = make()
    assert count_inflections(p, closed=closed) == k
    s = approximate_arcs(p, 1e-3 * extent(p), closed=closed)
    assert sign_changes(s) <= k


def test_faired_noisy_profile_keeps_the_inflections_of_its_points():
    from geomspline import count_inflections, fair_points
    rng = np.random.default_rng(1)
    x = 50 * (1 - np.cos(np.linspace(0, np.pi, 200)))  # NACA 0012 upper half, 100 mm chord
    u = x / 100
    y = 60 * (0.2969 * np.sqrt(u) - 0.1260 * u - 0.3516 * u ** 2 + 0.2843 * u ** 3 - 0.1036 * u ** 4)
    noisy = np.c_[x, y] + rng.normal(0, 0.02, (200, 2))
    faired = fair_points(noisy, 0.06).points
    for p, tol in ((faired, 0.02), (faired, 0.05), (noisy, 0.08)):
        s = approximate_arcs(p, tol)
        assert s.max_deviation <= tol
        assert sign_changes(s) <= count_inflections(p)


def test_progress_reports_the_points_chained_and_a_raise_stops_the_call():
    """``progress(done, total)``: never backwards, ending at (n, n); an exception from it
    (a Stop button) ends the call; a non-callable is refused."""
    rng = np.random.default_rng(3)
    t = np.linspace(0, 2 * np.pi, 3000, endpoint=False)
    p = np.c_[2 * np.cos(t), np.sin(t) + 0.2 * np.cos(3 * t)] + rng.uniform(-1, 1, (3000, 2)) * 1e-4
    calls = []
    approximate_arcs(p, 4e-4, closed=True, progress=lambda done, total: calls.append((done, total)))
    done = [d for d, _ in calls]
    assert len(calls) >= 2 and all(total == len(p) for _, total in calls)
    assert done == sorted(done) and calls[-1] == (len(p), len(p))

    class Stop(Exception):
        pass

    def stop(done, total):
        raise Stop

    with pytest.raises(Stop):
        approximate_arcs(p, 4e-4, closed=True, progress=stop)
    with pytest.raises(ValueError, match="progress must be callable"):
        approximate_arcs(p, 4e-4, closed=True, progress=3)


def test_the_run_scatter_gives_the_sums_asked_when_it_grows():
    """``_Scatter.upto`` grows its table by doubling; what it returns still holds, for the
    first w points, their y = x - q[i] and the running sums of y, y^2 and y_x y_y, over
    every point and over the data points only, and the running count of data points."""
    from geomspline.approximate.primitives import _Scatter

    rng = np.random.default_rng(3)
    q = rng.normal(size=(40, 2))
    data = rng.random(40) < 0.4
    scatter = _Scatter(q, 4, data)
    for w in (3, 5, 7, 20, 36):
        x, y, sums, count, at, data_sums = scatter.upto(w)
        d = q[4:4 + w] - q[4]
        terms = np.column_stack([d, d * d, d[:, 0] * d[:, 1]])
        np.testing.assert_array_equal(np.c_[x[:w], y[:w]], d)
        np.testing.assert_allclose(sums[:, :w].T, np.cumsum(terms, axis=0), rtol=1e-13)
        np.testing.assert_array_equal(count[:w], np.cumsum(data[4:4 + w]))
        np.testing.assert_array_equal(at[at < w], np.flatnonzero(data[4:4 + w]))
        use = data[4:4 + w]
        np.testing.assert_allclose(data_sums[:, :use.sum()].T, np.cumsum(terms[use], axis=0), rtol=1e-13)


def test_the_longest_run_is_found_whatever_its_guess_and_each_end_is_tested_on_its_own():
    """``_longest``'s guess (the run before's length) only adds ends to its first batch:
    the run found is the same with any guess or none, and ``_fits`` answers each end as
    alone (its circles fitted only where no line fits), so the extra ends change nothing."""
    from geomspline.approximate.primitives import _fits, _longest, fit
    from geomspline.approximate.search import refine
    rng = np.random.default_rng(5)
    t = np.linspace(0, 2 * np.pi, 700)
    for noise, tol in ((0.002, 0.004), (0.01, 0.006), (0.0, 0.003)):
        p = np.c_[np.cos(t) * (1 + 0.2 * np.cos(3 * t)), np.sin(t)] + noise * rng.uniform(-1, 1, (len(t), 2))
        q, _, data = refine(p, tol)
        last = len(q) - 1
        for i in range(0, last - 1, 37):
            e = _longest(q, i, last, tol, data)
            assert i < e <= last and fit(q[i:e + 1], tol, data[i:e + 1]) is not None
            for guess in (1, 3, 9, 17, e - i, 2 * (e - i) + 5, 400):
                assert _longest(q, i, last, tol, data, guess=guess) == e
            ends = np.unique(rng.integers(i + 1, min(i + 300, last) + 1, 12))
            alone = [bool(_fits(q, i, np.array([x]), tol, data)[0]) for x in ends]
            assert _fits(q, i, ends, tol, data).tolist() == alone
            assert alone == [fit(q[i:x + 1], tol, data[i:x + 1]) is not None for x in ends]  # (as the one fit)


def test_the_chains_are_certified_on_the_data_polyline_its_refined_points_lie_on():
    from geomspline.approximate.certificate import point_at
    from geomspline.approximate.search import data_polyline, refine
    p = np.cumsum(np.random.default_rng(3).normal(size=(40, 2)), axis=0)
    q, _, data = refine(p, 0.05)
    assert len(q) > 3 * len(p)
    for lo, hi in ((0, len(q)), (5, len(q) - 3)):  # (a piece may start and end between data points)
        poly, param = data_polyline(q[lo:hi], data[lo:hi])
        assert len(poly) == data[lo:hi].sum() + (not data[lo]) + (not data[hi - 1])
        np.testing.assert_allclose(point_at(poly, param), q[lo:hi], atol=1e-12)
        assert (np.diff(param) > 0).all() and param[0] == 0 and param[-1] == len(poly) - 1


def test_the_greedy_estimate_stops_once_it_reaches_the_runs_and_is_then_a_lower_bound():
    from geomspline.approximate import _greedy_estimate
    from geomspline.approximate.search import SEARCH_SHARE, Limits, refine
    t = np.linspace(0, 2 * np.pi, 600)
    p = np.c_[np.cos(t) * (1 + 0.1 * np.cos(5 * t)), np.sin(t) * (1 + 0.1 * np.cos(5 * t))]
    tol = 2e-4
    q, _, data = refine(p, tol)
    limits = Limits(None, None, None, 1e-4)
    full, exact = _greedy_estimate(q, data, tol, SEARCH_SHARE * tol, limits, 10 ** 9)
    assert exact and np.isfinite(full) and full > 10
    for runs in (3, 0.5 * full, full - 1, full, full + 1):
        value, exact = _greedy_estimate(q, data, tol, SEARCH_SHARE * tol, limits, runs)
        assert value == full if exact else runs <= value <= full
        assert exact or runs <= full  # (stopped early only where the full count reaches the runs too)


def test_a_chain_told_most_stops_short_of_the_end_only_when_it_has_that_many_rows():
    from geomspline.approximate.search import SEARCH_SHARE, Limits, chain, refine
    rng = np.random.default_rng(3)
    t = np.linspace(0, 2 * np.pi, 500)
    p = np.c_[np.cos(t) * (1 + 0.1 * np.cos(5 * t)), np.sin(t)] + rng.uniform(-1, 1, (500, 2)) * 5e-5
    tol = 2e-4
    q, _, data = refine(p, tol)
    limits = Limits(None, None, None, 1e-4)
    last = len(q) // 3
    full = chain(q[:last + 1].copy(), 0, last, tol, SEARCH_SHARE * tol, limits, strict=False, data=data[:last + 1])
    assert full[-1][5] == last and len(full) > 4
    for most in range(1, len(full) + 3):
        rows = chain(q[:last + 1].copy(), 0, last, tol, SEARCH_SHARE * tol, limits, strict=False,
                     data=data[:last + 1], most=most)
        if rows and rows[-1][5] == last:  # finished: the whole chain
            assert len(rows) == len(full) and all(np.array_equal(a[2], b[2]) for a, b in zip(rows, full))
        else:  # stopped: the whole chain has at least most rows, these its first ones
            assert len(full) >= most and len(rows) < most + 1
            assert all(np.array_equal(a[2], b[2]) and a[5] == b[5] for a, b in zip(rows, full))


def test_free_runs_from_the_data_points_answers_are_those_of_the_plain_bisection(monkeypatch):
    """On a refined noisy curve (few data points among its vertices) the bisection's ends
    answered from the data points of its bracket give the runs that asking every end
    gives; the runs do not always fit less as they grow, so this checks that the same
    ends are asked, not only that a run's end fits."""
    from geomspline.approximate import primitives
    from geomspline.approximate.search import SEARCH_SHARE, refine
    rng = np.random.default_rng(11)
    calls = []
    plain = primitives._fits

    def counted(*args, **kwargs):
        calls.append(1)
        return plain(*args, **kwargs)

    monkeypatch.setattr(primitives, "_fits", counted)
    for n, noise in ((200, 0.25), (400, 0.25), (800, 0.1)):
        t = np.linspace(0, 2 * np.pi, n, endpoint=False)
        r = 1 + 0.1 * np.cos(3 * t) + 0.05 * np.sin(7 * t)
        tol = 5e-4
        p = np.c_[r * np.cos(t), 0.6 * r * np.sin(t)] + rng.uniform(-1, 1, (n, 2)) * noise * tol
        q, _, data = refine(np.vstack([p, p[:1]]), tol)
        assert data.mean() < 0.5  # (refined: most vertices are not data points)
        calls.clear()
        bounds, prims = primitives.free_runs(q, SEARCH_SHARE * tol, data)
        fewer = len(calls)
        with monkeypatch.context() as m:
            m.setattr(primitives, "_data_answers", lambda *args: None)
            calls.clear()
            b0, p0 = primitives.free_runs(q, SEARCH_SHARE * tol, data)
        np.testing.assert_array_equal(bounds, b0)
        assert [(a.k, a.error) for a in prims] == [(b.k, b.error) for b in p0]
        assert fewer < len(calls)


def test_the_deviation_floor_is_a_lower_bound_of_the_certificate():
    from geomspline.approximate.certificate import deviation, deviation_floor
    rng = np.random.default_rng(5)
    q = np.cumsum(rng.normal(size=(60, 2)), axis=0)
    m = 300
    j0 = rng.uniform(0, 50, m)
    j1 = j0 + rng.uniform(0.2, 9, m)
    a = q[np.floor(j0).astype(int)] + rng.normal(size=(m, 2)) * 0.3
    phi = rng.uniform(-np.pi, np.pi, m)
    t = np.c_[np.cos(phi), np.sin(phi)]
    k = np.where(rng.uniform(size=m) < 0.2, 0.0, rng.normal(size=m) * 0.3)
    length = rng.uniform(0.5, 12, m)
    exact = deviation(q, a, t, k, length, j0, j1)
    for most in (2, 64):
        floor = deviation_floor(q, a, t, k, length, j0, j1, most=most)
        assert (floor <= exact).all() and (floor > 0).all()
    # the floor sees the arc end overshooting the stretch's last vertex: a line along
    # one edge, running a whole edge length past its end
    e = q[11] - q[10]
    length = 2 * np.hypot(*e)
    line = (q[10][None], (e / np.hypot(*e))[None], np.zeros(1), np.array([length]), np.array([10.0]), np.array([11.0]))
    assert deviation_floor(q, *line)[0] == pytest.approx(deviation(q, *line)[0], rel=1e-6)
    assert deviation(q, *line)[0] == pytest.approx(np.hypot(*e), rel=1e-9)


def test_long_chain_cuts_every_peak_of_a_run_outside_tol():
    """polish._worst on a chain of more than LONG segments: every run of neighbours outside
    tol is cut at least once, only inside such runs, at local peaks of the segments' largest
    residuals (never two neighbours); a run with two peaks is cut twice, one with one once."""
    from geomspline.approximate import polish as P
    m = P.LONG + 10
    worst = np.full(m, 0.5)
    worst[3:8] = [1.18, 1.03, 1.17, 1.06, 1.03]  # two peaks (3, 5)
    worst[12:17] = [1.23, 1.51, 1.21, 1.19, 1.10]  # one peak (13)
    worst[20] = 1.02  # a run of one
    seg = np.repeat(np.arange(m), 3)
    res = np.repeat(worst, 3) * np.tile([0.2, -1.0, 0.7], m)  # each segment's largest |r| is its worst
    cut = P._worst(seg, res, m)
    assert cut == [3, 5, 13, 20]
    rng = np.random.default_rng(4)
    for _ in range(200):
        worst = np.where(rng.random(m) < 0.4, rng.uniform(1.0, 1.6, m), rng.uniform(0.0, 1.0, m))
        cut = P._worst(seg, np.repeat(worst, 3), m)
        out = worst > 1
        assert all(out[c] for c in cut) or (not out.any() and len(cut) == 1)
        assert np.all(np.diff(cut) >= 2)
        runs = np.split(np.arange(m), np.flatnonzero(np.diff(out)) + 1)
        for run in (r for r in runs if out[r[0]]):
            assert np.isin(run, cut).any()
            assert np.isin(run[np.argmax(worst[run])], cut)  # (the run's largest, as before)


def test_fit_skips_only_lines_that_cannot_fit():
    # _no_line says so only where the fitted line is outside tol (then fit() goes straight
    # to the circle: the same primitive as with the line tried), and it does say so on
    # most arcs that sag well over tol
    from geomspline.approximate import primitives
    rng = np.random.default_rng(11)
    said = 0
    for _ in range(400):
        n = int(rng.integers(3, 120))
        sweep, r = rng.uniform(0.01, 2.5), rng.uniform(0.5, 50)
        t = np.sort(rng.uniform(0, sweep, n))
        x = np.c_[np.cos(t), np.sin(t)] * r + rng.uniform(-1e3, 1e3, 2)
        x += rng.normal(scale=rng.uniform(0, 0.05), size=(n, 2))
        tol = rng.uniform(0.001, 0.5)
        if primitives._no_line(x, tol):
            said += 1
            assert primitives._line(x).error > tol
            got = primitives.fit(x, tol)
            circle = primitives._circle(x)
            want = circle if circle is not None and circle.error <= tol else None
            assert (got is None) == (want is None)
            if got is not None:
                assert (got.k, got.error) == (want.k, want.error)
                np.testing.assert_array_equal(got.c, want.c)
    assert said > 100
    # a straight run and three coincident points: never
    assert not primitives._no_line(np.c_[np.arange(10.0), 2 * np.arange(10.0)], 1e-9)
    assert not primitives._no_line(np.ones((3, 2)), 0.0)
