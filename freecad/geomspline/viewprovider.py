"""GUI side of the features: view provider (icon, double-click to edit) and task panel.

The task panel is built from the feature's own property table, so every feature
gets a panel with its parameters, each with the property's documentation as
tooltip.  Qt comes from FreeCAD's ``PySide`` shim (PySide2 on 0.20, PySide6 on 1.x).
"""

import FreeCADGui
from PySide import QtGui

from . import icon_path

__all__ = ["ViewProvider", "TaskPanel"]


class ViewProvider:
    """Icon from ``icons/``; double-click or Edit opens the task panel."""

    def __init__(self, vobj, icon):
        self.icon = icon
        vobj.Proxy = self
        comb = icon == "CurvaturePlot"
        vobj.LineColor = (0.85, 0.28, 0.06) if comb else (0.12, 0.44, 0.82)
        vobj.LineWidth = 1.0 if comb else 2.5
        vobj.ShapeColor = (0.65, 0.78, 0.94)

    def attach(self, vobj):
        self.Object = vobj.Object

    def getIcon(self):
        return icon_path(self.icon)

    def setEdit(self, vobj, mode=0):
        if mode != 0:
            return None
        FreeCADGui.Control.showDialog(TaskPanel(vobj.Object))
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
        return self.icon

    def loads(self, state):
        self.icon = state

    __getstate__ = dumps
    __setstate__ = loads


def _editor(obj, name):
    """(widget, read function) for one property."""
    kind = obj.getTypeIdOfProperty(name)
    value = getattr(obj, name)
    if kind == "App::PropertyBool":
        w = QtGui.QCheckBox()
        w.setChecked(bool(value))
        return w, w.isChecked
    if kind == "App::PropertyInteger":
        w = QtGui.QSpinBox()
        w.setRange(-10**6, 10**6)
        w.setValue(int(value))
        return w, w.value
    if kind == "App::PropertyEnumeration":
        w = QtGui.QComboBox()
        w.addItems(obj.getEnumerationsOfProperty(name))
        w.setCurrentIndex(w.findText(value))
        return w, w.currentText
    if kind == "App::PropertyString":
        w = QtGui.QLineEdit(value)
        return w, w.text
    w = QtGui.QDoubleSpinBox()   # PropertyFloat, PropertyLength
    w.setDecimals(6)
    w.setRange(-1e9, 1e9)
    w.setValue(float(getattr(value, "Value", value)))
    return w, w.value


class TaskPanel:
    """Edit a feature's parameters; OK writes them and recomputes, Cancel leaves them."""

    def __init__(self, obj):
        self.obj = obj
        self.form = QtGui.QWidget()
        self.form.setWindowTitle(obj.Label)
        self.form.setWindowIcon(QtGui.QIcon(icon_path(obj.Proxy.ICON)))
        layout = QtGui.QFormLayout(self.form)
        self.editors = {}
        for name in obj.Proxy.editable(obj):
            widget, read = _editor(obj, name)
            widget.setToolTip(obj.getDocumentationOfProperty(name))
            layout.addRow(name, widget)
            self.editors[name] = (widget, read)

    def values(self):
        return {name: read() for name, (_, read) in self.editors.items()}

    def accept(self):
        for name, value in self.values().items():
            if value != getattr(getattr(self.obj, name), "Value", getattr(self.obj, name)):
                setattr(self.obj, name, value)
        self.obj.Document.recompute()
        FreeCADGui.ActiveDocument.resetEdit()
        return True

    def reject(self):
        FreeCADGui.ActiveDocument.resetEdit()
        return True

    def getStandardButtons(self):
        return QtGui.QDialogButtonBox.Ok | QtGui.QDialogButtonBox.Cancel

