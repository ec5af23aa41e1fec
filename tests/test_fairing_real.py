"""fair_points on real curves nobody here drew: UIUC airfoil sections (a small sample of the
database the aerosandbox wheel bundles, in tests/data/airfoils) and DejaVu glyph outlines.
The census over all of them is ``python -m benchmarks --only fairing_census``."""

from pathlib import Path

import numpy as np
import pytest

from benchmarks.bench_fairing import score
from benchmarks.bench_fairing_census import _normals, surfaces_of
from geomspline.fairing import _tv_of, discrete_curvature, fair_points, noise_level
from geomspline.fairing.model import Problem
from geomspline.fairing.results import curvature_tv
from geomspline.fairing.repair import end_flips
from geomspline.core.turns import count_inflections, crossing_chords

AIRFOILS = sorted(Path(__file__).parent.joinpath("data", "airfoils").glob("*.dat"))


def _noisy(p, sigma, closed, seed=0):
    return p + np.random.default_rng(seed).normal(scale=sigma, size=len(p))[:, None] * _normals(p, closed)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize("ends", ["free", "pinned", "tangents"])
def test_airfoil_surfaces(ends):
    """Each surface open from the leading edge with its published spacing, noise 0.1 % of
    the chord, tol = 3 x noise: within the bound, not crossing itself, no inflection the
    true surface lacks; the curvature error below splprep's (same largest displacement)
    on the median surface (measured free / pinned / tangents 0.65x / 0.64x / 0.56x, single
    surfaces 0.03-3.0x, the tangents' scored at the tangents given; 0.5-0.9x and up to 2.6x
    against the truth fitted to each surface alone)."""
    files = [(f.stem, f.read_text(encoding="latin-1")) for f in AIRFOILS]
    ratios = []
    for name, p, k, tangents in surfaces_of(files):
        kw = {"free": {}, "pinned": dict(fixed=(0, -1)),
              "tangents": dict(start_tangent=tangents[0], end_tangent=tangents[1])}[ends]
        q = _noisy(p, 1e-3, False)
        res = fair_points(q, 3e-3, **kw)
        assert res.max_displacement <= res.radius <= 3e-3, name
        assert len(crossing_chords(res.points, False)) == 0, name
        assert res.inflections_after <= count_inflections(p), name
        if ends == "pinned":
            assert (res.displacement[[0, -1]] == 0).all()
        ratios.append(score(q, res, k, False, ends=(kw.get("start_tangent"), kw.get("end_tangent")))[0])
    assert len(ratios) == 2 * len(AIRFOILS) and np.median(ratios) < 1



@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize("ends", ["free", "tangents"])
def test_airfoil_ends_keep_phi_slope(ends):
    """phi's slope floored near an open curve's ends (``model._end_slope``): over the
    surfaces of tests/data/airfoils and seeds 0-4 (noise 0.1 % of the chord, tol = 3 x
    noise) no surface's TV(k) exceeds 10 x the true one's (measured 4.8x free, 3.6x
    tangents, scored at the tangents given; 18x there before the fairing's model took the
    end turns from them, 11x before an end stayed with its neighbour; 5.3x / 4.8x against
    the truth fitted to each surface alone, and there 50x on both with the floor removed: a
    spike at a dense leading edge)."""
    files = [(f.stem, f.read_text(encoding="latin-1")) for f in AIRFOILS]
    worst = 0.0
    for seed in range(5):
        for name, p, k, tangents in surfaces_of(files):
            kw = {} if ends == "free" else dict(start_tangent=tangents[0], end_tangent=tangents[1])
            q = _noisy(p, 1e-3, False, seed)
            at = (kw.get("start_tangent"), kw.get("end_tangent"))
            worst = max(worst, score(q, fair_points(q, 3e-3, **kw), k, False, ends=at)[1])
    assert worst < 10, worst

@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize("seed, surface", [(2, "e387 lower"), (4, "e387 lower"), (4, "naca0012 lower"),
                                           (7, "sd7037 lower"), (9, "e387 upper"), (12, "e387 lower"),
                                           (4, "clarky upper")])
