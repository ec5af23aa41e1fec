"""Scattered-data surfaces (seed 6.5): Shepard, thin-plate spline, partition of unity.

References: the brute-force formula (6.5.2) for Shepard, and scipy's
``RBFInterpolator`` (thin-plate kernel, linear polynomial) for the thin-plate spline.
"""

import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import RBFInterpolator
from scipy.spatial import cKDTree

from geomspline.scattered import SingularSystemError
from geomspline.scattered import (
    DENSE_MAX_POINTS,
    PartitionOfUnityTPS,
    ShepardInterpolator,
    ThinPlateSpline,
    fit_bspline_surface,
    franke,
    sample_grid,
)


ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:  # benchmarks/ is a folder of the repository, not installed
    sys.path.insert(0, str(ROOT))
from benchmarks.bench_scattered import hard_data  # noqa: E402  (the distributions of issue 15)


def scattered(n, seed=0):
    rng = np.random.default_rng(seed)
    return rng.random((n, 2))


def grid(m=33):
    g = np.linspace(0.0, 1.0, m)
    X, Y = np.meshgrid(g, g)
    return np.column_stack([X.ravel(), Y.ravel()])


def rms(a):
    return float(np.sqrt(np.mean(np.square(a))))


def tps_formula(tps, q):
    """(6.5.4) evaluated directly from the public coefficients c, d."""
    r2 = ((q[:, None, :] - tps.xy[None, :, :]) ** 2).sum(axis=2)
    with np.errstate(divide="ignore", invalid="ignore"):
        k = np.where(r2 > 0, 0.5 * r2 * np.log(r2), 0.0)  # r^2 log r
    return tps.c[0] + tps.c[1] * q[:, 0] + tps.c[2] * q[:, 1] + k @ tps.d


# ----------------------------------------------------------------- thin plate
def test_tps_reproduces_data_and_matches_scipy():
    xy = scattered(400, seed=1)
    f = franke(xy) + 0.1 * np.sin(7 * xy[:, 0])
    tps = ThinPlateSpline(xy, f)
    scale = np.abs(f).max()
    assert np.abs(tps(xy) - f).max() <= 1e-9 * scale
    ref = RBFInterpolator(xy, f, kernel="thin_plate_spline", degree=1)
    q = np.vstack([grid(41), scattered(500, seed=2) * 1.4 - 0.2])  # some outside the hull
    ours, theirs = tps(q), ref(q)
    assert np.abs(ours - theirs).max() <= 1e-8 * np.abs(theirs).max()
    # the public coefficients are those of (6.5.4) in the caller's coordinates
    assert np.abs(tps_formula(tps, q[:300]) - theirs[:300]).max() <= 1e-8 * np.abs(theirs).max()


def test_tps_coefficients_and_orthogonality_far_from_origin():
    # survey-like coordinates: large offsets, metres
    rng = np.random.default_rng(3)
    xy = np.column_stack([512_000 + 800 * rng.random(300), 4_100_000 + 600 * rng.random(300)])
    f = np.sin(xy[:, 0] / 150) + np.cos(xy[:, 1] / 110)
    tps = ThinPlateSpline(xy, f)
    assert tps.c.shape == (3,) and tps.d.shape == (300,)
    assert np.abs(tps(xy) - f).max() <= 1e-9 * np.abs(f).max()
    # (6.5.5): sum d = sum d x = sum d y = 0 (relative to the size of the terms)
    d = tps.d
    x0 = xy.mean(axis=0)
    assert abs(d.sum()) <= 1e-12 * np.abs(d).sum()
    assert abs(d @ (xy[:, 0] - x0[0])) <= 1e-12 * np.abs(d).sum() * 800
    assert abs(d @ (xy[:, 1] - x0[1])) <= 1e-12 * np.abs(d).sum() * 600
    assert abs(d @ xy[:, 0]) <= 1e-10 * np.abs(d).sum() * np.abs(xy[:, 0]).max()
    q = xy[:50] + 3.0
    ref = RBFInterpolator(xy, f, kernel="thin_plate_spline", degree=1)(q)
    assert np.abs(tps(q) - ref).max() <= 1e-8 * np.abs(ref).max()


def test_tps_reproduces_linear_functions_exactly():
    xy = scattered(200, seed=4)
    f = 2.0 + 3.0 * xy[:, 0] - 4.0 * xy[:, 1]
    tps = ThinPlateSpline(xy, f)
    assert np.allclose(tps.c, [2.0, 3.0, -4.0], rtol=0, atol=1e-10)
    assert np.abs(tps.d).max() <= 1e-10
    q = scattered(1000, seed=5) * 3 - 1
    assert np.abs(tps(q) - (2.0 + 3.0 * q[:, 0] - 4.0 * q[:, 1])).max() <= 1e-10


