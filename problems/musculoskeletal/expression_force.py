"""OpenSim's ExpressionBasedCoordinateForce: a generalized force on one coordinate given as a text
expression of the coordinate's value ``q`` and speed ``qdot``, read by a small whitelist parser
into CasADi (never ``eval``).

OpenSim removes the whitespace of the expression, parses it with Lepton and evaluates it with the
variables ``q`` and ``qdot`` (opensim-core ExpressionBasedCoordinateForce.cpp, connectToModel and
calcExpressionForce). The grammar below is the subset of Lepton's (opensim-core
Vendors/lepton/src/Parser.cpp: ``+ -`` precedence 0, ``* /`` 1, ``^`` 3 and right-associative,
unary minus applied to an operand parsed at precedence 2, so ``-q^2`` is ``-(q^2)``, ``2^-q`` is
``2^(-q)`` and ``-q*2`` is ``(-q)*2``) that OpenSim gait models use::

    sum     := product (('+' | '-') product)*
    product := unary (('*' | '/') unary)*
    unary   := '-' unary | power
    power   := primary ('^' unary)?
    primary := NUMBER | 'q' | 'qdot' | FUNCTION '(' sum (',' sum)? ')' | '(' sum ')'
    NUMBER  := digits with at most one '.', optionally followed by e/E, a sign and digits (1e-3)
    FUNCTION:= exp log sqrt sin cos tan tanh abs (one argument) | min max (two arguments)

Anything else (other names or functions, a unary '+', '**', implicit products such as ``2q``)
raises ModelError quoting the expression with a caret under the offending token. Whitespace
between tokens is allowed; unlike OpenSim it does not join tokens (``1 2`` is an error, not 12).
"""
from __future__ import annotations

import operator
import re
from dataclasses import dataclass

import casadi as ca
import numpy as np

from problems.errors import ModelError
from problems.musculoskeletal.passive.base import PassiveElement

_FUNCTIONS = {"exp": (ca.exp, 1), "log": (ca.log, 1), "sqrt": (ca.sqrt, 1), "sin": (ca.sin, 1),
              "cos": (ca.cos, 1), "tan": (ca.tan, 1), "tanh": (ca.tanh, 1), "abs": (ca.fabs, 1),
              "min": (ca.fmin, 2), "max": (ca.fmax, 2)}
