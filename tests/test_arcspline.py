"""The ArcSpline data type: evaluation, sampling and exact distance."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from geomspline import ArcSpline, biarc_interpolate


def wavy_spline():
    x = np.linspace(0, 6, 40)
    return biarc_interpolate(np.c_[x, np.sin(x)])


def test_from_intrinsic_chains_segments_g1():
    k = np.array([0.0, 1.0, -0.5, 0.0, 2.0])
    length = np.array([1.0, np.pi / 2, 1.0, 0.5, np.pi])
    s = ArcSpline.from_intrinsic([1.0, 2.0], 0.25, k, length)
    np.testing.assert_allclose(s.start_points[1:], s.end_points[:-1], atol=1e-14)
    np.testing.assert_allclose(s.start_tangents[1:], s.end_tangents[:-1], atol=1e-14)
    heading = 0.25 + np.concatenate([[0], np.cumsum(k * length)])
    np.testing.assert_allclose(s.end_tangents[-1], [np.cos(heading[-1]), np.sin(heading[-1])], atol=1e-14)
    # a quarter circle of radius 1 from the end of the first line
    c = s.centers[1]
    np.testing.assert_allclose(np.linalg.norm(s.start_points[1] - c), 1.0)
    np.testing.assert_allclose(np.linalg.norm(s.end_points[1] - c), 1.0)
    assert np.isnan(s.centers[0]).all() and np.isinf(s.radii[3])
    np.testing.assert_allclose(s.total_length, length.sum())
    np.testing.assert_allclose(s.breaks, np.concatenate([[0], np.cumsum(length)]))


def test_evaluate_tangent_curvature_on_a_circle():
    s = ArcSpline.from_intrinsic([1.0, 0.0], np.pi / 2, [0.5, 0.5], [np.pi, 3 * np.pi])  # radius 2
    u = np.linspace(0, s.total_length, 101)
    p = s.evaluate(u)
    centre = [1.0 - 2.0, 0.0]
    np.testing.assert_allclose(np.linalg.norm(p - centre, axis=1), 2.0, atol=1e-13)
    ang = u / 2.0
    np.testing.assert_allclose(s.tangent(u), np.c_[np.cos(np.pi / 2 + ang), np.sin(np.pi / 2 + ang)], atol=1e-13)
    np.testing.assert_allclose(s.curvature(u), 0.5)
    assert s.evaluate(1.0).shape == (2,)
    with pytest.raises(ValueError, match="outside"):
        s.evaluate(s.total_length * 1.1)


def test_tiny_curvature_loses_no_digits():
    k = 1e-9
    s = ArcSpline.from_intrinsic([0, 0], 0.0, [k], [1.0])
    exact = np.array([np.sin(k) / k, 2 * np.sin(k / 2) ** 2 / k])
    np.testing.assert_allclose(s.end_points[0], exact, rtol=1e-15, atol=1e-24)
    # distances to nearly flat arcs: no centre 1/k away to lose digits on
    flat = ArcSpline.from_intrinsic([0, 0], 0.3, [1e-12, 2.0, -1e-13], [5.0, 1.0, 3.0])
    on = flat.evaluate(np.linspace(0, flat.total_length, 1000))
    assert flat.distance_to(on).max() < 1e-13
    off = on[:-1] + 0.01 * (np.linspace(-1, 1, 999)[:, None] * [0.2, 1.0])
    assert np.all(flat.distance_to(off) <= np.linalg.norm(off - on[:-1], axis=1) + 1e-15)


def test_sample_by_count_and_by_tolerance():
    s = wavy_spline()
    pts = s.sample(500)
    assert pts.shape == (500, 2)
    np.testing.assert_allclose(pts[[0, -1]], [s.start_points[0], s.end_points[-1]], atol=1e-12)
    tol = 1e-4
    dense = s.sample(tol=tol)
    # every segment end is a sample, and each chord stays within tol of its arc
    ends = np.vstack([s.start_points, s.end_points[-1:]])
    d = np.min(np.linalg.norm(ends[:, None] - dense[None], axis=2), axis=1)
    assert d.max() < 1e-12
    mids = 0.5 * (dense[1:] + dense[:-1])
    assert s.distance_to(mids).max() <= tol * (1 + 1e-9)
    with pytest.raises(ValueError):
        s.sample()


def test_distance_is_exact_against_dense_sampling():
    s = wavy_spline()
    rng = np.random.default_rng(2)
    q = rng.uniform([-1, -2], [7, 2], size=(300, 2))
    d, seg, u = s.closest(q)
    dense = s.sample(200_000)
    brute = cKDTree(dense).query(q)[0]
    assert np.all(d <= brute + 1e-12)
    assert np.all(brute - d < 1e-4)  # the dense samples are ~3e-5 apart
    np.testing.assert_allclose(np.linalg.norm(s.evaluate(u) - q, axis=1), d, atol=1e-12)
    np.testing.assert_array_equal(s.segment_index(u), seg)
    # points on the spline are at distance 0
    on = s.evaluate(np.linspace(0, s.total_length, 77))
    assert s.distance_to(on).max() < 1e-12


def test_closest_of_many_points_in_blocks_and_within():
    s = wavy_spline()
    rng = np.random.default_rng(5)
    q = rng.uniform([-1, -2], [7, 2], size=(150_000, 2))  # more than one block of points
    d, seg, u = s.closest(q)
    part = s.closest(q[70_000:70_050])  # the answer of a point does not depend on the others asked
    np.testing.assert_array_equal(part[0], d[70_000:70_050])
    np.testing.assert_array_equal(part[1], seg[70_000:70_050])
    np.testing.assert_allclose(np.linalg.norm(s.evaluate(u) - q, axis=1), d, atol=1e-12)
    near = q[d <= 0.5]
    got = s.closest(near, within=0.5)  # every point within: the same answer
    np.testing.assert_array_equal(got[0], d[d <= 0.5])
    assert s.closest(q, within=0.5) is None  # some point farther
    assert s.closest(q, within=float(d.max())) is not None


def test_distance_with_pruning_matches_all_pairs():
    x = np.linspace(0, 60, 2001)
    s = biarc_interpolate(np.c_[x, np.sin(x)])  # 4000 segments
    rng = np.random.default_rng(4)
    q = rng.uniform([0, -3], [60, 3], size=(1500, 2))  # 6e6 pairs: the pruned path
    pruned = s.distance_to(q)
    direct = np.concatenate([s.distance_to(q[i:i + 40]) for i in range(0, 1500, 40)])  # all pairs
    np.testing.assert_allclose(pruned, direct, atol=1e-14)


def test_grouped_candidates_are_the_every_disk_pairs(monkeypatch):
    from geomspline.core import arcspline
    s = wavy_spline()  # 78 segments
    rng = np.random.default_rng(7)
    along = s.evaluate(np.sort(rng.uniform(0, s.total_length, 3000)))
    cases = [along + rng.normal(0, 0.05, along.shape),  # noisy samples in order (the fits' queries)
             rng.uniform([-1, -2], [7, 2], size=(1000, 2)),  # scattered
             np.vstack([along[:700], along[700:701].repeat(40, axis=0)])]  # a point repeated (groups of one place)
    for q in cases:
        xy = np.ascontiguousarray(q.T)
        grouped = s._grouped_pairs(xy)
        monkeypatch.setattr(arcspline, "_GROUPED", (10**9, 10**9))
        every = s._candidate_pairs(q, xy)
        direct = s.closest(q)
        monkeypatch.undo()
        for a, b in zip(grouped, every):
            np.testing.assert_array_equal(a, b)  # the same pairs, in the same order
        for a, b in zip(s.closest(q), direct):
            assert a.tobytes() == b.tobytes()  # so the same answers, bit for bit
    bad = cases[0].copy()
    bad[5] = np.nan
    assert s._grouped_pairs(np.ascontiguousarray(bad.T)) is None  # (not finite: the every-disk path answers)
    a, t, k, L = s.start_points.copy(), s.start_tangents, s.curvatures, s.lengths
    a[3] = np.nan
    assert ArcSpline._trusted(a, t, k, L, False)._grouped_pairs(np.ascontiguousarray(cases[0].T)) is None


def test_closed_spline_wraps_arc_length():
    t = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    s = biarc_interpolate(np.c_[np.cos(t), np.sin(t)], closed=True)
    np.testing.assert_allclose(s.evaluate(s.total_length + 0.3), s.evaluate(0.3), atol=1e-14)
    np.testing.assert_allclose(s.end_points[-1], s.start_points[0], atol=1e-14)


@pytest.mark.parametrize("kwargs, message", [
    (dict(start_points=[[0, 0]], start_tangents=[[1, 0]], curvatures=[0], lengths=[0]), "length <= 0"),
    (dict(start_points=[[0, 0]], start_tangents=[[0, 0]], curvatures=[0], lengths=[1]), "zero-length"),
    (dict(start_points=[[0, 0]], start_tangents=[[1, 0]], curvatures=[np.nan], lengths=[1]), "non-finite"),
    (dict(start_points=[[0, 0]], start_tangents=[[1, 0]], curvatures=[0, 1], lengths=[1]), "shape"),
])
def test_bad_segments(kwargs, message):
    with pytest.raises(ValueError, match=message):
        ArcSpline(**kwargs)


def test_inflections_count_curvature_sign_changes():
    k = [1.0, 0.0, 0.5, -2.0, -1.0, 0.0, 3.0]  # lines do not count: + + - - + -> 2 changes
    open_spline = ArcSpline.from_intrinsic([0, 0], 0.0, k, np.full(len(k), 0.1))
    assert open_spline.inflections == 2
    closed = ArcSpline.from_intrinsic([0, 0], 0.0, [1.0, -1.0, -1.0, 0.0, -2.0], np.full(5, 0.1), closed=True)
    assert closed.inflections == 2  # the seam between the last arc (-) and the first (+) counts


def test_sample_by_tolerance_on_nearly_flat_arcs():
    """An arc of radius 1e13 (flatter than any tol) samples as one piece, not as an
    overflowing count of pieces."""
    s = ArcSpline(np.zeros((2, 2)) + [[0, 0], [1, 0]], np.array([[1.0, 0], [1.0, 0]]), np.array([1e-13, 1.0]),
                  np.array([1.0, np.pi]))
    y = s.sample(tol=1e-7)
    assert len(y) > 2 and np.isfinite(y).all()
    assert s.distance_to(y).max() < 1e-12
