# GeomSpline workbench, GUI part.  FreeCAD runs this file with exec(), so the class
# methods import what they need themselves.
import FreeCADGui


class GeomSplineWorkbench(FreeCADGui.Workbench):
    """Geometric splines: biarc and arc splines, fairing, helix splines, surfaces."""

    MenuText = "GeomSpline"
    ToolTip = ("Geometric splines for CAD/CAM: biarc and arc splines through points, "
               "point fairing, helix splines, double helices, scattered-data surfaces")

    def Initialize(self):
        from geomspline_fc import commands
        names = commands.register()
        self.appendToolbar("GeomSpline", names)
        self.appendMenu("GeomSpline", names)

    def Activated(self):
        pass

    def Deactivated(self):
        pass

    def GetClassName(self):
        return "Gui::PythonWorkbench"


import geomspline_fc  # noqa: E402

GeomSplineWorkbench.Icon = geomspline_fc.icon_path("GeomSpline")
FreeCADGui.addWorkbench(GeomSplineWorkbench())
