"""OpenSim Function elements (Constant, LinearFunction, PolynomialFunction, SimmSpline,
MultiplierFunction) read into the callables of problems.musculoskeletal.splines."""
from __future__ import annotations

from problems.errors import ModelError
from problems.musculoskeletal.splines import (
    Constant, LinearFunction, MultiplierFunction, PolynomialFunction, SimmSpline)


def parse_function(rd, holder, what):
    """The single OpenSim Function inside `holder` (e.g. a <function> element); rd: Reader."""
    return parse_function_element(rd, _single(rd, holder, what), what)


def _single(rd, holder, what):
    children = [c for c in holder if isinstance(c.tag, str)]
    if len(children) != 1:
        raise ModelError(f"{rd.source}: {what} expected one function, found {len(children)}")
    return children[0]


def axis_function(rd, axis_el, what):
    """The Function element of a TransformAxis: the single child of its <function> (3.x) or its
    child named "function" (4.x, e.g. <LinearFunction name="function">); None if it has none."""
    if axis_el.find("function") is not None:
        return _single(rd, axis_el.find("function"), what)
    return next((c for c in axis_el if isinstance(c.tag, str) and c.get("name") == "function"), None)


def parse_function_element(rd, fn, what):
    """The callable of one OpenSim Function element `fn`."""
    if fn.tag == "Constant":
        return Constant(rd.number(fn, "value"))
    if fn.tag == "LinearFunction":
        slope, intercept = rd.vector(fn, "coefficients", 2)
        return LinearFunction(slope, intercept)
    if fn.tag == "PolynomialFunction":
        coefficients = [float(v) for v in rd.text(fn, "coefficients").split()]
        return PolynomialFunction(tuple(coefficients))
    if fn.tag == "SimmSpline":
        x = [float(v) for v in rd.text(fn, "x").split()]
        y = [float(v) for v in rd.text(fn, "y").split()]
        return SimmSpline(x, y, name=f"{rd.source}: {what} SimmSpline")
    if fn.tag == "MultiplierFunction":
        inner = fn.find("function")
        if inner is None:
            raise ModelError(f"{rd.source}: {what} MultiplierFunction has no <function>")
        return MultiplierFunction(parse_function(rd, inner, what), rd.number(fn, "scale", 1.0))
    raise ModelError(f"{rd.source}: {what} uses the unsupported function <{fn.tag}> "
                     "(supported: Constant, LinearFunction, PolynomialFunction, SimmSpline, "
                     "MultiplierFunction)")


def unscaled(function):
    """The function inside any MultiplierFunction wrappers."""
    while isinstance(function, MultiplierFunction):
        function = function.function
    return function
