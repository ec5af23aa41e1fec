"""approximate_arcs on what CAM and CAD users bring: polylines sampled from line-and-arc
drawings (exact and noisy), corners, sparse published coordinates (reference="spline"),
looser tolerances.  Every result is checked against the polyline by dense sampling
(tests/test_approximate.py: dense_deviation), independently of the certificate."""

import warnings

import numpy as np
import pytest

from drawings import NAMES, drawing, sample, spline_of
from geomspline import ArcSpline, approximate_arcs, biarc_interpolate, count_inflections
from geomspline.approximate import CornerWarning, InflectionWarning
from geomspline.approximate.corners import detect_corners
from test_approximate import dense_deviation, extent

TOLS = (1e-3, 3e-3, 1e-2, 3e-2)  # the drawings are 2 to 8 units across


def joint_turns(s):
    """Tangent jump (rad) and gap at each joint j (between segment j-1 and j)."""
    te, ts = np.roll(s.end_tangents, 1, axis=0), s.start_tangents
    pe, ps = np.roll(s.end_points, 1, axis=0), s.start_points
    turn = np.abs(np.arctan2(te[:, 0] * ts[:, 1] - te[:, 1] * ts[:, 0], (te * ts).sum(1)))
    gap = np.hypot(*(pe - ps).T)
    if not s.closed:
        turn[0], gap[0] = 0.0, 0.0
    return turn, gap


def assert_chain(s, p, tol, closed):
    """One contiguous path, G1 except at its corners, within tol (dense check)."""
    turn, gap = joint_turns(s)
    assert gap.max() < 1e-9 * extent(p)
    smooth = np.setdiff1d(np.arange(len(s)), s.corners)
    assert turn[smooth].max(initial=0) < 1e-9
    assert (turn[s.corners] > 1e-3).all()
    line = s.curvatures == 0  # two lines joined smoothly are one line (but at the seam)
    joined = np.flatnonzero(line & np.roll(line, 1))
    assert set(joined.tolist()) <= set(s.corners.tolist()) | {0}
    assert 0 <= s.max_deviation <= tol
    assert dense_deviation(s, p, closed, step=1e-3 * tol) <= s.max_deviation * (1 + 1e-9) + 1e-12 * extent(p)


def lines_of(name):
    return sum(1 for _, k, _ in drawing(name)[0] if k == 0)


@pytest.mark.parametrize("noise", [0.0, 0.25])
@pytest.mark.parametrize("name", NAMES)
def test_drawings_come_back_as_their_lines_and_arcs(name, noise):
    """Exact and with noise up to tol/4: the drawing's number of segments, its lines with
    curvature exactly 0, its corners kept, at every tolerance."""
    for tol in TOLS:
        p, closed, corners, m = sample(name, spacing=0.02, noise=noise * tol, seed=1)
        s = approximate_arcs(p, tol, closed=closed)
        assert len(s) == m, (name, tol)
        assert int((s.curvatures == 0).sum()) == lines_of(name), (name, tol)
        assert len(s.corners) == len(spline_of(name).corners), (name, tol)
        np.testing.assert_allclose(s.start_points[s.corners], p[corners] if len(corners) else np.zeros((0, 2)),
                                   atol=1e-12 * extent(p))
        assert_chain(s, p, tol, closed)


@pytest.mark.parametrize("name", ["slot", "d-shape", "gasket"])
def test_other_samplings_and_seeds(name):
    """Denser sampling, another noise draw: the same counts."""
    tol = 5e-3
    for spacing, seed in ((0.005, 2), (0.05, 3)):
        p, closed, _, m = sample(name, spacing=spacing, noise=tol / 4, seed=seed)
        s = approximate_arcs(p, tol, closed=closed)
        assert len(s) == m and int((s.curvatures == 0).sum()) == lines_of(name)
        assert_chain(s, p, tol, closed)


@pytest.mark.parametrize("name", NAMES)
def test_sparse_samplings_whose_chords_sag_near_tol(name):
    """Sparse samplings of the drawings (a DXF polyline export): the chords of the arcs
    sag up to 0.6 tol inside them, the seam can fall anywhere on a run, yet the drawing
    comes back as its own lines and arcs."""
    for spacing, tol in ((0.05, 1e-3), (0.1, 3e-3), (0.15, 1e-2)):
        p, closed, _, m = sample(name, spacing=spacing)
        s = approximate_arcs(p, tol, closed=closed)
        assert len(s) == m and int((s.curvatures == 0).sum()) == lines_of(name), (name, spacing)
        assert_chain(s, p, tol, closed)


@pytest.mark.parametrize("name, spacing, tol", [("gasket", 0.13, 3e-3), ("slot", 0.13, 1e-3), ("keyhole", 0.1, 1e-3),
                                                ("d-shape", 0.1, 1e-3)])
