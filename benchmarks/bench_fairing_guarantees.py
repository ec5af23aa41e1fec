"""The curves of issue 28 ("fairing that holds on every curve a user brings").

* A noisy 100 x 40 ellipse (300 points, Gaussian noise 0.05 along the normals) at
  tolerances near the noise (tol = 2 and 3 x noise): spurious inflections left, with the
  noise estimated and given, over seeds 0-9, counted over the seeds where a convex answer
  within the discs is not ruled out (``no_convex_answer``: at tol = 2 x noise seeds 1 and
  4 have a point deeper than twice the radius inside the data's convex hull, so no convex
  polygon lies within the discs); and at loose tolerances (100, 1e9), where points once
  moved 40 mm and 5e8 mm: the largest move.
* The open, cosine-spaced upper surface of a NACA 0012 (chord 100, 240 points from the
  nose to the trailing edge, noise uniform in +-tol/3 along the normals): TV(k) /
  TV(k_true) of the default over seeds 0-4, beside the book's plain schedule with 500
  iterations.
* Dense noisy closed curves (a dimpled limacon, a 2:1 ellipse, a five-lobed flower; 500 to
  20,000 points, Gaussian noise sigma = 2e-3 in both coordinates, about 0.4-10 x below the
  spacing, tol = 3 sigma): "no inflection the data does not need".  With the noise cut
  at 0.95 tol the true curve lies within tol of every point, so the result must have no
  more sign changes of curvature than the clean curve; the lead's uncut draws of the
  limacon (2000 and 20,000 points) beside them for information.
* A dense noisy open half ellipse (100 x 30, ``half_ellipse``; 2000 to 100,000 points,
  Gaussian noise 0.01 in both coordinates, 6 to 0.13 x the spacing, tol 0.03, free
  ends), the noise cut at 0.95 tol (a convex answer exists: it must come out convex) and
  uncut at 20,000 points: inflections left, CPU time.

    python -m benchmarks --only fairing_guarantees
"""

import time
import warnings

import numpy as np
from scipy.spatial import ConvexHull

from geomspline.fairing import discrete_curvature, fair_points
from geomspline.core.turns import count_inflections, crossing_chords


def ellipse(seed, sigma=0.05, m=300):
    t = np.linspace(0, 2 * np.pi, m, endpoint=False)
    p = np.c_[50 * np.cos(t), 20 * np.sin(t)]
    normal = np.c_[20 * np.cos(t), 50 * np.sin(t)]
    normal /= np.hypot(*normal.T)[:, None]
    return p + np.random.default_rng(seed).normal(scale=sigma, size=m)[:, None] * normal


def no_convex_answer(q, radius):
    """Whether no convex closed polygon has its vertices within ``radius`` of the points
    ``q`` (each of its own): some point lies deeper than 2 x ``radius`` inside their convex
    hull.  (Such a polygon Q has every point within ``radius`` of it, so the hull lies in Q
    grown by ``radius``; Q's vertex q_k has a supporting direction u of Q, so the hull's
    support in u is at most u.q_k + radius <= u.p_k + 2 x radius: p_k lies within
    2 x ``radius`` of the hull's boundary.)  A necessary condition only: False does not
    say that a convex answer exists."""
    hull = ConvexHull(q)
    depth = -(q @ hull.equations[:, :2].T + hull.equations[:, 2:].T).max(axis=1)  # to the nearest edge's line
    return bool(depth.max() > 2 * radius)


