"""Safe, vectorised arithmetic expressions for action specs.

Specs declare quantities such as ``"(handle_min[0] + handle_max[0]) / 2 + dx"`` as text; they are
parsed once with :mod:`ast` (only arithmetic, subscripts by integer and a few functions are
allowed) and evaluated on numpy arrays, one numpy operation per syntax node over all rows.
"""

from __future__ import annotations

import ast
import functools
import math
import unicodedata
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from .errors import SpecError

__all__ = ["Expression", "compile_expression", "FUNCTIONS", "OPERATORS", "Tangents"]

_BINOPS: dict[type, Callable[[np.ndarray, np.ndarray], np.ndarray]] = {
    ast.Add: np.add,
    ast.Sub: np.subtract,
    ast.Mult: np.multiply,
    ast.Div: np.divide,
    ast.Pow: np.power,
}


def _fold(op: Callable[[np.ndarray, np.ndarray], np.ndarray]) -> Callable[..., np.ndarray]:
    return lambda *args: functools.reduce(op, args)


# name -> (function, least and most arguments); min/max take two or more (folded pairwise)
_FUNCS: dict[str, tuple[Callable[..., np.ndarray], int, int]] = {
    "abs": (np.abs, 1, 1),
    "sqrt": (np.sqrt, 1, 1),
    "min": (_fold(np.minimum), 2, 99),
    "max": (_fold(np.maximum), 2, 99),
    "hypot": (np.hypot, 2, 2),
}
FUNCTIONS: tuple[str, ...] = tuple(_FUNCS)
MAX_DEPTH = 64  # syntax-tree depth of one expression
MAX_SOURCE = 4000  # characters of one expression
OPERATORS: tuple[str, ...] = ("+", "-", "*", "/", "**", "unary -", "name[i]")

Env = Mapping[str, np.ndarray]
_Eval = Callable[[Env], np.ndarray]
# forward-mode derivatives: name -> d value / d seeds, shaped value.shape + (p,); a name absent
# (or None) has derivative zero
Tangents = Mapping[str, "np.ndarray | None"]
_Dual = Callable[[Env, Tangents], tuple[np.ndarray, "np.ndarray | None"]]


@dataclass(frozen=True)
class Expression:
    """A compiled expression: its source text, the names it reads and its evaluator."""

    source: str
    names: frozenset[str]
    _fn: _Eval
    subscripts: frozenset[tuple[str, int]] = field(default=frozenset())  # (name, index) pairs read as name[index]
    _dual: _Dual | None = field(default=None, repr=False, compare=False)
    size: int = field(default=1, compare=False)  # syntax-tree nodes: what one evaluation costs, in steps

    def __call__(self, env: Env) -> np.ndarray:
        """Evaluate on an environment of arrays (scalars shaped (n,), vectors (n, d))."""
        return np.asarray(self._fn(env), dtype=float)

    def tangent(self, env: Env, tangents: Tangents) -> np.ndarray | None:
        """The exact derivative of the value by forward-mode differentiation of the syntax tree,
        given the names' derivatives ``tangents`` (value.shape + (p,)); None where it is zero.
        abs, min and max take the derivative of the branch they choose (a subgradient at ties)."""
        assert self._dual is not None
        with np.errstate(all="ignore"):
            return self._dual(env, tangents)[1]


def _foreign_character(source: str) -> tuple[int, str] | None:
    """The first character of ``source`` outside printable ASCII (position, character), or None."""
    for i, ch in enumerate(source):
        if not " " <= ch <= "~":
            return i, ch
    return None


