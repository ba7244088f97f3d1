"""The Python API: the README's session runs as written, the public names exist and are typed
(mypy), no package has an import cycle, and results are functions of their inputs and seeds."""

from __future__ import annotations

import ast
import json
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from execplain import reasoning, rules
from execplain.reasoning import ExecutionModel, diagnose, explain, export, learn_model, sample_parameters
from execplain.service.cli import main
from tests.conftest import drawer_context

PACKAGE_DIRS = {"rules": "rules", "reasoning": "reasoning", "sim": "sim", "service": "service", "client": "service/client"}

ROOT = Path(__file__).resolve().parents[2]


def readme_python_blocks() -> list[str]:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("## Python API", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```python\n(.*?)```", section, flags=re.S)


def test_readme_session_runs_as_written(tmp_path, monkeypatch, capsys):
    (block,) = readme_python_blocks()
    data = tmp_path / "service" / "seed_data"
    data.mkdir(parents=True)
    shutil.copy(ROOT / "service" / "seed_data" / "experiences.jsonl", data)
    monkeypatch.chdir(tmp_path)
    scope: dict[str, object] = {"__name__": "__readme__"}
    exec(compile(block, "README.md", "exec"), scope)
    out = capsys.readouterr().out
    assert (tmp_path / "out" / "drawer_handle.json").is_file()
    assert "Preconditions of grasp_handle on drawer_handle" in out and "Rejected in mode default" in out
    assert scope["report"].method == "violation" and not scope["why"].accepted  # type: ignore[attr-defined]


def test_public_names():
    for name in ("learn_model", "sample_parameters", "explain", "diagnose", "export"):
        assert callable(getattr(reasoning, name)) and not isinstance(getattr(reasoning, name), type(reasoning))
    for name in ("ExecutionModel", "SampleResult", "Explanation", "Diagnosis"):
        assert isinstance(getattr(reasoning, name), type)
    assert set(reasoning.__all__) <= set(dir(reasoning)) and set(rules.__all__) <= set(dir(rules))
    assert callable(rules.load_action) and callable(rules.read_experiences)


def test_verbs_and_methods_agree(drawer_model, tmp_path):
    ctx, params = drawer_context(), {"dx": -0.12, "dy": 0.0, "dz": 0.05}
    path = tmp_path / "m.json"
    drawer_model.save(path)
    loaded = ExecutionModel.load(path)
    assert loaded.to_json() == drawer_model.to_json() and loaded.program == drawer_model.program
    assert loaded.explain(ctx, params).to_json() == explain(drawer_model, ctx, params).to_json()
    a, b = loaded.diagnose(ctx, params).to_json(), diagnose(drawer_model, ctx, params).to_json()
    assert {k: v for k, v in a.items() if k != "seconds"} == {k: v for k, v in b.items() if k != "seconds"}
    assert [s.parameters for s in loaded.sample(ctx, count=5, seed=2)] == [
        s.parameters for s in sample_parameters(drawer_model, ctx, count=5, seed=2).samples
    ]
    assert loaded.export("pddl") == export(drawer_model, "pddl")


def test_saved_file_is_deterministic_json(drawer_model, tmp_path):
    drawer_model.save(tmp_path / "a.json")
    ExecutionModel.load(tmp_path / "a.json").save(tmp_path / "b.json")
    assert (tmp_path / "a.json").read_bytes() == (tmp_path / "b.json").read_bytes()


def test_load_names_the_file_and_line_of_bad_json(tmp_path):
    bad = tmp_path / "m.json"
    bad.write_text('{"format": "execplain.model",\n oops}')
    with pytest.raises(rules.ModelFormatError, match=r"m\.json: invalid JSON at line 2"):
        ExecutionModel.load(bad)


def test_learning_is_a_function_of_experiences_and_random_state(grasp_spec, drawer_experiences):
    a = learn_model(grasp_spec, drawer_experiences[:40], "drawer_handle", random_state=7)
    b = learn_model(grasp_spec, drawer_experiences[:40], "drawer_handle", random_state=7)
    assert json.dumps(a.to_json(), sort_keys=True) == json.dumps(b.to_json(), sort_keys=True)
    with pytest.raises(rules.InputError, match="random_state"):
        learn_model(grasp_spec, drawer_experiences, "drawer_handle", random_state=-1)


def test_cli_learn_seed_gives_the_same_model(tmp_path, drawer_experiences):
    exps = tmp_path / "e.jsonl"
    exps.write_text("".join(json.dumps(r) + "\n" for r in drawer_experiences[:30]))
    for out in ("a.json", "b.json"):
        assert (
            main(["learn", str(exps), "--action", "grasp_handle", "--object", "drawer_handle", "--seed", "5", "--out", str(tmp_path / out)])
            == 0
        )
    assert (tmp_path / "a.json").read_bytes() == (tmp_path / "b.json").read_bytes()
    assert main(["learn", str(exps), "--action", "grasp_handle", "--seed", "-3", "--out", str(tmp_path / "c.json")]) == 2


def test_diagnosis_does_not_depend_on_the_clock(drawer_model, monkeypatch):
    """Budgets are counts: a machine a hundred seconds slower per call gives the same diagnosis."""
    ctx, params = drawer_context(), {"dx": -0.07, "dy": 0.0, "dz": 0.0}  # accepted: falsification
    normal = diagnose(drawer_model, ctx, params, seed=3).to_json()
    clock = iter(range(0, 10**9, 100))
    monkeypatch.setattr(time, "perf_counter", lambda: float(next(clock)))
    slow = diagnose(drawer_model, ctx, params, seed=3).to_json()
    assert normal["method"] == "falsification" and slow.pop("seconds") > 0
    normal.pop("seconds")
    assert slow == normal


PACKAGES = ("rules", "reasoning", "sim", "service")  # the layers, lowest first: each imports only the ones before it


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _project_modules() -> dict[str, Path]:
    return {_module_name(p): p for package in PACKAGES for p in sorted((ROOT / package).rglob("*.py"))}


def _imports(path: Path, modules: dict[str, Path]) -> set[str]:
    """Project modules that ``path`` imports anywhere (module level, functions, TYPE_CHECKING)."""
    name = _module_name(path)
    here = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = ".".join(here.split(".")[: len(here.split(".")) - (node.level - 1)])
                target = f"{base}.{node.module}" if node.module else base
            else:
                target = node.module or ""
            for alias in node.names:  # `from package import module` imports the module, else a name of the package
                out.add(f"{target}.{alias.name}" if f"{target}.{alias.name}" in modules else target)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
    return out & set(modules)


def test_no_import_cycles_in_the_house():
    """No circle of imports anywhere in the four packages, counting function-local imports (the
    graph farm-studio draws); a circle's error names its files in order."""
    modules = _project_modules()
    graph = {m: _imports(p, modules) - {m} for m, p in modules.items()}
    state: dict[str, int] = {}

    def visit(m: str, stack: list[str]) -> None:
        state[m] = 1
        for n in sorted(graph[m]):
            assert state.get(n) != 1, "import cycle: " + " -> ".join(stack + [m, n])
            if n not in state:
                visit(n, stack + [m])
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m, [])


