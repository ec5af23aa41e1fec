"""Scattered-data surfaces (seed 6.5) beside scipy, in the same run.

* ThinPlateSpline fit, N = 4,000, vs RBFInterpolator(kernel="thin_plate_spline")
  (target <= 0.5x; the floor is one Cholesky of an N x N matrix, ~0.3x).
* Evaluating 40,000 points at N = 4,000 vs the same scipy interpolator (<= 0.33x).
* PartitionOfUnityTPS, N = 1e5, fit + a 200 x 200 grid on [0, 1]^2 vs
  RBFInterpolator(neighbors=50) fit + the same grid (< 1x), and the RMS errors on
  Franke's function of the two (ours must be equal or better: RMS ratio <= 1x).
* ShepardInterpolator with a radius, 1e6 data and 1e6 queries, vs the bare cKDTree
  work it needs: the two trees and the neighbour search (sparse_distance_matrix, the
  fastest cKDTree call that returns every pair within R), target <= 2x.  The usual
  query_ball_point (lists) is timed too, for reference.

* PartitionOfUnityTPS on hard distributions, N = 1e5 each (``hard_data``: a 1e-4 cluster
  plus 10 far sites, one line with 5 sites off it, clusters spanning 1e-9 .. 1e2, every
  site twice 1e-9 apart), each fitted in a child process under a 4 GiB address-space
  limit: fit time beside the same fit of uniform data in that child (target <= 3x), and
  the targets of issue 15 in the details: <= 10 s, <= 2 GiB peak, max residual at the
  data <= 1e-6 of their range.
* fit_bspline_surface on a real DEM (matplotlib's jacksboro_fault_dem.npz, 2e4 random
  pixels, tol 1e-3 of the relief), with the build of scipy's CloughTocher2DInterpolator
  on the same samples as a reference (a piecewise-cubic interpolant, not a B-spline
  surface; FITPACK's LSQBivariateSpline on our final knots ran for minutes at 1.4 GB).

Times are the best of a few repeats, ours and scipy's interleaved, so that a
loaded machine slows both alike.  (On a machine shared with other busy processes
OpenBLAS's multi-threaded dpotrf -- the floor of the TPS fit -- is erratic: single
calls were seen 10-20x slower than usual, while dgesv suffered less; the best of
five keeps one such spike from deciding the row.)
"""

import time

import numpy as np
from scipy.interpolate import RBFInterpolator
from scipy.spatial import cKDTree

from geomspline.scattered import PartitionOfUnityTPS, ShepardInterpolator, ThinPlateSpline, franke


def _time(fn):
    t = time.perf_counter()
    out = fn()
    return time.perf_counter() - t, out


def best_pair(ours, base, repeat=3):
    """Best times of two callables, run alternately."""
    to, tb = [], []
    ro = rb = None
    for _ in range(repeat):
        t, ro = _time(ours)
        to.append(t)
        t, rb = _time(base)
        tb.append(t)
    return min(to), min(tb), ro, rb


def _rms(a):
    return float(np.sqrt(np.mean(np.square(a))))


def bench_tps(n=4000, m=40_000, repeat=5):
    rng = np.random.default_rng(0)
    xy = rng.random((n, 2))
    f = franke(xy)
    q = rng.random((m, 2))
    fit_o, fit_b, tps, rbf = best_pair(
        lambda: ThinPlateSpline(xy, f),
        lambda: RBFInterpolator(xy, f, kernel="thin_plate_spline"), repeat)
    ev_o, ev_b, vo, vb = best_pair(lambda: tps(q), lambda: rbf(q), repeat)
    diff = float(np.abs(vo - vb).max() / np.abs(vb).max())
    return [
        dict(workload=f"ThinPlateSpline fit, N={n} vs RBFInterpolator TPS", ours_s=fit_o,
             baseline_s=fit_b, ratio=fit_o / fit_b, target="<= 0.5x"),
        dict(workload=f"ThinPlateSpline eval, {m} points at N={n} (max rel diff {diff:.1e})",
             ours_s=ev_o, baseline_s=ev_b, ratio=ev_o / ev_b, target="<= 0.33x"),
    ]