def test_a_rising_nose_at_a_free_end_is_not_taken_for_a_spike(seed, surface):
    """Free ends, noise 0.1 % of the chord, tol = 3 x noise: the steps' leading edge, a
    monotone rise of curvature to the end, stands against the floor (``_tv_of``) and against
    the flat fits by which ``floor.unspiked`` finds steps spiky (a steady rise, ``_free_rise``,
    not counted), its curvature error below 0.9 x splprep's and TV(k) within 1.15 x the true.
    The first four measured 0.49-0.69x, TV 0.27-0.53 (against the truth fitted to each
    surface alone 0.39-0.86x, and there with the rise counted in the TV the flat floor was
    kept: 1.00-1.02x, TV 0.05-0.14); the last three 0.84 / 0.59 / 0.27 x, TV 0.27 / 0.35 /
    0.89 (with the rise counted by ``unspiked``, the smoothest fit within the discs took their
    place: 1.00 / 1.04 / 1.01 x; clarky's drop after its plateau, 1.24 x the true TV, repaired
    by the dense end's window of reach 3, ``repair._DENSE_REACHES``)."""
    files = [(f.stem, f.read_text(encoding="latin-1")) for f in AIRFOILS]
    (p, k), = [(p, k) for name, p, k, _ in surfaces_of(files) if name == f"airfoil {surface}"]
    q = _noisy(p, 1e-3, False, seed)
    res = fair_points(q, 3e-3)
    ratio, tv, _ = score(q, res, k, False)
    assert res.method == "steps" and ratio < 0.9 and tv <= 1.15, (res.method, ratio, tv)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_a_free_nose_takes_the_floor_before_the_widest_fit():
    """pmc19sm lower (a census surface, tests/data/airfoils/census), free ends, its census
    draw (seed 0, noise 0.1 % of the chord, tol = 3 x noise): the steps spike at the nose,
    and the floor, projected onto their turn signs, takes their place before the smoothest
    fit within the discs (``floor.unspiked``), which cut the nose by nearly the disc radius:
    curvature error 0.89 x splprep's, TV(k) 0.22 x the true one's (the widest fit: 1.16 x,
    0.29 x)."""
    import zlib

    path = Path(__file__).parent.joinpath("data", "airfoils", "census", "pmc19sm.dat")
    (name, p, k), = [(name, p, k) for name, p, k, _ in surfaces_of([("pmc19sm", path.read_text(encoding="latin-1"))])
                     if name.endswith("lower")]
    sigma = 1e-3 * float(np.ptp(p[:, 0]))
    rng = np.random.default_rng([zlib.crc32(name.encode()), 0])  # the census's draw (``_census``)
    q = p + rng.normal(scale=sigma, size=len(p))[:, None] * _normals(p, False)
    res = fair_points(q, 3 * sigma)
    ratio, tv, _ = score(q, res, k, False)
    assert res.inflections_after <= count_inflections(p) and ratio < 1 and tv <= 1.15, (ratio, tv)


def test_a_rise_over_a_dense_free_end_is_not_counted():
    """An ellipse's nose (semi-axes 1 and 0.1, curvature 100 at the vertex) on 33 points,
    its first 7 chords under 0.3 x the median: its curvature falls from 96 to 6.7 over
    them and the next, past the first 10 % of the points.  ``_tv_of`` leaves that rise out
    at a free end (measured 0.10 x the whole TV; 0.67 x with the rise taken over the 10 %
    only: census surfaces whose dense leading edge spans more points, s102s and n64110
    lower, kept the floor's flat nose), and counts it at a fixed end."""
    t = np.r_[np.arange(6) * 0.02, 0.12 + np.arange(27) * 0.055]
    p = np.c_[1 - np.cos(t), 0.1 * np.sin(t)]
    free = Problem(p, 1e-3, False, 1.0, (None, None), np.ones(len(p), dtype=bool))
    tv = curvature_tv(discrete_curvature(p, free.tangents(p), closed=False), False)
    assert _tv_of(p, free) < 0.15 * tv
    pinned = np.ones(len(p), dtype=bool)
    pinned[0] = False
    assert _tv_of(p, Problem(p, 1e-3, False, 1.0, (None, None), pinned)) > 0.9 * tv


