"""The layers as the import statements of the source draw them (read with ``ast``, every
import counted, also those inside functions; only ``if TYPE_CHECKING:`` blocks left out):
no import circle anywhere in the package or the FreeCAD workbench, and the workbench's document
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


def test_no_import_circle_anywhere():
    circles = sorted(m for m in GRAPH if m.startswith(("geomspline", "freecad.")) and m in _reach(m))
    assert circles == []


def test_document_objects_reach_no_gui_code():
    for name in [m for m in GRAPH if m.startswith("freecad.geomspline.objects")] + \
            ["freecad.geomspline.shapes", "freecad.geomspline.sources"]:
        reached = _reach(name) | {name}
        assert not {m for m in reached if m.startswith("freecad.geomspline.gui")} and \
            not reached & GUI_PACKAGES, name



CAD_PACKAGES = {"OCP", "build123d", "cadquery", "FreeCAD", "FreeCADGui", "Part"}
CORE = "geomspline.core"
APP = "geomspline.app"
# the chapter's methods and the welder: one module or package each at the package's root
METHODS = ("biarc", "inflections", "fairing", "approximate", "kurgla", "helix", "double_helix",
           "springs", "scattered", "weld")


def _in(name, package):
    return name == package or name.startswith(package + ".")


def _layer(prefix):
    return [m for m in GRAPH if _in(m, prefix)]


def test_the_root_holds_the_layers_only():
    """The package's root: the core, the methods, the formats, the CAD front ends, the
    application, the former homes of the old names, the demo's data."""
    root = {p.stem for p in (ROOT / "geomspline").iterdir() if p.suffix == ".py" or
            (p.is_dir() and p.name != "__pycache__")}
    assert root == {"__init__", "__main__", "core", "app", "formats", "cad", "examples", "io", "export",
                    *METHODS}


def test_the_core_imports_only_the_core():
    for name in _layer(CORE):
        outside = {m for m in GRAPH[name] if _in(m, "geomspline") and not _in(m, CORE)}
        assert not outside and not GRAPH[name] & CAD_PACKAGES, (name, outside)


def test_methods_import_no_app_module_and_no_cad_code():
    methods = [m for key in METHODS for m in _layer(f"geomspline.{key}")]
    assert "geomspline.fairing.optimiser" in methods and "geomspline.weld.parse" in methods
    for name in methods:
        reached = _reach(name)
        assert not {m for m in reached if _in(m, APP) or _in(m, "geomspline.cad")}, name
        assert not reached & CAD_PACKAGES, name


def test_the_algorithm_layer_imports_no_cad_package():
    """``import geomspline`` (the core and every method it names) loads no CAD kernel."""
    assert not _reach("geomspline") & CAD_PACKAGES
    assert not {m for m in _reach("geomspline") if _in(m, APP)}


def test_only_the_application_and_the_front_ends_import_the_application():
    for name in GRAPH:
        if _in(name, "geomspline") and not _in(name, APP):
            app = {m for m in GRAPH[name] if _in(m, APP)}
            # the CAD front ends read the option table (their keyword defaults)
            # and the former home of the spec readers hands them on
            allowed = {"geomspline.app.options"} if _in(name, "geomspline.cad") else \
                {"geomspline.app.specs"} if name == "geomspline.io" else \
                {"geomspline.app.cli"} if name == "geomspline.__main__" else set()
            assert app <= allowed, (name, app)
