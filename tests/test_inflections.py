"""Turn signs, the inflection guard and Step 1's removal (§6.2.1): the fast paths against
plain references, and the removal on very noisy dense data."""

import numpy as np
import pytest

from geomspline.core import turns
from geomspline.inflections import _boxed_monotone, count_inflections, remove_inflections
from geomspline.core.turns import guard, sign_changes, turn_signs


def wavy(n, closed, noise, seed):
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 2 * np.pi, n, endpoint=not closed)
    p = (1.0 + 0.3 * np.cos(3 * t))[:, None] * np.c_[np.cos(t), np.sin(t)]
    return p + rng.normal(0, noise, p.shape)


def reference_guard(old, new, closed, limit, keep=None):
    """The guard's rounds written plainly: every round recounts and compares all signs."""
    out = new.copy()
    if keep is not None:
        out[keep] = old[keep]
    turns._separate(old, out, closed)
    s_old = turn_signs(old, closed)
    n = len(out)
    while sign_changes(turn_signs(out, closed), closed) > limit and (out != old).any():
        noise = turns._noise_scale(out)
        s_new = turns._signs_at(out, np.arange(n), closed, noise)
        moved = (out != old).any(axis=1)
        while sign_changes(s_new, closed) > limit and moved.any():
            differ = s_new != s_old
            back = (differ | np.roll(differ, 1) | np.roll(differ, -1)) & moved
            if not back.any():
                back = moved.copy()
            out[back] = old[back]
            moved &= ~back
            s_new = turns._signs_at(out, np.arange(n), closed, noise)
    return out


@pytest.mark.parametrize("closed", [False, True])
def test_turn_signs_match_the_pointwise_signs(closed):
    rng = np.random.default_rng(3)
    for n in (2, 3, 4, 50):
        p = np.round(rng.normal(size=(n, 2)) * 2) / 2  # collinear and repeated turns too
        noise = turns._noise_scale(p)
        np.testing.assert_array_equal(turn_signs(p, closed), turns._signs_at(p, np.arange(n), closed, noise))


@pytest.mark.parametrize("closed", [False, True])
def test_recount_after_local_changes_matches_a_full_count(closed):
    rng = np.random.default_rng(5)
    for _ in range(3000):
        n = int(rng.integers(1, 300))
        s = rng.choice(np.array([-1, 0, 1], dtype=np.int8), size=n, p=[0.45, 0.1, 0.45])
        if not closed:
            s[0] = s[-1] = 0
        count = sign_changes(s, closed)
        j = np.unique(rng.integers(0, n, size=int(rng.integers(0, 8))))
        before = s[j].copy()
        s[j] = rng.choice(np.array([-1, 0, 1], dtype=np.int8), size=len(j))
        if not closed:
            s[0] = s[-1] = 0
        assert turns._recount(count, s, j, before, closed) == sign_changes(s, closed)


@pytest.mark.parametrize("closed", [False, True])
@pytest.mark.parametrize("seed", range(4))
def test_guard_matches_the_plain_rounds(closed, seed):
    """Moves of a few spacings break many turn signs; the guard puts points back exactly
    as the plain rounds do and never ends above the limit."""
    old = wavy(3000, closed, 1e-4, seed)
    rng = np.random.default_rng(seed + 10)
    new = old + rng.normal(0, 2e-3, old.shape) * (rng.uniform(size=(len(old), 1)) < 0.7)
    keep = rng.uniform(size=len(old)) < 0.01
    limit = count_inflections(old, closed=closed) - 2 * seed
    out, s_out = guard(old, new, closed, limit, keep)
    np.testing.assert_array_equal(out, reference_guard(old, new, closed, limit, keep))
    np.testing.assert_array_equal(s_out, turn_signs(out, closed))
    assert sign_changes(s_out, closed) <= limit
    np.testing.assert_array_equal(out[keep], old[keep])


def test_boxed_monotone_abscissae():
    """Strictly increasing in (0, L), each within 0.9 of its box; NaN where none exists."""
    rng = np.random.default_rng(8)
    tol = 0.01
    for _ in range(300):
        counts = rng.integers(1, 30, size=3)
        k = np.repeat(np.arange(3), counts)
        length = rng.uniform(0.02, 0.3, size=3)
        x = np.concatenate([np.sort(rng.uniform(0, L, c)) for c, L in zip(counts, length)])
        x += rng.normal(0, 0.3 * tol, len(x))
        y = rng.uniform(-tol, tol, len(x))
        xs = _boxed_monotone(x, y, k, length, tol)
        reach = 0.9 * np.sqrt(tol * tol - y * y)
        for m in range(3):
            sel = k == m
            if np.isnan(xs[sel]).any():
                continue
            assert (np.diff(xs[sel]) > 0).all() and xs[sel][0] > 0 and xs[sel][-1] < length[m]
            assert (np.abs(xs[sel] - x[sel]) <= reach[sel] * (1 + 1e-9) + 1e-12).all()


def test_removal_on_very_noisy_dense_closed_data():
    """Noise 0.6 x the spacing (2000 points of a 3-lobed curve, 6 inflections): Step 1
    rebuilds the pieces whose junction tangents point backwards or whose abscissae
    backtrack, within tol and with the fixed points fixed."""
    n, tol, true = 2000, 0.01, 6
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    clean = (1.0 + 0.3 * np.cos(3 * t))[:, None] * np.c_[np.cos(t), np.sin(t)]
    spacing = np.hypot(*np.diff(clean, axis=0).T).mean()
    counts = []
    for seed in range(6):
        q = clean + np.random.default_rng(seed).normal(0, 0.6 * spacing, clean.shape)
        fixed = [0, 700, 1400]
        r = remove_inflections(q, tol, closed=True, fixed=fixed)
        assert np.hypot(*(r - q).T).max() <= tol
        np.testing.assert_array_equal(r[fixed], q[fixed])
        counts.append(count_inflections(r, closed=True))
    assert np.median(counts) <= 2 * true and max(counts) <= 5 * true, counts
