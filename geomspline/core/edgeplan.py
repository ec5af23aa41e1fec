"""What a CAD kernel is given to build a helix spline (6.3.2): one plan of edges, which
the OCP adapter (``geomspline.cad.occ``) and FreeCAD's Part (the workbench's ``shapes``)
only translate, as ``ArcSpline.segments()`` is for arc splines.

Per edge: a line (k = 0), a circle (tau = 0) or a helix (a straight line on its
cylinder), with its axis, the x axis through its start, radius, turning rate and axial
rate per unit length.  A segment that turns more than a kernel edge should (a circle
under half a turn: periodic ranges wrap at 2 pi; a helix under 8 turns: its 3D curve is
approximated edge by edge) is cut into equal pieces first.  Numpy only.
"""

from typing import NamedTuple

import numpy as np

__all__ = ["VERTEX_TOL", "LINE", "CIRCLE", "HELIX", "HelixEdges", "helix_edges", "edge_turns", "check_joints"]

VERTEX_TOL = 1e-7  # the kernels' vertex tolerance (OCCT's Precision::Confusion())
LINE, CIRCLE, HELIX = 0, 1, 2
MAX_CIRCLE_TURN = np.pi  # radians of one circle edge (OCCT reduced 20 turns to 1.15 of length)
MAX_HELIX_TURN = 16 * np.pi  # radians of one helix edge
_FLAT_TURN = 1e4 * VERTEX_TOL  # a helix rising less a turn is cut as a circle


class HelixEdges(NamedTuple):
    """One row per edge; ``points`` are the m + 1 joints (shared vertices)."""

    kind: np.ndarray     # LINE, CIRCLE or HELIX
    centre: np.ndarray   # (m, 3) the axis point level with the start
    axis: np.ndarray     # (m, 3) unit
    xdir: np.ndarray     # (m, 3) unit, from the axis to the start
    radius: np.ndarray   # (m,) 0 for lines
    du: np.ndarray       # (m,) turning rate about the axis per unit length (signed)
    dv: np.ndarray       # (m,) rise along the axis per unit length
    length: np.ndarray   # (m,)
    points: np.ndarray   # (m + 1, 3)


def check_joints(ends, starts, what):
    """ValueError naming the first segment whose end is not within VERTEX_TOL of the next
    start."""
    gaps = np.linalg.norm(ends - starts, axis=1)
    bad = np.flatnonzero(~(gaps <= VERTEX_TOL))
    if bad.size:
        j = int(bad[0])
        raise ValueError(f"{what}: segment {j} ends {gaps[j]:.3g} away from the next vertex")


def _geometry(helix):
    """The plan of ``helix`` as it is (no cuts), read from the data type (axes, axis
    points, radii, start tangents), so that the sense of rotation follows no sign
    convention; every end is checked against the next start."""
    p = np.asarray(helix.start_points, float)
    t = np.asarray(helix.frames, float)[:, 0]
    axis = np.asarray(helix.axes, float)
    a = np.asarray(helix.radii, float)
    k = np.asarray(helix.curvatures, float)
    length = np.asarray(helix.lengths, float)
    for x in (p, t, axis, a, length, helix.axis_points):
        if not np.all(np.isfinite(x)):
            raise ValueError("helix spline has non-finite values")
    points = np.vstack([p, np.asarray(helix.evaluate(helix.breaks[-1]), float).reshape(1, 3)])
    # a line where the tangent turns < 1e-7 rad and the curve stays within VERTEX_TOL / 100
    # of its chord (a circle of radius 1e10 would lose digits in a kernel)
    line = (a == 0) | ((k * length <= 1e-7) & (np.minimum(2 * a, k * length**2 / 8) <= 1e-2 * VERTEX_TOL))
    radial = p - np.asarray(helix.axis_points, float)
    radial -= axis * np.einsum("ij,ij->i", radial, axis)[:, None]
    xdir = radial / np.where(line, 1.0, np.linalg.norm(radial, axis=1))[:, None]
    ydir = np.cross(axis, xdir)
    du = np.einsum("ij,ij->i", t, ydir) / np.where(line, 1.0, a)
    dv = np.einsum("ij,ij->i", t, axis)
    kind = np.where(line, LINE, np.where(np.abs(dv) * length <= 1e-2 * VERTEX_TOL, CIRCLE, HELIX))
    turn = du * length
    ends = np.where(line[:, None], points[1:],
                    p - a[:, None] * xdir + a[:, None] * (np.cos(turn)[:, None] * xdir + np.sin(turn)[:, None] * ydir)
                    + np.where(kind == HELIX, dv * length, 0.0)[:, None] * axis)
    check_joints(ends, points[1:], "helix spline")
    return HelixEdges(kind, p - a[:, None] * xdir, axis, xdir, a, du, dv, length, points)


def edge_turns(helix):
    """The most turning (radians) of one edge per segment of ``helix``, as
    ``HelixSpline.subdivided`` takes it: half a turn for circles and for helices rising
    less than _FLAT_TURN a turn (a whole turn's ends would be distinct vertices closer
    than a kernel tells apart), 8 turns for other helices."""
    g = _geometry(helix)
    with np.errstate(divide="ignore", invalid="ignore"):
        rise = 2 * np.pi * np.abs(g.dv) / np.abs(g.du)  # along the axis in a turn
    flat = (g.kind == CIRCLE) | ((g.kind == HELIX) & ~(rise >= _FLAT_TURN))
    return np.where(g.kind == LINE, np.inf, np.where(flat, MAX_CIRCLE_TURN, MAX_HELIX_TURN))


def helix_edges(helix):
    """The edges of ``helix`` (a ``HelixSpline``), each segment cut to ``edge_turns``."""
    return _geometry(helix.subdivided(edge_turns(helix)))