def test_tps_small_cases_and_shapes():
    xy = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    tps = ThinPlateSpline(xy, [1.0, 2.0, 3.0])  # 3 points: the plane through them
    assert np.allclose(tps([[0.5, 0.5]]), [2.5])
    assert np.allclose(tps.d, 0)
    xy4 = np.vstack([xy, [[1.0, 1.0]]])
    tps4 = ThinPlateSpline(xy4, [0.0, 0.0, 0.0, 1.0])
    assert np.allclose(tps4(xy4), [0, 0, 0, 1], atol=1e-12)
    # (..., 2) in, (...) out
    q = np.zeros((3, 4, 2))
    assert tps4(q).shape == (3, 4)
    assert tps4(np.zeros((0, 2))).shape == (0,)


def test_tps_smoothing_matches_scipy():
    xy = scattered(300, seed=6)
    rng = np.random.default_rng(7)
    f = franke(xy) + 0.01 * rng.standard_normal(300)
    q = grid(25)
    for s in (1e-4, 1e-2, 1.0):
        ours = ThinPlateSpline(xy, f, smoothing=s)
        ref = RBFInterpolator(xy, f, kernel="thin_plate_spline", degree=1, smoothing=s)
        assert np.abs(ours(q) - ref(q)).max() <= 1e-8 * np.abs(ref(q)).max()
        assert np.abs(ours(xy) - f).max() > 1e-6  # it smooths, not interpolates
        assert abs(ours.d.sum()) <= 1e-11 * np.abs(ours.d).sum()
    # per-point smoothing, as scipy allows
    sv = np.where(np.arange(300) % 2 == 0, 1e-3, 1e-1)
    ours = ThinPlateSpline(xy, f, smoothing=sv)
    ref = RBFInterpolator(xy, f, kernel="thin_plate_spline", degree=1, smoothing=sv)
    assert np.abs(ours(q) - ref(q)).max() <= 1e-8 * np.abs(ref(q)).max()
    # large smoothing tends to the least-squares plane
    plane = ThinPlateSpline(xy, f, smoothing=1e9)
    A = np.column_stack([np.ones(300), xy])
    coef = np.linalg.lstsq(A, f, rcond=None)[0]
    assert np.allclose(plane.c, coef, atol=1e-5)


def test_tps_franke_convergence_matches_scipy():
    q = grid(33)
    exact = franke(q)
    errs = []
    for n in (100, 1000, 4000):
        xy = scattered(n, seed=10 + n)
        f = franke(xy)
        ours = ThinPlateSpline(xy, f)(q)
        theirs = RBFInterpolator(xy, f, kernel="thin_plate_spline", degree=1)(q)
        e_rms, e_max = rms(ours - exact), np.abs(ours - exact).max()
        s_rms, s_max = rms(theirs - exact), np.abs(theirs - exact).max()
        assert abs(e_rms - s_rms) <= 1e-6 * s_rms
        assert abs(e_max - s_max) <= 1e-6 * s_max
        assert np.abs(ours - theirs).max() <= 1e-8 * np.abs(theirs).max()
        errs.append((e_rms, e_max))
    rms_errs, max_errs = zip(*errs)
    assert rms_errs[0] > rms_errs[1] > rms_errs[2]
    assert max_errs[0] > max_errs[1] > max_errs[2]
    assert rms_errs[2] < rms_errs[0] / 20


# ------------------------------------------------------------------ bad input
BAD = [
    (lambda: ([[0, 0], [1, 1]], [1, 2]), "at least 3"),
    (lambda: ([[0, 0], [1, 1], [2, 2], [3, 3]], [1, 2, 3, 4]), "collinear"),
    (lambda: ([[0, 0], [1, 0], [0, 1], [1, 0]], [1, 2, 3, 4]), "points 1 and 3"),
    (lambda: ([[0, 0], [1, 0], [0, np.nan], [1, 1]], [1, 2, 3, 4]), "NaN or inf at index 2"),
    (lambda: ([[0, 0], [1, 0], [0, 1], [1, 1]], [1, 2, np.inf, 4]),
     "f contains NaN or inf at index 2"),
    (lambda: ([[0, 0], [1, 0], [0, 1], [1, 1]], [1, 2, 3]), "mismatched lengths"),
    (lambda: ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [1, 2, 3]), "shape (N, 2)"),
    (lambda: ([[0, 0], [1, 0], [0, 1]], [[1], [2], [3]]), "shape (N,)"),
]


