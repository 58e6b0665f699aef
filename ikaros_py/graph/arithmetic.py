"""Arithmetic inside ``${...}``: numbers and parameter names joined by ``+ - * / // %``
and parentheses, e.g. ``${i - 1}`` or ``${-0.9 + 0.2 * ((i - 1) % 10)}``.

The text is parsed with :mod:`ast` and only those node kinds are walked: no calls, no
attributes, no subscripts, no comparisons, no ``**`` (so no huge numbers); nothing is
ever evaluated as Python.  Names are looked up by the caller (group parameters).
"""
from __future__ import annotations

import ast
import math
import numbers
import operator

from ..errors import shown

__all__ = ["ExpressionError", "evaluate"]

_BINARY = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv,
           ast.FloorDiv: operator.floordiv, ast.Mod: operator.mod}
_UNARY = {ast.USub: operator.neg, ast.UAdd: operator.pos}
MAX_LENGTH = 200          # characters of one expression
INT_BOUND = 2**63         # integers in and out of an expression stay inside 64 bits


class ExpressionError(ValueError):
    """The text is not an arithmetic expression over numbers and names; the message says why."""


def _number(value, what):
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ExpressionError(f"{what} is {shown(value)}, not a finite number")
    if isinstance(value, numbers.Integral) and not -INT_BOUND < value < INT_BOUND:
        # before math.isfinite, which cannot convert a 300-digit int to a float (OverflowError)
        bits = int(value).bit_length()         # not str(): Python refuses it beyond 4300 digits
        raise ExpressionError(f"{what} is an integer of {bits} bits (about {int(bits * 0.30103) + 1} digits), "
                              "outside the 64-bit range")
    if not math.isfinite(value):
        raise ExpressionError(f"{what} is {value!r}, not a finite number")
    return value


def evaluate(text: str, lookup):
    """The value of ``text``; ``lookup(name)`` gives a parameter's value (a number)."""
    if len(text) > MAX_LENGTH:
        raise ExpressionError(f"longer than {MAX_LENGTH} characters")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError:
        raise ExpressionError("not an arithmetic expression (numbers, parameter names, + - * / // % and "
                               "parentheses)") from None

    def walk(node):
        if isinstance(node, ast.Expression):
            return walk(node.body)
        if isinstance(node, ast.Constant):
            return _number(node.value, "a constant")
        if isinstance(node, ast.Name):
            return _number(lookup(node.id), f"parameter '{node.id}'")
        if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
            return _UNARY[type(node.op)](walk(node.operand))
        if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
            left, right = walk(node.left), walk(node.right)
            if isinstance(node.op, (ast.Div, ast.FloorDiv, ast.Mod)) and right == 0:
                raise ExpressionError("division by zero")
            try:
                result = _BINARY[type(node.op)](left, right)
            except OverflowError:           # int / float mixes: 2**62 * 1e300 cannot be a float
                raise ExpressionError("the result is too large for a number") from None
            return _number(result, "the result")
        raise ExpressionError(f"'{ast.unparse(node)}' is not allowed: only numbers, parameter names, "
                               "+ - * / // % and parentheses")
    return walk(tree)
