"""Signatures stay short: a pipeline with many knobs takes one settings object."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("rules", "reasoning", "sim", "service")
MAX_PARAMETERS = 12
EXPERIMENT_ENTRIES = {"run_experiment", "run_transfer_experiment"}
MAX_EXPERIMENT_PARAMETERS = 6


def _parameters(node: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    """Every parameter a caller can pass (positional, keyword-only, *args, **kwargs), ``self``/``cls`` not counted."""
    a = node.args
    names = [p.arg for p in a.posonlyargs + a.args]
    count = len(names) + len(a.kwonlyargs) + (a.vararg is not None) + (a.kwarg is not None)
    return count - (1 if names[:1] in (["self"], ["cls"]) else 0)


def _functions() -> list[tuple[str, ast.FunctionDef | ast.AsyncFunctionDef]]:
    out = []
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            tree = ast.parse(path.read_text(encoding="utf-8"))
            for node in ast.walk(tree):
                if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    out.append((f"{path.relative_to(ROOT)}:{node.lineno} {node.name}", node))
    return out


def _calls(node: ast.AST, names: set[str]) -> bool:
    return any(isinstance(n, ast.Call) and getattr(n.func, "id", getattr(n.func, "attr", None)) in names for n in ast.walk(node))


def test_no_function_in_the_packages_takes_more_than_twelve_parameters() -> None:
    over = [f"{where} ({_parameters(fn)})" for where, fn in _functions() if _parameters(fn) > MAX_PARAMETERS]
    assert not over, over


def test_the_experiments_and_their_callers_take_at_most_six_parameters() -> None:
    checked = [(where, fn) for where, fn in _functions() if fn.name in EXPERIMENT_ENTRIES or _calls(fn, EXPERIMENT_ENTRIES)]
    assert {fn.name for _, fn in checked} >= EXPERIMENT_ENTRIES | {"run_experiment_job", "_generate_world"}
    over = [f"{where} ({_parameters(fn)})" for where, fn in checked if _parameters(fn) > MAX_EXPERIMENT_PARAMETERS]
    assert not over, over


def test_the_parameter_count_sees_keyword_only_and_variadic_parameters() -> None:
    (fn,) = ast.parse("def f(self, a, /, b, *c, d, e=1, **g): pass").body
    assert isinstance(fn, ast.FunctionDef) and _parameters(fn) == 6
