"""G1 double-helix Hermite interpolation (Wang & Wang, Computational Geometry, §6.4).

Two helix segments CH1, CH2 join at an unknown point P with a common tangent and
interpolate P1, T1 and P2, T2.  The book's nine unknowns (P, T_p and four normal offset
angles) against six equations leave three degrees of freedom; here they are posed as
two shots that meet at P: CH1 leaves P1 with normal N1(alpha1) and (k1, tau1, l1), CH2
is shot backwards from P2 with normal N2(alpha2) and (k2, tau2, l2) (a reversed helix
has the same k and tau).  Eight unknowns, five equations (common point and tangent at P):
the same three degrees of freedom, spent on one of the book's objectives

- "normal":   4 sin^2(alpha1/2) + 4 sin^2(alpha2/2) + sin^2(Delta), Delta the angle
  between the two principal normals at P (the book's angle sum, smoothed; the references
  at P are N_p^(2) = +-N_p^(1), whichever is nearer, so an S-shaped biarc scores 0), plus
  1% of "fairness": alone it is blind to curvature and runs into tight coils;
- "fairness": (l1 + l2)(k1^2 l1 + k2^2 l2), the book's integral of k^2 over [0, 1], i.e.
  on the curve scaled to unit length (unscaled, huge flat loops would always win);
- "mixed":    (1 - weight) * normal + weight * fairness.

alpha_i are offsets from reference normals: ``normals`` if given, else those of the
single helix through the data when there is one, else those of the planar biarc of the
data projected onto its best plane (also the start).  The search keeps each radius
>= chord/50, |tau| <= 50/chord and each length in [chord/1000, 50 chord] (besides k >= 0).
A damped Newton step makes the
start feasible, SLSQP optimises, a Newton projection makes the equations hold to
rounding, and the finished curve is checked before it is returned.
"""

import warnings

import numpy as np
from scipy.optimize import minimize

from .biarc import biarc_segments
from .helix import HelixSpline, transport
from .core.validation import shown

__all__ = ["double_helix"]

_TOL = 1e-9
_OBJECTIVES = ("normal", "fairness", "mixed")
# bounds of (alpha, k, tau, l) x 2 for a unit chord: radius >= chord/50, length <= 50 chords
_LOWER = np.array([-np.inf, 0.0, -50.0, 1e-3] * 2)
_UPPER = np.array([np.inf, 50.0, 50.0, 50.0] * 2)
_HARD = np.array([-np.inf, 0.0, -np.inf, 1e-9] * 2)  # k >= 0, l > 0 always
_REGULAR = 0.01  # share of the fairness term in "normal": keeps it from tight coils


def _unit3(v, name):
    a = np.array(v, dtype=float)
    if a.shape != (3,) or not np.isfinite(a).all():
        raise ValueError(f"{name}: expected 3 finite numbers, got {shown(np.asarray(v).tolist())}")
    n = float(np.linalg.norm(a))
    if n == 0:
        raise ValueError(f"{name}: zero-length vector")
    return a / n


def _shoot(t, r, u, alpha, k, tau, length):
    """Helix segments leaving the origin with tangent t and normal cos(alpha) r +
    sin(alpha) u, u = t x r (rows of (n, 3) arrays, or single vectors), vectorised over
    (n,) parameters: start frames (n, 3, 3) rows T, N, B and ends (n, 4, 3) rows end
    point, T, N, B.  E and H of (6.3.5)-(6.3.6) written out."""
    c, s = np.cos(alpha)[:, None], np.sin(alpha)[:, None]
    start = np.stack([np.broadcast_to(t, (len(alpha), 3)), c * r + s * u, c * u - s * r], axis=1)
    e, h = transport(k, tau, length)
    coef = np.concatenate([h[:, None], np.swapaxes(e, 1, 2)], axis=1)  # H, then the columns of E
    return start, coef @ start


