"""What every format shares: the file checks, atomic writing, the splines a writer
takes, and the chord tolerance of points sampled from lines and arcs."""

import os
import secrets
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from ..core.validation import InputError

#: points read from arcs and splines: chord error, relative to the curve's size
SAMPLE_TOL = 1e-5


def existing_file(path):
    """``os.fspath(path)``; InputError when it is not an existing file."""
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise InputError(path, "no such file" if not os.path.exists(path) else "not a file")
    return path


def sample_tol(spline):
    """The chord tolerance of points read from ``spline``: ``SAMPLE_TOL`` of its size."""
    p = spline.sample(n=64)
    return SAMPLE_TOL * max(float(np.ptp(p, axis=0).max()), np.finfo(float).tiny)


def as_splines(splines):
    """A list of ArcSplines from one spline or an iterable of them."""
    if hasattr(splines, "torsions"):
        raise ValueError("a HelixSpline is a space curve: write it to STEP or BREP (write_step, write_brep)")
    if hasattr(splines, "curvatures"):
        return [splines]
    out = list(splines) if not isinstance(splines, (str, bytes)) and hasattr(splines, "__iter__") else []
    if not out or not all(hasattr(s, "curvatures") for s in out):
        raise ValueError("expected an ArcSpline or a non-empty sequence of ArcSplines")
    return out


_NAME_TRIES = 100  # random temporary names tried before giving up (another writer holds each)


@contextmanager
def atomic_path(path):
    """Yield a temporary file name beside ``path`` (same extension); when the block ends
    without an error it replaces ``path``, else it is removed and ``path`` is untouched.
    The name is chosen before the file is made, so a Ctrl-C landing anywhere, the file's
    creation included, leaves no temporary file behind.

    Examples
    --------
    >>> import os, tempfile
    >>> target = os.path.join(tempfile.mkdtemp(), "out.txt")
    >>> with atomic_path(target) as tmp:
    ...     _ = open(tmp, "w").write("done")
    >>> open(target).read()
    'done'
    """
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise FileNotFoundError(2, "No such directory", str(folder))
    tmp = None
    try:
        for _ in range(_NAME_TRIES):
            tmp = os.path.join(folder, f".{path.stem}.{secrets.token_hex(4)}.part{path.suffix}")
            try:  # the mode open() would give (0666 less the umask), not mkstemp's 0600
                os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
                break
            except FileExistsError:
                tmp = None
        else:
            raise FileExistsError(17, "No free temporary name", os.fspath(path))
        yield tmp
        os.replace(tmp, path)
    finally:
        if tmp is not None and os.path.exists(tmp):
            os.unlink(tmp)


def write_text(path, text, encoding="utf-8"):
    """Write ``text`` to ``path`` atomically; returns the path."""
    with atomic_path(path) as tmp, open(tmp, "w", encoding=encoding, newline="\n") as f:
        f.write(text)
    return path
