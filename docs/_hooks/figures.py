"""mkdocs hook: the concepts page's figures, drawn at each build from real runs (so they show
what the code does now), in place of ``<!-- dsh-figure: NAME -->``:

- ``hierarchy``: the live hierarchy of the library's navigate a moment into a run, drawn as
  the paper's figure 1 (motor schemas circles, perceptual ones squares; filled ACTIVE, solid
  CHECKING or READY, dashed SLEPT in the pool);
- ``arbitration``: step 2 of the tutorial (``examples/tutorial/t2_levels.py``) as it ran: the
  front distance over the regions of wander's level, who was ACTIVE, and each arbitration.

Both run under the virtual clock in this process: no viewer, no network.
"""

from __future__ import annotations

import contextlib
import io
import re
from html import escape
from pathlib import Path
from typing import Any

MARKER = re.compile(r"<!-- dsh-figure: (\w+) -->")
REPO = Path(__file__).resolve().parents[2]
INK, MUTED = "#263238", "#90a4ae"
ACTIVE, WAITING = "#00897b", "#ffffff"


def _svg(width: int, height: int, body: list[str], title: str) -> str:
    return (
        f'<div class="dsh-figure"><svg xmlns="http://www.w3.org/2000/svg" role="img" '
        f'viewBox="0 0 {width} {height}" style="max-width:100%;height:auto" '
        f'font-family="sans-serif" font-size="12"><title>{escape(title)}</title>'
        + "".join(body)
        + "</svg></div>"
    )


def _shape(kind: str, state: str, x: float, y: float, label: str) -> list[str]:
    fill = ACTIVE if state == "ACTIVE" else WAITING
    dash = ' stroke-dasharray="4 3"' if state == "SLEPT" else ""
    stroke = MUTED if state == "SLEPT" else INK
    common = f'fill="{fill}" stroke="{stroke}" stroke-width="1.5"{dash}'
    if kind == "motor":
        shape = f'<circle cx="{x:.0f}" cy="{y:.0f}" r="13" {common}/>'
    else:
        shape = f'<rect x="{x - 12:.0f}" y="{y - 12:.0f}" width="24" height="24" {common}/>'
    colour = MUTED if state == "SLEPT" else INK
    text = (
        f'<text x="{x:.0f}" y="{y + 28:.0f}" text-anchor="middle" fill="{colour}">'
        f"{escape(label)}</text>"
    )
    return [shape, text]


def hierarchy() -> str:
    import dsh
    from dsh.behaviors import CameraFrames, GridPlanner, LaserScan, patrol_schemas
    from dsh.robot import SimRobot

    robot = SimRobot.create(seed=0)
    with dsh.Runtime(clock="virtual", seed=0) as rt:
        robot.attach(rt)
        # The patrol pool, with a camera and a laser schema nobody wakes on this errand.
        pool = [*patrol_schemas(robot, GridPlanner.from_world(robot.world)), LaserScan(robot)]
        for schema in [*pool, CameraFrames(robot)]:
            rt.add(schema)
        rt.start("navigate", goal="Lab bench")
        rt.run(6.0)
        awake = [i for i in rt.hierarchy() if not i.name.startswith("sim")]
        kinds = {s.name: s.kind for s in rt}
    rows: dict[int, list[Any]] = {}
    for info in awake:
        rows.setdefault(info.depth, []).append(info)
    slept = sorted(n for n in kinds if n not in {i.name for i in awake} and not n.startswith("sim"))
    width, dy = 760, 80
    height = dy * (len(rows) + 1) + 60
    where: dict[str, tuple[float, float]] = {}
    body: list[str] = []
    for depth, infos in sorted(rows.items()):
        for k, info in enumerate(infos):
            where[info.name] = (width * (k + 1) / (len(infos) + 1), 30 + dy * depth)
    for info in awake:
        if info.parent in where:
            (x0, y0), (x1, y1) = where[info.parent], where[info.name]
            body.append(
                f'<line x1="{x0:.0f}" y1="{y0 + 33:.0f}" x2="{x1:.0f}" y2="{y1 - 13:.0f}" '
                f'stroke="{MUTED}"/>'
            )
    for info in awake:
        body += _shape(info.kind, info.state.value, *where[info.name], info.name)
    y = 30 + dy * len(rows) + 10
    body.append(f'<text x="10" y="{y - 22}" fill="{MUTED}">the pool, SLEPT:</text>')
    for k, name in enumerate(slept):
        body += _shape(kinds[name], "SLEPT", width * (k + 1) / (len(slept) + 1), y, name)
    return _svg(width, height, body, "The live hierarchy of navigate over gotopoint")


def _section(program: str, name: str) -> str:
    lines = program.splitlines()
    a, b = lines.index(f"# --8<-- [start:{name}]"), lines.index(f"# --8<-- [end:{name}]")
    return "\n".join(lines[a + 1 : b])


