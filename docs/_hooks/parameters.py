"""mkdocs hook: the parameters each library schema declares (``Schema.parameters``), as a
table per class, in place of the line ``<!-- dsh-parameters -->``: generated from the classes,
so it is the list ``start``, ``wake`` and ``fix_params`` check against."""

from __future__ import annotations

from typing import Any

MARKER = "<!-- dsh-parameters -->"


def _table() -> str:
    import dsh
    import dsh.behaviors

    out = []
    for name in sorted(dsh.behaviors.__all__):
        cls = getattr(dsh.behaviors, name)
        if not (isinstance(cls, type) and issubclass(cls, dsh.Schema)):
            continue
        declared = cls.parameters
        publishes = cls.publishes
        if declared is None and publishes is None:
            continue
        out.append(f"### `{name}`\n")
        if declared is not None:
            if declared:
                out += [
                    "| Parameter | Default | Unit | Types | What it is |",
                    "|---|---|---|---|---|",
                ]
                for key, p in declared.items():
                    default = "" if p.default is None else f"`{p.default!r}`"
                    types = ", ".join(t.__name__ for t in p.types) or "any"
                    out.append(f"| `{key}` | {default} | {p.unit} | {types} | {p.doc} |")
            else:
                out.append("Takes no parameters.")
            out.append("")
        if publishes is not None:
            out.append("Publishes " + ", ".join(f"`{k}`" for k in publishes) + ".\n")
    return "\n".join(out)


def on_page_markdown(markdown: str, page: Any, **_: Any) -> str:
    return markdown.replace(MARKER, _table()) if MARKER in markdown else markdown
