"""The live hierarchy as HTML: each awake schema under its parent, the last arbitrations,
and a timeline of the ACTIVE motor schema per level, built from snapshots and trace events."""

from __future__ import annotations

import collections
import html
import math
from collections.abc import Iterable
from typing import Any

from dsh.state import SchemaInfo, State

STATE_COLORS = {
    State.SLEPT: "#9e9e9e",
    State.CHECKING: "#e0a800",
    State.READY: "#1e88e5",
    State.ACTIVE: "#2e7d32",
}
# Timeline colours by position of the child in its level, so a level's schemas differ.
PALETTE = ["#2e7d32", "#e65100", "#c62828", "#1565c0", "#6a1b9a", "#00838f", "#5d4037"]


def active_branch(infos: list[SchemaInfo]) -> set[str]:
    """The ACTIVE motor schemas whose ancestors are all ACTIVE: the branch in control."""
    by_name = {i.name: i for i in infos}
    out = set()
    for i in infos:
        node: SchemaInfo | None = i
        while node is not None and node.kind == "motor" and node.state is State.ACTIVE:
            if node.parent is None:
                out.add(i.name)
                break
            node = by_name.get(node.parent)
    return out


class Rates:
    """Measured iteration rate (Hz, runtime time) per schema, over a sliding window."""

    def __init__(self, window: float = 2.0) -> None:
        self.window = window
        self._history: dict[str, collections.deque[tuple[float, int]]] = {}

    def update(self, t: float, infos: Iterable[SchemaInfo]) -> dict[str, float]:
        rates = {}
        for i in infos:
            h = self._history.setdefault(i.name, collections.deque())
            h.append((t, i.iterations))
            while len(h) > 2 and t - h[1][0] >= self.window:
                h.popleft()
            (t0, n0), (t1, n1) = h[0], h[-1]
            rates[i.name] = (n1 - n0) / (t1 - t0) if t1 > t0 and n1 >= n0 else math.nan
        return rates


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.2f}"
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_fmt(v) for v in value) + "]"
    return str(value)


def hierarchy_html(infos: list[SchemaInfo], rates: dict[str, float]) -> str:
    """Each awake schema indented under its parent, the branch in control highlighted."""
    branch = active_branch(infos)
    rows = []
    for i in infos:
        color = STATE_COLORS.get(i.state, "#000")
        rate = rates.get(i.name, math.nan)
        rate_text = "–" if math.isnan(rate) else f"{rate:.1f} Hz"
        params = ", ".join(f"{k}={_fmt(v)}" for k, v in i.params.items())
        defaults = ", ".join(f"{k}={_fmt(v)}" for k, v in i.defaults.items())
        flags = (" default" if i.default else "") + (" FAULTED" if i.faulted else "")
        style = "font-weight:bold;background:#e8f5e9;" if i.name in branch else ""
        rows.append(
            f'<div data-schema="{html.escape(i.name)}" data-state="{i.state.value}" '
            f'style="margin-left:{i.depth * 14}px;{style}padding:1px 3px;">'
            f'<span style="color:{color}">&#9679;</span> {html.escape(i.name)} '
            f'<span style="color:{color}">{i.state.value}</span>'
            f'<span style="color:#666"> {i.kind[0]} {i.period * 1000:.0f} ms, {rate_text}'
            f"{html.escape(flags)}</span>"
            + (
                f'<div style="color:#666;margin-left:12px">{html.escape(params)}</div>'
                if params
                else ""
            )
            + (
                f'<div class="dsh-defaults" style="color:#999;margin-left:12px">defaults: '
                f"{html.escape(defaults)}</div>"
                if defaults
                else ""
            )
            + (
                f'<div class="dsh-region" style="color:#666;margin-left:12px">region '
                f"{html.escape(i.region)}: {'true' if i.region_value else 'false'}</div>"
                if i.region
                else ""
            )
            + "</div>"
        )
    body = "".join(rows) or "<i>no schema awake</i>"
    return f'<div id="dsh-hierarchy" style="font:12px monospace">{body}</div>'


