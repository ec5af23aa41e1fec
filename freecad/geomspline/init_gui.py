"""GeomSpline workbench, GUI part: FreeCAD imports ``freecad.geomspline.init_gui`` at
start-up when the GUI is up."""

import FreeCADGui

from . import icon_path


class GeomSplineWorkbench(FreeCADGui.Workbench):
    """Geometric splines: biarc and arc splines, fairing, helix splines, surfaces."""

    MenuText = "GeomSpline"
    ToolTip = ("Geometric splines for CAD/CAM: biarc and arc splines through points, "
               "point fairing, helix splines, double helices, scattered-data surfaces")
    Icon = icon_path("GeomSpline")

    def Initialize(self):
        from freecad.geomspline import commands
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
