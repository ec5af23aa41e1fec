"""The application wing: the ``geomspline`` command (``cli``, ``cli_tiled``, ``arcweld``),
its demo, progress and summary lines (``console``), figures (``plots``), the front ends'
option table (``options``), the helix and spring JSON specs (``specs``) and the FreeCAD
install step (``freecad_install``).  The methods never import it."""
