"""approximate_arcs on outlines nobody here drew: DejaVu glyphs (matplotlib's TextPath
on its bundled fonts), their contours sampled as the font's curves are flattened -
sparse, with real corners next to each other (a stroke's square end) - and the pixel
staircases of scikit-image's sample photographs traced by ``find_contours``."""

import warnings

import numpy as np
import pytest

from geomspline import count_inflections
from geomspline.approximate import CornerWarning, approximate_arcs
from test_approximate_drawings import assert_chain

pytestmark = pytest.mark.extras  # matplotlib, scikit-image

GLYPHS = [("DejaVu Sans", "S"), ("DejaVu Sans", "g"), ("DejaVu Sans", "@"), ("DejaVu Sans", "&"),
          ("DejaVu Serif", "g"), ("DejaVu Serif", "2"), ("DejaVu Serif", "O")]


def contours(family, char, size=100.0):
    """The closed contours of a glyph, each without its repeated last point."""
    from matplotlib.font_manager import FontProperties
    from matplotlib.textpath import TextPath
    path = TextPath((0, 0), char, size=size, prop=FontProperties(family=family))
    return [c[:-1] for c in path.to_polygons(closed_only=True) if len(c) > 4]


@pytest.mark.parametrize("tol", [0.5, 2.0])
@pytest.mark.parametrize("family, char", GLYPHS)
def test_glyph_contours_always_give_a_certified_chain(family, char, tol):
    """Every contour gets a chain (corners added where needed, never 'no chain'), G1 at
    every joint that is not a corner, corners on the contour's vertices, within tol by
    a dense check, and no inflection the contour does not have."""
    for p in contours(family, char):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", CornerWarning)
            s = approximate_arcs(p, tol, closed=True)
        assert_chain(s, p, tol, True)
        starts = s.start_points[s.corners]
        assert np.hypot(*(starts[:, None] - p[None]).transpose(2, 0, 1)).min(axis=1).max(initial=0) < 1e-9 * 100
        assert set(s.added_corners.tolist()) <= set(range(len(p)))
        assert s.inflections <= count_inflections(p, closed=True)


def test_traced_photograph_outlines_always_give_a_certified_chain():
    """The closed outlines of skimage's ``coins`` (222-322 points) at 1 px: a chain for
    each (corners where the staircase needs them), G1 off them, within tol."""
    data = pytest.importorskip("skimage.data")
    measure = pytest.importorskip("skimage.measure")
    img = data.coins().astype(float)
    closed = [c[:-1] for c in measure.find_contours(img, img.mean()) if np.allclose(c[0], c[-1]) and len(c) > 200]
    assert len(closed) >= 3
    for p in sorted(closed, key=len)[:3]:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", CornerWarning)
            s = approximate_arcs(p, 1.0, closed=True)
        assert_chain(s, p, 1.0, True)


def test_a_fit_that_may_find_a_corner_is_solved():
    """DejaVu Serif '&' at tol 0.5: a 4-run fit may keep no sign change where every chain
    has 2, but its piece turns sharply (``sharpest_turn``), so it is solved and finds the
    corner the chain needs: 23 segments, 2 corners added (refused unsolved: 26, 1)."""
    p = contours("DejaVu Serif", "&")[1]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CornerWarning)
        s = approximate_arcs(p, 0.5, closed=True)
    assert_chain(s, p, 0.5, True)
    assert len(s) == 23 and len(s.added_corners) == 2


def test_a_step_whose_derivatives_overflow_is_refused():
    """The camera's longest outline scaled by 1 + 3 2^-50 at 0.5 px: a shooting step put a
    point near a circle's centre, its derivatives overflowed, and the KKT solve stopped
    with "SVD did not converge"; such a step is refused, and the chain comes back."""
    data = pytest.importorskip("skimage.data")
    measure = pytest.importorskip("skimage.measure")
    img = data.camera().astype(float)
    c = max(measure.find_contours(img, img.mean()), key=len)
    closed = bool(np.allclose(c[0], c[-1]))
    p = (c[:-1] if closed else c) * (1 + 3 * 2.0 ** -50)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CornerWarning)
        s = approximate_arcs(p, 0.5, closed=closed)
    assert_chain(s, p, 0.5, closed)
