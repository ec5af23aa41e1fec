"""Shared input checks: every public function validates through these, so a CAD user
gets one clear ``ValueError`` that says what is wrong and where."""

import os

import numpy as np

#: largest coordinate magnitude accepted: beyond it squares, curvatures and energies leave
#: the float range (fairing overflows near 1e30); rescale such data (other units)
MAX_COORDINATE = 1e15


class InputError(ValueError):
    """A problem in an input file: ``str()`` is ``FILE:LINE: message``.

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    message : str
        What is wrong; with ``keyword``, each ``{}`` in it stands for the keyword's name.
    line : int, optional
        The 1-based line, where there is one.
    keyword : str, optional, keyword-only
        The keyword argument at fault, if any: a front end names its own option for it
        with :meth:`naming`.

    Examples
    --------
    >>> str(InputError("points.csv", "not a number: 'x'", 3))
    "points.csv:3: not a number: 'x'"
    >>> error = InputError("p.csv", "{} 0,0: column 0 is given twice", keyword="columns")
    >>> str(error), str(error.naming("--columns"))
    ('p.csv: columns 0,0: column 0 is given twice', 'p.csv: --columns 0,0: column 0 is given twice')
    """

    def __init__(self, path, message, line=None, *, keyword=None):
        self.path, self.line, self.keyword, self.template = os.fspath(path), line, keyword, message
        self.message = message if keyword is None else message.replace("{}", keyword)
        where = self.path if line is None else f"{self.path}:{line}"
        super().__init__(f"{where}: {self.message}")

    def naming(self, name):
        """The same error with ``name`` (e.g. a command-line flag) for the keyword."""
        return self if self.keyword is None else InputError(self.path, self.template.replace("{}", name), self.line)

    def __reduce__(self):  # raised on a dask worker, re-raised on the client
        return _input_error, (self.path, self.template, self.line, self.keyword)


def _input_error(path, message, line, keyword):
    return InputError(path, message, line, keyword=keyword)


def too_large(values):
    """Index of the first row of ``values`` (n, d) with a coordinate beyond
    ``MAX_COORDINATE`` in magnitude, or None.

    Examples
    --------
    >>> too_large([[0, 1], [2e300, 0]]), too_large([[0, 1]])
    (1, None)
    """
    big = (np.abs(np.asarray(values, dtype=float)) > MAX_COORDINATE).reshape(len(values), -1).any(axis=1)
    return int(np.argmax(big)) if big.any() else None


def too_large_text(value, what="coordinate"):
    """The message for a coordinate (``what``) beyond ``MAX_COORDINATE``."""
    return (f"{what} {value:.3g} is beyond +-{MAX_COORDINATE:.0e} (the float range would overflow): "
            "rescale the data, e.g. to other units")


def _check_size(values, name, what="coordinate"):
    i = too_large(values)
    if i is not None:
        row = np.asarray(values, dtype=float).reshape(len(values), -1)[i]
        raise ValueError(f"{name}: {too_large_text(float(row[np.argmax(np.abs(row))]), f'{what} at index {i}:')}")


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


def shown(value):
    """``repr`` of a value with numpy scalars (also inside tuples and lists) written as
    plain Python numbers, for messages: ``3.0``, never ``np.float64(3.0)``.

    Examples
    --------
    >>> shown(np.float64(3.0)), shown((np.int64(2), 0.5)), shown("x")
    ('3.0', '(2, 0.5)', "'x'")
    """
    if isinstance(value, np.generic):
        return repr(value.item())
    if isinstance(value, np.ndarray):
        return repr(value.tolist())
    if isinstance(value, (tuple, list)):
        items = ", ".join(shown(v) for v in value)
        return f"({items}{',' if len(value) == 1 else ''})" if isinstance(value, tuple) else f"[{items}]"
    return repr(value)


