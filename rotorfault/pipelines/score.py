"""Scoring measured vibration files with a trained model (the API behind ``rotorfault score``).

Each file is read in windows as long as the model's training records
(:func:`~rotorfault.pipelines.vibration_csv.read_windows`), each window is featurised at its
own speed (given, from the keyphasor, or estimated), the fault probabilities are averaged over
the windows, and the decision is the average against the model's per-label threshold.  A bad
file gives a :class:`ScoreResult` with ``error`` set; it never stops the batch.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from ..features.speed import estimate_speed, speed_from_keyphasor
from ..features.table import extract_features
from ..models.explain import feature_evidence
from ..models.feature_classifier import FeatureClassifier
from ..models.persistence import ModelFileError, load, read_card
from .vibration_csv import UNITS, VibrationFileError, read_windows

#: Windows scored per file at most (a longer recording is cut there).
MAX_WINDOWS = 8
#: Revolutions a window must hold when the model's card does not say.
DEFAULT_MIN_REVOLUTIONS = 8.0
#: Record length (s) assumed when the model's card does not say.
DEFAULT_RECORD_S = 1.0


@dataclass
class ScoreResult:
    """Outcome of scoring one file."""

    file: str
    labels: list[str]
    error: str | None = None
    speed_rpm: float = math.nan
    speed_source: str = ""
    fs_hz: float = math.nan
    n_windows: int = 0
    duration_s: float = 0.0
    proba: dict[str, float] = field(default_factory=dict)
    decision: dict[str, int] = field(default_factory=dict)
    evidence: dict[str, list[str]] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.error is None

    def faults(self) -> str:
        """The faults found, ``+``-joined, or ``none``."""
        return "+".join(lab for lab in self.labels if self.decision.get(lab)) or "none"

    def evidence_text(self) -> str:
        """One line: ``crack: x_ratio_2x = 0.31 (typical 0.02); rub: ...``."""
        parts = [f"{lab}: " + ", ".join(items) for lab, items in self.evidence.items() if items]
        return "; ".join(parts)

    def to_dict(self) -> dict:
        return {"file": self.file, "ok": self.ok, "error": self.error,
                "speed_rpm": None if math.isnan(self.speed_rpm) else self.speed_rpm,
                "speed_source": self.speed_source,
                "fs_hz": None if math.isnan(self.fs_hz) else self.fs_hz,
                "n_windows": self.n_windows, "duration_s": self.duration_s,
                "faults": self.faults() if self.ok else None,
                "decision": self.decision, "proba": self.proba, "evidence": self.evidence}


@dataclass(frozen=True)
class ScoringModel:
    """A loaded feature model and what its card says about the records it was trained on."""

    model: FeatureClassifier
    record_s: float
    min_revolutions: float
    denoise: str | None
    path: str

    @property
    def labels(self) -> list[str]:
        return list(self.model.label_names_)


def load_scoring_model(path: str | Path) -> ScoringModel:
    """Load a model for :func:`score_file`, checking it can score x/y probe files.

    Raises
    ------
    ModelFileError
        The path is not a rotorfault model, or a model that cannot read one probe's x/y.
    """
    card = read_card(path)
    model = load(path)
    if not isinstance(model, FeatureClassifier):
        raise ModelFileError(f"{path}: a {type(model).__name__} reads the waveforms of several "
                             "probes; scoring one probe's x/y files needs a feature model "
                             "(rotorfault train --model feature)")
    if not hasattr(model, "feature_names_in_"):
        raise ModelFileError(f"{path}: the model was trained without feature names")
    info = card.get("trained_on") or {}
    return ScoringModel(model=model,
                        record_s=float(info.get("record_duration_s") or DEFAULT_RECORD_S),
                        min_revolutions=float(info.get("min_revolutions")
                                              or DEFAULT_MIN_REVOLUTIONS),
                        denoise=info.get("denoise"), path=str(path))


def _check_options(rpm, fs, units, fluid, max_windows) -> None:
    if rpm is not None and not (math.isfinite(rpm) and rpm > 0):
        raise ValueError(f"rpm={rpm} must be a positive number")
    if fs is not None and not (math.isfinite(fs) and fs > 0):
        raise ValueError(f"fs={fs} must be a positive number of Hz")
    if units not in UNITS:
        raise ValueError(f"unknown units {units!r}; valid: {', '.join(UNITS)}")
    if fluid not in (0, 1):
        raise ValueError(f"fluid={fluid!r} must be 0 (dry) or 1 (immersed)")
    if not isinstance(max_windows, int) or max_windows < 1:
        raise ValueError(f"max_windows={max_windows!r} must be a positive integer")


def score_file(model: ScoringModel, path: str | Path, *, rpm: float | None = None,
               fs: float | None = None, units: str = "m", fluid: int = 0,
               columns: dict[str, str] | None = None, max_windows: int = MAX_WINDOWS,
               evidence: int = 3) -> ScoreResult:
    """Fault probabilities, decisions, speed and evidence for one vibration file.

    Parameters
    ----------
    model : ScoringModel
        From :func:`load_scoring_model`.
    path : path
        CSV file (:mod:`~rotorfault.pipelines.vibration_csv` format).
    rpm : float, optional
        Shaft speed (rev/min); else from the ``keyphasor`` column, else estimated.
    fs : float, optional
        Sample rate (Hz); else from the ``t`` column.
    units : {"m", "mm", "um"}
        Displacement unit of the file.
    fluid : {0, 1}
        Whether the rotor runs immersed (context the model takes as an input).
    columns : dict, optional
        Column mapping (:func:`~rotorfault.pipelines.vibration_csv.parse_column_map`).
    max_windows : int
        Windows scored at most.
    evidence : int
        Features of evidence kept per label (0: none).

    Returns
    -------
    ScoreResult
        With ``error`` set (and nothing else) when the file cannot be scored.
    """
    _check_options(rpm, fs, units, fluid, max_windows)
    res = ScoreResult(file=str(path), labels=model.labels)
    try:
        _score_into(res, model, Path(path), rpm=rpm, fs=fs, units=units, fluid=fluid,
                    columns=columns, max_windows=max_windows, evidence=evidence)
    except (VibrationFileError, ValueError) as exc:
        msg = str(exc)
        res.error = msg if msg.startswith(str(path)) else f"{path}: {msg}"
        res.proba, res.decision, res.evidence = {}, {}, {}
    return res


def _score_into(res: ScoreResult, sm: ScoringModel, path: Path, *, rpm, fs, units, fluid,
                columns, max_windows, evidence) -> None:
    clf = sm.model
    fs_probe = fs
    if fs_probe is None:             # the window length needs the rate: read it off first
        first = next(read_windows(path, columns=columns, units=units, window=8,
                                  max_windows=1), None)
        fs_probe = first.fs
    window = max(8, int(round(sm.record_s * fs_probe)))
    rows, speeds, sources = [], [], []
    for w in read_windows(path, columns=columns, fs=fs, units=units, window=window,
                          max_windows=max_windows):
        if rpm is not None:
            sp, src = rpm / 60.0, "given"
        elif w.keyphasor is not None:
            try:
                sp, src = speed_from_keyphasor(w.keyphasor, w.fs), "keyphasor"
            except ValueError as exc:
                raise ValueError(f"keyphasor column: {exc}") from None
        else:
            sp, src = estimate_speed(w.x, w.y, w.fs), "estimated"
        revs = sp * w.x.size / w.fs
        if revs < sm.min_revolutions:
            raise ValueError(f"too short: {w.x.size} samples hold {revs:.1f} revolutions at "
                             f"{sp * 60:.0f} rpm; the model needs at least "
                             f"{sm.min_revolutions:g}")
        if 20.0 * sp >= w.fs:
            raise ValueError(f"sample rate {w.fs:g} Hz is too low for {sp * 60:.0f} rpm: the "
                             f"10X line needs more than {20 * sp:g} Hz")
        feats = extract_features(np.stack([w.x, w.y]), w.fs, speed=sp, denoise=sm.denoise)
        rows.append(feats)
        speeds.append(sp)
        sources.append(src)
        res.fs_hz = w.fs
        res.duration_s += w.x.size / w.fs
    X = pd.concat(rows, ignore_index=True).assign(fluid=float(fluid))
    X = X[list(clf.feature_names_in_)]
    p = clf.predict_proba(X)
    mean = p.mean(axis=0)
    res.n_windows = len(rows)
    res.speed_rpm = float(np.median(speeds) * 60.0)
    res.speed_source = sources[0]
    res.proba = {lab: float(v) for lab, v in zip(sm.labels, mean)}
    res.decision = {lab: int(v >= t) for lab, v, t in zip(sm.labels, mean, clf.thresholds_)}
    if evidence:
        typical = int(np.argmin(np.sum((p - mean) ** 2, axis=1)))   # window nearest the mean
        ev = feature_evidence(clf, X.iloc[[typical]], top=evidence)[0]
        res.evidence = {lab: [str(e) for e in items] for lab, items in ev.items()
                        if res.decision[lab] and items}


@functools.lru_cache(maxsize=4)
def _cached_model(path: str) -> ScoringModel:
    return load_scoring_model(path)


def _score_path(path: str, model_path: str, options: dict) -> ScoreResult:
    """Worker entry point (process pool or Dask): the model is loaded once per process."""
    return score_file(_cached_model(model_path), path, **options)


def score_files(model_path: str | Path, paths: Sequence[str | Path], *,
                workers: int = 1, scheduler: str | None = None,
                progress: Callable[[int, int], None] | None = None,
                **options) -> list[ScoreResult]:
    """Score many files, in this process, in local worker processes, or on a Dask cluster.

    Parameters
    ----------
    model_path : path
        Saved feature model.
    paths : sequence of path
        Vibration CSV files.
    workers : int
        Local worker processes (1: this process).
    scheduler : str, optional
        Address of a running Dask distributed scheduler (``tcp://host:8786``); the files
        are scored on its workers, which must see the same paths.
    progress : callable, optional
        ``progress(done, total)`` after each file.
    **options
        Passed to :func:`score_file` (``rpm``, ``fs``, ``units``, ``fluid``, ``columns``,
        ``max_windows``, ``evidence``).

    Returns
    -------
    results : list of ScoreResult
        In the order of ``paths``.
    """
    if not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers={workers!r} must be a positive integer")
    _check_options(options.get("rpm"), options.get("fs"), options.get("units", "m"),
                   options.get("fluid", 0), options.get("max_windows", MAX_WINDOWS))
    model_path = str(model_path)
    load_scoring_model(model_path)              # fail fast, once, on a bad model
    names = [str(p) for p in paths]
    total = len(names)

    def tick(done: int) -> None:
        if progress is not None:
            progress(done, total)

    if scheduler is not None:
        return _score_on_dask(scheduler, model_path, names, options, tick)
    if workers == 1 or total <= 1:
        out = []
        for k, name in enumerate(names):
            out.append(_score_path(name, model_path, options))
            tick(k + 1)
        return out
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(max_workers=min(workers, total)) as pool:
        out = []
        for k, res in enumerate(pool.map(_score_path, names, [model_path] * total,
                                         [options] * total)):
            out.append(res)
            tick(k + 1)
        return out


def _score_on_dask(address: str, model_path: str, names: list[str], options: dict,
                   tick: Callable[[int], None]) -> list[ScoreResult]:
    from .dask_cluster import connect

    with connect(address) as client:
        futures = client.map(_score_path, names, model_path=model_path, options=options,
                             pure=False)
        index = {f.key: k for k, f in enumerate(futures)}
        out: list[ScoreResult | None] = [None] * len(names)
        from distributed import as_completed

        for done, fut in enumerate(as_completed(futures), start=1):
            out[index[fut.key]] = fut.result()
            tick(done)
    return [r for r in out if r is not None]


def results_frame(results: Iterable[ScoreResult]) -> pd.DataFrame:
    """Results as a table: ``file``, ``speed_rpm``, one 0/1 column per label, ``p_<label>``,
    then ``speed_source``, ``n_windows``, ``evidence`` and ``error``."""
    results = list(results)
    labels = results[0].labels if results else []
    rows = []
    for r in results:
        row = {"file": r.file, "speed_rpm": round(r.speed_rpm, 2) if r.ok else np.nan}
        row.update({lab: r.decision.get(lab, pd.NA) for lab in labels})
        row.update({f"p_{lab}": round(r.proba[lab], 4) if r.ok else np.nan for lab in labels})
        row.update({"speed_source": r.speed_source, "n_windows": r.n_windows,
                    "evidence": r.evidence_text(), "error": r.error or ""})
        rows.append(row)
    frame = pd.DataFrame(rows)
    for lab in labels:
        frame[lab] = frame[lab].astype("Int64")
    return frame


__all__ = ["MAX_WINDOWS", "ScoreResult", "ScoringModel", "load_scoring_model", "results_frame",
           "score_file", "score_files"]
