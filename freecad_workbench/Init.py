# GeomSpline workbench, application part (also run by freecadcmd): FreeCAD puts this
# folder on sys.path; importing geomspline_fc makes the geomspline package importable,
# so documents with GeomSpline features open and recompute without the GUI.
import geomspline_fc  # noqa: F401
