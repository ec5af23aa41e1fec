"""The layers as the import statements of the source draw them (read with ``ast``, every
import counted, also those inside functions; only ``if TYPE_CHECKING:`` blocks left out):
no circle through the CAD adapters or the FreeCAD workbench, and the workbench's document
objects reach no GUI code, so ``freecadcmd`` loads them without FreeCADGui."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
GUI_PACKAGES = {"FreeCADGui", "PySide", "PySide2", "PySide6", "pivy"}


def _modules():
    """Module name -> source path of the project's packages."""
    found = {}
    for top in (ROOT / "geomspline", ROOT / "freecad" / "geomspline"):
        for path in top.rglob("*.py"):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            found[".".join(parts)] = path
    return found


def _type_checking(node):
    return isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test)


def _imports(name, path, modules):
    """Project modules and outside top-level packages ``name`` imports, anywhere in it."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = set()
    stack = [ast.parse(path.read_text(encoding="utf-8"))]
    while stack:
        node = stack.pop()
        stack.extend(c for c in ast.iter_child_nodes(node) if not _type_checking(c))
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = package.split(".")
            base = base[:len(base) - node.level + 1] if node.level else []
            target = ".".join(base + ([node.module] if node.module else []))
            subs = [f"{target}.{a.name}" for a in node.names if f"{target}.{a.name}" in modules]
            out.update(subs or [target])
    return {m if m in modules else m.split(".")[0] for m in out}


GRAPH = {name: _imports(name, path, _modules()) for name, path in _modules().items()}


def _reach(start):
    seen, todo = set(), [start]
    while todo:
        for m in GRAPH.get(todo.pop(), ()):
            if m not in seen:
                seen.add(m)
                todo.append(m)
    return seen


def test_the_graph_is_read():
    assert GRAPH["freecad.geomspline.gui.commands"] >= {"freecad.geomspline.make", "FreeCADGui"}
    assert "build123d" in GRAPH["geomspline.cad.build123d_shapes"]   # (a lazy import)
    assert "freecad.geomspline.gui.viewprovider" in GRAPH["freecad.geomspline.make"]


def test_no_import_circle_through_the_adapters_or_the_workbench():
    circles = sorted(m for m in GRAPH if m.startswith(("geomspline.cad", "freecad.")) and m in _reach(m))
    assert circles == []


def test_document_objects_reach_no_gui_code():
    for name in [m for m in GRAPH if m.startswith("freecad.geomspline.objects")] + \
            ["freecad.geomspline.shapes", "freecad.geomspline.sources"]:
        reached = _reach(name) | {name}
        assert not {m for m in reached if m.startswith("freecad.geomspline.gui")} and \
            not reached & GUI_PACKAGES, name

