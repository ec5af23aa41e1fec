"""Free primitive runs: the fewest runs of consecutive vertices, each within tol of one
line or one circle (no tangent condition).  For a sampled drawing they are its lines
and arcs; their count is the least any chain of lines and arcs can have, and their
fits start the G1 fit of ``polish``.
"""

import numpy as np

from ..planar import norm

__all__ = ["Primitive", "free_runs"]


class Primitive:
    """A line (k = 0) or circle fitted to the points of a run: signed curvature ``k``
    in the direction of travel, centre ``c`` (circles) or point ``c`` and direction ``d``
    (lines), and the largest distance of the run's points."""

    def __init__(self, k, c, d, error):
        self.k, self.c, self.d, self.error = k, c, d, error

    def tangent(self, x):
        """Unit tangent in the direction of travel at the point of the primitive nearest x."""
        if self.k == 0:
            return self.d
        r = x - self.c
        t = np.array([-r[1], r[0]]) / np.linalg.norm(r)
        return t if self.k > 0 else -t

    def project(self, x):
        if self.k == 0:
            return self.c + np.dot(x - self.c, self.d) * self.d
        r = x - self.c
        return self.c + r / np.linalg.norm(r) / abs(self.k)


def _line(x):
    m = x.mean(axis=0)
    z = x - m
    d = np.linalg.svd(z, full_matrices=False)[2][0]
    if np.dot(d, x[-1] - x[0]) < 0:
        d = -d
    err = np.abs(z[:, 0] * d[1] - z[:, 1] * d[0]).max()
    return Primitive(0.0, m, d, err)


def _circle(x):
    """Algebraic circle fit: the least singular vector of [|z|^2, z, 1] (z: x centred and
    scaled); None when it degenerates to a line."""
    m = x.mean(axis=0)
    s = max(float(np.abs(x - m).max()), np.finfo(float).tiny)
    z = (x - m) / s
    design = np.column_stack([(z * z).sum(axis=1), z, np.ones(len(z))])
    A, B, C, D = np.linalg.svd(design, full_matrices=len(z) < 4)[2][-1]  # 3 points: the null vector
    if abs(A) < 1e-12:
        return None
    c = -np.array([B, C]) / (2 * A)
    r2 = c @ c - D / A
    if r2 <= 0:
        return None
    r = np.sqrt(r2)
    err = np.abs(norm(z - c) - r).max() * s
    centre = m + c * s
    d = x - centre  # travel direction round the centre: the sum of the turns
    turn = (d[:-1, 0] * d[1:, 1] - d[:-1, 1] * d[1:, 0]).sum()
    return Primitive((1.0 if turn > 0 else -1.0) / (r * s), centre, None, err)


def fit(x, tol, data=None):
    """The line through x if it is within tol, else the fitted circle if it is; else None.
    ``data``: mask of the points that are data (the others lie on chords between them):
    with two or more, only they are fitted."""
    if data is not None and data.sum() >= 2:
        x = x[data]
    if len(x) <= 2:
        return _line(x)
    line = _line(x)
    if line.error <= tol:
        return line
    circle = _circle(x)
    return circle if circle is not None and circle.error <= tol else None


def _longest(q, i, last, tol, data):
    """Largest e <= last with q[i..e] within tol of one primitive (galloping, bisection)."""
    good, step = min(i + 1, last), 2
    while good < last:
        e = min(i + step, last)
        if fit(q[i:e + 1], tol, data[i:e + 1]) is None:
            bad = e
            break
        good, step = e, 2 * step
    else:
        return good
    while bad - good > 1:
        e = (good + bad) // 2
        if fit(q[i:e + 1], tol, data[i:e + 1]) is None:
            bad = e
        else:
            good = e
    return good


def free_runs(q, tol, data, limit=None):
    """Boundaries 0 = b0 < b1 < ... = len(q) - 1 of the fewest runs q[b_i .. b_{i+1}]
    each within tol of a line or circle (greedy farthest runs: optimal, since a part of
    a run fits too), with their primitives; None after ``limit`` runs.  ``data``: mask
    of the data points among q (the fits use those)."""
    last = len(q) - 1
    bounds, prims = [0], []
    while bounds[-1] < last:
        i = bounds[-1]
        e = _longest(q, i, last, tol, data)
        prims.append(fit(q[i:e + 1], tol, data[i:e + 1]) or _line(q[i:e + 1]))
        bounds.append(e)
        if limit is not None and len(prims) > limit:
            return None, None
    return np.array(bounds), prims
