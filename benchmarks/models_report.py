"""Output and bookkeeping of ``bench_models.py``: the printed / Markdown report, stage
timings, the work-dir cache log and the scores every section uses."""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np
import pandas as pd

#: One entry per cached item looked up: True when it came from the work dir.
CACHE_LOG: list[bool] = []


def snr_name(snr) -> str:
    return "clean" if snr is None else f"{snr:g} dB"


def exact(Y, P) -> float:
    return float(np.mean(np.all(Y == P, axis=1)))


class Report:
    """Prints sections as they are ready and keeps them for the Markdown file."""

    def __init__(self) -> None:
        self.md: list[str] = []

    def text(self, line: str = "") -> None:
        print(line, flush=True)
        self.md.append(line + "\n")

    def heading(self, title: str) -> None:
        print(f"\n=== {title} ===", flush=True)
        self.md.append(f"\n## {title}\n")

    def table(self, frame: pd.DataFrame, title: str | None = None, note: str | None = None,
              index: bool = False) -> None:
        shown = frame.reset_index() if index else frame
        shown = shown.map(_fmt)
        if title:
            print(f"\n-- {title} --")
            self.md.append(f"\n**{title}**\n")
        print(shown.to_string(index=False), flush=True)
        cols = [str(c) for c in shown.columns]
        rows = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
        rows += ["| " + " | ".join(str(v) for v in r) + " |" for r in shown.to_numpy()]
        self.md.append("\n" + "\n".join(rows) + "\n")
        if note:
            print(note, flush=True)
            self.md.append("\n" + note + "\n")

    def write(self, path: Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
        tmp.write_text("# rotorfault model benchmark\n" + "".join(self.md))
        os.replace(tmp, path)


def _fmt(v):
    if isinstance(v, float | np.floating):
        return "-" if not np.isfinite(v) else f"{v:.3f}"
    return v


class Stages:
    """Wall time of each stage."""

    def __init__(self) -> None:
        self.rows: list[tuple[str, float, str]] = []

    def run(self, name: str, fn, note: str = ""):
        t = time.perf_counter()
        print(f"[{time.strftime('%H:%M:%S')}] {name} ...", flush=True)
        before = len(CACHE_LOG)
        out = fn()
        dt = time.perf_counter() - t
        hits = CACHE_LOG[before:]
        if hits and all(hits):
            note = (note + "; " if note else "") + "from the work-dir cache"
        elif any(hits):
            note = (note + "; " if note else "") + f"{sum(hits)} of {len(hits)} items cached"
        self.rows.append((name, dt, note))
        print(f"[{time.strftime('%H:%M:%S')}] {name}: {dt:.1f} s", flush=True)
        return out

    def frame(self) -> pd.DataFrame:
        return pd.DataFrame(self.rows, columns=["stage", "seconds", "note"])
