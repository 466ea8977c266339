"""A small progress bar for long jobs (records/s and ETA on stderr)."""

from __future__ import annotations

import sys
import time
from typing import TextIO


class ProgressBar:
    """Text progress bar: ``label [#####.....] 40/100 records  12.3 rec/s  ETA 0:00:05``.

    Parameters
    ----------
    total : int
        Number of units of work.
    label : str
        Prefix.
    stream : file, default sys.stderr
        Where to write; on a terminal the bar redraws in place, otherwise one line per update.
    """

    def __init__(self, total: int, label: str = "", stream: TextIO | None = None,
                 unit: str = "records") -> None:
        self.total = max(int(total), 1)
        self.label = label
        self.unit = unit
        self.stream = stream if stream is not None else sys.stderr
        self.start = time.monotonic()
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())

    def update(self, done: int, extra: str = "") -> None:
        """Show ``done`` units finished, with an optional note."""
        elapsed = max(time.monotonic() - self.start, 1e-9)
        rate = done / elapsed
        eta = (self.total - done) / rate if rate > 0 else float("inf")
        width = 24
        filled = int(width * min(done / self.total, 1.0))
        eta_txt = "--:--:--" if eta == float("inf") else time.strftime("%H:%M:%S",
                                                                       time.gmtime(eta))
        line = (f"{self.label} [{'#' * filled}{'.' * (width - filled)}] {done}/{self.total} "
                f"{self.unit}  {rate:.1f} {self.unit[:3]}/s  ETA {eta_txt}"
                f"{'  ' + extra if extra else ''}")
        end = "" if self.tty and done < self.total else "\n"
        self.stream.write(("\r" if self.tty else "") + line + end)
        self.stream.flush()
