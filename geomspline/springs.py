"""Helical compression springs as helix splines (Wang & Wang, Computational Geometry, §6.3.2).

The centreline is designed as a curve on the cylinder of radius R = D/2 about the z axis,
r(theta) = (R cos theta, R sin theta, z(theta)), with pitch P(theta) = 2 pi z'(theta): the
closed end coils at the pitch where neighbouring coils of the wire just touch, a C2 blend
(quintic smooth step) into the active coils, whose pitch is uniform or follows the shape
the user gives.  Its natural equations are, with c = z' and derivatives in theta,

    k = R sqrt(R^2 + c^2 + c'^2) / (R^2 + c^2)^(3/2),   tau = (c + c'') / (R^2 + c^2 + c'^2),
    ds/dtheta = sqrt(R^2 + c^2),

so k and tau are continuous wherever P is C2.  Parts of constant pitch are exact helices
(one segment each, k = R/(R^2 + c^2), tau = c/(R^2 + c^2)).  A part where the pitch varies
cannot be exact: a helix spline is G2 and a change of (k, tau) with a continuous Frenet
frame tilts and moves the helix axis.  Each such part is a chain of helix segments whose
frames are transported by E and H of (6.3.5)-(6.3.6) (``helix_spline``): every segment is
split in two halves whose (k, tau) are the segment mean -/+ one third of its change, a
symmetric composition whose commutator reproduces the rotation about N that constant
(k, tau) lacks, so the error falls as h^4 (midpoint sampling: h^2).  Then a small
correction of k and tau (three sine modes each, zero at the ends) makes the part end
exactly (to rounding) in the designed point and frame, so the helices after it lie on the
cylinder.  The segment count is doubled until the part is within ``tol`` of the designed
curve (0.8 tol at eight points a segment, a margin for the error between them).
"""

import warnings

import numpy as np
from scipy.interpolate import CubicSpline, make_interp_spline
from scipy.optimize import brentq, minimize_scalar

from .helix import HelixSpline, helix_spline
from .core.validation import positive, shown

__all__ = ["Spring", "SpringWarning", "compression_spring", "ground_ends", "mirrored", "pitch_shape", "touching_pitch"]

ENDS = ("closed_ground", "closed", "open")
NEAR_TOUCH = 0.1  # active coils closer than this share of d to touching: a warning
_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
_PANELS_PER_TURN = 64


class SpringWarning(UserWarning):
    """A spring that can be built but may not work as one (buckling)."""


def _step(x, nu=0):
    """Quintic smooth step 10x^3 - 15x^4 + 6x^5 (0 below 0, 1 above 1) and its
    derivatives: C2, and b(x) + b(1 - x) = 1."""
    inside = (x > 0) & (x < 1)
    xc = np.clip(x, 0.0, 1.0)
    if nu == 0:
        return xc**3 * (10 - 15 * xc + 6 * xc * xc)
    if nu == 1:
        return np.where(inside, 30 * xc**2 * (1 - xc) ** 2, 0.0)
    return np.where(inside, 60 * xc * (1 - xc) * (1 - 2 * xc), 0.0)


def touching_pitch(mean_diameter, wire_diameter):
    """The pitch at which neighbouring coils of a helix of ``mean_diameter`` touch a wire
    of ``wire_diameter``: the shortest distance between points one turn apart is d.

    It exceeds d by about 1/cos(alpha), alpha the helix angle (the coils touch across
    the wire, not along the axis).

    Examples
    --------
    >>> p = touching_pitch(20.0, 2.0)
    >>> bool(2.0 < p < 2.0 / np.cos(np.arctan(2.0 / (np.pi * 20.0))) * 1.0001)
    True
    """
    r, d = 0.5 * float(mean_diameter), float(wire_diameter)
    return brentq(lambda p: _turn_gap(r, p) - d, d, 4 * d, xtol=1e-15 * d, rtol=1e-15)


