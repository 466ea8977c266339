"""Scoring measured vibration files with a trained model (the API behind ``rotorfault score``).

Each file is read in windows as long as the model's training records
(:func:`~rotorfault.pipelines.vibration_csv.read_windows`).  When the windows are one steady
motion they are joined into one record (:mod:`~rotorfault.pipelines.score_whole`: every line
fitted over all of them); else each window is featurised at its own speed (given, from the
keyphasor, or estimated) and the fault probabilities are averaged over the windows.  The
signals are resampled to the model's sample rate when the file's differs by more than 1 % (the
wavelet-packet bands are in Hz), and the decision is the probability against the model's
per-label threshold.  A bad file gives a :class:`ScoreResult` with ``error`` set; it
never stops the batch.

A file whose speed (``speed_rpm`` column or keyphasor) changes by more than 10 % over it is a
transient (:mod:`~rotorfault.pipelines.score_transient`): a transient model (card ``kind:
transient``) reads it whole as a run-up (``mode = transient``); a steady model scores its
windows as usual and says so (``mode = steady-windows`` and a one-line ``mode_note``).

A two-plane model (``features.probe = "disk+journal"``) reads files with ``x2, y2`` beside
``x, y``; a run's two-plane model holds a one-plane model in :data:`ONE_PLANE_MODEL_DIR`, which
scores each file that holds one probe plane (:meth:`ScoringModel.for_file`).

Many files at once (worker processes, a Dask cluster, a run directory's two models):
:mod:`~rotorfault.pipelines.score_batch`, whose ``score_files`` and ``resolve_model_paths``
are importable from here too.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path

import numpy as np
import pandas as pd

from ..features.dataset import probe_pair
from ..features.plane_ratios import two_plane_features
from ..features.speed import estimate_speeds, speed_from_keyphasor
from ..features.table import extract_features
from ..models.explain import feature_evidence
from ..models.feature_classifier import FeatureClassifier
from ..models.persistence import ModelFileError, load, read_card
from ..simulate.labels import PRESET_PROBES
from .score_whole import READ_MODES, one_steady_motion
from .vibration_csv import UNITS, VibrationFileError, probe_planes, read_windows

#: Windows scored per file at most (a longer recording is cut there).
MAX_WINDOWS = 8
#: Revolutions a window must hold when the model's card does not say.
DEFAULT_MIN_REVOLUTIONS = 8.0
#: Record length (s) assumed when the model's card does not say.
DEFAULT_RECORD_S = 1.0
#: A file's rate may lie this far below the model's (the bands above its Nyquist are empty)...
MIN_RATE_RATIO = 0.25
#: ... and this far above it (it is resampled down to the model's rate).
MAX_RATE_RATIO = 64.0
#: Rates closer than this (relative) to the model's are used as they are.
RATE_TOLERANCE = 0.01
#: Where a two-plane model directory holds its one-plane model (``model/one_plane``): the one
#: that scores files with one probe plane.
ONE_PLANE_MODEL_DIR = "one_plane"


@dataclass
class ScoreResult:
    """Outcome of scoring one file."""

    file: str
    labels: list[str]
    error: str | None = None
    speed_rpm: float = math.nan
    speed_source: str = ""
    fs_hz: float = math.nan
    features_fs_hz: float = math.nan    #: rate the features were computed at
    n_windows: int = 0
    truncated: bool = False     #: the file holds more than the windows scored
    duration_s: float = 0.0
    proba: dict[str, float] = field(default_factory=dict)
    decision: dict[str, int] = field(default_factory=dict)
    evidence: dict[str, list[str]] = field(default_factory=dict)
    #: Confidence in [0, 1] of an estimated speed, the lowest over the windows whose speed was
    #: estimated (:class:`~rotorfault.features.speed.SpeedEstimate`); NaN when every window's
    #: speed was given or read off the keyphasor.
    speed_confidence: float = math.nan
    #: The runner-up speed (rev/min) of the least confident window, NaN when there is none.
    speed_alternative_rpm: float = math.nan
    #: The probe the file was read as (a machine model's probe name; None for a preset model).
    probe: str | None = None
    #: How the file was read: ``steady`` (windows of a steady file), ``transient`` (a run-up
    #: or coast-down read whole by a transient model) or ``steady-windows`` (a transient file
    #: scored in windows by a steady model; ``mode_note`` says so in one line).
    mode: str = "steady"
    mode_note: str = ""
    #: How a steady file was featurised: ``whole`` (as one record: its windows joined, every
    #: line fitted over all of them, :mod:`~rotorfault.pipelines.score_whole`, or a file of
    #: one window) or ``windows`` (each window on its own, the probabilities averaged);
    #: ``read_note`` says why a file asked to be read whole was read in windows.  ``""`` for a
    #: transient read by a transient model.
    read: str = ""
    read_note: str = ""
    #: The first critical speed measured in a transient (rev/min; NaN otherwise).
    critical_rpm: float = math.nan
    #: The model directory that scored the file (of a run directory: its ``model`` or, for a
    #: run-up or coast-down, its ``model_transient``; ``model/one_plane`` for a file of one
    #: probe plane given to a two-plane model).
    model: str = ""
    #: Probe planes the model read: 1 (``x, y``) or 2 (also ``x2, y2``).
    planes: int = 1

    @property
    def ok(self) -> bool:
        return self.error is None

    @property
    def low_confidence_speed(self) -> bool:
        """The speed was estimated from the signals and its confidence is low (below
        :data:`~rotorfault.features.speed.LOW_CONFIDENCE`): the results may be for the wrong
        orders."""
        from ..features.speed import LOW_CONFIDENCE

        return bool(self.speed_confidence < LOW_CONFIDENCE)   # NaN: not estimated, False

    def speed_note(self) -> str:
        """One line on a low-confidence speed estimate, ``""`` when there is nothing to say."""
        if not self.ok or not self.low_confidence_speed:
            return ""
        alt = ("" if math.isnan(self.speed_alternative_rpm)
               else f"; {self.speed_alternative_rpm:.0f} rpm also fits the spectrum")
        return (f"low-confidence speed estimate {self.speed_rpm:.0f} rpm (confidence "
                f"{self.speed_confidence:.2f}{alt}): give the speed or a keyphasor")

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
                "features_fs_hz": (None if math.isnan(self.features_fs_hz)
                                   else self.features_fs_hz),
                "n_windows": self.n_windows, "truncated": self.truncated,
                "duration_s": self.duration_s,
                "faults": self.faults() if self.ok else None,
                "decision": self.decision, "proba": self.proba, "evidence": self.evidence,
                "speed_confidence": (None if math.isnan(self.speed_confidence)
                                     else self.speed_confidence),
                "speed_alternative_rpm": (None if math.isnan(self.speed_alternative_rpm)
                                          else self.speed_alternative_rpm),
                "low_confidence_speed": self.low_confidence_speed,
                "speed_note": self.speed_note(), "probe": self.probe, "mode": self.mode,
                "mode_note": self.mode_note, "read": self.read, "read_note": self.read_note,
                "critical_rpm": None if math.isnan(self.critical_rpm) else self.critical_rpm,
                "model": self.model, "planes": self.planes}


@dataclass(frozen=True)
class ScoringModel:
    """A loaded feature model and what its card says about the records it was trained on."""

    model: FeatureClassifier
    record_s: float
    min_revolutions: float
    denoise: str | None
    path: str
    fs_hz: float | None = None
    sha256: str = ""
    #: A machine model's machine, its probes and the probe a file is read as by default.
    machine: str | None = None
    probes: tuple[str, ...] = ()
    default_probe: str | None = None
    #: ``steady`` or ``transient`` (a run-up model: its card's ``kind``).
    kind: str = "steady"
    #: Probe planes a file must hold: 1 (``x, y``) or 2 (also ``x2, y2``: a model of
    #: ``features.probe = "disk+journal"``).
    planes: int = 1
    #: A two-plane model's one-plane model (:data:`ONE_PLANE_MODEL_DIR`), which reads the
    #: files that hold one probe plane; None when it has none.
    one_plane: ScoringModel | None = None

    def for_file(self, path: str | Path, columns: dict[str, str] | None = None
                 ) -> ScoringModel:
        """The model that reads ``path``: this one, or for a file of one probe plane (neither
        ``x2`` nor ``y2``, under their names in ``columns``, and no mapping of them) given to
        a two-plane model, its one-plane model when it has one
        (:func:`~rotorfault.pipelines.vibration_csv.probe_planes`)."""
        if self.planes == 2 and self.one_plane is not None and probe_planes(path, columns) == 1:
            return self.one_plane
        return self

    def resolve_probe(self, probe: str | None) -> str | None:
        """The probe a file is read as: ``probe`` or the model's default; ValueError (one line)
        for a probe the model does not know.  Preset models read one probe's x/y whatever
        plane it is (``disk`` or ``journal``) and take no probe context."""
        if self.machine is None:
            if probe is not None and probe not in PRESET_PROBES:
                raise ValueError(f"--probe {probe!r}: this model was trained on the presets' "
                                 f"{' and '.join(PRESET_PROBES)} probes")
            return None
        probe = self.default_probe if probe is None else probe
        if probe not in self.probes:
            raise ValueError(f"--probe {probe!r} is not a probe of machine {self.machine!r} "
                             f"(its probes: {', '.join(self.probes)})")
        return probe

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
    try:
        pair = probe_pair(info.get("probe"))
    except ValueError as err:
        raise ModelFileError(f"{path}: its card's probe: {err}") from None
    one_plane = None
    if pair and (Path(path) / ONE_PLANE_MODEL_DIR / "card.json").exists():
        one_plane = load_scoring_model(Path(path) / ONE_PLANE_MODEL_DIR)
    return ScoringModel(model=model,
                        record_s=float(info.get("record_duration_s") or DEFAULT_RECORD_S),
                        min_revolutions=float(info.get("min_revolutions")
                                              or DEFAULT_MIN_REVOLUTIONS),
                        denoise=info.get("denoise"), path=str(path),
                        fs_hz=float(info["fs_hz"]) if info.get("fs_hz") else None,
                        sha256=str(card.get("sha256", "")), machine=info.get("machine"),
                        probes=tuple(info.get("probes") or ()),
                        default_probe=info.get("default_probe"),
                        kind=str(card.get("kind", "steady")), planes=2 if pair else 1,
                        one_plane=one_plane)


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
               evidence: int = 3, probe: str | None = None, read: str = "whole"
               ) -> ScoreResult:
    """Fault probabilities, decisions, speed and evidence for one vibration file.

    Parameters
    ----------
    model : ScoringModel
        From :func:`load_scoring_model` (a two-plane model with a one-plane model reads a file
        of one probe plane with that one: :meth:`ScoringModel.for_file`).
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
        Windows scored at most (each as long as the model's training records).
    read : {"whole", "windows"}
        ``"whole"``: when the windows of a steady file are one steady motion
        (:func:`~rotorfault.pipelines.score_whole.coherent_windows`), join them into one
        record and fit every line over all of them (the noise on the lines falls as the
        square root of the windows); else, or with ``"windows"``, featurise each window and
        average the probabilities.  ``ScoreResult.read`` says which was done.
    evidence : int
        Features of evidence kept per label (0: none).
    probe : str, optional
        For a machine model: which of its probes the file comes from (default: the model's
        default probe, the first of the description, or of the two planes a two-plane model
        reads); refused if the model does not know it.

    Returns
    -------
    ScoreResult
        With ``error`` set (and nothing else) when the file cannot be scored.
    """
    _check_options(rpm, fs, units, fluid, max_windows)
    if read not in READ_MODES:
        raise ValueError(f"read={read!r} must be one of {', '.join(READ_MODES)}")
    model = model.for_file(path, columns)     # (a two-plane run's models know the same probes)
    probe = model.resolve_probe(probe)
    res = ScoreResult(file=str(path), labels=model.labels, probe=probe, model=model.path,
                      planes=model.planes)
    try:
        _score_into(res, model, Path(path), rpm=rpm, fs=fs, units=units, fluid=fluid,
                    columns=columns, max_windows=max_windows, evidence=evidence, probe=probe,
                    read=read)
    except (VibrationFileError, ValueError) as exc:
        msg = str(exc)
        return _failed(res, msg if msg.startswith(str(path)) else f"{path}: {msg}")
    except OSError as exc:
        return _failed(res, f"{path}: cannot read the file ({exc.strerror or exc})")
    except MemoryError:
        return _failed(res, f"{path}: not enough memory for a window (check the sample rate)")
    except Exception as exc:  # noqa: BLE001 - one bad file must never stop the batch
        return _failed(res, f"{path}: internal error {type(exc).__name__}: {exc}")
    return res


def _failed(res: ScoreResult, message: str) -> ScoreResult:
    return ScoreResult(file=res.file, labels=res.labels, error=message, probe=res.probe,
                       mode=res.mode, model=res.model, planes=res.planes)


def _window_speed(w, rpm):
    """Speed (Hz) of a window, where it came from, and for an estimate its confidence and the
    runner-up speed (Hz; both NaN for a given or keyphasor speed)."""
    if rpm is not None:
        return rpm / 60.0, "given", math.nan, math.nan
    source = "estimated"
    if w.keyphasor is not None:
        try:
            return speed_from_keyphasor(w.keyphasor, w.fs), "keyphasor", math.nan, math.nan
        except ValueError as exc:                      # dead or flat keyphasor: the signals
            source = f"estimated (keyphasor unusable: {exc})"
    est = estimate_speeds(np.stack([w.x, w.y]), w.fs)
    return (float(est.speed_hz[0]), source, float(est.confidence[0]),
            float(est.alternative_hz[0]))


def model_rate_signals(signals: np.ndarray, fs: float, model_fs: float | None
                       ) -> tuple[np.ndarray, float]:
    """Signals resampled to a model's sample rate, when they differ by more than 1 %.

    Polyphase resampling (``scipy.signal.resample_poly``, its Kaiser anti-alias filter) by the
    ratio ``model_fs / fs`` approximated to a fraction with a denominator of at most 256.

    Parameters
    ----------
    signals : ndarray of shape (n_channels, n_samples)
    fs : float
        Their sample rate (Hz).
    model_fs : float or None
        The model's rate (Hz); None or 0 leaves the signals as they are.

    Returns
    -------
    signals : ndarray of shape (n_channels, n_resampled)
    fs : float
        The rate reached (within 0.1 % of ``model_fs``, exact for rational ratios such as
        25.6 kHz -> 12.8 kHz).

    Examples
    --------
    >>> x = np.sin(2 * np.pi * 50.0 * np.arange(2560) / 25_600.0)[None]
    >>> y, fs = model_rate_signals(x, 25_600.0, 12_800.0)
    >>> y.shape, fs
    ((1, 1280), 12800.0)
    >>> model_rate_signals(x, 25_600.0, 25_500.0)[1]        # within 1 %: untouched
    25600.0
    """
    sig = np.asarray(signals, dtype=float)
    if sig.ndim != 2 or sig.shape[1] < 2:
        raise ValueError(f"signals must have shape (n_channels, n_samples), got {sig.shape}")
    if not (math.isfinite(fs) and fs > 0):
        raise ValueError(f"fs={fs} must be a positive number of Hz")
    if not model_fs or abs(fs / model_fs - 1.0) <= RATE_TOLERANCE:
        return sig, float(fs)
    from scipy.signal import resample_poly  # here: scipy.signal costs ~0.5 s to import

    ratio = Fraction(model_fs / fs).limit_denominator(256)
    up, down = ratio.numerator, ratio.denominator
    return resample_poly(sig, up, down, axis=-1), float(fs) * up / down


def _check_window(w, sp: float, sm: ScoringModel) -> None:
    """Refuse (ValueError, one line) a window too short or too coarsely sampled for ``sp``."""
    revs = sp * w.x.size / w.fs
    if revs < sm.min_revolutions:
        raise ValueError(f"too short: {w.x.size} samples hold {revs:.1f} revolutions at "
                         f"{sp * 60:.0f} rpm; the model needs at least "
                         f"{sm.min_revolutions:g}")
    if 20.0 * sp >= w.fs:
        raise ValueError(f"sample rate {w.fs:g} Hz is too low for {sp * 60:.0f} rpm: the "
                         f"10X line needs more than {20 * sp:g} Hz")


def _whole_record(res: ScoreResult, planes: list[np.ndarray], keyphasors: list, speeds: list,
                  fs: float, rpm):
    """The windows joined into one record, ``(signals, speed Hz, confidence, runner-up Hz)``
    (the last two NaN unless the speed was estimated over the joined record), when they are
    one steady motion at the joined record's speed (given, from its keyphasor, or estimated
    over all of it: :func:`~.score_whole.one_steady_motion`); else None, with
    ``res.read_note`` saying why (nothing to say for a file of one window)."""
    if len(planes) < 2:
        return None
    joined = np.concatenate(planes, axis=1)
    sp = conf = alt = math.nan
    if rpm is not None:
        sp = rpm / 60.0
    elif all(k is not None for k in keyphasors):
        try:
            sp = speed_from_keyphasor(np.concatenate(keyphasors), fs)
        except ValueError:                       # dead or flat: estimated, as a window's
            pass
    if math.isnan(sp):
        est = estimate_speeds(joined[None, :2], fs)
        sp, conf, alt = (float(est.speed_hz[0]), float(est.confidence[0]),
                         float(est.alternative_hz[0]))
    steady, why = one_steady_motion(joined, fs, sp, speeds, planes[0].shape[1])
    if not steady:
        res.read_note = f"windows read one by one: {why}"
        return None
    return joined, sp, conf, alt


def _score_into(res: ScoreResult, sm: ScoringModel, path: Path, *, rpm, fs, units, fluid,
                columns, max_windows, evidence, probe=None, read: str = "whole") -> None:
    from .score_transient import (
        MODE_STEADY_WINDOWS,
        file_speed_profile,
        score_transient_into,
        transient_note,
    )

    if sm.kind == "transient":
        res.mode = "transient"
        score_transient_into(res, sm, path, columns=columns, fs=fs, units=units, fluid=fluid,
                             evidence=evidence)
        return
    if rpm is None:                 # a given speed says the file is read as steady
        profile = file_speed_profile(path, columns=columns, fs=fs)
        if profile is not None and profile["transient"]:
            res.mode = MODE_STEADY_WINDOWS
            res.mode_note = transient_note(path, profile)
    clf = sm.model
    skip = ("keyphasor",) if rpm is not None else ()
    fs_probe = fs
    if fs_probe is None:             # the window length needs the rate: read it off first
        windows = read_windows(path, columns=columns, units=units, window=8, max_windows=1,
                               skip_roles=skip)
        fs_probe = next(windows).fs
        windows.close()
    if sm.fs_hz and not MIN_RATE_RATIO <= fs_probe / sm.fs_hz <= MAX_RATE_RATIO:
        low = fs_probe < sm.fs_hz
        raise ValueError(f"sample rate {fs_probe:.6g} Hz is too {'low' if low else 'high'} for "
                         f"this model, trained at {sm.fs_hz:g} Hz (it takes "
                         f"{MIN_RATE_RATIO * sm.fs_hz:g}-{MAX_RATE_RATIO * sm.fs_hz:g} Hz and "
                         "resamples to its own rate): check the time unit"
                         + (", or record at a higher rate" if low else ""))
    window = max(8, int(round(sm.record_s * fs_probe)))

    def featurise(planes: np.ndarray, sp: float) -> pd.DataFrame:
        xy, fs_feat = model_rate_signals(planes, res.fs_hz, sm.fs_hz)
        if 20.0 * sp >= fs_feat:
            raise ValueError(f"{sp * 60:.0f} rpm is too fast for this model's sample rate "
                             f"({fs_feat:g} Hz): its 10X line needs more than {20 * sp:g} Hz")
        res.features_fs_hz = fs_feat
        return (two_plane_features(xy, fs_feat, sp, denoise=sm.denoise) if sm.planes == 2
                else extract_features(xy, fs_feat, speed=sp, denoise=sm.denoise))

    # read whole: the windows are kept (at most max_windows) to be joined; else each is
    # featurised as it is read, so a long recording never sits in memory whole
    kept, keyphasors, rows, speeds, sources, confidences = [], [], [], [], [], []
    for k, w in enumerate(read_windows(path, columns=columns, fs=fs, units=units,
                                       window=window, max_windows=max_windows + 1,
                                       skip_roles=skip, planes=sm.planes)):
        if k == max_windows:         # one more window exists: the file was cut
            res.truncated = True
            break
        sp, src, conf, alt = _window_speed(w, rpm)
        _check_window(w, sp, sm)
        res.fs_hz = w.fs
        planes = np.stack([w.x, w.y] + ([w.x2, w.y2] if sm.planes == 2 else []))
        if read == "whole":
            kept.append(planes)
            keyphasors.append(w.keyphasor)
        else:
            rows.append(featurise(planes, sp))
        speeds.append(sp)
        sources.append(src)
        if not math.isnan(conf):
            confidences.append((conf, alt))
        res.duration_s += w.x.size / w.fs
        res.n_windows += 1
    if kept:
        whole = _whole_record(res, kept, keyphasors, speeds, res.fs_hz, rpm)
        if whole is None:            # window by window after all (or a file of one window)
            rows = [featurise(planes, sp) for planes, sp in zip(kept, speeds)]
        else:
            joined, sp, conf, alt = whole
            rows, speeds, sources = [featurise(joined, sp)], [sp], sources[:1]
            confidences = [] if math.isnan(conf) else [(conf, alt)]
    res.read = "whole" if len(rows) == 1 else "windows"    # one record featurised, or many
    X = pd.concat(rows, ignore_index=True).assign(fluid=float(fluid))
    context = ["fluid"]
    read_as = probe if sm.planes == 1 else None   # a two-plane row reads the pair: none of them
    for name in clf.feature_names_in_:  # a machine model knows which probe it reads
        if name.startswith("probe_"):
            X[name] = float(name == f"probe_{read_as}")
            context.append(name)
    X = X[list(clf.feature_names_in_)]
    p = clf.predict_proba(X)
    mean = p.mean(axis=0)
    res.speed_rpm = float(np.median(speeds) * 60.0)
    res.speed_source = "; ".join(dict.fromkeys(sources))
    if confidences:
        conf, alt = min(confidences, key=lambda c: c[0])
        res.speed_confidence = conf
        res.speed_alternative_rpm = alt * 60.0
    res.proba = {lab: float(v) for lab, v in zip(sm.labels, mean)}
    res.decision = {lab: int(v >= t) for lab, v, t in zip(sm.labels, mean, clf.thresholds_)}
    if evidence:
        typical = int(np.argmin(np.sum((p - mean) ** 2, axis=1)))   # window nearest the mean
        present = [bool(res.decision[lab]) for lab in sm.labels]
        ev = feature_evidence(clf, X.iloc[[typical]], top=evidence, present=present,
                              exclude=tuple(context))[0]
        res.evidence = {lab: [str(e) for e in items] for lab, items in ev.items()
                        if res.decision[lab] and items}


def results_frame(results: Iterable[ScoreResult], labels: Sequence[str] | None = None
                  ) -> pd.DataFrame:
    """Results as a table: ``file``, ``speed_rpm``, one 0/1 column per label, ``p_<label>``,
    ``mode`` (``steady``, ``transient`` or ``steady-windows``, see :class:`ScoreResult`),
    ``read`` (``whole`` or ``windows``; empty for a transient read whole), then
    ``speed_source``, ``n_windows``, ``evidence``, ``error``, ``speed_confidence`` (of an
    estimated speed, empty otherwise) and ``speed_note`` (a low-confidence estimate; empty
    otherwise); the columns are the same when every file failed."""
    results = list(results)
    if labels is None:
        labels = next((r.labels for r in results if r.labels), [])
    labels = list(labels)
    rows = []
    for r in results:
        row = {"file": r.file, "speed_rpm": round(r.speed_rpm, 2) if r.ok else np.nan}
        row.update({lab: r.decision.get(lab, pd.NA) for lab in labels})
        row.update({f"p_{lab}": round(r.proba[lab], 4) if r.ok else np.nan for lab in labels})
        row.update({"speed_source": r.speed_source, "n_windows": r.n_windows,
                    "evidence": r.evidence_text(), "error": r.error or "",
                    "speed_confidence": (round(r.speed_confidence, 3) if r.ok
                                         else np.nan),
                    "speed_note": r.speed_note(), "mode": r.mode, "read": r.read})
        rows.append(row)
    columns = (["file", "speed_rpm", *labels, *(f"p_{lab}" for lab in labels), "mode", "read",
                "speed_source", "n_windows", "evidence", "error", "speed_confidence",
                "speed_note"])
    frame = pd.DataFrame(rows, columns=columns)
    for lab in labels:
        frame[lab] = frame[lab].astype("Int64")
    return frame


def __getattr__(name: str):  # noqa: ANN202  (the re-exported functions of score_batch)
    # many files at once live in score_batch, which imports this module; imported lazily
    if name in ("resolve_model_paths", "score_files"):
        from . import score_batch

        return getattr(score_batch, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["MAX_WINDOWS", "READ_MODES", "ScoreResult", "ScoringModel", "load_scoring_model",
           "results_frame", "score_file"]