def test_airfoil_noise_read_not_far_below_the_noise_drawn():
    """``noise_level`` on the surfaces of tests/data/airfoils (30-157 points, cosine
    spacing, noise 0.1 % of the chord), seeds 0-4: never below 0.6 x the rms of the offsets
    drawn (measured 0.66x; 0.44x from the median of the residuals alone, whose spread on
    30 points left the fair state under-smoothed: spikes, then a flattened floor)."""
    files = [(f.stem, f.read_text(encoding="latin-1")) for f in AIRFOILS]
    worst = np.inf
    for seed in range(5):
        for name, p, k, tangents in surfaces_of(files):
            e = np.random.default_rng(seed).normal(scale=1e-3, size=len(p))
            worst = min(worst, noise_level(p + e[:, None] * _normals(p, False)) / np.sqrt(np.mean(e * e)))
    assert worst > 0.6, worst


@pytest.mark.extras  # matplotlib's TextPath
@pytest.mark.parametrize("seed", range(2))
def test_glyph_o_comes_out_convex_and_fairer_than_splprep(seed):
    """DejaVu Sans 'O', both contours closed, noise 0.2 % of the glyph, tol = 3 x noise:
    convex, and the curvature error below splprep's (measured 0.01-0.02x)."""
    from benchmarks.bench_fairing_census import glyph_curves

    for name, p, k, closed, scale in glyph_curves("O"):
        assert closed
        q = _noisy(p, 0.002 * scale, True, seed)
        res = fair_points(q, 0.006 * scale, closed=True)
        assert res.max_displacement <= res.radius and count_inflections(res.points, closed=True) == 0, name
        ratio, tv, _ = score(q, res, k, True)
        assert ratio < 1 and tv <= 1.15, (name, ratio, tv)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_a_given_leading_edge_tangent_is_not_walked_off():
    """clarky lower, seed 4, the true end tangents given (noise 0.1 % of the chord, tol = 3 x
    noise): once the guard kept the end's neighbour in place, the end moved alone, step
    after step, turning its end turn from 91 to -99 (true 96) and leaving TV(k) 11x the
    true one's (error 3.8x splprep's); the end now stays with its neighbour (measured
    0.55x, TV 0.89), judged at the given tangents."""
    files = [(f.stem, f.read_text(encoding="latin-1")) for f in AIRFOILS]
    (p, k, t), = [(p, k, t) for name, p, k, t in surfaces_of(files) if name == "airfoil clarky lower"]
    q = _noisy(p, 1e-3, False, 4)
    res = fair_points(q, 3e-3, start_tangent=t[0], end_tangent=t[1])
    ratio, tv, _ = score(q, res, k, False, ends=(t[0], t[1]))
    assert res.max_displacement <= res.radius and ratio < 1 and tv <= 1.15, (ratio, tv)
    np.testing.assert_allclose(res.tangents[0], t[0] / np.hypot(*t[0]), atol=1e-12)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_a_given_trailing_edge_tangent_leaves_no_end_spike():
    """sd7037 upper, the true end tangents given (noise 0.1 % of the chord, tol = 3 x noise,
    draws 0-9): the true surface turns over near the trailing edge, whose last chord is ~3
    noise deviations long; that inflection stayed in the end turn against its neighbour, a
    spike (curvature TV 1.05-2.03 x the true one's on 7 draws, 5 of them over 1.15 x).  The
    repair's last pass moves it next to the end (measured TV 0.52-0.78 x, error 0.43-0.65 x
    splprep's on every draw), never with more inflections than the true surface counted
    with its end turns against the given tangents."""
    files = [(f.stem, f.read_text(encoding="latin-1")) for f in AIRFOILS]
    (p, k, t), = [(p, k, t) for name, p, k, t in surfaces_of(files) if name == "airfoil sd7037 upper"]
    ends = tuple(np.asarray(v, float) / np.hypot(*v) for v in t)
    for seed in range(10):
        q = _noisy(p, 1e-3, False, seed)
        res = fair_points(q, 3e-3, start_tangent=t[0], end_tangent=t[1])
        ratio, tv, _ = score(q, res, k, False, ends=(t[0], t[1]))
        assert res.max_displacement <= res.radius and len(crossing_chords(res.points, False)) == 0, seed
        assert ratio < 1 and tv <= 1.15, (seed, ratio, tv)
        assert res.inflections_after + end_flips(res.points, ends) <= count_inflections(p) + end_flips(p, ends), seed


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_pinned_ends_bend_without_a_hump_beside_them():
    """Both ends fixed, noise 0.1 % of the chord, tol = 3 x noise, seeds 0-4 on every
    surface: a noisy fixed point forces a bend, which the fair state put into a hump of the
    curvature beside it (rae2822 lower seed 3: 211, 239, 101 against the true 126, 102, 59);
    the repair beside a fixed end (least k_ss over its two neighbours) spreads it.  The
    curvature TV is within 1.15 x the true curve's on 90 % of the draws (before: 85 %), the
    fixed points do not move and no point leaves its disc."""
    files = [(f.stem, f.read_text(encoding="latin-1")) for f in AIRFOILS]
    fair = []
    for name, p, k, _ in surfaces_of(files):
        for seed in range(5):
            q = _noisy(p, 1e-3, False, seed)
            res = fair_points(q, 3e-3, fixed=(0, -1))
            assert (res.displacement[[0, -1]] == 0).all() and res.max_displacement <= res.radius <= 3e-3, name
            fair.append(score(q, res, k, False)[1] <= 1.15)
    assert len(fair) == 10 * len(AIRFOILS) and np.mean(fair) >= 0.9, np.mean(fair)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_dense_free_ends_bend_without_a_hump_beside_them():
    """Free ends, noise 0.1 % of the chord, tol = 3 x noise, seeds 0-4 on every surface: at a
    dense free end (a leading edge) the fair state bends the curve beside the end point, the
    curvature humped there or its rise flattened (clarky lower seed 0 at 1.16 x the true TV);
    the repair puts the end point back on its data and moves its two neighbours, then the
    nearest, to the least k_ss, as beside a fixed end.  The curvature TV is within 1.15 x the
    true curve's on 90 % of the draws (before: 52 of 60), the error below splprep's on as many
    as before (49 of 60), and no point leaves its disc."""
    files = [(f.stem, f.read_text(encoding="latin-1")) for f in AIRFOILS]
    fair, below = [], []
    for name, p, k, _ in surfaces_of(files):
        for seed in range(5):
            q = _noisy(p, 1e-3, False, seed)
            res = fair_points(q, 3e-3)
            assert res.max_displacement <= res.radius <= 3e-3, name
            ratio, tv, _ = score(q, res, k, False)
            fair.append(tv <= 1.15)
            below.append(ratio < 1)
    assert len(fair) == 10 * len(AIRFOILS) and np.mean(fair) >= 0.9, np.mean(fair)
    assert np.sum(below) >= 49, np.sum(below)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_a_given_leading_edge_tangent_keeps_the_least_k_ss_window(monkeypatch):
    """s1223 upper, the true end tangents given (noise 0.1 % of the chord, tol = 3 x noise,
    draws 0-9): beside a given end the repair's first windows are fitted to the least k_ss
    and to the least k_s, the k_ss one kept unless the k_s one's curvature TV is
    ``_SMOOTHER`` x lower.  The least k_s alone (``_SMOOTHER`` 0: the k_s fit whenever it is
    kept) levelled the rise to the nose: measured error 0.03-0.89 x splprep's, with k_ss
    first 0.03-0.84 x, lower on every draw.  Both within the bound, not crossing, the TV
    within 1.15 x the true one's, and no more inflections than the true surface counted with
    its end turns against the given tangents.  (Not every surface gains: rae2822 loses on 7
    of 20 draws here; the census's 130 surfaces 122 -> 123 below splprep's error.)"""
    from geomspline.fairing import repair

    files = [(f.stem, f.read_text(encoding="latin-1")) for f in AIRFOILS]
    (p, k, t), = [(p, k, t) for name, p, k, t in surfaces_of(files) if name == "airfoil s1223 upper"]
    ends = tuple(np.asarray(v, float) / np.hypot(*v) for v in t)
    default = repair._SMOOTHER
    for seed in range(10):
        q = _noisy(p, 1e-3, False, seed)
        ratios = []
        for smoother in (default, 0.0):
            monkeypatch.setattr(repair, "_SMOOTHER", smoother)
            res = fair_points(q, 3e-3, start_tangent=t[0], end_tangent=t[1])
            ratio, tv, _ = score(q, res, k, False, ends=(t[0], t[1]))
            assert res.max_displacement <= res.radius and len(crossing_chords(res.points, False)) == 0, seed
            assert tv <= 1.15, (seed, smoother, tv)
            assert res.inflections_after + end_flips(res.points, ends) <= count_inflections(p) + end_flips(p, ends), seed
            ratios.append(ratio)
        assert ratios[0] < ratios[1] < 1, (seed, ratios)


