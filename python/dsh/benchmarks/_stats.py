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


def header(title: str, baseline: str = "baseline") -> None:
    print(f"\n{title}", flush=True)
    row("", "dsh", baseline, "ratio")