def _turn_gap(r, pitch):
    """Shortest distance between a point of a helix (radius r, pitch) and the next turn."""
    c = pitch / (2 * np.pi)
    f = lambda phi: 2 * r * r * (1 - np.cos(phi)) + (c * phi) ** 2  # noqa: E731
    best = minimize_scalar(f, bounds=(np.pi, 2 * np.pi), method="bounded", options={"xatol": 1e-12})
    return float(np.sqrt(min(best.fun, f(2 * np.pi))))


def _pitch_shape(pitch, active_coils):
    """The pitch shape s(u) on [0, 1] as a spline (C2 or smoother), callable as s(u, nu)."""
    if pitch is None:
        return CubicSpline([0.0, 1.0], [1.0, 1.0])
    if callable(pitch):
        u = np.linspace(0.0, 1.0, max(33, 8 * int(np.ceil(active_coils)) + 1))
        v = np.asarray(pitch(u), dtype=float)
        try:
            v = np.broadcast_to(v, u.shape).astype(float)
        except ValueError:
            raise ValueError(f"pitch(u) must return one value per u, got shape {v.shape} for {u.shape}") from None
        _check_shape_values(u, v)
        return make_interp_spline(u, v, k=5)
    table = np.array(pitch, dtype=float)
    if table.ndim != 2 or table.shape[1] != 2 or len(table) < 2:
        raise ValueError(f"pitch table: expected (u, pitch) pairs, at least 2, got shape {table.shape}")
    u, v = table.T
    if not np.isfinite(table).all():
        raise ValueError("pitch table: non-finite values")
    if u[0] != 0 or u[-1] != 1 or (np.diff(u) <= 0).any():
        raise ValueError(f"pitch table: u must increase strictly from 0 to 1, got {shown(u)}")
    _check_shape_values(u, v)
    return CubicSpline(u, v)


def pitch_shape(value):
    """The ``pitch`` of :func:`compression_spring` from what a user typed (command line,
    spec file, FreeCAD): None or blank text: uniform; "u:p, u:p, ..." or a list of
    (u, p) pairs: the table; other text: an expression in u (``geomspline.core.expressions``).

    Examples
    --------
    >>> pitch_shape("0:1, 0.5:2, 1:1")
    [(0.0, 1.0), (0.5, 2.0), (1.0, 1.0)]
    >>> float(pitch_shape("1 + sin(pi*u)")(0.5)), pitch_shape(" ") is None
    (2.0, True)
    """
    if value is None or (isinstance(value, str) and not value.strip()):
        return None
    if not isinstance(value, str):
        return value
    if ":" in value:
        try:
            pairs = [tuple(float(x) for x in pair.split(":")) for pair in value.replace(";", ",").split(",")
                     if pair.strip()]
        except ValueError:
            pairs = []
        if not pairs or any(len(p) != 2 for p in pairs):
            raise ValueError(f"pitch table {value!r}: expected u:pitch pairs such as 0:1, 0.5:2, 1:1")
        return pairs
    from .core.expressions import compile_expression

    try:
        return compile_expression(value, "u")
    except ValueError as exc:
        raise ValueError(f"pitch: {exc}") from None


def _check_shape_values(u, v):
    bad = ~(np.isfinite(v) & (v > 0))
    if bad.any():
        i = int(np.argmax(bad))
        raise ValueError(f"pitch: must be finite and > 0, got {shown(v[i])} at u = {shown(u[i])}")


