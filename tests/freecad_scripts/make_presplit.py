"""Writes ``presplit.FCStd``: one of each GeomSpline feature, saved by the GUI, so that its
Document.xml names the proxies ``freecad.geomspline.features.<Class>`` and its
GuiDocument.xml the view providers ``freecad.geomspline.viewprovider.ViewProvider``, the
modules of the code before the document objects were split from the GUI (commit e215001).
It was run once with that code installed (``geomspline freecad-install``):

    xvfb-run -a freecad tests/freecad_scripts/make_presplit.py

with $GEOMSPLINE_FC_OUT naming the file to write.  The saved shapes are what the test
compares the current code's recompute with (``headless.py``'s ``presplit``)."""

import math
import os

import FreeCAD as App
import Part
import Points
from PySide import QtCore, QtGui

V = App.Vector


def build(path):
    from freecad.geomspline import features as f
    doc = App.newDocument("Presplit")
    cloud = doc.addObject("Points::Feature", "Cloud")
    kernel = Points.Points()
    t = [2 * math.pi * i / 44 for i in range(44)]
    kernel.addPoints([V(12 * math.cos(a), 7 * math.sin(a) + 0.4 * math.sin(5 * a), 0) for a in t])
    cloud.Points = kernel
    terrain = doc.addObject("Points::Feature", "Terrain")
    kernel = Points.Points()
    kernel.addPoints([V(x, y, 0.1 * x * y - 0.05 * x * x) for x in range(0, 12, 2) for y in range(0, 10, 2)])
    terrain.Points = kernel
    l1 = doc.addObject("Part::Line", "Line1")
    l2 = doc.addObject("Part::Line", "Line2")
    l1.X1, l1.Y1, l1.Z1, l1.X2, l1.Y2, l1.Z2 = 0, 0, 0, 10, 0, 0
    l2.X1, l2.Y1, l2.Z1, l2.X2, l2.Y2, l2.Z2 = 20, 6, 4, 20, 16, 4
    doc.recompute()
    biarc = f.make_biarc_spline(cloud, closed=True)
    f.make_faired_spline(cloud, tolerance=0.2, closed=True)
    f.make_arc_approximation(cloud, tolerance=0.05, closed=True)
    f.make_helix_spline("0.2 + 0.01*s", "0.05", 40.0, 8)
    f.make_double_helix((l1, "Edge1"), (l2, "Edge1"))
    f.make_compression_spring(20.0, 2.0, 30.0, 3.0, ends="open")
    f.make_scattered_surface(terrain, tolerance=0.01)
    doc.recompute()
    f.make_curvature_plot(biarc, samples=2)
    doc.recompute()
    doc.saveAs(path)


def run():
    try:
        build(os.environ["GEOMSPLINE_FC_OUT"])
    finally:
        QtGui.QApplication.instance().quit()


QtCore.QTimer.singleShot(0, run)
