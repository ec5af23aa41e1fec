"""G1 double-helix Hermite interpolation (seed 6.4)."""

import numpy as np
import pytest

from geomspline.double_helix import double_helix
from geomspline.helix import HelixSpline, helix_spline

OBJECTIVES = ("normal", "fairness", "mixed")


def rotation(seed):
    q = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))[0]
    return q * np.sign(np.linalg.det(q))


def segment_end(spline, i):
    """End point and frame of segment i, rebuilt on its own from its start."""
    alone = helix_spline([0.0, spline.lengths[i]], [spline.curvatures[i]], [spline.torsions[i]],
                         origin=spline.start_points[i], frame=spline.frames[i])
    s = np.array(spline.lengths[i])
    return alone.evaluate(s), alone.frame(s)


def check_interpolates(spline, p1, t1, p2, t2):
    assert isinstance(spline, HelixSpline) and len(spline) == 2
    assert (spline.curvatures >= 0).all() and (spline.lengths > 0).all()
    s = spline.breaks[[0, -1]]
    p, t = spline.evaluate(s), spline.tangent(s)
    assert np.abs(p[0] - p1).max() < 1e-9 and np.abs(p[1] - p2).max() < 1e-9
    assert np.abs(t[0] - t1 / np.linalg.norm(t1)).max() < 1e-9
    assert np.abs(t[1] - t2 / np.linalg.norm(t2)).max() < 1e-9
    q, f = segment_end(spline, 0)  # G1 at the junction P
    assert np.abs(q - spline.start_points[1]).max() < 1e-9
    assert np.abs(f[0] - spline.frames[1, 0]).max() < 1e-9
    return f


