"""Exports: arc splines to DXF (LINE/ARC), SVG (A commands) and G-code (G1/G2/G3);
curves and any CAD shape to STEP or BREP.  ezdxf and OCP are imported only when writing.

Every arc-spline writer takes one ArcSpline or a sequence of them and draws the
spline's segment table (:meth:`geomspline.ArcSpline.segments`): one line-or-arc rule
and one way of splitting arcs for all formats.  Every file is written to a temporary
name beside the target and renamed when complete: on an error the target is untouched.
"""

import os
import tempfile
from contextlib import contextmanager
from pathlib import Path

__all__ = ["write_dxf", "svg_path", "svg_document", "write_svg", "gcode", "gcode_program", "write_gcode",
           "write_step", "write_brep", "write_curve", "write", "write_shape", "atomic_path", "CURVE_FORMATS", "WRITE_FORMATS"]


def as_splines(splines):
    """A list of ArcSplines from one spline or an iterable of them."""
    if hasattr(splines, "torsions"):
        raise ValueError("a HelixSpline is a space curve: write it to STEP or BREP (write_step, write_brep)")
    if hasattr(splines, "curvatures"):
        return [splines]
    out = list(splines) if not isinstance(splines, (str, bytes)) and hasattr(splines, "__iter__") else []
    if not out or not all(hasattr(s, "curvatures") for s in out):
        raise ValueError("expected an ArcSpline or a non-empty sequence of ArcSplines")
    return out


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextmanager
def atomic_path(path):
    """Yield a temporary file name beside ``path`` (same extension); when the block ends
    without an error it replaces ``path``, else it is removed and ``path`` is untouched.

    Examples
    --------
    >>> import os, tempfile
    >>> target = os.path.join(tempfile.mkdtemp(), "out.txt")
    >>> with atomic_path(target) as tmp:
    ...     _ = open(tmp, "w").write("done")
    >>> open(target).read()
    'done'
    """
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise FileNotFoundError(2, "No such directory", str(folder))
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=f".part{path.suffix}", dir=folder)
    os.close(fd)
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the mode open() would
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def write_text(path, text, encoding="utf-8"):
    """Write ``text`` to ``path`` atomically; returns the path."""
    with atomic_path(path) as tmp, open(tmp, "w", encoding=encoding, newline="\n") as f:
        f.write(text)
    return path


from .dxf import write_dxf  # noqa: E402  (the writers use the helpers above)
from .gcode import gcode, gcode_program, write_gcode  # noqa: E402
from .step import write_brep, write_step  # noqa: E402
from .svg import svg_document, svg_path, write_svg  # noqa: E402

CURVE_FORMATS = {".dxf": write_dxf, ".svg": write_svg, ".nc": write_gcode, ".ngc": write_gcode,
                 ".gcode": write_gcode, ".tap": write_gcode, ".step": write_step, ".stp": write_step,
                 ".brep": write_brep}


def write_curve(splines, path, **options):
    """Write ArcSpline(s) in the format the extension of ``path`` names.

    Parameters
    ----------
    splines : ArcSpline or sequence of ArcSpline
    path : str or os.PathLike
        An extension of ``CURVE_FORMATS``: ``.dxf``, ``.svg``, G-code, ``.step``, ``.brep``.
    **options
        Given to that writer, all of them (an option it does not take is a TypeError;
        :func:`write` instead passes each writer only the options it takes).

    Returns
    -------
    path

    Raises
    ------
    ValueError
        For an unknown extension.

    Examples
    --------
    >>> import os, tempfile
    >>> from geomspline import biarc_interpolate
    >>> spline = biarc_interpolate([[0, 0], [10, 5], [20, 0]])
    >>> path = write_curve(spline, os.path.join(tempfile.mkdtemp(), "c.ngc"), feed=200, digits=3)
    >>> open(path).read().splitlines()[4]
    'G2 X4.41 Y3.68 I10 J-7.5'
    """
    ext = Path(path).suffix.lower()
    if ext not in CURVE_FORMATS:
        raise ValueError(f"{path}: unknown curve format {ext or '(none)'!r}; use one of {', '.join(CURVE_FORMATS)}")
    return CURVE_FORMATS[ext](splines, path, **options)


#: extensions :func:`write` takes: sampled points (.csv) and every ``CURVE_FORMATS`` kind
WRITE_FORMATS = (".csv", ".dxf", ".svg", ".nc", ".gcode", ".ngc", ".tap", ".step", ".stp", ".brep")
_GCODE = (".nc", ".gcode", ".ngc", ".tap")


def write(spline, path, *, chord_tol=None, **options):
    """Write an ArcSpline to ``path`` in the kind its extension names.

    Parameters
    ----------
    spline : ArcSpline
        The curve.
    path : str or os.PathLike
        ``.csv`` (points sampled on the curve), ``.dxf``, ``.svg``, G-code (``.nc``,
        ``.gcode``, ``.ngc``, ``.tap``), ``.step`` / ``.stp`` or ``.brep``.
    chord_tol : float, optional
        Sampling tolerance of ``.csv`` output (default 1e-4 of the length).
    **options
        File options; ``None`` values are dropped.  G-code takes all of them (``units``,
        ``feed``, ``digits``, ``plane``, ``laser``, ``program_end``, ``tol``, see
        :func:`gcode_program`); DXF, SVG and STEP take ``units``; the others are ignored
        by the kinds that have no use for them.

    Returns
    -------
    path
        As given.

    Raises
    ------
    ValueError
        For an extension not in ``WRITE_FORMATS``.

    Notes
    -----
    A G-code program without ``feed`` gets the documented default and a
    :class:`geomspline.export.gcode.FeedWarning`.

    Examples
    --------
    >>> import os, tempfile
    >>> from geomspline import biarc_interpolate
    >>> spline = biarc_interpolate([[0, 0], [1, 1], [2, 0]])
    >>> folder = tempfile.mkdtemp()
    >>> write(spline, os.path.join(folder, "curve.svg"), units="mm", feed=300).endswith("curve.svg")
    True
    """
    ext = Path(path).suffix.lower()
    if ext not in WRITE_FORMATS:
        raise ValueError(f"{path}: unknown output kind {ext or '(none)'!r} for a curve; use one of "
                         f"{', '.join(WRITE_FORMATS)}")
    if ext == ".csv":
        from ..io import write_points

        write_points(path, spline.sample(tol=chord_tol or 1e-4 * spline.total_length))
        return path
    options = {k: v for k, v in options.items() if v is not None}
    if ext not in _GCODE:
        options = {k: v for k, v in options.items() if k == "units" and ext != ".brep"}
    write_curve(spline, path, **options)
    return path


def write_shape(shape, path):
    """Write a CAD shape (or ArcSpline(s)) to STEP or BREP by the extension of ``path``.

    Parameters
    ----------
    shape : CAD shape or ArcSpline
    path : str or os.PathLike
        ``.step`` / ``.stp`` (:func:`write_step`) or ``.brep`` (:func:`write_brep`).

    Returns
    -------
    path

    Raises
    ------
    ValueError
        For another extension.
    """
    ext = Path(path).suffix.lower()
    if ext not in (".step", ".stp", ".brep"):
        raise ValueError(f"{path}: unknown shape format {ext or '(none)'!r}; use one of .step, .stp, .brep")
    return (write_brep if ext == ".brep" else write_step)(shape, str(path))
