"""The task panel of every feature (opened by the view provider's ``setEdit``).

It is built from the feature's own property table: every parameter with
the property's documentation as tooltip, lengths and angles typed in any unit (shown in
the user's unit schema where that keeps their digits), the stored choices "automatic" /
"no limit" as a check box under their value (greyed: the value the last result used,
e.g. the noise estimated), ranges from ``geomspline.app.options``.  Each change previews the
result after a short pause and shows it in words (``summary()``); an error shows in red
and OK is disabled.  The library call of a preview runs in a worker thread on plain
copies of the input: when it takes longer than a moment the panel says "computing", shows
a progress bar and a Stop button that ends the call at its next progress report and
discards it (the feature stays as it was; OK then keeps it so).  A finished preview is
written into the feature and the document recomputes, taking the result already
computed.  Cancel undoes the edits (and removes a feature its command just made); a
dialog closed otherwise keeps the feature as it is, after the result an OK waits for.
Qt comes from FreeCAD's ``PySide`` shim (PySide2 on 0.20 and 1.0, PySide6 on 1.1).
"""

import threading
import time

import FreeCAD
import FreeCADGui
from PySide import QtCore, QtGui

from .. import icon_path

__all__ = ["TaskPanel", "task_view_busy"]


def task_view_busy(what):
    """True (and one line said) when a task dialog is open: it is closed with OK or Cancel
    before another feature is made or edited; a GeomSpline panel that waits for its result
    after OK says so."""
    if not FreeCADGui.Control.activeDialog():
        return False
    gui_doc = FreeCADGui.ActiveDocument
    editing = gui_doc.getInEdit() if gui_doc is not None else None
    panel = getattr(getattr(editing, "Proxy", None), "panel", None)
    if isinstance(panel, TaskPanel) and panel.close_when_done:
        why = f"the {panel.label} panel closes when its result is in (or press Stop)"
    else:
        why = "close the open task panel (OK or Cancel) first"
    FreeCAD.Console.PrintError(f"GeomSpline {what}: {why}\n")
    return True


def _quantity_text(value, unit, digits=12):
    """``value`` in ``unit`` as the user's unit schema shows it when that keeps its
    ``digits``, else in ``unit`` with that many significant digits."""
    q = FreeCAD.Units.Quantity(value, unit)
    try:
        back = FreeCAD.Units.Quantity(q.UserString).getValueAs(unit).Value
    except Exception:
        back = None
    return q.UserString if back is not None and abs(back - value) <= 10.0 ** -digits * max(abs(value), 1e-300) \
        else f"{value:.{digits}g} {unit}"



