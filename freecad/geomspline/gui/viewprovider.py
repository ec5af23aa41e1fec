"""View provider of the features: icon, double-click or Edit opens the task panel
(``panel``), and the curvature comb of planar features (a view option, and beside the
comb of the unchanged source while the panel is open).  GUI only, like ``panel``."""

import FreeCADGui
from PySide import QtCore

from .. import icon_path
from ..objects.base import set_view_provider
from .panel import TaskPanel, task_view_busy

__all__ = ["ViewProvider"]


PLANAR = ("BiarcSpline", "FairedSpline", "ArcApproximation")   # features with a curvature comb option
EDITING_COMB_SEGMENTS = 4000   # above, the open panel draws no combs (the view option still does)
_COMB_PROPERTIES = (
    ("App::PropertyBool", "CurvatureComb", "Show the curvature comb of the curve (teeth of length "
     "curvature x scale, and the envelope of their tips)", False),
    ("App::PropertyBool", "CombScaleAutomatic", "Tooth length picked so that the longest tooth is a fifth of "
     "the curve's size; off: CombScale", True),
    ("App::PropertyFloat", "CombScale", "Tooth length per unit curvature (mm^2)", 10.0),
    ("App::PropertyInteger", "CombDensity", "Teeth per segment of the curve", 8),
)


def _source_spline(xy, placement, closed):
    """Wire of the biarc spline through the feature's source points as they are (6.1)."""
    from geomspline.biarc import biarc_interpolate

    from ..shapes import arc_spline_wire
    return arc_spline_wire(biarc_interpolate(xy, closed=closed).segments(max_sweep=None), placement)


def _samples(shape, density):
    """``CombSamples`` of ``shape`` (None for a shape without edges)."""
    from ..shapes import comb_samples
    try:
        return comb_samples(shape, density)
    except ValueError:
        return None


class _CombNode:
    """Coin lines of a curvature comb under a view provider's root node."""

    def __init__(self, root, rgb):
        from pivy import coin
        self.switch = coin.SoSwitch()
        sep = coin.SoSeparator()
        colour = coin.SoBaseColor()
        colour.rgb.setValue(*rgb)
        self.points = coin.SoCoordinate3()
        self.lines = coin.SoIndexedLineSet()
        for node in (colour, self.points, self.lines):
            sep.addChild(node)
        self.switch.addChild(sep)
        root.addChild(self.switch)

    def draw(self, sampled, scale, cap=None):
        """Draw the comb of ``CombSamples`` (None: hide), teeth at most ``cap`` long;
        returns (scale used, longest tooth), (0, 0) if none."""
        import numpy as np

        from ..shapes import comb_lines
        points, index, used, longest = [], [], 0.0, 0.0
        if sampled is not None:
            teeth, envelope, k_max, used = comb_lines(sampled, scale, cap)
            longest = k_max * used if cap is None else min(k_max * used, cap)
            pairs = np.concatenate([teeth, envelope])
            points = pairs.reshape(-1, 3).tolist()
            index = np.c_[2 * np.arange(len(pairs)), 2 * np.arange(len(pairs)) + 1,
                          np.full(len(pairs), -1)].ravel().tolist()
        self.points.point.setValues(0, len(points), points)
        self.points.point.setNum(len(points))
        self.lines.coordIndex.setValues(0, len(index), index)
        self.lines.coordIndex.setNum(len(index))
        self.switch.whichChild = 0 if points else -1
        return used, longest

    def extent(self):
        """Diagonal of the bounding box of the points drawn (0 when hidden)."""
        n = self.size()[0]
        if not n:
            return 0.0
        import numpy as np
        pts = np.array([tuple(self.points.point[i]) for i in range(n)])
        return float(np.linalg.norm(np.ptp(pts, axis=0)))

    def size(self):
        if self.switch.whichChild.getValue() < 0:
            return 0, 0
        return self.points.point.getNum(), list(self.lines.coordIndex.getValues()).count(-1)


