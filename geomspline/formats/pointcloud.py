"""Point clouds read in chunks, for surfaces too large to read at once
(``geomspline.scattered.TiledSurface`` reads each chunk on a worker).

* LAS / LAZ (``laspy``, imported when a file is opened; LAZ through its ``lazrs``
  backend), optionally only some classifications (ASPRS class 2 is ground).
* Text: x y z per line, whitespace, comma or semicolon separated (``.xyz .txt .csv``),
  ``#`` comments, an optional header line, as :func:`geomspline.formats.read_points` reads.

Errors are one line naming the file (and the line of a text file):
:class:`geomspline.core.validation.InputError`.
"""

from __future__ import annotations

import os
import re

import numpy as np

from ..core.validation import InputError
from .points import _is_number, _pick_columns

__all__ = ["PointCloud", "LAS_SUFFIXES", "GROUND"]

LAS_SUFFIXES = (".las", ".laz")
GROUND = 2  # ASPRS LAS classification: ground
_SEPARATORS = re.compile(rb"[,;]")


def _laspy(path):
    try:
        import laspy
    except ImportError:  # pragma: no cover - the dask extra installs it
        raise InputError(path, "reading LAS/LAZ needs laspy: pip install 'geomspline[dask]'") from None
    return laspy


def _las_error(path, exc):
    text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    if "LazBackend" in text or "lazrs" in text.lower():
        return InputError(path, f"a LAZ file needs laspy's LAZ backend: pip install lazrs ({text})")
    return InputError(path, f"not a LAS/LAZ file ({text})")


def _las_crs(header):
    """The CRS of a LAS header: its OGC WKT record, else the EPSG code of its GeoTIFF keys
    (projected before geographic), else None.  Read without pyproj."""
    records = list(header.vlrs) + list(header.evlrs or [])
    for r in records:
        if type(r).__name__ == "WktCoordinateSystemVlr" and r.string.strip():
            return r.string.strip()
    for key_id in (3072, 2048):  # ProjectedCSTypeGeoKey, GeographicTypeGeoKey
        for r in records:
            for key in getattr(r, "geo_keys", []) if type(r).__name__ == "GeoKeyDirectoryVlr" else []:
                if key.id == key_id and 1024 <= key.value_offset <= 32766:  # EPSG codes
                    return f"EPSG:{key.value_offset}"
    return None


