"""Arc spline of 10,000 segments -> build123d Wire, against Wire.make_polygon of 10,000 vertices."""

import gc
import time

import numpy as np

TARGET = 1.5


def _best_of(fns, repeat=7):
    """Best time of each function, runs interleaved so that machine load hits both alike."""
    best = [np.inf] * len(fns)
    for _ in range(repeat):
        for i, fn in enumerate(fns):
            gc.collect()
            gc.disable()
            t0 = time.perf_counter()
            fn()
            best[i] = min(best[i], time.perf_counter() - t0)
            gc.enable()
    return best


def run():
    from build123d import Wire

    from geomspline import biarc_interpolate
    from geomspline.cad.build123d import arc_spline_wire

    t = np.linspace(0.0, 2 * np.pi, 5001)[:-1]
    points = np.column_stack([(3 + np.cos(7 * t)) * np.cos(t), (3 + np.cos(7 * t)) * np.sin(t)])
    spline = biarc_interpolate(points, closed=True)  # 10,000 arcs
    vertices = [tuple(p) for p in spline.sample(len(spline) + 1)[:-1].tolist()]
    ours, baseline = _best_of([lambda: arc_spline_wire(spline), lambda: Wire.make_polygon(vertices, close=True)])
    return [{
        "workload": f"arc spline ({len(spline)} segments) -> Wire vs Wire.make_polygon ({len(vertices)} vertices)",
        "ours_s": ours,
        "baseline_s": baseline,
        "ratio": ours / baseline,
        "target": f"<= {TARGET}x",
    }]


if __name__ == "__main__":
    for row in run():
        print(f"{row['workload']}: ours {row['ours_s']:.4f} s, build123d {row['baseline_s']:.4f} s, "
              f"ratio {row['ratio']:.2f} (target {row['target']})")
