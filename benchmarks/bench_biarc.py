"""biarc_interpolate on 1e6 points beside scipy's CubicSpline (an O(n) tridiagonal fit)."""

import numpy as np
from scipy.interpolate import CubicSpline

from benchmarks.timing import best_of
from geomspline import biarc_interpolate


def run(n=1_000_000):
    t = np.linspace(0.0, 40.0 * np.pi, n)
    pts = np.c_[(1 + 0.1 * t) * np.cos(t), (1 + 0.1 * t) * np.sin(t)]
    ours = best_of(lambda: biarc_interpolate(pts).end_points)
    base = best_of(lambda: CubicSpline(t, pts))
    return [dict(workload=f"biarc_interpolate, {n:.0e} points vs CubicSpline", ours_s=ours,
                 baseline_s=base, ratio=ours / base, target="<= 5x")]


if __name__ == "__main__":
    for row in run():
        print(f"{row['workload']}: ours {row['ours_s']:.3f} s, baseline {row['baseline_s']:.3f} s, "
              f"ratio {row['ratio']:.2f} (target {row['target']})")
