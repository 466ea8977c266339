"""CSV files of one record: header ``t,x,y`` (seconds, metres), optional ``x2,y2`` (a second
probe plane) and ``keyphasor``."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .._files import atomic_write
from ..features.dataset import PRESET_PLANE_PAIR
from ..simulate.records import CHANNELS

#: Probe planes a CSV can be taken from.
PROBES = ("disk", "journal", "housing")
#: The two planes a two-plane CSV holds (``x, y`` of the first, ``x2, y2`` of the second).
PLANE_PAIRS = (PRESET_PLANE_PAIR,)


def probe_xy(signals: np.ndarray, probe: str, channels=CHANNELS) -> tuple[np.ndarray, np.ndarray]:
    """x and y signals of a probe plane from a record's channels (shape ``(n_ch, n)``).

    The housing moves only vertically in the model, so its x is zero.

    Examples
    --------
    >>> sig = np.arange(10.0).reshape(5, 2)
    >>> probe_xy(sig, "journal")
    (array([4., 5.]), array([6., 7.]))
    """
    if probe not in PROBES:
        raise ValueError(f"unknown probe {probe!r}; valid: {', '.join(PROBES)}")
    channels = list(channels)
    y = signals[channels.index(f"{probe}_y")]
    x = (signals[channels.index(f"{probe}_x")] if f"{probe}_x" in channels
         else np.zeros_like(y))
    return x, y


def write_record_csv(path: str | Path, t: np.ndarray, x: np.ndarray, y: np.ndarray, *,
                     keyphasor: np.ndarray | None = None,
                     second_plane: tuple[np.ndarray, np.ndarray] | None = None) -> None:
    """Write one record atomically (temporary file, then rename); ``second_plane`` (x, y of a
    second probe plane) adds the ``x2,y2`` columns a two-plane model reads."""
    path = Path(path)
    second = list(second_plane) if second_plane is not None else []
    cols = [t, x, y] + second + ([keyphasor] if keyphasor is not None else [])
    header = ("t,x,y" + (",x2,y2" if second else "")
              + (",keyphasor" if keyphasor is not None else ""))
    data = np.column_stack(cols)
    fmt = (["%.7f", "%.9e", "%.9e"] + ["%.9e"] * len(second)
           + (["%g"] if keyphasor is not None else []))
    atomic_write(path, lambda tmp: np.savetxt(tmp, data, delimiter=",", header=header,
                                              comments="", fmt=fmt))
