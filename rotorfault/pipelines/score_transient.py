"""Scoring run-ups and coast-downs: is a vibration file a transient, and the transient model's
reading of it (the transient branch of ``rotorfault score``).

A file is read as a transient when its speed changes over the file: the median speed of its
last tenth differs from that of its first tenth by more than :data:`TRANSIENT_SPEED_CHANGE`
(relative to the higher).  The speed comes from a ``speed_rpm`` column, else from the
keyphasor pulses; a file with neither is taken as steady (its speed is estimated window by
window, which cannot tell a slow ramp).

- A transient model (card ``kind: transient``, trained by ``rotorfault run`` with a
  ``[transient]`` section) reads the whole file as one run-up (up to
  :data:`MAX_TRANSIENT_SAMPLES` samples): order tracking at the file's speed and the
  features of :mod:`~rotorfault.features.transient`; the result says ``mode = transient``.
  A steady file is refused (one line): the model knows only run-ups and coast-downs.
- A steady model scores windows of a transient file at their own speeds, as any file, and
  the result says ``mode = steady-windows`` with a one-line note that the file is a
  transient (the windows' speeds differ, so the averaged probabilities mix speeds).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .vibration_csv import UNITS, VibrationFileError, parse_column_map, read_windows

#: Relative speed change (first tenth against last tenth) above which a file is a transient.
TRANSIENT_SPEED_CHANGE = 0.10
#: Name of the speed column (rev/min) a run-up file may carry (``rotorfault simulate --run-up``).
SPEED_COLUMN = "speed_rpm"
#: Samples of a transient file read at most.
MAX_TRANSIENT_SAMPLES = 4_000_000
#: Result modes.
MODE_STEADY, MODE_TRANSIENT, MODE_STEADY_WINDOWS = "steady", "transient", "steady-windows"


def _header(path: Path) -> list[str]:
    try:
        return [str(c).strip() for c in pd.read_csv(path, nrows=0,
                                                    skipinitialspace=True).columns]
    except (OSError, pd.errors.EmptyDataError, pd.errors.ParserError, UnicodeDecodeError):
        return []           # the steady reader says what is wrong with the file


def _edge_speeds(keyphasor: np.ndarray, fs: float) -> tuple[np.ndarray, np.ndarray] | None:
    from ..features.order_tracking import keyphasor_edges

    try:
        edges = keyphasor_edges(keyphasor, fs)
    except ValueError:
        return None
    if edges.size < 4:
        return None
    return 0.5 * (edges[1:] + edges[:-1]), 1.0 / np.diff(edges)


def _tenths_change(speed: np.ndarray) -> float:
    """Relative change of the median speed from the first to the last tenth of a file."""
    n = speed.size
    k = max(1, n // 10)
    first, last = float(np.median(speed[:k])), float(np.median(speed[-k:]))
    top = max(abs(first), abs(last))
    return abs(last - first) / top if top > 0 else 0.0


def file_speed_profile(path: str | Path, *, columns: dict[str, str] | None = None,
                       fs: float | None = None) -> dict[str, Any] | None:
    """The speed over a vibration file, from its ``speed_rpm`` column or its keyphasor.

    Parameters
    ----------
    path : path
        CSV file (:mod:`~rotorfault.pipelines.vibration_csv` format).
    columns : dict, optional
        Role -> column mapping (:func:`~rotorfault.pipelines.vibration_csv.parse_column_map`).
    fs : float, optional
        Sample rate (Hz), else from the ``t`` column.

    Returns
    -------
    dict or None
        ``source`` (``"speed_rpm"`` or ``"keyphasor"``), ``change`` (relative change from
        the first to the last tenth), ``first_rpm``, ``last_rpm`` and ``transient`` (change
        above :data:`TRANSIENT_SPEED_CHANGE`); None when the file has no speed column and no
        usable keyphasor.
    """
    p = Path(path)
    cols = parse_column_map(None) if columns is None else columns
    names = _header(p)
    if SPEED_COLUMN in names:
        speed = pd.read_csv(p, usecols=lambda c: str(c).strip() == SPEED_COLUMN,
                            skipinitialspace=True).iloc[:, 0].to_numpy(dtype=float)
        speed = speed[np.isfinite(speed)]
        if speed.size < 10:
            return None
        t = np.arange(speed.size, dtype=float)
        source = SPEED_COLUMN
        rpm = speed
    elif cols["keyphasor"] in names and (fs is not None or cols["t"] in names):
        want = {cols["keyphasor"]} | ({cols["t"]} if fs is None else set())
        frame = pd.read_csv(p, usecols=lambda c: str(c).strip() in want,
                            skipinitialspace=True)
        frame.columns = [str(c).strip() for c in frame.columns]
        kp = frame[cols["keyphasor"]].to_numpy(dtype=float)
        rate = fs
        if rate is None:
            tt = frame[cols["t"]].to_numpy(dtype=float)
            if tt.size < 2 or not np.all(np.isfinite(tt)):
                return None
            step = float(np.median(np.diff(tt)))
            if not step > 0:
                return None
            rate = 1.0 / step
        got = _edge_speeds(kp, rate) if np.all(np.isfinite(kp)) else None
        if got is None:
            return None
        t, hz = got
        source, rpm = "keyphasor", 60.0 * hz
    else:
        return None
    change = _tenths_change(rpm)
    k = max(1, rpm.size // 10)
    return {"source": source, "change": change, "first_rpm": float(np.median(rpm[:k])),
            "last_rpm": float(np.median(rpm[-k:])),
            "transient": bool(change > TRANSIENT_SPEED_CHANGE)}


def transient_note(path: str | Path, profile: dict[str, Any]) -> str:
    """One line for a steady model scoring a transient file."""
    kind = "run-up" if profile["last_rpm"] > profile["first_rpm"] else "coast-down"
    return (f"{Path(path).name} is a transient ({kind} {profile['first_rpm']:.0f} -> "
            f"{profile['last_rpm']:.0f} rpm, from its {profile['source']}): this steady model "
            "scores windows of it at their own speeds; a transient model (rotorfault run with "
            "a [transient] section) reads it as a run-up")


def read_transient(path: str | Path, *, columns: dict[str, str] | None = None,
                   fs: float | None = None, units: str = "m"
                   ) -> tuple[np.ndarray, np.ndarray, float, np.ndarray, str]:
    """The x/y signals of a whole transient file and the speed at each sample.

    Returns
    -------
    x, y : ndarray of shape (n_samples,)
        Metres.
    fs : float
        Sample rate (Hz).
    speed_hz : ndarray of shape (n_samples,)
        Rotation frequency at each sample (from ``speed_rpm``, else the keyphasor's shaft
        angle).
    source : str
        ``"speed_rpm"`` or ``"keyphasor"``.
    """
    from ..features.order_tracking import shaft_angle

    if units not in UNITS:
        raise ValueError(f"unknown units {units!r}; valid: {', '.join(UNITS)}")
    p = Path(path)
    w = next(read_windows(p, columns=columns, fs=fs, units=units,
                          window=MAX_TRANSIENT_SAMPLES, max_windows=1))
    names = _header(p)
    n = w.x.size
    if SPEED_COLUMN in names:
        speed = pd.read_csv(p, usecols=lambda c: str(c).strip() == SPEED_COLUMN,
                            skipinitialspace=True, nrows=n).iloc[:, 0].to_numpy(dtype=float)
        if speed.size != n or not np.all(np.isfinite(speed)) or np.any(speed <= 0):
            raise VibrationFileError(f"{p}: the {SPEED_COLUMN} column must be positive and "
                                     "finite on every row of a transient")
        return w.x, w.y, w.fs, speed / 60.0, SPEED_COLUMN
    if w.keyphasor is None:
        raise VibrationFileError(f"{p}: a transient needs a {SPEED_COLUMN} or keyphasor "
                                 "column")
    angle = shaft_angle(w.fs, keyphasor=w.keyphasor)
    speed = np.gradient(angle) * w.fs / (2 * math.pi)
    if not np.all(np.isfinite(speed)) or np.any(speed <= 0):
        raise VibrationFileError(f"{p}: the keyphasor does not give a positive speed at every "
                                 "sample")
    return w.x, w.y, w.fs, speed, "keyphasor"


def score_transient_into(res: Any, sm: Any, path: str | Path, *, columns=None, fs=None,
                         units: str = "m", fluid: int = 0, evidence: int = 3) -> None:
    """Fill a :class:`~rotorfault.pipelines.score.ScoreResult` with a transient model's
    reading of the whole file (``mode = transient``); ``ValueError`` (one line) for a file
    that is not a transient."""
    from ..features.transient import transient_features
    from ..models.explain import feature_evidence

    if not Path(path).is_file():
        raise VibrationFileError(f"{path}: no such file")
    profile = file_speed_profile(path, columns=columns, fs=fs)
    if profile is None:
        raise ValueError(f"this is a transient model: the file needs a {SPEED_COLUMN} or "
                         "keyphasor column whose speed changes over the file (a run-up or "
                         "coast-down)")
    if not profile["transient"]:
        raise ValueError(f"not a transient: its speed changes by {100 * profile['change']:.1f} "
                         f"% (first to last tenth, from its {profile['source']}), at most "
                         f"{100 * TRANSIENT_SPEED_CHANGE:g} %; this transient model reads "
                         "run-ups and coast-downs only, score it with a steady model")
    x, y, rate, speed, source = read_transient(path, columns=columns, fs=fs, units=units)
    feats = transient_features(x, y, rate, speed)     # no critical in the run: NaN features
    clf = sm.model
    X = pd.DataFrame([feats]).assign(fluid=float(fluid))[list(clf.feature_names_in_)]
    p = clf.predict_proba(X)[0]
    res.mode = MODE_TRANSIENT
    res.n_windows = 1
    res.fs_hz = rate
    res.features_fs_hz = rate
    res.duration_s = x.size / rate
    res.speed_rpm = float(np.median(speed) * 60.0)
    res.speed_source = f"{source} ({profile['first_rpm']:.0f} -> {profile['last_rpm']:.0f} rpm)"
    res.critical_rpm = float(feats["tr_critical_hz"] * 60.0)
    res.proba = {lab: float(v) for lab, v in zip(sm.labels, p)}
    res.decision = {lab: int(v >= t) for lab, v, t in zip(sm.labels, p, clf.thresholds_)}
    if evidence:
        present = [bool(res.decision[lab]) for lab in sm.labels]
        ev = feature_evidence(clf, X, top=evidence, present=present, exclude=("fluid",))[0]
        res.evidence = {lab: [str(e) for e in items] for lab, items in ev.items()
                        if res.decision[lab] and items}


__all__ = ["MODE_STEADY", "MODE_STEADY_WINDOWS", "MODE_TRANSIENT", "SPEED_COLUMN",
           "TRANSIENT_SPEED_CHANGE", "file_speed_profile", "read_transient",
           "score_transient_into", "transient_note"]