class _Field:
    """One parameter's editor: ``widget`` (in the form), ``values()`` -> {property: value}
    or ValueError, ``changed`` signals to watch; ``auto`` the check box of its stored
    choice ("automatic", "no limit"), if it has one."""

    def __init__(self, obj, name, opt):
        kind = obj.getTypeIdOfProperty(name)
        value = getattr(obj, name)
        self.name, self.opt, self.auto, self.unit = name, opt, None, None
        self.choice = type(obj.Proxy).choice_of(name)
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
        elif kind == "App::PropertyStringList":     # one line, the items separated by ";"
            w = QtGui.QLineEdit("; ".join(value))
            w.setPlaceholderText("NAME = EXPRESSION; ...")
            self.read, self.changed = lambda: [t.strip() for t in w.text().split(";") if t.strip()], [w.textChanged]
        elif kind in ("App::PropertyLength", "App::PropertyDistance", "App::PropertyAngle"):
            # a line edit of quantities in any unit (made here, not by FreeCAD's UiLoader: PySide
            # knows when it is deleted, so no stale wrapper reaches the next panel)
            self.unit = "deg" if kind == "App::PropertyAngle" else "mm"
            w = QtGui.QLineEdit(_quantity_text(value.Value, self.unit))
            what = "an angle" if self.unit == "deg" else "a length"
            self.read, self.changed = lambda: self._quantity(w.text(), self.unit, what), [w.textChanged]
        else:                                   # App::PropertyFloat
            w = QtGui.QDoubleSpinBox()
            w.setDecimals(6)
            w.setRange(low if low is not None else -1e9, high if high is not None else 1e9)
            w.setSingleStep(0.1 if high is None or high - (low or 0) > 1 else 0.05)
            w.setValue(float(value))
            self.read, self.changed = w.value, [w.valueChanged]
        self.field = w
        self.widget = w
        tip = obj.getDocumentationOfProperty(name)
        if self.choice is not None:
            box = QtGui.QCheckBox(self.choice.label)
            box.setChecked(bool(getattr(obj, self.choice.prop)))
            box.setToolTip(obj.getDocumentationOfProperty(self.choice.prop))
            w.setEnabled(not box.isChecked())
            box.toggled.connect(lambda on: w.setEnabled(not on))
            self.auto = box
            self.show_choice(obj)
            row = QtGui.QWidget()
            layout = QtGui.QVBoxLayout(row)      # the box under its value: fits a narrow task view
            layout.setContentsMargins(0, 0, 0, 0)
            layout.addWidget(w)
            layout.addWidget(box)
            self.widget = row
            self.changed.append(box.toggled)
        for x in {w, self.widget}:
            x.setToolTip(tip)

    def show_choice(self, obj):
        """While the choice is made, show the value it stood for in the last result
        (``Choice.shown``: the noise estimated), not the value offered when unmade."""
        if self.auto is None or not self.choice.shown or not self.auto.isChecked():
            return
        value = getattr(obj, self.choice.shown)
        self.field.blockSignals(True)      # not an edit
        if self.unit is not None:
            self.field.setText(_quantity_text(value.Value, self.unit, 4))     # (greyed: read, not typed)
        else:
            self.field.setValue(float(value))
        self.field.blockSignals(False)

    def _quantity(self, text, unit, what):
        try:
            q = FreeCAD.Units.Quantity(text)
        except Exception:
            raise ValueError(f"{self.name}: {text!r} is not {what}") from None
        if q.Unit != FreeCAD.Units.Quantity(1, unit).Unit and q.Unit != FreeCAD.Units.Quantity(1).Unit:
            raise ValueError(f"{self.name}: {text!r} is not {what}")
        return q.getValueAs(unit).Value if q.Unit != FreeCAD.Units.Quantity(1).Unit else q.Value

    def values(self):
        """{property: value} to write (a made choice leaves the value as stored);
        ValueError (one line) when out of range."""
        if self.auto is not None and self.auto.isChecked():
            return {self.choice.prop: True}
        v = self.read()
        if self.opt is not None and self.opt.kind not in ("bool", "choice"):
            try:
                self.opt.check(v)
            except ValueError as exc:     # named as the field is: "Tolerance must be > 0, ..."
                text = str(exc)
                raise ValueError(self.name + text[len(self.opt.key):] if text.startswith(self.opt.key + " ")
                                 else text) from None
        return {self.name: v, **({self.choice.prop: False} if self.choice is not None else {})}


class _Stopped(Exception):
    """Raised in the worker from a progress report after Stop."""


class _Run:
    """One preview's library call in a worker thread (``job.run``, no FreeCAD object in
    it): ``result`` or ``error`` once ``done``; ``step`` the last progress report."""

    def __init__(self, job, values):
        self.job, self.values = job, values
        self.result = self.error = self.step = None
        self.stopped = threading.Event()
        self.started = time.monotonic()
        self.thread = threading.Thread(target=self._work, name="GeomSpline preview", daemon=True)
        self.thread.start()

    def _work(self):
        try:
            self.result = self.job.run(progress=self._progress)
        except _Stopped:
            pass
        except Exception as exc:     # shown in the panel, one line
            self.error = exc

    def _progress(self, step, total):
        self.step = (step, total)
        # hand the GIL to the GUI thread once a step: under FreeCAD 1.1.3 (Python 3.14,
        # PySide 6.11) a worker of short numpy steps otherwise starves it (the panel froze)
        time.sleep(0)
        if self.stopped.is_set():
            raise _Stopped

    @property
    def done(self):
        return not self.thread.is_alive()


