"""Compression springs (geomspline.springs): the centreline measured against its design,
its cylinder and the spring maker's formulas."""

import warnings

import numpy as np
import pytest
from scipy.optimize import minimize

from geomspline.helix import helix_spline, transport
from geomspline.springs import NEAR_TOUCH, SpringWarning, compression_spring, mirrored, pitch_shape, touching_pitch

D, d, L0, NA = 20.0, 2.0, 50.0, 6


def spring(**kw):
    kw.setdefault("tol", 1e-6)
    return compression_spring(kw.pop("D", D), kw.pop("d", d), kw.pop("L0", L0), kw.pop("na", NA), **kw)


def samples(s, per_turn=96):
    """Turns, points and tangents of the centreline at arc lengths spread over each span."""
    h = s.centerline
    u = np.linspace(0.0, h.total_length, int(per_turn * s.total_coils) + 1)
    return h.evaluate(u), h.tangent(u), u


def radial(points):
    return np.hypot(points[:, 0], points[:, 1])


def turns_of(points):
    """Unwrapped polar angle / 2 pi (the spring turns one way)."""
    a = np.unwrap(np.arctan2(points[:, 1], points[:, 0]))
    return np.abs(a - a[0]) / (2 * np.pi)


@pytest.mark.parametrize("ends", ["closed_ground", "closed", "open"])
def test_uniform_spring_exact_helices_on_the_cylinder_and_ends_at_the_free_length(ends):
    s = spring(ends=ends, tol=1e-7)
    h = s.centerline
    p, _, u = samples(s)
    n = turns_of(p)
    exact = np.zeros(len(n), bool)
    for a, b, kind in s.spans:
        if kind in ("closed", "active"):
            exact |= (n >= a) & (n <= b)
    assert exact.sum() > 0.5 * len(n)
    assert np.abs(radial(p[exact]) - D / 2).max() <= 1e-12 * D
    assert np.abs(radial(p) - D / 2).max() <= 1e-7 * D  # the transitions: within tol
    z0 = 0.0 if ends == "closed_ground" else d / 2
    np.testing.assert_allclose([p[0, 2], p[-1, 2]], [z0, L0 - z0], atol=1e-9 * L0)
    assert n[-1] == pytest.approx(s.total_coils, abs=1e-9)
    # closed coils at the touching pitch, active coils at the one pitch that gives L0
    if ends != "open":
        assert s.pitch(0.3) == s.closed_pitch == touching_pitch(D, d)
        rise = p[-1, 2] - p[0, 2]
        w = 0.5  # turns of each transition: its rise is w (p_c + p) / 2 (the blend is symmetric)
        p_active = (rise - (2 * s.dead_coils + w) * s.closed_pitch) / (NA - w)
        assert s.pitch(s.total_coils / 2) == pytest.approx(p_active, rel=1e-12)
        # the tip touches the coil above
        assert s.height(1.0) - s.height(0.0) == pytest.approx(s.closed_pitch, rel=1e-14)
    # every exact helix has the cylinder's radius and its span's pitch
    radii, pitches = h.radii, h.pitches
    assert np.abs(radii[[0, -1]] - D / 2).max() <= 1e-12 * D
    assert pitches[0] == pytest.approx(s.pitch(0.0), rel=1e-12)


@pytest.mark.parametrize("pitch", [None, lambda u: 1 + 0.8 * u**2, [[0, 1], [0.5, 1.6], [1, 1.1]]])
@pytest.mark.parametrize("tol", [1e-5, 1e-7])
def test_centerline_within_tol_of_its_design_between_the_checked_points(pitch, tol):
    s = spring(pitch=pitch, tol=tol)
    h = s.centerline
    # 16 points a segment, against the designed curve at the same arc length
    u = (h.breaks[:-1, None] + h.lengths[:, None] * np.linspace(0, 1, 16, endpoint=False)).ravel()
    p = h.evaluate(u)
    theta = 2 * np.pi * turns_of(p)
    want = s._design.points(theta)
    s_design = s._design.height_and_length(theta)[1]
    assert np.abs(s_design - u).max() <= tol * D  # the arc length is the design's
    assert np.linalg.norm(p - want, axis=1).max() <= tol * D
    assert s.deviation <= tol * D
    assert np.abs(radial(p) - D / 2).max() <= tol * D


