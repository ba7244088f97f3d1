"""The relation grounding of one action compiled to one Python function (eq. 8-10, S = r(E)).

:func:`execplain.rules.relations.ground` evaluates every expression node as a closure over an environment
dict. Here the spec's definitions and relation quantities are translated once into the source of
one function per action: the subexpressions that read only the context are computed once per
context (numpy float64 scalars, the same operations as the (1,)-shaped arrays of the plain path),
the rest once per call on the parameter columns, and the codes are set one comparison per
operator kind over all its relations. The codes are bit for bit those of the plain path (the
same floating-point operations in the same order); specs the translation does not cover (a
vector context field used whole) keep the plain path (:func:`compile_grounding` returns None).
"""

from __future__ import annotations

import ast
import re
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from execplain.rules.spec import ActionSpec

__all__ = ["compile_grounding", "ContextGrounding"]

ContextGrounding = Callable[[np.ndarray], np.ndarray]  # parameter rows (n, p) -> codes (n, k)
_BIN = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/"}
_FUNCS = {"abs": "np.abs", "sqrt": "np.sqrt", "hypot": "np.hypot"}
_OPS = ("<", "<=", ">", ">=", "abs<=", "abs<")


class _Unsupported(Exception):
    pass


class _Translator:
    """Translates expressions to code; context-only subexpressions go to ``bind`` lines."""

    def __init__(self, spec: ActionSpec) -> None:
        self.sizes = {f.name: f.size for f in spec.context}
        self.params = {n: j for j, n in enumerate(spec.parameter_names)}
        self.defs: dict[str, bool] = {}  # definition name -> whether it is context-only
        self.bind: list[str] = []  # per-context lines (np.float64 scalars)
        self.call: list[str] = []  # per-call lines (arrays over the rows)
        self._k = 0

    def const(self, code: str) -> str:
        name = f"k{self._k}"
        self._k += 1
        self.bind.append(f"{name} = {code}")
        return name

    def expr(self, node: ast.AST) -> tuple[str, bool]:
        """(code, context-only) for one node; context-only code is hoisted into ``bind``."""
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and not isinstance(node.value, bool):
            return self.const(f"np.float64({float(node.value)!r})"), True
        if isinstance(node, ast.Name):
            n = node.id
            if n in self.params:
                return f"p{self.params[n]}", False
            if n in self.defs:
                return f"d_{n}", self.defs[n]
            if self.sizes.get(n) == 1:
                return self.const(f"ctx[{n!r}].reshape(-1)[0]"), True
            raise _Unsupported(n)
        if isinstance(node, ast.Subscript) and isinstance(node.value, ast.Name) and isinstance(node.slice, ast.Constant):
            n, i = node.value.id, int(node.slice.value)  # type: ignore[arg-type]
            if n in self.sizes:
                return self.const(f"ctx[{n!r}][0, {i}]" if self.sizes[n] > 1 else f"ctx[{n!r}].reshape(-1)[{i}]"), True
            raise _Unsupported(n)
        if isinstance(node, ast.BinOp) and (type(node.op) in _BIN or isinstance(node.op, ast.Pow)):
            (a, ca), (b, cb) = self.expr(node.left), self.expr(node.right)
            code = f"np.power({a}, {b})" if isinstance(node.op, ast.Pow) else f"({a} {_BIN[type(node.op)]} {b})"
            return self._emit(code, ca and cb)
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            a, ca = self.expr(node.operand)
            return self._emit(f"np.negative({a})", ca) if isinstance(node.op, ast.USub) else (a, ca)
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and not node.keywords:
            args = [self.expr(a) for a in node.args]
            constant = all(c for _, c in args)
            f = node.func.id
            if f in _FUNCS:
                return self._emit(f"{_FUNCS[f]}({', '.join(a for a, _ in args)})", constant)
            if f in ("min", "max"):  # folded pairwise, as rules.expressions does
                code = args[0][0]
                for a, _ in args[1:]:
                    code = f"np.{'minimum' if f == 'min' else 'maximum'}({code}, {a})"
                return self._emit(code, constant)
        raise _Unsupported(ast.dump(node)[:40])

    def _emit(self, code: str, constant: bool) -> tuple[str, bool]:
        if constant:
            return self.const(code), True
        name = f"v{self._k}"
        self._k += 1
        self.call.append(f"{name} = {code}")
        return name, False


