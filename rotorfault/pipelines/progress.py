"""A small progress bar for long jobs (records/s and ETA on stderr)."""

from __future__ import annotations

import math
import numbers
import sys
import time
from collections.abc import Callable
from typing import TextIO

#: Seconds between two lines of a progress bar written to a file or pipe (not a terminal).
LINE_INTERVAL_S = 5.0


class ProgressBar:
    """Text progress bar: ``label [#####.....] 40/100 records  12.3 rec/s  ETA 0:00:05``.

    On a terminal the bar redraws in place at every update. Elsewhere (a log file, a pipe)
    it writes a line only when ``interval`` seconds have passed since the start or the last
    line and the count has moved since that line, plus the final line (``done >= total``)
    once: a log gets a few lines per stage, never one per update.

    Parameters
    ----------
    total : int
        Number of units of work.
    label : str
        Prefix.
    stream : file, default sys.stderr
        Where to write.
    unit : str, default "records"
        What is counted.
    interval : float, default :data:`LINE_INTERVAL_S`
        Least seconds between two lines on a stream that is not a terminal; ``math.inf``
        writes the final line only.
    clock : callable, default time.monotonic
        Seconds, for the rate, the ETA and ``interval``.

    Examples
    --------
    >>> import io
    >>> log = io.StringIO()
    >>> bar = ProgressBar(3, label="demo", stream=log)
    >>> for done in (1, 2, 3):
    ...     bar.update(done)
    >>> log.getvalue().count("\\n"), "3/3 records" in log.getvalue()
    (1, True)
    """

    def __init__(self, total: int, label: str = "", stream: TextIO | None = None,
                 unit: str = "records", *, interval: float = LINE_INTERVAL_S,
                 clock: Callable[[], float] = time.monotonic) -> None:
        if not isinstance(interval, numbers.Real) or math.isnan(interval) or interval < 0:
            raise ValueError(f"interval={interval!r} must be a number of seconds >= 0")
        self.total = max(int(total), 1)
        self.label = label
        self.unit = unit
        self.stream = stream if stream is not None else sys.stderr
        self.interval = float(interval)
        self._clock = clock
        self.start = clock()
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._last_line = self.start        # when the last line was written
        self._last_done: int | None = None  # the count it showed
        self._finished = False              # the final line is written

    def update(self, done: int, extra: str = "") -> None:
        """Show ``done`` units finished, with an optional note."""
        if self._finished:
            return
        now = self._clock()
        final = done >= self.total
        if not self.tty and not final and (done == self._last_done
                                           or now - self._last_line < self.interval):
            return
        elapsed = max(now - self.start, 1e-9)
        rate = done / elapsed
        eta = (self.total - done) / rate if rate > 0 else float("inf")
        width = 24
        filled = int(width * min(done / self.total, 1.0))
        eta_txt = "--:--:--" if eta == float("inf") else time.strftime("%H:%M:%S",
                                                                       time.gmtime(eta))
        line = (f"{self.label} [{'#' * filled}{'.' * (width - filled)}] {done}/{self.total} "
                f"{self.unit}  {rate:.1f} {self.unit[:3]}/s  ETA {eta_txt}"
                f"{'  ' + extra if extra else ''}")
        end = "" if self.tty and not final else "\n"
        self.stream.write(("\r" if self.tty else "") + line + end)
        self.stream.flush()
        self._last_line, self._last_done, self._finished = now, done, final


def phase_bars(label: str, phase: str = "twins") -> Callable[..., None]:
    """A ``progress(done, total, *rest)`` callback that draws one :class:`ProgressBar` per
    phase of a job whose count starts again (a dataset's drawn records, then their training
    twins): a new bar, labelled ``"<label>: <phase>"``, whenever the total changes or the
    count goes back.  A third argument is shown as the number flagged."""
    state: dict = {}

    def update(done: int, total: int, *rest) -> None:
        if state.get("total") != total or done < state.get("done", 0):
            state.update(total=total, bar=ProgressBar(
                total, label=label if "bar" not in state else f"{label}: {phase}"))
        state["done"] = done
        state["bar"].update(done, f"{rest[0]} flagged" if rest else "")
    return update

