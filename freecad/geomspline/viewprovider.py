"""GUI side of the features: view provider (icon, double-click to edit) and task panel.

The task panel is built from the feature's own property table: every parameter with
the property's documentation as tooltip, lengths in FreeCAD's quantity field (any unit,
shown in the user's unit schema), "automatic" / "no limit" as a check box instead of a
magic 0, ranges from ``geomspline.options``.  Each change recomputes the feature after a
short pause and shows the result in words (``summary()``); an error shows in red and OK
refuses to close the panel.  Cancel undoes the edits.  Qt comes from FreeCAD's ``PySide`` shim
(PySide2 on 0.20 and 1.0, PySide6 on 1.1).
"""

import FreeCAD
import FreeCADGui
from PySide import QtCore, QtGui

from . import icon_path

__all__ = ["ViewProvider", "TaskPanel"]


PLANAR = ("BiarcSpline", "FairedSpline", "ArcApproximation")   # features with a curvature comb option
_COMB_PROPERTIES = (
    ("App::PropertyBool", "CurvatureComb", "Show the curvature comb of the curve (teeth of length "
     "curvature x scale, and the envelope of their tips)", False),
    ("App::PropertyFloat", "CombScale", "Tooth length per unit curvature (mm^2); 0: the longest tooth is "
     "a fifth of the curve's size", 0.0),
    ("App::PropertyInteger", "CombDensity", "Teeth per segment of the curve", 8),
)


def _source_spline(obj):
    """Wire of the biarc spline through the feature's source points as they are (6.1)."""
    from geomspline.biarc import biarc_interpolate

    from .features import _planar
    from .shapes import arc_spline_wire
    xy, placement = _planar(obj)
    return arc_spline_wire(biarc_interpolate(xy, closed=obj.Closed), placement)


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

    def draw(self, shape, density, scale):
        """Draw the comb of ``shape`` (None: hide); returns the scale used (0 if none)."""
        from .shapes import curvature_comb
        points, index, used = [], [], 0.0
        if shape is not None:
            try:
                comb, k_max = curvature_comb(shape, density, scale)
            except ValueError:
                comb, k_max = None, 0.0
            if comb is not None:
                used = scale if scale > 0 else (0.2 * shape.BoundBox.DiagonalLength / k_max if k_max > 0 else 1.0)
                for edge in comb.Edges:
                    start = len(points)
                    points += [(v.x, v.y, v.z) for v in edge.discretize(2)]
                    index += list(range(start, len(points))) + [-1]
        self.points.point.setValues(0, len(points), points)
        self.points.point.setNum(len(points))
        self.lines.coordIndex.setValues(0, len(index), index)
        self.lines.coordIndex.setNum(len(index))
        self.switch.whichChild = 0 if points else -1
        return used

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
        for kind, name, doc, default in _COMB_PROPERTIES:
            if name not in vobj.PropertiesList:     # also for documents saved before the option
                vobj.addProperty(kind, name, "Curvature comb", doc)
                setattr(vobj, name, default)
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
        density, scale = max(1, vobj.CombDensity), vobj.CombScale
        shown = visible and (vobj.CurvatureComb or self.editing)
        scale = self.comb.draw(obj.Shape if shown else None, density, scale)
        source = None
        if shown and self.editing and scale:
            try:
                source = _source_spline(obj)
            except ValueError:
                source = None
        self.source_comb.draw(source, density, scale)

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
        if prop in ("CurvatureComb", "CombScale", "CombDensity", "Visibility") and getattr(self, "comb", None):
            self.draw_comb(vobj)

    def getIcon(self):
        return icon_path(self.icon)

    def setEdit(self, vobj, mode=0):
        if mode != 0:
            return None
        self.panel = TaskPanel(vobj.Object)
        FreeCADGui.Control.showDialog(self.panel)
        return True

    def unsetEdit(self, vobj, mode=0):
        if mode != 0:
            return None
        FreeCADGui.Control.closeDialog()
        return True

    def doubleClicked(self, vobj):
        FreeCADGui.ActiveDocument.setEdit(vobj.Object.Name, 0)
        return True

    def dumps(self):
        return self.icon   # (the open panel is not saved)

    def loads(self, state):
        self.icon = state

    __getstate__ = dumps
    __setstate__ = loads