def arbitrations_html(events: Iterable[dict[str, Any]]) -> str:
    """The last arbitrations, newest first: level, reason, candidates and the winner."""
    rows = []
    for e in events:
        by = e.get("escalated_by") or []
        escalated = f" escalated by {', '.join(map(str, by))}" if by else ""
        candidates = ", ".join(map(str, e.get("candidates") or [])) or "none"
        regions = " ".join(f"{k}={'T' if v else 'F'}" for k, v in (e.get("regions") or {}).items())
        rows.append(
            "<div>"
            f"t={e.get('t', math.nan):.1f} <b>{html.escape(str(e.get('level')))}</b> "
            f"{html.escape(str(e.get('situation', '?')))}{html.escape(escalated)}: "
            f"[{html.escape(candidates)}] &rarr; <b>{html.escape(str(e.get('decision')))}</b>"
            f' <span style="color:#666">by {html.escape(str(e.get("decider")))}; '
            f"{html.escape(regions)}</span></div>"
        )
    body = "".join(rows) or "<i>no arbitration yet</i>"
    return f'<div id="dsh-arbitrations" style="font:12px monospace">{body}</div>'


class Timeline:
    """Which motor schema was ACTIVE at each level (a level is a parent's children), from the
    trace's state events, over the last ``window`` seconds of runtime time."""

    def __init__(self, window: float = 30.0) -> None:
        self.window = window
        self.parents: dict[str, str | None] = {}
        self.motor: set[str] = set()
        # level -> [(start, schema or None)], in time order
        self.spans: dict[str, list[tuple[float, str | None]]] = {}
        self.order: dict[str, list[str]] = {}

    def learn(self, infos: Iterable[SchemaInfo]) -> None:
        for i in infos:
            if i.kind == "motor":
                self.motor.add(i.name)
                self.parents[i.name] = i.parent

    def feed(self, events: Iterable[dict[str, Any]], now: float) -> None:
        for e in events:
            if e.get("type") != "state" or e.get("schema") not in self.motor:
                continue
            name = e["schema"]
            level = self.parents.get(name) or "(root)"
            spans = self.spans.setdefault(level, [])
            if e.get("to") == State.ACTIVE.value:
                spans.append((e["t"], name))
                children = self.order.setdefault(level, [])
                if name not in children:
                    children.append(name)
            elif e.get("from") == State.ACTIVE.value and spans and spans[-1][1] == name:
                spans.append((e["t"], None))
        start = now - self.window
        for spans in self.spans.values():
            while len(spans) > 1 and spans[1][0] <= start:
                spans.pop(0)

    def html(self, now: float) -> str:
        start = now - self.window
        rows = []
        for level, spans in sorted(self.spans.items()):
            bars = []
            for k, (t0, name) in enumerate(spans):
                t1 = spans[k + 1][0] if k + 1 < len(spans) else now
                a, b = max(t0, start), min(t1, now)
                if name is None or b <= a:
                    continue
                color = PALETTE[self.order[level].index(name) % len(PALETTE)]
                left = 100 * (a - start) / self.window
                width = max(0.3, 100 * (b - a) / self.window)
                bars.append(
                    f'<div title="{html.escape(name)} {t0:.1f}-{t1:.1f} s" style="position:'
                    f"absolute;left:{left:.2f}%;width:{width:.2f}%;top:0;bottom:0;"
                    f'background:{color}"></div>'
                )
            legend = " ".join(
                f'<span style="color:{PALETTE[k % len(PALETTE)]}">&#9632; {html.escape(n)}</span>'
                for k, n in enumerate(self.order.get(level, []))
            )
            rows.append(
                f"<div>{html.escape(level)}: {legend}</div>"
                '<div style="position:relative;height:12px;background:#eee;margin-bottom:4px">'
                + "".join(bars)
                + "</div>"
            )
        body = "".join(rows) or "<i>nothing ACTIVE yet</i>"
        return (
            f'<div id="dsh-timeline" style="font:11px monospace">{body}'
            f'<div style="color:#666">last {self.window:.0f} s, to t={now:.1f} s</div></div>'
        )
