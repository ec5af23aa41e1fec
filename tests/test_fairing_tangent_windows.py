"""Given end tangents on a curve of more than ``FLOOR_POINTS`` points: the default schedule's
second run from the input (Step 1 skipped, ``_with_tangent_turns``) is made only on
``_TURN_WINDOW`` points at each given end, the rest held at the first run's points (issue
28: the run from the whole input cost 2.4 x the first on a 1e5-point half ellipse)."""

import numpy as np
import pytest

import geomspline.fairing as fairing
from geomspline.core.turns import count_inflections, crossing_chords
from geomspline.fairing import fair_points
from geomspline.fairing.model import Problem
from geomspline.fairing.noise import estimated_noise
from geomspline.fairing.repair import end_flips

N, SIGMA = 2400, 0.01


def _half_ellipse(seed=0):
    t = np.linspace(0.0, np.pi, N)
    p = np.c_[100 * np.cos(t), 30 * np.sin(t)]
    noise = np.random.default_rng(seed).normal(scale=SIGMA, size=p.shape)
    return p + noise, ((0.0, 1.0), (0.0, -1.0))


@pytest.mark.parametrize("end", [0, 1])
def test_end_window_moves_only_its_window_within_the_discs(end):
    q, ends = _half_ellipse()
    sigma = estimated_noise(q, False)
    radius = min(0.03, 6 * sigma)
    problem = Problem(q, radius, False, fairing.FAIR_DEFAULTS["lam"], ends, np.ones(N, bool))
    p = q + 0.5 * radius * np.c_[np.ones(N), np.zeros(N)]  # a stand-in first run, within the discs
    out = fairing._end_window(problem, q, p, sigma, end)
    w = fairing._TURN_WINDOW
    window = slice(0, w) if end == 0 else slice(N - w, N)
    rest = np.ones(N, bool)
    rest[window] = False
    np.testing.assert_array_equal(out[rest], p[rest])  # the held points and everything past them
    assert np.hypot(*(out[window] - q[window]).T).max() <= radius * (1 + 1e-12)
    assert not np.array_equal(out[window], p[window])


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_given_tangents_change_only_the_end_windows_of_the_first_run(monkeypatch):
    """The result with given tangents equals the first run's points past the two windows;
    every move within the radius, no more inflections than the input, no crossing."""
    q, (t0, t1) = _half_ellipse(1)
    res = fair_points(q, 0.03, start_tangent=t0, end_tangent=t1)
    monkeypatch.setattr(fairing, "_with_tangent_turns", lambda problem, p0, sigma, before, run: run)
    first = fair_points(q, 0.03, start_tangent=t0, end_tangent=t1)
    w = fairing._TURN_WINDOW
    np.testing.assert_array_equal(res.points[w:N - w], first.points[w:N - w])
    assert res.max_displacement <= res.radius
    assert res.inflections_after <= count_inflections(q)
    assert len(crossing_chords(res.points, False)) == 0


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize("seed", [1, 3])
def test_an_end_window_is_not_kept_for_fewer_inflections_at_far_more_curvature_variation(seed, monkeypatch):
    """The cubic of the tests (-0.1 x^2 + 10 (x - 0.95)^3) at 3000 cosine-spaced points, noise
    1e-5 along the normals, tol 3e-5: seeds 1 and 3 kept a window with 3 fewer inflections at
    75 / 20 x the first run's curvature TV before a window was held to ``_STEPS_TV`` x it.
    Never more inflections than the first run counted with the ends turning against their
    neighbours (the window's repair may trade an end flip for a turn sign change beside it:
    seed 3, 51 + 2 -> 52 + 1), never over ``_STEPS_TV`` x its TV."""
    n = 3000
    x = (1 - np.cos(np.linspace(0.0, np.pi, n))) / 2
    p = np.c_[x, -0.1 * x**2 + 10 * (x - 0.95) ** 3]
    slope = -0.2 * x + 30 * (x - 0.95) ** 2
    normals = np.c_[-slope, np.ones_like(x)] / np.hypot(slope, 1.0)[:, None]
    q = p + np.random.default_rng(seed).normal(scale=1e-5, size=n)[:, None] * normals
    kw = dict(start_tangent=(1.0, slope[0]), end_tangent=(1.0, slope[-1]))
    res = fair_points(q, 3e-5, **kw)
    monkeypatch.setattr(fairing, "_with_tangent_turns", lambda problem, p0, sigma, before, run: run)
    first = fair_points(q, 3e-5, **kw)
    ends = tuple(np.asarray(t) / np.hypot(*t) for t in (kw["start_tangent"], kw["end_tangent"]))
    assert res.inflections_after + end_flips(res.points, ends) <= first.inflections_after + end_flips(first.points, ends)
    assert res.curvature_tv_after <= fairing._STEPS_TV * first.curvature_tv_after
    assert res.max_displacement <= res.radius and len(crossing_chords(res.points, False)) == 0
