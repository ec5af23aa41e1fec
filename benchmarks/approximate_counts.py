"""Issue 27's result census: what `approximate_arcs` returns, not how fast.

    python -m benchmarks.approximate_counts            # the 37 fast workloads, ~10 s
    python -m benchmarks.approximate_counts bitmaps J  # the photographs, points x (1 + J 2^-50)

One line per workload (segments, added corners, certified deviation over tol, a hash of the
result), then the totals and one hash of them all.  A change that keeps every hash is a pure
speedup; otherwise no count of the fast workloads may grow.  The photographs' counts move
chaotically with the last bit of the input (J = 0..4 move the sums by ~1.5 %): judge them on
the mean over J = 0..4.
"""

import hashlib
import sys
import warnings

import numpy as np

from benchmarks import bench_approximate as B
from geomspline.approximate import approximate_arcs


def fast_cases():
    """(name, points, closed, tol) of the fast workloads of bench_approximate."""
    for name, p, closed in B.workloads():
        yield name, p, closed, 1e-3 * float(np.ptp(p, axis=0).max())
    for name, noise, p, closed, _ in B.drawing_inputs():
        yield f"drawing {name} noise {noise}", p, closed, 3e-3
    for i, (family, char, p) in enumerate(B.glyph_contours()):
        yield f"glyph {family} {char} {i}", p, True, 0.5
    for n in (1000, 2000, 10000):
        yield f"scan contour {n}", B.scan_contour(n), True, 0.01
    for label, p in B.tight_inputs():
        for tol in (0.1, 0.05, 0.02):
            yield f"NACA {label} tol {tol}", p, False, tol


def bitmap_cases(jitter=0):
    """(name, points, closed, tol) of the photographs' outlines at 0.5 and 1 px."""
    for name, p, closed in B.bitmap_outlines():
        for tol in (0.5, 1.0):
            yield f"bitmap {name} {tol}", p * (1 + jitter * 2.0 ** -50), closed, tol


def digest(s):
    """A short hash of a spline's rows and corners (rounded to 1e-9)."""
    h = hashlib.sha1()
    for a in (s.start_points, s.start_tangents, s.curvatures, s.lengths):
        h.update(np.round(np.asarray(a, float), 9).tobytes())
    h.update(np.asarray(s.corners, int).tobytes())
    return h.hexdigest()[:10]


def main(argv):
    cases = bitmap_cases(int(argv[1]) if len(argv) > 1 else 0) if argv[:1] == ["bitmaps"] else fast_cases()
    total, segments, added = hashlib.sha1(), 0, 0
    for name, p, closed, tol in cases:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            s = approximate_arcs(p, tol, closed=closed)
        d = digest(s)
        total.update(d.encode())
        segments += len(s)
        added += len(s.added_corners)
        print(f"{name[:48]:48s} segments {len(s):4d} added {len(s.added_corners):3d} "
              f"deviation/tol {s.max_deviation / tol:.3f} {d}", flush=True)
    print(f"total segments {segments} added {added} hash {total.hexdigest()[:12]}")


if __name__ == "__main__":
    main(sys.argv[1:])