class _Design:
    """The designed centreline r(theta) on the cylinder: pitch, height, arc length, frame,
    natural equations, at any theta in [0, theta_end]."""

    def __init__(self, r, p_closed, scale, shape, theta_active, active_coils, ramps, theta_end, z0):
        self.r, self.p_closed, self.scale, self.shape = r, p_closed, scale, shape
        self.theta_active, self.active_coils = theta_active, active_coils
        self.ramps, self.theta_end, self.z0 = ramps, theta_end, z0  # ramps: (theta_1, width) pairs
        knots = [np.linspace(0.0, theta_end, int(np.ceil(theta_end / (2 * np.pi) * _PANELS_PER_TURN)) + 1)]
        for a, w in ramps:
            knots.append([a, a + w])
        u_knots = shape.t if hasattr(shape, "t") else shape.x  # BSpline or CubicSpline
        knots.append(theta_active + 2 * np.pi * active_coils * np.asarray(u_knots))
        g = np.unique(np.concatenate(knots))
        self.grid = g[(g >= 0) & (g <= theta_end)]
        dz, ds = self._panel(self.grid[:-1], self.grid[1:])
        self.z_grid = z0 + np.concatenate([[0.0], np.cumsum(dz)])
        self.s_grid = np.concatenate([[0.0], np.cumsum(ds)])

    def blend(self, theta, order):
        """[B, B', ...] up to ``order`` (<= 2): B is 0 on the closed coils, 1 on the active
        ones (the product of the two ramps)."""
        if not self.ramps:
            return [np.ones_like(theta)] + [np.zeros_like(theta)] * order
        (a1, w1), (a2, w2) = self.ramps
        d1 = [_step((theta - a1) / w1, n) / w1**n for n in range(order + 1)]
        d2 = [_step((a2 + w2 - theta) / w2, n) * (-1 / w2) ** n for n in range(order + 1)]
        out = [d1[0] * d2[0]]
        if order >= 1:
            out.append(d1[1] * d2[0] + d1[0] * d2[1])
        if order >= 2:
            out.append(d1[2] * d2[0] + 2 * d1[1] * d2[1] + d1[0] * d2[2])
        return out

    def pitches(self, theta, order):
        """[P, P', ...] up to ``order`` (<= 2) of P(theta) = p_c + (lambda s(u) - p_c) B(theta)."""
        theta = np.asarray(theta, dtype=float)
        du = 1.0 / (2 * np.pi * self.active_coils)
        u = (theta - self.theta_active) * du
        s = [self.scale * self.shape(u, n) * du**n for n in range(order + 1)]
        b = self.blend(theta, order)
        f = s[0] - self.p_closed
        out = [self.p_closed + f * b[0]]
        if order >= 1:
            out.append(s[1] * b[0] + f * b[1])
        if order >= 2:
            out.append(s[2] * b[0] + 2 * s[1] * b[1] + f * b[2])
        return out

    def pitch(self, theta, nu=0):
        """P(theta) or its derivative of order ``nu``."""
        return self.pitches(theta, nu)[nu]

    def _panel(self, a, b):
        """Rise and arc length over [a, b] (8-point Gauss-Legendre; exact for the rise on
        panels between knots, where P is polynomial)."""
        a, b = np.asarray(a, float), np.asarray(b, float)
        h = 0.5 * (b - a)
        t = (0.5 * (a + b))[..., None] + h[..., None] * _GL_X
        c = self.pitch(t) / (2 * np.pi)
        return (h[..., None] * _GL_W * c).sum(-1), (h[..., None] * _GL_W * np.sqrt(self.r**2 + c * c)).sum(-1)

    def height_and_length(self, theta):
        """z(theta) and s(theta)."""
        theta = np.asarray(theta, dtype=float)
        i = np.clip(np.searchsorted(self.grid, theta, side="right") - 1, 0, len(self.grid) - 2)
        dz, ds = self._panel(self.grid[i], theta)
        return self.z_grid[i] + dz, self.s_grid[i] + ds

    def theta_at(self, s, guess):
        """theta with s(theta) = s (Newton from ``guess``)."""
        t = np.asarray(guess, dtype=float)
        for _ in range(6):
            _, st = self.height_and_length(t)
            t = t - (st - s) / np.sqrt(self.r**2 + (self.pitch(t) / (2 * np.pi)) ** 2)
        return t

    def points(self, theta):
        theta = np.asarray(theta, dtype=float)
        z, _ = self.height_and_length(theta)
        return np.stack([self.r * np.cos(theta), self.r * np.sin(theta), z], axis=-1)

    def frames(self, theta):
        """Frenet frames (rows T, N, B) from r' and r''."""
        theta = np.asarray(theta, dtype=float)
        c, c1 = (p / (2 * np.pi) for p in self.pitches(theta, 1))
        sn, cs = np.sin(theta), np.cos(theta)
        d1 = np.stack([-self.r * sn, self.r * cs, c], axis=-1)
        d2 = np.stack([-self.r * cs, -self.r * sn, c1], axis=-1)
        t = d1 / np.linalg.norm(d1, axis=-1, keepdims=True)
        b = np.cross(d1, d2)
        b /= np.linalg.norm(b, axis=-1, keepdims=True)
        return np.stack([t, np.cross(b, t), b], axis=-2)

    def natural(self, theta):
        """Curvature and torsion at theta (module docstring)."""
        c, c1, c2 = (p / (2 * np.pi) for p in self.pitches(theta, 2))
        r2 = self.r**2
        return r2**0.5 * np.sqrt(r2 + c * c + c1 * c1) / (r2 + c * c) ** 1.5, (c + c2) / (r2 + c * c + c1 * c1)


