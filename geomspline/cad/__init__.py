"""CAD front ends: ``geomspline.cad.build123d`` and ``geomspline.cad.cadquery``.

``geomspline.cad.occ`` holds the OCP construction both share.  Nothing here imports a
CAD package until one of its functions is called.
"""
