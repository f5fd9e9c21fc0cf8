"""iil-teach's top-level modules import each other without cycles, and the teaching contract
and the loop stay where the design puts them (`docs/design.md`)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

ROOT = Path(__file__).resolve().parents[2]
SRC = ROOT / "crates" / "iil-teach" / "src"


def graph_module() -> ModuleType:
    spec = importlib.util.spec_from_file_location("module_graph", ROOT / "scripts" / "module_graph.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["module_graph"] = module
    spec.loader.exec_module(module)
    return module


def test_no_import_cycle_among_top_level_modules() -> None:
    graph = graph_module()
    imports = graph.imports(SRC)
    assert {"contract", "session", "log", "teacher", "run_config", "algorithm"} <= imports.keys()
    assert graph.cycles(imports) == []


def test_the_contract_and_the_loop_import_nothing_above_them() -> None:
    imports = graph_module().imports(SRC)
    assert imports["contract"] <= {"records", "person", "keys"}
    # The loop knows its observers by the contract alone: no transport, no teacher kinds.
    assert not imports["session"] & {"protocol", "daemon", "teacher", "tui"}


def test_the_cycle_finder_finds_a_cycle() -> None:
    graph = graph_module()
    assert graph.cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert graph.cycles({"a": {"b"}, "b": set()}) == []
