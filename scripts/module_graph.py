#!/usr/bin/env python3
"""The import graph of a crate's top-level modules, and its cycles.

A module imports another when its code (outside `#[cfg(test)]` modules and `tests.rs` files)
names `crate::<other>`. Prints one line per module (`module -> imported, ...`), then each cycle
(a strongly connected set of more than one module); exits 1 if there is one.

    python scripts/module_graph.py crates/iil-teach/src
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

CRATE_PATH = re.compile(r"\bcrate::(\w+)")
USE_GROUP = re.compile(r"\buse crate::\{([^;]*)\};", re.S)
GROUP_HEAD = re.compile(r"(?:^|[,{])\s*(\w+)")
TEST_MODULE = re.compile(r"#\[cfg\(test\)\]\s*mod tests\s*\{")


def modules(src: Path) -> dict[str, list[Path]]:
    """Each top-level module of the crate rooted at `src` with its source files."""
    found: dict[str, list[Path]] = {}
    for entry in sorted(src.iterdir()):
        if entry.name in ("lib.rs", "main.rs"):
            continue
        if entry.suffix == ".rs":
            found[entry.stem] = [entry]
        elif entry.is_dir():
            found[entry.name] = sorted(entry.rglob("*.rs"))
    return found


def code_of(path: Path) -> str:
    """The file's code without its test module (a `tests.rs` file is all test)."""
    if path.name == "tests.rs":
        return ""
    return TEST_MODULE.split(path.read_text(), maxsplit=1)[0]


def imports(src: Path) -> dict[str, set[str]]:
    """Which top-level modules each module imports."""
    found = modules(src)
    graph: dict[str, set[str]] = {m: set() for m in found}
    for module, files in found.items():
        for path in files:
            code = code_of(path)
            names = set(CRATE_PATH.findall(code))
            for group in USE_GROUP.findall(code):
                names.update(GROUP_HEAD.findall(group))
            graph[module].update(n for n in names if n in found and n != module)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected sets of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("src", type=Path, help="the crate's src directory")
    args = parser.parse_args()
    graph = imports(args.src)
    for module in sorted(graph):
        print(f"{module} -> {', '.join(sorted(graph[module])) or '(nothing)'}")
    found = cycles(graph)
    for cycle in found:
        print(f"cycle: {' <-> '.join(cycle)}")
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