def compile_expression(source: str, where: str) -> Expression:
    """Parse ``source``; ``where`` names the spec field for error messages. An expression is
    printable ASCII: Python's parser would fold compatibility characters into other names
    (a full-width letter into its ASCII one) and control characters would reach explanations."""
    if len(source) > MAX_SOURCE:
        raise SpecError(f"expression longer than {MAX_SOURCE} characters", field=where)
    foreign = _foreign_character(source)
    if foreign is not None:
        i, ch = foreign
        name = unicodedata.name(ch, "a control character" if unicodedata.category(ch).startswith("C") else "unnamed")
        raise SpecError(
            f"character U+{ord(ch):04X} ({name}) at position {i}: an expression is written in printable ASCII "
            "(letters, digits, spaces, + - * / ** ( ) [ ] ,)",
            field=where,
        )
    try:
        tree = ast.parse(source, mode="eval")
    except SyntaxError as exc:
        raise SpecError(f"cannot parse expression {source[:60]!r}: {exc.msg}", field=where) from None
    except (RecursionError, MemoryError):
        raise SpecError(f"expression nested deeper than {MAX_DEPTH} levels", field=where) from None
    names: set[str] = set()
    subscripts: set[tuple[str, int]] = set()
    fn = _compile(tree.body, names, subscripts, source, where)
    size = sum(1 for _ in ast.walk(tree.body))
    return Expression(source, frozenset(names), fn, frozenset(subscripts), _compile_dual(tree.body), size)


def _literal(node: ast.Constant, source: str, where: str) -> float:
    """A number literal as a finite float: an integer of more than 308 digits overflows a float,
    and a float literal such as 1e999 reads as infinity."""
    text = ast.get_source_segment(source, node) or ""
    try:
        value = float(node.value)  # type: ignore[arg-type]  # an int or float: the caller checked
    except OverflowError:
        raise SpecError(
            f"the number literal {text[:20]}... ({len(text)} digits) does not fit in a float (at most about 1.8e308)", field=where
        ) from None
    if not math.isfinite(value):
        raise SpecError(f"the number literal {text[:40]!r} is not finite (floats end near 1.8e308)", field=where)
    return value


def _compile(node: ast.AST, names: set[str], subs: set[tuple[str, int]], source: str, where: str, depth: int = 0) -> _Eval:
    if depth > MAX_DEPTH:  # evaluation recurses once per level: keep it far from Python's limit
        raise SpecError(f"expression nested deeper than {MAX_DEPTH} levels", field=where)
    depth += 1
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and not isinstance(node.value, bool):
        value = _literal(node, source, where)
        return lambda env: value  # type: ignore[return-value]
    if isinstance(node, ast.Name):
        name = node.id
        names.add(name)
        return lambda env: env[name]
    if isinstance(node, ast.Subscript) and isinstance(node.value, ast.Name):
        index = node.slice
        if not (
            isinstance(index, ast.Constant) and isinstance(index.value, int) and not isinstance(index.value, bool) and index.value >= 0
        ):
            raise SpecError(f"only non-negative integer subscripts are allowed in {source!r}", field=where)
        name, i = node.value.id, int(index.value)
        names.add(name)
        subs.add((name, i))
        return lambda env: env[name][..., i]
    if isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
        op = _BINOPS[type(node.op)]
        left, right = _compile(node.left, names, subs, source, where, depth), _compile(node.right, names, subs, source, where, depth)
        return lambda env: op(left(env), right(env))
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        inner = _compile(node.operand, names, subs, source, where, depth)
        if isinstance(node.op, ast.USub):
            return lambda env: np.negative(inner(env))
        return inner
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in _FUNCS and not node.keywords:
        func, least, most = _FUNCS[node.func.id]
        if not least <= len(node.args) <= most:
            count = f"{least}" if least == most else f"at least {least}"
            raise SpecError(f"{node.func.id}() takes {count} argument(s), got {len(node.args)} in {source!r}", field=where)
        args = [_compile(a, names, subs, source, where, depth) for a in node.args]
        return lambda env: func(*(a(env) for a in args))
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
        raise SpecError(f"unknown function {node.func.id!r} in {source!r}; allowed: {', '.join(FUNCTIONS)}", field=where)
    raise SpecError(f"unsupported syntax {ast.dump(node)[:40]}... in {source!r}", field=where)


def _col(value: np.ndarray) -> np.ndarray:
    """A value broadcastable against its tangent (one more trailing axis)."""
    return np.asarray(value, dtype=float)[..., None]


