"""approximate_arcs beside what a user would pick instead, and its scaling.

* FreeCAD's Part.BSplineCurve.toBiArcs(tol): same points, same tolerance (1e-3 of the
  extent).  FreeCAD gets the B-spline that interpolates the points and is timed on
  toBiArcs alone; it runs in `freecadcmd` in a subprocess when that is installed.  Its
  error is measured here by sampling its arcs (toBiArcs checks only two parameters per
  biarc), ours is certified exactly and checked the same way.  Target (small inputs):
  within max(30 x toBiArcs, 0.05 s), and no more segments.
* A greedy ArcWelder-style fitter (each arc through the first, middle and last point of
  the longest run whose points stay within tol): not G1, so its tangent jumps are
  reported; on sampled line-and-arc drawings beside the drawing's own segment count,
  and on DejaVu glyph contours (matplotlib's TextPath).
* The measured NACA 0012 of the examples, raw and faired, at tolerances down to 0.4 x its
  noise (``tight_rows``), against the small-input budget of 0.05 s.
* Scaling, 1e3 ... 1e6 points of a noisy closed contour: time over one
  ``biarc_interpolate`` of the same points (1e5: <= 50x, 1e6: <= 30x), and peak memory,
  each size in a child process under ``ulimit -v``.
"""

import json
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from benchmarks.freecad_job import run_in_freecad

from geomspline import ArcSpline, count_inflections
from geomspline.approximate import approximate_arcs

FREECAD_SCRIPT = r"""
import json, os, time
import FreeCAD, Part
out = []
for w in json.load(open(os.environ["GEOMSPLINE_BENCH_IN"])):
    curve = Part.BSplineCurve()
    curve.interpolate([FreeCAD.Vector(x, y, 0) for x, y in w["points"]], PeriodicFlag=w["closed"])
    best = float("inf")
    for _ in range(3):
        t = time.perf_counter()
        arcs = curve.toBiArcs(w["tol"])
        best = min(best, time.perf_counter() - t)
    rows = []
    for a in arcs:  # intrinsic form: start, tangent, signed curvature, length
        t = a.tangent(a.FirstParameter)[0]
        k = (1.0 / a.Radius) * (1 if a.Axis.z > 0 else -1) if hasattr(a, "Radius") else 0.0
        rows.append((a.StartPoint.x, a.StartPoint.y, t.x, t.y, k, a.length()))
    out.append(dict(count=len(arcs), seconds=best, arcs=rows))
json.dump(out, open(os.environ["GEOMSPLINE_BENCH_OUT"], "w"))
"""


