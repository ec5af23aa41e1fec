"""The noise of a point set and the local weights of the fair-state energy from it
(Lepski's rule): the statistics of ``fair_points``' default schedule (not methods of
the book; they set the scale of the fair state of §6.2).
"""

import numpy as np
from scipy.ndimage import uniform_filter1d
from scipy.special import gammainc, ndtri

from ..core.banded import band_solve
from ..core.planar import perp, row_sums
from ..core.validation import as_points
from .model import linear_model, normal_equations, with_fidelity

__all__ = ["estimated_noise", "local_weights", "noise_level"]


_LADDER = (3, -4)  # local weights: lambda x 4^m for m from 3 down to -4 (``local_weights``) ...
_PROBES = 16  # ... noise draws that give the spread of each level ...
_KAPPA = 3.5  # ... a smoother level is kept while within this many spreads of every less smooth one ...
_SPREAD = 11  # ... and log lambda is averaged over this many points
_KEEP = 0.8  # the noise is also read from the rms of the smallest 80 % of the residuals ...
_CUT = ndtri(0.5 + _KEEP / 2)
_KEPT_SQUARE = gammainc(1.5, _CUT * _CUT / 2) / gammainc(0.5, _CUT * _CUT / 2)  # ... over E[x^2 | |x| <= cut]
_TRIMMED_OVER = 1.1  # ... in place of the median's reading where over this x it ...
_TRIMMED_CAP = 1.5  # ... up to this x it (clean samples: ~4 x, their shape's residuals)


def noise_level(points, *, closed=False):
    """Robust estimate of the noise (standard deviation across the curve) of a point set.

    The default schedule of ``fair_points`` uses it for the discrepancy principle (the
    faired points' rms distance to the input equals the noise) and for the radius the
    points may move (min(tol, 6 x noise)).

    Parameters
    ----------
    points : array_like, shape (n, 2)
        Ordered points of a planar curve.
    closed : bool, optional
        The points form a closed curve (every point has neighbours on both sides).

    Returns
    -------
    float
        The estimated standard deviation of the points' offsets across the curve; 0 for
        fewer than 5 points (or when every neighbourhood is degenerate).

    Raises
    ------
    ValueError
        If the points are not an (n, 2) array of finite numbers, n < 2, or consecutive
        points coincide.

    Notes
    -----
    Each point is compared with the least-squares cubic through itself and two
    neighbours on either side, in the frame of the chord of its neighbours; the residual
    divided by sqrt(1 - leverage) has the noise's standard deviation.  The median of their
    sizes / 0.6745 estimates it, so that a few genuinely sharp places (a leading edge) do
    not count as noise; where the rms of the smallest 80 % of them (scaled to the
    normal's) reads over 1.1 x that, it takes its place, up to 1.5 x the median's reading:
    on few points (an airfoil surface of 30) the median alone spreads down to 0.44 x the
    noise drawn and leaves the fair state under-smoothed, while clean samples of a smooth
    curve (their trimmed rms ~4 x the median, their shape's residuals) still give nearly
    0.  Not a method of the book: it sets the scale of the fair state of ``fair_points``
    (§6.2).

    Examples
    --------
    >>> import numpy as np
    >>> from geomspline.fairing import noise_level
    >>> t = np.linspace(0.0, 2 * np.pi, 200, endpoint=False)
    >>> circle = np.c_[np.cos(t), np.sin(t)]
    >>> noisy = circle + np.random.default_rng(0).normal(scale=0.003, size=circle.shape)
    >>> bool(0.002 < noise_level(noisy, closed=True) < 0.004)
    True
    >>> bool(noise_level(circle, closed=True) < 1e-5)
    True
    """
    p = as_points(points, closed=closed)
    return estimated_noise(p, closed)