def compile_grounding(
    spec: ActionSpec, relations: Sequence[int] | None = None
) -> Callable[[Mapping[str, np.ndarray]], ContextGrounding] | None:
    """``bind(context)`` for a parsed context (:func:`execplain.rules.experiences.parse_context`), giving
    ``ground(P)``: the codes (n, k) of parameter rows P (n, p), equal to
    ``rules.relations.ground(spec, environment(spec, context, P))``, or only the columns of
    ``relations`` (indices, in that order; only what they read is computed); None where the spec
    uses a construct the translation does not cover."""
    t = _Translator(spec)
    try:
        for name, e in spec.definitions:
            code, constant = t.expr(ast.parse(e.source, mode="eval").body)
            (t.bind if constant else t.call).append(f"d_{name} = {code}")
            t.defs[name] = constant
        wanted = list(range(len(spec.relations))) if relations is None else [int(j) for j in relations]
        quantities = [t.expr(ast.parse(spec.relations[j].expr.source, mode="eval").body) for j in wanted]
    except (_Unsupported, SyntaxError, ValueError, TypeError, IndexError):
        return None
    k = len(wanted)
    rels = [spec.relations[j] for j in wanted]
    lines = ["def bind(ctx):", *(f"    {b}" for b in t.bind), "    def ground(P):", "        n = P.shape[0]"]
    lines += [f"        p{j} = P[:, {j}]" for j in range(len(spec.parameters))]
    lines += [f"        {c}" for c in _needed(t.call, [code for code, _ in quantities])]
    # column-major: each relation's quantity and code is one contiguous column
    lines += [f"        Q = np.empty((n, {k}), order='F')"]
    lines += [f"        Q[:, {j}] = {code}" for j, (code, _) in enumerate(quantities)]
    lines += [f"        S = np.empty((n, {k}), dtype=DTYPE, order='F')"]
    env: dict[str, Any] = {"np": np, "DTYPE": spec.code_dtype}
    for o, op in enumerate(_OPS):
        idx = [j for j, r in enumerate(rels) if r.op == op]
        if len(idx) == 1:  # one relation of this kind: its column directly
            j = idx[0]
            env[f"T{o}"] = float(rels[j].threshold)  # type: ignore[arg-type]
            q = f"np.abs(Q[:, {j}])" if op.startswith("abs") else f"Q[:, {j}]"
            lines.append(f"        S[:, {j}] = {q} {op.removeprefix('abs')} T{o}")
        elif idx:
            env[f"I{o}"] = np.asarray(idx)
            env[f"T{o}"] = np.asarray([rels[j].threshold for j in idx], dtype=float)
            q = f"np.abs(Q[:, I{o}])" if op.startswith("abs") else f"Q[:, I{o}]"
            lines.append(f"        S[:, I{o}] = {q} {op.removeprefix('abs')} T{o}")
    for j, r in enumerate(rels):
        if r.op is None:
            env[f"C{j}"] = np.asarray(r.cuts)
            lines.append(f"        S[:, {j}] = np.searchsorted(C{j}, Q[:, {j}], side='right')")
    lines += ["        return S", "    return ground"]
    exec(compile("\n".join(lines), f"<grounding of {spec.name}>", "exec"), env)  # the spec's own checked expressions only
    bind: Callable[[Mapping[str, np.ndarray]], ContextGrounding] = env["bind"]
    return bind


_NAME = re.compile(r"\b(?:v\d+|d_\w+)\b")


def _needed(lines: list[str], outputs: list[str]) -> list[str]:
    """The per-call lines (``name = code``, in order) that the output expressions read, directly or not."""
    need = set(_NAME.findall(" ".join(outputs)))
    keep = []
    for line in reversed(lines):
        name, code = line.split(" = ", 1)
        if name in need:
            keep.append(line)
            need.update(_NAME.findall(code))
    return keep[::-1]