def test_varying_parts_converge_faster_than_midpoint_sampling():
    """The paired halves (mean -/+ a third of the change) cut the error of a transition by
    at least 8 per halving of the segments; sampling each piece at its midpoint (Definition
    6.3.4) only by 4."""
    from geomspline.helix import helix_spline_from_natural
    from geomspline.springs import _varying_part

    s = spring()
    design = s._design
    a, b = (2 * np.pi * t for t in s.spans[1][:2])
    assert s.spans[1][2] == "transition"
    theta = np.linspace(a, b, 4001)
    want = design.points(theta)
    s_of = design.height_and_length(theta)[1] - design.height_and_length(a)[1]

    def error(h):
        return np.linalg.norm(h.evaluate(np.clip(s_of, 0, h.total_length)) - want, axis=1).max()

    ours, midpoint = [], []
    for n in (8, 16, 32):
        rel, k, tau, _ = _varying_part(design, a, b, n)
        ours.append(error(helix_spline(rel, k, tau, origin=want[0], frame=design.frames(np.array(a)))))
        th = design.theta_at(np.linspace(0, rel[-1], 4 * n + 1)[1::2] + design.height_and_length(a)[1],
                             np.linspace(a, b, 4 * n + 1)[1::2])  # the midpoints of 2n equal pieces
        kk, tt = design.natural(th)
        midpoint.append(error(helix_spline_from_natural(kk, tt, rel[-1], 2 * n, origin=want[0],
                                                        frame=design.frames(np.array(a)))))
    assert ours[1] <= ours[0] / 8 and ours[2] <= ours[1] / 8
    assert midpoint[2] >= midpoint[1] / 5 and ours[2] < midpoint[2] / 100


def end_frames(h):
    e, _ = transport(h.curvatures, h.torsions, h.lengths)
    return np.swapaxes(e, 1, 2) @ h.frames


def test_g2_joints_and_curvature_torsion_jumps_of_the_order_of_a_segment():
    for pitch in (None, [[0, 1], [0.5, 1.6], [1, 1.1]]):
        jumps = []
        for tol in (1e-5, 1e-7):
            s = spring(pitch=pitch, tol=tol)
            h = s.centerline
            ends = end_frames(h)
            assert np.abs(ends[:-1] - h.frames[1:]).max() < 1e-12  # T, N, B continuous
            ends_p = h.evaluate(h.breaks[1:-1] - 1e-300)
            assert np.linalg.norm(ends_p - h.start_points[1:], axis=1).max() < 1e-12 * D
            # the designed k, tau change by at most this much over a segment
            theta = np.linspace(0, 2 * np.pi * s.total_coils, 20001)
            k, tau = s._design.natural(theta)
            dk, dt = (np.abs(np.diff(v)).max() / np.diff(theta)[0] for v in (k, tau))
            seg = np.diff(2 * np.pi * turns_of(h.start_points)).max() * 2  # two halves a segment
            jk, jt = np.abs(np.diff(h.curvatures)).max(), np.abs(np.diff(h.torsions)).max()
            assert jk <= dk * seg and jt <= dt * seg
            jumps.append((jk, jt))
        assert jumps[1][0] < 0.5 * jumps[0][0] and jumps[1][1] < 0.5 * jumps[0][1]