@pytest.mark.parametrize("cls", [ThinPlateSpline, PartitionOfUnityTPS])
@pytest.mark.parametrize("case,msg", BAD)
def test_bad_input_tps(cls, case, msg):
    xy, f = case()
    with pytest.raises(ValueError, match=msg.replace("(", r"\(").replace(")", r"\)")):
        cls(xy, f)


def test_bad_input_more():
    xy = scattered(20)
    f = franke(xy)
    with pytest.raises(ValueError, match="smoothing"):
        ThinPlateSpline(xy, f, smoothing=-1.0)
    with pytest.raises(ValueError, match="smoothing"):
        ThinPlateSpline(xy, f, smoothing=np.ones(3))
    with pytest.raises(ValueError, match="query"):
        ThinPlateSpline(xy, f)([[np.nan, 0.0]])
    with pytest.raises(ValueError, match="shape"):
        ThinPlateSpline(xy, f)([1.0, 2.0, 3.0])
    # several duplicate groups are all named
    d = np.vstack([xy, xy[[4]], xy[[9]]])
    with pytest.raises(ValueError, match=r"points 4 and 20.*points 9 and 21"):
        ThinPlateSpline(d, np.r_[f, 0, 0])
    # nearly (not exactly) collinear data still fit; exactly collinear do not
    t = np.linspace(0, 1, 50)
    with pytest.raises(ValueError, match="collinear"):
        ThinPlateSpline(np.column_stack([t, 2 * t + 1]), t)
    with pytest.raises(ValueError, match="power"):
        ShepardInterpolator(xy, f, power=0)
    with pytest.raises(ValueError, match="radius"):
        ShepardInterpolator(xy, f, radius=-1)
    with pytest.raises(ValueError, match="duplicate sites: points 0 and 2"):
        ShepardInterpolator([[0, 0], [1, 1], [0, 0]], [1, 2, 3])
    with pytest.raises(ValueError, match="mismatched"):
        ShepardInterpolator([[0, 0], [1, 1]], [1, 2, 3])
    with pytest.raises(ValueError, match="at least 1"):
        ShepardInterpolator(np.zeros((0, 2)), [])
    with pytest.raises(ValueError, match="overlap"):
        PartitionOfUnityTPS(xy, f, overlap=1.0)


# -------------------------------------------------------------------- Shepard
def shepard_brute(xy, f, q, mu, R=None):
    """(6.5.2) literally, W_i = 1/|p - p_i|, W_i^mu = 0 beyond R."""
    out = np.empty(len(q))
    for k, p in enumerate(q):
        d = np.hypot(*(xy - p).T)
        if np.any(d == 0):
            out[k] = f[np.argmin(d)]
            continue
        w = d ** (-mu)
        if R is not None:
            w[d > R] = 0.0
        out[k] = (w @ f) / w.sum() if w.sum() > 0 else np.nan
    return out


@pytest.mark.parametrize("mu", [0.5, 1.0, 2.0, 3.5])
def test_shepard_equals_brute_force(mu):
    xy = scattered(60, seed=11)
    f = np.cos(4 * xy[:, 0]) + xy[:, 1]
    q = np.vstack([scattered(200, seed=12), xy[:5]])
    ours = ShepardInterpolator(xy, f, power=mu)(q)
    assert np.allclose(ours, shepard_brute(xy, f, q, mu), rtol=1e-12, atol=1e-13)
    R = 0.25
    ref = shepard_brute(xy, f, q, mu, R)
    sh = ShepardInterpolator(xy, f, power=mu, radius=R)
    ours = sh(q)
    have = ~np.isnan(ref)
    assert have.sum() > 150
    assert np.allclose(ours[have], ref[have], rtol=1e-12, atol=1e-13)


def test_shepard_exact_at_sites_and_fallback():
    xy = scattered(500, seed=13)
    f = franke(xy)
    for R in (None, 0.05):
        sh = ShepardInterpolator(xy, f, radius=R)
        assert np.array_equal(sh(xy), f)
    # queries with nothing inside R: the documented fallback (IDW over the k nearest)
    sh = ShepardInterpolator(xy, f, radius=0.01, fallback_neighbors=5)
    far = np.array([[3.0, 3.0], [-2.0, 0.5], [0.5, 10.0]])
    got = sh(far)
    assert np.all(np.isfinite(got))
    dist, nn = cKDTree(xy).query(far, k=5)
    w = dist ** -2.0
    assert np.allclose(got, (w * f[nn]).sum(1) / w.sum(1), rtol=1e-12)
    # a query just off a site is finite and close to its value
    near = xy[:3] + 1e-300
    assert np.all(np.isfinite(sh(near)))
    # a radius taking in most of the data is evaluated densely: same formula
    big = ShepardInterpolator(xy, f, radius=0.8)
    q = scattered(300, seed=30) * 1.2 - 0.1
    ref = shepard_brute(xy, f, q, 2.0, 0.8)
    assert np.allclose(big(q), ref, rtol=1e-12)
    # ... and its fallback too
    lone = ShepardInterpolator(xy, f, radius=0.8, fallback_neighbors=3)
    far = np.array([[5.0, 5.0]])
    dist, nn = cKDTree(xy).query(far, k=3)
    assert np.allclose(lone(far), (f[nn] / dist ** 2).sum(1) / (1 / dist ** 2).sum(1))
    # one site, no radius: constant
    assert np.allclose(ShepardInterpolator([[0.0, 0.0]], [7.0])(scattered(5)), 7.0)