def bench_pu(n=100_000, grid=200, repeat=2):
    rng = np.random.default_rng(2)
    xy = rng.random((n, 2))
    f = franke(xy)
    g = np.linspace(0.0, 1.0, grid)
    X, Y = np.meshgrid(g, g)
    q = np.column_stack([X.ravel(), Y.ravel()])
    exact = franke(q)
    ours = lambda: PartitionOfUnityTPS(xy, f)(q)  # noqa: E731
    base = lambda: RBFInterpolator(xy, f, kernel="thin_plate_spline", neighbors=50)(q)  # noqa: E731
    to, tb, vo, vb = best_pair(ours, base, repeat)
    ro, rb = _rms(vo - exact), _rms(vb - exact)
    return [
        dict(workload=f"PartitionOfUnityTPS N={n:.0e} fit + {grid}x{grid} grid vs "
                      f"RBFInterpolator(neighbors=50)", ours_s=to, baseline_s=tb,
             ratio=to / tb, target="< 1x"),
        dict(workload=f"  its RMS error on Franke: ours {ro:.3g}, scipy {rb:.3g} (ratio)",
             ratio=ro / rb, target="<= 1x"),
    ]


def bench_shepard(n=1_000_000, m=1_000_000, repeat=2):
    rng = np.random.default_rng(3)
    xy = rng.random((n, 2))
    f = franke(xy)
    q = rng.random((m, 2))
    R = 0.0022  # ~15 sites per disc

    def ours():
        return ShepardInterpolator(xy, f, radius=R)(q)

    def bare():
        return cKDTree(xy).sparse_distance_matrix(cKDTree(q), R, output_type="ndarray")

    to, tb, v, pairs = best_pair(ours, bare, repeat)
    assert np.all(np.isfinite(v))
    t_lists, _ = _time(lambda: cKDTree(xy).query_ball_point(q, R, return_sorted=False))
    return [
        dict(workload=f"Shepard radius, {n:.0e} data, {m:.0e} queries ({len(pairs) / m:.1f} "
                      f"per query) vs bare cKDTree search", ours_s=to, baseline_s=tb,
             ratio=to / tb, target="<= 2x"),
        dict(workload="  same vs cKDTree build + query_ball_point (lists)", ours_s=to,
             baseline_s=t_lists, ratio=to / t_lists, target="<= 2x"),
    ]