def at_turns(s, want, n, u):
    """Centreline points at ``want`` turns (polar angle 2 pi want), by Newton from the samples."""
    h = s.centerline
    x = np.interp(want, n, u)
    for _ in range(4):
        p, t = h.evaluate(x), h.tangent(x)
        angle = np.interp(x, u, 2 * np.pi * n)
        angle += np.angle(np.exp(1j * (np.arctan2(p[:, 1], p[:, 0]) - angle)))  # unwrapped near the guess
        rate = (p[:, 0] * t[:, 1] - p[:, 1] * t[:, 0]) / radial(p) ** 2
        x = np.clip(x - (angle - 2 * np.pi * want) / rate, 0, h.total_length)
    return h.evaluate(x)


def test_variable_pitch_measured_back_from_the_centerline():
    table = [[0, 1.0], [0.3, 1.8], [0.7, 1.2], [1, 1.0]]
    s = spring(pitch=table, L0=60.0, na=8, tol=1e-7)
    p, t, u = samples(s, 64)
    n = turns_of(p)
    # local pitch 2 pi dz/dtheta from the tangent: dtheta/ds = (x T_y - y T_x) / rho^2
    dtheta = (p[:, 0] * t[:, 1] - p[:, 1] * t[:, 0]) / radial(p) ** 2
    measured = 2 * np.pi * t[:, 2] / dtheta
    assert np.abs(measured / s.pitch(n) - 1).max() <= 1e-4  # tangents: O(h^2) off the design's
    # the rise over each turn, as a spring maker measures the pitch: within the position tol
    k = np.arange(0, s.total_coils - 1, 0.5)
    rise = at_turns(s, k + 1, n, u)[:, 2] - at_turns(s, k, n, u)[:, 2]
    want = s.height(k + 1) - s.height(k)
    assert np.abs(rise - want).max() <= 2 * s.tol * D
    # the shape is the table's, scaled: pitch(u) / pitch(0) follows the cubic spline
    from scipy.interpolate import CubicSpline

    shape = CubicSpline(*np.array(table).T)
    u = np.array([0.3, 0.5, 0.7])
    inside = s.dead_coils + s.active_coils * u
    np.testing.assert_allclose(s.pitch(inside) / s.pitch(s.dead_coils + 0.5), shape(u) / shape(0.5 / 8), rtol=1e-12)
    assert p[-1, 2] == pytest.approx(60.0, abs=1e-9)  # scaled to the free length
    table_rows = s.pitch_table(0.25)
    assert np.all(np.diff(table_rows[:, 1]) > 0) and table_rows[-1, 1] == pytest.approx(60.0, abs=1e-9)
    assert table_rows[0, 2] == pytest.approx(s.closed_pitch) and table_rows[:, 2].max() > 1.5 * table_rows[:, 2].min()


def test_callable_pitch_is_followed():
    s = spring(pitch=lambda u: 1 + np.sin(np.pi * u), L0=70.0, tol=1e-7)
    n = s.dead_coils + np.linspace(0.1, 0.9, 9) * NA
    got = s.pitch(n) / s.pitch(s.dead_coils + 0.5 * NA)
    np.testing.assert_allclose(got, (1 + np.sin(np.pi * np.linspace(0.1, 0.9, 9))) / 2, rtol=1e-6)


def neighbour_gap(s, per_turn=180):
    """Shortest distance between the centreline and its next turn: sampled, then refined."""
    h = s.centerline
    u = np.linspace(0.0, h.total_length, int(per_turn * s.total_coils) + 1)
    p = h.evaluate(u)
    n = turns_of(p)
    best = (np.inf, 0, 0)
    for i in range(0, len(u), 3):
        j = np.flatnonzero((n - n[i] > 0.5) & (n - n[i] < 1.5))
        if j.size:
            dist = np.linalg.norm(p[j] - p[i], axis=1)
            m = int(np.argmin(dist))
            if dist[m] < best[0]:
                best = (dist[m], u[i], u[j[m]])

    def f(x):
        a, b = np.clip(x, 0, h.total_length)
        return np.sum((h.evaluate(a) - h.evaluate(b)) ** 2)

    res = minimize(f, best[1:], method="Nelder-Mead", options={"xatol": 1e-10, "fatol": 1e-16})
    return min(best[0], np.sqrt(res.fun))


