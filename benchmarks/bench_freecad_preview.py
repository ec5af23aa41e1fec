"""The FreeCAD arc-approximation preview: the latency from a tolerance change to the
updated result, on a few hundred points (issue 27: within half a second).

Headless (``freecadcmd``): the document recompute after ``Tolerance`` changes, beside
its parts: reading the source (``prepare``), the library call (``approximate_arcs`` and
the noise estimate, ``Job.run``) and building the wire (``finish``).  In the GUI
(``freecad`` under ``xvfb-run``): the task panel's tolerance field typed, until the
feature holds the new shape and the view has drawn it, with the panel's debounce
(``TaskPanel.DELAY_MS``), the library call and the view provider's combs apart.  Each
row's ratio is latency / 0.5 s.  Run inside the Debian roots for FreeCAD 1.0 / 1.1:
``.ci/freecad-root run ROOT $PWD python3 -m benchmarks --only freecad_preview``.
"""

from benchmarks.freecad_job import run_in_freecad

TARGET_S = 0.5
POINTS = (200, 400)
TOLS = (2e-3, 1e-3, 5e-4)   # of the curve's extent, as a user drags the value down

FREECAD_SCRIPT = r'''
import json, os, time
import numpy as np
import FreeCAD as App
import Points

job = json.load(open(os.environ["GEOMSPLINE_BENCH_IN"]))
out = {"version": ".".join(App.Version()[:3]), "rows": []}


def curve(n):
    """A closed cam-like curve (three lobes), 0.002 of extent noise-free, n points."""
    t = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    r = 20.0 * (1 + 0.25 * np.cos(3 * t) + 0.05 * np.sin(5 * t))
    return np.c_[r * np.cos(t), r * np.sin(t)]


def cloud(doc, xy, name):
    obj = doc.addObject("Points::Feature", name)
    kernel = Points.Points()
    kernel.addPoints([App.Vector(float(x), float(y), 0.0) for x, y in xy])
    obj.Points = kernel
    return obj


def approximation(doc, make, n, prefix):
    """An arc approximation of the n-point curve, recomputed at twice the first tolerance:
    (feature, the curve's extent)."""
    xy = curve(n)
    extent = float(np.ptp(xy, axis=0).max())
    obj = make.make_arc_approximation(cloud(doc, xy, f"{prefix}{n}"), tolerance=job["tols"][0] * extent * 2,
                                          closed=True, doc=doc)
    doc.recompute()
    return obj, extent


def headless(doc, make):
    for n in job["points"]:
        obj, extent = approximation(doc, make, n, "P")
        for tol in job["tols"]:
            obj.Tolerance = tol * extent
            t = time.perf_counter(); doc.recompute(); total = time.perf_counter() - t
            t = time.perf_counter(); j, ctx = obj.Proxy.job(obj); prepare = time.perf_counter() - t
            t = time.perf_counter(); result = j.run(); library = time.perf_counter() - t
            t = time.perf_counter(); obj.Proxy.finish(obj, ctx, result); finish = time.perf_counter() - t
            out["rows"].append(dict(mode="recompute", points=n, tol=tol * extent, latency=total, prepare=prepare,
                                    library=library, finish=finish, segments=obj.SegmentCount,
                                    state=obj.State))


def gui(doc, make):
    import FreeCADGui as Gui
    from PySide import QtCore, QtGui
    from freecad.geomspline.gui import viewprovider
    from freecad.geomspline.gui.panel import TaskPanel
    from freecad.geomspline.objects.planar import ArcApproximation

    spent = {}
    def timed(cls, name, key):
        f = getattr(cls, name)
        def wrapper(*a, **k):
            t = time.perf_counter()
            try:
                return f(*a, **k)
            finally:
                spent[key] = spent.get(key, 0.0) + time.perf_counter() - t
        setattr(cls, name, wrapper)
    timed(viewprovider.ViewProvider, "draw_comb", "view_combs")
    timed(ArcApproximation, "finish", "finish")
    compute = ArcApproximation.compute
    def counted(*a, **k):
        t = time.perf_counter()
        try:
            return compute(*a, **k)
        finally:
            spent["library"] = spent.get("library", 0.0) + time.perf_counter() - t
    ArcApproximation.compute = staticmethod(counted)
    started = {}
    preview = TaskPanel.preview
    def preview_timed(self):
        started["preview"] = time.perf_counter()
        return preview(self)
    TaskPanel.preview = preview_timed

    for n in job["points"]:
        obj, extent = approximation(doc, make, n, "G")
        Gui.SendMsgToActiveView("ViewFit")
        Gui.ActiveDocument.setEdit(obj.Name, 0)
        for _ in range(20):
            QtGui.QApplication.processEvents()
        panel = obj.ViewObject.Proxy.panel
        for tol in job["tols"]:
            spent.clear()
            started.clear()
            value = tol * extent
            t0 = time.perf_counter()
            panel.fields["Tolerance"].field.setText(f"{value:.12g} mm")
            loop, check = QtCore.QEventLoop(), QtCore.QTimer()   # wait as FreeCAD's event loop does
            def applied_yet():
                if not (abs(obj.Tolerance.Value - value) > 1e-12 * extent or panel.timer.isActive()
                        or panel.run is not None) or time.perf_counter() - t0 > 60:
                    loop.quit()
            check.timeout.connect(applied_yet)
            check.start(20)
            (getattr(loop, "exec", None) or loop.exec_)()
            check.stop()
            applied = time.perf_counter()
            Gui.updateGui()
            Gui.ActiveDocument.ActiveView.redraw()
            QtGui.QApplication.processEvents()
            drawn = time.perf_counter()
            out["rows"].append(dict(mode="panel", points=n, tol=value, latency=drawn - t0,
                                    debounce=started.get("preview", t0) - t0, applied=applied - t0,
                                    draw=drawn - applied, segments=obj.SegmentCount, state=obj.State,
                                    delay_ms=panel.DELAY_MS, **spent))
        Gui.ActiveDocument.resetEdit()


def main():
    from freecad.geomspline import make
    doc = App.newDocument("PreviewBench")
    try:
        (gui if App.GuiUp else headless)(doc, make)
    except Exception:
        import traceback
        out["error"] = traceback.format_exc()
    with open(os.environ["GEOMSPLINE_BENCH_OUT"], "w") as fh:
        json.dump(out, fh)
    App.closeDocument(doc.Name)
    if App.GuiUp:
        from PySide import QtGui
        QtGui.QApplication.instance().quit()


if App.GuiUp:
    from PySide import QtCore
    QtCore.QTimer.singleShot(0, main)   # from the event loop, as a user's edit runs
else:
    main()
'''


def _rows(gui):
    out = run_in_freecad(FREECAD_SCRIPT, dict(points=POINTS, tols=TOLS), timeout=600, gui=gui, workbench=True)
    what = "freecad (GUI, xvfb-run)" if gui else "freecadcmd"
    if out is None:
        return [dict(workload=f"FreeCAD preview: {what} is not installed")]
    if "error" in out:
        return [dict(workload=f"FreeCAD {out['version']} preview failed: {out['error'].strip().splitlines()[-1]}")]
    rows = []
    for r in out["rows"]:
        how = ("task panel: tolerance typed -> shape in the view" if r["mode"] == "panel"
               else "document recompute after Tolerance changes")
        extra = {k: v for k, v in r.items() if k not in ("mode", "points", "tol", "latency")}
        rows.append(dict(workload=f"FreeCAD {out['version']} {how}, {r['points']} points, tol {r['tol']:.3g} mm",
                         ours_s=r["latency"], baseline_s=TARGET_S, ratio=r["latency"] / TARGET_S,
                         target="<= 1x", **extra))
    return rows


def run():
    return _rows(gui=False) + _rows(gui=True)


if __name__ == "__main__":
    for row in run():
        print(row)