def _skew(q):
    return 0.5 * np.array([q[2, 1] - q[1, 2], q[0, 2] - q[2, 0], q[1, 0] - q[0, 1]])


def _varying_part(design, a, b, n):
    """Breaks (relative arc length), k, tau of the helix-spline chain for theta in [a, b]
    with ``n`` segments of two halves each, corrected to end in the designed state, and
    the theta of every joint."""
    theta = np.linspace(a, b, n + 1)
    _, s = design.height_and_length(theta)
    mid = design.theta_at(0.5 * (s[:-1] + s[1:]), 0.5 * (theta[:-1] + theta[1:]))
    (k0, t0), (km, tm), (k1, t1) = design.natural(theta[:-1]), design.natural(mid), design.natural(theta[1:])
    mean_k, mean_t = (k0 + 4 * km + k1) / 6, (t0 + 4 * tm + t1) / 6  # segment means (Simpson)
    k = np.ravel(np.column_stack([mean_k - (k1 - k0) / 3, mean_k + (k1 - k0) / 3]))
    tau = np.ravel(np.column_stack([mean_t - (t1 - t0) / 3, mean_t + (t1 - t0) / 3]))
    breaks = np.ravel(np.column_stack([s[:-1], 0.5 * (s[:-1] + s[1:])]))
    breaks = np.append(breaks, s[-1]) - s[0]
    x = 0.5 * (breaks[:-1] + breaks[1:]) / breaks[-1]
    modes = np.sin(np.pi * np.outer(np.arange(1, 4), x)) * float(k.mean())
    start, end = design.points([a, b]), design.frames(np.array([a, b]))
    origin, frame0, target, frame1 = start[0], end[0], start[1], end[1]

    def residual(coef):
        h = helix_spline(breaks, k + coef[:3] @ modes, tau + coef[3:] @ modes, origin=origin, frame=frame0)
        end_frame = h.frame(breaks[-1])
        return np.concatenate([(h.evaluate(breaks[-1]) - target) / design.r, _skew(end_frame @ frame1.T)])

    coef = np.zeros(6)
    r0 = residual(coef)
    step = 1e-7
    jac = np.column_stack([(residual(step * np.eye(6)[j]) - r0) / step for j in range(6)])
    r = r0
    for _ in range(8):
        coef -= np.linalg.lstsq(jac, r, rcond=None)[0]
        r = residual(coef)
        if np.abs(r).max() < 1e-14:
            break
    return breaks, k + coef[:3] @ modes, tau + coef[3:] @ modes, theta


