"""ARCHITECTURE.md's crate map stays true: every workspace crate, with its Cargo.toml
description, and no crate that is gone; and so do the Python package's layers: which layer
may import which, and no import circles."""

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


def _our_dependencies(member: str) -> set[str]:
    """The crates of ours in ``member``'s ``[dependencies]`` (not its dev-dependencies: a test
    may use what the library must not)."""
    toml = (REPO / member / "Cargo.toml").read_text()
    section = re.search(r"^\[dependencies\]\n(.*?)(?=^\[|\Z)", toml, flags=re.M | re.S)
    assert section, f"no [dependencies] in {member}/Cargo.toml"
    return set(re.findall(r"^(dsh-[\w-]+)\b", section.group(1), flags=re.M))


def test_the_crates_keep_their_one_way_edges() -> None:
    # The core has no interpreter and no robot in it: the bottom crate alone.
    assert _our_dependencies("rust/dsh-core") <= {"dsh-base"}
    # The simulator and the network client stand on the bottom crate and the codecs alone: a
    # program that talks to a robot pulls in no simulator (nor its geometry crates).
    assert _our_dependencies("rust/dsh-sim") <= {"dsh-base"}
    assert _our_dependencies("rust/dsh-net") <= {"dsh-base", "dsh-proto"}
    # A recording reads the simulator through its shared-world trait, not the library schemas.
    assert "dsh-schemas" not in _our_dependencies("rust/dsh-record")
    # Localization needs the network only for the otos robot server, behind its feature.
    toml = (REPO / "rust/dsh-localize/Cargo.toml").read_text()
    assert re.search(r"^dsh-net = \{.*optional = true", toml, flags=re.M)
    assert re.search(r'^otos = \[.*"dep:dsh-net"', toml, flags=re.M)


