"""Run by ``xvfb-run freecad`` from tests/test_freecad.py with the workbench installed in a
scratch HOME: activate the workbench, check every command and its icon, run each on a
prepared selection, edit through a task panel, save a screenshot; write the findings as
JSON to $GEOMSPLINE_FC_OUT, close the documents (FreeCAD 1.0 crashes in teardown with one
open) and quit FreeCAD (always, so the test never hangs)."""

import json
import math
import os
import time
import traceback

import FreeCAD as App
import FreeCADGui as Gui
import Part
import Points
from PySide import QtCore, QtGui

V = App.Vector
OUT = os.environ["GEOMSPLINE_FC_OUT"]
result = {}


def icon_pixels(path):
    """Opaque pixels of the icon rendered at 32x32 (0 if Qt cannot draw it)."""
    image = QtGui.QIcon(path).pixmap(32, 32).toImage()
    return sum(QtGui.QColor.fromRgba(image.pixel(x, y)).alpha() > 0
               for x in range(image.width()) for y in range(image.height()))


def prepare(doc):
    sk = doc.addObject("Sketcher::SketchObject", "Sketch")
    corners = [(0, 0), (12, 4), (22, 12), (34, 10), (44, 2)]
    for a, b in zip(corners, corners[1:]):
        sk.addGeometry(Part.LineSegment(V(*a, 0), V(*b, 0)))
    cloud = doc.addObject("Points::Feature", "Ellipse")
    kernel = Points.Points()
    kernel.addPoints([V(40 * math.cos(t), 15 * math.sin(t), 0) for t in [i * math.pi / 80 for i in range(41)]])
    cloud.Points = kernel
    terrain = doc.addObject("Points::Feature", "Terrain")
    kernel = Points.Points()
    kernel.addPoints([V(x, y, 3 * math.sin(x / 6) * math.cos(y / 9)) for x in range(0, 31, 5) for y in range(-20, 1, 4)])
    terrain.Points = kernel
    lines = []
    for name, (p, q) in (("Line1", ((0, 30, 0), (10, 30, 0))), ("Line2", ((25, 40, 6), (25, 50, 6)))):
        line = doc.addObject("Part::Line", name)
        line.X1, line.Y1, line.Z1 = p
        line.X2, line.Y2, line.Z2 = q
        lines.append(line)
    doc.recompute()
    return sk, cloud, terrain, lines


def run_command(doc, name, selection):
    Gui.Selection.clearSelection()
    for obj, sub in selection:
        Gui.Selection.addSelection(obj, sub) if sub else Gui.Selection.addSelection(obj)
    before = {o.Name for o in doc.Objects}
    Gui.runCommand(name)
    new = [o for o in doc.Objects if o.Name not in before]
    info = {"created": [o.Proxy.Type for o in new], "dialog": bool(Gui.Control.activeDialog())}
    if new:
        obj = new[0]
        info.update(state=obj.State, valid=not obj.Shape.isNull() and obj.Shape.isValid(),
                    icon=os.path.isfile(obj.ViewObject.Proxy.getIcon()))
        try:
            info["panel"] = exercise_panel(obj, obj.ViewObject.Proxy.panel)
        except Exception:
            info["panel"] = {"error": traceback.format_exc()}
    Gui.ActiveDocument.resetEdit()
    info["dialog_closed"] = not Gui.Control.activeDialog()
    return info, new


def ok_button():
    """The OK button of the open task dialog, found as a user sees it (the task view's buttons)."""
    buttons = [b.button(QtGui.QDialogButtonBox.Ok) for b in Gui.getMainWindow().findChildren(QtGui.QDialogButtonBox)]
    buttons = [b for b in buttons if b is not None]
    return buttons[0] if len(buttons) == 1 else None


def events(n=20):
    for _ in range(n):
        QtGui.QApplication.processEvents()
        time.sleep(0.005)


def exercise_panel(obj, panel):
    """Read the panel, type a length in inches, read the live result, type a bad value,
    fix it, accept; save a picture of the panel."""
    out = {"fields": list(panel.fields), "result": panel.result.text(),
           "combs": [obj.ViewObject.Proxy.comb_size(), panel.source_comb_size()]
           if hasattr(obj.ViewObject.Proxy, "comb_size") else None,
           "tooltips": all(f.widget.toolTip() for f in panel.fields.values())}
    lengths = [n for n, f in panel.fields.items() if obj.getTypeIdOfProperty(n) == "App::PropertyLength"
               and (f.auto is None or not f.auto.isChecked())]
    if lengths:
        name = lengths[0]
        field = panel.fields[name].field
        wanted = 2 * getattr(obj, name).Value
        out["ok_at_start"] = ok_button() is not None and ok_button().isEnabled()
        field.setText(f"{wanted / 25.4:.12g} in")
        out.update(name=name, wanted=wanted, scheduled=panel.timer.isActive())
        panel.preview()
        panel.wait()
        out.update(value=getattr(obj, name).Value, changed_result=panel.result.text(), state=obj.State)
        field.setText("-1 mm")
        panel.preview()
        panel.wait()
        out.update(error=panel.result.text(), red="c00000" in panel.result.styleSheet(),
                   invalid=not panel.valid, ok_disabled=ok_button() is not None and not ok_button().isEnabled(),
                   accept_refused=panel.accept() is False)
        field.setText(f"{wanted} mm")     # the quantity field is still alive
        panel.preview()
        panel.wait()
        out["valid_again"] = panel.valid
        out["ok_enabled_again"] = ok_button() is not None and ok_button().isEnabled()
    path = os.path.join(os.path.dirname(OUT), f"panel_{obj.Proxy.Type}.png")
    panel.form.adjustSize()
    panel.form.grab().save(path)
    out["picture"] = path
    out["accepted"] = panel.accept()
    out["final_state"] = obj.State
    if out["combs"] is not None:
        out["combs_after"] = [obj.ViewObject.Proxy.comb_size(), panel.source_comb_size()]
    if lengths:
        out["final_value"] = getattr(obj, lengths[0]).Value
    return out