def test_chords_sagging_beyond_tol_add_inflections_only_with_a_warning(name, spacing, tol):
    """So sparse that the chords of the arcs sag 2-8 tol inside them: many segments are
    needed, and where the chain returned adds inflections between corners it says so
    (InflectionWarning)."""
    p, closed, _, _ = sample(name, spacing=spacing)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        s = approximate_arcs(p, tol, closed=closed)
    warned = any(issubclass(w.category, InflectionWarning) for w in caught)
    added = s.inflections > count_inflections(p, closed=closed)
    assert warned or not added, name
    if not len(s.corners):  # one piece: the warning says exactly whether it adds any
        assert warned == added, name
    assert_chain(s, p, tol, closed)


def test_no_false_corners_where_noise_zigzags_a_very_dense_polyline():
    """Points a twelfth of tol apart with noise tol/3: the polyline zigzags and is several
    times longer than the curve, yet a smooth contour has no corner and the drawings'
    corners are found, each within tol/2 of the true one."""
    tol = 0.01
    n = 30000
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    r = 1 + 0.1 * np.cos(3 * t) + 0.05 * np.sin(7 * t)
    rng = np.random.default_rng(0)
    p = np.c_[5 * r * np.cos(t), 3 * r * np.sin(t)] + rng.uniform(-1, 1, (n, 2)) * tol / 3
    assert len(detect_corners(p, tol, True, np.radians(30))) == 0
    for name in ("d-shape", "keyhole", "tab"):
        p, closed, corners, _ = sample(name, spacing=tol / 12, noise=tol / 3, seed=5)
        truth = spline_of(name)
        true_points = truth.start_points[truth.corners]
        found = detect_corners(p, tol, closed, np.radians(30))
        assert len(found) == len(corners), name
        nearest = np.hypot(*(p[found][:, None] - true_points[None]).transpose(2, 0, 1)).min(axis=1)
        assert nearest.max() < tol / 2, name


def test_corners_survive_dense_noise_up_to_a_third_of_tol():
    """A corner is a turn no G1 chain within tol follows, not an angle between two tiny
    noisy edges: dense noisy D-shapes and keyholes keep exactly their corners."""
    tol = 0.01
    for name in ("d-shape", "keyhole"):
        p, closed, corners, m = sample(name, spacing=tol / 2, noise=tol / 3, seed=5)
        s = approximate_arcs(p, tol, closed=closed)
        assert len(s.corners) == len(corners)
        assert np.hypot(*(s.start_points[s.corners] - p[corners]).T).max() < 1e-9
        assert_chain(s, p, tol, closed)


def test_corner_angle_and_corners_override_detection():
    """A 20-degree bend: smoothed by default (corner_angle 30), kept with corner_angle=15
    or corners=[i]; corners=() keeps none of the D-shape's."""
    a = np.radians(20)
    x = np.linspace(0, 2, 101)
    bend = np.vstack([np.c_[x, 0 * x], (np.c_[np.cos(a), np.sin(a)] * x[1:, None]) + [2, 0]])
    tol = 1e-3
    free = approximate_arcs(bend, tol)
    assert len(free.corners) == 0 and len(free) >= 3
    for kw in (dict(corner_angle=15), dict(corners=[100])):
        s = approximate_arcs(bend, tol, **kw)
        assert s.corners.tolist() == [1] and len(s) == 2 and (s.curvatures == 0).all()
        np.testing.assert_allclose(s.start_points[1], [2, 0], atol=1e-12)
    p, closed, _, _ = sample("d-shape", noise=0)
    s = approximate_arcs(p, 1e-2, closed=closed, corners=())
    assert len(s.corners) == 0
    assert_chain(s, p, 1e-2, closed)


@pytest.mark.parametrize("make", [lambda: sample("rounded-rectangle", noise=2e-3, seed=4)[:2],
                                  lambda: sample("keyhole", noise=2e-3, seed=4)[:2],
                                  lambda: (np.c_[2 * np.cos(np.linspace(0, 6.28, 600)),
                                                 np.sin(np.linspace(0, 6.28, 600))], False)])
def test_a_looser_tolerance_never_gives_more_segments(make):
    p, closed = make()
    # (up to tol 0.04: corners closer than the corner window, 8 tol, merge - the keyhole's are 0.6 apart)
    counts = [len(approximate_arcs(p, tol, closed=closed)) for tol in (8e-3, 1.2e-2, 2e-2, 3e-2, 4e-2)]
    assert all(b <= a for a, b in zip(counts, counts[1:])), counts


