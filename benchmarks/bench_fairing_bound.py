"""How far the fair state's energy must be relaxed on the limacon's dimple (issue 12).

The limacon of ``bench_fairing`` (r = 1.5 + cos t, 100 points) has its dimple at t = pi:
the true curvature runs 0.9 -> -2 -> 0.9 over 7 points (uniform spacing; 0.2x spacing
there when uneven).  The uniformly weighted fair state erodes it (-1.1 to -1.4 of -2)
where ``splprep``, whose knots gather there, keeps -1.3 / -2.0; the default's local
weights (Lepski's rule, see ``fair_points``) find it from the data.  This benchmark gives
the default energy, on top of those weights, what a perfect locator would: where the
dimple is, a bound on what finding it better can gain.  The k_ss
rows centred within |t - pi| < half are weighted by W, in every Gauss-Newton step or
only once the steps have settled (the phi(k) energy, see ``fair_points``).  Relaxed
there, the acceptance (TV(k) / TV(k_true) <= 1.15, curvature error below splprep's at
equal largest displacement, exact inflections) holds on most seeds of both spacings; it
needs the right window (at uniform spacing the dimple's 7 points, not 5 or 11) more than
the right weight.

    python -m benchmarks --only fairing_bound
"""

import contextlib
import time

import numpy as np

import geomspline.fairing as fairing
from benchmarks.bench_fairing import case, score

# (half, W, settled only): the rows within half (rad of t) either side of pi weighted by W,
# in every step or once the steps have settled; None: the default energy
RELAXATIONS = [None, (0.6, 1e-3, False), (0.6, 1e-3, True), (0.45, 1e-3, True), (0.8, 1e-3, True),
               (0.6, 1e-2, True), (0.6, 1e-4, True)]
SEEDS = range(10)
_MODEL_USERS = (fairing.optimiser, fairing.noise)  # the steps and the local weights build the linear model


@contextlib.contextmanager
def relaxed(relaxation):
    """``fair_points`` with the k_ss rows of the dimple weighted: ``relaxation`` is
    (half, weight, settled only) or None (row j of a closed curve is centred at turning
    point j + 1; the settled steps are those with phi's linearisation ``about``)."""
    original = fairing.model.linear_model
    if relaxation is None:
        yield
        return
    half, weight, settled = relaxation

    def model(p, normal, closed, about=None, weights=None):
        out = original(p, normal, closed, about, weights)
        if settled and about is None:
            return out
        t = np.arctan2(p[:, 1], p[:, 0]) % (2 * np.pi)
        w = np.sqrt(np.where(np.abs(np.roll(t, -1) - np.pi) < half, weight, 1.0))
        k, dk, jac, r0, *rest = out
        jac.vals = jac.vals * w[:, None]
        return (k, dk, jac, r0 * w, *rest)

    for user in _MODEL_USERS:
        user.linear_model = model
    try:
        yield
    finally:
        for user in _MODEL_USERS:
            user.linear_model = original


def limacon_seeds(uneven, relaxation):
    """Over ``SEEDS``: (seeds meeting both targets with the exact inflection count, median
    error ratio to splprep, largest TV ratio)."""
    won, ratios, tvs = 0, [], []
    for seed in SEEDS:
        q, _, k_true, tol, closed, true = case("limacon", uneven, seed)
        with relaxed(relaxation):
            res = fairing.fair_points(q, tol, closed=closed)
        ratio, tv, met = score(q, res, k_true, closed, true)
        ratios.append(ratio)
        tvs.append(tv)
        won += met
    return won, float(np.median(ratios)), max(tvs)


def run():
    rows = []
    for uneven in (False, True):
        for relaxation in RELAXATIONS:
            start = time.perf_counter()
            won, median, tv = limacon_seeds(uneven, relaxation)
            energy = "default energy" if relaxation is None else "rows within {:g} of t = pi weighted {:g}{}".format(
                *relaxation[:2], " once settled" if relaxation[2] else "")
            rows.append(dict(workload=f"limacon {'uneven' if uneven else 'uniform'}, {energy}: curvature error "
                             "ours / splprep at equal largest displacement, median over seeds 0-9",
                             ours_s=time.perf_counter() - start, baseline_s=None, ratio=median, target="<= 1x",
                             met_on=f"{won}/{len(SEEDS)}", tv_max=tv))
    return rows


if __name__ == "__main__":
    for row in run():
        print(f"{row['workload']}: ratio {row['ratio']:.2f}, both targets on {row['met_on']}, "
              f"TV max {row['tv_max']:.2f}")
