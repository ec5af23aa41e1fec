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


def ok_button(which=QtGui.QDialogButtonBox.Ok):
    """The OK (or ``which``) button of the open task dialog, found as a user sees it (the task view's buttons)."""
    buttons = [b.button(which) for b in Gui.getMainWindow().findChildren(QtGui.QDialogButtonBox)]
    buttons = [b for b in buttons if b is not None]
    return buttons[0] if len(buttons) == 1 else None


def report_view():
    """The text of FreeCAD's report view (Python errors of slots and callbacks go there)."""
    views = [w for w in Gui.getMainWindow().findChildren(QtGui.QTextEdit)
             if w.metaObject().className() == "Gui::DockWnd::ReportOutput" or w.objectName() == "Report view"]
    return views[0].toPlainText() if views else None


def cut_off(panel):
    """The panel's widgets not shown whole in the task view: the form wider than the part
    of it in view, a widget beyond that part, a text label or button narrower than its
    text, a wrapped label shorter than its lines."""
    form = panel.form
    form.layout().activate()      # (rows just shown or hidden)
    view = form.visibleRegion().boundingRect()
    bad = [["form", form.width(), view.width()]] if form.width() > view.width() else []
    for w in form.findChildren(QtGui.QWidget):
        if not w.isVisible():
            continue
        text = w.text() if isinstance(w, (QtGui.QLabel, QtGui.QAbstractButton)) else ""
        name = f"{w.metaObject().className()} {text}"
        left = w.mapTo(form, QtCore.QPoint(0, 0)).x()
        if left + w.width() > view.right() + 1:
            bad.append(["beyond", name[:50], left + w.width(), view.right() + 1])
        if isinstance(w, QtGui.QLabel) and w.wordWrap():
            if w.height() < w.heightForWidth(w.width()):
                bad.append(["short", name[:50], w.height(), w.heightForWidth(w.width())])
        elif isinstance(w, (QtGui.QLabel, QtGui.QAbstractButton)) and w.text() and w.width() < w.sizeHint().width():
            bad.append(["narrow", name[:50], w.width(), w.sizeHint().width()])
    return bad


def events(n=20):
    for _ in range(n):
        QtGui.QApplication.processEvents()
        time.sleep(0.005)


