"""Cylindrical-helix splines (Wang & Wang, Computational Geometry, §6.3.2).

Each segment has constant curvature k >= 0 and torsion tau: a cylindrical helix (tau = 0:
a circular arc, k = 0: a line).  In the Frenet frame (T, N, B) at a segment start the
frame is transported by E(k, tau, u) (6.3.5) and the point moves by H(k, tau, u) (6.3.6).
With A the Frenet matrix of (6.3.15) and theta = w u, w = sqrt(k^2 + tau^2),

    E = I + u f1 A + u^2 f2 A^2,              H = (u - k^2 u^3 f3, k u^2 f2, k tau u^3 f3),
    f1 = sin(theta)/theta, f2 = (1 - cos(theta))/theta^2, f3 = (theta - sin(theta))/theta^3,

which equals G(0)^T G(u) of (6.3.4)-(6.3.5) and (6.3.6) term by term, but has no 1/w:
it is exact for lines and loses no digits for small w u.  Theorem 6.3.2 (6.3.10) is the
chaining F_{i+1} = E_i^T F_i, p_{i+1} = p_i + F_i^T H_i with F the frame as rows T, N, B.
"""

from functools import cached_property

import numpy as np

from .core.validation import as_increasing, shown

__all__ = ["HelixSpline", "helix_spline", "helix_spline_from_natural", "NaturalEquations", "EquationError",
           "helix_error_estimate", "natural_helix"]


def _f1(theta):
    """sin(theta) / theta (no cancellation; 1 at 0)."""
    zero = theta == 0
    safe = np.where(zero, 1.0, theta)
    return np.where(zero, 1.0, np.sin(safe) / safe)


def _f3(theta):
    """(theta - sin theta) / theta^3, by its series below 0.25 (no cancellation)."""
    t2 = theta * theta
    series = 1 / 6 - t2 / 120 * (1 - t2 / 42 * (1 - t2 / 72 * (1 - t2 / 110)))
    small = np.abs(theta) < 0.25
    safe = np.where(small, 1.0, theta)
    return np.where(small, series, (safe - np.sin(safe)) / safe**3)


#: most turning w*u (radians) of one segment: beyond, the angle itself carries more than
#: 1e-8 rad of rounding (2^-53 * 1e8 ~ 1e-8) and the geometry would be silently wrong
MAX_SEGMENT_TURN = 1e8


def _terms(k, tau, u):
    """kappa = k/w, t = tau/w (0 for lines), u, and the bounded functions of theta = w u
    sin(theta), 1 - cos(theta), (1 - cos theta)/theta, (theta - sin theta)/theta.

    Every term of E (6.3.5) and H (6.3.6) is a product of these (below), so nothing
    overflows for huge k, tau or u and nothing cancels for small theta."""
    k, tau, u = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (k, tau, u)))
    w = np.hypot(k, tau)
    line = w == 0
    ws = np.where(line, 1.0, w)
    kappa, t = np.where(line, 0.0, k / ws), np.where(line, 0.0, tau / ws)
    theta = w * u
    with np.errstate(invalid="ignore", over="ignore"):
        s1 = np.sin(theta)
        s2 = 2.0 * np.sin(0.5 * theta) ** 2
        zero = theta == 0
        r2 = np.where(zero, 0.0, s2 / np.where(zero, 1.0, theta))
        small = np.abs(theta) < 0.25
        r3 = np.where(small, theta * theta * _f3(np.where(small, theta, 0.0)),
                      1.0 - s1 / np.where(small, 1.0, theta))
    return kappa, t, u, s1, s2, r2, r3


def _offset(kappa, t, u, r2, r3):
    """H (..., 3) of (6.3.6): (u - k^2 u^3 f3, k u^2 f2, k tau u^3 f3), written as
    u (1 - kappa^2 r3, kappa r2, kappa t r3) with kappa = k/w, t = tau/w."""
    return u[..., None] * np.stack([1 - kappa * kappa * r3, kappa * r2, kappa * t * r3], axis=-1)


