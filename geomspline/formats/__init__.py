"""Files: one module per format, each with its reader, writer and constants -- points
(CSV / XYZ text), dxf, svg, gcode, step (STEP and BREP) -- and one ``read`` and one
``write`` that pick the format by the file's extension.

Every writer that takes arc splines draws the spline's segment table
(:meth:`geomspline.ArcSpline.segments`): one line-or-arc rule and one way of splitting
arcs for all formats.  Every file is written to a temporary name beside the target and
renamed when complete: on an error the target is untouched.  ezdxf and OCP are imported
only when a DXF is read or written, or a STEP / BREP written.
"""

import inspect
import os

from ..core.validation import InputError
from . import dxf, gcode, points, step, svg
from .dxf import write_dxf
from .files import atomic_path, existing_file, sample_tol
from .gcode import FeedWarning, gcode_program, write_gcode
from .points import Curve, write_points
from .step import write_brep, write_step
from .svg import svg_document, svg_path, write_svg

__all__ = ["read", "read_points", "read_arc_splines", "write", "Curve", "InputError", "FeedWarning", "write_points",
           "write_dxf", "svg_path", "svg_document", "write_svg", "gcode_program", "write_gcode", "write_step",
           "write_brep", "atomic_path", "ARC_FILES", "WRITE_FORMATS"]

GCODE_SUFFIXES = (".nc", ".gcode", ".ngc", ".tap")
_ARC_READERS = {".dxf": dxf, ".svg": svg, **dict.fromkeys(GCODE_SUFFIXES, gcode)}
#: extensions read as lines and arcs besides DXF: SVG and G-code
ARC_FILES = tuple(ext for ext in _ARC_READERS if ext != ".dxf")

# per output extension: the writer, and the function whose keyword-only parameters are its options
_WRITERS = {".csv": (points.write_samples,) * 2, ".dxf": (write_dxf,) * 2, ".svg": (write_svg, svg_document),
            **dict.fromkeys(GCODE_SUFFIXES, (write_gcode, gcode_program)),
            ".step": (write_step,) * 2, ".stp": (write_step,) * 2, ".brep": (write_brep,) * 2}
_OPTIONS = {ext: {name for name, p in inspect.signature(f).parameters.items() if p.kind is p.KEYWORD_ONLY}
            for ext, (_, f) in _WRITERS.items()}
#: extensions :func:`write` takes
WRITE_FORMATS = tuple(_WRITERS)


def _suffix(path):
    return os.path.splitext(os.fspath(path))[1].lower()


def read(path, *, columns=None, dim=2, min_points=2):
    """Read the points of a curve from a file.

    Parameters
    ----------
    path : str or os.PathLike
        ``.csv``, ``.xyz`` / ``.txt`` (one point a line, separated by commas, semicolons
        or white space; ``#`` comments, an optional header line), ``.dxf``, ``.svg`` or
        G-code (``.nc``, ``.ngc``, ``.gcode``, ``.tap``).
    columns : sequence of int, optional, keyword-only
        The 0-based fields of a text file used as coordinates (e.g. ``(1, 2)``); default
        the first ``dim``.
    dim : int, keyword-only
        2 (planar, default) or 3.  A third coordinate of a planar curve must be constant:
        a varying one is an error rather than silently dropped.
    min_points : int, keyword-only
        Fewest points accepted (default 2).

    Returns
    -------
    Curve
        The ``(n, dim)`` points, the file line of each, and whether the curve is closed.

    Raises
    ------
    InputError
        Naming the file and line: a missing file, a field that is not a number, too few
        points, a point that repeats the one before.

    Notes
    -----
    A DXF file gives the first LWPOLYLINE / POLYLINE / SPLINE of the model space (bulges
    and SPLINEs sampled on the curve), else the first LINE/ARC chain or CIRCLE, closed when
    it is.  ezdxf is imported only then.  An SVG or G-code file gives its first path (run
    of feed moves), its lines and arcs (:func:`read_arc_splines`) sampled to 1e-5 of its
    size.

    Examples
    --------
    >>> import os, tempfile
    >>> path = os.path.join(tempfile.mkdtemp(), "pts.csv")
    >>> with open(path, "w") as f:
    ...     print("x,y", "0,0", "1,0.5", "2,0", sep=chr(10), file=f)
    >>> curve = read(path)
    >>> curve.points.tolist(), curve.lines.tolist(), curve.closed
    ([[0.0, 0.0], [1.0, 0.5], [2.0, 0.0]], [2, 3, 4], False)
    """
    path = existing_file(path)
    fmt = _ARC_READERS.get(_suffix(path))
    if fmt is dxf:
        curve = dxf.read_curve(path, dim)
    elif fmt is not None:
        if dim != 2:
            raise InputError(path, "an SVG or G-code file holds planar paths, not x y z points")
        spline = fmt.read_arc_splines(path)[0]
        kind = "path 1" if fmt is svg else "feed run 1"
        curve = Curve(spline.sample(tol=sample_tol(spline)), None, spline.closed, kind)
    else:
        curve = points.read_text(path, columns, dim)
    points.check(path, curve, min_points)
    return curve