def estimated_noise(p, closed):
    n = len(p)
    if n < 5:
        return 0.0
    idx = np.arange(n)
    win = (idx[:, None] + np.arange(-2, 3)) % n if closed else idx[2:-2, None] + np.arange(-2, 3)
    q = p[win]
    u = q[:, 3] - q[:, 1]
    u = u / np.maximum(np.hypot(u[:, 0], u[:, 1]), np.finfo(float).tiny)[:, None]
    rel = q - q[:, 2:3]
    x = rel[..., 0] * u[:, None, 0] + rel[..., 1] * u[:, None, 1]  # (numpy's sum over rows of two is slow)
    y = rel[..., 1] * u[:, None, 0] - rel[..., 0] * u[:, None, 1]
    x = x / np.maximum(np.abs(x).max(axis=1, keepdims=True), np.finfo(float).tiny)
    powers = [np.ones_like(x), x]
    for _ in range(5):
        powers.append(powers[-1] * x)
    moments = np.stack([row_sums(w) for w in powers], axis=1)  # sum of x^0 .. x^6
    gram = moments[:, np.add.outer(np.arange(4), np.arange(4))]  # cubic basis 1, x, x^2, x^3
    scale = gram[:, 0, 0] + gram[:, 1, 1] + gram[:, 2, 2] + gram[:, 3, 3]
    ok = np.linalg.det(gram) > 1e-12 * scale**4
    if not ok.any():
        return 0.0
    # the cubic's value at the point: v . (B^T y) with v = gram^-1 e_0 (its leverage: v_0)
    e0 = np.zeros((int(ok.sum()), 4, 1))
    e0[:, 0] = 1.0
    v = np.linalg.solve(gram[ok], e0)[..., 0]
    fit = sum(v[:, i] * row_sums(powers[i][ok] * y[ok]) for i in range(4))
    z = np.sort(np.abs(fit) / np.sqrt(np.maximum(1.0 - v[:, 0], 1e-3)))
    kept = z[:max(1, int(round(_KEEP * len(z))))]
    median = np.median(z) / 0.6745
    trimmed = np.sqrt(np.mean(kept * kept) / _KEPT_SQUARE)
    return float(min(trimmed, _TRIMMED_CAP * median) if trimmed > _TRIMMED_OVER * median else median)


def local_weights(problem, p, sigma, smooth, about):
    """Local weights (n,) of the energy, by the intersection of confidence intervals over
    a ladder of lambdas (Lepski's rule; not a method of the book).

    About the settled points ``p`` of ``problem`` (a ``model.Problem``) the fair state's
    moves along the normals are linear in the data.  For lambda_m = ``smooth`` x 4^m,
    m = 3 .. -4 (least smooth first), the
    linearised fair state and its response to ``_PROBES`` draws of the noise ``sigma``
    give each point's offset and the noise of its differences between levels.  A point
    keeps the smoothest level whose offset lies within ``_KAPPA`` noise deviations of
    every less smooth level's: where the energy erodes a real feature (a dimple) the
    smoother levels part from the others beyond the noise, elsewhere they do not.  The
    log of the chosen lambda is averaged over ``_SPREAD`` points and the energy's rows
    weigh smooth / lambda_j, so smooth parts are smoothed harder than the discrepancy
    alone would and features less.
    """
    n = len(p)
    p0, closed, movable = problem.p0, problem.closed, problem.movable
    normal = perp(problem.tangents(p))
    _, _, jac, r0, h, _, _ = linear_model(p, normal, closed, about, ends=problem.end_tangents)
    hess, grad, scale = normal_equations(jac, r0, n)
    along = ((p - p0) * normal).sum(axis=1)
    noise = np.random.default_rng(0).normal(scale=sigma, size=(n, _PROBES))
    levels = smooth * 4.0 ** np.arange(_LADDER[0], _LADDER[1] - 1, -1)
    fits, spreads = [], []
    for level in levels:
        a = with_fidelity(hess, level * h, scale)
        x = band_solve(a, np.c_[-grad - level * h * along, level * h * noise], closed, ~movable, np.zeros(n))
        fits.append(x[:, 0])
        spreads.append(x[:, 1:].astype(np.float32))  # only compared against each other: half the memory
    choice = np.zeros(n, dtype=int)
    alive = np.ones(n, dtype=bool)
    for j in range(1, len(levels)):
        for m in range(j):
            sd = np.sqrt(((spreads[j] - spreads[m]) ** 2).mean(axis=1))
            alive &= np.abs(fits[j] - fits[m]) <= _KAPPA * sd
        choice = np.where(alive, j, choice)
    log_level = uniform_filter1d(np.log(levels)[choice], _SPREAD, mode="wrap" if closed else "nearest")
    return smooth / np.exp(log_level)