def test_shepard_radius_many_points_bounded():
    xy = scattered(100_000, seed=14)
    f = franke(xy)
    q = scattered(50_000, seed=15)
    sh = ShepardInterpolator(xy, f, radius=0.01)
    v = sh(q)
    assert np.all(np.isfinite(v))
    assert rms(v - franke(q)) < 0.01
    # many queries run in sorted blocks on threads: same values as one block each
    qq = scattered(300_000, seed=16)
    whole = sh(qq)
    parts = np.concatenate([sh(qq[a:a + 60_000]) for a in range(0, 300_000, 60_000)])
    assert np.allclose(whole, parts, rtol=1e-13, atol=0)


# --------------------------------------------------------- partition of unity
def test_pu_reproduces_data_and_matches_dense_tps_closely():
    xy = scattered(3000, seed=16)
    f = franke(xy)
    pu = PartitionOfUnityTPS(xy, f, leaf_size=24)
    assert pu.n_patches > 20
    assert np.abs(pu(xy) - f).max() <= 1e-9
    q = grid(33)
    dense = ThinPlateSpline(xy, f)(q)
    ours = pu(q)
    assert rms(ours - franke(q)) <= 2.0 * rms(dense - franke(q))
    # linear data are reproduced exactly by every patch, hence by the blend
    g = 1.0 - 2.0 * xy[:, 0] + 0.5 * xy[:, 1]
    lin = PartitionOfUnityTPS(xy, g, leaf_size=24)
    qq = scattered(2000, seed=17) * 1.6 - 0.3  # inside and outside the box
    assert np.abs(lin(qq) - (1.0 - 2.0 * qq[:, 0] + 0.5 * qq[:, 1])).max() <= 1e-9


def _support_edges(pu, rng, n_edges):
    """Points on the edges of patch weight supports, each with its edge normal."""
    k = rng.choice(pu.n_patches, size=n_edges, replace=True)
    c, h = pu.patch_centers[k], pu.patch_half_widths[k]
    side = rng.integers(0, 4, size=n_edges)
    t = rng.uniform(-0.9, 0.9, size=n_edges)
    p = c.copy()
    normal = np.zeros((n_edges, 2))
    ax = side // 2
    sign = np.where(side % 2 == 0, -1.0, 1.0)
    p[np.arange(n_edges), ax] += sign * h[np.arange(n_edges), ax]
    p[np.arange(n_edges), 1 - ax] += t * h[np.arange(n_edges), 1 - ax]
    normal[np.arange(n_edges), ax] = 1.0
    lo, hi = pu.xy.min(0), pu.xy.max(0)
    inside = np.all((p > lo) & (p < hi), axis=1)
    return p[inside], normal[inside]


def test_pu_is_c1_across_patch_boundaries():
    # rough data (random values) make neighbouring local splines disagree strongly,
    # so any jump in value or gradient at a patch boundary would be large
    rng = np.random.default_rng(18)
    xy = scattered(4000, seed=19)
    f = rng.random(4000)
    pu = PartitionOfUnityTPS(xy, f, leaf_size=16)
    p, nrm = _support_edges(pu, rng, 400)
    assert len(p) > 200
    eps = 1e-6 * float(np.ptp(xy))
    F = {s: pu(p + s * eps * nrm) for s in (-2, -1, 1, 2)}
    slope_r = (F[2] - F[1]) / eps  # one-sided slopes across the edge
    slope_l = (F[-1] - F[-2]) / eps
    # the surface is steep (random data, spacing ~0.016): slopes of order 20
    assert np.median(np.abs(slope_r)) > 5.0
    # value continuity: F(+eps) - F(-eps) is what the slopes predict; a jump would
    # leave a residual of jump/eps (with C^0-only weights this is still ~5e-3, with
    # discontinuous weights ~1e5; here ~2e-4)
    assert np.abs(F[1] - F[-1] - eps * (slope_r + slope_l)).max() / eps <= 1.0
    # gradient continuity: the one-sided slopes agree to O(eps * F'') (here ~0.2;
    # C^0-only "hat" weights give ~20)
    assert np.abs(slope_r - slope_l).max() <= 2.0
    # and along a dense line crossing hundreds of patch edges, the difference
    # quotient changes smoothly from step to step (~0.3 here; ~7 with hat weights)
    s = np.linspace(0.05, 0.95, 200_001)
    v = pu(np.column_stack([s, 0.3 + 0.4 * s]))
    first = np.diff(v) / (s[1] - s[0])
    assert np.abs(first).max() > 50.0
    assert np.abs(np.diff(first)).max() <= 2.0


