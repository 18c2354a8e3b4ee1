"""Docs that cannot drift (issue 26): every ``python`` block of the README, the getting-started
page and the tutorial runs here, a page's blocks in order in one interpreter as a reader pastes
them, headless (``DSH_HEADLESS=1`` turns every viewer off), in a scratch directory. A block
that is only a fragment says so in its title (``python title="a fragment: ..."``) and is not
run; fragments are few. The tutorial's programs (``examples/tutorial/``) run as files too."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import textwrap
from dataclasses import dataclass
from pathlib import Path

import pytest
from conftest import REPO

PAGES = [
    REPO / "README.md",
    REPO / "docs" / "index.md",
    REPO / "docs" / "getting-started.md",
    *sorted((REPO / "docs" / "tutorial").glob("*.md")),
]
TUTORIAL = sorted((REPO / "examples" / "tutorial").glob("*.py"))
#: At most this many python blocks in all may be fragments (each says why in its title).
MAX_FRAGMENTS = 2

FENCE = re.compile(r"^(?P<indent>[ \t]*)(?P<ticks>`{3,})(?P<info>.*)$")
SNIPPET = re.compile(r'^(?P<indent>[ \t]*)--8<-- "(?P<path>[^":]+)(?::(?P<section>[\w-]+))?"\s*$')
MARKER = re.compile(r"^\s*# --8<-- \[(start|end):[\w-]+\]\s*$")


@dataclass
class Block:
    page: Path
    line: int
    info: str
    code: str

    @property
    def fragment(self) -> bool:
        return "fragment" in self.info

    @property
    def python(self) -> bool:
        return self.info.split()[0:1] == ["python"] if self.info.strip() else False


def snippet(path: str, section: str | None) -> list[str]:
    """What pymdownx.snippets puts in place of ``--8<-- "path:section"``: the file (or the
    lines of one section), without the section markers."""
    lines = (REPO / path).read_text().splitlines()
    if section is not None:
        start = lines.index(f"# --8<-- [start:{section}]")
        end = lines.index(f"# --8<-- [end:{section}]")
        lines = lines[start + 1 : end]
    return [line for line in lines if not MARKER.match(line)]


def expand(lines: list[str]) -> list[str]:
    out: list[str] = []
    for line in lines:
        m = SNIPPET.match(line)
        if m:
            out += [m["indent"] + s if s else "" for s in snippet(m["path"], m["section"])]
        else:
            out.append(line)
    return out


def blocks(page: Path) -> list[Block]:
    """The fenced code blocks of a page (also those indented inside admonitions), in order,
    with the snippets they include expanded."""
    lines = page.read_text().splitlines()
    found: list[Block] = []
    i = 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        indent, ticks, info = m["indent"], m["ticks"], m["info"].strip()
        body: list[str] = []
        j = i + 1
        while j < len(lines) and lines[j].strip() != ticks:
            body.append(lines[j])
            j += 1
        code = textwrap.dedent("\n".join(expand(body)))
        found.append(Block(page, i + 1, info, code if not indent else textwrap.dedent(code)))
        i = j + 1
    return found


#: Runs the blocks given as JSON on stdin, in order, in one namespace; a failure names its
#: block by page and line.
RUNNER = """
import json, sys, traceback
blocks = json.load(sys.stdin)
namespace = {"__name__": "__main__"}
for name, code in blocks:
    try:
        exec(compile(code, name, "exec"), namespace)
    except BaseException:
        traceback.print_exc()
        print(f"FAILED in {name}", file=sys.stderr)
        sys.exit(1)
