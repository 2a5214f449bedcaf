"""Speed benchmarks. Each module ``companion/bench/bench_<name>.py`` defines

    def run(quick: bool) -> BenchResult

and ``companion bench`` discovers and runs them all, writing one Markdown
report per benchmark to the output folder (default ``bench/``). Figures are
ratios to the task's period (DESIGN.md budgets), not pass/fail tests.
"""

from __future__ import annotations

import platform
import time
from dataclasses import dataclass, field

import numpy as np


@dataclass
class BenchResult:
    """One benchmark's report: a title, rows of named figures, free notes."""

    name: str
    title: str
    rows: list[dict[str, object]] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    def to_markdown(self) -> str:
        lines = [f"# {self.title}", "", machine_line(), ""]
        if self.rows:
            cols = list(self.rows[0])
            lines.append("| " + " | ".join(cols) + " |")
            lines.append("|" + "---|" * len(cols))
            for row in self.rows:
                lines.append("| " + " | ".join(_fmt(row.get(c, "")) for c in cols) + " |")
            lines.append("")
        lines += self.notes
        return "\n".join(lines) + "\n"


def machine_line() -> str:
    import os

    return (
        f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
        f"numpy {np.__version__}; measured {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}."
    )


def time_calls(fn, repeats: int, warmup: int = 2) -> np.ndarray:
    """Wall-clock seconds of ``repeats`` calls of ``fn()`` after ``warmup`` calls."""
    for _ in range(warmup):
        fn()
    out = np.empty(repeats)
    for i in range(repeats):
        t0 = time.perf_counter()
        fn()
        out[i] = time.perf_counter() - t0
    return out


def summarize(seconds: np.ndarray, period_s: float) -> dict[str, object]:
    """Mean/median/p99/max in ms and the mean as a fraction of the task period."""
    ms = seconds * 1e3
    return {
        "mean ms": float(ms.mean()),
        "median ms": float(np.median(ms)),
        "p99 ms": float(np.percentile(ms, 99)),
        "max ms": float(ms.max()),
        "mean / period": float(seconds.mean() / period_s),
    }


def _fmt(v: object) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)