CASES = [
    ((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (2.0, 1.0, 0.5), (0.0, 1.0, 0.3)),
    ((1.0, -1.0, 2.0), (0.2, 1.0, -0.4), (-0.5, 1.5, 1.0), (-1.0, 0.3, 0.2)),
    ((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), (3.0, 0.0, 0.0), (0.0, 1.0, 0.0)),
    ((2.0, 2.0, 2.0), (1.0, 1.0, 1.0), (2.5, 1.0, 3.0), (-1.0, 0.5, 0.2)),
]


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("objective", OBJECTIVES)
def test_interpolates_ends_and_joins_g1(case, objective):
    p1, t1, p2, t2 = map(np.array, case)
    spline = double_helix(p1, 3.0 * t1, p2, 0.5 * t2, objective=objective)  # tangents normalised
    check_interpolates(spline, p1, t1, p2, t2)


def normal_criterion(spline, n1, n2):
    """The seed's normal criterion for reference normals n1, n2 (junction: osculating planes)."""
    n_end = spline.frame(spline.breaks[-1:])[0, 1]
    _, f = segment_end(spline, 0)
    angle = lambda a, b: np.arccos(np.clip(a @ b, -1, 1))  # noqa: E731
    joint = angle(f[1], spline.frames[1, 1])
    return angle(spline.frames[0, 1], n1) + angle(n_end, n2) + min(joint, np.pi - joint)


def bending(spline):
    """Integral of k^2 ds, scaled to a curve of unit length."""
    return spline.total_length * float(spline.curvatures**2 @ spline.lengths)


def test_the_objectives_do_what_they_say():
    p1, t1, p2, t2 = map(np.array, CASES[1])
    n1 = np.cross(t1, [0.0, 0.0, 1.0])
    n2 = np.cross(t2, [0.0, 0.0, 1.0])
    found = {o: double_helix(p1, t1, p2, t2, objective=o, normals=(n1, n2)) for o in OBJECTIVES}
    n1, n2 = (n - (n @ t) * t / (t @ t) for n, t in ((n1, t1), (n2, t2)))
    n1, n2 = n1 / np.linalg.norm(n1), n2 / np.linalg.norm(n2)
    crit = {o: normal_criterion(s, n1, n2) for o, s in found.items()}
    bend = {o: bending(s) for o, s in found.items()}
    assert crit["normal"] < crit["mixed"] < crit["fairness"]
    assert bend["fairness"] < bend["mixed"] < bend["normal"]
    for s in found.values():
        check_interpolates(s, p1, t1, p2, t2)


@pytest.mark.parametrize("k, tau, length, seed", [(0.8, 0.35, 4.0, 1), (1.0, -0.5, 3.0, 2),
                                                   (2.0, 0.3, 2.0, 3), (0.5, 0.05, 2.0, 4),
                                                   (0.4, -1.1, 2.5, 5)])
def test_hermite_data_from_one_helix_give_back_that_helix(k, tau, length, seed):
    rng = np.random.default_rng(seed)
    helix = helix_spline([0.0, length], [k], [tau], origin=rng.normal(size=3), frame=rotation(seed))
    s = np.array([0.0, length])
    (p1, p2), (f1, f2) = helix.evaluate(s), helix.frame(s)
    for normals in (None, (f1[1], f2[1])):
        spline = double_helix(p1, f1[0], p2, f2[0], objective="normal", normals=normals)
        check_interpolates(spline, p1, f1[0], p2, f2[0])
        assert np.abs(spline.radii - helix.radii[0]).max() < 1e-6
        assert np.abs(spline.pitches - helix.pitches[0]).max() < 1e-6
        assert np.abs(spline.axes - helix.axes[0]).max() < 1e-6
        off_axis = np.cross(spline.axis_points - helix.axis_points[0], helix.axes[0])
        assert np.abs(off_axis).max() < 1e-6  # both segments on the helix's own axis
        assert np.abs(spline.evaluate(spline.breaks) - helix.evaluate(spline.breaks)).max() < 1e-6


@pytest.mark.parametrize("objective", OBJECTIVES)
@pytest.mark.parametrize("t1, t2", [((1.0, 1.0), (1.0, -2.0)),  # S-shaped biarc
                                    ((1.0, 1.0), (1.0, 2.0)),  # C-shaped
                                    ((0.0, 1.0), (0.0, -1.0))])  # a U-turn
def test_planar_data_give_a_planar_g1_biarc(objective, t1, t2):
    rot, origin = rotation(7), np.array([0.5, -1.0, 2.0])
    lift = lambda v, w=0.0: np.array([v[0], v[1], w]) @ rot  # noqa: E731  plane z = 0, rotated
    p1, p2 = origin + lift((0.0, 0.0)), origin + lift((3.0, 1.0))
    spline = double_helix(p1, lift(t1), p2, lift(t2), objective=objective)
    check_interpolates(spline, p1, lift(t1), p2, lift(t2))
    assert np.abs(spline.torsions).max() < 1e-9
    plane_normal = rot[2]
    points = spline.evaluate(np.linspace(spline.breaks[0], spline.breaks[-1], 200))
    assert np.abs((points - origin) @ plane_normal).max() < 1e-9
    assert np.abs(np.abs(spline.frames[:, 2] @ plane_normal) - 1).max() < 1e-9  # B = +-plane normal
    # two circular arcs: every point of a segment at its radius from its centre
    for i in range(2):
        s = np.linspace(spline.breaks[i], spline.breaks[i + 1], 30)[:-1]
        centre = spline.axis_points[i]
        assert np.allclose(np.linalg.norm(spline.evaluate(s) - centre, axis=1), spline.radii[i], atol=1e-9)
        assert np.isclose(spline.radii[i], 1 / spline.curvatures[i])


def test_bad_input_is_refused_clearly():
    p1, t1, p2, t2 = CASES[0]
    with pytest.raises(ValueError, match="t1: zero-length"):
        double_helix(p1, (0, 0, 0), p2, t2)
    with pytest.raises(ValueError, match="t2: expected 3 finite"):
        double_helix(p1, t1, p2, (np.nan, 1, 0))
    with pytest.raises(ValueError, match="p1"):
        double_helix((0, np.inf, 0), t1, p2, t2)
    with pytest.raises(ValueError, match="coincide"):
        double_helix(p1, t1, p1, t2)
    with pytest.raises(ValueError, match="objective"):
        double_helix(p1, t1, p2, t2, objective="smooth")
    with pytest.raises(ValueError, match="weight"):
        double_helix(p1, t1, p2, t2, objective="mixed", weight=1.5)
    with pytest.raises(ValueError, match="parallel to the tangent"):
        double_helix(p1, t1, p2, t2, normals=(t1, (1, 0, 0)))
    with pytest.raises(ValueError, match="shape"):
        double_helix(p1, t1, p2, t2, normals=(0, 0, 1))
