"""Safe numeric expressions of one variable, e.g. curvature "0.2 + 0.05*sin(s)".

Only numbers, the variable, the names below, arithmetic, comparisons and calls
of the listed numpy functions are accepted (parsed with ``ast``, evaluated with
no builtins), so a document cannot run arbitrary code through a property.
"""

import ast

import numpy as np

__all__ = ["compile_expression", "NAMES"]

_FUNCTIONS = ("sin", "cos", "tan", "arcsin", "arccos", "arctan", "arctan2", "sinh", "cosh",
              "tanh", "exp", "log", "log10", "sqrt", "abs", "sign", "floor", "ceil", "hypot",
              "minimum", "maximum", "where")
NAMES = {name: getattr(np, name) for name in _FUNCTIONS}
NAMES.update(asin=np.arcsin, acos=np.arccos, atan=np.arctan, atan2=np.arctan2,
             min=np.minimum, max=np.maximum, pi=np.pi, e=np.e)

_NODES = (ast.Expression, ast.BinOp, ast.UnaryOp, ast.Compare, ast.Call, ast.Name, ast.Load,
          ast.Constant, ast.Add, ast.Sub, ast.Mult, ast.Div, ast.Pow, ast.Mod, ast.USub,
          ast.UAdd, ast.Lt, ast.LtE, ast.Gt, ast.GtE)
_MAX_CHARS = 500


class _Floats(ast.NodeTransformer):
    """Make every literal a float, so ``9**9**9`` overflows instead of running forever."""

    def visit_Constant(self, node):
        if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
            raise ValueError(f"only numbers are allowed, not {node.value!r}")
        return ast.copy_location(ast.Constant(float(node.value)), node)


def compile_expression(text, variable="s"):
    """Function of ``variable`` (scalar or array -> same shape) for ``text``.

    Raises ValueError for syntax errors, unknown names or forbidden constructs;
    the function raises ValueError where the value is not finite.
    """
    text = str(text).strip()
    if not text:
        raise ValueError("empty expression")
    if len(text) > _MAX_CHARS:
        raise ValueError(f"expression longer than {_MAX_CHARS} characters")
    try:
        tree = ast.parse(text, mode="eval")
    except SyntaxError as exc:
        raise ValueError(f"cannot parse expression {text!r}: {exc.msg}") from None
    allowed = set(NAMES) | {variable}
    for node in ast.walk(tree):
        if not isinstance(node, _NODES):
            raise ValueError(f"{type(node).__name__} is not allowed in expression {text!r}")
        if isinstance(node, ast.Name) and node.id not in allowed:
            raise ValueError(f"unknown name {node.id!r} in expression {text!r} "
                             f"(use {variable}, pi, e, sin, cos, exp, sqrt, ...)")
        if isinstance(node, ast.Call) and (node.keywords or not isinstance(node.func, ast.Name)):
            raise ValueError(f"only plain calls such as sin({variable}) are allowed in {text!r}")
    code = compile(ast.fix_missing_locations(_Floats().visit(tree)), "<expression>", "eval")

    def function(s):
        s = np.asarray(s, dtype=float)
        try:
            with np.errstate(all="ignore"):
                value = eval(code, {"__builtins__": {}}, {**NAMES, variable: s})
            value = np.broadcast_to(np.asarray(value, dtype=float), s.shape)
        except (ArithmeticError, TypeError, ValueError) as exc:
            raise ValueError(f"expression {text!r} fails: {exc}") from None
        bad = ~np.isfinite(value)
        if bad.any():
            where = s.reshape(-1)[np.argmax(bad.reshape(-1))] if s.ndim else s
            raise ValueError(f"expression {text!r} is not finite at {variable} = {float(where):g}")
        return value.copy() if value.ndim else float(value)

    return function