@pytest.mark.parametrize("kw", [dict(), dict(pitch=[[0, 1], [0.5, 3], [1, 1]], L0=45.0), dict(L0=30.0)])
def test_neighbouring_coils_never_closer_than_the_wire(kw):
    s = spring(**kw)
    gap = neighbour_gap(s)
    assert gap >= d * (1 - 1e-9) - 2 * s.tol * D
    assert gap <= d * (1 + 1e-6)  # the closed coils touch


def test_touching_pitch_makes_neighbouring_turns_one_wire_apart():
    for dm, dw in ((20.0, 2.0), (8.0, 2.0), (50.0, 1.0)):
        p = touching_pitch(dm, dw)
        alpha = np.arctan(p / (np.pi * dm))
        assert dw < p < dw / np.cos(alpha) * (1 + 1e-3)
        # brute force over the next turn
        def dist(phi):
            return np.sqrt(dm**2 / 2 * (1 - np.cos(phi)) + (p * phi / (2 * np.pi)) ** 2)

        phi = np.linspace(np.pi, 2 * np.pi, 20001)
        best = phi[np.argmin(dist(phi))]
        fine = np.linspace(best - 2e-4, best + 2e-4, 20001)
        assert dist(fine).min() == pytest.approx(dw, rel=1e-12)


def test_spring_makers_numbers_against_the_formulas():
    g = 79_300.0
    s = spring(ends="open", L0=40.0)  # one exact helix: every length has a closed form
    pitch = (40.0 - d) / NA
    assert s.rate == pytest.approx(g * d**4 / (8 * D**3 * NA), rel=1e-14)
    assert s.wire_length == pytest.approx(NA * np.hypot(np.pi * D, pitch), rel=1e-12)
    assert s.mass == pytest.approx(7.85e-9 * np.pi * d**2 / 4 * s.wire_length, rel=1e-14)
    c = D / d
    assert s.spring_index == c
    assert s.wahl_factor == pytest.approx((4 * c - 1) / (4 * c - 4) + 0.615 / c, rel=1e-14)
    assert s.shear_stress(100.0) == pytest.approx(s.wahl_factor * 8 * 100.0 * D / (np.pi * d**3), rel=1e-14)
    assert s.shear_stress(deflection=5.0) == pytest.approx(s.shear_stress(s.rate * 5.0), rel=1e-14)
    assert s.solid_height == pytest.approx(NA * touching_pitch(D, d) + d, rel=1e-14)
    assert s.max_deflection == pytest.approx(40.0 - s.solid_height)
    g2 = spring(ends="closed_ground", shear_modulus=40_000.0, density=8.0e-9)
    assert g2.rate == pytest.approx(40_000.0 * d**4 / (8 * D**3 * NA), rel=1e-14)
    assert g2.solid_height == pytest.approx((NA + 2) * g2.closed_pitch, rel=1e-14)
    assert g2.total_coils == NA + 2 and g2.wire_length > (NA + 2) * np.pi * D


def test_left_handed_is_the_mirror_image():
    r, left = spring(), spring(handedness="left")
    assert (left.centerline.torsions[[0, -1]] < 0).all() and (r.centerline.torsions[[0, -1]] > 0).all()
    u = np.linspace(0, r.centerline.total_length, 400)
    np.testing.assert_allclose(left.centerline.evaluate(u), r.centerline.evaluate(u) * [1, -1, 1], atol=1e-12 * D)
    assert left.rate == r.rate


