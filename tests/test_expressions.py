"""Safe expressions of the helix command and the FreeCAD HelixSpline feature."""

import numpy as np
import pytest

from geomspline.core.expressions import Expression, compile_expression


def test_expressions_evaluate_numpy_and_reject_code():
    s = np.linspace(0, 10, 5)
    assert np.allclose(compile_expression("0.2 + 0.05*sin(s/pi)")(s), 0.2 + 0.05 * np.sin(s / np.pi))
    assert np.allclose(compile_expression("2")(s), 2.0)
    assert compile_expression("sqrt(s)")(4.0) == 2.0
    for text, why in (("__import__('os').getcwd()", "only plain calls"), ("s.real", "Attribute"),
                      ("x + 1", "unknown name 'x'"), ("9**9**9", "fails"), ("1/s", "not finite at s = 0"),
                      ("(lambda: 1)()", "only plain calls"), ("", "empty")):
        with pytest.raises(ValueError, match=why.replace("(", r"\(")):
            compile_expression(text)(s)


def test_expression_takes_a_namespace_of_known_names():
    e = Expression("a*s + length", ("s", "a", "length"))
    np.testing.assert_allclose(e({"s": np.arange(3.0), "a": 2.0, "length": 1.0}), [1.0, 3.0, 5.0])
    with pytest.raises(ValueError, match="unknown function 'open'"):
        Expression("open(s)")
    with pytest.raises(ValueError, match="only numbers"):
        Expression("s + 'x'")