def workloads(n=1500):
    """The issue's small inputs and the earlier 1500-point curves: (name, points, closed)."""
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    u = np.linspace(0, 6 * np.pi, n)
    s = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    yield "closed curve r = 1 + 0.3 cos 2t (3:1), 400 points", np.c_[3 * np.cos(s), np.sin(s) + 0.3 * np.cos(2 * s)], True
    for e in (0.6, 0.9):
        r = 1 + e * np.cos(t)
        yield f"limacon r = 1 + {e} cos t, {n} points, closed", np.c_[r * np.cos(t), r * np.sin(t)], True
    yield f"ellipse 2:1, {n} points, closed", np.c_[2 * np.cos(t), np.sin(t)], True
    yield f"spiral r = 1 + 0.2 u, 3 turns, {n} points, open", np.c_[(1 + 0.2 * u) * np.cos(u),
                                                                     (1 + 0.2 * u) * np.sin(u)], False
    v = np.linspace(0, 6 * np.pi, 2000)
    yield "spiral r = 1 + 0.2 u, 3 turns, 2000 points, open", np.c_[(1 + 0.2 * v) * np.cos(v),
                                                                     (1 + 0.2 * v) * np.sin(v)], False
    b = np.linspace(0, np.pi, 90)
    x = 0.5 * (1 - np.cos(b))
    y = 0.6 * (0.2969 * np.sqrt(x) - 0.126 * x - 0.3516 * x ** 2 + 0.2843 * x ** 3 - 0.1036 * x ** 4)
    yield "NACA 0012, 179 points (cosine spacing), open", np.vstack([np.c_[x[::-1], y[::-1]], np.c_[x[1:], -y[1:]]]), False
    rng = np.random.default_rng(7)  # a scanned contour: noise up to tol / 3 (tol = 4e-3)
    angle = rng.uniform(0, 2 * np.pi, n)
    noise = 4e-3 / 3 * np.sqrt(rng.uniform(0, 1, n))[:, None] * np.c_[np.cos(angle), np.sin(angle)]
    yield f"ellipse 2:1 with noise up to tol/3, {n} points, closed", np.c_[2 * np.cos(t), np.sin(t)] + noise, True
    w = np.linspace(0, 2 * np.pi, 2000, endpoint=False)  # a wavy scanned contour: noise up to tol / 4
    r = 1 + 0.1 * np.cos(3 * w) + 0.05 * np.sin(7 * w)
    wavy = np.c_[50 * r * np.cos(w), 30 * r * np.sin(w)]
    noise = 1e-3 * np.ptp(wavy, axis=0).max() / 4 * np.random.default_rng(0).uniform(-1, 1, (2000, 2))
    yield "wavy contour with noise up to tol/4, 2000 points, closed", wavy + noise, True


def polyline_distance(y, q, k=16):
    """Exact distance from points y to the polyline q: the k edges of nearest
    midpoints, and all edges where those might not hold the nearest one."""
    a, d = q[:-1], np.diff(q, axis=0)
    half = 0.5 * np.linalg.norm(d, axis=1).max()
    near, idx = cKDTree(a + 0.5 * d).query(y, k=min(k, len(a)))
    near, idx = near.reshape(len(y), -1), idx.reshape(len(y), -1)

    def dist(y, a, d):
        w = y - a
        t = np.clip((w * d).sum(-1) / (d * d).sum(-1), 0, 1)
        return np.linalg.norm(w - t[..., None] * d, axis=-1).min(axis=1)

    out = dist(y[:, None], a[idx], d[idx])
    for r in np.flatnonzero(near[:, -1] - half < out):
        out[r] = dist(y[r:r + 1, None], a[None], d[None])[0]
    return out


def deviation(spline, points, closed, tol):
    """Two-sided distance between a spline and the polyline: the spline sampled finely
    against the exact polyline, the polyline sampled against the exact spline."""
    q = np.vstack([points, points[:1]]) if closed else points
    f = np.linspace(0, 1, 8, endpoint=False)
    dense = (q[:-1, None, :] + f[None, :, None] * np.diff(q, axis=0)[:, None, :]).reshape(-1, 2)
    return max(polyline_distance(spline.sample(tol=1e-4 * tol), q).max(), spline.distance_to(dense).max())


def freecad(jobs):
    """toBiArcs results for the jobs, or None when freecadcmd is not installed."""
    return run_in_freecad(FREECAD_SCRIPT, jobs)


def best_of(fn, repeat=3):  # noqa: D103  (returns the result too, unlike timing.best_of)
    times, result = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t)
    return min(times), result