def _module_of(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _import_graph() -> dict[str, set[str]]:
    """Each module of the package and the modules of the package it imports. Every import
    counts, also those under TYPE_CHECKING or inside a function."""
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
    return graph


def test_no_import_circles_in_the_python_package() -> None:
    """A circle of modules that need each other is one a newcomer cannot read bottom-up."""
    graph = _import_graph()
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


#: The Python package's layers (ARCHITECTURE.md), each a set of module prefixes: a module is
#: in a layer when its name is one of them or starts with one and a dot.
RUNTIME_API = ("dsh._core", "dsh.runtime", "dsh.schema", "dsh.state", "dsh.conflict",
               "dsh.pool", "dsh.errors")  # fmt: skip
ROBOT_SIDE = ("dsh.robot", "dsh.sim", "dsh.behaviors", "dsh.servers")
WATCHING = ("dsh.record", "dsh.viewer", "dsh.snapshot")
EXPERIMENTS = ("dsh.experiments",)


def _in(module: str, layer: tuple[str, ...]) -> bool:
    return any(module == p or module.startswith(p + ".") for p in layer)


def _edges(source: tuple[str, ...], target: tuple[str, ...]) -> list[str]:
    return [
        f"{m} -> {d}"
        for m, deps in sorted(_import_graph().items())
        if _in(m, source)
        for d in sorted(deps)
        if _in(d, target)
    ]


def test_the_runtime_api_imports_nothing_of_the_layers_above_it() -> None:
    # Runtime.record's Recorder (dsh.record, imported when called) is the one way up, to
    # what watches a run: the recorder is typed against dsh.pool, not the runtime.
    assert _edges(RUNTIME_API, ROBOT_SIDE + EXPERIMENTS) == []
    assert _edges(RUNTIME_API, WATCHING) == ["dsh.runtime -> dsh.record"]


def test_the_robot_side_knows_nothing_of_what_watches_it_or_experiments_with_it() -> None:
    assert _edges(ROBOT_SIDE, WATCHING + EXPERIMENTS + ("dsh.cli", "dsh.benchmarks")) == []


def test_record_and_viewer_do_not_import_each_other() -> None:
    # What both need, the snapshot of a run, is dsh.snapshot's, which imports neither.
    assert _edges(("dsh.record",), ("dsh.viewer",)) == []
    assert _edges(("dsh.viewer",), ("dsh.record",)) == []
    assert _edges(("dsh.snapshot",), ("dsh.record", "dsh.viewer")) == []


def test_only_the_command_line_and_the_benchmarks_use_the_experiment_tools() -> None:
    users = {e.split(" -> ")[0] for e in _edges(("dsh",), EXPERIMENTS)}
    assert {u for u in users if not _in(u, EXPERIMENTS + ("dsh.cli", "dsh.benchmarks"))} == set()


# --- One of each in the Rust crates -------------------------------------------------------
#
# The Rust sources are read as text: each rule names the one place a thing may live, and fails
# with every other file that has one.


def _rust_sources(*, library_only: bool = False) -> dict[str, str]:
    """Every .rs file of the workspace (tests and examples too, unless library_only: then only
    what a crate's src/ compiles into its library, without src/bin/)."""
    found = {}
    for top in ("rust", "servers"):
        for path in sorted((REPO / top).rglob("*.rs")):
            rel = path.relative_to(REPO).as_posix()
            if "/target/" in rel:
                continue
            parts = rel.split("/")
            if library_only and (parts[2] != "src" or (len(parts) > 3 and parts[3] == "bin")):
                continue
            found[rel] = path.read_text()
    return found


def _offenders(pattern: str, allowed: tuple[str, ...], **kw: bool) -> list[str]:
    rx = re.compile(pattern, flags=re.M)
    return [
        f"{rel}:{text[: m.start()].count(chr(10)) + 1}: {m.group(0)}"
        for rel, text in _rust_sources(**kw).items()
        if not rel.startswith(allowed)
        for m in rx.finditer(text)
    ]


def test_benchmark_code_lives_in_dsh_bench_only() -> None:
    # dsh-py's one bench module (src/bench/) binds dsh-bench's functions, nothing more, and is
    # compiled with its feature only.
    allowed = ("rust/dsh-bench/", "rust/dsh-py/src/lib.rs")
    assert _offenders(r"^\s*(pub(\(\w+\))?\s+)?mod\s+bench(es|marks?)?\s*[;{]", allowed) == []
    py_lib = (REPO / "rust/dsh-py/src/lib.rs").read_text()
    assert '#[cfg(feature = "bench")]\nmod bench;' in py_lib
    # The simulator's hidden hooks for it are the one exception: hidden, and behind a feature.
    lib = (REPO / "rust/dsh-sim/src/lib.rs").read_text()
    assert '#[cfg(feature = "bench_hooks")]\n#[doc(hidden)]\npub mod bench_hooks;' in lib
    # ... which the shipped build turns on, so `dsh bench` works from an installed dsh.
    py_toml = (REPO / "rust/dsh-py/Cargo.toml").read_text()
    assert re.search(r'^bench = \["dep:dsh-bench"\]$', py_toml, flags=re.M)
    assert re.search(r'^features = \["bench"\]$', (REPO / "pyproject.toml").read_text(), flags=re.M)


def test_one_pose() -> None:
    # Beside the one pose of the code, geometry_msgs/Pose's wire mirror (a quaternion, in
    # ROS field order), converted from and to it at the edge of dsh-ros2 only.
    found = _offenders(r"\b(struct|type|enum)\s+Pose\b", ("rust/dsh-ros2-msgs/src/geometry.rs",))
    assert [f.split(":")[0] for f in found] == ["rust/dsh-sim/src/geometry.rs"], found


def test_poisoned_locks_are_recovered_by_the_one_helper() -> None:
    recoveries = (
        r"\|\s*(\w+)\s*\|\s*\1\s*\.\s*into_inner\(\)"  # unwrap_or_else(|p| p.into_inner())
        r"|\bErr\(\s*(\w+)\s*\)\s*=>\s*\2\s*\.\s*into_inner\(\)"  # Err(p) => p.into_inner()
        r"|\bPoison(ed|Error)\b"
    )
    assert _offenders(recoveries, ("rust/dsh-base/src/sync.rs",)) == []
    assert _offenders(r"\bfn\s+\w*ignoring_poison\b", ("rust/dsh-base/src/sync.rs",)) == []


def test_diagnostics_go_through_the_one_log_shim() -> None:
    """Library code prints nothing itself: a line to stderr goes through dsh_base::log (the
    binaries' usage text and printed addresses, tests and examples may print)."""
    shim = ("rust/dsh-base/src/log.rs",)
    printing = r"\be?print(ln)?!|\bstd::io::stderr\(\)|\bio::stderr\(\)|\bstatic\s+VERBOSE\b"
    assert _offenders(printing, shim, library_only=True) == []
    assert _offenders(r"\bfn\s+set_verbose\b", shim) == []


def test_the_readme_layout_names_every_crate() -> None:
    workspace = (REPO / "Cargo.toml").read_text()
    block = re.search(r"members\s*=\s*\[(.*?)\]", workspace, flags=re.S)
    assert block
    layout = set(re.findall(r"^\| `([\w/-]+)` \|", (REPO / "README.md").read_text(), flags=re.M))
    assert set(re.findall(r'"([^"]+)"', block.group(1))) <= layout