def exercise_panel(obj, panel):
    """Read the panel, type a length in inches, read the live result, type a bad value,
    fix it, accept; save a picture of the task view showing the panel."""
    events()
    out = {"fields": list(panel.fields), "result": panel.result.text(), "cut_off": cut_off(panel),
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
    dock = panel.form
    while dock.parentWidget() is not None and not isinstance(dock, QtGui.QDockWidget):
        dock = dock.parentWidget()
    dock.grab().save(path)        # the task view as the user sees it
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
        events()
        panel = approx.ViewObject.Proxy.panel
        panel.BLOCK_S = 0.0                  # every preview goes on in the background
        before = shape_state(approx)
        panel.fields["Tolerance"].field.setText("0.2 mm")
        panel.preview()
        run = panel.run
        out["busy"] = [run is not None, not panel.busy.isHidden(), "computing" in panel.result.text(),
                       panel.stop_button.isEnabled()]
        out["busy_cut_off"] = cut_off(panel)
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


def names(doc):
    return sorted(o.Name for o in doc.Objects)


def lifecycle(doc, sk, approx, other):
    """Cancel of a feature a command just made, the dialog closed without OK or Cancel,
    another command while a panel waits for its result after OK: the document as the user
    left it (the fixture fails on any traceback in the report view or the log)."""
    out = {}
    cancel = QtGui.QDialogButtonBox.Cancel
    for case, command, selection in (("helix", "GeomSpline_HelixSpline", []),
                                     ("biarc", "GeomSpline_BiarcSpline", [(sk, "")]),
                                     ("invalid", "GeomSpline_BiarcSpline", [(sk, "Vertex1")])):
        before = names(doc)
        Gui.Selection.clearSelection()
        for obj, sub in selection:
            Gui.Selection.addSelection(obj, sub) if sub else Gui.Selection.addSelection(obj)
        Gui.runCommand(command)
        made = [n for n in names(doc) if n not in before]
        opened = bool(Gui.Control.activeDialog()) and ok_button(cancel) is not None
        invalid = bool(made) and "Invalid" in doc.getObject(made[0]).State
        ok_button(cancel).click()
        events()
        out["cancel_" + case] = {"made": len(made), "opened": opened, "invalid": invalid,
                                 "closed": not Gui.Control.activeDialog(), "removed": names(doc) == before}
    for case, close in (("close_dialog", Gui.Control.closeDialog), ("reset_edit", Gui.ActiveDocument.resetEdit)):
        before = names(doc)
        Gui.Selection.clearSelection()
        Gui.runCommand("GeomSpline_HelixSpline")
        made = len(names(doc)) - len(before)
        close()
        events()
        out[case] = {"made": made, "closed": not Gui.Control.activeDialog(), "removed": names(doc) == before,
                     "not_editing": Gui.ActiveDocument.getInEdit() is None}
    vp = approx.ViewObject.Proxy
    for case, tolerance in (("another_command", 0.4), ("closed_after_ok", 0.5)):
        Gui.ActiveDocument.setEdit(approx.Name, 0)
        panel = vp.panel
        panel.BLOCK_S = 0.0                  # the result comes in the background
        panel.fields["Tolerance"].field.setText(f"{tolerance} mm")
        waits = panel.accept() is False and panel.run is not None
        before = names(doc)
        if case == "another_command":
            Gui.Selection.clearSelection()
            Gui.runCommand("GeomSpline_HelixSpline")      # refused: the panel closes when its result is in
            other.ViewObject.Proxy.doubleClicked(other.ViewObject)     # so is editing another feature
            refused = names(doc) == before and bool(Gui.Control.activeDialog()) and vp.panel is panel
            panel.wait()
        else:
            Gui.Control.closeDialog()
            refused = None
        end = time.monotonic() + 60
        while panel.active and time.monotonic() < end:
            events(1)
        events()
        out[case] = {"waits": waits, "refused": refused, "tolerance": approx.Tolerance.Value, "state": approx.State,
                     "closed": not Gui.Control.activeDialog(), "combs": [vp.comb_size(), vp.source_comb.size()],
                     "not_editing": Gui.ActiveDocument.getInEdit() is None}
    return out


def shepard_stop(surface):
    """A surface preview that would refine for hours: Stop ends the library call, OK after
    Stop keeps the feature as it was and closes (no second run)."""
    Gui.ActiveDocument.setEdit(surface.Name, 0)
    panel = surface.ViewObject.Proxy.panel
    panel.BLOCK_S = 0.0
    before = shape_state(surface)
    method = panel.fields["Method"].field
    method.setCurrentIndex(method.findText("Shepard"))
    panel.fields["SurfaceTolerance"].field.setText("1e-7 mm")
    panel.preview()
    run = panel.run
    end = time.monotonic() + 30
    while run.step is None and not run.done and time.monotonic() < end:
        time.sleep(0.01)
    reported = run.step is not None
    panel.stop_button.click()
    run.thread.join(60)
    out = {"reported": reported, "ended": not run.thread.is_alive(), "error": run.error is not None,
           "text": panel.result.text()}
    out["accepted"] = panel.accept()
    events()
    out.update(rerun=panel.run is not None, closed=not Gui.Control.activeDialog(), method=surface.Method,
               unchanged=shape_state(surface) == before)
    return out


def noisy(doc):
    """Noisy points: the greyed automatic Noise shows the estimate, the source comb stays
    near the part, the approximation says the noise is too much for its tolerance."""
    import numpy as np
    from freecad.geomspline import make
    from geomspline.fairing import noise_level
    n = 150
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    rng = np.random.default_rng(3)
    turn, radius = rng.uniform(0, 2 * np.pi, n), 0.05 * np.sqrt(rng.uniform(0, 1, n))
    xy = np.c_[40 * np.cos(t), 15 * np.sin(t)] + radius[:, None] * np.c_[np.cos(turn), np.sin(turn)]
    cloud = doc.addObject("Points::Feature", "Noisy")
    kernel = Points.Points()
    kernel.addPoints([V(float(x), float(y), 0) for x, y in xy])
    cloud.Points = kernel
    faired = make.make_faired_spline(cloud, tolerance=0.3, closed=True)
    doc.recompute()
    Gui.ActiveDocument.setEdit(faired.Name, 0)
    panel = faired.ViewObject.Proxy.panel
    events()
    vp = faired.ViewObject.Proxy
    stored = np.array([[p.x, p.y] for p in cloud.Points.Points])      # (single precision)
    out = {"noise_field": panel.fields["Noise"].read(), "automatic": panel.fields["Noise"].auto.isChecked(),
           "estimate": noise_level(stored, closed=True), "cut_off": cut_off(panel),
           "part": faired.Shape.BoundBox.DiagonalLength, "comb": vp.comb.extent(),
           "source_comb": vp.source_comb.extent()}
    panel.reject()
    approx = make.make_arc_approximation(cloud, tolerance=0.06, closed=True)
    doc.recompute()
    Gui.ActiveDocument.setEdit(approx.Name, 0)
    panel = approx.ViewObject.Proxy.panel
    out["approx"] = {"text": panel.result.text(), "noise": approx.NoiseLevel.Value, "tolerance": approx.Tolerance.Value,
                     "state": approx.State}
    panel.reject()
    events()
    return out


def helix_panel(helix):
    """Edit the helix in its panel: segments, torsion, a let definition the curvature uses."""
    Gui.ActiveDocument.setEdit(helix.Name, 0)
    panel = helix.ViewObject.Proxy.panel
    panel.editors["Segments"][0].setValue(5)
    panel.editors["Torsion"][0].setText("0.1")
    panel.editors["Let"][0].setText("k0 = 0.2; k1 = k0/2")
    panel.editors["Curvature"][0].setText("k0 - k1*s/length")
    fields = sorted(panel.editors)
    accepted = panel.accept()
    return {"segments": helix.Segments, "built": helix.SegmentCount, "torsion": helix.Torsion,
            "state": helix.State, "fields": fields, "let": list(helix.Let), "curvature": helix.Curvature,
            "accepted": accepted, "closed": not Gui.Control.activeDialog()}


def tiny_comb(faired):
    """The comb at a scale that makes every tooth far shorter than OCC's 1e-7 mm."""
    vp = faired.ViewObject.Proxy
    before = vp.comb_size()
    faired.ViewObject.CombScaleAutomatic = False
    k_max = max(1 / e.Curve.Radius for e in faired.Shape.Edges if hasattr(e.Curve, "Radius"))
    faired.ViewObject.CombScale = 5e-8 / k_max
    out = {"before": before, "tiny": vp.comb_size(), "extent": vp.comb.extent(),
           "part": faired.Shape.BoundBox.DiagonalLength}
    faired.ViewObject.CombScaleAutomatic = True
    return out


def section(name, run, *args):
    """result[name] = run(*args), or its traceback under result["errors"][name] (the dialog
    it left open closed), so that one failure does not hide the others."""
    try:
        result[name] = run(*args)
    except Exception:
        result.setdefault("errors", {})[name] = traceback.format_exc()
        if Gui.Control.activeDialog():
            Gui.Control.closeDialog()
            events()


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
            ("GeomSpline_CompressionSpring", []),
            ("GeomSpline_DoubleHelix", [(l1, "Edge1"), (l2, "Edge1")]),
            ("GeomSpline_ScatteredSurface", [(terrain, "")])]
    created = {}
    for name, selection in plan:
        runs[name], created[name] = run_command(doc, name, selection)
    runs["GeomSpline_CurvaturePlot"], _ = run_command(
        doc, "GeomSpline_CurvaturePlot", [(created["GeomSpline_BiarcSpline"][0], "")])
    result["runs"] = runs
    result["background"] = background(created["GeomSpline_ArcApproximation"][0], created["GeomSpline_FairedSpline"][0])
    section("lifecycle", lifecycle, doc, sk, created["GeomSpline_ArcApproximation"][0],
            created["GeomSpline_HelixSpline"][0])
    section("shepard_stop", shepard_stop, created["GeomSpline_ScatteredSurface"][0])
    section("noisy", noisy, doc)
    section("double_helix", lambda double: {"text": double.Proxy.summary(double), "length": double.Shape.Length,
                                            "curvatures": list(double.Curvatures), "torsions": list(double.Torsions)},
            created["GeomSpline_DoubleHelix"][0])

    section("panel", helix_panel, created["GeomSpline_HelixSpline"][0])

    # the curvature comb as a view option of a planar feature
    faired = created["GeomSpline_FairedSpline"][0]
    vp = faired.ViewObject.Proxy
    comb = {"off": vp.comb_size(), "edges": len(faired.Shape.Edges)}
    faired.ViewObject.CurvatureComb = True
    comb["on"] = vp.comb_size()
    faired.ViewObject.CombDensity = 4
    comb["sparser"] = vp.comb_size()
    section("tiny_comb", tiny_comb, faired)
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
    App.closeDocument(old.Name)
    # saved by the GUI before the split: GuiDocument.xml names freecad.geomspline.viewprovider
    path = os.path.join(os.path.dirname(OUT), "presplit_gui.FCStd")
    shutil.copy(os.path.join(os.path.dirname(os.path.abspath(__file__)), "presplit.FCStd"), path)
    saved = App.openDocument(path)
    features = [o for o in saved.Objects if o.TypeId == "Part::FeaturePython"]
    restored["presplit"] = sorted({f"{type(o.ViewObject.Proxy).__module__}.{type(o.ViewObject.Proxy).__name__}"
                                   for o in features})
    restored["presplit_icons"] = all(os.path.isfile(o.ViewObject.Proxy.getIcon()) for o in features)
    restored["presplit_comb"] = "CurvatureComb" in saved.getObject("BiarcSpline").ViewObject.PropertiesList
    result["restored"] = restored
    App.closeDocument(saved.Name)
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
    events()
    result["report_view"] = report_view()


def run():
    try:
        main()
    except Exception:
        result["error"] = traceback.format_exc()
    finally:
        with open(OUT, "w") as f:
            json.dump(result, f)
        for name in list(App.listDocuments()):
            App.closeDocument(name)
        QtGui.QApplication.instance().quit()


# from the event loop, as a user's commands run: 0.20 and 1.0 run this script inside it, 1.1
# before it starts, and a task dialog opened then never shows its Tasks panel (1.1's overlay)
QtCore.QTimer.singleShot(0, run)