class TaskPanel:
    """Edit a feature's parameters with a live result; OK keeps the edits, Cancel undoes
    them (and removes a feature its command just made: ``new``)."""

    DELAY_MS = 150   # preview this long after the last change (a third of the 0.5 s a preview may take)
    BLOCK_S = 0.3    # a preview not done by then goes on in the background (progress bar, Stop)
    POLL_MS = 100    # how often a background preview is looked at

    def __init__(self, obj, new=False):
        from ..objects.base import describe
        self.describe = describe
        # the feature, its proxies and name kept apart: Cancel of a new one deletes it
        self.obj, self.name, self.label, self.new = obj, obj.Name, obj.Label, new
        self.proxy, self.view = obj.Proxy, getattr(obj.ViewObject, "Proxy", None)
        self.doc = obj.Document
        self.doc.openTransaction(f"Edit {obj.Label}")
        self.form = QtGui.QWidget()
        self.form.setWindowTitle(obj.Label)
        self.form.setWindowIcon(QtGui.QIcon(icon_path(obj.Proxy.ICON)))
        layout = QtGui.QFormLayout(self.form)
        layout.setRowWrapPolicy(QtGui.QFormLayout.WrapLongRows)   # narrow task view: label above field
        about = QtGui.QLabel(obj.Proxy.ABOUT)
        about.setWordWrap(True)
        layout.addRow(about)
        self.fields, self.editors = {}, {}
        for name in obj.Proxy.editable(obj):
            field = _Field(obj, name, type(obj.Proxy).option_of(name))
            layout.addRow(name, field.widget)
            self.fields[name] = field
            self.editors[name] = (field.field, field.read)
            for signal in field.changed:
                signal.connect(self.schedule)
        self.result = QtGui.QLabel()
        self.result.setWordWrap(True)
        layout.addRow(self.result)
        self.progress = QtGui.QProgressBar()
        self.stop_button = QtGui.QPushButton("Stop")
        self.stop_button.setToolTip("Stop computing this preview; the feature keeps its last result")
        self.stop_button.clicked.connect(self.stop)
        busy = QtGui.QWidget()
        row = QtGui.QHBoxLayout(busy)
        row.setContentsMargins(0, 0, 0, 0)
        row.addWidget(self.progress, 1)
        row.addWidget(self.stop_button)
        self.busy = busy
        layout.addRow(busy)
        busy.hide()
        self.timer = QtCore.QTimer()
        self.timer.setSingleShot(True)
        self.timer.setInterval(self.DELAY_MS)
        self.timer.timeout.connect(self.preview)
        self.poll = QtCore.QTimer()
        self.poll.setInterval(self.POLL_MS)
        self.poll.timeout.connect(self._poll)
        self.run = None               # the preview computing in the background
        self.close_when_done = False  # OK pressed while computing
        self.active = True            # until OK, Cancel or another close ('open' is FreeCAD's name)
        self.form.destroyed.connect(lambda *_: QtCore.QTimer.singleShot(0, self.dialog_gone))
        self.written = False
        self._ok = None
        self.valid = True
        try:
            self.proxy.pin(self.proxy.job(self.obj)[0])   # Cancel goes back to it at once
        except Exception:
            pass
        self.show_result()
        self._editing(True)

    def _editing(self, on):
        if hasattr(self.view, "set_editing") and self._exists():
            self.view.set_editing(on)

    def _exists(self):
        """The feature is still in its document (Cancel of a new one deletes it)."""
        return self._document_open() and self.doc.getObject(self.name) is not None

    def _document_open(self):
        try:
            return bool(self.doc.Name)
        except ReferenceError:     # the document is closed
            return False

    def alive(self):
        """The panel's widgets still exist (FreeCAD deletes them with the dialog)."""
        try:
            self.result.objectName()
            return True
        except RuntimeError:
            return False

    def source_comb_size(self):
        """(points, lines) of the source's comb drawn while the panel is open."""
        proxy = self.obj.ViewObject.Proxy
        return proxy.source_comb.size() if getattr(proxy, "comb", None) is not None else (0, 0)

    def values(self):
        """{property: value} of every field; ValueError for the first one out of range."""
        values = {}
        for field in self.fields.values():
            values.update(field.values())
        return values

    def schedule(self, *args):
        self.timer.start()

    def _write(self, values):
        for name, value in values.items():
            old = getattr(self.obj, name)
            if value != getattr(old, "Value", old):
                setattr(self.obj, name, value)
                self.written = True

    def preview(self):
        """Compute the result of the fields: at once when it is quick (or known), else in
        the background; when done, write the fields into the feature and recompute."""
        self.timer.stop()
        self._discard()
        try:
            values = self.values()
            job, _ = self.proxy.job(self.obj, values)   # reads the document here
        except Exception as exc:
            return self.show_error(self.describe(exc))
        if self.proxy.recall(job) is not None or not self.proxy.THREADED:
            return self._apply(values)
        self.run = _Run(job, values)
        self.run.thread.join(self.BLOCK_S)
        if self.run.done:
            return self._finished()
        self._show_busy()
        self.poll.start()

    def _apply(self, values):
        self._write(values)
        self.doc.recompute()      # takes the result of the preview
        self.show_result()

    def _finished(self):
        run, self.run = self.run, None
        self.poll.stop()
        if self.alive():
            self.busy.hide()
        if run.error is not None:
            self.close_when_done = False
            return self.show_error(self.describe(run.error))
        self.proxy.remember(run.job, run.result)
        self._apply(run.values)
        if self.close_when_done and self.active:
            self.close_when_done = False
            button = self.ok_button()
            if self.valid and button is not None:
                button.click()     # FreeCAD's own OK path (a direct accept() leaves 1.0 unable to edit again)

    def _poll(self):
        if self.run is None:
            return self.poll.stop()
        if not self.alive():      # the dialog went without unsetEdit
            return self.dialog_gone()
        if getattr(self.doc, "Recomputing", False):   # a recompute's progress bar runs the event loop
            return
        if self.run.done:
            return self._finished()
        self._show_busy()

    def _show_busy(self):
        run = self.run
        seconds = time.monotonic() - run.started
        if run.step is not None and run.step[1]:
            step, total = run.step
            self.progress.setRange(0, total)
            self.progress.setValue(step)
            what = f"step {step} of at most {total}"
        else:
            self.progress.setRange(0, 0)       # busy, no steps known
            what = f"{run.job.size} points"
        then = "; the panel closes when done" if self.close_when_done else ""
        self.result.setStyleSheet("")
        self.result.setText(f"computing... ({what}, {seconds:.0f} s){then}")
        self.busy.show()
        self._set_ok(not self.close_when_done)

    def _discard(self):
        """Forget the background preview: its thread runs out (stopped at its next progress
        report, where the method has them) and its result is dropped."""
        if self.run is not None:
            self.run.stopped.set()
            self.run = None
        self.poll.stop()
        if self.alive():
            self.busy.hide()

    def stop(self):
        """The Stop button: discard the preview; the feature stays as it was."""
        if self.run is None:
            return
        self._discard()
        self.close_when_done = False
        self.show_result()
        self.result.setText("preview stopped; the feature is unchanged (OK keeps it so): " + self.result.text())

    def wait(self, timeout=60.0):
        """Process events until the background preview is done (scripts and tests)."""
        end = time.monotonic() + timeout
        while self.run is not None and time.monotonic() < end:
            QtGui.QApplication.processEvents()
            time.sleep(0.01)
        return self.run is None

    def _wait_for_ok(self):
        """OK was pressed while computing and the dialog is closing now: wait for that
        result (Stop still works while the widgets live) and apply it."""
        self.timer.stop()
        self.poll.stop()
        self.close_when_done = False      # applied here, not through the OK button
        run = self.run
        while self.run is run and not run.done:
            if self.alive():
                QtGui.QApplication.processEvents()
            run.thread.join(0.02)
        if self.run is run:
            self._finished()

    def show_result(self):
        if "Invalid" in self.obj.State:
            return self.show_error(self.obj.getStatusString())
        self._set_valid(True)
        if self.alive():
            self.result.setStyleSheet("")
            self.result.setText(self.proxy.summary(self.obj))
            for field in self.fields.values():
                field.show_choice(self.obj)

    def show_error(self, text):
        self._set_valid(False)
        if self.alive():
            self.result.setStyleSheet("color: #c00000")
            self.result.setText(text.splitlines()[0] if text else "error")

    def _set_valid(self, valid):
        self.valid = valid
        self._set_ok(valid)

    def ok_button(self):
        """The OK button of the task view holding this panel (None before it is shown).
        Found from the main window down (a walk up from the form with parentWidget()
        destroys FreeCAD's quantity fields in PySide2); kept referenced."""
        if self._ok is None:
            try:
                views = [w for w in FreeCADGui.getMainWindow().findChildren(QtGui.QWidget)
                         if w.metaObject().className() == "Gui::TaskView::TaskView" and w.isAncestorOf(self.form)]
                buttons = [b.button(QtGui.QDialogButtonBox.Ok) for v in views
                           for b in v.findChildren(QtGui.QDialogButtonBox)]
                self._ok = next((b for b in buttons if b is not None), None)
            except RuntimeError:      # the form is gone
                return None
        return self._ok

    def _set_ok(self, enabled):
        button = self.ok_button()
        if button is not None:
            try:
                button.setEnabled(enabled)
            except RuntimeError:      # the dialog is closed
                self._ok = None

    def sync_ok(self):
        """Enable OK as the panel's state says (called once the dialog is shown)."""
        self._ok = None
        self._set_ok(self.valid and self.run is None)

    def accept(self):
        """OK: a change not previewed yet is previewed first; while computing, the panel
        closes when the result is in.  After Stop the feature is kept as it is."""
        if self.timer.isActive():
            self.preview()
        if self.run is not None:   # still computing: close when done (Stop goes back)
            self.close_when_done = True
            self._show_busy()
            return False
        if not self.valid:
            return False   # stays open with the error shown
        self._end(commit=True)
        return True

    def reject(self):
        self._end(commit=False)
        return True

    def leave(self):
        """The dialog closes without OK or Cancel (another edit, ``Control.closeDialog``):
        an OK waiting for its result gets it; the feature is kept as it is (an undo of
        everything since the panel opened could take other objects made meanwhile)."""
        if not self.active:
            return
        if self.close_when_done and self.run is not None:
            self._wait_for_ok()
        self._end(commit=True, reset=False)

    def dialog_gone(self):
        """The dialog was deleted without OK, Cancel or unsetEdit (``Control.closeDialog``):
        as ``leave``, then this feature out of edit mode."""
        if not self.active:
            return
        self.leave()
        gui_doc = FreeCADGui.getDocument(self.doc.Name) if self._document_open() else None
        editing = gui_doc.getInEdit() if gui_doc is not None else None
        if editing is not None and getattr(editing, "Object", None) is not None and editing.Object.Name == self.name:
            gui_doc.resetEdit()

    def _end(self, commit, reset=True):
        """Close once: stop the preview, commit or undo the edits (undoing a new feature
        removes it), hide the panel's combs, leave edit mode (``reset``)."""
        if not self.active:
            return
        self.active = False
        self.release()
        if self._document_open():
            if commit:
                self.doc.recompute()
                self.doc.commitTransaction()
            else:
                self.doc.abortTransaction()
                if self._exists() and self.new:      # (the abort undid its creation too, on 0.20)
                    self.doc.removeObject(self.name)
                elif self._exists() and self.written:
                    self.doc.recompute()       # back to the pinned result
        self.proxy.pin(None)
        self._editing(False)
        if reset and FreeCADGui.ActiveDocument is not None:
            FreeCADGui.ActiveDocument.resetEdit()

    def release(self):
        """Stop the timers and the preview and drop the OK button (the panel is closing):
        FreeCAD deletes that button with the dialog without telling PySide, and a wrapper
        kept past that can be handed to a new widget at the same address ("Internal C++
        object already deleted" in the next panel)."""
        self.timer.stop()
        self.poll.stop()
        self._discard()
        self.fields, self.editors, self._ok = {}, {}, None

    def getStandardButtons(self):
        return QtGui.QDialogButtonBox.Ok | QtGui.QDialogButtonBox.Cancel
