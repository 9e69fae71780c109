"""A plain text progress bar on stderr (no dependency): redrawn on a terminal, one line in a log."""
from __future__ import annotations

import sys
import time


class Progress:
    """``with Progress(total, label) as p: p.update(k)`` — redraws at most 10 times a second."""

    def __init__(self, total: int, label: str = "", enabled: bool = True, stream=None, width: int = 30):
        self.total = max(int(total), 1)
        self.label = label
        self.stream = stream or sys.stderr
        # the bar is redrawn with carriage returns: only on a terminal; a log gets one line at the end
        tty = getattr(self.stream, "isatty", lambda: False)()
        self.enabled = enabled and tty
        self.log_line = enabled and not tty
        self.width = width
        self._last = 0.0
        self._t0 = time.perf_counter()

    def update(self, done: int) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if done < self.total and now - self._last < 0.1:
            return
        self._last = now
        frac = min(done / self.total, 1.0)
        bar = "#" * int(frac * self.width)
        self.stream.write(f"\r{self.label} [{bar:<{self.width}}] {100 * frac:5.1f}% "
                          f"{now - self._t0:5.1f} s")
        self.stream.flush()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if self.log_line and exc[0] is None:
            self.stream.write(f"{self.label}: done in {time.perf_counter() - self._t0:.1f} s\n")
            self.stream.flush()
        if self.enabled:
            self.update(self.total)
            self.stream.write("\n")
            self.stream.flush()
        return False