_LOADERS = []


def _loader():
    """FreeCAD's widget factory, kept alive: the widgets it makes die with it."""
    if not _LOADERS:
        _LOADERS.append(FreeCADGui.UiLoader())
    return _LOADERS[0]


_AUTO = {"int": "automatic", "length": "no limit"}   # what None means, by option kind
_LENGTH = FreeCAD.Units.Quantity(1, "mm").Unit


class _Field:
    """One parameter's editor: ``widget`` (in the form), ``read()`` -> value or ValueError,
    ``changed`` signals to watch."""

    def __init__(self, obj, name, opt, parent):
        kind = obj.getTypeIdOfProperty(name)
        value = getattr(obj, name)
        self.name, self.opt, self.auto = name, opt, None
        low = getattr(opt, "low", None)
        high = getattr(opt, "high", None)
        if kind == "App::PropertyBool":
            w = QtGui.QCheckBox()
            w.setChecked(bool(value))
            self.read, self.changed = w.isChecked, [w.toggled]
        elif kind == "App::PropertyInteger":
            w = QtGui.QSpinBox()
            w.setRange(int(low) if low is not None else -10**6, int(high) if high is not None else 10**6)
            w.setValue(int(value))
            self.read, self.changed = w.value, [w.valueChanged]
        elif kind == "App::PropertyEnumeration":
            w = QtGui.QComboBox()
            w.addItems(obj.getEnumerationsOfProperty(name))
            w.setCurrentIndex(w.findText(value))
            self.read, self.changed = w.currentText, [w.currentIndexChanged]
        elif kind == "App::PropertyString":
            w = QtGui.QLineEdit(value)
            self.read, self.changed = w.text, [w.textChanged]
        elif kind in ("App::PropertyLength", "App::PropertyDistance"):
            w = _loader().createWidget("Gui::InputField", parent)   # keeps full precision
            w.setProperty("unit", "mm")
            w.setProperty("quantity", FreeCAD.Units.Quantity(value.Value, "mm"))
            self.read, self.changed = lambda: self._length(w.text()), [w.textChanged]
        elif kind == "App::PropertyAngle":
            w = _loader().createWidget("Gui::InputField", parent)
            w.setProperty("unit", "deg")
            w.setProperty("quantity", FreeCAD.Units.Quantity(value.Value, "deg"))
            self.read, self.changed = lambda: self._angle(w.text()), [w.textChanged]
        else:                                   # App::PropertyFloat
            w = QtGui.QDoubleSpinBox()
            w.setDecimals(6)
            w.setRange(low if low is not None else -1e9, high if high is not None else 1e9)
            w.setSingleStep(0.1 if high is None or high - (low or 0) > 1 else 0.05)
            w.setValue(float(value))
            self.read, self.changed = w.value, [w.valueChanged]
        self.field = w
        self.widget = w
        if opt is not None and opt.initial is None and opt.kind in _AUTO:
            box = QtGui.QCheckBox(_AUTO[opt.kind])
            box.setChecked(not getattr(value, "Value", value))
            w.setEnabled(not box.isChecked())
            box.toggled.connect(lambda on: w.setEnabled(not on))
            self.auto = box
            row = QtGui.QWidget()
            layout = QtGui.QHBoxLayout(row)
            layout.setContentsMargins(0, 0, 0, 0)
            layout.addWidget(w, 1)
            layout.addWidget(box)
            self.widget = row
            self.changed.append(box.toggled)
        tip = obj.getDocumentationOfProperty(name)
        for x in {w, self.widget}:
            x.setToolTip(tip)

    def _length(self, text):
        try:
            q = FreeCAD.Units.Quantity(text)
        except Exception:
            raise ValueError(f"{self.name}: {text!r} is not a length") from None
        if q.Unit != _LENGTH and q.Unit != FreeCAD.Units.Quantity(1).Unit:
            raise ValueError(f"{self.name}: {text!r} is not a length")
        return q.getValueAs("mm").Value if q.Unit == _LENGTH else q.Value

    def _angle(self, text):
        try:
            q = FreeCAD.Units.Quantity(text)
        except Exception:
            raise ValueError(f"{self.name}: {text!r} is not an angle") from None
        degree = FreeCAD.Units.Quantity(1, "deg").Unit
        if q.Unit != degree and q.Unit != FreeCAD.Units.Quantity(1).Unit:
            raise ValueError(f"{self.name}: {text!r} is not an angle")
        return q.getValueAs("deg").Value if q.Unit == degree else q.Value

    def value(self):
        """The property value to write; ValueError (one line) when out of range."""
        if self.auto is not None and self.auto.isChecked():
            return 0
        v = self.read()
        if self.opt is not None and self.opt.kind not in ("bool", "choice"):
            self.opt.check(v)
        return v