def test_pu_smoothing_and_outside_and_shapes():
    xy = scattered(2000, seed=20)
    rng = np.random.default_rng(21)
    f = franke(xy) + 0.02 * rng.standard_normal(2000)
    pu = PartitionOfUnityTPS(xy, f, smoothing=1e-3, leaf_size=32)
    q = grid(33)
    dense = ThinPlateSpline(xy, f, smoothing=1e-3)(q)
    assert rms(pu(q) - dense) < 0.01
    assert rms(pu(q) - franke(q)) < rms(PartitionOfUnityTPS(xy, f)(q) - franke(q))
    far = np.array([[5.0, 5.0], [-3.0, 0.2], [0.4, -7.0], [1.0000001, 0.5]])
    assert np.all(np.isfinite(pu(far)))
    assert pu(np.zeros((2, 3, 2))).shape == (2, 3)


def test_pu_clustered_and_elongated_data():
    rng = np.random.default_rng(22)
    # a dense cluster inside sparse data, in a 6:1 box
    a = rng.random((2000, 2)) * [6.0, 1.0]
    b = 0.02 * rng.standard_normal((2000, 2)) + [2.0, 0.5]
    xy = np.vstack([a, b])
    f = np.sin(xy[:, 0]) * np.cos(2 * xy[:, 1])
    pu = PartitionOfUnityTPS(xy, f)
    assert pu.patch_sizes.max() < 600
    assert np.abs(pu(xy) - f).max() <= 1e-8
    q = rng.random((2000, 2)) * [6.0, 1.0]
    exact = np.sin(q[:, 0]) * np.cos(2 * q[:, 1])
    assert rms(pu(q) - exact) <= 2.0 * rms(ThinPlateSpline(xy, f)(q) - exact)
    # data on survey lines (each line collinear): patches grow until they are not
    t = np.linspace(0, 1, 400)
    lines = np.vstack([np.column_stack([t, np.full_like(t, y)]) for y in np.linspace(0, 1, 9)])
    g = np.sin(3 * lines[:, 0]) + lines[:, 1] ** 2
    pl = PartitionOfUnityTPS(lines, g, leaf_size=32)
    assert np.abs(pl(lines) - g).max() <= 1e-8
    assert np.all(np.isfinite(pl(grid(21))))


def test_pu_large_matches_scipy_neighbors():
    """N = 1e5 on Franke's function: RMS no worse than 1.2x scipy's neighbors=50."""
    n = 100_000
    xy = scattered(n, seed=2)
    f = franke(xy)
    q = grid(60)
    exact = franke(q)
    pu = PartitionOfUnityTPS(xy, f)
    ours = rms(pu(q) - exact)
    theirs = rms(RBFInterpolator(xy, f, kernel="thin_plate_spline", neighbors=50)(q) - exact)
    assert ours <= 1.2 * theirs
    assert np.abs(pu(xy[:5000]) - f[:5000]).max() <= 1e-9


# ------------------------------------------------------------------ sample_grid
def test_sample_grid_shapes_values_and_chunks():
    xy = scattered(200, seed=23)
    tps = ThinPlateSpline(xy, franke(xy))
    X, Y, Z = sample_grid(tps, (0.0, 1.0, -0.5, 0.5), (7, 11))
    assert X.shape == Y.shape == Z.shape == (7, 11)
    assert np.allclose(X[0], np.linspace(0, 1, 11))
    assert np.allclose(Y[:, 0], np.linspace(-0.5, 0.5, 7))
    assert np.allclose(Z, tps(np.stack([X, Y], axis=-1)), rtol=0, atol=1e-12)  # BLAS blocking rounds
    _, _, Z2 = sample_grid(tps, (0.0, 1.0, -0.5, 0.5), (7, 11), max_points=5)
    assert np.allclose(Z, Z2, rtol=0, atol=1e-12)
    calls = []

    def counting(p):
        calls.append(len(p))
        return tps(p)

    sample_grid(counting, (0, 1, 0, 1), 40, max_points=100)
    assert max(calls) <= 100 and sum(calls) == 1600
    with pytest.raises(ValueError, match="bounds"):
        sample_grid(tps, (0, 1, 0), 5)
    with pytest.raises(ValueError, match="shape"):
        sample_grid(tps, (0, 1, 0, 1), (0, 5))