def _rotation(kappa, t, s1, s2):
    """E (..., 3, 3) of (6.3.5): I + u f1 A + u^2 f2 A^2, A the Frenet matrix of (6.3.15),
    with u f1 A = sin(theta) A/w and u^2 f2 A^2 = (1 - cos theta) (A/w)^2."""
    ak, at, bkt = s1 * kappa, s1 * t, s2 * kappa * t
    e = np.stack([1 - s2 * kappa * kappa, -ak, bkt, ak, 1 - s2 * (kappa * kappa + t * t), -at,
                  bkt, at, 1 - s2 * t * t], axis=-1)
    return e.reshape(e.shape[:-1] + (3, 3))


def transport(k, tau, u):
    """E (..., 3, 3) of (6.3.5) and H (..., 3) of (6.3.6) for arc length u, broadcasting."""
    kappa, t, u, s1, s2, r2, r3 = _terms(k, tau, u)
    return _rotation(kappa, t, s1, s2), _offset(kappa, t, u, r2, r3)


def _prefix_products(m, block=8):
    """Inclusive prefix products m[0] @ m[1] @ ... @ m[i] of (n, 3, 3) matrices: running
    products inside blocks (vectorised over blocks), then the same on the block products."""
    n = len(m)
    if n <= block:
        out = m.copy()
        for j in range(1, n):
            out[j] = out[j - 1] @ out[j]
        return out
    blocks = -(-n // block)
    pad = np.broadcast_to(np.eye(3), (blocks * block - n, 3, 3))
    out = np.concatenate([m, pad]).reshape(blocks, block, 3, 3)
    for j in range(1, block):
        out[:, j] = out[:, j - 1] @ out[:, j]
    out[1:] = _prefix_products(out[:, -1], block)[:-1, None] @ out[1:]
    return out.reshape(-1, 3, 3)[:n]


def _as_frame(frame):
    """Rows T, N, B from ``frame`` (3, 3) or (2, 3) (T, N): Gram-Schmidt, right-handed."""
    if frame is None:
        return np.eye(3)
    f = np.array(frame, dtype=float)
    if f.shape not in ((3, 3), (2, 3)) or not np.isfinite(f).all():
        raise ValueError(f"frame: expected finite rows T, N[, B] of shape (3, 3) or (2, 3), got {f.shape}")
    t_len, n_len = np.linalg.norm(f[0]), np.linalg.norm(f[1])
    if t_len == 0:
        raise ValueError("frame: the tangent T is the zero vector")
    t = f[0] / t_len
    n = f[1] - (f[1] @ t) * t
    if n_len == 0 or np.linalg.norm(n) <= 1e-12 * n_len:
        raise ValueError("frame: the normal N is zero or parallel to T")
    n /= np.linalg.norm(n)
    b = np.cross(t, n)
    if len(f) == 3 and f[2] @ b <= 0:
        raise ValueError("frame: rows T, N, B must be right-handed (B = T x N)")
    return np.array([t, n, b])


def _as_vector3(v, name):
    a = np.array(v, dtype=float)
    if a.shape != (3,) or not np.isfinite(a).all():
        raise ValueError(f"{name}: expected 3 finite numbers, got {shown(np.asarray(v).tolist())}")
    return a


def _as_breaks(breaks):
    return as_increasing(breaks, "breaks", what="arc lengths")


def _as_curvatures(v, m):
    k = _as_segment_values(v, m, "curvatures")
    if (k < 0).any():
        raise ValueError(f"curvatures: must be >= 0, segment {int(np.argmax(k < 0))} has {shown(k[k < 0][0])}")
    return k


def _as_segment_values(v, m, name):
    a = np.array(v, dtype=float)
    if a.ndim == 0:
        a = np.full(m, float(a))
    if a.shape != (m,):
        raise ValueError(f"{name}: expected {m} values (one per segment), got shape {a.shape}")
    if not np.isfinite(a).all():
        raise ValueError(f"{name}: non-finite value at segment {int(np.argmax(~np.isfinite(a)))}")
    return a


def _check_turns(breaks, k, tau):
    """Each segment turns at most MAX_SEGMENT_TURN (and k, tau, lengths are finite)."""
    with np.errstate(over="ignore", invalid="ignore"):
        turn = np.hypot(k, tau) * np.diff(breaks)
    bad = ~(turn <= MAX_SEGMENT_TURN)
    if bad.any():
        i = int(np.argmax(bad))
        raise ValueError(f"segment {i} turns {turn[i]:.3g} rad (curvature {k[i]:.3g}, torsion {tau[i]:.3g}, "
                         f"length {breaks[i + 1] - breaks[i]:.3g}): more than {MAX_SEGMENT_TURN:.0e} rad "
                         "cannot be represented in double precision")


def _check_finite(name, *arrays):
    for a in arrays:
        if not np.isfinite(a).all():
            raise ValueError(f"{name}: the result is not finite (values out of floating-point range)")


class HelixSpline:
    """Chain of cylindrical-helix segments, position and tangent continuous (Definition 6.3.3).

    Built by :func:`helix_spline` (continuous Frenet frame) or from per-segment start
    frames, which may turn about the tangent at a joint (the G1 double helix of §6.4 does).

    Parameters
    ----------
    breaks : (m+1,) array_like
        Arc length at the segment ends, strictly increasing.
    curvatures, torsions : (m,) array_like
        Constant k >= 0 and tau of each segment.
    start_points : (m, 3) array_like
        Segment start points.
    frames : (m, 3, 3) array_like
        Frenet frame at each segment start, rows T, N, B (right-handed, orthonormal).

    Raises
    ------
    ValueError
        For bad arrays, frames that are not orthonormal, or segments that do not join
        with a common point and tangent.

    Notes
    -----
    Segment i moves its frame by E(k, tau, u) (6.3.5) and its point by H(k, tau, u) (6.3.6)
    (Wang & Wang, Computational Geometry, §6.3.2); ``axes``, ``radii`` (a = k/w^2) and
    ``pitches`` (2 pi b, b = tau/w^2) describe each helix.

    Examples
    --------
    >>> import numpy as np
    >>> h = HelixSpline([0.0, np.pi], [1.0], [0.0], [[0, 0, 0]], [np.eye(3)])  # a half circle
    >>> np.round(h.evaluate([0.0, np.pi / 2, np.pi]), 12).tolist()
    [[0.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 2.0, 0.0]]
    >>> h.radii.tolist(), len(h), h.total_length == np.pi
    ([1.0], 1, True)
    """

    def __init__(self, breaks, curvatures, torsions, start_points, frames):
        b = _as_breaks(breaks)
        m = len(b) - 1
        k, tau = _as_curvatures(curvatures, m), _as_segment_values(torsions, m, "torsions")
        p = np.array(start_points, dtype=float)
        f = np.array(frames, dtype=float)
        if p.shape != (m, 3) or f.shape != (m, 3, 3):
            raise ValueError(f"start_points/frames: expected ({m}, 3) and ({m}, 3, 3), "
                             f"got {p.shape}, {f.shape}")
        if not (np.isfinite(p).all() and np.isfinite(f).all()):
            raise ValueError("start_points/frames: non-finite values")
        err = np.abs(f @ np.swapaxes(f, 1, 2) - np.eye(3)).max(axis=(1, 2))
        det = np.linalg.det(f)
        if (err > 1e-9).any() or (det < 0).any():
            i = int(np.argmax((err > 1e-9) | (det < 0)))
            raise ValueError(f"frames: segment {i} is not a right-handed orthonormal frame (rows T, N, B)")
        _check_turns(b, k, tau)
        self._set(b, k, tau, p, f)
        _check_finite("helix spline", *self._ends)
        if m > 1:
            gap = np.linalg.norm(self._end_points[:-1] - p[1:], axis=1)
            turn = np.linalg.norm(self._end_frames[:-1, 0] - f[1:, 0], axis=1)
            scale = max(1.0, float(np.abs(p).max()), self.total_length)
            if (gap > 1e-9 * scale).any() or (turn > 1e-9).any():
                i = int(np.argmax((gap > 1e-9 * scale) | (turn > 1e-9)))
                raise ValueError(f"segments {i} and {i + 1} do not join with a common point and tangent")

    def _set(self, breaks, curvatures, torsions, start_points, frames):
        self.breaks, self.curvatures, self.torsions = breaks, curvatures, torsions
        self.lengths = np.diff(breaks)
        self.start_points, self.frames = start_points, frames

    @classmethod
    def _chained(cls, breaks, curvatures, torsions, start_points, frames):
        """Constructor for arrays already checked and chained (by ``helix_spline``)."""
        spline = cls.__new__(cls)
        spline._set(breaks, curvatures, torsions, start_points, frames)
        return spline

    # -- segment geometry -----------------------------------------------------
    def __len__(self):
        return len(self.lengths)

    @property
    def total_length(self):
        return float(self.breaks[-1] - self.breaks[0])

    @cached_property
    def _ends(self):
        e, h = transport(self.curvatures, self.torsions, self.lengths)
        return (self.start_points + np.einsum("mi,mij->mj", h, self.frames),
                np.swapaxes(e, 1, 2) @ self.frames)

    @property
    def _end_points(self):
        return self._ends[0]

    @property
    def _end_frames(self):
        return self._ends[1]

    @cached_property
    def _w(self):
        return np.hypot(self.curvatures, self.torsions)

    @cached_property
    def axes(self):
        """(m, 3) unit axis of each segment, the Darboux direction (tau T + k B)/w (T for lines)."""
        k, tau, w = self.curvatures, self.torsions, self._w
        line = k == 0
        ws = np.where(line, 1.0, w)
        d = (tau / ws)[:, None] * self.frames[:, 0] + (k / ws)[:, None] * self.frames[:, 2]
        return np.where(line[:, None], self.frames[:, 0], d)

    @cached_property
    def radii(self):
        """(m,) cylinder radius a = k / w^2 (0 for lines)."""
        ws = np.where(self.curvatures == 0, 1.0, self._w)
        return self.curvatures / ws / ws

    @cached_property
    def pitches(self):
        """(m,) signed pitch 2 pi b, b = tau / w^2 (> 0 right-handed; 0 for lines)."""
        ws = np.where(self.curvatures == 0, 1.0, self._w)
        return np.where(self.curvatures == 0, 0.0, 2 * np.pi * self.torsions / ws / ws)

    @cached_property
    def axis_points(self):
        """(m, 3) point of each segment's axis nearest its start: p + a N."""
        return self.start_points + self.radii[:, None] * self.frames[:, 1]

    # -- evaluation -------------------------------------------------------------
    def _local(self, s):
        s = np.asarray(s, dtype=float)
        if not np.isfinite(s).all():
            raise ValueError("arc length s must be finite")
        b0, b1 = self.breaks[0], self.breaks[-1]
        tol = 1e-9 * max(1.0, abs(b0), abs(b1))
        if ((s < b0 - tol) | (s > b1 + tol)).any():
            raise ValueError(f"arc length outside [{b0}, {b1}]")
        i = np.clip(np.searchsorted(self.breaks, s, side="right") - 1, 0, len(self) - 1)
        return i, np.clip(s - self.breaks[i], 0.0, self.lengths[i])

    def evaluate(self, s):
        """Point(s) at arc length ``s``: shape ``s.shape + (3,)`` ((6.3.9)-(6.3.10))."""
        i, u = self._local(s)
        kappa, t, u, _, _, r2, r3 = _terms(self.curvatures[i], self.torsions[i], u)
        out = self.start_points[i] + np.einsum("...i,...ij->...j", _offset(kappa, t, u, r2, r3), self.frames[i])
        _check_finite("HelixSpline.evaluate", out)
        return out

    __call__ = evaluate

    def frame(self, s):
        """Frenet frame(s) at ``s``: shape ``s.shape + (3, 3)``, rows T, N, B ((6.3.8))."""
        i, u = self._local(s)
        kappa, t, _, s1, s2, _, _ = _terms(self.curvatures[i], self.torsions[i], u)
        return np.swapaxes(_rotation(kappa, t, s1, s2), -1, -2) @ self.frames[i]

    def tangent(self, s):
        """Unit tangent(s) at ``s``: shape ``s.shape + (3,)``."""
        return self.frame(s)[..., 0, :]

    def subdivided(self, max_turn):
        """The same curve with every segment that turns more than ``max_turn`` radians
        (w * length; a number or one per segment, inf: never cut) cut into equal pieces;
        each piece starts where the segment passes (E and H of (6.3.5)-(6.3.6) from the
        segment start, no accumulated rounding)."""
        max_turn = np.broadcast_to(np.asarray(max_turn, dtype=float), self.lengths.shape)
        if not (max_turn > 0).all():
            raise ValueError(f"max_turn must be > 0, got {shown(max_turn[~(max_turn > 0)][0])}")
        pieces = np.maximum(1, np.ceil(self._w * self.lengths / max_turn)).astype(np.intp)
        if (pieces == 1).all():
            return self
        seg = np.repeat(np.arange(len(self)), pieces)
        first = np.concatenate([[0], np.cumsum(pieces)[:-1]])
        j = np.arange(len(seg)) - first[seg]  # piece number inside its segment
        u = self.lengths[seg] * j / pieces[seg]
        e, h = transport(self.curvatures[seg], self.torsions[seg], u)
        frames = np.swapaxes(e, 1, 2) @ self.frames[seg]
        starts = self.start_points[seg] + np.einsum("mi,mij->mj", h, self.frames[seg])
        breaks = np.append(self.breaks[seg] + u, self.breaks[-1])
        return HelixSpline._chained(breaks, self.curvatures[seg], self.torsions[seg], starts, frames)

    def edges(self):
        """The edges a CAD kernel builds this curve from (lines, circles, helices on their
        cylinders; long segments cut): ``geomspline.core.edgeplan.HelixEdges``."""
        from .core.edgeplan import helix_edges
        return helix_edges(self)

    def __repr__(self):
        return f"HelixSpline({len(self)} segments, length {self.total_length:.6g})"


def helix_spline(breaks, curvatures, torsions, *, origin=(0.0, 0.0, 0.0), frame=None):
    """Helix spline with continuous Frenet frame (Theorem 6.3.2, (6.3.10)-(6.3.11)).

    Parameters
    ----------
    breaks : (m+1,) array_like
        Segment i spans ``breaks[i]`` .. ``breaks[i+1]`` (arc length).
    curvatures : (m,) array_like
        Constant curvature k_i >= 0 of each segment.
    torsions : (m,) array_like
        Constant torsion tau_i of each segment.
    origin : (3,) array_like, keyword-only
        Start point.
    frame : (2, 3) or (3, 3) array_like, optional, keyword-only
        Start frame, rows T, N[, B] (default the identity).

    Returns
    -------
    HelixSpline

    Raises
    ------
    ValueError
        For bad arrays, or a segment that turns more than ``MAX_SEGMENT_TURN`` radians.

    Notes
    -----
    Frames chain as F_{i+1} = E_i^T F_i and points as p_{i+1} = p_i + F_i^T H_i (6.3.10),
    with E and H of (6.3.5)-(6.3.6) (Wang & Wang, Computational Geometry, §6.3.2).

    Examples
    --------
    >>> import numpy as np
    >>> h = helix_spline([0, 2 * np.pi * np.sqrt(2)], [0.5], [0.5])  # one turn, radius 1, pitch 2 pi
    >>> np.round(h.radii, 12).tolist(), np.round(h.pitches / np.pi, 12).tolist()
    ([1.0], [2.0])
    >>> end = h.evaluate(h.total_length)  # one pitch along the axis from the start
    >>> np.allclose(end, 2 * np.pi * h.axes[0]), np.round(h.axes[0], 12).tolist()
    (True, [0.707106781187, 0.0, 0.707106781187])
    """
    b = _as_breaks(breaks)
    m = len(b) - 1
    k, tau = _as_curvatures(curvatures, m), _as_segment_values(torsions, m, "torsions")
    f0 = _as_frame(frame)
    p0 = _as_vector3(origin, "origin")
    _check_turns(b, k, tau)
    e, h = transport(k, tau, np.diff(b))
    # rows-T,N,B frames F_i = (E_0 ... E_{i-1})^T F_0: prefix products of F_0^T, E_0, E_1, ...
    frames = np.swapaxes(_prefix_products(np.concatenate([f0.T[None], e[:-1]])), 1, 2)
    steps = np.einsum("mi,mij->mj", h, frames)  # p_{i+1} = p_i + F_i^T H_i
    starts = p0 + np.concatenate([np.zeros((1, 3)), np.cumsum(steps[:-1], axis=0)])
    spline = HelixSpline._chained(b, k, tau, starts, frames)
    _check_finite("helix spline", starts, frames, *spline._ends)
    return spline


def _sample_natural(fun, xi, name):
    if callable(fun):
        v = np.asarray(fun(xi), dtype=float)
    else:
        v = np.asarray(fun, dtype=float)
    try:
        v = np.broadcast_to(v, xi.shape).astype(float)
    except ValueError:
        raise ValueError(f"{name}(s) must return one value per s, "
                         f"got shape {v.shape} for {xi.shape}") from None
    bad = ~np.isfinite(v)
    if bad.any():
        raise ValueError(f"{name}(s) is not finite at s = {shown(xi[bad][0])}")
    return v


def _graded_breaks(curvature, torsion, length, m):
    """m pieces that equidistribute |k' tau - k tau'|^(1/3) (plus 1% of its mean).

    A constant-(k, tau) piece of length h sampled at its midpoint misses the frame
    transport by the Magnus term h^3 [A, A'] / 12 + O(h^3 A''), and [A, A'] is a multiple
    of k tau' - k' tau; measured by differences on a grid twice as fine as the pieces.
    """
    s = np.linspace(0.0, length, 2 * m + 1)
    k = _sample_natural(curvature, s, "curvature")
    tau = _sample_natural(torsion, s, "torsion")
    c = np.abs(np.diff(k) * (tau[1:] + tau[:-1]) - (k[1:] + k[:-1]) * np.diff(tau))  # per cell
    cum = np.concatenate([[0.0], np.cumsum(np.cbrt(c + 0.01 * c.mean() + np.finfo(float).tiny))])
    b = np.interp(np.linspace(0.0, cum[-1], m + 1), cum, s)
    b[0], b[-1] = 0.0, length
    return b


def helix_spline_from_natural(curvature, torsion, length, segments, *, sample="midpoint",
                              graded=False, origin=(0.0, 0.0, 0.0), frame=None):
    """Helix-spline approximation of the curve of natural equations k(s) > 0, tau(s).

    Parameters
    ----------
    curvature, torsion : callable or float
        k(s) and tau(s), callables of an array of s (or constants).
    length : float
        Arc length; the curve is s in [0, length].
    segments : int or (m+1,) array_like
        A count (equal pieces, or graded by the local error when ``graded``) or the breaks
        from 0 to ``length``.
    sample : {"midpoint", "left", "right"} or (m,) array_like, keyword-only
        Where k and tau of each piece are sampled: xi_i (midpoint: second order).
    graded : bool, keyword-only
        Equidistribute the local error |k' tau - k tau'|^(1/3) instead of equal pieces.
    origin, frame : keyword-only
        As for :func:`helix_spline`.

    Returns
    -------
    HelixSpline

    Raises
    ------
    ValueError
        For a length that is not > 0, bad segments or samples, or a curvature that is not
        > 0 (or not finite) at a sample.

    Notes
    -----
    Definition 6.3.4 and the error bound of Theorem 6.3.3 (Wang & Wang, Computational
    Geometry, §6.3.2): piece i is the helix of k(xi_i), tau(xi_i).
    :func:`helix_error_estimate` measures the error against a finer spline.

    Examples
    --------
    >>> h = helix_spline_from_natural(lambda s: 0.2 + 0.01 * s, 0.1, 30.0, 60)
    >>> len(h), h.total_length
    (60, 30.0)
    >>> round(float(h.curvatures[0]), 6)  # k at the first midpoint, s = 0.25
    0.2025
    """
    length = float(length)
    if not (np.isfinite(length) and length > 0):
        raise ValueError(f"length must be a finite number > 0, got {shown(length)}")
    if np.ndim(segments) == 0:
        m = int(segments)
        if m < 1 or m != segments:
            raise ValueError(f"segments must be a positive integer or an array of breaks, got {shown(segments)}")
        b = _graded_breaks(curvature, torsion, length, m) if graded else np.linspace(0.0, length, m + 1)
    else:
        if graded:
            raise ValueError("graded=True needs a segment count, not breaks")
        b = _as_breaks(segments)
        if abs(b[0]) > 1e-12 * length or abs(b[-1] - length) > 1e-12 * length:
            raise ValueError(f"segments: breaks must run from 0 to length = {length}, got {b[0]}..{b[-1]}")
    if isinstance(sample, str):
        weights = {"midpoint": 0.5, "left": 0.0, "right": 1.0}
        if sample not in weights:
            raise ValueError(f"sample must be 'midpoint', 'left', 'right' or an array, got {shown(sample)}")
        xi = b[:-1] + weights[sample] * np.diff(b)
    else:
        xi = _as_segment_values(sample, len(b) - 1, "sample")
        out = (xi < b[:-1]) | (xi > b[1:])
        if out.any():
            i = int(np.argmax(out))
            raise ValueError(f"sample: xi[{i}] = {shown(xi[i])} is outside its piece [{b[i]}, {b[i + 1]}]")
    k = _sample_natural(curvature, xi, "curvature")
    if (k <= 0).any():
        raise ValueError(f"curvature(s) must be > 0 for a helix spline; "
                         f"it is {shown(k[k <= 0][0])} at s = {shown(xi[k <= 0][0])}")
    tau = _sample_natural(torsion, xi, "torsion")
    return helix_spline(b, k, tau, origin=origin, frame=frame)


class EquationError(ValueError):
    """A bad ``let`` definition, curvature or torsion expression of :class:`NaturalEquations`.

    The message starts with the field it concerns (``curvature``, ``torsion`` or
    ``let NAME``), so a front end can name its own option.
    """


class NaturalEquations:
    """Curvature k(s) and torsion tau(s) of a space curve given as expressions in s.

    The natural equations of Wang & Wang, Computational Geometry, §6.3.2 (Definition
    6.3.4), typed by a user: ``let`` definitions are evaluated in order, each may use
    ``s``, ``length``, ``pi``, ``e``, the functions of :mod:`geomspline.core.expressions`
    and the definitions before it; the two expressions may use them all.

    Parameters
    ----------
    lets : sequence of (str, str)
        ``(name, expression)`` pairs, in order of evaluation.
    curvature, torsion : str
        Expressions of k(s) and tau(s).
    length : float
        Arc length of the curve (the name ``length`` in the expressions).

    Raises
    ------
    EquationError
        For a name that is not free (a constant, a function, ``s``, ``length`` or one
        defined before) or an expression that does not compile.

    Examples
    --------
    >>> eqs = NaturalEquations([("k0", "0.5")], "k0 + 0.1*s", "0.5*k0", length=2.0)
    >>> eqs.k([0.0, 1.0]).tolist(), float(eqs.tau(2.0))
    ([0.5, 0.6], 0.25)
    """

    def __init__(self, lets, curvature, torsion, length):
        from .core.expressions import CONSTANTS, FUNCTIONS

        names = set(CONSTANTS) | {"s", "length"}
        self.lets = []
        for name, text in lets:
            if not name.isidentifier() or name in FUNCTIONS or name in names:
                raise EquationError(f"let {name}: not a free name for a definition")
            self.lets.append((name, _expression(text, f"let {name}", names)))
            names.add(name)
        self.curvature = _expression(curvature, "curvature", names)
        self.torsion = _expression(torsion, "torsion", names)
        self.length = length

    def namespace(self, s):
        """The values of ``s``, ``length`` and every ``let`` definition at ``s``."""
        ns = {"s": np.asarray(s, float), "length": self.length}
        for name, expr in self.lets:
            ns[name] = expr(ns)
        return ns

    def k(self, s):
        """Curvature at arc length ``s`` (array in, array out)."""
        return _numeric(self.curvature(self.namespace(s)), "curvature", self.curvature.text)

    def tau(self, s):
        """Torsion at arc length ``s`` (array in, array out)."""
        return _numeric(self.torsion(self.namespace(s)), "torsion", self.torsion.text)


def _expression(text, where, names):
    from .core.expressions import Expression

    try:
        return Expression(text, names)
    except ValueError as exc:
        raise EquationError(f"{where}: {exc}") from None


def _numeric(value, field, text):
    """An expression's value as floats; a bare function name (``sin``) is an EquationError."""
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise EquationError(f"{field} {shown(text)} is not a number (a function needs its argument, "
                            "e.g. sin(s))") from None


#: the finer spline of :func:`helix_error_estimate` has this many times more segments
ERROR_REFINEMENT = 8


def helix_error_estimate(helix, curvature, torsion, *, refine=ERROR_REFINEMENT):
    """Largest distance of ``helix`` from the helix spline of ``refine`` times as many
    equal segments of the same natural equations.

    The helix spline converges to the curve as its pieces shrink (Wang & Wang,
    Computational Geometry, §6.3.2, Theorem 6.3.3), so the distance to a much finer one
    estimates the error against the curve itself.

    Parameters
    ----------
    helix : HelixSpline
        A spline of ``curvature`` and ``torsion`` starting at the origin with the
        identity frame (as :func:`helix_spline_from_natural` makes by default).
    curvature, torsion : callable or float
        The natural equations k(s), tau(s), as for :func:`helix_spline_from_natural`.
    refine : int, keyword-only
        Segments of the finer spline per segment of ``helix`` (default 8).

    Returns
    -------
    float
        The largest distance, over 20 points a segment, between the two splines.

    Examples
    --------
    >>> h = helix_spline_from_natural(lambda s: 0.5 + 0.1 * s, 0.2, 10.0, 20)
    >>> err = helix_error_estimate(h, lambda s: 0.5 + 0.1 * s, 0.2)
    >>> 0 < err < 0.01
    True
    """
    m = len(helix.lengths)
    length = float(helix.breaks[-1])
    fine = helix_spline_from_natural(curvature, torsion, length, int(refine) * m)
    s = np.linspace(0.0, length, 20 * m + 1)
    return float(np.max(np.linalg.norm(helix.evaluate(s) - fine.evaluate(s), axis=1)))


def natural_helix(equations, length, segments, graded=False):
    """Helix spline of natural equations and its error estimate.

    Parameters
    ----------
    equations : NaturalEquations or object
        Anything with methods ``k(s)`` and ``tau(s)``.
    length : float
        Arc length.
    segments : int
        Number of helix segments.
    graded : bool
        Grade the pieces by the local error (see :func:`helix_spline_from_natural`).

    Returns
    -------
    helix : HelixSpline
    deviation : float
        :func:`helix_error_estimate` of it.

    Examples
    --------
    >>> eqs = NaturalEquations([], "1", "0.5", length=3.0)
    >>> helix, deviation = natural_helix(eqs, 3.0, 12)
    >>> len(helix.lengths), deviation < 1e-9  # constant k, tau: every spline is exact
    (12, True)
    """
    helix = helix_spline_from_natural(equations.k, equations.tau, length, segments, graded=graded)
    return helix, helix_error_estimate(helix, equations.k, equations.tau)