class _Problem:
    """The two-shot form on data scaled to a unit chord.  ``values`` gives, per row of
    x, the objective, the five equations (common point; end tangent of CH1 normal to the
    back shot's N and B) and 1 + T_a.T_b, which is 0 for a common tangent and 2 for the
    spurious cusp T_a = T_b the five equations also admit."""

    def __init__(self, t1, t2, p2, r1, r2, objective, weight):
        self.p2, self.objective, self.weight = p2, objective, weight
        # CH1 from P1, CH2 backwards from P2 (start rows -T2, N2, -B2): one batched shot
        self._tru = np.array([t1, -t2]), np.array([r1, r2]), np.cross([t1, -t2], [r1, r2])
        self._tiles = {}
        self._key = None

    def shots(self, x):
        """Start frames (2, n, 3, 3) and ends (2, n, 4, 3) of CH1 and of the back shot."""
        x = np.atleast_2d(x)
        n = len(x)
        if n not in self._tiles:
            self._tiles[n] = [np.repeat(v, n, axis=0) for v in self._tru]
        start, ends = _shoot(*self._tiles[n], *np.concatenate([x[:, :4], x[:, 4:]]).T)
        return start.reshape(2, n, 3, 3), ends.reshape(2, n, 4, 3)

    def values(self, x):
        """(n, 7): objective, five equations, 1 + T_a.T_b."""
        x = np.atleast_2d(x)
        _, (a, b) = self.shots(x)
        dots = np.einsum("nj,nij->ni", a[:, 1], b[:, 1:])  # T_a . (T_b, N_b, B_b)
        res = np.column_stack([a[:, 0] - b[:, 0] - self.p2, dots[:, 1:], 1 + dots[:, 0]])
        fair = (x[:, 3] + x[:, 7]) * (x[:, 1] ** 2 * x[:, 3] + x[:, 5] ** 2 * x[:, 7])
        if self.objective == "fairness":
            return np.column_stack([fair, res])
        cos = np.einsum("nj,nj->n", a[:, 2], b[:, 2])  # N_a . N_b
        normal = 4 * np.sin(x[:, 0] / 2) ** 2 + 4 * np.sin(x[:, 4] / 2) ** 2 + 1 - cos * cos
        w = self.weight if self.objective == "mixed" else _REGULAR
        return np.column_stack([(1 - w) * normal + w * fair, res])

    def normal(self, x):
        """The book's normal criterion alone (without the regularising fairness share)."""
        _, (a, b) = self.shots(x)
        cos = a[0, 2] @ b[0, 2]
        return 4 * np.sin(x[0] / 2) ** 2 + 4 * np.sin(x[4] / 2) ** 2 + 1 - cos * cos

    def _eval(self, x):
        """Values at x and their central-difference Jacobian (7, 8) from one batched call
        of 17 shots (about the cost of one), cached for the last x."""
        key = x.tobytes()  # the optimiser asks for values and Jacobians at x several times
        if key != self._key:
            h = 1e-6 * np.maximum(1.0, np.abs(x))
            v = self.values(np.vstack([x, x + np.diag(h), x - np.diag(h)]))
            self._key, self._v, self._j = key, v[0], ((v[1:9] - v[9:]) / (2 * h)[:, None]).T
        return self._v, self._j

    def value(self, x):
        return self._eval(x)[0]

    def jacobian(self, x):
        return self._eval(x)[1]

    def feasible(self, x):
        r = self.value(x)[1:]
        return np.abs(r[:5]).max() < 1e-12 and r[5] < 1e-12

    def newton(self, x, *, fixed=None, damped=False, iters=30):
        """Least-norm (Gauss-)Newton steps on the equations and 1 + T_a.T_b (Levenberg-
        damped if ``damped``), variables in ``fixed`` held, k >= 0 and l > 0 kept."""
        free = np.ones(8, dtype=bool) if fixed is None else ~fixed
        mu = 1e-3
        r = self.value(x)[1:]
        for _ in range(iters):
            if np.abs(r[:5]).max() < 1e-14 and r[5] < 1e-14:
                break
            j = self.jacobian(x)[1:, free]
            if damped:
                j = np.vstack([j, np.sqrt(mu) * np.eye(len(j[0]))])
            step = np.linalg.lstsq(j, np.concatenate([r, np.zeros(len(j) - 6)]), rcond=None)[0]
            trial = x.copy()
            trial[free] -= step
            trial = np.maximum(trial, _HARD)
            rt = self.value(trial)[1:]
            if not damped or np.linalg.norm(rt) < np.linalg.norm(r):
                x, r, mu = trial, rt, max(mu / 4, 1e-12)
            else:
                mu *= 8
        return x