_VARIABLES = {"q": lambda q, qd: q, "qdot": lambda q, qd: qd}
_BINARY = {"+": operator.add, "-": operator.sub, "*": operator.mul, "/": operator.truediv}
_NUMBER_RUN = re.compile(r"[0-9.]+(?:[eE][+-]?[0-9]*)?")
_NUMBER = re.compile(r"(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_NAME = re.compile(r"[A-Za-z_][A-Za-z_0-9]*")
_SINGLE = "+-*/^(),"


@dataclass(frozen=True)
class _Token:
    kind: str        # "number", "name", one of _SINGLE, or "end"
    text: str
    position: int    # index of the token's first character in the expression


class _Parser:
    """Recursive descent over the grammar of the module docstring; each rule returns a function
    of (q, qdot) built from casadi operations."""

    def __init__(self, expression: str, where: str):
        self.expression, self.where = expression, where
        self.tokens = self._tokenize()
        self.index = 0

    def fail(self, token: _Token, what: str):
        caret = " " * token.position + "^"
        raise ModelError(f"{self.where}: cannot read expression '{self.expression}': {what} at "
                         f"character {token.position + 1}\n    {self.expression}\n    {caret}")

    def _tokenize(self):
        text, tokens, i = self.expression, [], 0
        while i < len(text):
            if text[i].isspace():
                i += 1
                continue
            if text[i] in _SINGLE:
                tokens.append(_Token(text[i], text[i], i))
                i += 1
                continue
            match = _NUMBER_RUN.match(text, i) or _NAME.match(text, i)
            if match is None:
                self.fail(_Token("?", text[i], i), f"unexpected character {text[i]!r}")
            token = _Token("number" if match.re is _NUMBER_RUN else "name", match.group(), i)
            if token.kind == "number" and not _NUMBER.fullmatch(token.text):
                self.fail(token, f"malformed number {token.text!r}")
            tokens.append(token)
            i = match.end()
        return tokens + [_Token("end", "", len(text))]

    def peek(self) -> _Token:
        return self.tokens[self.index]

    def take(self) -> _Token:
        token = self.tokens[self.index]
        self.index += 1
        return token

    def expect(self, kind: str, what: str) -> _Token:
        if self.peek().kind != kind:
            self.fail(self.peek(), f"expected {what}, found {self._describe(self.peek())}")
        return self.take()

    @staticmethod
    def _describe(token: _Token) -> str:
        return "the end of the expression" if token.kind == "end" else repr(token.text)

    def parse(self):
        value = self.sum()
        token = self.peek()
        if token.kind != "end":
            hint = " (write products with '*': 2*q)" if token.kind in ("number", "name", "(") else ""
            self.fail(token, f"unexpected {self._describe(token)} after a complete expression{hint}")
        return value

    def sum(self):
        return self._left_associative(self.product, "+-")

    def product(self):
        return self._left_associative(self.unary, "*/")

    def _left_associative(self, operand, operators):
        value = operand()
        while self.peek().kind in operators:
            combine = _BINARY[self.take().kind]
            value = _apply(combine, value, operand())
        return value

    def unary(self):
        if self.peek().kind == "-":
            self.take()
            inner = self.unary()
            return lambda q, qd: operator.neg(inner(q, qd))
        return self.power()

    def power(self):
        base = self.primary()
        if self.peek().kind == "^":
            self.take()
            return _apply(ca.power, base, self.unary())
        return base

    def primary(self):
        token = self.take()
        if token.kind == "number":
            value = float(token.text)
            return lambda q, qd: value
        if token.kind == "(":
            value = self.sum()
            self.expect(")", f"')' to close the '(' at character {token.position + 1}")
            return value
        if token.kind == "name":
            return self._name(token)
        self.fail(token, f"expected a number, q, qdot, a function or '(', found {self._describe(token)}")

    def _name(self, token: _Token):
        if token.text in _VARIABLES:
            if self.peek().kind == "(":
                self.fail(token, f"{token.text!r} is a variable, not a function")
            return _VARIABLES[token.text]
        if token.text not in _FUNCTIONS:
            self.fail(token, f"unknown symbol {token.text!r} (allowed: q, qdot, numbers and the "
                             f"functions {', '.join(_FUNCTIONS)})")
        function, arity = _FUNCTIONS[token.text]
        self.expect("(", f"'(' after the function {token.text!r}")
        arguments = [self.sum()]
        while self.peek().kind == ",":
            self.take()
            arguments.append(self.sum())
        if len(arguments) != arity:
            self.fail(token, f"{token.text}() takes {arity} argument{'s' * (arity > 1)}, "
                             f"got {len(arguments)}")
        self.expect(")", f"')' to close {token.text}(")
        return lambda q, qd: function(*(a(q, qd) for a in arguments))


def _apply(combine, left, right):
    return lambda q, qd: combine(left(q, qd), right(q, qd))


def parse_expression(expression: str, where: str = "expression"):
    """A function (q, qdot) -> casadi expression of an OpenSim coordinate-force expression;
    `where` (the element) starts every error message."""
    if not isinstance(expression, str) or not expression.strip():
        raise ModelError(f"{where}: the expression is empty, expected a function of q and qdot")
    return _Parser(expression, where).parse()


class ExpressionCoordinateForce(PassiveElement):
    """Passive generalized force on `coordinate` (N m for a rotation, N for a translation) given
    by an OpenSim ExpressionBasedCoordinateForce expression of q (rad or m) and qdot; a passive
    element of a Model (passive.base)."""

    def __init__(self, name: str, coordinate: str, expression: str):
        if not coordinate:
            raise ModelError(f"ExpressionBasedCoordinateForce {name!r}: no coordinate")
        self.name, self.coordinate, self.expression = name, coordinate, expression
        self._evaluate = parse_expression(
            expression, f"ExpressionBasedCoordinateForce {name!r} on {coordinate!r}")
        q, qd = ca.SX.sym("q"), ca.SX.sym("qdot")
        self._numeric = ca.Function("expression_force", [q, qd], [self._evaluate(q, qd)])

    def moment(self, q, qd):
        """The generalized force: a float for numeric q and qd (IEEE arithmetic: 1/0 is inf),
        else a casadi expression of the same type as the inputs."""
        if _is_number(q) and _is_number(qd):
            return float(self._numeric(q, qd))
        return self._evaluate(q, qd)

    def generalized_force(self, q, qd):
        return self._evaluate(q, qd)

    def __repr__(self):
        return (f"ExpressionCoordinateForce({self.name!r}, {self.coordinate!r}, "
                f"{self.expression!r})")


def _is_number(x) -> bool:
    return isinstance(x, (int, float, np.integer, np.floating))
