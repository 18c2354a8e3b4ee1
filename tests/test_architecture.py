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
