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
           "write_step", "write_brep", "write_curve", "atomic_path", "CURVE_FORMATS"]


def as_splines(splines):
    """A list of ArcSplines from one spline or an iterable of them."""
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
    without an error it replaces ``path``, else it is removed and ``path`` is untouched."""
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
    """Write ArcSpline(s) in the format the extension of ``path`` names (see
    ``CURVE_FORMATS``); ``options`` go to that writer.  Returns the path."""
    ext = Path(path).suffix.lower()
    if ext not in CURVE_FORMATS:
        raise ValueError(f"{path}: unknown curve format {ext or '(none)'!r}; use one of {', '.join(CURVE_FORMATS)}")
    return CURVE_FORMATS[ext](splines, path, **options)
