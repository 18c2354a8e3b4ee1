"""Small helpers shared by the benchmarks: quantiles, resident memory, printing."""

from __future__ import annotations


def quantile(samples: list[float], q: float) -> float:
    if not samples:
        return float("nan")
    ordered = sorted(samples)
    return ordered[round((len(ordered) - 1) * q)]


def rss_bytes() -> int:
    """Resident set size of this process."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) * 1024
    return 0


def row(label: str, ours: str, baseline: str = "", ratio: str = "") -> None:
    print(f"  {label:44s} {ours:>16s} {baseline:>16s} {ratio:>10s}", flush=True)


def header(title: str, baseline: str = "baseline", ours: str = "dsh") -> None:
    print(f"\n{title}", flush=True)
    row("", ours, baseline, "ratio")


class Report:
    """A benchmark's figures: rows on the terminal, or with ``--json`` one JSON object with
    every figure (printed by ``finish``), so that runs can be compared across changes."""

    def __init__(self, title: str, as_json: bool) -> None:
        self.as_json = as_json
        self.figures: dict[str, object] = {"benchmark": title}
        if not as_json:
            print(title, flush=True)

    def header(self, title: str, baseline: str = "baseline", ours: str = "dsh") -> None:
        if not self.as_json:
            header(title, baseline, ours)

    def row(
        self,
        label: str,
        ours: str = "",
        baseline: str = "",
        ratio: str = "",
        figures: dict[str, object] | None = None,
    ) -> None:
        """One line; ``figures`` are the numbers behind it, under their JSON keys."""
        self.figures.update(figures or {})
        if not self.as_json:
            row(label, ours, baseline, ratio)

    def note(self, text: str) -> None:
        if not self.as_json:
            print(text, flush=True)

    def finish(self) -> None:
        if self.as_json:
            import json

            print(json.dumps(self.figures, indent=1, sort_keys=True), flush=True)
