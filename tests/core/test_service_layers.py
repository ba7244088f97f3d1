"""Inside the service, imports point down: the store knows nothing of jobs or routes, and the
subcommands nothing of the command line that lists them."""

from __future__ import annotations

from tests.core.test_api import _imports, _project_modules


def _imports_of(prefix: str) -> dict[str, set[str]]:
    modules = _project_modules()
    return {m: _imports(p, modules) for m, p in modules.items() if m == prefix or m.startswith(prefix + ".")}


def test_the_store_imports_only_the_store_within_the_service() -> None:
    wrong = {
        (m, n)
        for m, ns in _imports_of("service.store").items()
        for n in ns
        if n.startswith("service.") and not n.startswith("service.store")
    }
    assert not wrong, sorted(wrong)


def test_no_subcommand_imports_the_command_line() -> None:
    wrong = {m for m, ns in _imports_of("service.commands").items() if "service.cli" in ns}
    assert not wrong, sorted(wrong)


def test_the_command_line_imports_its_subcommands_where_the_import_graph_sees_them() -> None:
    (cli,) = _imports_of("service.cli").values()
    assert {"service.commands.core", "service.commands.experiment", "service.commands.serve"} <= cli