class ViewProvider:
    """Icon from ``icons/``; double-click or Edit opens the task panel; planar features
    draw their curvature comb when ``CurvatureComb`` is on."""

    def __init__(self, vobj, icon):
        self.icon = icon
        vobj.Proxy = self          # (calls attach)
        comb = icon == "CurvaturePlot"
        vobj.LineColor = (0.85, 0.28, 0.06) if comb else (0.12, 0.44, 0.82)
        vobj.LineWidth = 1.0 if comb else 2.5
        vobj.ShapeColor = (0.65, 0.78, 0.94)

    def attach(self, vobj):
        self.Object = vobj.Object
        self.comb = None
        self.editing = False
        if self.icon not in PLANAR:
            return
        zero = "CombScale" in vobj.PropertiesList and "CombScaleAutomatic" not in vobj.PropertiesList
        for kind, name, doc, default in _COMB_PROPERTIES:
            if name not in vobj.PropertiesList:     # also for documents saved before the option
                vobj.addProperty(kind, name, "Curvature comb", doc)
                setattr(vobj, name, default)
        if zero:        # saved when CombScale 0 meant "automatic"
            vobj.CombScaleAutomatic = vobj.CombScale <= 0
            if vobj.CombScale <= 0:
                vobj.CombScale = 10.0
        vobj.setEditorMode("CombScale", 1 if vobj.CombScaleAutomatic else 0)
        from pivy import coin  # noqa: F401  (before RootNode: FreeCAD hands out SWIG nodes once pivy is loaded)
        self.comb = _CombNode(vobj.RootNode, (0.85, 0.28, 0.06))
        self.source_comb = _CombNode(vobj.RootNode, (0.45, 0.45, 0.45))
        self.draw_comb(vobj)

    def draw_comb(self, vobj):
        """Rebuild the comb from the shape: shown when ``CurvatureComb`` is on or the task
        panel is open (then beside the comb of the biarc spline through the unchanged
        source points, at the same scale), hidden with the object or when it is broken."""
        if self.comb is None:
            return
        obj = vobj.Object
        visible = vobj.Visibility and not obj.Shape.isNull() and "Invalid" not in obj.State
        density, scale = max(1, vobj.CombDensity), 0.0 if vobj.CombScaleAutomatic else max(vobj.CombScale, 1e-12)
        # the combs the open panel adds are left out for large curves (seconds of OCC work)
        small = max(obj.SegmentCount, 2 * getattr(obj, "PointCount", 0)) <= EDITING_COMB_SEGMENTS
        shown = visible and (vobj.CurvatureComb or (self.editing and small))
        scale, longest = self.comb.draw(_samples(obj.Shape, density) if shown else None, scale)
        source = self._source_samples(obj, density) if shown and self.editing and scale and small else None
        # at the result's scale; the teeth of a rough source (noise: curvature spikes 100x the
        # part) capped at the result's longest tooth, so that the comb shows where, not how much
        cap = (longest or 0.2 * obj.Shape.BoundBox.DiagonalLength) if source is not None else None
        self.source_comb.draw(source, scale, cap=cap)

    def _source_samples(self, obj, density):
        """``CombSamples`` of the biarc spline through the source points (None when there is
        none), kept while the points stay the same: a preview changes the result, not
        the source, and building and sampling the source's spline was most of a
        preview's drawing (0.25 s at 400 points)."""
        from ..objects.planar import planar_points
        try:
            xy, placement = planar_points(obj)
            key = (xy.tobytes(), bool(obj.Closed), density, tuple(placement.toMatrix().A))
            if getattr(self, "_source_key", None) != key:
                self._source = _samples(_source_spline(xy, placement, obj.Closed), density)
                self._source_key = key
            return self._source
        except ValueError:
            return None

    def comb_size(self):
        """(points, teeth and envelope lines) drawn by the comb: (0, 0) when it is off."""
        return self.comb.size() if self.comb is not None else (0, 0)

    def set_editing(self, on):
        """The task panel is open (both combs shown) or closed."""
        self.editing = on
        if self.comb is not None:
            self.draw_comb(self.Object.ViewObject)

    def updateData(self, obj, prop):
        if prop == "Shape" and getattr(self, "comb", None) is not None:
            self.draw_comb(obj.ViewObject)

    def onChanged(self, vobj, prop):  # noqa: D102
        if prop in ("CurvatureComb", "CombScale", "CombScaleAutomatic", "CombDensity", "Visibility") \
                and getattr(self, "comb", None):
            if prop == "CombScaleAutomatic":
                vobj.setEditorMode("CombScale", 1 if vobj.CombScaleAutomatic else 0)
            self.draw_comb(vobj)

    def getIcon(self):
        return icon_path(self.icon)

    def setEdit(self, vobj, mode=0):
        if mode != 0:
            return None
        self.panel = TaskPanel(vobj.Object, new=self.__dict__.pop("creating", False))
        FreeCADGui.Control.showDialog(self.panel)
        self.panel.sync_ok()    # the OK button exists now
        return True

    def unsetEdit(self, vobj, mode=0):
        if mode != 0:
            return None
        panel, self.panel = getattr(self, "panel", None), None
        if panel is not None and panel.alive():
            panel.leave()          # (a no-op after OK or Cancel)
            FreeCADGui.Control.closeDialog()
        elif panel is not None:    # the dialog is gone already: finish once FreeCAD is done closing it
            QtCore.QTimer.singleShot(0, panel.dialog_gone)
        return True

    def doubleClicked(self, vobj):
        if task_view_busy(vobj.Object.Label):
            return True
        FreeCADGui.ActiveDocument.setEdit(vobj.Object.Name, 0)
        return True

    def dumps(self):
        return self.icon   # (the open panel is not saved)

    def loads(self, state):
        self.icon = state

    __getstate__ = dumps
    __setstate__ = loads


set_view_provider(ViewProvider)   # for features restored from documents saved by freecadcmd
