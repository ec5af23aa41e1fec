"""A fit that cannot keep the inflections allowed stops at once (issue 27)."""

import numpy as np

from geomspline import approximate, count_inflections
from geomspline.approximate import approximate_arcs, polish, shooting
from geomspline.approximate.primitives import forced_changes, sharpest_turn


def wavy(n=2000):
    """The benchmark's wavy scanned contour: noise up to tol / 4 (tol 1e-3 of its extent)."""
    w = np.linspace(0, 2 * np.pi, n, endpoint=False)
    r = 1 + 0.1 * np.cos(3 * w) + 0.05 * np.sin(7 * w)
    p = np.c_[50 * r * np.cos(w), 30 * r * np.sin(w)]
    tol = 1e-3 * float(np.ptp(p, axis=0).max())
    return p + tol / 4 * np.random.default_rng(0).uniform(-1, 1, (n, 2)), tol


def test_firm_changes_skip_arcs_that_may_become_lines():
    """Only arcs sagging more than tol from their chords count."""
    L = np.full(4, 0.2)
    k = np.array([1.0, -1.0, 0.05, -1.0])  # sags 5e-3, 5e-3, 2.5e-4, 5e-3
    z = np.column_stack([np.zeros((4, 3)), k, np.log(L)])
    assert polish._firm_changes(z, False, 1e-3) == 1
    assert polish._firm_changes(z, False, 1e-5) == 3


def test_a_fit_with_too_many_inflections_stops_at_its_first_solve(monkeypatch):
    """The wavy contour's 22 runs fit only with 14 curvature sign changes against the 10
    allowed: without the check before solving (``forced_changes`` made 0) that fit ends
    after 4 solves (7 before); the 25-run fit is the same: certified, 12 sign changes, in
    three solves with those for its lines (a chain of more than 24 segments restores its
    joints in the fit's metric: 23 evaluations in all, 48 with the least change; 4 solves,
    29 evaluations, when every round started its damping at 1e-6)."""
    p, tol = wavy()
    calls = []
    solve = shooting.solve
    monkeypatch.setattr(shooting, "solve", lambda *a, **k: calls.append(len(a[0])) or solve(*a, **k))
    monkeypatch.setattr(approximate, "forced_changes", lambda *a: 0)
    s = approximate_arcs(p, tol, closed=True)
    assert len(s) == 25 and s.max_deviation <= tol and s.inflections == 12
    assert calls.count(22) == 4 and calls.count(25) == 3


def test_a_fit_every_chain_outturns_is_not_solved(monkeypatch):
    """Every chain within tol of the wavy contour changes its curvature sign at least 12
    times (``forced_changes``), so the 22-run fit (10 allowed) is refused before its
    first solve; the result is the same."""
    p, tol = wavy()
    scale = float(np.ptp(p, axis=0).max())
    lap = np.vstack([p, p[:1]]) / scale
    assert forced_changes(lap, tol / scale, True) == 12
    calls = []
    solve = shooting.solve
    monkeypatch.setattr(shooting, "solve", lambda *a, **k: calls.append(len(a[0])) or solve(*a, **k))
    s = approximate_arcs(p, tol, closed=True)
    assert len(s) == 25 and s.max_deviation <= tol and s.inflections == 12
    assert calls.count(22) == 0 and calls.count(25) == 3


def test_forced_changes_is_a_lower_bound():
    """A wave deeper than 2 tol forces its inflections, one within tol forces none, and
    the bound never exceeds the polyline's own count nor a certified chain's."""
    x = np.linspace(0, 4 * np.pi, 800)
    for amplitude, expected in ((1.0, 3), (0.5e-3, 0)):
        q = np.c_[x, amplitude * np.sin(x)] / (4 * np.pi)
        assert forced_changes(q, 1e-3, False) == expected
    p, tol = wavy(600)
    lap = np.vstack([p, p[:1]])
    for t in (0.5 * tol, tol, 3 * tol):
        forced = forced_changes(lap, t, True)
        assert forced <= count_inflections(p, closed=True)
        assert forced <= approximate_arcs(p, t, closed=True).inflections


def test_sharpest_turn_reads_the_chords_over_4_tol():
    """A square's corners turn 90 degrees; the chords of a circle of radius 100 tol, 4 tol
    long, meet at 4 / 100 rad; noise of tol / 4 at the scan's spacing stays well below 30 degrees."""
    s = np.linspace(0, 1, 200, endpoint=False)
    square = np.vstack([np.c_[s, 0 * s], np.c_[1 + 0 * s, s], np.c_[1 - s, 1 + 0 * s], np.c_[0 * s, 1 - s], [[0, 0]]])
    assert abs(np.degrees(sharpest_turn(square, 1e-2)) - 90) < 1e-9
    t = np.linspace(0, 2 * np.pi, 2001)
    circle = np.c_[np.cos(t), np.sin(t)]
    assert abs(sharpest_turn(circle, 1e-2) - 0.04) < 1e-3
    t = t[::4]  # the scan's spacing, 1.25 tol, and its noise
    noisy = np.c_[np.cos(t), np.sin(t)] + 2.5e-3 * np.random.default_rng(0).uniform(-1, 1, (len(t), 2))
    assert sharpest_turn(noisy, 1e-2) < np.radians(20)
