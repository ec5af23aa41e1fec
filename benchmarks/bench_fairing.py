"""Fairing (Algorithm 6.2.1) beside scipy's smoothing splines, and its speed.

Fairness is measured at the points, on the discrete curvature (6.2.1) of the faired points
and on the exact curvature of each smoothing spline at its data parameters, against the
true curvature of the noise-free curve there: TV(k) / TV(k_true) (total variation, 1 for
the true curve) and the curvature error RMS(k - k_true) / RMS(k_true).  The baselines get
the same largest displacement as ours: ``splprep`` (parametric, its smoothing factor
bisected) and ``make_smoothing_spline`` per coordinate over chord length (scipy >= 1.10,
its lam bisected; closed curves wrapped by a third on either side).  ``splprep`` is also
run at largest displacement ``tol`` (as a user would set it).

The family: open and closed, convex and inflected, curvature varying up to 100-fold,
uniform and 0.2-1.8x uneven spacing in arc length, 100 points, tol = 0.003 x the extent,
noise uniform in a disc of radius tol / 3.  A wider test beside it: 200 random curves with
dimples (``dimpled_curve``), where the family's limacon is one of many.

    python -m benchmarks --only fairing
"""

import time
import warnings

import numpy as np
from scipy import interpolate

from benchmarks.bench_fairing_guarantees import half_ellipse
from benchmarks.timing import best_of, best_times
from geomspline import biarc_interpolate, optimal_tangents
from geomspline.fairing import discrete_curvature, fair_points
from geomspline.inflections import count_inflections, remove_inflections


def _polar(r):
    return lambda t: r(t)[:, None] * np.c_[np.cos(t), np.sin(t)]


# name: (curve of t, t range, closed, true number of inflections)
FAMILY = {
    "arc": (lambda t: np.c_[2 * np.cos(t), np.sin(t)], (0.3, 2.8), False, 0),
    "flat-arc": (lambda t: np.c_[4.64 * np.cos(t), np.sin(t)], (-1.4, 1.4), False, 0),  # k 0.05..4.6
    "cubic": (lambda t: np.c_[t, t**3 - t], (-1.5, 1.5), False, 1),
    "sine": (lambda t: np.c_[t, np.sin(t)], (0.5 * np.pi, 5.5 * np.pi), False, 5),
    "flat-ellipse": (lambda t: np.c_[4.64 * np.cos(t), np.sin(t)], (0.0, 2 * np.pi), True, 0),  # 100-fold
    "limacon": (_polar(lambda t: 1.5 + np.cos(t)), (0.0, 2 * np.pi), True, 2),
    "peanut": (_polar(lambda t: 1 + 0.5 * np.cos(2 * t)), (0.0, 2 * np.pi), True, 4),
}
POINTS, TOL, NOISE = 100, 3e-3, 1.0 / 3.0


