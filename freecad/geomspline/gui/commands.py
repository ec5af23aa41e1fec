"""GeomSpline commands: each builds one feature from the selection and opens its task panel
(whose Cancel removes it again); none starts while a task dialog is open."""

import FreeCAD
import FreeCADGui

from .. import icon_path, make, sources
from ..objects.comb import CurvaturePlot
from ..objects.helix import DoubleHelix, HelixSpline
from ..objects.planar import ArcApproximation, BiarcSpline, FairedSpline
from ..objects.spring import CompressionSpring
from ..objects.surface import ScatteredSurface

__all__ = ["COMMANDS", "register"]


def _point_links():
    """Selected objects (whole) or their selected vertices, as link-sub pairs."""
    links = []
    for sel in FreeCADGui.Selection.getSelectionEx():
        vertices = [s for s in sel.SubElementNames if s.startswith("Vertex")]
        links.append((sel.Object, tuple(vertices) if vertices else ("",)))
    if not links:
        raise ValueError("select a sketch, Draft wire, points object or vertices first")
    return links


def _selected_edges():
    edges = [(sel.Object, s) for sel in FreeCADGui.Selection.getSelectionEx()
             for s in sel.SubElementNames if s.startswith("Edge")]
    if len(edges) != 2:
        raise ValueError(f"select exactly two edges (got {len(edges)})")
    return edges


def _double_helix():
    first, second = _selected_edges()
    ends = [(a, b) for a in ("End", "Start") for b in ("Start", "End")]

    def gap(pair):
        p, _ = sources.edge_end(*first, pair[0])
        q, _ = sources.edge_end(*second, pair[1])
        return float(((p - q) ** 2).sum())
    a, b = min(ends, key=gap)     # join the two nearest ends
    return make.make_double_helix(first, second, first_end=a, second_end=b)


def _curvature_plot():
    sel = FreeCADGui.Selection.getSelection()
    if len(sel) != 1 or not getattr(getattr(sel[0], "Shape", None), "Edges", None):
        raise ValueError("select one curve (an object with edges) first")
    return make.make_curvature_plot(sel[0])


class _Command:
    def __init__(self, name, menu, tooltip, create):
        self.name, self.menu, self.tooltip, self.create = name, menu, tooltip, create

    def GetResources(self):
        return {"Pixmap": icon_path(self.name), "MenuText": self.menu, "ToolTip": self.tooltip}

    def IsActive(self):
        return FreeCAD.ActiveDocument is not None

    def Activated(self):
        from .panel import task_view_busy
        if task_view_busy(self.menu):
            return
        doc = FreeCAD.ActiveDocument
        doc.openTransaction(self.menu)
        try:
            obj = self.create()
        except ValueError as exc:
            doc.abortTransaction()
            FreeCAD.Console.PrintError(f"GeomSpline {self.menu}: {exc}\n")
            return
        doc.recompute()
        doc.commitTransaction()
        FreeCADGui.Selection.clearSelection()
        view = obj.ViewObject.Proxy
        view.creating = True      # the panel's Cancel removes it (setEdit takes the flag)
        FreeCADGui.ActiveDocument.setEdit(obj.Name, 0)
        view.__dict__.pop("creating", None)


_POINTS = "a sketch, Draft wire, points object or vertices"
COMMANDS = [
    _Command("BiarcSpline", "Biarc spline", f"{BiarcSpline.ABOUT}. Select {_POINTS} first.",
             lambda: make.make_biarc_spline(_point_links())),
    _Command("FairedSpline", "Faired spline", f"{FairedSpline.ABOUT}. Select {_POINTS} first.",
             lambda: make.make_faired_spline(_point_links())),
    _Command("ArcApproximation", "Arc approximation", f"{ArcApproximation.ABOUT}. Select {_POINTS} "
             "first.", lambda: make.make_arc_approximation(_point_links())),
    _Command("HelixSpline", "Helix spline", f"{HelixSpline.ABOUT}.", make.make_helix_spline),
    _Command("DoubleHelix", "Double helix", f"{DoubleHelix.ABOUT}. Select two edges first; their "
             "nearest ends are joined.", _double_helix),
    _Command("CompressionSpring", "Compression spring", f"{CompressionSpring.ABOUT}.",
             make.make_compression_spring),
    _Command("ScatteredSurface", "Scattered surface", f"{ScatteredSurface.ABOUT}. Select a points "
             "object or vertices first.", lambda: make.make_scattered_surface(_point_links())),
    _Command("CurvaturePlot", "Curvature plot", f"{CurvaturePlot.ABOUT}. Select one curve first.",
             _curvature_plot),
]


def register():
    """Add every command to FreeCADGui; returns their names for toolbar and menu."""
    names = []
    for command in COMMANDS:
        name = "GeomSpline_" + command.name
        FreeCADGui.addCommand(name, command)
        names.append(name)
    return names