def _best_plane_normal(d, t1, t2):
    """Unit n perpendicular to the chord d minimising (n.T1)^2 + (n.T2)^2."""
    e = np.linalg.svd(d[None])[2][1:]  # basis of the plane perpendicular to d
    q = np.array([e @ t1, e @ t2])
    return e.T @ np.linalg.eigh(q.T @ q)[1][:, 0]


def _biarc_start(t1, t2, d):
    """Planar biarc of the data projected onto its best plane: x0, its two end normals
    and the plane normal."""
    n = _best_plane_normal(d, t1, t2)
    ey = np.cross(n, d)
    flat = []
    for t, side in ((t1, 1.0), (t2, -1.0)):
        v = np.array([t @ d, t @ ey])
        v = v / np.linalg.norm(v) if np.linalg.norm(v) > 1e-9 else np.array([1.0, 0.0])
        if v[0] < -1 + 1e-12:  # straight back along the chord: no biarc, nudge it
            v = np.array([-np.cos(1e-3), side * np.sin(1e-3)])
        flat.append(v)
    _, _, kappa, lengths = biarc_segments([[0.0, 0.0]], [flat[0]], [[1.0, 0.0]], [flat[1]])
    normals = []
    for t, kap in zip((t1, t2), kappa):
        v = np.cross(n, t)
        if np.linalg.norm(v) < 1e-9:  # tangent along the plane normal
            v = np.cross(t, d) if np.linalg.norm(np.cross(t, d)) > 1e-9 else np.cross(t, ey)
        normals.append((-1.0 if kap < 0 else 1.0) * v / np.linalg.norm(v))
    k = np.abs(kappa)
    return np.array([0.0, k[0], 0.0, lengths[0], 0.0, k[1], 0.0, lengths[1]]), normals, n


def _single_helix(t1, t2, d, x0, r1):
    """One helix from (0, T1) to (d, T2) by Levenberg-Marquardt on (alpha, k, tau, l)
    from the start biarc: (k, tau, l) and its normals at both ends, or None.  (With
    several turns other helices may fit the same data; this finds the one nearest the
    biarc.)"""
    if abs(d @ (t1 - t2)) > 1e-9:  # the chord of a helix makes equal angles with its ends
        return None
    u = np.cross(t1, r1)

    def residuals(y):
        start, ends = _shoot(t1, r1, u, *np.atleast_2d(y).T)
        return np.hstack([ends[:, 0] - d, ends[:, 1] - t2]), start, ends

    y = np.array([0.0, 0.5 * (x0[1] + x0[5]), 0.0, x0[3] + x0[7]])
    res = residuals(y)[0][0]
    mu = 1e-3
    for i in range(30):
        if np.abs(res).max() < 1e-14 or (i >= 10 and np.abs(res).max() > 1e-6):
            break  # fitted, or no helix fits
        h = 1e-6 * np.maximum(1.0, np.abs(y))
        r = residuals(np.vstack([y + np.diag(h), y - np.diag(h)]))[0]
        jac = ((r[:4] - r[4:]) / (2 * h)[:, None]).T
        step = np.linalg.solve(jac.T @ jac + mu * np.eye(4), jac.T @ res)
        trial = np.maximum(y - step, [-np.inf, 0.0, -np.inf, 1e-6])
        rt = residuals(trial)[0][0]
        if rt @ rt < res @ res:
            y, res, mu = trial, rt, max(mu / 10, 1e-15)
        else:
            mu *= 10
    if np.abs(res).max() > 1e-12 or y[1] <= 0:
        return None
    _, start, ends = residuals(y)
    return y[1:], (start[0, 1], ends[0, 2])


def _starts(x0, pinned):
    """x0, then variants for when Newton cannot make it feasible: curvatures and lengths
    clipped, end normals turned by half and quarter turns, then plain pairs of arcs."""
    yield x0
    clipped = x0.copy()
    clipped[[1, 5]] = np.minimum(clipped[[1, 5]], 10.0)
    clipped[[3, 7]] = np.minimum(clipped[[3, 7]], 5.0)
    turns = [(0, 0), (0, np.pi), (np.pi, 0), (np.pi, np.pi)]
    if not pinned[0]:  # quarter turns leave the plane
        q = np.pi / 2
        turns += [(q, q), (-q, -q), (q, -q), (-q, q)]
    for a1, a2 in turns:
        yield clipped + np.array([a1, 0, 0, 0, a2, 0, 0, 0])
    for k in (1.0, 2.0, 4.0):
        yield np.array([x0[0], k, 0.0, 1.0, x0[4], k, 0.0, 1.0])