"""


def run(code_blocks: list[tuple[str, str]], cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "DSH_HEADLESS": "1", "PYTHONPATH": str(REPO / "tests")}
    return subprocess.run(
        [sys.executable, "-c", RUNNER],
        input=json.dumps(code_blocks),
        capture_output=True,
        text=True,
        cwd=cwd,
        env=env,
        timeout=300,
    )


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(REPO)))
def test_the_python_blocks_of_a_page_run_in_order(page: Path, tmp_path: Path) -> None:
    runnable = [b for b in blocks(page) if b.python and not b.fragment]
    named = [(f"{page.relative_to(REPO)}:{b.line}", b.code) for b in runnable]
    if page.name not in ("index.md", "ros2.md"):  # each of the others shows a program
        assert named or any(b.fragment for b in blocks(page)), "a page with no program"
    done = run(named, tmp_path)
    assert done.returncode == 0, done.stderr[-4000:]


def test_fragments_are_few_and_say_so() -> None:
    fragments = [b for p in PAGES for b in blocks(p) if b.python and b.fragment]
    assert len(fragments) <= MAX_FRAGMENTS, [f"{b.page.name}:{b.line}" for b in fragments]
    for b in fragments:
        assert 'title="a fragment: ' in b.info, f"{b.page.name}:{b.line} does not say why"


@pytest.mark.parametrize("program", TUTORIAL, ids=lambda p: p.name)
def test_each_tutorial_program_runs_as_a_file_and_is_on_a_page(
    program: Path, tmp_path: Path
) -> None:
    relative = str(program.relative_to(REPO))
    pages = [p for p in PAGES if f'--8<-- "{relative}' in p.read_text()]
    assert pages, f"{relative} is on no page"
    done = run([(relative, program.read_text())], tmp_path)
    assert done.returncode == 0, done.stderr[-4000:]


def test_a_page_that_includes_a_program_shows_all_of_it() -> None:
    """The sections a page includes cover the program's code, so the page runs the program
    (the file may add checks after the sections: asserts, outside what a reader sees)."""
    for program in TUTORIAL:
        relative = str(program.relative_to(REPO))
        lines = program.read_text().splitlines()
        for page in PAGES:
            text = page.read_text()
            if f'--8<-- "{relative}"' in text:
                continue  # the whole file
            shown = set(re.findall(rf'--8<-- "{re.escape(relative)}:([\w-]+)"', text))
            if not shown:
                continue
            declared = {
                m.group(1) for m in re.finditer(r"# --8<-- \[start:([\w-]+)\]", program.read_text())
            }
            assert shown == declared, f"{page.name} leaves out {sorted(declared - shown)}"
        assert any(MARKER.match(line) for line in lines) or any(
            f'--8<-- "{relative}"' in p.read_text() for p in PAGES
        )


def test_the_snippet_reader_matches_a_section() -> None:
    code = "\n".join(snippet("examples/tutorial/first_program.py", "run"))
    assert code.startswith("robot = SimRobot.create(") and "--8<--" not in code


def test_the_readme_program_is_the_getting_started_program() -> None:
    """The README shows the program of ``examples/tutorial/first_program.py`` inline (GitHub
    has no snippets): the two are the same code."""
    readme = [b.code for b in blocks(REPO / "README.md") if b.python]
    program = "\n".join(snippet("examples/tutorial/first_program.py", None))
    program = program.split('"""', 2)[2].strip()  # without its docstring
    assert readme and readme[0].strip() == program


DOTTED = re.compile(r"`(dsh(?:\.[A-Za-z_]\w*)+)")
#: recording.md names the recordings' message schemas (``dsh.Sonar``), not Python objects.
NAMED_IN = [
    REPO / "README.md",
    *sorted(p for p in (REPO / "docs").glob("*.md") if p.name != "recording.md"),
    *sorted((REPO / "docs" / "tutorial").glob("*.md")),
]


def resolve(dotted: str) -> object:
    """The object a dotted name names: the longest importable module, then attributes."""
    import importlib

    parts = dotted.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj: object = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        for attr in parts[i:]:
            obj = getattr(obj, attr)
        return obj
    raise ImportError(dotted)


def test_every_dsh_name_the_docs_name_resolves() -> None:
    """A reader copies ``dsh.robot.SimRobot`` from the page: each such name imports (the
    README's old ``dsh.robot.SimRobot`` is named nowhere any more; it warns)."""
    missing = []
    for page in NAMED_IN:
        for name in sorted(set(DOTTED.findall(page.read_text()))):
            try:
                resolve(name)
            except (ImportError, AttributeError) as e:
                missing.append(f"{page.relative_to(REPO)}: {name} ({e})")
    assert missing == []


def test_make_docs_fails_on_a_broken_link(tmp_path: Path) -> None:
    """``make docs``'s own command, on a copy of the site's sources with one broken link:
    strict mode refuses it (``--quiet`` would hide the warning from strict mode)."""
    import shlex
    import shutil

    recipe = (REPO / "Makefile").read_text().split("\ndocs:", 1)[1].splitlines()[1].strip()
    assert "--strict" in recipe and "--quiet" not in recipe
    for name in ("docs", "examples"):
        shutil.copytree(REPO / name, tmp_path / name)
    shutil.copy(REPO / "mkdocs.yml", tmp_path)
    (tmp_path / "python").symlink_to(REPO / "python")
    with (tmp_path / "docs" / "concepts.md").open("a") as f:
        f.write("\n[a page that is not there](nosuch.md)\n")
    venv = str(Path(sys.executable).parent.parent)
    words = shlex.split(recipe.replace("$(VENV)", venv))
    assignments = [w for w in words if re.match(r"^[A-Z_0-9]+=", w)]  # DSH_HEADLESS=1 ...
    command = words[len(assignments) :]
    env = {**os.environ, **dict(w.split("=", 1) for w in assignments)}
    done = subprocess.run(command, cwd=tmp_path, env=env, capture_output=True, text=True)
    assert done.returncode != 0
    assert "nosuch.md" in done.stdout + done.stderr
