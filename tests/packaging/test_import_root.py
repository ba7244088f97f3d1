"""One import root: the repository's rules/ reasoning/ sim/ service/ install as ``execplain.*``
(the light client as ``execplain.client``), and nothing imports the old top-level names."""

from __future__ import annotations

import ast
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
OLD_ROOTS = ("rules", "reasoning", "sim", "service")
SOURCES = [
    p
    for d in ("rules", "reasoning", "sim", "service", "tests", "bench", "docs")
    for p in (ROOT / d).rglob("*.py")
    if "interfaces" not in p.parts
]


def _imported_roots(path: Path) -> set[str]:
    roots = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            roots |= {alias.name.split(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            roots.add(node.module.split(".")[0])
    return roots


def test_no_source_imports_an_old_top_level_name():
    offenders = [str(p.relative_to(ROOT)) for p in SOURCES if _imported_roots(p) & set(OLD_ROOTS)]
    assert offenders == []


def test_the_packages_load_under_execplain_only():
    """Outside the repository (no checkout on the path) every package loads under ``execplain``
    and the old names are not importable."""
    code = (
        "import importlib, sys\n"
        "for m in ('execplain.rules', 'execplain.reasoning', 'execplain.sim', 'execplain.service.cli', 'execplain.client'):\n"
        "    importlib.import_module(m)\n"
        f"assert not [m for m in sys.modules if m.split('.')[0] in {OLD_ROOTS!r}], sorted(sys.modules)\n"
        f"for old in {OLD_ROOTS!r}:\n"
        "    try:\n"
        "        importlib.import_module(old)\n"
        "    except ImportError:\n"
        "        continue\n"
        "    raise SystemExit(f'{old} is importable')\n"
        "print('ok')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], cwd="/", capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stdout + out.stderr


@pytest.mark.slow  # builds a wheel (a few seconds)
def test_the_wheel_holds_one_top_level_package(tmp_path):
    out = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path), str(ROOT)],
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "PIP_NO_INPUT": "1"},
    )
    assert out.returncode == 0, out.stdout + out.stderr
    (wheel,) = tmp_path.glob("execplain-*.whl")
    with zipfile.ZipFile(wheel) as z:
        names = z.namelist()
    assert {n.split("/")[0] for n in names} == {"execplain", next(n.split("/")[0] for n in names if n.endswith(".dist-info/METADATA"))}
    assert not any(n.startswith("execplain/service/client/") for n in names)  # the client is execplain.client, once
    for data in (
        "execplain/rules/lp/checker_v1.lp",
        "execplain/rules/specs/grasp_handle.json",
        "execplain/rules/ontologies/objects.ttl",
        "execplain/client/py.typed",
    ):
        assert data in names
    assert any(n.startswith("execplain/service/seed_data/models/") for n in names)