# ------------------------------------------------- hard but valid data (issue 15)
@pytest.mark.parametrize("kind", ["clustered", "collinear", "multiscale", "duplicates"])
def test_pu_interpolates_hard_distributions_with_bounded_patches(kind):
    xy, f = hard_data(kind, 3000)
    pu = PartitionOfUnityTPS(xy, f)
    assert np.abs(pu(xy) - f).max() <= 1e-6 * np.ptp(f)
    # a local TPS holds a bounded number of sites; a larger patch is a nested partition
    direct = np.array([k not in pu._nested for k in range(pu.n_patches)])
    assert pu.patch_sizes[direct].max() <= 8 * pu.leaf_size + 2
    q = np.random.default_rng(1).uniform(xy.min(axis=0), xy.max(axis=0), (500, 2))
    assert np.isfinite(pu(q)).all()


def test_tps_refuses_more_than_max_points_naming_the_memory():
    n = DENSE_MAX_POINTS + 1
    xy = np.random.default_rng(0).random((n, 2))
    with pytest.raises(ValueError, match=r"GiB.*PartitionOfUnityTPS"):
        ThinPlateSpline(xy, xy[:, 0])
    with pytest.raises(ValueError, match="74.5 GiB"):
        ThinPlateSpline(np.random.default_rng(0).random((100_000, 2)), np.zeros(100_000))
    small = ThinPlateSpline(xy[:50], xy[:50, 0], max_points=50)  # the limit is a parameter
    assert np.abs(small(xy[:50]) - xy[:50, 0]).max() < 1e-12


def test_tps_never_returns_an_interpolant_that_misses_its_data():
    """Near-duplicate sites with different values, and a 1e-6 cluster beside far sites,
    made the solve silently wrong (954 instead of 1); now each fit is checked at the
    sites and either holds to 1e-6 of the range or names the sites that break it."""
    rng = np.random.default_rng(0)
    xy = rng.random((200, 2))
    f = franke(xy)
    xy[1] = xy[0] + 1e-10
    f[1] = f[0] + 1
    with pytest.raises(SingularSystemError, match="nearest sites are 0 and 1"):
        ThinPlateSpline(xy, f)
    xy = np.vstack([1e-6 * rng.random((50, 2)), rng.random((5, 2)) + 1])
    f = np.r_[np.sin(1e6 * xy[:50, 0]), np.arange(5.0)]
    try:
        tps = ThinPlateSpline(xy, f)
    except SingularSystemError as exc:
        assert "apart" in str(exc)
    else:
        assert np.abs(tps(xy) - f).max() <= 1e-6 * np.ptp(f)
    # well-posed data pass the check untouched
    xy = scattered(500)
    f = franke(xy)
    assert np.abs(ThinPlateSpline(xy, f)(xy) - f).max() <= 1e-12


def test_non_finite_results_and_complex_input_are_errors():
    xy = scattered(40)
    f = franke(xy)
    for interp in (ThinPlateSpline(xy, f), PartitionOfUnityTPS(xy, f), ShepardInterpolator(xy, f)):
        with pytest.raises(ValueError, match="not finite"):
            interp(np.array([[1e300, 1e300]]))
    with pytest.raises(ValueError, match="complex"):
        ThinPlateSpline(xy + 1j, f)
    with pytest.raises(ValueError, match="complex"):
        PartitionOfUnityTPS(xy, f + 0j)


def dem_like(n, seed=0):
    """Terrain-like samples: ridges, a valley and a fault scarp, 800 m of relief."""
    rng = np.random.default_rng(seed)
    xy = rng.random((n, 2)) * 10_000.0
    x, y = xy[:, 0] / 10_000, xy[:, 1] / 10_000
    z = (300 * np.sin(3 * x + 1) * np.cos(2 * y) + 200 * np.exp(-((x - 0.6) ** 2 + (y - 0.4) ** 2) / 0.02)
         + 150 * np.tanh((y - 0.3 * x - 0.5) / 0.03) + 40 * np.sin(17 * x) * np.sin(13 * y))
    return xy, z