class TaskPanel:
    """Edit a feature's parameters with a live result; OK keeps the edits, Cancel undoes them."""

    DELAY_MS = 400   # recompute this long after the last change

    def __init__(self, obj):
        self.obj = obj
        self.doc = obj.Document
        self.doc.openTransaction(f"Edit {obj.Label}")
        self.form = QtGui.QWidget()
        self.form.setWindowTitle(obj.Label)
        self.form.setMinimumWidth(320)
        self.form.setWindowIcon(QtGui.QIcon(icon_path(obj.Proxy.ICON)))
        layout = QtGui.QFormLayout(self.form)
        self.fields, self.editors = {}, {}
        for name in obj.Proxy.editable(obj):
            field = _Field(obj, name, type(obj.Proxy).option_of(name), self.form)
            layout.addRow(name, field.widget)
            self.fields[name] = field
            self.editors[name] = (field.field, field.read)
            for signal in field.changed:
                signal.connect(self.schedule)
        self.result = QtGui.QLabel()
        self.result.setWordWrap(True)
        layout.addRow(self.result)
        self.timer = QtCore.QTimer()
        self.timer.setSingleShot(True)
        self.timer.setInterval(self.DELAY_MS)
        self.timer.timeout.connect(self.preview)
        self.valid = True
        self.show_result()
        self._editing(True)

    def _editing(self, on):
        proxy = getattr(getattr(self.obj, "ViewObject", None), "Proxy", None)
        if hasattr(proxy, "set_editing"):
            proxy.set_editing(on)

    def source_comb_size(self):
        """(points, lines) of the source's comb drawn while the panel is open."""
        proxy = self.obj.ViewObject.Proxy
        return proxy.source_comb.size() if getattr(proxy, "comb", None) is not None else (0, 0)

    def values(self):
        """{name: value} of every field; ValueError for the first one out of range."""
        return {name: field.value() for name, field in self.fields.items()}

    def schedule(self, *args):
        self.timer.start()

    def _write(self, values):
        for name, value in values.items():
            old = getattr(self.obj, name)
            if value != getattr(old, "Value", old):
                setattr(self.obj, name, value)

    def preview(self):
        """Write the fields into the feature, recompute it and show the result."""
        self.timer.stop()
        try:
            values = self.values()
        except ValueError as exc:
            return self.show_error(str(exc))
        self._write(values)
        self.doc.recompute()
        self.show_result()

    def show_result(self):
        if "Invalid" in self.obj.State:
            return self.show_error(self.obj.getStatusString())
        self.result.setStyleSheet("")
        self.result.setText(self.obj.Proxy.summary(self.obj))
        self._set_valid(True)

    def show_error(self, text):
        self.result.setStyleSheet("color: #c00000")
        self.result.setText(text.splitlines()[0] if text else "error")
        self._set_valid(False)

    def _set_valid(self, valid):
        # (walking up from the form to the dialog's OK button destroys FreeCAD's quantity
        # fields in PySide2, so OK stays enabled and accept() refuses instead)
        self.valid = valid

    def accept(self):
        self.preview()
        if not self.valid:
            return False   # stays open with the error shown
        self.doc.commitTransaction()
        self._editing(False)
        FreeCADGui.ActiveDocument.resetEdit()
        return True

    def reject(self):
        self.timer.stop()
        self.doc.abortTransaction()
        self.doc.recompute()
        self._editing(False)
        FreeCADGui.ActiveDocument.resetEdit()
        return True

    def getStandardButtons(self):
        return QtGui.QDialogButtonBox.Ok | QtGui.QDialogButtonBox.Cancel
