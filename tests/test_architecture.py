"""ARCHITECTURE.md's crate map stays true: every workspace crate, with its Cargo.toml
description, and no crate that is gone."""

from __future__ import annotations

import re
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def _field(toml: str, key: str) -> str:
    found = re.search(rf'^{key}\s*=\s*"(.*)"', toml, flags=re.M)
    assert found, f"no {key} in a Cargo.toml"
    return found.group(1)


def test_the_crate_map_names_every_crate_with_its_description() -> None:
    workspace = (REPO / "Cargo.toml").read_text()
    block = re.search(r"members\s*=\s*\[(.*?)\]", workspace, flags=re.S)
    assert block
    members = re.findall(r'"([^"]+)"', block.group(1))
    crates = {}
    for member in members:
        toml = (REPO / member / "Cargo.toml").read_text()
        crates[_field(toml, "name")] = _field(toml, "description")
    text = (REPO / "ARCHITECTURE.md").read_text()
    table = dict(re.findall(r"^\| `([\w-]+)` \| (.+?) \|$", text, flags=re.M))
    assert len(crates) >= 9
    assert table == crates


def _module_of(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def test_no_import_circles_in_the_python_package() -> None:
    """Every import counts, also those under TYPE_CHECKING or inside a function: a circle of
    modules that need each other is one a newcomer cannot read bottom-up."""
    import ast

    root = REPO / "python"
    modules = {_module_of(p, root): p for p in (root / "dsh").rglob("*.py")}
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        deps: set[str] = set()
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text())):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    up = package.split(".")[: len(package.split(".")) - node.level + 1]
                    base = ".".join(up + ([base] if base else []))
                # ``from pkg import sub`` needs the submodule; ``from pkg import name`` the
                # package (its ``__init__``).
                targets = [
                    f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base
                    for a in node.names
                ]
            for t in targets:
                while t and t not in modules:
                    t = t.rpartition(".")[0]
                if t and t != name and not (t == "dsh" and name.startswith("dsh.")):
                    deps.add(t)
        graph[name] = deps
    # A depth-first search for a back edge.
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m: str) -> None:
        state[m] = 1
        stack.append(m)
        for d in sorted(graph[m]):
            if state.get(d) == 1:
                circle = stack[stack.index(d) :] + [d]
                raise AssertionError("import circle: " + " -> ".join(circle))
            if d not in state:
                visit(d)
        stack.pop()
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m)