def check_fit(fit, xy, z, tol):
    from scipy.interpolate import BSpline

    assert fit.deviation <= tol
    assert np.abs(fit(xy) - z).max() == pytest.approx(fit.deviation, rel=1e-6, abs=1e-9 * tol)
    # the surface is the tensor-product B-spline of its knots and coefficients
    q = xy[:20]
    bx = BSpline.design_matrix(q[:, 0], fit.tx, 3).toarray()
    by = BSpline.design_matrix(q[:, 1], fit.ty, 3).toarray()
    np.testing.assert_allclose(np.einsum("qi,ij,qj->q", bx, fit.c, by), fit(q), atol=1e-9 * np.ptp(z))
    # the CAD form: knots with multiplicities, poles at the Greville abscissae, so that
    # the parametric surface (x(u), y(v), z(u, v)) has x(u) = u and y(v) = v
    ux, mx, uy, my = fit.knots()
    np.testing.assert_array_equal(np.repeat(ux, mx), fit.tx)
    np.testing.assert_array_equal(np.repeat(uy, my), fit.ty)
    poles = fit.poles()
    np.testing.assert_allclose(poles[..., 2], fit.c)
    np.testing.assert_allclose(BSpline(fit.tx, poles[:, 0, 0], 3)(q[:, 0]), q[:, 0], atol=1e-9 * np.ptp(xy))
    np.testing.assert_allclose(BSpline(fit.ty, poles[0, :, 1], 3)(q[:, 1]), q[:, 1], atol=1e-9 * np.ptp(xy))


def test_bspline_surface_reaches_tol_on_terrain_by_refining_where_the_error_is():
    xy, z = dem_like(4000)
    tol = 1e-3 * np.ptp(z)
    fit = fit_bspline_surface(xy, z, tol)
    check_fit(fit, xy, z, tol)
    assert fit.rounds > 1
    # knots are not uniform: they went where the error was
    assert np.ptp(np.diff(np.unique(fit.tx))) > 0
    # a cap that cannot reach tol says how far it got
    with pytest.raises(ValueError, match=r"still [0-9.e+-]+ .*of the relief.*max_knots"):
        fit_bspline_surface(xy, z, tol, max_knots=12)


@pytest.mark.extras  # matplotlib's sample data
def test_bspline_surface_on_real_dem():
    cbook = pytest.importorskip("matplotlib.cbook")
    dem = cbook.get_sample_data("topobathy.npz")
    if not hasattr(dem, "files"):  # matplotlib < 3.8 gives the open file
        dem = np.load(dem)
    topo = np.asarray(dem["topo"], float)
    lon, lat = np.asarray(dem["longitude"], float), np.asarray(dem["latitude"], float)
    X, Y = np.meshgrid(lon, lat)
    pick = np.random.default_rng(0).choice(topo.size, 5000, replace=False)
    xy = np.column_stack([X.ravel()[pick], Y.ravel()[pick]])
    z = topo.ravel()[pick]
    tol = 1e-3 * np.ptp(z)
    fit = fit_bspline_surface(xy, z, tol)
    check_fit(fit, xy, z, tol)


def test_bspline_surface_of_a_function_follows_it_between_samples():
    xy = scattered(150, seed=3)
    tps = ThinPlateSpline(xy, franke(xy))
    fit = fit_bspline_surface(xy, tps(xy), 1e-3, bounds=(0, 1, 0, 1), function=tps)
    q = np.random.default_rng(9).random((3000, 2))
    assert np.abs(fit(q) - tps(q)).max() <= 2e-3  # checked at quarter points, not everywhere
    assert fit.deviation <= 1e-3


def test_bspline_surface_of_shepard_stops_in_bounded_work_naming_what_it_reached():
    """Shepard's interpolant (flat spots at its sites) converges slowly: a tight tol is
    refused after a few rounds (issue 31, items 3 and 7), with the deviation reached, and
    that deviation is a tol the fit then meets."""
    from geomspline.scattered import MAX_COEFFICIENTS, SurfaceToleranceError

    xy = scattered(100, seed=5)
    shepard = ShepardInterpolator(xy, franke(xy))
    rounds = []
    with pytest.raises(SurfaceToleranceError, match=r"still [0-9.e+-]+ .*raise tol to") as caught:
        fit_bspline_surface(xy, franke(xy), 1e-6, bounds=(0, 1, 0, 1), function=shepard,
                            progress=lambda r, knots, dev: rounds.append((r, knots, dev)))
    err = caught.value
    nx, ny = err.knots
    assert (nx + 2) * (ny + 2) <= MAX_COEFFICIENTS and len(rounds) <= 6
    assert [r for r, _, _ in rounds] == list(range(1, len(rounds) + 1)) and rounds[-1][2] == err.deviation
    assert err.deviation > err.tol == 1e-6
    fit = fit_bspline_surface(xy, franke(xy), 1.01 * err.deviation, bounds=(0, 1, 0, 1), function=shepard)
    assert fit.deviation <= 1.01 * err.deviation