def shape_state(obj):
    """What a preview must not change unless it is applied."""
    props = [p for p in obj.PropertiesList if obj.getGroupOfProperty(p) in ("Result", "Fairing", "Approximation")]
    return {"props": {p: str(getattr(obj, p)) for p in props}, "state": obj.State,
            "vertices": [[round(c, 12) for c in v.Point] for v in obj.Shape.Vertexes]}


def background(approx, faired):
    """Previews that go on in the background: progress shown, Stop leaves the feature as it
    was, a finished one is applied without computing again, OK while computing closes when done."""
    out = {}
    cls = type(approx.Proxy)
    compute = cls.__dict__["compute"].__func__
    calls = []

    def counting(*args, **kwargs):
        calls.append(1)
        return compute(*args, **kwargs)
    cls.compute = staticmethod(counting)
    try:
        Gui.ActiveDocument.setEdit(approx.Name, 0)
        panel = approx.ViewObject.Proxy.panel
        panel.BLOCK_S = 0.0                  # every preview goes on in the background
        before = shape_state(approx)
        panel.fields["Tolerance"].field.setText("0.2 mm")
        panel.preview()
        run = panel.run
        out["busy"] = [run is not None, not panel.busy.isHidden(), "computing" in panel.result.text(),
                       panel.stop_button.isEnabled()]
        panel.stop_button.click()
        run.thread.join(60)
        events()
        out["stopped"] = {"text": panel.result.text(), "idle": panel.run is None and panel.busy.isHidden(),
                          "unchanged": shape_state(approx) == before, "tolerance": approx.Tolerance.Value}
        panel.preview()
        out["finished"] = panel.wait()
        out["applied"] = {"tolerance": approx.Tolerance.Value, "state": approx.State, "calls": len(calls),
                          "text": panel.result.text(), "changed": shape_state(approx) != before}
        approx.touch()
        App.ActiveDocument.recompute()        # the same inputs: the kept result, no computing
        out["recompute_calls"] = len(calls)
        panel.fields["Tolerance"].field.setText("0.3 mm")
        out["deferred"] = panel.accept() is False and bool(Gui.Control.activeDialog())
        panel.wait()
        events()
        out["closed"] = {"dialog": bool(Gui.Control.activeDialog()), "tolerance": approx.Tolerance.Value,
                         "state": approx.State}
    finally:
        cls.compute = staticmethod(compute)
        if Gui.Control.activeDialog():
            Gui.ActiveDocument.resetEdit()

    # fairing reports its steps: Stop ends the library call itself; the choice box is part of the preview
    out["edit_again"] = bool(Gui.ActiveDocument.setEdit(faired.Name, 0))
    panel = faired.ViewObject.Proxy.panel
    panel.BLOCK_S = 0.0
    before = shape_state(faired)
    field = panel.fields["Iterations"]
    field.auto.setChecked(False)
    field.field.setValue(10 ** 6)
    panel.preview()
    run = panel.run
    events(40)
    panel.stop()
    run.thread.join(60)
    events()
    out["fair_stop"] = {"ended": not run.thread.is_alive(), "step": list(run.step or (0, 0)),
                        "unchanged": shape_state(faired) == before, "automatic": faired.IterationsAutomatic}
    field.field.setValue(4)
    panel.preview()
    panel.wait()
    out["fair_plain"] = {"automatic": faired.IterationsAutomatic, "iterations": faired.Iterations,
                         "state": faired.State, "changed": shape_state(faired) != before}
    panel.reject()
    events()
    out["fair_cancel"] = {"automatic": faired.IterationsAutomatic, "same": shape_state(faired)["vertices"]
                          == before["vertices"], "dialog": bool(Gui.Control.activeDialog())}
    return out