def naca_upper(m=240, chord=100.0):
    """Cosine-spaced points of the NACA 0012 upper surface from the nose, their unit
    normals and the true curvature there (from the beta parametrisation, smooth at the
    nose; the trailing edge point left out)."""
    def f(beta):
        x = 0.5 * (1 - np.cos(beta))
        y = 0.6 * (0.2969 * np.sqrt(x) - 0.126 * x - 0.3516 * x**2 + 0.2843 * x**3 - 0.1036 * x**4)
        return chord * np.c_[x, y]

    beta = np.linspace(0, np.pi, m)
    b, h = np.clip(beta, 1e-4, np.pi - 1e-4), 1e-6
    d1 = (f(b + h) - f(b - h)) / (2 * h)
    d2 = (f(b + h) - 2 * f(b) + f(b - h)) / h**2
    k = (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.hypot(*d1.T) ** 3
    u = d1 / np.hypot(*d1.T)[:, None]
    return f(beta), np.c_[-u[:, 1], u[:, 0]], k


DENSE_SHAPES = {  # r(t) of the dense closed curves, or an ellipse's semi-axes
    "dimpled limacon": lambda t: 1.5 + 0.8 * np.cos(t) + 0.2 * np.cos(3 * t),
    "flower": lambda t: 1.5 + 0.25 * np.cos(5 * t),
    "ellipse 2:1": None,
}
DENSE_SIZES = {"dimpled limacon": (500, 2000, 5000, 20000), "flower": (500, 2000, 5000),
               "ellipse 2:1": (500, 2000, 5000)}


def dense_closed(shape, n, sigma=2e-3, cut=None, seed=1):
    """(noisy points, clean points) of a ``DENSE_SHAPES`` curve: ``n`` points at even
    angles, Gaussian noise ``sigma`` in both coordinates, each offset cut at length ``cut``."""
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    r = DENSE_SHAPES[shape]
    p = np.c_[1.6 * np.cos(t), 0.8 * np.sin(t)] if r is None else r(t)[:, None] * np.c_[np.cos(t), np.sin(t)]
    e = np.random.default_rng(seed).normal(scale=sigma, size=p.shape)
    if cut is not None:
        e *= np.minimum(1.0, cut / np.hypot(*e.T))[:, None]
    return p + e, p


def _dense_rows():
    sigma = 2e-3
    tol = 3 * sigma
    runs = [(shape, n, 0.95 * tol) for shape, sizes in DENSE_SIZES.items() for n in sizes]
    runs += [("dimpled limacon", n, None) for n in (2000, 20000)]
    out = []
    for shape, n, cut in runs:
        q, p = dense_closed(shape, n, sigma, cut)
        start = time.perf_counter()
        res = fair_points(q, tol, closed=True)
        seconds = time.perf_counter() - start
        clean = count_inflections(p, closed=True)
        out.append(dict(curve=f"{shape} {n}{'' if cut else ' uncut'}", cut=cut is not None, clean=clean,
                        before=res.inflections_before, after=res.inflections_after,
                        move=res.max_displacement / res.radius, crossings=len(crossing_chords(res.points, True)),
                        seconds=seconds))
    return out


def half_ellipse(n, sigma=0.01, cut=None, seed=1):
    """(noisy points, clean points) of the open half ellipse 50 cos t, 30 sin t, t in
    [0, pi] at ``n`` even steps of t: Gaussian noise ``sigma`` in both coordinates, each
    offset cut at length ``cut``."""
    t = np.linspace(0, np.pi, n)
    p = np.c_[50 * np.cos(t), 30 * np.sin(t)]
    e = np.random.default_rng(seed).normal(scale=sigma, size=p.shape)
    if cut is not None:
        e *= np.minimum(1.0, cut / np.hypot(*e.T))[:, None]
    return p + e, p


HALF_ELLIPSE_SIZES = (2000, 5000, 20000, 100000)


def _open_rows():
    sigma, tol = 0.01, 0.03
    runs = [(n, 0.95 * tol) for n in HALF_ELLIPSE_SIZES] + [(20000, None)]
    out = []
    for n, cut in runs:
        q, p = half_ellipse(n, sigma, cut)
        start = time.process_time()
        res = fair_points(q, tol)
        seconds = time.process_time() - start
        out.append(dict(curve=f"half ellipse {n}{'' if cut else ' uncut'}", cut=cut is not None,
                        clean=count_inflections(p), before=res.inflections_before, after=res.inflections_after,
                        move=res.max_displacement / res.radius, crossings=len(crossing_chords(res.points, False)),
                        seconds=seconds))
    return out


def _tv(k):
    return float(np.abs(np.diff(k)).sum())


def _dense_row(runs, workload, unit):
    """The row of ``_dense_rows`` / ``_open_rows``' runs: the share of the cut ones left with no
    more inflections than the clean curve, with every run's counts, crossings and time."""
    cut = [r for r in runs if r["cut"]]
    return dict(workload=workload, ours_s=sum(r["seconds"] for r in runs), baseline_s=None,
                ratio=float(np.mean([r["after"] <= r["clean"] for r in cut])), target=">= 1x",
                largest_move_over_radius=round(max(r["move"] for r in runs), 3),
                crossings_cut=sum(r["crossings"] for r in cut),
                curves="; ".join(f"{r['curve']}: {r['before']}->{r['after']} (clean {r['clean']}, "
                                 + (f"{r['crossings']} crossing chords, " if r["crossings"] else "")
                                 + f"{r['seconds']:.1f} {unit})" for r in runs))


def run():
    rows = []
    warnings.simplefilter("ignore", RuntimeWarning)
    for tol in (0.1, 0.15):
        start = time.perf_counter()
        left = {None: [], 0.05: []}
        ruled_out = {None: [], 0.05: []}
        for seed in range(10):
            q = ellipse(seed)
            for noise in left:
                res = fair_points(q, tol, closed=True, noise=noise)
                left[noise].append(res.inflections_after)
                ruled_out[noise].append(no_convex_answer(q, res.radius))
        est, known = np.array(left[None]), np.array(left[0.05])
        open_est, open_known = ~np.array(ruled_out[None]), ~np.array(ruled_out[0.05])
        rows.append(dict(workload=f"noisy ellipse, tol {tol:g} = {tol / 0.05:g} x noise, seeds 0-9: curves left "
                         "with no inflection where a convex answer is not ruled out, noise estimated",
                         ours_s=time.perf_counter() - start, baseline_s=None,
                         ratio=float(np.mean(est[open_est] == 0)), target=">= 1x",
                         convex_estimated=f"{(est[open_est] == 0).sum()}/{open_est.sum()}",
                         convex_known=f"{(known[open_known] == 0).sum()}/{open_known.sum()}",
                         no_convex_answer=[s for s in range(10) if not open_est[s]],
                         inflections_estimated=list(map(int, est)), inflections_known=list(map(int, known)),
                         known_never_more=bool((known <= est).all())))
    for tol in (100.0, 1e9):
        start = time.perf_counter()
        res = fair_points(ellipse(0), tol, closed=True)
        rows.append(dict(workload=f"noisy ellipse, tol {tol:g}: largest move over 6 x noise",
                         ours_s=time.perf_counter() - start, baseline_s=None,
                         ratio=res.max_displacement / (6 * res.noise), target="<= 1x",
                         inflections=f"{res.inflections_before}->{res.inflections_after}",
                         crossings=len(crossing_chords(res.points, True))))
    p, normal, k_true = naca_upper()
    for tol in (0.1, 0.3):
        start = time.perf_counter()
        ours, plain, kept = [], [], []
        for seed in range(5):
            q = p + np.random.default_rng(seed).uniform(-tol / 3, tol / 3, len(p))[:, None] * normal
            res = fair_points(q, tol)
            ours.append(_tv(discrete_curvature(res.points)[:-1]) / _tv(k_true[:-1]))
            kept.append(f"{res.method}:{count_inflections(res.points)}")
            book = fair_points(q, tol, iterations=500)
            plain.append(_tv(discrete_curvature(book.points)[:-1]) / _tv(k_true[:-1]))
        rows.append(dict(workload=f"NACA 0012 upper surface, cosine spacing, tol {tol:g} (noise +-tol/3): "
                         "TV(k) / TV(k_true) of the default, median over seeds 0-4",
                         ours_s=time.perf_counter() - start, baseline_s=None, ratio=float(np.median(ours)),
                         target="<= 1.15x", tv=[round(v, 2) for v in ours], kept=kept,
                         tv_plain_500=[round(v, 2) for v in plain]))
    rows.append(_dense_row(_dense_rows(), "dense noisy closed curves, 500-20,000 points, noise 2e-3 cut at 0.95 tol, "
                           "tol 3 x noise: share left with no more inflections than the clean curve", "s"))
    rows.append(_dense_row(_open_rows(), "dense noisy open half ellipse 100 x 30, 2000-100,000 points, noise 0.01 cut "
                           "at 0.95 tol, tol 0.03, free ends: share left with no more inflections than the clean curve "
                           "(0)", "s CPU"))
    return rows


if __name__ == "__main__":
    for row in run():
        print(row)