class Spring:
    """A helical compression spring: its centreline (a :class:`HelixSpline`) and the
    numbers a spring maker checks.  Made by :func:`compression_spring`.

    Attributes
    ----------
    centerline : HelixSpline
        Axis z, from the bottom tip (z = 0 for ground ends, d/2 otherwise) to the top.
    mean_diameter, wire_diameter, free_length, active_coils, dead_coils, total_coils
    ends, handedness
    closed_pitch : float
        Pitch of the closed end coils, :func:`touching_pitch`.
    spans : list of (start_turn, end_turn, kind)
        Turns from the bottom tip; kind "closed", "transition", "active" (exact helices:
        "closed", "active" of uniform pitch) or "variable".
    deviation, tol : float
        Largest distance of the centreline from the designed curve on the cylinder
        (exact helices: rounding; the other spans: at most ``tol`` x D), and that tol.
    rate, solid_height, wire_length, mass, spring_index, wahl_factor
    slenderness, buckling_limit, buckling : float, float, str or None
    """

    def __init__(self, **fields):
        self.__dict__.update(fields)

    @property
    def max_deflection(self):
        """Deflection from free length to solid height."""
        return self.free_length - self.solid_height

    def load(self, deflection):
        """Axial force (N) at ``deflection`` (mm): rate x deflection."""
        return self.rate * np.asarray(deflection, dtype=float)

    def shear_stress(self, load=None, *, deflection=None):
        """Corrected shear stress (MPa) K_W 8 F D / (pi d^3) at ``load`` (N) or ``deflection`` (mm)."""
        if (load is None) == (deflection is None):
            raise ValueError("give either load or deflection")
        force = np.asarray(load, dtype=float) if load is not None else self.load(deflection)
        return self.wahl_factor * 8 * force * self.mean_diameter / (np.pi * self.wire_diameter**3)

    def pitch(self, turns):
        """Designed pitch at ``turns`` from the bottom tip."""
        return self._design.pitch(2 * np.pi * np.asarray(turns, dtype=float))

    def height(self, turns):
        """Designed height z of the centreline at ``turns`` from the bottom tip."""
        return self._design.height_and_length(2 * np.pi * np.asarray(turns, dtype=float))[0]

    @property
    def active_pitch(self):
        """(smallest, largest) designed pitch of the active coils between the transitions."""
        active = [(a, b) for a, b, kind in self.spans if kind in ("active", "variable")]
        mid = 0.5 * self.total_coils  # transitions meeting in the middle: the pitch there
        lo, hi = active[0] if active else (mid, mid)
        p = self.pitch(np.linspace(lo, hi, int(64 * max(hi - lo, 1)) + 1))
        return float(p.min()), float(p.max())

    @property
    def coil_clearance(self):
        """How far the closest active turn can close before it touches the next: the
        smallest active pitch less the touching pitch (mm)."""
        return self.active_pitch[0] - self.closed_pitch

    @property
    def touching(self):
        """A warning (str) when the active coils come within ``NEAR_TOUCH`` d of touching, else None."""
        gap = self.coil_clearance
        if gap >= NEAR_TOUCH * self.wire_diameter:
            return None
        return (f"the active coils nearly touch: {gap:.3g} mm from the touching pitch {self.closed_pitch:.4g} "
                f"(under {NEAR_TOUCH:g} d): raise the free length or lower the active coils")

    def pitch_table(self, step=0.25):
        """(m, 3) rows (turns from the bottom tip, height z, pitch) every ``step`` turns."""
        n = np.append(np.arange(0.0, self.total_coils, positive(step, "step")), self.total_coils)
        return np.column_stack([n, self.height(n), self.pitch(n)])

    def __repr__(self):
        return (f"Spring(D={self.mean_diameter:g}, d={self.wire_diameter:g}, L0={self.free_length:g}, "
                f"n_a={self.active_coils:g}, ends={self.ends!r}, rate={self.rate:.4g} N/mm)")


