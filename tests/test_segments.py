"""ArcSpline.segments: the one table of lines and arcs every file and CAD back end draws."""

import numpy as np
import pytest

from geomspline import ArcSpline, biarc_interpolate
from geomspline.core.arcspline import DEFAULT_LINE_TOL


def wavy(closed):
    t = np.linspace(0, 2 * np.pi, 90, endpoint=not closed)
    r = 20 + 4 * np.cos(3 * t)
    return biarc_interpolate(np.column_stack([r * np.cos(t), r * np.sin(t)]), closed=closed)


def mixed():
    """Lines, CCW and CW arcs, a 270-degree arc, a radius-1e9 arc, a corner at segment 4."""
    s = ArcSpline.from_intrinsic((5.0, -2.0), 0.3, [0, 0.5, -0.25, 0, 1e-9, 1.0],
                                 [3.0, 2.0, 4.0, 1.0, 5.0, 1.5 * np.pi])
    t = s.start_tangents.copy()
    t[4] = [0.0, 1.0]  # turn the flat arc: a deliberate corner at its start (and at 5)
    p = s.start_points.copy()
    p[5] = ArcSpline(p[:5], t[:5], s.curvatures[:5], s.lengths[:5]).end_points[4]
    return ArcSpline(p, t, s.curvatures, s.lengths, corners=[4, 5])


SPLINES = [wavy(True), wavy(False), mixed(),
           ArcSpline.from_intrinsic((1, 0), np.pi / 2, [1.0], [2 * np.pi], closed=True)]


def cross(a, b):
    return a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]


def row_points(table, n=7):
    """Points along every row as drawn: chords for lines, the circle for arcs."""
    u = np.linspace(0, 1, n)
    out = []
    for i in range(len(table)):
        if table.is_arc[i]:
            a = table.start_angle[i] + u * table.sweep[i]
            out.append(table.centre[i] + table.radius[i] * np.column_stack([np.cos(a), np.sin(a)]))
        else:
            out.append(table.start[i] + u[:, None] * (table.end[i] - table.start[i]))
    return np.vstack(out)


@pytest.mark.parametrize("spline", SPLINES)
@pytest.mark.parametrize("max_sweep", [np.pi, np.pi / 3, None])
def test_rows_are_the_spline(spline, max_sweep):
    table = spline.segments(max_sweep=max_sweep)
    scale = np.abs(spline.start_points).max()
    # one contiguous path, end points shared exactly
    np.testing.assert_array_equal(table.start[1:], table.end[:-1])
    np.testing.assert_array_equal(table.start[0], spline.start_points[0])
    if spline.closed:
        np.testing.assert_array_equal(table.end[-1], table.start[0])
    # every row on the spline: arcs exactly, lines within the chord error
    assert spline.distance_to(row_points(table)).max() <= table.chord_error + 1e-12 * scale
    arc = table.is_arc
    np.testing.assert_allclose(np.hypot(*(table.start - table.centre)[arc].T), table.radius[arc], rtol=1e-12)
    ends = table.centre[arc] + table.radius[arc, None] * np.column_stack([np.cos(table.end_angle[arc]),
                                                                         np.sin(table.end_angle[arc])])
    np.testing.assert_allclose(ends, table.end[arc], atol=1e-12 * scale)
    limit = np.inf if max_sweep is None else max_sweep
    assert np.abs(table.sweep).max() <= limit * (1 + 1e-12)
    # arcs kept whole or split in equal pieces that add up to the segment's turn
    turned = np.bincount(table.source, weights=table.sweep, minlength=len(spline))
    kept = np.bincount(table.source, weights=arc, minlength=len(spline)) > 0
    np.testing.assert_allclose(turned[kept], spline.sweep_angles[kept], rtol=1e-12)
    assert np.all(np.diff(table.source) >= 0)
    assert np.all(np.isnan(table.centre[~arc])) and np.all(np.isinf(table.radius[~arc]))


def test_one_rule_for_lines_tied_to_the_resolution():
    """An arc is a line exactly when its sagitta is at most line_tol; the default is 1e-8 of
    the largest coordinate, so kept radii stay within what centre and radius can hold."""
    r, sweep = 1e4, 0.01
    sagitta = 2 * r * np.sin(sweep / 4) ** 2
    arc = ArcSpline.from_intrinsic((0, 0), 0.0, [1 / r], [r * sweep])
    assert arc.segments(line_tol=sagitta * (1 + 1e-9)).is_arc.tolist() == [False]
    assert arc.segments(line_tol=sagitta * (1 - 1e-9)).is_arc.tolist() == [True]
    line = arc.segments(line_tol=sagitta * 2)
    assert line.chord_error == pytest.approx(sagitta, rel=1e-12)
    # default: 1e-8 x the largest coordinate
    s = mixed()
    table = s.segments()
    ends = np.vstack([s.start_points, s.end_points])
    assert table.line_tol == pytest.approx(DEFAULT_LINE_TOL * np.abs(ends).max())
    assert table.is_arc[table.source == 4].tolist() == [False]  # the radius-1e9 arc of data of size 20
    kept = table.radius[table.is_arc]
    assert kept.max() < (2 * np.abs(ends).max()) ** 2 / (8 * table.line_tol)
    # splitting makes the pieces flatter: a piece may become a line where the whole arc is not
    half_circle = ArcSpline.from_intrinsic((0, 0), 0.0, [1.0], [np.pi])
    whole = half_circle.segments(line_tol=0.2, max_sweep=None)
    parts = half_circle.segments(line_tol=0.2, max_sweep=np.pi / 4)
    assert whole.is_arc.tolist() == [True] and not parts.is_arc.any() and len(parts) == 1


@pytest.mark.parametrize("spline", SPLINES)
def test_corners_are_marked_and_the_rest_is_tangent(spline):
    table = spline.segments(max_sweep=np.pi / 2)
    corner_rows = table.corner_rows
    assert sorted(set(table.source[corner_rows].tolist())) == spline.corners.tolist()
    assert all(table.source[i - 1] != table.source[i] or i == 0 for i in corner_rows)  # a corner starts a segment

    def tangents(at_start):
        out = np.empty((len(table), 2))
        arc = table.is_arc
        chord = table.end - table.start
        out[~arc] = chord[~arc] / np.linalg.norm(chord[~arc], axis=1)[:, None]
        a = table.start_angle[arc] if at_start else table.end_angle[arc]
        sign = np.sign(table.sweep[arc])[:, None]
        out[arc] = sign * np.column_stack([-np.sin(a), np.cos(a)])
        return out

    t0, t1 = tangents(True), tangents(False)
    joints = np.arange(1, len(table)) if not table.closed else np.arange(len(table))
    smooth = [j for j in joints if not table.corner[j]]
    turn = np.abs(cross(t1[np.array(smooth) - 1], t0[smooth]))
    assert turn.max(initial=0.0) <= 1e-6  # flat arcs drawn as chords tilt the tangent a little
    if len(corner_rows):
        assert np.abs(cross(t1[corner_rows - 1], t0[corner_rows])).min() > 0.1


def test_bad_options():
    s = mixed()
    with pytest.raises(ValueError, match="line_tol"):
        s.segments(line_tol=-1.0)
    with pytest.raises(ValueError, match="max_sweep"):
        s.segments(max_sweep=0.0)
    assert "rows" in repr(s.segments())
