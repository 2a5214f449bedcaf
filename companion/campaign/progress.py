"""A small progress bar with ETA on stderr (no dependency): redrawn in place on a terminal, one line every
``every`` runs otherwise (a log file of a background campaign)."""

from __future__ import annotations

import sys
import time


def _hms(s: float) -> str:
    s = max(0, int(round(s)))
    return f"{s // 3600:d}:{s % 3600 // 60:02d}:{s % 60:02d}"


class Progress:
    def __init__(self, total: int, *, done: int = 0, label: str = "campaign", stream=None, every: int = 10,
                 enabled: bool = True, clock=time.monotonic):
        self.total, self.start_done, self.done, self.errors = total, done, done, 0
        self.label, self.stream, self.every, self.enabled, self.clock = label, stream or sys.stderr, every, enabled, clock
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.t0 = clock()

    def eta_s(self) -> float | None:
        ran = self.done - self.start_done
        if ran <= 0:
            return None
        return (self.clock() - self.t0) / ran * (self.total - self.done)

    def text(self) -> str:
        frac = self.done / self.total if self.total else 1.0
        bar = "#" * int(30 * frac)
        eta = self.eta_s()
        rate = (self.done - self.start_done) / max(self.clock() - self.t0, 1e-9) * 60.0
        return (f"{self.label} [{bar:<30}] {self.done}/{self.total} ({100 * frac:.1f}%)"
                f"{f', {self.errors} failed' if self.errors else ''}  {rate:.1f} runs/min  "
                f"elapsed {_hms(self.clock() - self.t0)}  ETA {_hms(eta) if eta is not None else '?'}")

    def update(self, error: bool = False) -> None:
        self.done += 1
        self.errors += bool(error)
        if not self.enabled:
            return
        if self.tty:
            print("\r" + self.text(), end="", file=self.stream, flush=True)
        elif (self.done - self.start_done) % self.every == 0 or self.done == self.total:
            print(self.text(), file=self.stream, flush=True)

    def close(self) -> None:
        if self.enabled and self.tty:
            print(file=self.stream, flush=True)
