"""The figure of a sweep: success rate and time to goal, per map and per parameter value.

One row per parameter of the study (one row for a sweep without parameters). On the left,
the success rate of each map at each value of the parameter, the runs of the other
parameters' values pooled, with its 95% Wilson interval; on the right, the median time to
goal of the runs that reached it, with the quartiles. Without parameters the maps are the
x axis. The figure has a fixed size (``size``), so a page layout can count on it.

matplotlib is an optional dependency: ``pip install 'dsh-robotics[plot]'``.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from dsh.errors import DshError
from dsh.experiments.sweep import RunResult, Value

INSTALL = "pip install 'dsh-robotics[plot]'"
DPI = 100
WIDTH = 11.0  # inches
ROW_HEIGHT = 3.4  # inches, per parameter


class PlotUnavailable(DshError, RuntimeError):
    """matplotlib is missing; the message says how to install it."""


def load() -> Any:
    """``matplotlib.pyplot`` on the file-only Agg backend (no display needed)."""
    try:
        import matplotlib
    except ImportError as e:
        raise PlotUnavailable(f"--plot needs matplotlib; install it with: {INSTALL}") from e
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def size(keys: Sequence[str]) -> tuple[int, int]:
    """(width, height) in pixels of the figure of a study of these parameters."""
    rows = max(1, len(keys))
    return round(WIDTH * DPI), round(ROW_HEIGHT * rows * DPI)


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """The Wilson score interval of a success rate k/n (better than k/n ± ... for few runs)."""
    if n == 0:
        return math.nan, math.nan
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def _value(r: RunResult, key: str) -> Value | None:
    return dict(r.params).get(key)


def _panels(
    axes: Any, results: Sequence[RunResult], key: str | None, maps: list[str], legend: bool
) -> None:
    """Success rate (left) and time to goal (right) along ``key``'s values, a bar or a point
    per map at each; along the maps when ``key`` is None."""
    ok_ax, time_ax = axes
    if key is None:
        xs: list[Any] = list(maps)
        series = {"all": {m: [r for r in results if r.map == m] for m in maps}}
    else:
        xs = list(dict.fromkeys(_value(r, key) for r in results))
        series = {
            m: {x: [r for r in results if r.map == m and _value(r, key) == x] for x in xs}
            for m in maps
        }
    width = 0.8 / len(series)
    for j, (name, by_x) in enumerate(series.items()):
        offset = (j - (len(series) - 1) / 2) * width
        pos, rate, low, high, med, q1, q3 = [], [], [], [], [], [], []
        for i, x in enumerate(xs):
            rs = by_x[x]
            if not rs:
                continue
            k = sum(r.ok for r in rs)
            lo, hi = wilson(k, len(rs))
            pos.append(i + offset)
            rate.append(100 * k / len(rs))
            low.append(max(0.0, 100 * (k / len(rs) - lo)))  # >= 0 despite rounding
            high.append(max(0.0, 100 * (hi - k / len(rs))))
            times = sorted(r.sim_time for r in rs if r.ok)
            if len(times) >= 2:
                a, m, b = statistics.quantiles(times, n=4, method="inclusive")
            else:
                a = m = b = times[0] if times else math.nan
            med.append(m)
            q1.append(m - a)
            q3.append(b - m)
        label = None if key is None else name
        ok_ax.bar(pos, rate, width * 0.9, yerr=[low, high], capsize=3, label=label)
        time_ax.errorbar(pos, med, yerr=[q1, q3], fmt="o", capsize=3, label=label)
    for ax in (ok_ax, time_ax):
        ax.set_xticks(range(len(xs)), [str(x) for x in xs])
        ax.set_xlim(-0.5, len(xs) - 0.5)
        ax.set_xlabel("map" if key is None else key)
        ax.grid(axis="y", alpha=0.3)
    ok_ax.set_ylim(0, 105)
    ok_ax.set_ylabel("success rate (%)")
    time_ax.set_ylabel("time to goal (s, median)")
    time_ax.set_ylim(bottom=0)
    if legend and key is not None:
        ok_ax.legend(fontsize="small", loc="lower right")


def draw(
    results: Sequence[RunResult], path: str | Path, keys: Sequence[str], title: str = ""
) -> tuple[int, int]:
    """Write the figure of ``results`` (a study of parameters ``keys``) to ``path`` as PNG;
    returns its size in pixels."""
    plt = load()
    rows: list[str | None] = [*keys] or [None]
    w, h = size(keys)
    fig, axes = plt.subplots(len(rows), 2, figsize=(w / DPI, h / DPI), dpi=DPI, squeeze=False)
    maps = list(dict.fromkeys(r.map for r in results))
    for row, key in enumerate(rows):
        _panels(axes[row], results, key, maps, legend=row == 0)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    # No bbox_inches="tight": that would trim the canvas and the size would not be size().
    fig.savefig(path, dpi=DPI, format="png")
    plt.close(fig)
    return w, h
