"""Safe numeric expressions such as the curvature "0.2 + 0.05*sin(s)" of a helix spline
(natural equations, 6.3.2), typed by users on the command line or in a FreeCAD property.

Only numbers, known names, arithmetic, comparisons and plain calls of the numpy
functions below are accepted (checked on the ``ast``, evaluated with no builtins), so
an expression cannot run code.  Every literal becomes a float, so ``9**9**9``
overflows at once instead of computing a huge integer.
"""

import ast

import numpy as np

__all__ = ["FUNCTIONS", "CONSTANTS", "Expression", "compile_expression"]

FUNCTIONS = {name: getattr(np, name) for name in (
    "sin", "cos", "tan", "arcsin", "arccos", "arctan", "arctan2", "sinh", "cosh", "tanh",
    "exp", "log", "log10", "sqrt", "abs", "sign", "floor", "ceil", "minimum", "maximum",
    "clip", "where", "hypot", "mod")}
FUNCTIONS.update(asin=np.arcsin, acos=np.arccos, atan=np.arctan, atan2=np.arctan2,
                 min=np.minimum, max=np.maximum)
CONSTANTS = {"pi": np.pi, "e": np.e}

_NODES = (ast.Expression, ast.BinOp, ast.UnaryOp, ast.Compare, ast.Call, ast.Name, ast.Load,
          ast.Constant, ast.Add, ast.Sub, ast.Mult, ast.Div, ast.Pow, ast.Mod, ast.FloorDiv,
          ast.USub, ast.UAdd, ast.Lt, ast.LtE, ast.Gt, ast.GtE, ast.Eq, ast.NotEq)
_MAX_CHARS = 500


class _Floats(ast.NodeTransformer):
    def visit_Constant(self, node):
        return ast.copy_location(ast.Constant(float(node.value)), node)


class Expression:
    """An arithmetic expression in the variables ``names`` (plus pi, e and FUNCTIONS);
    call it with a namespace ``{name: value}``.  ``ValueError`` says what is wrong."""

    def __init__(self, text, names=("s",)):
        self.text = text = str(text).strip()
        if not text:
            raise ValueError("empty expression")
        if len(text) > _MAX_CHARS:
            raise ValueError(f"expression longer than {_MAX_CHARS} characters")
        try:
            tree = ast.parse(text, mode="eval")
        except SyntaxError as exc:
            raise ValueError(f"invalid expression {text!r}: {exc.msg}") from None
        known = set(names) | set(CONSTANTS)
        for node in ast.walk(tree):
            if not isinstance(node, _NODES):
                raise ValueError(f"{type(node).__name__} is not allowed in {text!r}")
            if isinstance(node, ast.Constant) and (isinstance(node.value, bool)
                                                   or not isinstance(node.value, (int, float))):
                raise ValueError(f"only numbers are allowed as constants in {text!r}")
            if isinstance(node, ast.Call):
                if node.keywords or not isinstance(node.func, ast.Name):
                    raise ValueError(f"only plain calls such as sin(s) are allowed in {text!r}")
                if node.func.id not in FUNCTIONS:
                    raise ValueError(f"unknown function {node.func.id!r} in {text!r} "
                                     f"(known: {', '.join(FUNCTIONS)})")
            elif isinstance(node, ast.Name) and node.id not in known and node.id not in FUNCTIONS:
                raise ValueError(f"unknown name {node.id!r} in {text!r} "
                                 f"(known: {', '.join(sorted(known))} and numpy functions)")
        self.code = compile(ast.fix_missing_locations(_Floats().visit(tree)), "<expression>", "eval")

    def __call__(self, namespace):
        try:
            with np.errstate(all="ignore"):
                return eval(self.code, {"__builtins__": {}}, {**FUNCTIONS, **CONSTANTS, **namespace})
        except (ArithmeticError, TypeError, ValueError) as exc:
            raise ValueError(f"expression {self.text!r} fails: {exc}") from None


def compile_expression(text, variable="s"):
    """Function of ``variable`` (scalar or array -> same shape) for ``text``; it raises
    ``ValueError`` where the value is not finite."""
    expression = Expression(text, (variable,))

    def function(s):
        s = np.asarray(s, dtype=float)
        value = np.broadcast_to(np.asarray(expression({variable: s}), dtype=float), s.shape)
        bad = ~np.isfinite(value)
        if bad.any():
            where = s.reshape(-1)[np.argmax(bad.reshape(-1))] if s.ndim else s
            raise ValueError(f"expression {expression.text!r} is not finite at {variable} = {float(where):g}")
        return value.copy() if value.ndim else float(value)

    return function
