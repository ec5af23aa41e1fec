"""DXF export of arc splines: one LINE or ARC entity per row of the segment table.

ezdxf makes the document (header, tables, blocks); the entities, which are all the
file's bulk, are written here as DXF group codes in the layout ezdxf itself writes for
R2010 LINE / ARC, with handles from the document's handle seed.  A million segments
then take seconds rather than minutes, and ``ezdxf.readfile`` + ``audit`` accept the file.
"""

import gc
import io

import numpy as np

from . import as_splines, atomic_path

_UNITS = {"mm": 4, "inch": 1}  # $INSUNITS codes
_FULL_TURN = 2 * np.pi * (1 - 1e-9)  # an ARC needs distinct start and end angles

_LINE = ("  0\nLINE\n  5\n%X\n330\n{owner}\n100\nAcDbEntity\n  8\n{layer}\n100\nAcDbLine\n"
         " 10\n%r\n 20\n%r\n 30\n0.0\n 11\n%r\n 21\n%r\n 31\n0.0\n")
_ARC = ("  0\nARC\n  5\n%X\n330\n{owner}\n100\nAcDbEntity\n  8\n{layer}\n100\nAcDbCircle\n"
        " 10\n%r\n 20\n%r\n 30\n0.0\n 40\n%r\n100\nAcDbArc\n 50\n%r\n 51\n%r\n")


def _check_layer(layer):
    if not isinstance(layer, str) or not layer or any(c in layer for c in '<>/\\":;?*|=`\n\r'):
        raise ValueError(f"layer: not a valid DXF layer name: {layer!r}")


def dxf_entities(table, first_handle, owner, layer):
    """DXF text of the LINE / ARC entities of one segment table, handles from
    ``first_handle`` on: arcs counter-clockwise (DXF's only sense) in degrees."""
    line_fmt = _LINE.format(owner=owner, layer=layer)
    arc_fmt = _ARC.format(owner=owner, layer=layer)
    arc = table.is_arc
    handles = first_handle + np.arange(len(table))
    # DXF arcs run counter-clockwise from start to end angle: a clockwise row is the
    # same arc taken from its end
    a0 = np.degrees(np.where(table.sweep > 0, table.start_angle, table.end_angle))
    a1 = a0 + np.degrees(np.abs(table.sweep))
    a0, a1 = np.mod(a0, 360.0), np.mod(a1, 360.0)
    out = []
    # flat float columns (no per-row lists for the garbage collector to scan)
    cols = (arc.tolist(), handles.tolist(), *(a.tolist() for a in (table.start[:, 0], table.start[:, 1],
            table.end[:, 0], table.end[:, 1], table.centre[:, 0], table.centre[:, 1], table.radius, a0, a1)))
    for is_arc, h, x0, y0, x1, y1, cx, cy, r, s0, s1 in zip(*cols):
        if is_arc:
            out.append(arc_fmt % (h, cx, cy, r, s0, s1))
        else:
            out.append(line_fmt % (h, x0, y0, x1, y1))
    return "".join(out)


def write_dxf(splines, path, *, units="mm", layer="0", line_tol=None):
    """Write ArcSpline(s) as DXF R2010 LINE and ARC entities.

    Parameters
    ----------
    splines : ArcSpline or sequence of ArcSpline
        The curves.
    path : str or os.PathLike
        The ``.dxf`` file (written atomically).
    units : {"mm", "inch"}, keyword-only
        ``$INSUNITS`` of the drawing (default mm).
    layer : str, keyword-only
        Layer of the entities (default "0").
    line_tol : float, optional, keyword-only
        An arc whose sagitta is below this is written as a LINE (see
        :meth:`~geomspline.ArcSpline.segments`).

    Returns
    -------
    path

    Raises
    ------
    ValueError
        For an empty or wrong ``splines`` or an unknown unit.

    Notes
    -----
    One entity per row of :meth:`~geomspline.ArcSpline.segments` (arcs of a full turn split
    in two), joined end to end; arcs counter-clockwise, as DXF draws them.  ezdxf is
    imported only here.

    Examples
    --------
    >>> import os, tempfile
    >>> from geomspline import biarc_interpolate
    >>> spline = biarc_interpolate([[0, 0], [10, 5], [20, 0]])  # four arcs of radius 12.5
    >>> path = write_dxf(spline, os.path.join(tempfile.mkdtemp(), "curve.dxf"))
    >>> from geomspline.io import read_arc_splines
    >>> [len(s) for s in read_arc_splines(path)]
    [4]
    """
    import ezdxf

    if units not in _UNITS:
        raise ValueError(f"units must be one of {sorted(_UNITS)}, got {units!r}")
    _check_layer(layer)
    tables = [s.segments(line_tol=line_tol, max_sweep=_FULL_TURN) for s in as_splines(splines)]
    doc = ezdxf.new("R2010")
    doc.header["$INSUNITS"] = _UNITS[units]
    if layer not in doc.layers:
        doc.layers.add(layer)
    owner = doc.modelspace().block_record_handle
    first = int(doc.header["$HANDSEED"], 16) + 16  # clear of handles ezdxf may still hand out
    chunks, handle = [], first
    collecting = gc.isenabled()
    gc.disable()  # millions of short strings: the collector would rescan them over and over
    try:
        for table in tables:
            if not (np.isfinite(table.start).all() and np.isfinite(table.end).all()):
                raise ValueError("spline has non-finite coordinates")
            chunks.append(dxf_entities(table, handle, owner, layer))
            handle += len(table)
    finally:
        if collecting:
            gc.enable()
    doc.header["$HANDSEED"] = f"{handle:X}"
    stream = io.StringIO()
    doc.write(stream)
    text = stream.getvalue()
    marker = "ENTITIES\n  0\nENDSEC\n"
    at = text.find(marker)
    if at < 0:
        raise ValueError("ezdxf wrote an unexpected ENTITIES section")  # an empty one is expected
    at += len("ENTITIES\n")
    with atomic_path(path) as tmp, open(tmp, "w", encoding="utf-8", newline="\n") as f:
        f.write(text[:at])
        f.writelines(chunks)
        f.write(text[at:])
    return path