def welder(p, tol, closed):
    """Greedy arc fitting (ArcWelder-style): (segments, largest tangent jump in degrees)."""
    q = np.vstack([p, p[:1]]) if closed else p

    def circle_fits(i, j):
        a, b, c = q[i], q[(i + j) // 2], q[j]
        d = 2 * ((a[0] - c[0]) * (b[1] - c[1]) - (b[0] - c[0]) * (a[1] - c[1]))
        x = q[i:j + 1]
        if abs(d) < 1e-15:
            u = (c - a) / max(np.hypot(*(c - a)), 1e-300)
            return np.abs((x - a) @ np.array([-u[1], u[0]])).max() <= tol, None
        aa, bb, cc = (a * a).sum(), (b * b).sum(), (c * c).sum()
        ux = (aa * (b[1] - c[1]) + bb * (c[1] - a[1]) + cc * (a[1] - b[1])) / d
        uy = (aa * (c[0] - b[0]) + bb * (a[0] - c[0]) + cc * (b[0] - a[0])) / d
        centre = np.array([ux, uy])
        return np.abs(np.hypot(*(x - centre).T) - np.hypot(*(a - centre))).max() <= tol, centre

    i, tangents = 0, []
    while i < len(q) - 1:
        j = i + 1
        while j + 1 < len(q) and circle_fits(i, j + 1)[0]:
            j += 1
        _, centre = circle_fits(i, j)
        mid = q[(i + j) // 2]
        for at, towards in ((q[i], mid - q[i]), (q[j], q[j] - mid)):  # tangents of travel at both ends
            if centre is None:
                t = (q[j] - q[i]) / np.hypot(*(q[j] - q[i]))
            else:
                r = at - centre
                t = np.array([-r[1], r[0]]) / np.hypot(*r)
                t = t if np.dot(t, towards) >= 0 else -t
            tangents.append(t)
        i = j
    t = np.array(tangents)
    ends, starts = t[1:-1:2], t[2::2]
    jump = np.degrees(np.arccos(np.clip((ends * starts).sum(1), -1, 1))).max(initial=0.0)
    return len(t) // 2, jump


def drawing_inputs(tol=3e-3):
    """The tests' line-and-arc drawings sampled at 0.02, clean and with noise tol/4:
    (name, noise over tol, points, closed, the drawing's segment count)."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    from drawings import NAMES, sample
    for name in NAMES:
        for noise in (0.0, 0.25):
            p, closed, _, m = sample(name, spacing=0.02, noise=noise * tol, seed=1)
            yield name, noise, p, closed, m


def drawing_rows(tol=3e-3):
    rows = []
    for name, noise, p, closed, m in drawing_inputs(tol):
        ours_s, s = best_of(lambda: approximate_arcs(p, tol, closed=closed), repeat=1)
        base_s, (count, jump) = best_of(lambda: welder(p, tol, closed), repeat=1)
        rows.append(dict(workload=f"drawing {name}, {len(p)} points, noise {noise} tol, tol {tol}",
                         ours_s=ours_s, baseline_s=base_s, ratio=ours_s / base_s,
                         target="the drawing's segment count (greedy welder: more, with tangent jumps)",
                         drawing_segments=m, ours_segments=len(s), ours_lines=int((s.curvatures == 0).sum()),
                         welder_segments=count, welder_tangent_jump_deg=round(jump, 2)))
    return rows


def scan_contour(n, tol=0.01):
    """The scaling rows' noisy closed contour of n points (noise up to tol/4)."""
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    r = 1 + 0.1 * np.cos(3 * t) + 0.05 * np.sin(7 * t)
    return np.c_[50 * r * np.cos(t), 30 * r * np.sin(t)] + np.random.default_rng(0).uniform(-1, 1, (n, 2)) * tol / 4


SCALING = r"""
import json, resource, sys, time
sys.path.insert(0, sys.argv[2])
from benchmarks.bench_approximate import scan_contour
from geomspline import biarc_interpolate
from geomspline.approximate import approximate_arcs
n, tol = int(sys.argv[1]), 0.01
p = scan_contour(n, tol)
a = time.perf_counter(); biarc_interpolate(p, closed=True); b = time.perf_counter() - a
a = time.perf_counter(); s = approximate_arcs(p, tol, closed=True); o = time.perf_counter() - a
print(json.dumps(dict(ours=o, biarc=b, segments=len(s), peak_gib=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20)))
"""


def scaling_rows(sizes=(1000, 10000, 100000, 1000000)):
    rows = []
    for n in sizes:
        cmd = f"ulimit -v {16 * 2**20}; exec {sys.executable} -c '{SCALING}' {n} {Path(__file__).resolve().parents[1]}"
        out = subprocess.run(["bash", "-c", cmd], capture_output=True, text=True, timeout=1800)
        if out.returncode:
            rows.append(dict(workload=f"scaling, {n} points: failed ({out.stderr.strip().splitlines()[-1]})"))
            continue
        r = json.loads(out.stdout)
        rows.append(dict(workload=f"scaling, noisy closed contour, {n} points, tol 0.01 (noise tol/4), "
                                  "vs one biarc_interpolate",
                         ours_s=r["ours"], baseline_s=r["biarc"], ratio=r["ours"] / r["biarc"],
                         target={100000: "<= 50x", 1000000: "<= 30x"}.get(n, ""),
                         segments=r["segments"], peak_gib=round(r["peak_gib"], 2)))
    return rows


def run():
    return freecad_rows() + drawing_rows() + glyph_rows() + bitmap_rows() + tight_rows() + scaling_rows()


def tight_rows(tols=(0.1, 0.05, 0.02)):
    """The issue's "time explodes when tol is small against the noise": the bundled
    measured NACA 0012 (139 points, noise sigma 0.05 mm), raw and faired within 0.15 mm
    as the demo does, at tolerances down to 0.4 sigma; against the small-input budget
    (0.05 s: toBiArcs takes well under a millisecond here)."""
    rows = []
    for label, p in tight_inputs():
        for tol in tols:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                ours_s, s = best_of(lambda: approximate_arcs(p, tol, closed=False), repeat=1)
            rows.append(dict(workload=f"measured NACA 0012, 139 points (noise sigma 0.05), {label}, tol {tol} (baseline: the 0.05 s budget)",
                             ours_s=ours_s, baseline_s=0.05, ratio=ours_s / 0.05, target="<= 1x",
                             ours_segments=len(s), corners_added=len(s.added_corners),
                             ours_deviation_over_tol=s.max_deviation / tol))
    return rows


def tight_inputs():
    """The bundled measured NACA 0012 faired within 0.15 mm as the demo does, and raw:
    (label, points)."""
    from geomspline.fairing import fair_points
    from geomspline.formats import read_points
    raw = read_points(Path(__file__).resolve().parents[1] / "geomspline" / "examples" / "naca0012_noisy.csv")
    return (("faired within 0.15", fair_points(raw, 0.15, closed=False).points), ("raw", raw))


def freecad_rows():
    cases = list(workloads())
    jobs = []
    for _, p, closed in cases:
        tol = 1e-3 * float(np.ptp(p, axis=0).max())
        jobs.append(dict(points=p.tolist(), closed=closed, tol=tol))
    theirs = freecad(jobs)
    rows = []
    for c, ((name, p, closed), job) in enumerate(zip(cases, jobs)):
        tol = job["tol"]
        ours_s, s = best_of(lambda: approximate_arcs(p, tol, closed=closed))
        row = dict(workload=f"{name}, tol 1e-3 of extent (ratio: ours / max(30 x toBiArcs, 0.05 s))",
                   ours_s=ours_s, baseline_s=None, ratio=None,
                   target="<= 1x", ours_segments=len(s), ours_deviation_over_tol=s.max_deviation / tol,
                   ours_checked_over_tol=deviation(s, p, closed, tol) / tol,
                   ours_sign_changes=s.inflections, data_inflections=count_inflections(p, closed=closed),
                   baseline_segments=None, baseline_deviation_over_tol=None)
        if theirs is not None:
            fc = theirs[c]
            arcs = np.array(fc["arcs"])
            spline = ArcSpline(arcs[:, :2], arcs[:, 2:4], arcs[:, 4], arcs[:, 5])
            row.update(baseline_s=fc["seconds"], ratio=ours_s / max(30 * fc["seconds"], 0.05),
                       baseline_segments=fc["count"], fewer_segments=len(s) <= fc["count"],
                       baseline_deviation_over_tol=deviation(spline, p, closed, tol) / tol)
        rows.append(row)
    return rows


def glyph_contours():
    """(family, char, points) of the closed contours of four DejaVu glyphs, 100 units high."""
    from matplotlib.font_manager import FontProperties
    from matplotlib.textpath import TextPath
    for family, char in (("DejaVu Sans", "S"), ("DejaVu Sans", "g"), ("DejaVu Sans", "@"), ("DejaVu Serif", "&")):
        path = TextPath((0, 0), char, size=100, prop=FontProperties(family=family))
        for c in path.to_polygons(closed_only=True):
            if len(c) > 4:
                yield family, char, c[:-1]


def glyph_rows(tol=0.5):
    """DejaVu glyph contours (matplotlib's TextPath, 100 units high) beside the greedy
    welder: segments, corners added, time."""
    rows = []
    for family, char, p in glyph_contours():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ours_s, s = best_of(lambda: approximate_arcs(p, tol, closed=True), repeat=1)
        base_s, (count, jump) = best_of(lambda: welder(p, tol, True), repeat=1)
        rows.append(dict(workload=f"glyph {family} {char!r} contour, {len(p)} points, tol {tol}",
                         ours_s=ours_s, baseline_s=base_s, ratio=ours_s / base_s,
                         target="a chain always, G1 off its corners", ours_segments=len(s),
                         corners=len(s.corners), corners_added=len(s.added_corners),
                         welder_segments=count, welder_tangent_jump_deg=round(jump, 2)))
    return rows


def bitmap_outlines():
    """(name, points, closed) of the longest outline of three scikit-image photographs."""
    from skimage import data, measure
    for name in ("camera", "horse", "coins"):
        img = getattr(data, name)().astype(float)
        c = max(measure.find_contours(img, 0.5 if name == "horse" else img.mean()), key=len)
        closed = bool(np.allclose(c[0], c[-1]))
        yield name, (c[:-1] if closed else c), closed


def bitmap_rows():
    """The longest outlines of scikit-image's sample photographs (find_contours: pixel
    staircases) at 0.5 and 1 px beside the greedy welder."""
    rows = []
    for name, p, closed in bitmap_outlines():
        for tol in (0.5, 1.0):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                ours_s, s = best_of(lambda: approximate_arcs(p, tol, closed=closed), repeat=1)
            base_s, (count, jump) = best_of(lambda: welder(p, tol, closed), repeat=1)
            rows.append(dict(workload=f"skimage {name!r} outline, {len(p)} points, {'closed' if closed else 'open'}, "
                                      f"tol {tol} px", ours_s=ours_s, baseline_s=base_s, ratio=ours_s / base_s,
                             target="a chain always, G1 off its corners", ours_segments=len(s),
                             corners=len(s.corners), corners_added=len(s.added_corners),
                             welder_segments=count, welder_tangent_jump_deg=round(jump, 2)))
    return rows


if __name__ == "__main__":
    for row in drawing_rows() + glyph_rows() + bitmap_rows() + tight_rows() + scaling_rows():
        print(row)
    for row in freecad_rows():
        base = "FreeCAD not installed" if row["baseline_s"] is None else (
            f"toBiArcs {row['baseline_segments']} arcs (error {row['baseline_deviation_over_tol']:.3f} tol) "
            f"in {row['baseline_s'] * 1e3:.2f} ms, time ratio {row['ratio']:.0f}")
        print(f"{row['workload']}: ours {row['ours_segments']} segments, {row['ours_sign_changes']} curvature "
              f"sign changes (data polygon {row['data_inflections']}) (certified "
              f"{row['ours_deviation_over_tol']:.3f} tol, checked {row['ours_checked_over_tol']:.3f}) "
              f"in {row['ours_s']:.3f} s; {base}; "
              f"target: {row['target']}")