class PointCloud:
    """The x, y, z points of a file, as chunks that are read independently.

    Parameters
    ----------
    path : str or os.PathLike
        ``.las`` / ``.laz``, or a text point file.
    classes : sequence of int, keyword-only
        LAS only: keep points of these classifications (e.g. ``[GROUND]``); default all.
    columns : (3,) ints, keyword-only
        Text only: 0-based columns of x, y, z (default the first three of three).
    chunk_points : int, keyword-only
        About this many points a chunk (default 2^20).

    Attributes
    ----------
    path, kind ("las" or "text"), chunks (picklable chunk specifications for
    :meth:`read`), total (points in a LAS file's header; None for text), crs (a LAS
    file's coordinate reference system as WKT or ``"EPSG:n"``; None without one).

    Examples
    --------
    >>> import tempfile, numpy as np
    >>> with tempfile.TemporaryDirectory() as d:
    ...     path = os.path.join(d, "p.xyz")
    ...     np.savetxt(path, np.arange(30.0).reshape(10, 3), header="x y z", comments="")
    ...     cloud = PointCloud(path, chunk_points=4)
    ...     parts = [cloud.read(c) for c in cloud.chunks]
    >>> len(parts) > 1, np.concatenate(parts)[:, 0].tolist() == list(range(0, 30, 3))
    (True, True)
    """

    def __init__(self, path, *, classes=None, columns=None, chunk_points: int = 1 << 20):
        self.path = os.fspath(path)
        chunk_points = int(chunk_points)
        if chunk_points < 1:
            raise ValueError(f"chunk_points must be >= 1, got {chunk_points}")
        if not os.path.isfile(self.path):
            raise InputError(self.path, "no such file")
        self.kind = "las" if self.path.lower().endswith(LAS_SUFFIXES) else "text"
        self.classes = None if classes is None else tuple(int(c) for c in classes)
        self.columns = None if columns is None else tuple(int(c) for c in columns)
        if self.kind == "text" and self.classes is not None:
            raise InputError(self.path, "{} (classifications) select points of LAS/LAZ files only", keyword="classes")
        if self.kind == "las":
            if self.columns is not None:
                raise InputError(self.path, "a LAS/LAZ file has x, y, z: {} is for text files", keyword="columns")
            laspy = _laspy(self.path)
            try:
                with laspy.open(self.path) as f:
                    self.total = int(f.header.point_count)
                    self.crs = _las_crs(f.header)
            except Exception as exc:  # laspy's errors and what a file that is not LAS gives
                raise _las_error(self.path, exc) from None
            if self.total == 0:
                raise InputError(self.path, "the LAS file holds no points")
            self.chunks = [(a, min(chunk_points, self.total - a)) for a in range(0, self.total, chunk_points)]
        else:
            self.total, self.crs = None, None
            size = os.path.getsize(self.path)
            if size == 0:
                raise InputError(self.path, "no points in file")
            step = max(1, 32 * chunk_points)  # about 32 bytes a line of x y z
            self.chunks = [(a, min(size, a + step)) for a in range(0, size, step)]

    def too_few(self, n):
        """The one-line error for a cloud of n < 3 points (after the class filter)."""
        if self.classes is not None:
            names = ", ".join(str(c) + (" (ground)" if c == GROUND else "") for c in self.classes)
            return InputError(self.path, f"{n} points of classification {names} among the {self.total:,} "
                              "points (pick others with {{}})", keyword="classes")
        return InputError(self.path, f"at least 3 points are needed, got {n}")

    def read(self, chunk):
        """The (n, 3) points of one chunk (a member of ``chunks``)."""
        return self._read_las(*chunk) if self.kind == "las" else self._read_text(*chunk)

    def _read_las(self, start, count):
        laspy = _laspy(self.path)
        try:
            with laspy.open(self.path) as f:
                f.seek(start)
                pts = f.read_points(count)
        except Exception as exc:
            raise _las_error(self.path, exc) from None
        xyz = np.column_stack([np.asarray(pts.x, float), np.asarray(pts.y, float), np.asarray(pts.z, float)])
        if self.classes is not None:
            xyz = xyz[np.isin(np.asarray(pts.classification), self.classes)]
        return xyz

    def _read_text(self, start, end):
        with open(self.path, "rb") as f:
            if start > 0:  # a line belongs to the chunk where it starts
                f.seek(start - 1)
                f.readline()
            pos = f.tell()
            block = f.read(end - pos) + f.readline() if pos < end else b""
        if pos == 0 and block.startswith(b"\xef\xbb\xbf"):
            block = block[3:]
        raw = block.split(b"\n")
        try:
            texts = [_SEPARATORS.sub(b" ", r.split(b"#", 1)[0]).decode("ascii").strip() for r in raw]
        except UnicodeDecodeError:
            raise InputError(self.path, "not a text point file (CSV, XYZ, TXT) or a LAS/LAZ file",
                             self._line(pos, 0)) from None
        rows = [j for j, t in enumerate(texts) if t]
        if pos == 0 and rows and not any(_is_number(x) for x in texts[rows[0]].split()):
            rows = rows[1:]  # a header names its columns
        try:
            data = np.loadtxt([texts[j] for j in rows], ndmin=2) if rows else np.empty((0, 3))
        except ValueError:
            raise self._bad_row(texts, rows, pos) from None
        bad = ~np.isfinite(data).all(axis=1)
        if bad.any():
            raise InputError(self.path, "non-finite coordinate (nan or inf)", self._line(pos, rows[int(np.argmax(bad))]))
        if not rows:
            return np.empty((0, 3))
        return _pick_columns(self.path, data, _Lines(self, pos, rows), self.columns, 3)

    def _bad_row(self, texts, rows, pos):
        width = None
        for j in rows:
            fields = texts[j].split()
            bad = next((x for x in fields if not _is_number(x)), None)
            if bad is not None:
                return InputError(self.path, f"not a number: {bad!r}", self._line(pos, j))
            if width is not None and len(fields) != width:
                return InputError(self.path, f"expected {width} fields like the point before, got {len(fields)}",
                                  self._line(pos, j))
            width = len(fields)
        return InputError(self.path, "unreadable points", self._line(pos, 0))  # pragma: no cover

    def _line(self, pos, j):
        """1-based line number of line j of the block at byte pos (counted on error only)."""
        with open(self.path, "rb") as f:
            return f.read(pos).count(b"\n") + 1 + j


class _Lines:
    """Line numbers of a chunk's rows, computed when an error names one."""

    def __init__(self, cloud, pos, rows):
        self.cloud, self.pos, self.rows = cloud, pos, rows

    def __getitem__(self, i):
        return self.cloud._line(self.pos, self.rows[i])