def arbitration() -> str:
    program = (REPO / "examples" / "tutorial" / "t2_levels.py").read_text()
    namespace: dict[str, Any] = {"__name__": "dsh_figure"}
    for name in ("first", "drive", "wander", "mission"):
        exec(compile(_section(program, name), "t2_levels.py", "exec"), namespace)
    import dsh
    from dsh.robot import SimRobot

    robot = SimRobot.create(seed=0)
    samples: list[tuple[float, float]] = []
    with contextlib.redirect_stdout(io.StringIO()), dsh.Runtime(clock="virtual", seed=0) as rt:
        robot.attach(rt)
        rt.add(namespace["Front"](robot))
        for child, v, w in (("cruise", 0.4, 0.0), ("turn", 0.05, 0.6), ("halt", 0.0, 0.0)):
            rt.add(namespace["Drive"](robot, child, v, w))
        rt.add(namespace["Wander"]("wander"))
        rt.add(namespace["Mission"]("mission"))
        rt.start("mission")
        while rt.now < 40.0:
            rt.run(0.1)
            got = rt.stimulus("front", "distance")
            if got is not None:
                samples.append((rt.now, float(got.value)))
        trace = rt.trace()
    width, left, right, top = 760, 70, 20, 34
    plot_h, row_h = 200, 22
    t_end = 40.0

    def tx(t: float) -> float:
        return left + (width - left - right) * t / t_end

    def dy(d: float) -> float:
        return top + plot_h * (1 - min(d, 2.0) / 2.0)

    body: list[str] = []
    bands = [
        (0.9, 2.0, "#c8e6c9", "cruise"),
        (0.4, 1.0, "#bbdefb", "turn"),
        (0.0, 0.3, "#e0e0e0", "halt"),
        (0.3, 0.4, "#ffcdd2", "gap: absence"),
        (0.9, 1.0, "#9fa8da", "overlap"),
    ]
    for lo, hi, colour, label in bands:
        body.append(
            f'<rect x="{left}" y="{dy(hi):.1f}" width="{width - left - right}" '
            f'height="{dy(lo) - dy(hi):.1f}" fill="{colour}" opacity="0.8"/>'
            f'<text x="{width - right - 4}" y="{(dy(lo) + dy(hi)) / 2 + 4:.1f}" '
            f'text-anchor="end" fill="{INK}">{escape(label)}</text>'
        )
    points = " ".join(f"{tx(t):.1f},{dy(d):.1f}" for t, d in samples)
    body.append(f'<polyline points="{points}" fill="none" stroke="{INK}" stroke-width="1.5"/>')
    for d in (0.0, 0.5, 1.0, 1.5, 2.0):
        body.append(f'<text x="{left - 6}" y="{dy(d) + 4:.1f}" text-anchor="end">{d:g} m</text>')
    body.append(f'<text x="{left}" y="{top - 12}" fill="{INK}">front.distance</text>')
    # Who was ACTIVE in wander's level, from the trace's state events.
    rows = ("cruise", "turn", "halt")
    base = top + plot_h + 30
    since: dict[str, float] = {}
    for e in trace:
        if e["type"] != "state" or e["schema"] not in rows or e["t"] > t_end:
            continue
        if e["to"] == "ACTIVE":
            since[e["schema"]] = e["t"]
        elif e["from"] == "ACTIVE" and e["schema"] in since:
            t0 = since.pop(e["schema"])
            y = base + row_h * rows.index(e["schema"])
            body.append(
                f'<rect x="{tx(t0):.1f}" y="{y}" width="{max(1.0, tx(e["t"]) - tx(t0)):.1f}" '
                f'height="{row_h - 6}" fill="{ACTIVE}"/>'
            )
    for name, t0 in since.items():
        y = base + row_h * rows.index(name)
        body.append(
            f'<rect x="{tx(t0):.1f}" y="{y}" width="{tx(t_end) - tx(t0):.1f}" '
            f'height="{row_h - 6}" fill="{ACTIVE}"/>'
        )
    for k, name in enumerate(rows):
        body.append(
            f'<text x="{left - 6}" y="{base + row_h * k + 12}" text-anchor="end">{name}</text>'
        )
    # Each arbitration: an overlap wander decided (a triangle up), an absence it escalated
    # to the mission (a triangle down).
    marks = base + row_h * len(rows) + 8
    for e in trace:
        if e["type"] != "arbitration" or e["t"] > t_end:
            continue
        x = tx(e["t"])
        if e["situation"] == "overlap":
            shape = f"{x - 5:.1f},{marks + 10} {x + 5:.1f},{marks + 10} {x:.1f},{marks}"
            colour = "#3949ab"
        else:
            shape = f"{x - 5:.1f},{marks} {x + 5:.1f},{marks} {x:.1f},{marks + 10}"
            colour = "#e53935"
        body.append(f'<polygon points="{shape}" fill="{colour}"/>')
    body.append(
        f'<text x="{left - 6}" y="{marks + 10}" text-anchor="end">arbitrations</text>'
        f'<text x="{left}" y="{marks + 30}" fill="#3949ab">▲ overlap, decided by wander</text>'
        f'<text x="{left + 260}" y="{marks + 30}" fill="#e53935">'
        "▼ absence, escalated: decided by mission</text>"
    )
    for t in range(0, int(t_end) + 1, 5):
        body.append(f'<text x="{tx(t):.1f}" y="{marks + 50}" text-anchor="middle">{t} s</text>')
    height = marks + 60
    return _svg(width, height, body, "wander's level as it ran: regions, control, arbitrations")


FIGURES = {"hierarchy": hierarchy, "arbitration": arbitration}


def on_page_markdown(markdown: str, page: Any, **_: Any) -> str:
    return MARKER.sub(lambda m: "\n" + FIGURES[m.group(1)]() + "\n", markdown)