def read_points(path, **options):
    """The points of a file: ``read(path, **options).points``.

    Parameters
    ----------
    path : str or os.PathLike
        A point file (see :func:`read`).
    **options
        ``columns``, ``dim``, ``min_points`` as for :func:`read`.

    Returns
    -------
    (n, dim) ndarray

    Examples
    --------
    >>> from importlib import resources
    >>> read_points(resources.files("geomspline") / "examples" / "terrain.xyz", dim=3).shape
    (2000, 3)
    """
    return read(path, **options).points


def read_arc_splines(path, *, corner_angle=1e-3):
    """The lines and arcs of a DXF, SVG or G-code file as ArcSplines, exactly (no sampling).

    Parameters
    ----------
    path : str or os.PathLike
        ``.dxf``, ``.svg`` or G-code (``.nc``, ``.ngc``, ``.gcode``, ``.tap``).
    corner_angle : float, keyword-only
        Joints where the tangent turns by more than this (radians) are corners.

    Returns
    -------
    list of ArcSpline
        One per chain (DXF), path (SVG) or run of feed moves (G-code).

    Raises
    ------
    InputError
        For an unknown kind, a missing file or content that is not lines and arcs.

    Notes
    -----
    DXF: LINE/ARC chains (joined end to end either way round), LWPOLYLINE / POLYLINE with
    bulges as arcs, CIRCLE.  SVG: every ``path`` (M, L, H, V, circular A, Z; transforms
    applied, y up, in mm when the document states its size).  G-code: the feed moves
    (G1/G2/G3 with I/J/K or R) between rapid moves, in the selected plane's (u, v).  It
    reads back what :func:`write` writes.

    Examples
    --------
    >>> import os, tempfile
    >>> from geomspline import biarc_interpolate
    >>> spline = biarc_interpolate([[0, 0], [10, 5], [20, 0]])
    >>> path = write_svg(spline, os.path.join(tempfile.mkdtemp(), "c.svg"))
    >>> (back,) = read_arc_splines(path)
    >>> len(back) == len(spline), abs(back.total_length - spline.total_length) < 1e-6
    (True, True)
    """
    path = existing_file(path)
    ext = _suffix(path)
    if ext not in _ARC_READERS:
        raise InputError(path, f"unknown kind {ext or '(none)'!r}: expected .dxf, .svg or G-code (.nc .ngc .gcode .tap)")
    return _ARC_READERS[ext].read_arc_splines(path, corner_angle)


def write(obj, path, **options):
    """Write a curve or a CAD shape to ``path`` in the format its extension names.

    Parameters
    ----------
    obj : ArcSpline, sequence of ArcSpline, HelixSpline or CAD shape
        ArcSpline(s) go to every format; a HelixSpline or a shape (build123d, CadQuery,
        OCP) to STEP and BREP.
    path : str or os.PathLike
        ``.csv`` (points sampled on the curve), ``.dxf``, ``.svg``, G-code (``.nc``,
        ``.gcode``, ``.ngc``, ``.tap``), ``.step`` / ``.stp`` or ``.brep``.
    **options
        File options; ``None`` values are dropped, and each writer gets those it takes:
        ``chord_tol`` (CSV: sampling tolerance, default 1e-4 of the length), ``units``
        (all but CSV and BREP), ``layer`` (DXF), ``line_tol`` (DXF, SVG), ``face`` (STEP,
        BREP), the G-code options of :func:`gcode_program` (``feed``, ``digits``,
        ``plane``, ``laser``, ``program_end``, ``tol``, ...) and the SVG ones of
        :func:`svg_document`.

    Returns
    -------
    path
        As given.

    Raises
    ------
    ValueError
        For an extension not in ``WRITE_FORMATS``.
    TypeError
        For an option that no writer takes.

    Notes
    -----
    A G-code program without ``feed`` gets the documented default and a
    :class:`FeedWarning`.

    Examples
    --------
    >>> import os, tempfile
    >>> from geomspline import biarc_interpolate
    >>> spline = biarc_interpolate([[0, 0], [10, 5], [20, 0]])
    >>> path = write(spline, os.path.join(tempfile.mkdtemp(), "c.ngc"), feed=200, digits=3, layer="cut")
    >>> open(path).read().splitlines()[4]
    'G2 X4.41 Y3.68 I10 J-7.5'
    """
    ext = _suffix(path)
    if ext not in _WRITERS:
        raise ValueError(f"{os.fspath(path)}: unknown output kind {ext or '(none)'!r}; use one of "
                         f"{', '.join(WRITE_FORMATS)}")
    unknown = sorted(set(options) - set().union(*_OPTIONS.values()))
    if unknown:
        raise TypeError(f"write() got an unexpected keyword argument {unknown[0]!r}")
    writer, _ = _WRITERS[ext]
    writer(obj, path, **{k: v for k, v in options.items() if v is not None and k in _OPTIONS[ext]})
    return path
