"""Kurgla I / Kurgla II arc splines (seed 6.3.1) against exact references."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.special import fresnel

from geomspline.kurgla import kurgla1, kurgla2

X_NODES = np.array([0.0, 1.0, 2.5, 4.0])
K_NODES = np.array([0.3, -0.2, 0.25, 0.1])
SLOPE0 = 0.2


def mehlum_sin_psi(x):
    """sin psi(x) of Mehlum's exact solution: the integral of the piecewise-linear k(x)."""
    i = np.clip(np.searchsorted(X_NODES, x, side="right") - 1, 0, len(X_NODES) - 2)
    slope = np.diff(K_NODES) / np.diff(X_NODES)
    at_nodes = np.concatenate([[0.0], np.cumsum(0.5 * (K_NODES[:-1] + K_NODES[1:]) * np.diff(X_NODES))])
    u = x - X_NODES[i]
    return SLOPE0 / np.hypot(1.0, SLOPE0) + at_nodes[i] + K_NODES[i] * u + 0.5 * slope[i] * u * u


@pytest.fixture(scope="module")
def mehlum():
    """Y(x) of Definition 6.3.1: y' = tan psi integrated at tight tolerance."""
    def rhs(x, y):
        s = mehlum_sin_psi(x)
        return [s / np.sqrt(1 - s * s)]
    sol = solve_ivp(rhs, (X_NODES[0], X_NODES[-1]), [0.0], method="DOP853", rtol=1e-13, atol=1e-14,
                    dense_output=True)
    return lambda x: sol.sol(x)[0]


def test_kurgla1_converges_to_mehlum_at_second_order(mehlum):
    errs, slope_errs = [], []
    for n in (5, 9, 17, 33):  # (n - 1) doubles: the step width dx halves
        spline = kurgla1(X_NODES, K_NODES, steps=n, slope0=SLOPE0)
        assert len(spline) == 3 * (n - 1) + 1  # half steps at interior nodes merged
        p = spline.evaluate(np.linspace(0.0, spline.total_length, 1500))
        assert np.all(np.diff(p[:, 0]) > 0)  # a graph over x
        assert np.isclose(spline.end_points[-1, 0], X_NODES[-1], atol=1e-13)
        errs.append(np.abs(p[:, 1] - mehlum(p[:, 0])).max())
        # R'(x): slope against the exact one, at the step ends
        t = spline.start_tangents
        exact = np.tan(np.arcsin(mehlum_sin_psi(spline.start_points[:, 0])))
        slope_errs.append(np.abs(t[:, 1] / t[:, 0] - exact).max())
    for e in (errs, slope_errs):
        order = np.log2(np.array(e[:-1]) / e[1:])
        assert order.min() >= 1.8, order


def test_kurgla1_steps_are_exact_arcs_of_the_graph():
    n = 6
    spline = kurgla1(X_NODES, K_NODES, steps=n, y0=1.5, slope0=SLOPE0)
    x = spline.start_points[:, 0]
    h = np.diff(X_NODES) / (n - 1)
    # first step is half wide at x_0 with k = k^(0); the step over node 1 has k = k^(1)
    assert np.isclose(x[1] - x[0], h[0] / 2) and spline.curvatures[0] == K_NODES[0]
    over = np.searchsorted(x, X_NODES[1]) - 1
    assert np.isclose(spline.curvatures[over], K_NODES[1])
    assert np.isclose(x[over + 1] - x[over], (h[0] + h[1]) / 2)
    assert spline.start_points[0, 1] == 1.5
    # on every step sin(psi) is linear in x with slope k (d sin psi / dx = k)
    for i in range(len(spline)):
        s = spline.breaks[i] + np.linspace(0.0, spline.lengths[i], 11)
        s[-1] = min(s[-1], spline.total_length)
        t = spline.tangent(s)
        xs = spline.evaluate(s)[:, 0]
        assert np.allclose(np.diff(t[:, 1]) / np.diff(xs), spline.curvatures[i], rtol=1e-7, atol=1e-9)
    # C1 graph: positions and tangents continuous at the step ends
    assert np.allclose(spline.end_points[:-1], spline.start_points[1:], atol=1e-14)
    assert np.allclose(spline.end_tangents[:-1], spline.start_tangents[1:], atol=1e-14)