def hard_data(kind, n, seed=0):
    """Distributions that broke the fits (issue 15): a 1e-4 cluster plus 10 far sites,
    one line with five sites off it, clusters spanning 1e-9 .. 1e2, every site twice
    1e-9 apart; values of smooth functions at the scale of each part."""
    rng = np.random.default_rng(seed)
    if kind == "clustered":
        xy = np.vstack([0.5 + 1e-4 * rng.random((n - 10, 2)), 1e2 * rng.random((10, 2))])
        f = np.r_[franke((xy[:-10] - 0.5) / 1e-4), franke(xy[-10:] / 1e2)]
    elif kind == "collinear":
        t = rng.random(n - 5)
        xy = np.vstack([np.column_stack([t, 0.3 * t + 0.1]), rng.random((5, 2))])
        f = np.sin(6 * xy[:, 0]) + xy[:, 1]
    elif kind == "multiscale":
        m = max(10, n // 200)
        sizes = 10.0 ** rng.uniform(-9, 2, m)
        which = rng.integers(0, m, n)
        local = rng.random((n, 2))
        xy = 1e3 * rng.random((m, 2))[which] + sizes[which, None] * local
        f = franke(local) + 0.1 * which
    elif kind == "duplicates":
        base = rng.random((n // 2, 2))
        xy = np.vstack([base, base + 1e-9 * rng.standard_normal(base.shape)])
        f = franke(xy)
    else:  # uniform
        xy = rng.random((n, 2))
        f = franke(xy)
    return xy, f


_CHILD = """
import json, resource, sys, time
import numpy as np
from benchmarks.bench_scattered import hard_data
from geomspline.scattered import PartitionOfUnityTPS
kind, n = sys.argv[1], int(sys.argv[2])
out = {}
for name in ("uniform", kind):
    xy, f = hard_data(name, n)
    t = time.perf_counter()
    pu = PartitionOfUnityTPS(xy, f)
    out[name] = time.perf_counter() - t
    out["residual"] = float(np.abs(pu(xy) - f).max() / np.ptp(f))
out["peak_gib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20
print(json.dumps(out))
"""


def bench_pu_hard(n=100_000, limit_gib=4):
    import json
    import resource
    import subprocess
    import sys
    from pathlib import Path

    root = str(Path(__file__).resolve().parent.parent)

    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (limit_gib << 30, limit_gib << 30))

    rows = []
    for kind in ("clustered", "collinear", "multiscale", "duplicates"):
        res = subprocess.run([sys.executable, "-c", _CHILD, kind, str(n)], capture_output=True, text=True,
                             cwd=root, preexec_fn=limit, timeout=900)
        if res.returncode != 0:
            why = (res.stderr.strip().splitlines() or [f"exit {res.returncode}"])[-1]
            rows.append(dict(workload=f"PartitionOfUnityTPS {kind} N={n:.0e}: failed ({why})"))
            continue
        r = json.loads(res.stdout)
        rows.append(dict(workload=f"PartitionOfUnityTPS {kind} N={n:.0e} vs uniform data",
                         ours_s=r[kind], baseline_s=r["uniform"], ratio=r[kind] / r["uniform"],
                         target="<= 3x", within_10s=r[kind] <= 10.0, peak_GiB=r["peak_gib"],
                         residual_of_range=r["residual"]))
    return rows


def bench_dem_surface(samples=20_000):
    from scipy.interpolate import CloughTocher2DInterpolator

    try:
        from matplotlib import cbook
    except ImportError:
        return [dict(workload="fit_bspline_surface on a DEM: matplotlib missing (no sample DEM)")]
    from geomspline.scattered import fit_bspline_surface

    dem = cbook.get_sample_data("jacksboro_fault_dem.npz")
    if not hasattr(dem, "files"):  # matplotlib < 3.8 gives the open file
        dem = np.load(dem)
    z_all = np.asarray(dem["elevation"], float)
    ny, nx = z_all.shape
    pick = np.random.default_rng(0).choice(z_all.size, samples, replace=False)
    xy = np.column_stack([(pick % nx) * 30.0, (pick // nx) * 30.0])  # 30 m pixels
    z = z_all.ravel()[pick]
    tol = 1e-3 * np.ptp(z)
    t, fit = _time(lambda: fit_bspline_surface(xy, z, tol))

    tb, ref = _time(lambda: CloughTocher2DInterpolator(xy, z))
    return [dict(workload=f"fit_bspline_surface, real DEM, {samples} samples, tol 1e-3 of "
                          f"{np.ptp(z):.0f} m relief vs CloughTocher2DInterpolator build (reference)",
                 ours_s=t, baseline_s=tb, ratio=t / tb, target="", deviation=fit.deviation, tol=tol,
                 coefficients=f"{len(fit.tx) - 4}x{len(fit.ty) - 4}", rounds=fit.rounds)]


def run():
    rows = []
    for bench in (bench_tps, bench_pu, bench_shepard, bench_pu_hard, bench_dem_surface):
        rows.extend(bench())
    return rows


if __name__ == "__main__":
    for row in run():
        extra = (f"ours {row['ours_s']:.3f} s, baseline {row['baseline_s']:.3f} s, "
                 if row.get("ours_s") is not None else "")
        ratio = f"ratio {row['ratio']:.2f} (target {row['target']})" if row.get("ratio") is not None else ""
        rest = {k: v for k, v in row.items() if k not in ("workload", "ours_s", "baseline_s", "ratio", "target")}
        print(f"{row['workload']}: {extra}{ratio} {rest if rest else ''}")