def compression_spring(mean_diameter, wire_diameter, free_length, active_coils, *, ends="closed_ground",
                       dead_coils=None, pitch=None, handedness="right", shear_modulus=79_300.0,
                       density=7.85e-9, transition=0.5, tol=1e-7):
    """Helical compression spring with exact helices and G2 pitch transitions.

    Parameters
    ----------
    mean_diameter, wire_diameter, free_length : float
        D, d and L0 (mm); d < D.
    active_coils : float
        n_a, the coils that deflect.
    ends : {"closed_ground", "closed", "open"}, keyword-only
        Closed ends have ``dead_coils`` coils at the touching pitch at each end; ground
        ends have the tips' centres at z = 0 and z = L0 (L0 = centreline rise), other ends
        at d/2 and L0 - d/2.
    dead_coils : float, optional, keyword-only
        Closed coils per end (default 1; open ends have none).
    pitch : None, callable or (n, 2) array_like, keyword-only
        Shape of the pitch along the active coils: uniform, p(u) for the active fraction
        u in [0, 1], or (u, pitch) rows from u = 0 to 1 (a cubic spline through them);
        scaled so that the spring has the free length.
    handedness : {"right", "left"}, keyword-only
    shear_modulus, density : float, keyword-only
        G (MPa = N/mm^2) and rho (t/mm^3); the defaults are spring steel's.
    transition : float, keyword-only
        Turns at each end of the active coils over which the pitch blends from the
        closed coils' (<= active_coils / 2); the closed coils stay closed, so each
        tip touches the coil above it.
    tol : float, keyword-only
        Largest distance of the transitions and variable-pitch coils from the designed
        curve, as a fraction of D.

    Returns
    -------
    Spring

    Raises
    ------
    ValueError
        Naming the limit: d >= D, a free length below the solid height, active coils whose
        pitch is below the touching pitch (the coils would intersect), non-positive or
        non-finite values, bad options.

    Warns
    -----
    SpringWarning
        When L0 / D exceeds the buckling slenderness 2.63 / alpha (steel; alpha = 0.5 for
        ground ends on parallel plates, 0.707 for closed ends, 1 for open ends).

    Notes
    -----
    Rate G d^4 / (8 D^3 n_a); Wahl factor (4C - 1)/(4C - 4) + 0.615/C with C = D/d; solid
    height N_t p_c (+ d unless ground), p_c the touching pitch (the handbook's d N_t
    assumes p_c = d).  The centreline's segments chain by (6.3.5)-(6.3.6) (module docstring).

    Examples
    --------
    >>> s = compression_spring(20.0, 2.0, 40.0, 6)
    >>> round(s.rate, 3), s.spring_index, s.spans[:2]
    (3.304, 10.0, [(0.0, 1.0, 'closed'), (1.0, 1.5, 'transition')])
    >>> bool(np.abs(np.hypot(*s.centerline.evaluate([0.0, 10.0, 100.0])[:, :2].T) - 10).max() < 1e-12)
    True
    """
    dm = positive(mean_diameter, "mean_diameter")
    d = positive(wire_diameter, "wire_diameter")
    free = positive(free_length, "free_length")
    na = positive(active_coils, "active_coils")
    g_mod = positive(shear_modulus, "shear_modulus")
    rho = positive(density, "density")
    tol = positive(tol, "tol")
    if d >= dm:
        raise ValueError(f"wire_diameter {d:g} must be smaller than mean_diameter {dm:g} "
                         "(the coil would close on its axis)")
    if ends not in ENDS:
        raise ValueError(f"ends must be one of {', '.join(map(repr, ENDS))}, got {shown(ends)}")
    if handedness not in ("right", "left"):
        raise ValueError(f"handedness must be 'right' or 'left', got {shown(handedness)}")
    closed = ends != "open"
    if dead_coils is None:
        dead = 1.0 if closed else 0.0
    elif closed:
        dead = positive(dead_coils, "dead_coils")
    else:
        raise ValueError("dead_coils: open ends have no closed coils (use ends='closed' or 'closed_ground')")
    if closed:
        width = positive(transition, "transition")
        if 2 * width > na:
            raise ValueError(f"transition {width:g} turns must be at most half the active coils ({na:g})")
    r = 0.5 * dm
    p_c = touching_pitch(dm, d)
    total = na + 2 * dead
    ground = ends == "closed_ground"
    solid = total * p_c + (0.0 if ground else d)
    if free < solid:
        raise ValueError(f"free_length {free:g} is below the solid height {solid:.6g} "
                         f"({total:g} coils at the touching pitch {p_c:.6g}{'' if ground else ' + d'})")
    rise = free if ground else free - d
    shape = _pitch_shape(pitch, na)
    theta_a, theta_end = 2 * np.pi * dead, 2 * np.pi * total
    ramps = []  # (start, width) of the blends at both ends of the active coils
    if closed:
        ramps = [(theta_a, 2 * np.pi * width), (theta_end - theta_a - 2 * np.pi * width, 2 * np.pi * width)]
    z0 = 0.0 if ground else 0.5 * d
    unit = _Design(r, p_c, 1.0, shape, theta_a, na, ramps, theta_end, z0)
    zero = _Design(r, p_c, 0.0, shape, theta_a, na, ramps, theta_end, z0)
    rise1, rise0 = (float(x.z_grid[-1] - z0) for x in (unit, zero))
    design = _Design(r, p_c, (rise - rise0) / (rise1 - rise0), shape, theta_a, na, ramps, theta_end, z0)
    _check_pitch(design, p_c, d, na)

    # spans: (theta_a, theta_b, exact?)
    uniform = pitch is None
    if closed:
        edges = [0.0, ramps[0][0], ramps[0][0] + ramps[0][1], ramps[1][0], ramps[1][0] + ramps[1][1], theta_end]
        kinds = ["closed", "transition", "active" if uniform else "variable", "transition", "closed"]
    else:
        edges, kinds = [0.0, theta_end], ["active" if uniform else "variable"]
    spans = [(a, b, kind) for a, b, kind in zip(edges[:-1], edges[1:], kinds) if b > a]
    centerline, deviation = _centerline(design, spans, tol * dm)
    if not deviation <= tol * dm:
        raise ValueError(f"tol {tol:g}: the centreline reached only {deviation / dm:.3g} x D of its design "
                         "(with 1024 segments in each part of at most a turn); ask for a larger tol")
    if handedness == "left":
        centerline = mirrored(centerline)
    index = dm / d
    alpha = 0.5 if ground else (0.707 if closed else 1.0)
    limit = 2.63 / alpha
    slender = free / dm
    buckling = None
    if slender > limit:
        buckling = (f"free length / mean diameter = {slender:.3g} is above {limit:.3g} (steel, alpha = {alpha:g} "
                    f"for {ends} ends): the spring may buckle; guide it on a rod or in a bore")
        warnings.warn(buckling, SpringWarning, stacklevel=2)
    length = centerline.total_length
    return Spring(
        mean_diameter=dm, wire_diameter=d, free_length=free, active_coils=na, dead_coils=dead,
        total_coils=total, ends=ends, handedness=handedness, shear_modulus=g_mod, density=rho,
        closed_pitch=p_c, centerline=centerline, deviation=deviation, tol=tol,
        spans=[(a / (2 * np.pi), b / (2 * np.pi), kind) for a, b, kind in spans],
        rate=g_mod * d**4 / (8 * dm**3 * na), solid_height=solid, wire_length=length,
        mass=rho * np.pi * d * d / 4 * length, spring_index=index,
        wahl_factor=(4 * index - 1) / (4 * index - 4) + 0.615 / index,
        slenderness=slender, buckling_limit=limit, buckling=buckling, _design=design)