def test_make_interpolator_picks_the_method_and_the_large_data_mode(monkeypatch):
    import geomspline.scattered as sc

    xy = np.random.default_rng(4).random((300, 2))
    xyz = np.column_stack([xy, franke(xy)])
    assert isinstance(sc.make_interpolator(xyz, "shepard", radius=0.2), ShepardInterpolator)
    tps = sc.make_interpolator(xyz, "tps", smoothing=0.0)
    assert isinstance(tps, ThinPlateSpline) and np.abs(tps(xy) - xyz[:, 2]).max() < 1e-10
    monkeypatch.setattr(sc, "LARGE_DATA", 200)  # above it: local TPS blended by a partition of unity
    pou = sc.make_interpolator(xyz)
    assert isinstance(pou, PartitionOfUnityTPS) and np.abs(pou(xy) - xyz[:, 2]).max() < 1e-10
    with pytest.raises(ValueError, match="unknown method 'rbf'"):
        sc.make_interpolator(xyz, "rbf")
    with pytest.raises(ValueError, match=r"shape \(N, 3\)"):
        sc.make_interpolator(xy)


def test_pu_pieces_on_the_sites_within_reach_sum_to_the_whole():
    """The mechanism of TiledSurface, numpy only: patches fitted in two pieces, each on
    the sites within its reach only, blend to the whole partition."""
    from geomspline.scattered.partition import OutOfReach
    from geomspline.scattered.quadtree import quadtree_leaves

    rng = np.random.default_rng(11)
    xy = rng.random((3000, 2))
    f = franke(xy)
    whole = PartitionOfUnityTPS(xy, f, leaf_size=16)
    layout = whole.layout()
    frame = PartitionOfUnityTPS.frame(layout)
    z = frame.quadtree_coordinates(xy)
    leaves = quadtree_leaves(frame.cells(z), frame._mx, frame._my, frame.leaf_size, frame.border_leaf_size)
    cz, _, Rf, _, _ = frame.patch_geometry(leaves)
    left = cz[:, 0] < frame._zmax[0] / 2
    pieces = []
    for ids in (np.flatnonzero(left), np.flatnonzero(~left)):
        x0, x1 = (cz[ids, 0] - 2 * Rf[ids]).min(), (cz[ids, 0] + 2 * Rf[ids]).max()
        near = (z[:, 0] >= x0) & (z[:, 0] <= x1)
        assert near.sum() < 0.8 * len(xy)
        reach = (-np.inf if x0 <= 0 else x0, np.inf if x1 >= frame._zmax[0] else x1, -np.inf, np.inf)
        pieces.append(PartitionOfUnityTPS.piece(layout, leaves, ids, xy[near], f[near], reach))
    q = rng.random((2000, 2)) * 1.2 - 0.1
    (n1, d1), (n2, d2) = (p.accumulate(q) for p in pieces)
    assert np.abs((n1 + n2) / (d1 + d2) - whole(q)).max() < 1e-13
    ids = np.flatnonzero(left)
    with pytest.raises(OutOfReach, match=r"^patch \d+ needs the sites within"):  # a reach too short
        PartitionOfUnityTPS.piece(layout, leaves, ids, xy, f, (-np.inf, cz[ids, 0].max(), -np.inf, np.inf))


def test_quadtree_from_sparse_chunk_counts_is_the_whole_quadtree():
    """TiledSurface's counting, numpy only: each chunk's sparse counts (occupied_cells),
    summed (merge_counts), build the same leaves as one array of all the sites."""
    from geomspline.scattered.quadtree import cell_codes, merge_counts, occupied_cells, quadtree_leaves, sparse_count
    from geomspline.scattered.tps import normalisation

    rng = np.random.default_rng(12)
    xy = np.vstack([rng.random((4000, 2)) * [2.0, 1.0], 0.7 + 1e-5 * rng.random((500, 2))])  # a tight cluster
    shift, scale = normalisation(xy)
    u = (xy - shift) / scale
    frame = PartitionOfUnityTPS.frame(dict(smoothing=0.0, leaf_size=16, overlap=1.5, margin=1.6, min_points=24,
                                           n=len(xy), shift=shift, scale=scale, umin=u.min(axis=0), umax=u.max(axis=0)))
    ic = frame.cells(frame.quadtree_coordinates(xy))
    codes = [cell_codes(ic[a:a + 700], frame._my) for a in range(0, len(xy), 700)]

    def counts(prefixes, shift):
        return merge_counts(*(occupied_cells(c, prefixes, shift) for c in codes))

    whole = quadtree_leaves(ic, frame._mx, frame._my, 16, 4)
    sparse = quadtree_leaves(None, frame._mx, frame._my, 16, 4, count=lambda s, w: sparse_count(s, w, counts))
    assert whole[0].max() > 12 and all(np.array_equal(a, b) for a, b in zip(whole, sparse))
