"""Point files in: CSV, whitespace-separated XYZ/TXT, DXF polylines; CSV points out.

Text files hold one point per line; ``#`` starts a comment, blank lines are skipped and
a first line with no number in it is taken as a header (one with some numbers and a
non-number is an error, not a header).  Fields are separated by commas,
semicolons or white space.  DXF files are read with ezdxf (imported only then).
Every problem raises ``InputError`` naming the file and, where there is one, the line.
"""

import os
import re
from dataclasses import dataclass

import numpy as np

__all__ = ["InputError", "Curve", "read_curve", "read_points", "write_points"]

_SPLIT = re.compile(r"[,;\s]+")


class InputError(ValueError):
    """A problem in an input file: ``str()`` is ``FILE:LINE: message``."""

    def __init__(self, path, message, line=None):
        self.path, self.line, self.message = os.fspath(path), line, message
        where = self.path if line is None else f"{self.path}:{line}"
        super().__init__(f"{where}: {message}")


@dataclass
class Curve:
    """Points read from a file and whether the curve is closed.

    ``lines`` holds the file line of each point (text files); for DXF it is None and
    ``entity`` names the polyline the points came from.
    """

    points: np.ndarray
    lines: np.ndarray = None
    closed: bool = False
    entity: str = ""


def read_curve(path, *, columns=None, dim=2, min_points=2):
    """Read points from ``path`` -> ``Curve`` with ``(n, dim)`` points.

    ``columns`` picks the fields used as coordinates (0-based, e.g. ``(1, 2)``); by
    default the first ``dim``.  A third coordinate of a planar curve (``dim=2``) must be
    constant: a varying one is an error rather than silently dropped.  DXF files give
    the first LWPOLYLINE / POLYLINE / SPLINE of the model space, closed when it is.
    """
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise InputError(path, "no such file" if not os.path.exists(path) else "not a file")
    if path.lower().endswith(".dxf"):
        curve = _read_dxf(path, dim)
    else:
        curve = _read_text(path, columns, dim)
    _check(path, curve, min_points)
    return curve


def read_points(path, **options):
    """``read_curve(path, **options).points``."""
    return read_curve(path, **options).points


def _read_text(path, columns, dim):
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
            raise InputError(path, f"--columns needs {dim} column numbers, got {len(cols)}")
        if max(cols) >= width or min(cols) < 0:
            raise InputError(path, f"--columns {','.join(map(str, cols))}: the file has columns 0..{width - 1}")
        if len(set(cols)) != len(cols):
            twice = next(c for c in cols if cols.count(c) > 1)
            raise InputError(path, f"--columns {','.join(map(str, cols))}: column {twice} is given twice", int(lines[0]))
        return data[:, cols]
    if width < dim:
        raise InputError(path, f"expected at least {dim} numbers per point, got {width}", int(lines[0]))
    extra = data[:, dim:]
    if dim == 2 and width == 3:
        varies = np.abs(extra[:, 0] - extra[0, 0]) > 1e-12 * max(1.0, np.abs(extra).max())
        if varies.any():
            raise InputError(path, "the third coordinate varies: this is not a planar x y curve "
                             "(pick two columns with --columns)", int(lines[np.argmax(varies)]))
    elif width > dim:
        raise InputError(path, f"expected {dim} numbers per point, got {width} (pick columns with --columns)",
                         int(lines[0]))
    return data[:, :dim]


def _read_dxf(path, dim):
    try:
        import ezdxf
    except ImportError:
        raise InputError(path, "reading DXF needs ezdxf (pip install ezdxf)") from None
    try:
        doc = ezdxf.readfile(path)
    except (OSError, ezdxf.DXFError) as exc:
        raise InputError(path, f"not a readable DXF file ({exc})") from None
    for entity in doc.modelspace():
        kind = entity.dxftype()
        if kind == "LWPOLYLINE":
            xy = np.array([p[:2] for p in entity.get_points("xy")], dtype=float)
            pts = np.column_stack([xy, np.full(len(xy), float(entity.dxf.elevation))])
            closed = bool(entity.closed)
        elif kind == "POLYLINE":
            pts = np.array([tuple(v.dxf.location) for v in entity.vertices], dtype=float)
            closed = bool(entity.is_closed)
        elif kind == "SPLINE":
            pts = np.array(entity.fit_points if entity.fit_point_count() else entity.control_points, dtype=float)
            closed = bool(entity.closed)
        else:
            continue
        name = f"{kind} #{entity.dxf.handle}"  # ezdxf keeps handles, not line numbers
        if pts.size == 0:
            raise InputError(path, f"{name} has no vertices")
        if dim == 2:
            if np.ptp(pts[:, 2]) > 1e-12 * max(1.0, np.abs(pts).max()):
                raise InputError(path, f"{name} is not in a plane z = const")
            pts = pts[:, :2]
        return Curve(pts, None, closed, name)
    raise InputError(path, "no LWPOLYLINE, POLYLINE or SPLINE in the model space")


def _check(path, curve, min_points):
    p = curve.points
    if curve.closed and len(p) > 1 and np.array_equal(p[0], p[-1]):
        curve.points = p = p[:-1]
    if len(p) < min_points:
        raise InputError(path, f"need at least {min_points} points, got {len(p)}")
    scale = max(float(np.abs(p).max()), np.finfo(float).tiny)
    same = np.flatnonzero(np.abs(np.diff(p, axis=0)).max(axis=1) <= 1e-14 * scale)
    if len(same):
        i = int(same[0])
        if curve.lines is None:
            raise InputError(path, f"{curve.entity}: vertex {i + 1} repeats vertex {i}")
        raise InputError(path, f"point repeats the one on line {curve.lines[i]}", int(curve.lines[i + 1]))


def write_points(path, points, *, header=None):
    """Write points ``(n, d)`` as CSV with full precision; ``header`` names the columns."""
    p = np.asarray(points, dtype=float)
    names = header or ["x", "y", "z"][: p.shape[1]]
    np.savetxt(path, p, delimiter=",", header=",".join(names), comments="", fmt="%.17g")
