"""Reading measured vibration CSV files: column mapping, units, sample-rate checks, streaming.

A file holds a header row and columns ``t,x,y`` (time in s, displacements), optionally
``keyphasor``, and ``x2,y2`` for a second probe plane sampled with the first (read for a model
of two planes); other names are mapped with ``columns={"t": "time", "x": "probe_x", ...}``.
The file is read in chunks and cut into windows of a fixed number of samples, so a long
recording never sits in memory whole.  Every problem is a :class:`VibrationFileError` with one
line naming the file and what is wrong.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

#: Displacement units a file may be in, and their size in metres.
UNITS = {"m": 1.0, "mm": 1e-3, "um": 1e-6}
#: Column roles and their default names.
ROLES = ("t", "x", "y", "keyphasor", "x2", "y2")
#: The roles of a second probe plane.
SECOND_PLANE_ROLES = ("x2", "y2")
#: Largest allowed deviation of a time stamp from the uniform grid, in sample periods.
TIME_JITTER = 0.25
#: Rows read per chunk.
CHUNK_ROWS = 100_000
#: Largest relative disagreement between ``fs`` and the ``t`` column.
FS_TOLERANCE = 0.01
#: Largest window (samples): more means a wrong sample rate, not a longer record.
MAX_WINDOW_SAMPLES = 20_000_000


class VibrationFileError(ValueError):
    """A vibration file cannot be used (message: the file and the problem)."""


@dataclass(frozen=True)
class Window:
    """A stretch of a vibration file: x/y in metres, the sample rate, the keyphasor, and x/y
    of a second probe plane when it was read."""

    x: np.ndarray
    y: np.ndarray
    fs: float
    start_s: float
    keyphasor: np.ndarray | None
    x2: np.ndarray | None = None
    y2: np.ndarray | None = None


def parse_column_map(text: str | None) -> dict[str, str]:
    """Column mapping ``"t=time,x=probe_x,y=probe_y"`` -> ``{"t": "time", ...}``.

    Examples
    --------
    >>> parse_column_map("t=time, x=probe_x,y=probe_y")["y"]
    'probe_y'
    """
    mapping = {role: role for role in ROLES}
    if not text:
        return mapping
    for item in text.split(","):
        if "=" not in item:
            raise ValueError(f"column mapping {item.strip()!r} must be ROLE=NAME "
                             f"(roles: {', '.join(ROLES)})")
        role, name = (s.strip() for s in item.split("=", 1))
        if role not in ROLES:
            raise ValueError(f"unknown column role {role!r}; valid: {', '.join(ROLES)}")
        if not name:
            raise ValueError(f"column mapping for {role!r} has no column name")
        mapping[role] = name
    return mapping


def _numeric(chunk: pd.DataFrame, path: Path, first_row: int) -> pd.DataFrame:
    """The chunk as float64, or an error naming the first bad cell."""
    bad = []
    for col in chunk.columns:
        if chunk[col].dtype.kind in "fiu":
            continue
        conv = pd.to_numeric(chunk[col], errors="coerce")
        wrong = conv.isna() & chunk[col].notna()
        if wrong.any():
            i = int(np.flatnonzero(wrong.to_numpy())[0])
            bad.append((i, col, chunk[col].iloc[i]))
        chunk[col] = conv
    if bad:
        i, col, cell = min(bad)
        raise VibrationFileError(f"{path}: row {first_row + i + 2}, column {col!r}: "
                                 f"{str(cell)[:30]!r} is not a number")
    out = chunk.astype(float)
    nan = ~np.isfinite(out.to_numpy())
    if nan.any():
        r, c = np.argwhere(nan)[0]
        count = int(nan[:, c].sum())
        raise VibrationFileError(f"{path}: column {out.columns[c]!r} has {count} missing or "
                                 f"non-finite value(s) from row {first_row + r + 2}")
    return out


def probe_planes(path: str | Path, columns: dict[str, str] | None = None) -> int:
    """Probe planes a vibration CSV file is meant to hold, by its header: 2 when it has a
    column of the second plane (``x2`` or ``y2``, under their names in ``columns``) or
    ``columns`` maps one to another name, else 1 (also for a file that cannot be read:
    reading its windows says why).  A file with only one of the two, or a mapping naming a
    column the file lacks, counts as 2, so that reading it names what is missing."""
    cols = _role_columns(columns)
    if any(cols[r] != r for r in SECOND_PLANE_ROLES):    # mapped to a column of the file's
        return 2
    try:
        names = {c.strip() for c in _header(Path(path))}
    except (OSError, VibrationFileError):
        return 1
    return 2 if any(cols[r] in names for r in SECOND_PLANE_ROLES) else 1


def _role_columns(columns: dict[str, str] | None) -> dict[str, str]:
    """Role -> column name: ``columns`` over the defaults (an unnamed role keeps its own)."""
    return {**parse_column_map(None), **(columns or {})}


def _header(path: Path) -> list[str]:
    """The column names of a CSV file's header row, as written; VibrationFileError when it
    cannot be read as CSV."""
    try:
        header = pd.read_csv(path, nrows=0, skipinitialspace=True)
    except (pd.errors.EmptyDataError, pd.errors.ParserError, UnicodeDecodeError) as exc:
        raise VibrationFileError(f"{path}: not a readable CSV file ({str(exc).splitlines()[0]})"
                                 ) from None
    return [str(c) for c in header.columns]


def read_windows(path: str | Path, *, columns: dict[str, str] | None = None,
                 fs: float | None = None, units: str = "m", window: int,
                 max_windows: int | None = None, chunk_rows: int = CHUNK_ROWS,
                 skip_roles: tuple[str, ...] = (), check_fs: bool = True,
                 planes: int = 1) -> Iterator[Window]:
    """Consecutive windows of ``window`` samples of a vibration CSV file, read in chunks.

    Parameters
    ----------
    path : path
        CSV file with a header row.
    columns : dict, optional
        Role -> column name (:func:`parse_column_map`); default ``t, x, y, keyphasor``.
    fs : float, optional
        Sample rate (Hz).  Without it, the file needs a ``t`` column, uniform to
        :data:`TIME_JITTER` of a sample period and increasing.
    units : {"m", "mm", "um"}
        Unit of ``x`` and ``y``; the windows are in metres.
    window : int
        Samples per window; a shorter tail is dropped (a file shorter than one window yields
        one window with all its samples).
    max_windows : int, optional
        Stop reading after this many windows.
    chunk_rows : int
        Rows read at a time.
    skip_roles : tuple of str
        Optional columns not to read (e.g. ``("keyphasor",)`` when the speed is given).
    check_fs : bool
        With ``fs`` and a ``t`` column, check they agree to :data:`FS_TOLERANCE`.
    planes : {1, 2}
        Probe planes to read: ``x, y``, or also ``x2, y2`` (then required).

    Yields
    ------
    Window
    """
    path = Path(path)
    cols = _role_columns(columns)
    if units not in UNITS:
        raise ValueError(f"unknown units {units!r}; valid: {', '.join(UNITS)}")
    if fs is not None and not (np.isfinite(fs) and fs > 0):
        raise ValueError(f"fs={fs} must be a positive number of Hz")
    if window < 8:
        raise ValueError(f"window={window} must be at least 8 samples")
    if planes not in (1, 2) or isinstance(planes, bool):
        raise ValueError(f"planes={planes!r} must be 1 or 2")
    if not path.is_file():
        raise VibrationFileError(f"{path}: no such file")
    if path.stat().st_size == 0:
        raise VibrationFileError(f"{path}: the file is empty")
    raw_names = _header(path)
    names = [c.strip() for c in raw_names]
    need = ["x", "y"] + (list(SECOND_PLANE_ROLES) if planes == 2 else []) + (
        [] if fs is not None else ["t"])
    missing = [f"{cols[r]!r}" + (f" (as {r})" if cols[r] != r else "")
               for r in need if cols[r] not in names]
    if missing:
        hint = "" if fs is not None or cols["t"] in names else "; or give --fs"
        if planes == 2 and any(cols[r] not in names for r in SECOND_PLANE_ROLES):
            hint += ("; the model reads two probe planes: x2, y2 are the second plane's "
                     "x and y (--columns x2=NAME,y2=NAME)")
        raise VibrationFileError(f"{path}: missing column(s) {', '.join(missing)}; the file "
                                 f"has {', '.join(names) or 'no columns'}{hint}")
    skip = set(skip_roles) | (set(SECOND_PLANE_ROLES) if planes == 1 else set())
    use = {r: cols[r] for r in ROLES if cols[r] in names and r not in skip
           and (r != "t" or fs is None or check_fs)}
    raw_of = {n: raw for n, raw in zip(names, raw_names)}
    scale = UNITS[units]
    if window > MAX_WINDOW_SAMPLES:
        raise VibrationFileError(f"{path}: a window of {window} samples is more than "
                                 f"{MAX_WINDOW_SAMPLES}; check the sample rate")
    try:
        with pd.read_csv(path, usecols=[raw_of[c] for c in use.values()],
                         chunksize=chunk_rows, skipinitialspace=True) as reader:
            yield from _windows(reader, path, use, fs, check_fs, scale, window, max_windows)
    except pd.errors.ParserError as exc:
        raise VibrationFileError(f"{path}: malformed CSV ({str(exc).splitlines()[0]})"
                                 ) from None
    except UnicodeDecodeError:
        raise VibrationFileError(f"{path}: not a text CSV file") from None


def _windows(reader, path: Path, use: dict[str, str], fs, check_fs: bool, scale: float,
             window: int, max_windows: int | None) -> Iterator[Window]:
    buf: dict[str, list[np.ndarray]] = {r: [] for r in use if r != "t"}
    held = row = emitted = 0
    dt = None if fs is None else 1.0 / fs
    t0 = last_t = None
    for chunk in reader:
        if chunk.empty:
            continue
        chunk.columns = [str(c).strip() for c in chunk.columns]
        data = _numeric(chunk, path, row)
        arrays = {r: data[c].to_numpy() for r, c in use.items()}
        t = arrays.pop("t", None)
        if t is not None and fs is not None:
            # the rate is given: the t column only has to agree with it (first chunk)
            if t0 is None and t.size > 1:
                t0 = float(t[0])
                step = float(np.median(np.diff(t)))
                if not step > 0 or abs(step * fs - 1.0) > FS_TOLERANCE:
                    raise VibrationFileError(
                        f"{path}: --fs {fs:g} Hz disagrees with the t column ("
                        + (f"{1 / step:.6g} Hz" if step > 0 else "not increasing")
                        + "); drop --fs, or map t to another column")
        elif t is not None:
            if t0 is None:
                t0, dt = _time_grid(t, path)
            _check_time(t, t0, dt, row, path, prev=last_t)
            last_t = float(t[-1])
        row += len(data)
        for r, a in arrays.items():
            buf[r].append(a)
        held += len(data)
        while held >= window:
            yield _cut(buf, window, scale, 1.0 / dt, emitted * window * dt + (t0 or 0.0))
            held -= window
            emitted += 1
            if max_windows is not None and emitted >= max_windows:
                return
    if row == 0:
        raise VibrationFileError(f"{path}: the file has a header but no data rows")
    if emitted == 0:
        if dt is None:
            raise VibrationFileError(f"{path}: need at least 2 time stamps for the sample "
                                     "rate")
        yield _cut(buf, held, scale, 1.0 / dt, t0 or 0.0)


def _time_grid(t: np.ndarray, path: Path) -> tuple[float, float]:
    if t.size < 2:
        raise VibrationFileError(f"{path}: need at least 2 time stamps for the sample rate")
    idx = np.arange(t.size, dtype=float)       # (increasing is checked by _check_time)
    dt, t0 = np.polyfit(idx, t, 1)
    return float(t0), float(dt)


def _check_time(t: np.ndarray, t0: float, dt: float, first: int, path: Path,
                prev: float | None = None) -> None:
    """Time increasing (from ``prev``, the last stamp of the chunk before) and on the grid."""
    ext = t if prev is None else np.r_[prev, t]
    d = np.diff(ext)
    if np.any(d <= 0):
        i = int(np.flatnonzero(d <= 0)[0])         # ext[i + 1] is the offending stamp
        row = first + i + (2 if prev is None else 1) + 1
        raise VibrationFileError(f"{path}: time is not increasing at row {row} "
                                 f"(t = {ext[i]:.9g} then {ext[i + 1]:.9g})")
    grid = t0 + (first + np.arange(t.size)) * dt
    off = np.abs(t - grid) / dt
    if np.any(off > TIME_JITTER):
        i = int(np.flatnonzero(off > TIME_JITTER)[0])
        raise VibrationFileError(
            f"{path}: time is not uniform at row {first + i + 2} (t = {t[i]:.9g} s is "
            f"{off[i]:.2f} sample periods off the {1 / dt:.6g} Hz grid); resample the file "
            "or give --fs to ignore the t column")


def _cut(buf: dict[str, list[np.ndarray]], n: int, scale: float, fs: float,
         start: float) -> Window:
    parts = {}
    for r, chunks in buf.items():
        a = np.concatenate(chunks) if len(chunks) > 1 else chunks[0]
        parts[r] = a[:n]
        buf[r] = [a[n:]]
    second = {r: parts[r] * scale for r in SECOND_PLANE_ROLES if r in parts}
    return Window(x=parts["x"] * scale, y=parts["y"] * scale, fs=fs, start_s=start,
                  keyphasor=parts.get("keyphasor"), **second)


__all__ = ["ROLES", "SECOND_PLANE_ROLES", "UNITS", "VibrationFileError", "Window",
           "parse_column_map", "probe_planes", "read_windows"]