def _check_pitch(design, p_c, d, na):
    """Every pitch of the active coils and transitions at least the touching pitch."""
    theta = np.linspace(design.ramps[0][0] if design.ramps else 0.0,
                        design.ramps[1][0] + design.ramps[1][1] if design.ramps else design.theta_end,
                        int(64 * (na + 2)) + 1)
    p = design.pitch(theta)
    low = p < p_c * (1 - 1e-12)
    if low.any():
        i = int(np.argmax(low))
        u = (theta[i] - design.theta_active) / (2 * np.pi * na)
        raise ValueError(f"active coils: the pitch {p[i]:.6g} at u = {u:.4g} is below {p_c:.6g}, the pitch at which "
                         f"coils of wire diameter {d:g} touch: the coils would intersect (raise free_length, "
                         "lower active_coils or even out the pitch)")


def _fitted_part(design, a, b, tol):
    """``_varying_part`` with the fewest segments (error ~ h^3, predicted, then checked)
    that keep it within 0.8 ``tol`` of the designed curve at eight points a segment."""
    n = 8
    while True:
        rel, k, tau, theta = _varying_part(design, a, b, n)
        probe = (theta[:-1, None] + np.diff(theta)[:, None] * np.arange(8) / 8).ravel()
        h = helix_spline(rel, k, tau, origin=design.points(a), frame=design.frames(np.array(a)))
        s_rel = design.height_and_length(probe)[1] - design.height_and_length(a)[1]
        gap = np.linalg.norm(h.evaluate(np.clip(s_rel, 0, rel[-1])) - design.points(probe), axis=1).max()
        if gap <= 0.8 * tol or n >= 1024:  # 0.8: a margin for the error between the probes
            return rel, k, tau, np.append(probe, b)
        n = min(1024, max(2 * n, int(np.ceil(1.2 * n * (gap / tol) ** (1 / 3)))))