def _local_imports_without_a_reason(path: Path) -> list[str]:
    """Imports inside a function body with no comment on their line or the line above."""
    lines = path.read_text(encoding="utf-8").splitlines()
    out = []
    for node in ast.walk(ast.parse("\n".join(lines))):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            for sub in ast.walk(node):
                if isinstance(sub, (ast.Import, ast.ImportFrom)):
                    own = " ".join(lines[sub.lineno - 1 : sub.end_lineno])
                    above = sub.lineno - 2  # a comment above a block of imports covers the block
                    while above >= 0 and lines[above].strip().startswith(("from ", "import ")) and "#" not in lines[above]:
                        above -= 1
                    if "#" not in own and not (above >= 0 and lines[above].strip().startswith("#")):
                        out.append(f"{path.relative_to(ROOT)}:{sub.lineno}: {ast.unparse(sub)}")
    return sorted(set(out))


def test_every_function_local_import_says_why():
    """An import inside a function is there to keep start-up light (the CLI, a worker process, a
    benchmark's --help) or because its package is optional; a comment says which. Any other import
    belongs at the top of its module."""
    folders = (*PACKAGES, "bench", "tests")
    missing = [line for folder in folders for p in sorted((ROOT / folder).rglob("*.py")) for line in _local_imports_without_a_reason(p)]
    assert not missing, "function-local imports without a reason:\n" + "\n".join(missing)


@pytest.mark.parametrize("package", PACKAGES)
def test_a_package_imports_only_the_layers_below_it(package):
    """rules <- reasoning <- sim <- service (DESIGN.md: dependencies point one way)."""
    modules = _project_modules()
    allowed = set(PACKAGES[: PACKAGES.index(package) + 1])
    wrong = {
        (m, n) for m, p in modules.items() if m.split(".")[0] == package for n in _imports(p, modules) if n.split(".")[0] not in allowed
    }
    assert not wrong, sorted(wrong)


@pytest.mark.slow  # mypy over every package (minutes without its cache)
def test_mypy_is_clean_on_every_package():
    pytest.importorskip("mypy")
    # mypy cannot follow the editable install's import hook, so it reads the installed layout from
    # a tree of links (execplain/rules -> rules/, ..., execplain/client -> service/client/).
    farm = ROOT / ".mypy_cache" / "layout"
    (farm / "execplain").mkdir(parents=True, exist_ok=True)
    for name, target in PACKAGE_DIRS.items():
        link = farm / "execplain" / name
        if not link.is_symlink():
            link.symlink_to(ROOT / target, target_is_directory=True)
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "mypy",
            "--cache-dir",
            str(ROOT / ".mypy_cache"),
            "--exclude",
            "execplain/service/client/|/interfaces/",
            "-p",
            "execplain",
        ],
        cwd=ROOT,
        env={**os.environ, "MYPYPATH": str(farm)},
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 0, out.stdout + out.stderr
