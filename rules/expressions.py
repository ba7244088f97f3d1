"""Safe, vectorised arithmetic expressions for action specs.

Specs declare quantities such as ``"(handle_min[0] + handle_max[0]) / 2 + dx"`` as text; they are
parsed once with :mod:`ast` (only arithmetic, subscripts by integer and a few functions are
allowed) and evaluated on numpy arrays, one numpy operation per syntax node over all rows.
"""
from __future__ import annotations

import ast
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from .errors import SpecError

__all__ = ["Expression", "compile_expression"]

_BINOPS: dict[type, Callable[[np.ndarray, np.ndarray], np.ndarray]] = {
    ast.Add: np.add,
    ast.Sub: np.subtract,
    ast.Mult: np.multiply,
    ast.Div: np.divide,
    ast.Pow: np.power,
}
_FUNCS: dict[str, Callable[..., np.ndarray]] = {
    "abs": np.abs,
    "sqrt": np.sqrt,
    "min": np.minimum,
    "max": np.maximum,
    "hypot": np.hypot,
}

Env = Mapping[str, np.ndarray]
_Eval = Callable[[Env], np.ndarray]


@dataclass(frozen=True)
class Expression:
    """A compiled expression: its source text, the names it reads and its evaluator."""

    source: str
    names: frozenset[str]
    _fn: _Eval

    def __call__(self, env: Env) -> np.ndarray:
        """Evaluate on an environment of arrays (scalars shaped (n,), vectors (n, d))."""
        return np.asarray(self._fn(env), dtype=float)


def compile_expression(source: str, where: str) -> Expression:
    """Parse ``source``; ``where`` names the spec field for error messages."""
    try:
        tree = ast.parse(source, mode="eval")
    except SyntaxError as exc:
        raise SpecError(f"cannot parse expression {source!r}: {exc.msg}", field=where) from None
    names: set[str] = set()
    fn = _compile(tree.body, names, source, where)
    return Expression(source, frozenset(names), fn)


def _compile(node: ast.AST, names: set[str], source: str, where: str) -> _Eval:
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and not isinstance(node.value, bool):
        value = float(node.value)
        return lambda env: value  # type: ignore[return-value]
    if isinstance(node, ast.Name):
        name = node.id
        names.add(name)
        return lambda env: env[name]
    if isinstance(node, ast.Subscript) and isinstance(node.value, ast.Name):
        index = node.slice
        if not (isinstance(index, ast.Constant) and isinstance(index.value, int)):
            raise SpecError(f"only integer subscripts are allowed in {source!r}", field=where)
        name, i = node.value.id, int(index.value)
        names.add(name)
        return lambda env: env[name][..., i]
    if isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
        op = _BINOPS[type(node.op)]
        left, right = _compile(node.left, names, source, where), _compile(node.right, names, source, where)
        return lambda env: op(left(env), right(env))
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        inner = _compile(node.operand, names, source, where)
        if isinstance(node.op, ast.USub):
            return lambda env: np.negative(inner(env))
        return inner
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in _FUNCS and not node.keywords:
        func = _FUNCS[node.func.id]
        args = [_compile(a, names, source, where) for a in node.args]
        return lambda env: func(*(a(env) for a in args))
    raise SpecError(f"unsupported syntax {ast.dump(node)[:40]}... in {source!r}", field=where)
