"""Helix splines (6.3.2) and double helices (6.4).

1. A curve from its natural equations k(s), tau(s) to 1e-6 maximum position error:
   helix_spline_from_natural (midpoint sampling, graded pieces, fewest that reach it) beside
   scipy's solve_ivp DOP853 on (6.3.15) (loosest tolerance that reaches it), both
   building the curve and evaluating it at 2,000 points.
2. double_helix: median time per solve over random Hermite data and all objectives,
   against a 20 ms budget.
3. BREP of long helices (build123d): helix_spline_wire of one segment of 50 turns (cut
   into edges of at most 8 turns) beside build123d's Edge.make_helix of the same helix, with both
   lengths against the exact 2 pi turns sqrt(a^2 + b^2) (target <= 2x); and a circle
   of 20 turns (tau = 0), whose wire length must be the spline's, not taken mod 2 pi.
"""

import time

import numpy as np
from scipy.integrate import solve_ivp

from benchmarks.timing import best_of
from geomspline.double_helix import double_helix
from geomspline.helix import helix_spline_from_natural

LENGTH = 6.0
TOL = 1e-6


def curvature(s):
    return 1.0 + 0.5 * np.sin(s)


def torsion(s):
    return 0.3 + 0.4 * np.cos(1.5 * s)


def frenet(s, y):
    t, n, b = y[3:6], y[6:9], y[9:12]
    k, tau = curvature(s), torsion(s)
    return np.concatenate([t, k * n, -k * t + tau * b, -tau * n])


Y0 = np.concatenate([np.zeros(3), np.eye(3).ravel()])


def integrate(rtol, s):
    sol = solve_ivp(frenet, (0.0, LENGTH), Y0, method="DOP853", rtol=rtol, atol=rtol * 1e-2,
                    dense_output=True)
    return sol.sol(s)[:3].T


def spline_points(segments, s):
    return helix_spline_from_natural(curvature, torsion, LENGTH, segments, graded=True).evaluate(s)



def natural_equations():
    s = np.linspace(0.0, LENGTH, 2000)
    ref = integrate(1e-13, s)
    err = lambda p: np.linalg.norm(p - ref, axis=1).max()  # noqa: E731
    segments = next(m for m in np.unique(np.geomspace(100, 20000, 40).astype(int))
                    if err(spline_points(m, s)) <= TOL)
    rtol = next(r for r in np.geomspace(1e-4, 1e-12, 33) if err(integrate(r, s)) <= TOL)
    ours = best_of(lambda: spline_points(segments, s), repeat=5)
    base = best_of(lambda: integrate(rtol, s), repeat=5)
    return dict(workload=f"natural equations to {TOL:g}: helix spline ({segments} segments) "
                         f"vs solve_ivp DOP853 (rtol {rtol:.1e})",
                ours_s=ours, baseline_s=base, ratio=ours / base, target="<= 0.5x")


def double_helix_solves(cases=30, budget=0.020):
    rng = np.random.default_rng(0)
    data = [rng.normal(size=(4, 3)) for _ in range(cases)]
    times = []
    for objective in ("normal", "fairness", "mixed"):
        for p1, t1, p2, t2 in data:
            t = time.perf_counter()
            double_helix(p1, t1, p2, t2, objective=objective)
            times.append(time.perf_counter() - t)
    median = float(np.median(times))
    return dict(workload=f"double_helix, median of {len(times)} solves vs a {budget * 1e3:g} ms budget",
                ours_s=median, baseline_s=budget, ratio=median / budget, target="<= 1x")


def long_helix_wires(turns=50, k=0.8, tau=0.3):
    try:
        from build123d import Edge, Vector
    except ImportError:
        return [dict(workload="long helix wires: build123d is not installed")]
    from geomspline.cad.build123d import helix_spline_wire
    from geomspline.helix import helix_spline

    w = np.hypot(k, tau)
    length = 2 * np.pi * turns / w
    helix = helix_spline([0.0, length], [k], [tau])
    a, pitch = float(helix.radii[0]), float(helix.pitches[0])
    ours = best_of(lambda: helix_spline_wire(helix), repeat=3)
    base = best_of(lambda: Edge.make_helix(pitch, pitch * turns, a, Vector(0, 0, 0), Vector(0, 0, 1)), repeat=3)
    wire = helix_spline_wire(helix)
    edge = Edge.make_helix(pitch, pitch * turns, a, Vector(0, 0, 0), Vector(0, 0, 1))
    circle = helix_spline([0.0, 2 * np.pi * 20], [1.0], [0.0])
    return [dict(workload=f"helix_spline_wire, {turns} turns ({len(wire.edges())} edges) vs build123d "
                          "Edge.make_helix", ours_s=ours, baseline_s=base, ratio=ours / base, target="<= 2x",
                 length_error_ours=abs(wire.length - length) / length,
                 length_error_build123d=abs(edge.length - length) / length,
                 circle_20_turns_length_error=abs(helix_spline_wire(circle).length - circle.total_length)
                 / circle.total_length)]


def run():
    return [natural_equations(), double_helix_solves(), *long_helix_wires()]


if __name__ == "__main__":
    for row in run():
        if row.get("ratio") is None:
            print(row["workload"])
            continue
        rest = {k: v for k, v in row.items() if k not in ("workload", "ours_s", "baseline_s", "ratio", "target")}
        print(f"{row['workload']}: ours {row['ours_s'] * 1e3:.2f} ms, "
              f"baseline {row['baseline_s'] * 1e3:.2f} ms, ratio {row['ratio']:.2f} (target {row['target']})"
              + (f" {rest}" if rest else ""))