def main():
    result["listed"] = "GeomSplineWorkbench" in Gui.listWorkbenches()
    Gui.activateWorkbench("GeomSplineWorkbench")
    result["active"] = Gui.activeWorkbench().name()
    names = sorted(c for c in Gui.listCommands() if c.startswith("GeomSpline_"))
    result["commands"] = {}
    for name in names:
        info = Gui.Command.get(name).getInfo()
        result["commands"][name] = {"pixmap": info["pixmap"], "tooltip": info["toolTip"],
                                    "icon_pixels": icon_pixels(info["pixmap"])}
    bars = [b for b in Gui.getMainWindow().findChildren(QtGui.QToolBar) if b.windowTitle() == "GeomSpline"]
    result["toolbar"] = [[a.text(), not a.icon().isNull()] for b in bars for a in b.actions() if a.text()]

    doc = App.newDocument("GuiTest")
    sk, cloud, terrain, (l1, l2) = prepare(doc)
    runs = {}
    plan = [("GeomSpline_BiarcSpline", [(sk, "")]), ("GeomSpline_FairedSpline", [(sk, "")]),
            ("GeomSpline_ArcApproximation", [(cloud, "")]), ("GeomSpline_HelixSpline", []),
            ("GeomSpline_DoubleHelix", [(l1, "Edge1"), (l2, "Edge1")]),
            ("GeomSpline_ScatteredSurface", [(terrain, "")])]
    created = {}
    for name, selection in plan:
        runs[name], created[name] = run_command(doc, name, selection)
    runs["GeomSpline_CurvaturePlot"], _ = run_command(
        doc, "GeomSpline_CurvaturePlot", [(created["GeomSpline_BiarcSpline"][0], "")])
    result["runs"] = runs
    result["background"] = background(created["GeomSpline_ArcApproximation"][0], created["GeomSpline_FairedSpline"][0])

    from freecad.geomspline.viewprovider import TaskPanel
    helix = created["GeomSpline_HelixSpline"][0]
    Gui.ActiveDocument.setEdit(helix.Name, 0)
    panel = TaskPanel(helix)
    panel.editors["Segments"][0].setValue(5)
    panel.editors["Torsion"][0].setText("0.1")
    fields = sorted(panel.editors)
    panel.accept()
    result["panel"] = {"segments": helix.Segments, "built": helix.SegmentCount, "torsion": helix.Torsion,
                       "state": helix.State, "fields": fields}

    # the curvature comb as a view option of a planar feature
    faired = created["GeomSpline_FairedSpline"][0]
    vp = faired.ViewObject.Proxy
    comb = {"off": vp.comb_size(), "edges": len(faired.Shape.Edges)}
    faired.ViewObject.CurvatureComb = True
    comb["on"] = vp.comb_size()
    faired.ViewObject.CombDensity = 4
    comb["sparser"] = vp.comb_size()
    faired.ViewObject.Visibility = False
    comb["hidden"] = vp.comb_size()
    faired.ViewObject.Visibility = True
    comb["properties"] = [p for p in ("CurvatureComb", "CombScale", "CombDensity")
                          if p in faired.ViewObject.PropertiesList]
    comb["none_on_3d"] = "CurvatureComb" not in created["GeomSpline_HelixSpline"][0].ViewObject.PropertiesList
    result["comb_view"] = comb

    # a document saved by freecadcmd (and by geomspline 0.1): view providers attached on restore
    import shutil
    path = os.path.join(os.path.dirname(OUT), "headless_saved.FCStd")
    shutil.copy(os.path.join(os.path.dirname(os.path.abspath(__file__)), "geomspline-0.1.FCStd"), path)
    old = App.openDocument(path)
    faired = old.getObject("FairedSpline")
    restored = {"providers": sorted(type(o.ViewObject.Proxy).__name__ for o in old.Objects
                                    if o.TypeId == "Part::FeaturePython"),
                "icon": os.path.isfile(faired.ViewObject.Proxy.getIcon()),
                "comb_property": "CurvatureComb" in faired.ViewObject.PropertiesList}
    Gui.ActiveDocument = Gui.getDocument(old.Name)
    Gui.getDocument(old.Name).setEdit(faired.Name, 0)
    restored["panel"] = sorted(faired.ViewObject.Proxy.panel.fields)
    Gui.getDocument(old.Name).resetEdit()
    result["restored"] = restored
    App.closeDocument(old.Name)
    App.setActiveDocument(doc.Name)
    Gui.ActiveDocument = Gui.getDocument(doc.Name)

    for obj in (sk, cloud, l1, l2):
        obj.ViewObject.Visibility = True
    view = Gui.ActiveDocument.ActiveView
    view.viewIsometric()
    view.fitAll()
    path = os.path.join(os.path.dirname(OUT), "geomspline_gui.png")
    view.saveImage(path, 480, 360, "White")
    result["screenshot"] = path


try:
    main()
except Exception:
    result["error"] = traceback.format_exc()
finally:
    with open(OUT, "w") as f:
        json.dump(result, f)
    for name in list(App.listDocuments()):
        App.closeDocument(name)
    app = QtGui.QApplication.instance()
    app.quit()                              # 0.20 and 1.0 run this script inside the event loop,
    QtCore.QTimer.singleShot(0, app.quit)   # 1.1 before it starts