def naca(code, n):
    """Closed NACA 4-digit section, 2n - 2 points (cosine spacing, sharp trailing edge)."""
    m, pos, t = int(code[0]) / 100, int(code[1]) / 10, int(code[2:]) / 100
    x = 0.5 * (1 - np.cos(np.linspace(0, np.pi, n)))
    yt = 5 * t * (0.2969 * np.sqrt(x) - 0.1260 * x - 0.3516 * x ** 2 + 0.2843 * x ** 3 - 0.1036 * x ** 4)
    if m:
        yc = np.where(x < pos, m / pos ** 2 * (2 * pos * x - x ** 2), m / (1 - pos) ** 2 * ((1 - 2 * pos) + 2 * pos * x - x ** 2))
        th = np.arctan(np.where(x < pos, 2 * m / pos ** 2 * (pos - x), 2 * m / (1 - pos) ** 2 * (pos - x)))
    else:
        yc = th = 0 * x
    upper = np.c_[x - yt * np.sin(th), yc + yt * np.cos(th)]
    lower = np.c_[x + yt * np.sin(th), yc - yt * np.cos(th)]
    return np.vstack([upper[::-1], lower[1:-1]])


@pytest.mark.parametrize("code", ["0012", "2412", "4415"])
def test_sparse_published_sections_at_cnc_tolerance(code):
    """reference="spline": published sections of 34-138 points at 1e-4 chord, every point
    within tol, the trailing edge a corner, and half the points cost at most two segments
    more.  (The polyline of the sparsest is itself too coarse for 1e-4: it raises.)"""
    tol = 1e-4
    counts = []
    for n in (18, 35, 70):
        p = naca(code, n)
        s = approximate_arcs(p, tol, closed=True, reference="spline")
        assert s.max_deviation <= tol and s.distance_to(p).max() <= tol
        assert s.corners.tolist() == [0] and np.allclose(s.start_points[0], [1, 0], atol=1e-12)
        reference = biarc_interpolate(np.vstack([p, p[:1]]))  # the open interpolant, TE round to TE
        y = s.sample(tol=tol / 100)
        assert reference.distance_to(y).max() <= tol * (1 + 1e-6)
        counts.append(len(s))
    assert counts[0] <= counts[1] + 2 and counts[1] <= counts[2] + 2, counts
    # its polyline is too coarse for a G1 chain within 1e-4: corners are added where it
    # turns (and said), or with none allowed the refusal names the point
    p = naca(code, 18)
    with pytest.warns(CornerWarning, match="corners? added"):
        s = approximate_arcs(p, tol, closed=True)
    assert len(s.added_corners) and set(s.added_corners) <= set(range(len(p)))
    assert_chain(s, p, tol, True)
    with pytest.raises(ValueError, match="no G1 arc spline"):
        approximate_arcs(p, tol, closed=True, corners=())


def test_no_absurd_radii_and_lines_exactly_straight():
    """Nearly straight data: lines (k exactly 0), never arcs of radius 1e6 x extent."""
    x = np.linspace(0, 4, 400)
    p = np.c_[x, 1e-9 * np.sin(x)]
    s = approximate_arcs(p, 1e-4)
    assert (s.curvatures == 0).all() and len(s) == 1
    p, closed, _, _ = sample("rounded-rectangle", noise=0)
    s = approximate_arcs(p, 1e-3, closed=closed)
    arcs = s.curvatures != 0
    assert (s.radii[arcs] <= 1e4 * extent(p)).all()


def test_errors_name_the_point_and_what_to_change():
    """The D-shape's straight side (length 2, between its corners) cannot be made of
    segments at least 3 long."""
    p, closed, _, _ = sample("d-shape", noise=0)
    with pytest.raises(ValueError, match=r"no G1 arc spline within tol=0\.001.*near point \d+ \(.*relax the limits"):
        approximate_arcs(p, 1e-3, closed=closed, min_length=3.0)


def test_corners_live_in_one_spline():
    """The result with corners is one ArcSpline: evaluated, measured and sampled as one
    contiguous path (the corner is a joint like the others, only not G1)."""
    p, closed, corners, _ = sample("keyhole", noise=0)
    s = approximate_arcs(p, 1e-3, closed=closed)
    assert isinstance(s, ArcSpline) and len(s.corners) == 4
    y = s.sample(5000)  # uniform in arc length: no jump anywhere, corners included
    assert np.hypot(*np.diff(y, axis=0).T).max() <= s.total_length / 4999 * (1 + 1e-9)
    assert s.distance_to(p).max() <= 1e-3


@pytest.mark.parametrize("closed", [True, False])
def test_a_polygon_given_by_its_vertices_keeps_them_as_corners(closed):
    """A square of four points (a CAD polygon): its vertices are corners from the start
    (found, not added after a failed chain), its sides exact lines."""
    sq = np.array([[0, 0], [10, 0], [10, 10], [0, 10.0]])
    with warnings.catch_warnings():
        warnings.simplefilter("error", CornerWarning)
        s = approximate_arcs(sq, 0.01, closed=closed)
    assert len(s) == (4 if closed else 3) and (s.curvatures == 0).all() and len(s.added_corners) == 0
    assert s.corners.tolist() == ([0, 1, 2, 3] if closed else [1, 2])
    np.testing.assert_allclose(s.start_points, sq[:len(s)], atol=1e-12)
