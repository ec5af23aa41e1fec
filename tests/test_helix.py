"""Helix splines (seed 6.3.2): the seed's G, E, H, exact helices, chaining, natural equations."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from geomspline.helix import HelixSpline, helix_spline, helix_spline_from_natural


def seed_g(k, tau, s):
    """G(k, tau, s) exactly as printed in (6.3.4)."""
    w = np.hypot(k, tau)
    c, sn = np.cos(w * s), np.sin(w * s)
    return np.array([[-k / w * sn, -c, tau / w * sn],
                     [k / w * c, -sn, -tau / w * c],
                     [tau / w, 0.0, k / w]])


def seed_h(k, tau, s):
    """H(k, tau, s) exactly as printed in (6.3.6)."""
    w = np.hypot(k, tau)
    return np.array([(tau**2 * w * s + k**2 * np.sin(w * s)) / w**3,
                     k * (1 - np.cos(w * s)) / w**2,
                     k * tau * (w * s - np.sin(w * s)) / w**3])


def frenet_rhs(k, tau):
    """(6.3.15): r' = T, T' = k N, N' = -k T + tau B, B' = -tau N; k, tau callables."""
    def rhs(s, y):
        t, n, b = y[3:6], y[6:9], y[9:12]
        ks, ts = k(s), tau(s)
        return np.concatenate([t, ks * n, -ks * t + ts * b, -ts * n])
    return rhs


def integrate_frenet(k, tau, length, s, frame=np.eye(3), origin=np.zeros(3)):
    y0 = np.concatenate([origin, np.asarray(frame, dtype=float).ravel()])
    sol = solve_ivp(frenet_rhs(k, tau), (0.0, length), y0, method="DOP853",
                    rtol=1e-12, atol=1e-12, dense_output=True)
    y = sol.sol(s).T
    return y[:, :3], y[:, 3:].reshape(-1, 3, 3)


@pytest.mark.parametrize("k, tau, s", [(1.3, 0.7, 2.1), (0.5, -1.2, 5.0), (2.0, 0.0, 1.0),
                                       (1e-3, 2.0, 0.3), (0.8, 0.35, 9.0)])
def test_one_segment_matches_seed_formulas_and_frenet_integration(k, tau, s):
    h = helix_spline([0.0, s], [k], [tau])
    u = np.linspace(0.0, s, 7)
    # (6.3.9) with frame I at s = 0: r(u) = H(u); (6.3.8): rows T, N, B of frame(u) are the
    # columns of E(u) = G(0)^T G(u)
    want_p = np.array([seed_h(k, tau, v) for v in u])
    want_f = np.array([(seed_g(k, tau, 0).T @ seed_g(k, tau, v)).T for v in u])
    assert np.abs(h.evaluate(u) - want_p).max() < 1e-13
    assert np.abs(h.frame(u) - want_f).max() < 1e-13
    p, f = integrate_frenet(lambda _: k, lambda _: tau, s, u)
    assert np.abs(h.evaluate(u) - p).max() < 1e-9
    assert np.abs(h.frame(u) - f).max() < 1e-9
    assert np.allclose(h.tangent(u), f[:, 0], atol=1e-9)


def test_small_arguments_lines_and_planar_arcs_are_exact():
    s = np.linspace(0.0, 2.0, 9)
    line = helix_spline([0.0, 2.0], [0.0], [0.0])
    assert np.array_equal(line.evaluate(s), np.column_stack([s, 0 * s, 0 * s]))
    assert line.radii[0] == 0 and line.pitches[0] == 0 and np.allclose(line.axes[0], [1, 0, 0])
    twisted = helix_spline([0.0, 2.0], [0.0], [3.0])  # a line whose normal turns
    assert np.abs(twisted.evaluate(s) - line.evaluate(s)).max() < 1e-15
    assert np.allclose(twisted.frame(s)[:, 1], np.column_stack([0 * s, np.cos(3 * s), np.sin(3 * s)]))
    k = 0.7
    arc = helix_spline([0.0, 2.0], [k], [0.0])
    circle = np.column_stack([np.sin(k * s) / k, (1 - np.cos(k * s)) / k, 0 * s])
    assert np.abs(arc.evaluate(s) - circle).max() < 1e-15
    # tiny curvature / tiny w s: the seed's printed H loses every digit, ours keeps them
    for k, tau in [(1e-9, 0.0), (1e-8, 1e-8), (3e-7, 2e-4)]:
        h = helix_spline([0.0, 1.0], [k], [tau])
        p = h.evaluate(np.array([1.0]))[0]
        # series of H at s = 1: (1 - k^2/6, k/2 (1 - w^2/12), k tau/6 (1 - w^2/20)) + O(w^4)
        w2 = k * k + tau * tau
        want = np.array([1 - k * k / 6, k / 2 * (1 - w2 / 12), k * tau / 6 * (1 - w2 / 20)])
        assert np.allclose(p, want, rtol=1e-12, atol=0)


def natural(k_amp=0.5, tau_amp=0.4):
    k = lambda s: 1.0 + k_amp * np.sin(s)  # noqa: E731
    tau = lambda s: 0.3 + tau_amp * np.cos(1.5 * s)  # noqa: E731
    return k, tau, 0.5 * k_amp, 1.5 * tau_amp  # m' = max |k'|, |tau'| is given separately


def test_natural_equations_bound_of_theorem_633_and_second_order_with_midpoints():
    k, tau, _, _ = natural()
    length = 6.0
    s = np.linspace(0.0, length, 601)
    ref, ref_frames = integrate_frenet(k, tau, length, s)
    m = 1.5  # k <= 1.5, |tau| <= 0.7 (6.3.14)
    m_prime = 0.6  # |k'| <= 0.5, |tau'| <= 0.6
    errs = {}
    for sample in ("midpoint", "left", "right"):
        errs[sample] = []
        for segments in (10, 20, 40, 80):
            h = helix_spline_from_natural(k, tau, length, segments, sample=sample)
            e = np.linalg.norm(h.evaluate(s) - ref, axis=1)
            bound = 3 / (2 * np.sqrt(2)) * m_prime * s**2 * np.exp(np.sqrt(2) * m * s) * (length / segments)
            assert (e <= bound + 1e-12).all(), (sample, segments)  # (6.3.12)
            de = np.linalg.norm(h.tangent(s) - ref_frames[:, 0], axis=1)
            assert (de <= 2 * bound / np.maximum(s, 1e-300) + 1e-12).all()  # (6.3.13)
            errs[sample].append(e.max())
    order = np.log2(np.array(errs["midpoint"][:-1]) / errs["midpoint"][1:])
    assert order.min() >= 1.8
    assert np.log2(errs["left"][-2] / errs["left"][-1]) > 0.8  # first order otherwise


def test_graded_pieces_follow_the_local_error():
    k, tau, _, _ = natural()
    length = 6.0
    s = np.linspace(0.0, length, 401)
    ref, _ = integrate_frenet(k, tau, length, s)
    err = {}
    for graded in (False, True):
        h = helix_spline_from_natural(k, tau, length, 200, graded=graded)
        assert len(h) == 200 and h.breaks[0] == 0 and h.breaks[-1] == length
        err[graded] = np.linalg.norm(h.evaluate(s) - ref, axis=1).max()
    assert err[True] < 0.5 * err[False]
    # where k tau' - k' tau is large the pieces are short
    mid = 0.5 * (h.breaks[1:] + h.breaks[:-1])
    d = 1e-6
    c = np.abs((k(mid + d) - k(mid - d)) * tau(mid) - k(mid) * (tau(mid + d) - tau(mid - d))) / (2 * d)
    assert np.corrcoef(np.log(h.lengths), np.log(c + 1e-3))[0, 1] < -0.8
    with pytest.raises(ValueError, match="graded"):
        helix_spline_from_natural(k, tau, length, [0.0, 1.0, length], graded=True)


def test_every_segment_is_an_exact_helix_on_its_cylinder_with_constant_pitch():
    k, tau, _, _ = natural(tau_amp=1.0)  # torsion changes sign: both hands occur
    h = helix_spline_from_natural(k, tau, 8.0, 12)
    assert (h.torsions > 0).any() and (h.torsions < 0).any()
    for i in range(len(h)):
        s = np.linspace(h.breaks[i], h.breaks[i + 1], 25)
        s[-1] -= 1e-12 * h.lengths[i]  # stay inside segment i
        p = h.evaluate(s)
        d = h.axes[i]
        assert np.isclose(np.linalg.norm(d), 1.0)
        w2 = h.curvatures[i] ** 2 + h.torsions[i] ** 2
        darboux = h.torsions[i] * h.frames[i, 0] + h.curvatures[i] * h.frames[i, 2]
        assert np.allclose(d, darboux / np.sqrt(w2))
        rel = p - h.axis_points[i]
        axial = rel @ d
        radial = rel - axial[:, None] * d
        assert np.allclose(np.linalg.norm(radial, axis=1), h.radii[i], rtol=1e-12, atol=1e-13)
        assert np.isclose(h.radii[i], h.curvatures[i] / w2)
        # angle about the axis (right-handed about d) against axial advance: slope b = tau / w^2
        e1 = radial[0] / np.linalg.norm(radial[0])
        e2 = np.cross(d, e1)
        angle = np.unwrap(np.arctan2(radial @ e2, radial @ e1))
        assert np.all(np.diff(angle) > 0)  # the frame turns positively about its Darboux axis
        assert np.allclose(axial - axial[0], h.pitches[i] / (2 * np.pi) * angle, atol=1e-12)
        assert np.sign(h.pitches[i]) == np.sign(h.torsions[i])  # handedness


def test_frame_is_continuous_at_every_joint():
    k, tau, _, _ = natural()
    h = helix_spline_from_natural(k, tau, 6.0, 25)
    for i in range(len(h) - 1):
        alone = helix_spline([0.0, h.lengths[i]], [h.curvatures[i]], [h.torsions[i]],
                             origin=h.start_points[i], frame=h.frames[i])
        end = alone.frame(np.array(h.lengths[i]))
        assert np.abs(end - h.frames[i + 1]).max() < 1e-12  # T, N and B
        assert np.abs(alone.evaluate(np.array(h.lengths[i])) - h.start_points[i + 1]).max() < 1e-12


def test_contract_arrays_origin_frame_and_long_chains():
    rot = np.linalg.qr(np.random.default_rng(3).normal(size=(3, 3)))[0]
    rot *= np.sign(np.linalg.det(rot))
    origin = np.array([1.0, -2.0, 0.5])
    breaks = np.array([1.0, 1.5, 3.0, 3.2])
    base = helix_spline(breaks, [1.0, 0.0, 2.0], [0.4, -0.3, 0.0])
    moved = helix_spline(breaks, [1.0, 0.0, 2.0], [0.4, -0.3, 0.0], origin=origin, frame=rot)
    assert isinstance(moved, HelixSpline) and len(moved) == 3
    assert moved.total_length == pytest.approx(2.2)
    shapes = {"breaks": (4,), "curvatures": (3,), "torsions": (3,), "lengths": (3,), "start_points": (3, 3),
              "frames": (3, 3, 3), "axes": (3, 3), "axis_points": (3, 3), "radii": (3,), "pitches": (3,)}
    for name, shape in shapes.items():
        assert getattr(moved, name).shape == shape, name
    s = np.linspace(1.0, 3.2, 50).reshape(5, 10)
    assert moved.evaluate(s).shape == (5, 10, 3) and moved.frame(s).shape == (5, 10, 3, 3)
    # a rigid motion: frame rows T, N, B of the start map the identity-frame curve
    assert np.allclose(moved.evaluate(s), origin + base.evaluate(s) @ rot, atol=1e-14)
    assert np.allclose(moved.frame(s), base.frame(s) @ rot, atol=1e-14)
    # 20,000 segments: frames stay orthonormal, joints stay continuous
    m = 20000
    long = helix_spline(np.linspace(0, 200, m + 1), 1 + 0.5 * np.sin(np.arange(m)), np.cos(np.arange(m)))
    f = long.frames
    assert np.abs(f @ np.swapaxes(f, 1, 2) - np.eye(3)).max() < 1e-12
    assert np.abs(long._end_points[:-1] - long.start_points[1:]).max() < 1e-11
    assert np.abs(long._end_frames[:-1] - f[1:]).max() < 1e-12


def test_bad_input_is_refused_clearly():
    with pytest.raises(ValueError, match="increase strictly"):
        helix_spline([0.0, 2.0, 1.0], [1.0, 1.0], [0.0, 0.0])
    with pytest.raises(ValueError, match="non-finite"):
        helix_spline([0.0, 1.0, 2.0], [1.0, np.nan], [0.0, 0.0])
    with pytest.raises(ValueError, match=">= 0"):
        helix_spline([0.0, 1.0], [-1.0], [0.0])
    with pytest.raises(ValueError, match="one per segment"):
        helix_spline([0.0, 1.0, 2.0], [1.0, 1.0, 1.0], [0.0, 0.0])
    with pytest.raises(ValueError, match="parallel"):
        helix_spline([0.0, 1.0], [1.0], [0.0], frame=[[1, 0, 0], [2, 0, 0]])
    with pytest.raises(ValueError, match="right-handed"):
        helix_spline([0.0, 1.0], [1.0], [0.0], frame=[[1, 0, 0], [0, 1, 0], [0, 0, -1]])
    with pytest.raises(ValueError, match="origin"):
        helix_spline([0.0, 1.0], [1.0], [0.0], origin=[0, np.nan, 0])
    h = helix_spline([0.0, 1.0], [1.0], [0.0])
    with pytest.raises(ValueError, match="outside"):
        h.evaluate(1.5)
    k, tau, _, _ = natural()
    with pytest.raises(ValueError, match="must be > 0"):
        helix_spline_from_natural(lambda s: np.cos(s), tau, 3.0, 10)  # k < 0 past pi/2
    with pytest.raises(ValueError, match="not finite"):
        helix_spline_from_natural(k, lambda s: np.where(s > 1, np.nan, 0.3), 3.0, 10)
    with pytest.raises(ValueError, match="outside its piece"):
        helix_spline_from_natural(k, tau, 2.0, 2, sample=[0.5, 0.5])
    with pytest.raises(ValueError, match="sample"):
        helix_spline_from_natural(k, tau, 2.0, 2, sample="centre")
    with pytest.raises(ValueError, match="positive integer"):
        helix_spline_from_natural(k, tau, 2.0, 0)
    with pytest.raises(ValueError, match="from 0 to length"):
        helix_spline_from_natural(k, tau, 2.0, [0.0, 1.0, 1.5])
    with pytest.raises(ValueError, match="do not join"):
        HelixSpline([0, 1, 2], [1, 1], [0, 0], np.zeros((2, 3)), np.stack([np.eye(3)] * 2))


@pytest.mark.parametrize("k, tau, length", [(1e300, 0.0, 1.0), (1.0, 1e300, 1.0), (1.0, 0.0, 1e300),
                                            (1e200, 1e200, 1e-100), (0.3, 0.1, 1e12)])
def test_values_out_of_range_are_errors_not_nan(k, tau, length):
    """A segment turning more than MAX_SEGMENT_TURN rad cannot be represented (the angle's
    own rounding exceeds 1e-8 rad): ValueError, never a spline that evaluates to NaN."""
    with pytest.raises(ValueError, match="rad"):
        helix_spline_from_natural(k, tau, length, 1)
    with pytest.raises(ValueError, match="rad"):
        helix_spline([0.0, length], [k], [tau])


@pytest.mark.parametrize("k, length", [(1e200, 3e-200), (1e-200, 1.0), (1e150, 2e-150)])
def test_extreme_but_representable_values_stay_exact(k, length):
    """E and H are written in k/w, tau/w and theta = w u: no k^2 or u^3 overflows, and a
    huge curvature over a tiny length is still a circle of radius 1/k."""
    h = helix_spline([0.0, length], [k], [0.0])
    s = np.linspace(0.0, length, 7)
    p = h.evaluate(s)
    assert np.isfinite(p).all() and np.isfinite(h.frame(s)).all()
    centre = h.axis_points[0]
    np.testing.assert_allclose(np.linalg.norm((p - centre) * k, axis=1), 1.0, rtol=1e-12)  # (scaled: |1e-200|^2 underflows)
    chord = np.linalg.norm((p[-1] - p[0]) * k)
    assert chord == pytest.approx(2 * np.sin(k * length / 2), rel=1e-12)


@pytest.mark.parametrize("k, tau, turns", [(1.0, 0.0, 3.2), (0.8, 1e-12, 40.0), (0.5, 0.7, 7.5), (2.0, -0.3, 0.2)])
def test_subdivided_is_the_same_curve_in_short_pieces(k, tau, turns):
    w = np.hypot(k, tau)
    length = 2 * np.pi * turns / w
    h = helix_spline([0.0, 0.5, 0.5 + length], [0.0, k], [0.0, tau], origin=(1, 2, 3))
    pieces = h.subdivided(np.pi)
    assert np.all(np.hypot(pieces.curvatures, pieces.torsions) * pieces.lengths <= np.pi * (1 + 1e-12))
    assert len(pieces) == 1 + max(1, int(np.ceil(2 * turns - 1e-12)))
    s = np.linspace(0.0, h.total_length, 2001)
    scale = max(1.0, length)
    np.testing.assert_allclose(pieces.evaluate(s), h.evaluate(s), atol=1e-12 * scale)
    np.testing.assert_allclose(pieces.frame(s), h.frame(s), atol=1e-12 * scale)
    # the pieces join with a common point and frame, checked by the full constructor
    HelixSpline(pieces.breaks, pieces.curvatures, pieces.torsions, pieces.start_points, pieces.frames)
    assert h.subdivided(1e9) is h
    with pytest.raises(ValueError, match="max_turn"):
        h.subdivided(0.0)


def test_error_estimate_against_a_finer_spline_tracks_the_true_error():
    from geomspline.helix import helix_error_estimate

    k, tau, _, _ = natural()
    length = 6.0
    s = np.linspace(0.0, length, 601)
    ref, _ = integrate_frenet(k, tau, length, s)
    for segments in (10, 20, 40):
        h = helix_spline_from_natural(k, tau, length, segments)
        true = np.linalg.norm(h.evaluate(s) - ref, axis=1).max()
        estimate = helix_error_estimate(h, k, tau)
        # second order: the 8x finer spline is 64x closer to the curve, so the estimate is
        # the true error within a few percent (63/64 .. 65/64 of it, up to sampling)
        assert 0.9 * true < estimate < 1.1 * true, (segments, true, estimate)


def test_natural_equations_of_expressions_and_their_errors():
    from geomspline.helix import EquationError, NaturalEquations, natural_helix

    eqs = NaturalEquations([("k0", "1 + 0.5*s/length"), ("t0", "0.3*k0")], "k0", "t0 - 0.1", length=4.0)
    s = np.linspace(0.0, 4.0, 9)
    assert np.allclose(eqs.k(s), 1 + 0.5 * s / 4) and np.allclose(eqs.tau(s), 0.3 * (1 + 0.5 * s / 4) - 0.1)
    helix, deviation = natural_helix(eqs, 4.0, 16)
    same = helix_spline_from_natural(lambda u: 1 + 0.125 * u, lambda u: 0.3 + 0.0375 * u - 0.1, 4.0, 16)
    assert np.allclose(helix.evaluate(s), same.evaluate(s), atol=1e-12) and 0 < deviation < 1e-2
    for lets, k, message in [([("sin", "1")], "1", "let sin: not a free name"),
                             ([("s", "1")], "1", "let s: not a free name"),
                             ([("a", "1"), ("a", "2")], "1", "let a: not a free name"),
                             ([], "b + 1", "curvature: unknown name 'b'"),
                             ([("a", "1 +")], "a", "let a: invalid expression")]:
        with pytest.raises(EquationError, match=message):
            NaturalEquations(lets, k, "0", length=1.0)
    with pytest.raises(EquationError, match="torsion 'cos' is not a number"):
        NaturalEquations([], "1", "cos", length=1.0).tau(0.5)
    assert issubclass(EquationError, ValueError)
