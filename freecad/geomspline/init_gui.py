"""GeomSpline workbench, GUI part: FreeCAD imports ``freecad.geomspline.init_gui`` at
start-up when the GUI is up."""

import FreeCADGui

from . import icon_path
from .gui import viewprovider  # noqa: F401  (view providers for documents saved by freecadcmd)


class GeomSplineWorkbench(FreeCADGui.Workbench):
    """Geometric splines: biarc and arc splines, fairing, helix splines, surfaces."""

    MenuText = "GeomSpline"
    ToolTip = ("Geometric splines for CAD/CAM after Wang & Wang, Computational Geometry, chapter 6: "
               "biarc and arc splines through points (§6.1), point fairing (§6.2), helix splines "
               "(§6.3.2) and compression springs on them, double helices (§6.4), scattered-data surfaces (§6.5)")
    Icon = icon_path("GeomSpline")

    def Initialize(self):
        from .gui import commands
        names = commands.register()
        self.appendToolbar("GeomSpline", names)
        self.appendMenu("GeomSpline", names)

    def Activated(self):
        pass

    def Deactivated(self):
        pass

    def GetClassName(self):
        return "Gui::PythonWorkbench"


FreeCADGui.addWorkbench(GeomSplineWorkbench())
