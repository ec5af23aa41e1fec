"""Helix and compression-spring spec files (JSON): the application's input, checked
into a :class:`HelixSpec` or a dict of spring options, every problem an ``InputError``
naming the file.
"""

import json
from dataclasses import dataclass

import numpy as np

from ..core.validation import InputError

__all__ = ["HelixSpec", "load_helix_spec", "read_helix_spec", "MAX_SEGMENTS", "HELIX_SPEC_KEYS",
           "SPRING_SPEC_KEYS", "load_spring_spec"]

#: most helix segments a spec may ask for: beyond, a run would take hours or all memory
MAX_SEGMENTS = 100_000

#: the keys of a helix spec file
HELIX_SPEC_KEYS = ("curvature", "description", "graded", "length", "let", "segments", "torsion", "wire_radius")


@dataclass(frozen=True)
class HelixSpec:
    """A helix spline from natural equations, as a JSON spec file gives it.

    Parameters
    ----------
    curvature, torsion : str
        Expressions of k(s) and tau(s) (see :class:`geomspline.helix.NaturalEquations`).
    length : float
        Arc length, finite and > 0.
    segments : int
        Number of helix segments, 1 to ``MAX_SEGMENTS``.
    let : tuple of (str, str)
        Definitions ``(name, expression)`` usable in the expressions, in order.
    graded : bool
        Grade the pieces by the local error (else equal pieces).
    wire_radius : float or None
        Radius of a circle swept along the spline (a spring), if any.
    description : str
        Free text.

    Raises
    ------
    ValueError
        If ``length`` or ``segments`` is not a number in range.

    Examples
    --------
    >>> spec = HelixSpec("0.5", "0.1", length=10, segments=4, let=(("a", "2"),))
    >>> spec.length, spec.segments, spec.equations().k(0.0).item()
    (10.0, 4, 0.5)
    """

    curvature: str
    torsion: str
    length: float
    segments: int
    let: tuple = ()
    graded: bool = False
    wire_radius: float = None
    description: str = ""

    def __post_init__(self):
        try:
            length, segments = float(self.length), int(self.segments)
        except (TypeError, ValueError, OverflowError):
            raise ValueError(f"length and segments must be numbers, got {self.length!r}, {self.segments!r}") from None
        if not (np.isfinite(length) and length > 0):
            raise ValueError(f"length must be a finite number > 0, got {self.length!r}")
        if not (1 <= segments <= MAX_SEGMENTS and segments == float(self.segments)):
            raise ValueError(f"segments must be a whole number between 1 and {MAX_SEGMENTS:,}, got {self.segments!r}")
        object.__setattr__(self, "length", length)
        object.__setattr__(self, "segments", segments)
        object.__setattr__(self, "let", tuple((str(n), str(t)) for n, t in self.let))
        object.__setattr__(self, "graded", bool(self.graded))

    def equations(self):
        """The :class:`~geomspline.helix.NaturalEquations` of this spec."""
        from ..helix import NaturalEquations

        return NaturalEquations(self.let, self.curvature, self.torsion, self.length)


def _spec_object(path, keys):
    """The JSON object of a spec file, each key one of ``keys``; else InputError."""
    try:
        with open(path, encoding="utf-8") as f:
            spec = json.load(f)
    except OSError as exc:
        raise InputError(path, exc.strerror or str(exc)) from None
    except json.JSONDecodeError as exc:
        raise InputError(path, exc.msg, exc.lineno) from None
    if not isinstance(spec, dict):
        raise InputError(path, "expected a JSON object")
    unknown = sorted(set(spec) - set(keys))
    if unknown:
        raise InputError(path, f"unknown key {unknown[0]!r}; expected {', '.join(keys)}")
    return spec


def load_helix_spec(path):
    """The keys of a helix spec file as a dict, checked but not completed.

    A spec is a JSON object with some of the keys ``HELIX_SPEC_KEYS``; ``let`` is an
    object ``{name: expression}``.  A front end merges its own options into the dict and
    makes a :class:`HelixSpec` (see :func:`read_helix_spec` for a complete file).

    Parameters
    ----------
    path : str or os.PathLike
        The JSON file.

    Returns
    -------
    dict

    Raises
    ------
    InputError
        Naming the file: unreadable JSON, another value than an object, an unknown key or
        a ``let`` that is not an object.

    Examples
    --------
    >>> from importlib import resources
    >>> raw = load_helix_spec(resources.files("geomspline") / "examples" / "spring.json")
    >>> sorted(raw["let"])[:3]
    ['R', 'b', 'p_active']
    """
    spec = _spec_object(path, HELIX_SPEC_KEYS)
    if not isinstance(spec.get("let", {}), dict):
        raise InputError(path, "'let' must be an object of name: expression")
    return spec


def read_helix_spec(path):
    """Read a complete helix spec file -> :class:`HelixSpec`.

    Raises
    ------
    InputError
        As :func:`load_helix_spec`, and for a missing key or a value out of range.

    Examples
    --------
    >>> from importlib import resources
    >>> spec = read_helix_spec(resources.files("geomspline") / "examples" / "spring.json")
    >>> spec.segments > 0 and spec.wire_radius > 0
    True
    """
    raw = load_helix_spec(path)
    missing = [k for k in ("curvature", "torsion", "length", "segments") if raw.get(k) is None]
    if missing:
        raise InputError(path, f"missing key {missing[0]!r}")
    try:
        return HelixSpec(raw["curvature"], raw["torsion"], raw["length"], raw["segments"],
                         let=tuple((k, str(v)) for k, v in raw.get("let", {}).items()),
                         graded=raw.get("graded", False), wire_radius=raw.get("wire_radius"),
                         description=str(raw.get("description", "")))
    except ValueError as exc:
        raise InputError(path, str(exc)) from None


#: the keys of a spring spec file: the options of ``geomspline.app.options.OPTIONS["spring"]``, tol, description
SPRING_SPEC_KEYS = ("active_coils", "dead_coils", "density", "description", "ends", "free_length", "handedness",
                    "mean_diameter", "pitch", "shear_modulus", "tol", "transition", "wire_diameter")


def load_spring_spec(path):
    """The keys of a compression-spring spec file as a dict, checked but not completed.

    A JSON object with some of ``SPRING_SPEC_KEYS``: numbers in mm, MPa and kg/m^3 (the
    command's units), ``pitch`` null, text (``geomspline.springs.pitch_shape``) or a list
    of [u, pitch] pairs.  A front end merges its own options into it.

    Raises
    ------
    InputError
        Naming the file: unreadable JSON, another value than an object, an unknown key, a
        value of the wrong kind.

    Examples
    --------
    >>> from importlib import resources
    >>> raw = load_spring_spec(resources.files("geomspline") / "examples" / "spring-variable.json")
    >>> raw["ends"], raw["mean_diameter"]
    ('closed_ground', 20.0)
    """
    spec = _spec_object(path, SPRING_SPEC_KEYS)
    for key, value in spec.items():
        if key in ("ends", "handedness", "description"):
            ok = isinstance(value, str)
        elif key == "pitch":
            ok = value is None or isinstance(value, (str, list))
        else:
            ok = (value is None and key == "dead_coils") or (isinstance(value, (int, float))
                                                             and not isinstance(value, bool))
        if not ok:
            raise InputError(path, f"{key}: got {json.dumps(value)[:40]}, expected "
                             + ("text" if key in ("ends", "handedness", "description") else
                                "null, text or [u, pitch] pairs" if key == "pitch" else "a number"))
    return spec