def as_points(points, *, name="points", min_points=2, closed=False, dim=2):
    """Return ``points`` as a float ``(n, dim)`` array or raise ``ValueError``.

    Parameters
    ----------
    points : array_like
        The points.
    name : str, keyword-only
        Named in the messages.
    min_points : int, keyword-only
        Fewest points (3 when ``closed``).
    closed : bool, keyword-only
        A closed curve: a last point equal to the first is dropped.
    dim : int, keyword-only
        Coordinates per point.

    Returns
    -------
    (n, dim) ndarray

    Raises
    ------
    ValueError
        For complex or non-numeric values, NaN/inf, coordinates beyond ``MAX_COORDINATE``,
        a wrong shape, too few points and repeated consecutive points (naming the index).

    Examples
    --------
    >>> as_points([[0, 0], [1, 0], [1, 1], [0, 0]], closed=True).tolist()
    [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]
    >>> as_points([[0, 0], [0, 0], [1, 1]])
    Traceback (most recent call last):
    ...
    ValueError: points: points 0 and 1 coincide (repeated consecutive point)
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
    _check_size(p, name)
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
    """Return ``v`` normalised to unit length; ``ValueError`` for zero, NaN or a bad shape.

    Examples
    --------
    >>> as_unit_vector([3, 4]).tolist()
    [0.6, 0.8]
    """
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
    """Return ``(n, dim)`` unit vectors from ``v``; ``ValueError`` naming a bad row.

    Examples
    --------
    >>> as_unit_vectors([[2, 0], [0, -5]], 2).tolist()
    [[1.0, 0.0], [0.0, -1.0]]
    """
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
    """Return ``value`` as a float; ``ValueError`` unless it is finite and > 0.

    Examples
    --------
    >>> positive("0.5", "tol")
    0.5
    >>> positive(0, "tol")
    Traceback (most recent call last):
    ...
    ValueError: tol must be a finite number > 0, got 0
    """
    v = float(value)
    if not np.isfinite(v) or v <= 0:
        raise ValueError(f"{name} must be a finite number > 0, got {shown(value)}")
    return v


def non_negative(value, name):
    """Return the number ``value`` as a float; ``ValueError`` unless it is a real number
    (not a bool or a string), finite and >= 0.

    Examples
    --------
    >>> non_negative(0, "noise")
    0.0
    >>> non_negative(-1e-9, "noise")
    Traceback (most recent call last):
    ...
    ValueError: noise must be a finite number >= 0, got -1e-09
    """
    number = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    if not (number and np.isfinite(value) and value >= 0):
        raise ValueError(f"{name} must be a finite number >= 0, got {shown(value)}")
    return float(value)


def as_increasing(values, name, *, what="values"):
    """Return ``values`` as a float 1-D array of at least 2 strictly increasing finite
    numbers, or raise ``ValueError`` naming the offending index.

    Examples
    --------
    >>> as_increasing([0, 1, 1], "breaks")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: breaks: must increase strictly; breaks[2] = ... <= breaks[1] = ...
    """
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
                         f"{name}[{i + 1}] = {shown(x[i + 1])} <= {name}[{i}] = {shown(x[i])}")
    return x


# -- scattered data (geomspline.scattered) ----------------------------------------
def as_sites(xy, name="xy") -> np.ndarray:
    """Return scattered-data sites as a float ``(N, 2)`` array; ``ValueError`` for complex or
    non-numeric values or another shape (finiteness is checked by :func:`as_scattered_data`).

    Examples
    --------
    >>> as_sites([[0, 1], [2, 3]]).shape
    (2, 2)
    """
    if _complex(xy):
        raise ValueError(f"{name}: complex numbers are not coordinates")
    try:
        a = np.asarray(xy, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a numeric array of shape (N, 2): {exc}") from None
    if a.ndim != 2 or a.shape[1] != 2:
        raise ValueError(f"{name} must have shape (N, 2), got shape {a.shape}")
    return a


def _list_indices(idx, limit=8) -> str:
    idx = [int(i) for i in idx]
    s = ", ".join(str(i) for i in idx[:limit])
    return s + (", ..." if len(idx) > limit else "")


def _duplicate_groups(xy: np.ndarray) -> list[list[int]]:
    """Groups (lists of indices, ascending) of exactly coincident sites."""
    ox = np.argsort(xy[:, 0], kind="stable")
    xs = xy[ox, 0]
    eqx = xs[1:] == xs[:-1]
    if not eqx.any():  # the common case: all x distinct, one sort suffices
        return []
    # only sites sharing their x with another site can be duplicates
    cand = np.zeros(len(xs), dtype=bool)
    cand[1:] |= eqx
    cand[:-1] |= eqx
    sub = ox[cand]
    order = sub[np.lexsort((xy[sub, 1], xy[sub, 0]))]
    s = xy[order]
    same = (s[1:, 0] == s[:-1, 0]) & (s[1:, 1] == s[:-1, 1])
    if not same.any():
        return []
    groups: list[list[int]] = []
    k = np.flatnonzero(same)
    starts = k[np.r_[True, np.diff(k) > 1]]  # runs of equal neighbours: one group each
    for st in starts:
        en = st + 1
        while en < len(same) and same[en]:
            en += 1
        groups.append(sorted(int(i) for i in order[st:en + 1]))
    groups.sort()
    return groups


def as_scattered_data(xy, f, *, min_points: int):
    """Check scattered data z = F(x, y): sites ``xy`` (N, 2) and values ``f`` (N,).

    Parameters
    ----------
    xy : (N, 2) array_like
    f : (N,) array_like
    min_points : int, keyword-only
        Fewest sites (1 for Shepard, 3 for a thin-plate spline).

    Returns
    -------
    xy, f : contiguous float ndarray

    Raises
    ------
    ValueError
        For complex values, wrong shapes or lengths, too few sites, NaN/inf (naming the
        indices) or exactly coincident sites (naming each group).

    Examples
    --------
    >>> as_scattered_data([[0, 0], [1, 0], [0, 0]], [1, 2, 3], min_points=1)
    Traceback (most recent call last):
    ...
    ValueError: duplicate sites: points 0 and 2 are all at (0, 0); remove or average them
    """
    xy = as_sites(xy)
    if _complex(f):
        raise ValueError("f: complex values (a surface z = F(x, y) takes real values)")
    try:
        f = np.asarray(f, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"f must be a numeric array of shape (N,): {exc}") from None
    if f.ndim != 1:
        raise ValueError(f"f must have shape (N,), got shape {f.shape}")
    n = xy.shape[0]
    if f.shape[0] != n:
        raise ValueError(f"mismatched lengths: xy has {n} points but f has {f.shape[0]} values")
    if n < min_points:
        raise ValueError(f"at least {min_points} data points are needed, got {n}")
    bad = ~np.isfinite(xy).all(axis=1)
    if bad.any():
        raise ValueError("xy contains NaN or inf at index " + _list_indices(np.flatnonzero(bad)))
    bad = ~np.isfinite(f)
    if bad.any():
        raise ValueError("f contains NaN or inf at index " + _list_indices(np.flatnonzero(bad)))
    _check_size(xy, "xy")
    _check_size(f, "f", "value")
    groups = _duplicate_groups(xy)
    if groups:
        parts = []
        for g in groups[:5]:
            p = xy[g[0]]
            parts.append("points " + " and ".join(str(i) for i in g)
                         + f" are all at ({p[0]:.17g}, {p[1]:.17g})")
        more = f" (and {len(groups) - 5} more groups)" if len(groups) > 5 else ""
        raise ValueError("duplicate sites: " + "; ".join(parts) + more
                         + "; remove or average them")
    return np.ascontiguousarray(xy), np.ascontiguousarray(f)


def as_smoothing(smoothing, n: int):
    """Return a smoothing parameter (a scalar, or one value per site), finite and >= 0.

    Examples
    --------
    >>> as_smoothing(0.5, 10), as_smoothing([0.0, 1.0], 2).tolist()
    (0.5, [0.0, 1.0])
    """
    s = np.asarray(smoothing, dtype=float)
    if s.ndim > 1 or (s.ndim == 1 and s.shape[0] != n):
        raise ValueError(f"smoothing must be a scalar or have shape ({n},), got shape {s.shape}")
    if not np.all(np.isfinite(s)) or np.any(s < 0):
        raise ValueError("smoothing must be finite and >= 0")
    return float(s) if s.ndim == 0 else np.ascontiguousarray(s)


def as_query_points(xy):
    """Query points (..., 2) -> (a contiguous (M, 2) array, the leading shape).

    Examples
    --------
    >>> q, lead = as_query_points([[[0, 0], [1, 1], [2, 2]]])
    >>> q.shape, lead
    ((3, 2), (1, 3))
    """
    try:
        q = np.asarray(xy, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"query points must be numeric, shape (..., 2): {exc}") from None
    if q.ndim == 0 or q.shape[-1] != 2:
        raise ValueError(f"query points must have shape (..., 2), got shape {q.shape}")
    lead = q.shape[:-1]
    q = np.ascontiguousarray(q.reshape(-1, 2))
    if not np.isfinite(q).all():
        raise ValueError("query points contain NaN or inf at index "
                         + _list_indices(np.flatnonzero(~np.isfinite(q).all(axis=1))))
    return q, lead


def finite_surface_values(out, q):
    """Return ``out``, or raise ``ValueError`` naming the first query point ``q[i]`` whose
    value is not finite (the surface is out of floating-point range there).
    """
    bad = ~np.isfinite(out)
    if bad.any():
        i = int(np.argmax(bad))
        raise ValueError(f"the surface is not finite at query point {i} ({q[i, 0]:.6g}, {q[i, 1]:.6g}): "
                         "out of floating-point range")
    return out