def _plus(a: np.ndarray | None, b: np.ndarray | None) -> np.ndarray | None:
    return b if a is None else a if b is None else a + b


def _scale(factor: np.ndarray, t: np.ndarray | None) -> np.ndarray | None:
    return None if t is None else _col(factor) * t


def _choose(take_a: np.ndarray, ta: np.ndarray | None, tb: np.ndarray | None) -> np.ndarray | None:
    if ta is None and tb is None:
        return None
    za = ta if ta is not None else np.zeros_like(tb)
    zb = tb if tb is not None else np.zeros_like(ta)
    return np.where(_col(take_a), za, zb)


def _dual_binop(
    op: type, a: np.ndarray, ta: np.ndarray | None, b: np.ndarray, tb: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray | None]:
    if op is ast.Add:
        return np.add(a, b), _plus(ta, tb)
    if op is ast.Sub:
        return np.subtract(a, b), _plus(ta, None if tb is None else -tb)
    if op is ast.Mult:
        return np.multiply(a, b), _plus(_scale(b, ta), _scale(a, tb))
    if op is ast.Div:
        v = np.divide(a, b)
        return v, _plus(_scale(1.0 / np.asarray(b, dtype=float), ta), _scale(-v / b, tb))
    v = np.power(a, b)  # ast.Pow: d a^b = b a^(b-1) da + a^b ln(a) db
    da = None if ta is None else _scale(np.multiply(b, np.power(a, np.subtract(b, 1.0))), ta)
    db = None if tb is None else _scale(v * np.log(a), tb)
    return v, _plus(da, db)


def _dual_call(name: str, args: list[tuple[np.ndarray, np.ndarray | None]]) -> tuple[np.ndarray, np.ndarray | None]:
    if name == "abs":
        ((a, ta),) = args
        return np.abs(a), _scale(np.sign(a), ta)
    if name == "sqrt":
        ((a, ta),) = args
        v = np.sqrt(a)
        return v, _scale(0.5 / v, ta)
    if name == "hypot":
        (a, ta), (b, tb) = args
        v = np.hypot(a, b)
        return v, _plus(_scale(a / v, ta), _scale(b / v, tb))
    pick = np.less_equal if name == "min" else np.greater_equal  # min / max, folded pairwise
    v, t = args[0]
    for b, tb in args[1:]:
        take = pick(v, b)
        v, t = np.where(take, v, b), _choose(take, t, tb)
    return v, t


def _compile_dual(node: ast.AST) -> _Dual:
    """The (value, tangent) evaluator of a tree :func:`_compile` accepted."""
    if isinstance(node, ast.Constant):
        value = float(node.value)  # type: ignore[arg-type]
        return lambda env, tan: (value, None)  # type: ignore[return-value]
    if isinstance(node, ast.Name):
        name = node.id
        return lambda env, tan: (env[name], tan.get(name))
    if isinstance(node, ast.Subscript) and isinstance(node.value, ast.Name):
        name, i = node.value.id, int(node.slice.value)  # type: ignore[attr-defined]

        def sub(env: Env, tan: Tangents) -> tuple[np.ndarray, np.ndarray | None]:
            t = tan.get(name)
            return env[name][..., i], None if t is None else t[..., i, :]

        return sub
    if isinstance(node, ast.BinOp):
        op, left, right = type(node.op), _compile_dual(node.left), _compile_dual(node.right)
        return lambda env, tan: _dual_binop(op, *left(env, tan), *right(env, tan))
    if isinstance(node, ast.UnaryOp):
        inner = _compile_dual(node.operand)
        if isinstance(node.op, ast.USub):

            def neg(env: Env, tan: Tangents) -> tuple[np.ndarray, np.ndarray | None]:
                v, t = inner(env, tan)
                return np.negative(v), None if t is None else -t

            return neg
        return inner
    assert isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
    fname, args = node.func.id, [_compile_dual(a) for a in node.args]
    return lambda env, tan: _dual_call(fname, [a(env, tan) for a in args])
