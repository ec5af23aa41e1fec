"""Shared input checks: every public function validates through these, so a CAD user
gets one clear ``ValueError`` that says what is wrong and where."""

import numpy as np


def _complex(values):
    """True if ``values`` holds complex numbers (np.array(..., float) would drop their
    imaginary parts with only a warning)."""
    try:
        a = np.asarray(values)
    except (TypeError, ValueError):
        return False
    if a.dtype == object:
        return any(isinstance(v, complex) for v in a.ravel())
    return np.iscomplexobj(a)


def as_points(points, *, name="points", min_points=2, closed=False, dim=2):
    """Return ``points`` as a float ``(n, dim)`` array or raise ``ValueError``.

    Rejects NaN/inf, a wrong shape, fewer than ``min_points`` points (3 when
    ``closed``) and repeated consecutive points (naming the index).  For a closed
    curve a last point equal to the first is dropped.
    """
    if _complex(points):
        raise ValueError(f"{name}: complex numbers are not coordinates (give (n, {dim}) real values)")
    try:
        p = np.array(points, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: cannot be read as an array of numbers ({exc})") from None
    if p.ndim != 2 or p.shape[1] != dim:
        raise ValueError(f"{name}: expected shape (n, {dim}), got {p.shape}")
    bad = ~np.isfinite(p).all(axis=1)
    if bad.any():
        raise ValueError(f"{name}: non-finite coordinates (NaN or inf) at index {int(np.argmax(bad))}")
    if closed and len(p) > 1 and np.array_equal(p[0], p[-1]):
        p = p[:-1]
    need = max(min_points, 3) if closed else min_points
    if len(p) < need:
        kind = "a closed curve" if closed else "this"
        raise ValueError(f"{name}: {kind} needs at least {need} distinct points, got {len(p)}")
    step = np.diff(np.vstack([p, p[:1]]) if closed else p, axis=0)
    scale = max(float(np.abs(p).max()), np.finfo(float).tiny)
    same = np.abs(step).max(axis=1) <= 1e-14 * scale
    if same.any():
        i = int(np.argmax(same))
        j = (i + 1) % len(p)
        raise ValueError(f"{name}: points {i} and {j} coincide (repeated consecutive point)")
    return p


def as_unit_vector(v, *, name="tangent", dim=2):
    """Return ``v`` normalised to unit length; ``ValueError`` for zero, NaN or bad shape."""
    try:
        a = np.array(v, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: cannot be read as a vector") from None
    if a.shape != (dim,):
        raise ValueError(f"{name}: expected a {dim}-vector, got shape {a.shape}")
    if not np.isfinite(a).all():
        raise ValueError(f"{name}: non-finite components {a.tolist()}")
    n = float(np.linalg.norm(a))
    if n == 0.0:
        raise ValueError(f"{name}: zero-length vector")
    return a / n


def as_unit_vectors(v, n, *, name="tangents", dim=2):
    """Return ``(n, dim)`` unit vectors from ``v``; ``ValueError`` naming a bad row."""
    a = np.array(v, dtype=float)
    if a.shape != (n, dim):
        raise ValueError(f"{name}: expected shape ({n}, {dim}), got {a.shape}")
    bad = ~np.isfinite(a).all(axis=1)
    if bad.any():
        raise ValueError(f"{name}: non-finite vector at index {int(np.argmax(bad))}")
    norm = np.sqrt((a * a).sum(axis=1))
    if (norm == 0).any():
        raise ValueError(f"{name}: zero-length vector at index {int(np.argmax(norm == 0))}")
    return a / norm[:, None]


def positive(value, name):
    """Return ``value`` as a float, ``ValueError`` unless it is finite and > 0."""
    v = float(value)
    if not np.isfinite(v) or v <= 0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return v


def as_increasing(values, name, *, what="values"):
    """Return ``values`` as a float 1-D array of at least 2 strictly increasing finite
    numbers, or raise ``ValueError`` naming the offending index."""
    x = np.array(values, dtype=float)
    if x.ndim != 1 or len(x) < 2:
        raise ValueError(f"{name}: expected a 1-D array of at least 2 {what}, got shape {x.shape}")
    bad = ~np.isfinite(x)
    if bad.any():
        raise ValueError(f"{name}: non-finite value at index {int(np.argmax(bad))}")
    d = np.diff(x)
    if (d <= 0).any():
        i = int(np.argmax(d <= 0))
        raise ValueError(f"{name}: must increase strictly; "
                         f"{name}[{i + 1}] = {x[i + 1]!r} <= {name}[{i}] = {x[i]!r}")
    return x
