"""The core types every method shares: planar vectors and the point-arc distance
(``planar``), ``ArcSpline`` and its segment table (``arcspline``), turn signs and the
inflection guard (``turns``), input checks (``validation``), band solves (``banded``),
the natural equations' expression language (``expressions``) and the BLAS thread guard
(``_blas``).  Nothing here imports a method, a file format, a CAD package or the
application."""