def _angle(t, ref, v):
    """Angle from ref to v about the unit t (both perpendicular to t)."""
    return np.arctan2(v @ np.cross(t, ref), v @ ref)


def _references(normals, u1, u2):
    """Reference normals (N1, N2) made unit and perpendicular to the tangents."""
    nr = np.array(normals, dtype=float)
    if nr.shape != (2, 3) or not np.isfinite(nr).all():
        raise ValueError(f"normals: expected finite (N1, N2) of shape (2, 3), got {nr.shape}")
    refs = []
    for i, t in enumerate((u1, u2)):
        v = nr[i] - (nr[i] @ t) * t
        if np.linalg.norm(v) < 1e-8 * max(1.0, np.abs(nr[i]).max()):
            raise ValueError(f"normals[{i}]: zero or parallel to the tangent")
        refs.append(v / np.linalg.norm(v))
    return refs


def double_helix(p1, t1, p2, t2, *, objective="normal", weight=0.5, normals=None):
    """G1 double helix from P1 (tangent T1) to P2 (tangent T2), §6.4.

    Parameters
    ----------
    p1, p2 : array_like, shape (3,)
        End points (distinct).
    t1, t2 : array_like, shape (3,)
        Tangent directions there (normalised here).
    objective : {"normal", "fairness", "mixed"}
        What the three free degrees of freedom minimise (module docstring).
    weight : float
        Share of "fairness" in "mixed", in [0, 1].
    normals : pair of array_like, shape (3,), optional
        Reference principal normals (N1, N2) at P1 and P2 (made perpendicular to the
        tangents); default: those of the single helix or planar biarc of the data.

    Returns
    -------
    HelixSpline
        Two segments, G1 at the joint, whose frames may turn about the tangent there.
        Data on a single helix of up to about one turn give that helix back (split at
        mid-length) with "normal".

    Raises
    ------
    ValueError
        Bad input, or no such curve found.  End points (relative to the chord), end
        tangents and the joint are checked to 1e-9 before the curve is returned.

    Examples
    --------
    >>> import numpy as np
    >>> h = double_helix([0, 0, 0], [1, 0, 0], [1, 1, 1], [0, 1, 0])
    >>> len(h), bool(np.allclose(h.evaluate(h.total_length), [1, 1, 1], atol=1e-9))
    (2, True)
    """
    if objective not in _OBJECTIVES:
        raise ValueError(f"objective must be one of {_OBJECTIVES}, got {shown(objective)}")
    weight = float(weight)
    if not 0.0 <= weight <= 1.0:
        raise ValueError(f"weight must be in [0, 1], got {shown(weight)}")
    q1, q2 = np.array(p1, dtype=float), np.array(p2, dtype=float)
    for name, q in (("p1", q1), ("p2", q2)):
        if q.shape != (3,) or not np.isfinite(q).all():
            raise ValueError(f"{name}: expected 3 finite numbers, got {shown(q.tolist())}")
    u1, u2 = _unit3(t1, "t1"), _unit3(t2, "t2")
    scale = float(np.linalg.norm(q2 - q1))
    if scale <= 1e-12 * max(1.0, np.abs(q1).max()):
        raise ValueError("p1 and p2 coincide")
    d = (q2 - q1) / scale

    x0, start_normals, plane = _biarc_start(u1, u2, d)
    # planar data: torsions 0 and normals in the plane are held (the plane is a symmetry,
    # so the solution lies in it; freeing them only lets rounding tilt it)
    pinned = np.zeros(8, dtype=bool)
    pinned[[0, 2, 4, 6]] = max(abs(plane @ u1), abs(plane @ u2)) < 1e-12
    helix = _single_helix(u1, u2, d, x0, start_normals[0])
    if helix is not None:
        (k, tau, length), start_normals = helix
        x0 = np.array([0.0, k, tau, length / 2, 0.0, k, tau, length / 2])
    refs = start_normals if normals is None else _references(normals, u1, u2)
    x0[0] = _angle(u1, refs[0], start_normals[0])
    x0[4] = _angle(-u2, refs[1], start_normals[1])
    x0[[2, 6]] = np.where(pinned[[2, 6]], 0.0, x0[[2, 6]])
    problem = _Problem(u1, u2, d, refs[0], refs[1], objective, weight)
    for x0 in _starts(x0, pinned):
        x0 = problem.newton(x0, fixed=pinned, damped=helix is None, iters=40)
        if problem.feasible(x0):
            break
    else:
        raise ValueError(f"double_helix: no G1 double helix found from {q1.tolist()} to {q2.tolist()} "
                         "(no start could be made to meet the end conditions)")
    on_helix = helix is not None and objective == "normal" and problem.normal(x0) < 1e-12
    candidates = [x0]
    message = "single helix" if on_helix else ""
    if not on_helix:  # (copies below: SLSQP may write into the arrays it is given)
        lower, upper = np.minimum(_LOWER, x0), np.maximum(_UPPER, x0)
        lower[pinned] = upper[pinned] = x0[pinned]
        with warnings.catch_warnings():  # scipy < 1.11 warns when SLSQP steps past a bound
            warnings.filterwarnings("ignore", "Values in x were outside bounds")
            res = minimize(lambda y: problem.value(y)[0], x0, jac=lambda y: problem.jacobian(y)[0].copy(),
                           method="SLSQP", bounds=list(zip(lower, upper)),
                           constraints=[{"type": "eq", "fun": lambda y: problem.value(y)[1:6].copy(),
                                         "jac": lambda y: problem.jacobian(y)[1:6].copy()},
                                        {"type": "ineq", "fun": lambda y: 1 - problem.value(y)[6:],
                                         "jac": lambda y: -problem.jacobian(y)[6:]}],
                           options={"maxiter": 100, "ftol": 1e-14})
        fixed = pinned | (res.x <= lower + 1e-12) | (res.x >= upper - 1e-12)
        x = problem.newton(np.clip(res.x, lower, upper), fixed=fixed, iters=8)
        candidates.insert(0, x)
        message = res.message
    errors = []
    for x in sorted(candidates, key=lambda y: problem.value(y)[0]):  # best objective first
        try:
            spline = _build(problem, x, q1, scale)
            _verify(spline, q1, u1, q2, u2, scale)
            return spline
        except ValueError as exc:
            errors.append(str(exc))
    raise ValueError(f"double_helix: no G1 double helix found from {q1.tolist()} to {q2.tolist()} "
                     f"({'; '.join(errors)}; optimiser: {message})")


