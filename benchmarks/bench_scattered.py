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


def run():
    rows = []
    for bench in (bench_tps, bench_pu, bench_shepard):
        rows.extend(bench())
    return rows


if __name__ == "__main__":
    for row in run():
        extra = (f"ours {row['ours_s']:.3f} s, baseline {row['baseline_s']:.3f} s, "
                 if row.get("ours_s") is not None else "")
        print(f"{row['workload']}: {extra}ratio {row['ratio']:.2f} (target {row['target']})")
