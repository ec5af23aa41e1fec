"""Line-and-arc drawings (slots, D-shapes, rounded rectangles, keyholes, gaskets) and
their sampled polylines, for the approximation tests and benchmarks."""

import numpy as np

from geomspline import ArcSpline


def _half_turn(half):
    """A closed G1 drawing from a half whose turns sum to pi (180-degree symmetry closes it)."""
    return half + half


def drawing(name):
    """(segments as (turn before it in rad, curvature, length), closed); the first
    segment starts at the origin heading along +x."""
    q = np.pi / 2
    if name == "slot":
        return _half_turn([(0, 0, 4.0), (0, 1.0, np.pi)]), True
    if name == "rounded-rectangle":
        return _half_turn([(0, 0, 5.0), (0, 2.0, q / 2), (0, 0, 2.0), (0, 2.0, q / 2)]), True
    if name == "gasket":
        return _half_turn([(0, 0, 2.0), (0, 2.0, q / 2), (0, -2.0, q / 2), (0, 2.0, np.pi / 2)]), True
    if name == "d-shape":
        return [(0, 1.0, np.pi), (q, 0, 2.0)], True
    if name == "keyhole":  # circle r = 1 with a slot 0.6 wide reaching down to 2.5 below its centre
        a = np.arcsin(0.3)
        down = 2.5 - np.cos(a)
        return [(0, 1.0, 2 * np.pi - 2 * a), (-(q - a), 0, down), (q, 0, 0.6), (q, 0, down)], True
    if name == "tab":  # open: line, corner, arc, line (G1 after the corner)
        return [(0, 0, 3.0), (q, -1.0, q), (0, 0, 2.0)], False
    raise KeyError(name)


NAMES = ("slot", "rounded-rectangle", "gasket", "d-shape", "keyhole", "tab")


def spline_of(name):
    """The drawing as an ArcSpline, its corners where the tangent jumps."""
    segs, closed = drawing(name)
    heading, point = 0.0, np.zeros(2)
    a, t, k, length = [], [], [], []
    for i, (turn, kk, ll) in enumerate(segs):
        heading += turn
        tt = np.array([np.cos(heading), np.sin(heading)])
        a.append(point.copy()); t.append(tt); k.append(kk); length.append(ll)
        point = ArcSpline([point], [tt], [kk], [ll]).end_points[0]
        heading += kk * ll
    s = ArcSpline(a, t, k, length, closed=closed)
    te, ts = s.end_tangents, np.roll(s.start_tangents, -1, axis=0)
    jump = np.abs(np.arctan2(te[:, 0] * ts[:, 1] - te[:, 1] * ts[:, 0], (te * ts).sum(1))) > 1e-9
    corners = (np.flatnonzero(jump) + 1) % len(s)
    corners = corners if closed else corners[corners > 0]
    if closed:
        assert np.linalg.norm(s.end_points[-1] - s.start_points[0]) < 1e-12, name
    return ArcSpline(a, t, k, length, closed=closed, corners=corners)


def sample(name, spacing=0.02, noise=0.0, seed=0):
    """Points along the drawing, about ``spacing`` apart, every corner a point, noise in
    a disc of radius ``noise``; (points, closed, corner point indices, segment count)."""
    s = spline_of(name)
    runs = np.split(np.arange(len(s)), s.corners) if len(s.corners) else [np.arange(len(s))]
    runs = [r for r in runs if len(r)]
    if s.closed and len(s.corners) and s.corners[0] != 0:
        runs = [np.concatenate([runs[-1], runs[0]])] + runs[1:-1]
    pts, corners = [], []
    for r in runs:
        s0 = s.breaks[r[0]]
        s1 = s0 + s.lengths[r].sum()
        m = max(2, int(np.ceil((s1 - s0) / spacing)))
        u = np.linspace(s0, s1, m + 1)[:-1]
        corners.append(sum(len(p) for p in pts))
        pts.append(s.evaluate(np.mod(u, s.total_length)))
    p = np.vstack(pts)
    if not s.closed:
        p = np.vstack([p, s.end_points[-1:]])
        corners = corners[1:]
    elif not len(s.corners):
        corners = []
    rng = np.random.default_rng(seed)
    if noise:
        ang = rng.uniform(0, 2 * np.pi, len(p))
        p = p + noise * np.sqrt(rng.uniform(0, 1, len(p)))[:, None] * np.c_[np.cos(ang), np.sin(ang)]
    return p, s.closed, np.array(corners, dtype=int), len(s)
