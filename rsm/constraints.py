"""Linear inequality constraints over factors, parsed by a small recursive-descent parser.

Accepted: numbers, factor names, ``+ - * /``, parentheses and the comparisons ``<= >= < >``,
chained as in ``0.5 <= pull_mm_s + 3*twist_rad_s <= 8``. Products need a constant on one side
and division a non-zero constant divisor, so every side stays linear. Strict and non-strict
comparisons mean the same (the optimum of a continuous function over an open set is the one over
its closure). Nothing is evaluated as Python.

Each comparison becomes ``sum_j a_j * x_j <= b`` with x in actual units. Nesting (parentheses
and signs) is bounded at ``MAX_DEPTH`` levels, so the recursion stays far from Python's limit, and
every number and coefficient must be finite.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from .errors import RsmInputError

_TOKEN = re.compile(r"\s*(?:(?P<num>(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)|(?P<name>[A-Za-z_][A-Za-z0-9_]*)"
                    r"|(?P<op><=|>=|=<|=>|==|!=|[-+*/()<>=]))")
MAX_DEPTH = 50   # parentheses and unary signs; a real constraint needs two or three
MAX_LENGTH = 2000
_REL = {"<=": "<=", "=<": "<=", "<": "<=", ">=": ">=", "=>": ">=", ">": ">="}


@dataclass(frozen=True)
class LinearConstraint:
    """``sum(coefs[j] * x[j]) <= rhs`` over the factors in order, x in actual units."""

    coefs: tuple[float, ...]
    rhs: float
    text: str

    def slack(self, x_actual) -> np.ndarray:
        """rhs - a.x for points (n, k): >= 0 where the constraint holds."""
        x = np.atleast_2d(np.asarray(x_actual, dtype=float))
        return self.rhs - x @ np.asarray(self.coefs)

    def to_dict(self, names: list[str]) -> dict:
        return {"text": self.text, "coefficients": {n: c for n, c in zip(names, self.coefs) if c != 0.0},
                "rhs": self.rhs, "form": "sum(coefficients * factors) <= rhs"}


def _tokenize(text: str) -> list[tuple[str, str]]:
    tokens, pos = [], 0
    text = text.rstrip()
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if not m or m.end() == pos:
            raise RsmInputError(f"constraint {text!r}: unexpected character {text[pos:].strip()[:1]!r} "
                                f"at position {pos + 1}")
        kind = m.lastgroup
        tokens.append((kind, m.group(kind)))
        pos = m.end()
    return tokens


class _Linear:
    """A linear form: constant + sum coef[name] * name."""

    def __init__(self, const=0.0, coef=None):
        self.const = float(const)
        self.coef = dict(coef or {})

    @property
    def is_const(self):
        return all(v == 0.0 for v in self.coef.values())

    def add(self, other, sign=1.0):
        coef = dict(self.coef)
        for k, v in other.coef.items():
            coef[k] = coef.get(k, 0.0) + sign * v
        return _Linear(self.const + sign * other.const, coef)

    def scale(self, s):
        return _Linear(self.const * s, {k: v * s for k, v in self.coef.items()})


class _Parser:
    def __init__(self, text: str, names: list[str]):
        self.text = text
        self.names = names
        if len(text) > MAX_LENGTH:
            raise RsmInputError(f"constraint of {len(text)} characters is too long (at most {MAX_LENGTH})")
        self.tokens = _tokenize(text)
        self.i = 0
        self.depth = 0

    def error(self, msg):
        raise RsmInputError(f"constraint {self.text!r}: {msg}")

    def peek(self):
        return self.tokens[self.i] if self.i < len(self.tokens) else (None, None)

    def take(self):
        tok = self.peek()
        self.i += 1
        return tok

    def parse(self) -> list[tuple[_Linear, str, _Linear]]:
        if not self.tokens:
            self.error("is empty")
        sides = [self.expr()]
        rels = []
        while True:
            kind, val = self.peek()
            if kind is None:
                break
            if kind == "op" and val in _REL:
                self.take()
                rels.append(_REL[val])
                sides.append(self.expr())
            elif kind == "op" and val in ("=", "==", "!="):
                self.error(f"'{val}' is not supported; write an inequality with <= or >=")
            else:
                self.error(f"unexpected {val!r}")
        if not rels:
            self.error("needs a comparison such as <= or >=")
        return [(sides[i], rels[i], sides[i + 1]) for i in range(len(rels))]

    def expr(self) -> _Linear:
        left = self.term()
        while self.peek() in (("op", "+"), ("op", "-")):
            _, op = self.take()
            left = left.add(self.term(), 1.0 if op == "+" else -1.0)
        return left

    def term(self) -> _Linear:
        left = self.unary()
        while self.peek() in (("op", "*"), ("op", "/")):
            _, op = self.take()
            right = self.unary()
            if op == "*":
                if left.is_const:
                    left = right.scale(left.const)
                elif right.is_const:
                    left = left.scale(right.const)
                else:
                    self.error("a product of two factors is not linear")
            else:
                if not right.is_const:
                    self.error("division by a factor is not linear")
                if right.const == 0.0:
                    self.error("division by zero")
                left = left.scale(1.0 / right.const)
        return left

    def unary(self) -> _Linear:
        self.depth += 1  # every nesting (a sign or a parenthesis) passes through here
        try:
            if self.depth > MAX_DEPTH:
                self.error(f"nests parentheses or signs more than {MAX_DEPTH} levels deep")
            if self.peek() in (("op", "+"), ("op", "-")):
                _, op = self.take()
                inner = self.unary()
                return inner if op == "+" else inner.scale(-1.0)
            return self.primary()
        finally:
            self.depth -= 1

    def primary(self) -> _Linear:
        kind, val = self.take()
        if kind == "num":
            value = float(val)
            if not math.isfinite(value):
                self.error(f"the number {val} is too large")
            return _Linear(value)
        if kind == "name":
            if val not in self.names:
                self.error(f"unknown factor {val!r} (factors: {', '.join(self.names)})")
            return _Linear(0.0, {val: 1.0})
        if (kind, val) == ("op", "("):
            inner = self.expr()
            if self.take() != ("op", ")"):
                self.error("missing ')'")
            return inner
        if kind is None:
            self.error("ends too early")
        self.error(f"unexpected {val!r}")


def parse_constraint(text: str, factor_names: list[str]) -> list[LinearConstraint]:
    """One constraint string -> one LinearConstraint per comparison (two for a chain a <= e <= b)."""
    out = []
    for left, rel, right in _Parser(text, factor_names).parse():
        # left rel right  ->  (left - right) <= 0  or  (right - left) <= 0
        form = left.add(right, -1.0) if rel == "<=" else right.add(left, -1.0)
        coefs = tuple(float(form.coef.get(n, 0.0)) for n in factor_names)
        if not all(math.isfinite(v) for v in coefs + (form.const,)) or max(map(abs, coefs + (form.const,))) > 1e300:
            raise RsmInputError(f"constraint {text!r}: its coefficients overflow floating point")
        if not any(coefs):
            raise RsmInputError(f"constraint {text!r} involves no factor")
        out.append(LinearConstraint(coefs, -form.const, text.strip()))
    return out