def _curvature_of(f, t, h=1e-4):
    d1 = (f(t + h) - f(t - h)) / (2 * h)
    d2 = (f(t + h) - 2 * f(t) + f(t - h)) / h**2
    return (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.hypot(d1[:, 0], d1[:, 1]) ** 3


def _disc_noise(rng, n, radius):
    """n offsets uniform in a disc of ``radius`` (n,) or scalar: (n, 2)."""
    ang = rng.uniform(0, 2 * np.pi, n)
    r = radius * np.sqrt(rng.uniform(0, 1, n))
    return r[:, None] * np.c_[np.cos(ang), np.sin(ang)]


def case(name, uneven, seed=7):
    """(noisy points, clean points, true curvature at them, tol, closed, true inflections)."""
    f, (a, b), closed, true = FAMILY[name]
    tt = np.linspace(a, b, 20001)
    dense = f(tt)
    s = np.r_[0.0, np.cumsum(np.hypot(*np.diff(dense, axis=0).T))]
    u = np.linspace(0.0, 1.0, POINTS, endpoint=not closed)
    if uneven:  # spacing 0.2x .. 1.8x of the mean
        u = u + 0.8 * np.sin(6 * np.pi * u) / (6 * np.pi)
    t = np.interp(u * s[-1], s, tt)
    p = f(t)
    tol = TOL * np.ptp(p, axis=0).max()
    rng = np.random.default_rng(seed)
    return p + _disc_noise(rng, len(p), NOISE * tol), p, _curvature_of(f, t), tol, closed, true


def tv_ratio(k, k_true, closed):
    def tv(v):
        return np.abs(np.diff(np.r_[v, v[:1]] if closed else v)).sum()
    return float(tv(k) / tv(k_true))


def curvature_error(k, k_true):
    return float(np.sqrt(np.mean((k - k_true) ** 2)) / np.sqrt(np.mean(k_true**2)))


def _bisect(fit, largest, lo, hi, steps=40, log=False):
    """The smoothing parameter in [lo, hi] whose fit moves the points by at most ``largest``
    (fit(x) -> (largest displacement, curvature)); displacement grows with x."""
    while fit(hi)[0] < largest and hi < 1e30:
        hi *= 4
    for _ in range(steps):
        mid = np.sqrt(lo * hi) if log else 0.5 * (lo + hi)
        if fit(mid)[0] > largest:
            hi = mid
        else:
            lo = mid
    return lo


def splprep_fit(q, closed, largest):
    """splprep with its smoothing factor raised until its largest displacement is
    ``largest``: (curvature at the data, seconds of one fit)."""
    qq = np.vstack([q, q[:1]]) if closed else q

    def fit(s):
        tck, u = interpolate.splprep(qq.T, s=s, per=int(closed), quiet=2)
        x, y = interpolate.splev(u, tck)
        dx, dy = interpolate.splev(u, tck, der=1)
        ddx, ddy = interpolate.splev(u, tck, der=2)
        pts, k = np.c_[x, y], (dx * ddy - dy * ddx) / np.hypot(dx, dy) ** 3
        if closed:
            pts, k = pts[:-1], k[:-1]
        return float(np.hypot(*(pts - q).T).max()), k

    s = _bisect(fit, largest, 0.0, len(q) * largest**2)
    return fit(s)[1], best_of(lambda: fit(s))


def smoothing_spline_fit(q, closed, largest):
    """make_smoothing_spline per coordinate over chord length, lam raised until the largest
    displacement is ``largest``: (curvature, seconds of one fit), or None (scipy < 1.10)."""
    make = getattr(interpolate, "make_smoothing_spline", None)
    if make is None:
        return None
    n = len(q)
    pad = n // 3 if closed else 0
    qq = np.vstack([q[n - pad:], q, q[:pad]]) if closed else q
    u = np.r_[0.0, np.cumsum(np.hypot(*np.diff(qq, axis=0).T))]
    mid = slice(pad, pad + n)

    def fit(lam):
        sx, sy = make(u, qq[:, 0], lam=lam), make(u, qq[:, 1], lam=lam)
        x, y = sx(u[mid]), sy(u[mid])
        dx, dy = sx(u[mid], 1), sy(u[mid], 1)
        ddx, ddy = sx(u[mid], 2), sy(u[mid], 2)
        return float(np.hypot(x - q[:, 0], y - q[:, 1]).max()), (dx * ddy - dy * ddx) / np.hypot(dx, dy) ** 3

    scale = u[-1] ** 3 / n
    lam = _bisect(fit, largest, 1e-14 * scale, scale, steps=60, log=True)
    return fit(lam)[1], best_of(lambda: fit(lam))


def compare(name, uneven):
    """Both fairness measures, ours and the baselines', for one curve of the family."""
    q, _, k_true, tol, closed, true = case(name, uneven)
    start = time.perf_counter()
    res = fair_points(q, tol, closed=closed)
    ours_s = time.perf_counter() - start
    k = discrete_curvature(res.points, closed=closed)
    largest = res.max_displacement
    k_spl, spl_s = splprep_fit(q, closed, largest)
    k_tol, _ = splprep_fit(q, closed, tol)
    row = dict(case=f"{name} {'uneven' if uneven else 'uniform'}", ours_s=ours_s, splprep_s=spl_s,
               tv=tv_ratio(k, k_true, closed), err=curvature_error(k, k_true),
               tv_splprep=tv_ratio(k_spl, k_true, closed), err_splprep=curvature_error(k_spl, k_true),
               err_splprep_at_tol=curvature_error(k_tol, k_true), displacement_over_tol=largest / tol,
               inflections_exact=count_inflections(res.points, closed=closed) == true)
    mss = smoothing_spline_fit(q, closed, largest)
    if mss is not None:
        row.update(tv_smoothing_spline=tv_ratio(mss[0], k_true, closed),
                   err_smoothing_spline=curvature_error(mss[0], k_true), smoothing_spline_s=mss[1])
    return row


def score(q, res, k_true, closed, inflections=None, ends=(None, None)):
    """One ``fair_points`` result ``res`` of the data ``q`` against the truth: (our curvature
    error over splprep's at equal largest displacement, TV(k) / TV(k_true), whether both
    targets are met: the error below splprep's, TV <= 1.15 and, when ``inflections`` is
    given, the exact inflection count).  Our curvature (6.2.1) is at the optimal tangents
    (6.1.4) with the end tangents ``ends`` (start, end) the fairing was given, if any."""
    k = discrete_curvature(res.points, optimal_tangents(res.points, *ends, closed=closed, shape_preserving=False),
                           closed=closed)
    ratio = curvature_error(k, k_true) / curvature_error(splprep_fit(q, closed, res.max_displacement)[0], k_true)
    tv = tv_ratio(k, k_true, closed)
    exact = inflections is None or count_inflections(res.points, closed=closed) == inflections
    return ratio, tv, bool(ratio < 1 and tv <= 1.15 and exact)


def seed_summary(seeds=range(10), known_noise=False):
    """The family over several noise seeds (the tests use seed 7 only): per case, the seeds on
    which ours is below splprep at equal largest displacement with TV(k) / TV(k_true) <= 1.15
    and the exact inflection count, and the median over the seeds of our error over splprep's.
    ``known_noise``: ``fair_points`` is told the noise (tol / 6, the std across the curve of
    noise uniform in a disc of radius tol / 3) instead of estimating it."""
    wins, medians = {}, {}
    for name in FAMILY:
        for uneven in (False, True):
            won, ratios = 0, []
            for seed in seeds:
                q, _, k_true, tol, closed, true = case(name, uneven, seed)
                res = fair_points(q, tol, closed=closed, noise=NOISE * tol / 2 if known_noise else None)
                ratio, _, met = score(q, res, k_true, closed, true)
                ratios.append(ratio)
                won += met
            key = f"{name} {'uneven' if uneven else 'uniform'}"
            wins[key], medians[key] = won, float(np.median(ratios))
    return wins, medians


def noisy_flower(n, rel_tol, rng):
    """A closed flower-like curve (10 inflections) with noise of a third of the tolerance."""
    t = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    p = (1.0 + 0.3 * np.cos(5 * t))[:, None] * np.c_[3 * np.cos(t), np.sin(t)]
    tol = rel_tol * np.ptp(p, axis=0).max()
    return p + _disc_noise(rng, n, tol / 3), tol


def open_flower(n, rel_tol, rng):
    """``noisy_flower``'s curve as an open curve over t in [0, 2 pi), noise a third of the
    tolerance: ((points, tol), (start tangent, end tangent) of the true curve)."""
    t = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    f = lambda t: (1.0 + 0.3 * np.cos(5 * t))[:, None] * np.c_[3 * np.cos(t), np.sin(t)]
    p = f(t)
    tol = rel_tol * np.ptp(p, axis=0).max()
    h = 1e-6
    ends = tuple((f(np.array([x + h])) - f(np.array([x - h])))[0] / (2 * h) for x in (t[0], t[-1]))
    return (p + _disc_noise(rng, n, tol / 3), tol), ends


def random_curve(rng):
    """A random smooth curve (a few Fourier terms, open or closed, 20-300 points) with noise
    uniform in a disc of radius up to tol: (points, tol, closed, rms noise / mean spacing)."""
    closed, n, terms = bool(rng.integers(2)), int(rng.integers(20, 301)), int(rng.integers(1, 5))
    t = np.linspace(0.0, 2 * np.pi, n, endpoint=not closed) * (1.0 if closed else rng.uniform(0.3, 1.0))
    p = np.zeros((n, 2))
    for j in range(terms + 1):
        c = rng.normal(size=(2, 2)) / (1 + j) ** 1.5
        p += np.c_[c[0, 0] * np.cos(j * t) + c[0, 1] * np.sin(j * t), c[1, 0] * np.cos(j * t) + c[1, 1] * np.sin(j * t)]
    tol = np.ptp(p, axis=0).max() * 10 ** rng.uniform(-3.5, -1.0)
    noise = _disc_noise(rng, n, rng.uniform(0.05, 1.0) * tol)
    spacing = np.hypot(*np.diff(p, axis=0).T).mean()
    return p + noise, tol, closed, float(np.sqrt(np.mean((noise * noise).sum(axis=1))) / spacing)


def dimpled_curve(rng):
    """A random curve r = 1.5 + a cos t + 0.2 cos 3t (a in 0.5-1.2: up to two dimples),
    closed or an open piece of it, 20-150 points, Gaussian noise tol / 6 with tol 0.5-5 x
    0.003 of the extent: (points, true curvature at them, tol, closed)."""
    n, closed = int(rng.integers(20, 150)), bool(rng.integers(2))
    span, a = (1.0 if closed else rng.uniform(0.3, 1.0)), rng.uniform(0.5, 1.2)
    f = _polar(lambda t: 1.5 + a * np.cos(t) + 0.2 * np.cos(3 * t))
    t = np.linspace(0.0, 2 * np.pi, n, endpoint=not closed) * span
    p = f(t)
    tol = 0.003 * np.ptp(p, axis=0).max() * rng.uniform(0.5, 5.0)
    return p + rng.normal(scale=tol / 6, size=p.shape), _curvature_of(f, t), tol, closed


def dimpled_census(count=200):
    """The default schedule beside splprep (equal largest displacement) on ``count``
    ``dimpled_curve``s, a wider test than the family: (curves meeting both fairness
    targets, median error ratio to splprep)."""
    won, ratios = 0, []
    for seed in range(count):
        q, k_true, tol, closed = dimpled_curve(np.random.default_rng(seed))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            res = fair_points(q, tol, closed=closed)
        ratio, _, met = score(q, res, k_true, closed)
        ratios.append(ratio)
        won += met
    return won, float(np.median(ratios))


def convergence_census(count=300):
    """The default schedule on ``count`` random noisy curves: how many stop on the convergence
    criterion (a step changes the curvature by <= 1e-3), split by rms noise below / above
    0.3 x the mean spacing of the points."""
    done = {False: [0, 0], True: [0, 0]}  # heavy noise: [converged, runs]
    steps = []
    for seed in range(count):
        q, tol, closed, noise = random_curve(np.random.default_rng(seed))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # the stop before convergence is counted here
            res = fair_points(q, tol, closed=closed)
        heavy = noise > 0.3
        done[heavy][0] += res.history[-1].curvature_change <= 1e-3
        done[heavy][1] += 1
        steps.append(res.iterations)
    return done, float(np.mean(steps))


def run(n=100_000, extra=5):
    rows = []
    for name in FAMILY:
        for uneven in (False, True):
            c = compare(name, uneven)
            rows.append(dict(workload=f"fairness {c.pop('case')}: curvature error, ours vs splprep at equal "
                             "largest displacement", ours_s=c.pop("ours_s"), baseline_s=c.pop("splprep_s"),
                             ratio=c["err"] / c["err_splprep"], target="<= 1x", **c))
    seeds = range(20)
    for known in (False, True):  # one run per noise mode gives both figures of its row
        start = time.perf_counter()
        wins, medians = seed_summary(seeds, known_noise=known)
        worst = max(medians, key=medians.get)
        rows.append(dict(workload=f"fairness over seeds 0-{len(seeds) - 1}, noise {'known' if known else 'estimated'}: "
                         "curvature error ours / splprep at equal largest displacement, median over the seeds of "
                         "the worst case", ours_s=time.perf_counter() - start, baseline_s=None, ratio=medians[worst],
                         target="<= 1x", worst=worst, met_on=f"{sum(wins.values())}/{len(wins) * len(seeds)}",
                         arcs=f"{wins['arc uniform'] + wins['arc uneven']}/{2 * len(seeds)}",
                         median_of_cases=float(np.median(list(medians.values()))),
                         failing=", ".join(f"{c} {w}/{len(seeds)}" for c, w in wins.items() if w < len(seeds) // 2)))
    start = time.perf_counter()
    won, median = dimpled_census()
    rows.append(dict(workload="fairness on 200 random curves with dimples (r = 1.5 + a cos t + 0.2 cos 3t, 20-150 "
                     "points, noise tol / 6): share meeting both targets against splprep at equal largest "
                     "displacement", ours_s=time.perf_counter() - start, baseline_s=None, ratio=won / 200,
                     target=">= 1x", met_on=f"{won}/200", median_error_ratio=median))
    start = time.perf_counter()
    done, steps = convergence_census()
    runs = done[False][1] + done[True][1]
    rows.append(dict(workload=f"convergence of the default schedule on {runs} random noisy curves (noise up to tol): "
                     "share that stops on its criterion", ours_s=time.perf_counter() - start, baseline_s=None,
                     ratio=(done[False][0] + done[True][0]) / runs, target=">= 1x", mean_steps=steps,
                     noise_below_0_3_spacing=f"{done[False][0]}/{done[False][1]}",
                     noise_above_0_3_spacing=f"{done[True][0]}/{done[True][1]}"))
    # speed on a dense scan (noise about a tenth of the spacing)
    pts, tol = noisy_flower(n, 1e-5, np.random.default_rng(0))
    kw = dict(closed=True, remove_inflections=False)
    base = best_of(lambda: biarc_interpolate(pts, closed=True))
    # the same flower opened (t in [0, 2 pi) as an open curve), its true end tangents given; its baseline measured
    # here beside the closed one's, before the large calls (after them biarc_interpolate runs ~30 % faster: the heap)
    opened, ends = open_flower(n, 1e-5, np.random.default_rng(0))
    base_open = best_of(lambda: biarc_interpolate(opened[0]))
    # a noisy open curve with free ends: the dense open half ellipse of ``bench_fairing_guarantees`` (Gaussian noise
    # 0.01 cut at 0.95 tol, tol 0.03: ~40,000 sign changes, none left), timed in process CPU too (the machine's load)
    arc = half_ellipse(n, 0.01, 0.95 * 0.03)[0]
    base_arc = best_times(lambda: biarc_interpolate(arc))
    few = best_of(lambda: fair_points(pts, tol, iterations=1, **kw))
    more = best_of(lambda: fair_points(pts, tol, iterations=1 + extra, **kw))
    one = (more - few) / extra
    removal = best_of(lambda: remove_inflections(pts, tol, closed=True))
    start = time.perf_counter()
    res = fair_points(pts, tol, closed=True)  # the default call: Step 1 (removal), then the steps
    full = min(time.perf_counter() - start, best_of(lambda: fair_points(pts, tol, closed=True), 1))
    # the opened flower with its true end tangents: the second run from the input (Step 1 skipped) is made on the
    # end windows only (``fairing._with_tangent_turns``)
    start = time.perf_counter()
    res_t = fair_points(*opened, start_tangent=ends[0], end_tangent=ends[1])
    tangent = min(time.perf_counter() - start,
                  best_of(lambda: fair_points(*opened, start_tangent=ends[0], end_tangent=ends[1]), 1))
    start, cpu = time.perf_counter(), time.process_time()
    res_a = fair_points(arc, 0.03)
    free = (time.perf_counter() - start, time.process_time() - cpu)  # (wall, CPU) of the first call, then the best
    free = tuple(map(min, free, best_times(lambda: fair_points(arc, 0.03), 1)))
    rows.append(dict(workload=f"fair_points default, free ends, {n:.0e} points (the noisy open half ellipse 100 x 30 of "
                     "fairing_guarantees' dense open row) vs biarc_interpolate, process CPU", ours_s=free[1],
                     baseline_s=base_arc[1], ratio=free[1] / base_arc[1], target="<= 50x", wall_ratio=free[0] / base_arc[0],
                     steps=res_a.iterations, inflections=f"{res_a.inflections_before}->{res_a.inflections_after}"))
    rows.append(dict(workload=f"fair_points default, true end tangents given, {n:.0e} points (the flower opened) vs "
                     "biarc_interpolate", ours_s=tangent, baseline_s=base_open, ratio=tangent / base_open,
                     target="<= 50x", steps=res_t.iterations, extrema=f"{res_t.extrema_before}->{res_t.extrema_after}"))
    rows += [
        dict(workload=f"fair_points default, {n:.0e} points vs biarc_interpolate", ours_s=full,
             baseline_s=base, ratio=full / base, target="<= 50x", steps=res.iterations,
             last_change=res.history[-1].curvature_change, extrema=f"{res.extrema_before}->{res.extrema_after}"),
        dict(workload=f"one plain iteration (iterations=N), {n:.0e} points vs biarc_interpolate", ours_s=one,
             baseline_s=base, ratio=one / base, target="<= 3x"),
        dict(workload=f"remove_inflections, {n:.0e} points vs biarc_interpolate", ours_s=removal,
             baseline_s=base, ratio=removal / base, target="none (information)"),
    ]
    return rows


if __name__ == "__main__":
    for row in run():
        extra = {k: v for k, v in row.items() if k not in ("workload", "ours_s", "baseline_s", "ratio", "target")}
        base = "-" if row["baseline_s"] is None else f"{row['baseline_s']:.3f} s"
        print(f"{row['workload']}: ours {row['ours_s']:.3f} s, baseline {base}, "
              f"ratio {row['ratio']:.2f} (target {row['target']}) {extra}")
