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