def _centerline(design, spans, tol):
    """HelixSpline of the spans (exact helices and corrected varying parts) and its
    largest distance from the designed curve."""
    breaks, ks, taus, checks = [0.0], [], [], []
    for a, b, kind in spans:
        if kind in ("closed", "active"):
            c = design.pitch(a) / (2 * np.pi)
            w2 = design.r**2 + c * c
            breaks.append(breaks[-1] + np.sqrt(w2) * (b - a))
            ks.append(design.r / w2)
            taus.append(c / w2)
            checks.append(np.linspace(a, b, int(np.ceil(8 * (b - a) / (2 * np.pi))) + 1))
            continue
        pieces = np.linspace(a, b, int(np.ceil((b - a) / (2 * np.pi) - 1e-9)) + 1)  # at most a turn each
        for a1, b1 in zip(pieces[:-1], pieces[1:]):
            rel, k, tau, probe = _fitted_part(design, a1, b1, tol)
            breaks.extend(breaks[-1] + rel[1:])
            ks.extend(k)
            taus.extend(tau)
            checks.append(probe)
    theta0 = np.array(0.0)
    spline = helix_spline(breaks, ks, taus, origin=design.points(theta0), frame=design.frames(theta0))
    probe = np.concatenate(checks)
    s = np.clip(design.height_and_length(probe)[1], 0.0, breaks[-1])
    deviation = float(np.linalg.norm(spline.evaluate(s) - design.points(probe), axis=1).max())
    return spline, deviation


def mirrored(h):
    """The mirror image in the plane y = 0 (a left-handed spring): tau -> -tau."""
    m = np.array([1.0, -1.0, 1.0])
    frames = h.frames * m
    frames[:, 2] *= -1
    return HelixSpline(h.breaks, h.curvatures, -h.torsions, h.start_points * m, frames)


GRIND_TURN = 1.05 * np.pi  # the end segments a grind cuts, cut first in (about) half turns: one
# closed coil (a little over 2 pi of turning) in two halves, the grind crossing only the first


def ground_ends(helix, radius, height, max_turn=np.inf):
    """``helix`` (a centreline, z rising) for grinding at z = 0 and z = ``height``: the
    segments whose wire of ``radius`` may reach past a plane cut into about half turns
    (``GRIND_TURN``; OCCT's common of a whole end coil with the slab left the ground flat
    INTERNAL and the coil unground from D/d = 15 on), other segments into ``max_turn``
    radians.  Returns (helix, low, high): the wire of segments 0..low-1 and high.. crosses
    the planes (the circle of radius r about a point of tangent T reaches r sqrt(1 - T_z^2)
    in z; z rises along a segment, T_z with it at the ends, so it is checked at the end
    nearer the plane).

    Examples
    --------
    >>> s = compression_spring(20.0, 2.0, 50.0, 6)
    >>> h, low, high = ground_ends(s.centerline, 1.0, 50.0)
    >>> len(s.centerline), len(h), low, len(h) - high
    (115, 117, 1, 1)
    """
    z0, z1 = helix.start_points[:, 2], np.append(helix.start_points[1:, 2], helix.evaluate(helix.total_length)[2])
    near = (z0 < 1.001 * radius) | (z1 > height - 1.001 * radius)
    helix = helix.subdivided(np.where(near, np.minimum(max_turn, GRIND_TURN), max_turn))
    tz = np.append(helix.frames[:, 0, 2], helix.frame(helix.total_length)[0][2])
    z = np.append(helix.start_points[:, 2], helix.evaluate(helix.total_length)[2])
    reach = radius * np.sqrt(1 - tz * tz)
    below, above = z[:-1] - reach[:-1] < 1e-6 * radius, z[1:] + reach[1:] > height - 1e-6 * radius
    return helix, int(below.sum()), len(helix) - int(above.sum())