def test_a_window_whose_least_squares_are_singular_is_not_moved(monkeypatch):
    """The least k_ss can be blind to a move beside a given tangent (census, su-26m lower:
    numpy's singular-matrix error out of fair_points); such a window is not moved, and the
    repair goes on with the others."""
    from geomspline.fairing import repair

    def singular(*args):
        raise np.linalg.LinAlgError("Singular matrix")

    files = [(f.stem, f.read_text(encoding="latin-1")) for f in AIRFOILS]
    (p, k, t), = [(p, k, t) for name, p, k, t in surfaces_of(files) if name == "airfoil s1223 upper"]
    q = _noisy(p, 1e-3, False, 0)
    monkeypatch.setattr(repair, "_box_least_squares", singular)
    assert repair._window_fit(q, q, 0, 3, 3e-3, False, np.ones(len(q), bool), (None, None), 2) is None
    res = fair_points(q, 3e-3, start_tangent=t[0], end_tangent=t[1])
    assert res.max_displacement <= res.radius and len(crossing_chords(res.points, False)) == 0


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_a_short_pinned_surface_keeps_its_nose():
    """sd7037 lower (30 points, its nose curvature 159 at the second point, 10 at the third),
    both ends fixed, noise 0.1 % of the chord, tol = 3 x noise, seeds 0-9: the repair beside a
    fixed end of a curve under 41 points may move six neighbours, but not where that takes
    the end's largest |k| below half of itself; the faired nose keeps over a quarter of the
    true curvature there on every draw (measured 0.30 at least; 0.15 / 0.19 on seeds 8 / 9
    with the six-point window kept whatever it did to the nose), below splprep's error."""
    files = [(f.stem, f.read_text(encoding="latin-1")) for f in AIRFOILS]
    (p, k), = [(p, k) for name, p, k, _ in surfaces_of(files) if name == "airfoil sd7037 lower"]
    assert len(p) < 41
    for seed in range(10):
        q = _noisy(p, 1e-3, False, seed)
        res = fair_points(q, 3e-3, fixed=(0, -1))
        assert (res.displacement[[0, -1]] == 0).all() and res.max_displacement <= res.radius, seed
        nose = np.abs(discrete_curvature(res.points, closed=False)[:3]).max() / np.abs(k[:3]).max()
        assert nose > 0.25 and score(q, res, k, False)[0] < 1, (seed, nose)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_a_spike_at_a_given_end_of_a_short_surface_is_repaired():
    """naca0012 upper (35 points, too short for the widest repair windows) with the true end
    tangents, noise 0.1 % of the chord, tol = 3 x noise, seeds 0-9: below splprep's error and
    within 1.15 x the true curvature TV on every draw.  Seed 4 kept one-signed spikes at both
    given ends (-195.5 against its neighbours' -16.2 and -20.2 at the leading edge, true -70,
    -50, -22): neither an end turning against its neighbour nor a zigzag, so the given end's
    narrow windows did not run there (2.23 x splprep's error, 3.14 x the true TV; now 0.56 x,
    0.68 x)."""
    files = [(f.stem, f.read_text(encoding="latin-1")) for f in AIRFOILS]
    (p, k, t), = [(p, k, t) for name, p, k, t in surfaces_of(files) if name == "airfoil naca0012 upper"]
    assert len(p) < 41
    for seed in range(10):
        q = _noisy(p, 1e-3, False, seed)
        res = fair_points(q, 3e-3, start_tangent=t[0], end_tangent=t[1])
        assert res.max_displacement <= res.radius and len(crossing_chords(res.points, False)) == 0, seed
        ratio, tv, _ = score(q, res, k, False, ends=t)
        assert ratio < 1 and tv <= 1.15, (seed, ratio, tv)