def clothoid(c, s):
    """Exact clothoid k = c s from the origin, heading 0 (scipy.special.fresnel)."""
    big_s, big_c = fresnel(s * np.sqrt(c / np.pi))
    return np.sqrt(np.pi / c) * np.column_stack([big_c, big_s])


def test_kurgla2_converges_to_the_clothoid_at_second_order():
    c = 0.7
    s = np.linspace(0.0, 3.0, 801)
    errs = []
    for n in (5, 9, 17, 33):
        spline = kurgla2([0.0, 1.0, 2.0, 3.0], c * np.array([0.0, 1.0, 2.0, 3.0]), steps=n)
        assert np.isclose(spline.total_length, 3.0)
        errs.append(np.linalg.norm(spline.evaluate(s) - clothoid(c, s), axis=1).max())
    order = np.log2(np.array(errs[:-1]) / errs[1:])
    assert order.min() >= 1.8, order


def test_kurgla2_start_heading_and_offset_curvature():
    # k = k0 + c s is a piece of the clothoid k = c u with u = s + k0 / c: rotate and move it
    c, k0, heading, start = 0.9, 0.6, 0.4, np.array([2.0, -1.0])
    u0 = k0 / c
    s = np.linspace(0.0, 2.0, 201)
    base = clothoid(c, s + u0) - clothoid(c, np.array([u0]))
    turn = heading - c * u0**2 / 2
    rot = np.array([[np.cos(turn), -np.sin(turn)], [np.sin(turn), np.cos(turn)]])
    want = start + base @ rot.T
    spline = kurgla2([0.0, 2.0], [k0, k0 + 2 * c], steps=[400], start=start, heading=heading)
    assert np.allclose(spline.start_tangents[0], [np.cos(heading), np.sin(heading)])
    assert np.linalg.norm(spline.evaluate(s) - want, axis=1).max() < 1e-5
    # constant curvature: every step lies on one circle
    ring = kurgla2([0.0, 1.0, 5.0], [2.0, 2.0, 2.0], steps=[3, 7])
    centre = ring.centers[0]
    assert np.allclose(ring.centers, centre) and np.allclose(ring.radii, 0.5)
    assert np.allclose(np.linalg.norm(ring.sample(200) - centre, axis=1), 0.5)


def test_bad_input_is_refused_clearly():
    with pytest.raises(ValueError, match=r"vertical.*x = 1\b"):
        kurgla1([0.0, 1.0, 2.0], [1.0, 1.0, 1.0], steps=4)  # sin psi = x reaches 1 at x = 1
    with pytest.raises(ValueError, match=r"x = 0\.5"):
        kurgla1([0.0, 1.0], [-2.0, -2.0], steps=3)
    with pytest.raises(ValueError, match="increase strictly"):
        kurgla1([0.0, 2.0, 1.0], [0.0, 0.0, 0.0], steps=3)
    with pytest.raises(ValueError, match="non-finite"):
        kurgla2([0.0, 1.0], [np.nan, 0.0], steps=3)
    with pytest.raises(ValueError, match="steps"):
        kurgla2([0.0, 1.0], [0.0, 1.0], steps=1)
    with pytest.raises(ValueError, match="steps"):
        kurgla2([0.0, 1.0, 2.0], [0.0, 1.0, 0.0], steps=[3])
    with pytest.raises(ValueError, match="one per node"):
        kurgla1([0.0, 1.0], [0.0], steps=3)
    with pytest.raises(ValueError, match="too steep"):
        kurgla1([0.0, 1.0], [0.0, 0.0], steps=3, slope0=1e300)
