"""fair_points on a DejaVu glyph run (matplotlib's TextPath) where the locally weighted steps
stalled (issue 28): a step whose every point the guard put back changed the curvature by 0,
which counted as converged, and the spiky weighted result replaced the fair state; and a run
whose end the start hooks.  The census over all glyphs is ``python -m benchmarks --only fairing_census``."""

import zlib

import numpy as np
import pytest

from benchmarks.bench_fairing import score
from benchmarks.bench_fairing_census import _normals, glyph_curves
from geomspline.fairing import fair_points


def _census_draw(name):
    """The census's own draw of the glyph run ``name`` (seeded by its name, as ``_census``):
    the clean run, its curvature, closed, the noise and the noisy points."""
    p, k, closed, scale = next((p, k, c, s) for n, p, k, c, s in glyph_curves(name[7]) if n == name)
    sigma = 0.002 * scale
    rng = np.random.default_rng([zlib.crc32(name.encode()), 0])
    return p, k, closed, sigma, p + rng.normal(scale=sigma, size=len(p))[:, None] * _normals(p, closed)


@pytest.mark.extras  # matplotlib's TextPath
@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_glyph_run_keeps_the_fair_state_when_the_weighted_steps_stall():
    """'D', the outer contour's run 1 (323 points), noise 0.2 % of the glyph, seed 0,
    tol = 3 x noise: TV(k) within 1.15 x the true outline's and the curvature error below
    splprep's at the same largest displacement (measured TV 0.93x, error 0.023x; before:
    TV 5.3x, error 0.034x, the floor kept in place of the spiky weighted steps)."""
    name = "glyph 'D' contour 0 run 1"
    p, k, closed, scale = next((p, k, c, s) for n, p, k, c, s in glyph_curves(name[7]) if n == name)
    sigma = 0.002 * scale
    q = p + np.random.default_rng(0).normal(scale=sigma, size=len(p))[:, None] * _normals(p, closed)
    res = fair_points(q, 3 * sigma, closed=closed)
    assert res.max_displacement <= res.radius
    ratio, tv, _ = score(q, res, k, closed)
    assert ratio < 1 and tv <= 1.15, (ratio, tv)


@pytest.mark.extras  # matplotlib's TextPath
@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_a_hooked_open_end_is_repaired():
    """'e', the outer contour's run 3 (542 points), the census's own draw (seeded by its name):
    the start bends the last chord by 67 degrees, and an end point moved along its own normal
    only slides along the curve.  Moved along its neighbour's, the repair undoes the hook
    (measured TV 0.91x, error 0.41x splprep's; before: TV 37x, error 24x, last turn 1.17 rad)."""
    from geomspline.core.planar import signed_angle, unit_chords

    name = "glyph 'e' contour 0 run 3"
    p, k, closed, sigma, q = _census_draw(name)
    res = fair_points(q, 3 * sigma, closed=closed)
    assert res.max_displacement <= res.radius
    ratio, tv, _ = score(q, res, k, closed)
    assert ratio < 1 and tv <= 1.15, (ratio, tv)
    u, _ = unit_chords(res.points, False)
    assert np.abs(signed_angle(u[-2:-1], u[-1:])).max() < 0.05  # measured 0.01 (the clean run's: 0.005)


@pytest.mark.extras  # matplotlib's TextPath
@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize("name", ["glyph 'e' contour 1 run 0", "glyph 'm' contour 0 run 9", "glyph 'G' contour 0 run 5"])
def test_a_result_bent_off_the_data_gives_way_to_a_fairer_nearer_fit(name):
    """The census's own draws of three runs whose repaired steps bent off the data (input
    offsets along the normals rms 1.28 / 1.31 / 1.18 x the noise, lag-1 autocorrelation
    0.28 / 0.32 / 0.14) with a wave the repair left: TV(k) 1.57 / 1.36 / 1.62 x the true
    outline's.  The smoothest fit within the discs, repaired, is nearer the data and under
    2 / 3 as rough: TV within 1.15 x the true one's (measured 0.61 / 0.19 / 1.04 x), the
    error below splprep's at the same largest displacement (0.42 / 0.79 / 0.04 x), every
    point within the radius, no inflection the clean run lacks."""
    from geomspline.core.turns import sign_changes, turn_signs

    p, k, closed, sigma, q = _census_draw(name)
    res = fair_points(q, 3 * sigma, closed=closed)
    assert res.max_displacement <= res.radius
    assert res.inflections_after <= sign_changes(turn_signs(p, closed), closed)
    ratio, tv, _ = score(q, res, k, closed)
    assert ratio < 1 and tv <= 1.15, (ratio, tv)


@pytest.mark.extras  # matplotlib's TextPath
@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_steps_at_noise_coarse_against_the_spacing_are_halved_not_kinked():
    """'g', the inner contour's run 1 (the census's own draw): the noise is 0.4 x the spacing,
    so the linearised steps break the turn signs along the whole run (``optimiser.coarse``),
    and damped locally they left kinks the repair flattened (error 1.12 x splprep's, TV 0.68 x).
    A step first halved as a whole: error below splprep's at the same largest displacement
    (measured 0.35 x), TV within 1.15 x the true outline's (0.70 x)."""
    from geomspline.fairing.floor import quiet_fit, smoothing_floor
    from geomspline.fairing.optimiser import coarse

    name = "glyph 'g' contour 1 run 1"
    p, k, closed, sigma, q = _census_draw(name)
    res = fair_points(q, 3 * sigma, closed=closed)
    fit = smoothing_floor(q, res.radius, res.noise, closed)[2]
    assert coarse(quiet_fit(fit, 8 * len(q) * res.noise ** 2), res.noise, closed)
    assert res.max_displacement <= res.radius
    ratio, tv, _ = score(q, res, k, closed)
    assert ratio < 1 and tv <= 1.15, (ratio, tv)