def _build(problem, x, origin, scale):
    if x[3] <= 0 or x[7] <= 0 or x[1] < 0 or x[5] < 0:
        raise ValueError("a segment length or curvature left its bounds")
    start, ends = problem.shots(x)
    pa, ta, nb = ends[0, 0, 0], ends[0, 0, 1], ends[1, 0, 2]
    f2 = np.array([ta, nb, np.cross(ta, nb)])  # CH2 forward frame at P
    breaks = scale * np.array([0.0, x[3], x[3] + x[7]])
    return HelixSpline(breaks, [x[1] / scale, x[5] / scale], [x[2] / scale, x[6] / scale],
                       [origin, origin + scale * pa], [start[0, 0], f2])


def _verify(spline, q1, u1, q2, u2, scale):
    """End points, end tangents and the joint, checked on the finished curve."""
    s = spline.breaks
    ends = spline.evaluate(s[[0, -1]])
    tans = spline.tangent(s[[0, -1]])
    pos = max(np.linalg.norm(ends[0] - q1), np.linalg.norm(ends[1] - q2)) / max(1.0, scale)
    tan = max(np.linalg.norm(tans[0] - u1), np.linalg.norm(tans[1] - u2))
    joint = np.linalg.norm(spline._end_frames[0, 0] - spline.frames[1, 0])
    gap = np.linalg.norm(spline._end_points[0] - spline.start_points[1]) / max(1.0, scale)
    if pos > _TOL or tan > _TOL or gap > _TOL or joint > _TOL:
        raise ValueError(f"residuals: position {pos:.1e}, tangent {tan:.1e}, joint gap {gap:.1e}, "
                         f"joint tangent {joint:.1e}")
