"""One fairing iteration (Algorithm 6.2.1) on 1e5 noisy points beside one biarc_interpolate.

The iteration cost is (time of k + 5 iterations - time of k iterations) / 5, so set-up,
the final spline and inflection removal are left out; the removal and a full default
run are reported beside it for information.
"""

import numpy as np

from benchmarks.timing import best_of
from geomspline import biarc_interpolate
from geomspline.fairing import fair_points
from geomspline.inflections import remove_inflections


def noisy_curve(n, rng):
    """A closed flower-like curve (10 inflections) with noise of a third of the tolerance."""
    t = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    p = (1.0 + 0.3 * np.cos(5 * t))[:, None] * np.c_[3 * np.cos(t), np.sin(t)]
    tol = 1e-3 * np.ptp(p, axis=0).max()
    ang = rng.uniform(0, 2 * np.pi, n)
    r = tol / 3 * np.sqrt(rng.uniform(0, 1, n))
    return p + r[:, None] * np.c_[np.cos(ang), np.sin(ang)], tol


def run(n=100_000, extra=5):
    pts, tol = noisy_curve(n, np.random.default_rng(0))
    kw = dict(closed=True, remove_inflections=False)
    base = best_of(lambda: biarc_interpolate(pts, closed=True))
    few = best_of(lambda: fair_points(pts, tol, iterations=1, **kw))
    more = best_of(lambda: fair_points(pts, tol, iterations=1 + extra, **kw))
    one = (more - few) / extra
    removal = best_of(lambda: remove_inflections(pts, tol, closed=True))
    full = best_of(lambda: fair_points(pts, tol, closed=True), repeat=1)
    return [
        dict(workload=f"one fairing iteration, {n:.0e} points vs biarc_interpolate", ours_s=one,
             baseline_s=base, ratio=one / base, target="<= 3x"),
        dict(workload=f"remove_inflections, {n:.0e} points vs biarc_interpolate", ours_s=removal,
             baseline_s=base, ratio=removal / base, target="none (information)"),
        dict(workload=f"fair_points default (removal + 20..80 iterations), {n:.0e} points vs biarc_interpolate",
             ours_s=full, baseline_s=base, ratio=full / base, target="none (information)"),
    ]


if __name__ == "__main__":
    for row in run():
        print(f"{row['workload']}: ours {row['ours_s']:.3f} s, baseline {row['baseline_s']:.3f} s, "
              f"ratio {row['ratio']:.2f} (target {row['target']})")
