"""Text point files: CSV, whitespace-separated XYZ/TXT in; CSV out.

One point per line; ``#`` starts a comment, blank lines are skipped and a first line
with no number in it is taken as a header (one with some numbers and a non-number is an
error, not a header).  Fields are separated by commas, semicolons or white space.
Every problem raises ``InputError`` naming the file and, where there is one, the line.
"""

import re
from dataclasses import dataclass

import numpy as np

from ..core.validation import InputError, too_large, too_large_text
from .files import atomic_path

_SPLIT = re.compile(r"[,;\s]+")

@dataclass
class Curve:
    """Points read from a file and whether the curve is closed.

    Attributes
    ----------
    points : (n, dim) ndarray
        The points.
    lines : (n,) ndarray or None
        The file line of each point (text files); None for DXF.
    closed : bool
        True when the file says the curve is closed (a closed DXF polyline).
    entity : str
        The DXF entity the points came from ("" for text files).
    """

    points: np.ndarray
    lines: np.ndarray = None
    closed: bool = False
    entity: str = ""


def read_text(path, columns, dim):
    """The Curve of a text point file (its points, their file lines)."""
    rows, lines = [], []
    width = None
    first = True
    try:
        with open(path, encoding="utf-8-sig") as f:
            for number, raw in enumerate(f, start=1):
                text = raw.split("#", 1)[0].strip()
                if not text:
                    continue
                header, first = first, False
                fields = [x for x in _SPLIT.split(text) if x]
                try:
                    values = [float(x) for x in fields]
                except ValueError:
                    # a header names its columns: no field of it is a number (a first row
                    # with some numbers and a typo is data misread, not a header)
                    if header and not any(_is_number(x) for x in fields):
                        continue
                    bad = next(x for x in fields if not _is_number(x))
                    raise InputError(path, f"not a number: {bad!r}", number) from None
                if width is None:
                    width = len(values)
                elif len(values) != width:
                    raise InputError(path, f"expected {width} fields like the first point, got {len(values)}", number)
                rows.append(values)
                lines.append(number)
    except UnicodeDecodeError:
        raise InputError(path, "not a text point file (CSV, XYZ, TXT) or a DXF") from None
    if not rows:
        raise InputError(path, "no points in file")
    data = np.array(rows, dtype=float)
    lines = np.array(lines)
    bad = ~np.isfinite(data).all(axis=1)
    if bad.any():
        raise InputError(path, "non-finite coordinate (nan or inf)", int(lines[np.argmax(bad)]))
    return Curve(_pick_columns(path, data, lines, columns, dim), lines)


def _is_number(text):
    try:
        float(text)
    except ValueError:
        return False
    return True


def _pick_columns(path, data, lines, columns, dim):
    width = data.shape[1]
    if columns is not None:
        cols = list(columns)
        if len(cols) != dim:
            raise InputError(path, f"{{}} needs {dim} column numbers, got {len(cols)}", keyword="columns")
        if max(cols) >= width or min(cols) < 0:
            raise InputError(path, f"{{}} {','.join(map(str, cols))}: the file has columns 0..{width - 1}",
                             keyword="columns")
        if len(set(cols)) != len(cols):
            twice = next(c for c in cols if cols.count(c) > 1)
            raise InputError(path, f"{{}} {','.join(map(str, cols))}: column {twice} is given twice", int(lines[0]),
                             keyword="columns")
        return data[:, cols]
    if width < dim:
        raise InputError(path, f"expected at least {dim} numbers per point, got {width}", int(lines[0]))
    extra = data[:, dim:]
    if dim == 2 and width == 3:
        varies = np.abs(extra[:, 0] - extra[0, 0]) > 1e-12 * max(1.0, np.abs(extra).max())
        if varies.any():
            raise InputError(path, "the third coordinate varies: this is not a planar x y curve "
                             "(pick two columns with {}=...)", int(lines[np.argmax(varies)]), keyword="columns")
    elif width > dim:
        raise InputError(path, f"expected {dim} numbers per point, got {width} (pick columns with {{}}=...)",
                         int(lines[0]), keyword="columns")
    return data[:, :dim]


def check(path, curve, min_points):
    """Drop a closed curve's repeated last point; InputError for too few points, a
    coordinate beyond the float-safe range or a point that repeats the one before."""
    p = curve.points
    if curve.closed and len(p) > 1 and np.array_equal(p[0], p[-1]):
        curve.points = p = p[:-1]
    if len(p) < min_points:
        raise InputError(path, f"need at least {min_points} points, got {len(p)}")
    big = too_large(p)
    if big is not None:
        text = too_large_text(p[big][np.argmax(np.abs(p[big]))])
        if curve.lines is None:
            raise InputError(path, f"{curve.entity}: {text}")
        raise InputError(path, text, int(curve.lines[big]))
    scale = max(float(np.abs(p).max()), np.finfo(float).tiny)
    same = np.flatnonzero(np.abs(np.diff(p, axis=0)).max(axis=1) <= 1e-14 * scale)
    if len(same):
        i = int(same[0])
        if curve.lines is None:
            raise InputError(path, f"{curve.entity}: vertex {i + 1} repeats vertex {i}")
        raise InputError(path, f"point repeats the one on line {curve.lines[i]}", int(curve.lines[i + 1]))


def write_points(path, points, *, header=None):
    """Write points as CSV with full precision (17 significant digits).

    Parameters
    ----------
    path : str or os.PathLike
        The file to write.
    points : (n, d) array_like
        The points.
    header : sequence of str, optional, keyword-only
        Column names (default x, y[, z]).

    Examples
    --------
    >>> import os, tempfile
    >>> path = os.path.join(tempfile.mkdtemp(), "out.csv")
    >>> write_points(path, [[0.1, 2.0], [3.0, 4.5]])
    >>> open(path).read().splitlines()
    ['x,y', '0.10000000000000001,2', '3,4.5']
    >>> from geomspline.formats import read_points
    >>> read_points(path).tolist()
    [[0.1, 2.0], [3.0, 4.5]]
    """
    p = np.asarray(points, dtype=float)
    names = header or ["x", "y", "z"][: p.shape[1]]
    with atomic_path(path) as tmp:  # whole or not at all, as every writer
        np.savetxt(tmp, p, delimiter=",", header=",".join(names), comments="", fmt="%.17g")


def write_samples(spline, path, *, chord_tol=None):
    """Write points sampled on ``spline`` within ``chord_tol`` (default 1e-4 of its
    length) as CSV; returns the path."""
    write_points(path, spline.sample(tol=chord_tol or 1e-4 * spline.total_length))
    return path