def test_pitch_text_is_the_table_or_the_expression_it_reads_as():
    table = pitch_shape("0:1, 0.5:2; 1:1.5")
    assert table == [(0.0, 1.0), (0.5, 2.0), (1.0, 1.5)]
    u = np.linspace(0, 1, 11)
    np.testing.assert_array_equal(pitch_shape("1 + sin(pi*u)")(u), 1 + np.sin(np.pi * u))
    assert pitch_shape(None) is None and pitch_shape("  ") is None and pitch_shape([[0, 1], [1, 2]]) == [[0, 1], [1, 2]]
    # the spring made from the text is the one made from the values
    a, b = spring(pitch=pitch_shape("0:1, 1:2")), spring(pitch=[(0, 1), (1, 2)])
    np.testing.assert_array_equal(a.centerline.breaks, b.centerline.breaks)
    with pytest.raises(ValueError, match="expected u:pitch pairs"):
        pitch_shape("0:1, 1")
    with pytest.raises(ValueError, match="pitch: unknown name 's'"):
        pitch_shape("1 + s")


def test_active_pitch_clearance_and_the_touching_warning():
    uniform = spring()
    lo, hi = uniform.active_pitch
    assert lo == pytest.approx(hi, rel=1e-12) == pytest.approx(float(uniform.pitch(uniform.total_coils / 2)), rel=1e-12)
    assert uniform.coil_clearance == pytest.approx(lo - uniform.closed_pitch, rel=1e-12) and uniform.touching is None
    # variable: the extremes of the scaled shape 1 + sin(pi u) over the coils between the transitions
    with pytest.warns(SpringWarning, match="buckle"):   # L0 / D 3.5, open ends
        var = spring(pitch=lambda u: 1 + np.sin(np.pi * u), L0=70.0, ends="open")
    lo, hi = var.active_pitch
    assert hi == pytest.approx(2 * lo, rel=1e-6) and hi == pytest.approx(float(var.pitch(var.total_coils / 2)), rel=1e-9)
    # nearly solid: the active pitch within NEAR_TOUCH d of the touching pitch
    total = NA + 2
    close = spring(L0=total * touching_pitch(D, d) + NA * 0.5 * NEAR_TOUCH * d)
    assert 0 < close.coil_clearance < NEAR_TOUCH * d and "nearly touch" in close.touching


def test_mirrored_twice_is_the_same_spline():
    h = spring(pitch=[(0, 1), (1, 2)]).centerline
    back = mirrored(mirrored(h))
    np.testing.assert_array_equal(back.start_points, h.start_points)
    np.testing.assert_array_equal(back.frames, h.frames)
    np.testing.assert_array_equal(back.torsions, h.torsions)


def test_buckling_warning_above_the_slenderness_limit():
    with pytest.warns(SpringWarning, match="buckle"):
        slim = spring(D=8.0, d=1.0, L0=60.0, na=20)
    assert slim.buckling and slim.slenderness == 7.5 > slim.buckling_limit
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert spring().buckling is None


def test_bad_input_names_the_limit():
    with pytest.raises(ValueError, match="wire_diameter 20 must be smaller than mean_diameter 20"):
        spring(d=20.0)
    with pytest.raises(ValueError, match="below the solid height"):
        spring(L0=15.0)
    with pytest.raises(ValueError, match="pitch .* below .* coils would intersect"):
        spring(pitch=[[0, 1], [0.5, 0.1], [1, 1]], L0=25.0)
    for name, value in (("mean_diameter", -1.0), ("wire_diameter", np.nan), ("free_length", np.inf),
                        ("active_coils", 0)):
        args = dict(mean_diameter=D, wire_diameter=d, free_length=L0, active_coils=NA)
        args[name] = value
        with pytest.raises(ValueError, match=f"{name} must be a finite number > 0"):
            compression_spring(**args)
    with pytest.raises(ValueError, match="ends must be one of"):
        spring(ends="squared")
    with pytest.raises(ValueError, match="handedness"):
        spring(handedness="up")
    with pytest.raises(ValueError, match="open ends have no closed coils"):
        spring(ends="open", dead_coils=1.0)
    with pytest.raises(ValueError, match="transition"):
        spring(transition=3.5)
    with pytest.raises(ValueError, match="u must increase strictly from 0 to 1"):
        spring(pitch=[[0.2, 1], [1, 2]])
    with pytest.raises(ValueError, match="finite and > 0"):
        spring(pitch=lambda u: 1 - 2 * u)
