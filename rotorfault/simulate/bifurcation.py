"""Bifurcation diagrams: steady motion of a preset over a grid of speeds (seed 001, Fig. 3).

Every speed is one record of the batched simulator
(:func:`~rotorfault.simulate.records.simulate_records`), started from its static equilibrium at
rest, integrated through a transient of at least ``settle_revolutions`` revolutions (seed 001
discards 300) and then kept for ``revolutions`` revolutions, each sampled once per revolution
(Poincare section at shaft angle 0).  The motion is named from those samples:

- ``"P1"``, ``"P2"``, ``"P4"``, ... : the samples repeat after that many revolutions
  (:func:`~rotorfault.simulate.motion.classify_motion`, periods up to :data:`MAX_PERIOD`);
- ``"QP"``: no period, and the section map is deterministic at the scale of the samples
  (quasi-periodic motion: the points fill a closed curve, e.g. oil whirl/whip);
- ``"chaos"``: no period, and neighbouring samples separate at the next revolution
  (:func:`neighbour_stretch` above :data:`CHAOS_STRETCH`);
- ``"unknown"`` (too few samples) or ``"flagged"`` (the record was flagged, e.g. bearing
  contact or divergence; its status says why).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._validation import as_float_array

#: Longest period looked for (seed 001 reports a doubling cascade up to P16).
MAX_PERIOD = 16
#: Default revolutions kept for the Poincare section, and discarded before it.
REVOLUTIONS = 96
SETTLE_REVOLUTIONS = 300
#: Nearest-neighbour stretch (over STRETCH_STEPS revolutions) above which an aperiodic
#: section is called chaotic (see :func:`neighbour_stretch` for the computed ranges).
CHAOS_STRETCH = 4.0
STRETCH_STEPS = 8
#: Records integrated per call of the simulator (one progress step).
CHUNK = 8
#: Sample rate (Hz) of the records; raised where the fastest speed needs it.  Slightly off a
#: round number on purpose: the integrator's once-per-revolution sampler can count a
#: revolution twice (or miss one) when the revolution marks fall exactly on step boundaries,
#: which a whole number of steps per revolution makes happen (seed001 at 8000 or 10000 rpm
#: with fs = 10 kHz: dt = 20 us, 375 or 300 steps per revolution).
FS_HZ = 10_000.0 * (1.0 + 2.0**-20)


@dataclass(frozen=True)
class BifurcationSweep:
    """Steady motions of a preset over speed.

    Attributes
    ----------
    preset : str
    speeds : ndarray of shape (n_speeds,)
        rad/s, as given.
    motion : list of str
        Per speed: ``"P1"``, ``"P2"``, ... , ``"QP"``, ``"chaos"``, ``"unknown"`` or
        ``"flagged"``.
    poincare : ndarray of shape (n_speeds, n_rev, 2)
        Once-per-revolution disk position ``x2, y2`` (m); NaN beyond a record's samples and
        for flagged records.
    status : list of str
        Per speed: ``"ok"`` or the simulator's flag reason.
    facts : list of dict
        The simulator's facts of each record (contact and lift-off fractions, ...), plus
        ``subsync_order`` and ``subsync_to_1x`` (:func:`subsynchronous_line` of the disk's x)
        for records that were not flagged.
    """

    preset: str
    speeds: np.ndarray
    motion: list[str]
    poincare: np.ndarray
    status: list[str]
    facts: list[dict[str, Any]]

    def first_speed(self, motion: str) -> float | None:
        """Lowest speed (rad/s) whose motion is ``motion`` (e.g. ``"P2"``), or None."""
        hits = [float(w) for w, mo in zip(self.speeds, self.motion) if mo == motion]
        return min(hits) if hits else None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form, rpm and um at the edge: ``speed_rpm``, ``speed_rad_s``,
        ``motion``, ``status``, ``poincare_x_um`` and ``poincare_y_um`` (per speed the disk
        position at each revolution), ``contact_fraction``, ``liftoff_fraction``, and the
        largest line below 0.95X of the disk's x (:func:`subsynchronous_line`):
        ``subsync_order`` and ``subsync_to_1x`` (None for a flagged record)."""
        xs, ys = [], []
        for pts in self.poincare:
            ok = np.all(np.isfinite(pts), axis=1)
            xs.append([round(float(v) * 1e6, 4) for v in pts[ok, 0]])
            ys.append([round(float(v) * 1e6, 4) for v in pts[ok, 1]])
        return {
            "preset": self.preset,
            "speed_rpm": [round(float(w) * 60.0 / (2.0 * math.pi), 4) for w in self.speeds],
            "speed_rad_s": [round(float(w), 6) for w in self.speeds],
            "motion": list(self.motion),
            "status": list(self.status),
            "poincare_x_um": xs,
            "poincare_y_um": ys,
            "contact_fraction": [round(f["contact_fraction"], 4) for f in self.facts],
            "liftoff_fraction": [round(f["liftoff_fraction"], 4) for f in self.facts],
            "subsync_order": [_round(f.get("subsync_order"), 4) for f in self.facts],
            "subsync_to_1x": [_round(f.get("subsync_to_1x"), 4) for f in self.facts],
        }


def _round(value: float | None, digits: int) -> float | None:
    return None if value is None or not math.isfinite(value) else round(float(value), digits)


def neighbour_stretch(points: np.ndarray, steps: int = STRETCH_STEPS) -> float:
    """How much the section map stretches neighbours over ``steps`` revolutions: for each
    sample ``i`` its nearest other sample ``j`` (more than ``steps`` revolutions apart in
    time), ``|p[i + steps] - p[j + steps]| / |p[i] - p[j]|``, median over the samples.

    A quasi-periodic section (a smooth circle map) keeps neighbours together: about 1
    (computed on seed 001's oil whip at 1250-1900 rad/s: 0.8-1.3); chaotic motion separates
    them exponentially (the chaotic bands after seed 001's doubling cascade with a stiff
    stator: 6-18).

    Parameters
    ----------
    points : ndarray of shape (n_rev, n_coord)
        Poincare samples in time order (finite).
    steps : int, default 8
        Revolutions over which the separation is measured.

    Returns
    -------
    stretch : float
        NaN with fewer than ``steps + 8`` samples or no distinct neighbours.

    Examples
    --------
    >>> k = np.arange(96)
    >>> circle = np.column_stack([np.cos(2.0 * k), np.sin(2.0 * k)])    # rotation by 2 rad
    >>> round(neighbour_stretch(circle), 3)
    1.0
    >>> x = [0.3]
    >>> for _ in range(95):
    ...     x.append(3.9 * x[-1] * (1.0 - x[-1]))                        # logistic map, chaotic
    >>> bool(neighbour_stretch(np.column_stack([x, x])) > CHAOS_STRETCH)
    True
    """
    pts = as_float_array("points", points)
    if pts.ndim != 2:
        raise ValueError(f"points must have shape (n_rev, n_coord), got {pts.shape}")
    steps = _check_count("steps", steps, 1)
    n = len(pts) - steps             # samples that have a successor ``steps`` later
    if n < 8:
        return float("nan")
    head = pts[:n]
    dist = np.linalg.norm(head[:, None, :] - head[None, :, :], axis=-1)
    idx = np.arange(n)
    dist[np.abs(idx[:, None] - idx[None, :]) <= steps] = np.inf
    j = np.argmin(dist, axis=1)
    d0 = dist[idx, j]
    d1 = np.linalg.norm(pts[idx + steps] - pts[j + steps], axis=1)
    good = (d0 > 0) & np.isfinite(d0)
    if not np.any(good):
        return float("nan")
    return float(np.median(d1[good] / d0[good]))


def subsynchronous_line(x: np.ndarray, fs: float, omega: float) -> tuple[float, float]:
    """Largest spectral line below 0.95X of a signal: its order (frequency over the running
    frequency) and its amplitude over the 1X amplitude (Hann-windowed FFT, mean removed).

    Parameters
    ----------
    x : ndarray of shape (n,)
        Signal (e.g. the disk's horizontal position, m).
    fs : float
        Sample rate (Hz).
    omega : float
        Running speed (rad/s).

    Returns
    -------
    order, ratio : float
        NaN when the record is too short to resolve 0.05X.

    Examples
    --------
    >>> t = np.arange(20000) / 1e4
    >>> x = np.cos(2 * np.pi * 50 * t) + 0.5 * np.cos(2 * np.pi * 17 * t)
    >>> [round(v, 2) for v in subsynchronous_line(x, 1e4, 2 * np.pi * 50)]
    [0.34, 0.5]
    """
    x = as_float_array("x", x)
    if x.ndim != 1:
        raise ValueError(f"x must be 1-D, got shape {x.shape}")
    if not (math.isfinite(fs) and fs > 0 and math.isfinite(omega) and omega > 0):
        raise ValueError(f"fs={fs} and omega={omega} must be positive")
    f_run = omega / (2.0 * math.pi)
    n = x.size
    if n < 16 or fs / n > 0.05 * f_run:
        return float("nan"), float("nan")
    spec = np.abs(np.fft.rfft((x - x.mean()) * np.hanning(n)))
    orders = np.fft.rfftfreq(n, 1.0 / fs) / f_run
    one = spec[np.argmin(np.abs(orders - 1.0))]
    band = (orders > 0.05) & (orders < 0.95)
    k = np.flatnonzero(band)[np.argmax(spec[band])]
    return float(orders[k]), float(spec[k] / one) if one > 0 else float("nan")


def motion_label(points: np.ndarray, orbit_scale: float) -> str:
    """Name the motion of one record from its Poincare samples (see the module docstring).

    Parameters
    ----------
    points : ndarray of shape (n_rev, n_coord)
        Poincare samples (m); rows with NaN are dropped.
    orbit_scale : float
        Orbit size (m), e.g. the sum of the peak-to-peak of x and y.

    Returns
    -------
    str
        ``"P1"``, ``"P2"``, ..., ``"QP"``, ``"chaos"`` or ``"unknown"``.

    Examples
    --------
    >>> motion_label(np.array([[1.0, 0.0], [-1.0, 0.0]] * 20), 4.0)
    'P2'
    >>> k = np.arange(96)
    >>> motion_label(np.column_stack([np.cos(2.0 * k), np.sin(2.0 * k)]), 4.0)
    'QP'
    """
    from .motion import classify_motion

    pts = as_float_array("points", points, finite=False)
    if pts.ndim != 2:
        raise ValueError(f"points must have shape (n_rev, n_coord), got {pts.shape}")
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    label, _ = classify_motion(pts, orbit_scale, max_period=MAX_PERIOD)
    if label != "quasi-periodic":
        return label
    stretch = neighbour_stretch(pts)
    return "chaos" if np.isfinite(stretch) and stretch > CHAOS_STRETCH else "QP"


def _check_count(name: str, value: object, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        raise ValueError(f"{name}={value!r} must be an integer >= {low}")
    return int(value)


def bifurcation_sweep(preset: str, speeds_rad_s: object, *, revolutions: int = REVOLUTIONS,
                      settle_revolutions: int = SETTLE_REVOLUTIONS,
                      record_options: Mapping[str, Any] | None = None,
                      chunk: int = CHUNK,
                      progress: Callable[[int, int], None] | None = None) -> BifurcationSweep:
    """Simulate a preset at each speed and name its steady motion.

    Parameters
    ----------
    preset : str
        Preset name.
    speeds_rad_s : array_like of shape (n_speeds,)
        Speeds (rad/s, > 0), in the order wanted.
    revolutions : int, default 96
        Revolutions kept (Poincare samples) per speed, >= 2 * MAX_PERIOD + 2 for the longest
        period to be recognised.
    settle_revolutions : int, default 300
        Least revolutions integrated and discarded before them (the preset's ``transient_s``
        when that is longer).
    record_options : mapping, optional
        Keyword arguments of :func:`~rotorfault.simulate.records.make_record` besides the
        speed: fault switches and overrides, e.g. ``{"rub": True, "rub_clearance": 90e-6}``.
        Without ``unbalance_e`` the preset's unbalance is used.
    chunk : int, default 8
        Speeds per call of the batched simulator.
    progress : callable, optional
        ``progress(done, total)`` after each chunk.

    Returns
    -------
    BifurcationSweep

    Examples
    --------
    >>> s = bifurcation_sweep("seed001", [400.0], revolutions=40, settle_revolutions=100)
    >>> s.motion, s.poincare.shape
    (['P1'], (1, 40, 2))
    """
    from .presets import get_preset
    from .records import check_sample_rate, make_record, simulate_records

    get_preset(preset)
    speeds = as_float_array("speeds_rad_s", speeds_rad_s)
    if speeds.ndim != 1 or speeds.size == 0 or np.any(speeds <= 0):
        raise ValueError("speeds_rad_s must be a non-empty 1-D array of speeds > 0 (rad/s)")
    revolutions = _check_count("revolutions", revolutions, 2 * MAX_PERIOD + 2)
    settle_revolutions = _check_count("settle_revolutions", settle_revolutions, 0)
    chunk = _check_count("chunk", chunk, 1)
    options = dict(record_options or {})
    reserved = {"omega", "speed_rpm", "preset", "transient_s"} & set(options)
    if reserved:
        raise ValueError(f"record_options may not set {', '.join(sorted(reserved))}")
    if progress is not None and not callable(progress):
        raise ValueError("progress must be callable")
    records = []
    for w in speeds:
        base = make_record(preset, omega=float(w), **options)
        rev = 2.0 * math.pi / float(w)
        records.append({**base, "transient_s": max(float(base["transient_s"]),
                                                   settle_revolutions * rev)})
    fs = FS_HZ
    w_max = float(speeds.max())
    try:
        check_sample_rate(w_max, fs)
    except ValueError:
        fs = (math.ceil(10.0 * w_max / (2.0 * math.pi) / 0.38 / 1000.0 + 1.0) * 1000.0
              * (1.0 + 2.0**-20))
    order = np.argsort(speeds, kind="stable")      # similar speeds share a window length
    motion = [""] * speeds.size
    status = [""] * speeds.size
    facts: list[dict[str, Any]] = [{}] * speeds.size
    poincare = np.full((speeds.size, revolutions, 2), np.nan)
    done = 0
    for start in range(0, speeds.size, chunk):
        sel = order[start:start + chunk]
        duration = (revolutions + 0.5) * 2.0 * math.pi / float(speeds[sel].min())
        duration = max(duration, 16.0 / fs)
        res = simulate_records([records[i] for i in sel], fs=fs, duration_s=duration,
                               warm_start=False, settle=False)
        for j, i in enumerate(sel):
            f = res.facts[j]
            facts[i], status[i] = f, f["status"]
            if f["status"] != "ok":          # no section: the record stopped early
                motion[i] = "flagged"
                continue
            pts = res.poincare[j, :, 2:4]
            pts = pts[np.all(np.isfinite(pts), axis=1)][:revolutions]
            poincare[i, :len(pts)] = pts
            scale = max(float(np.ptp(res.signals[j, 0]) + np.ptp(res.signals[j, 1])), 1e-12)
            motion[i] = motion_label(pts, scale)
            order_, ratio = subsynchronous_line(res.signals[j, 0], fs, float(speeds[i]))
            facts[i] = {**f, "subsync_order": order_, "subsync_to_1x": ratio}
        done += len(sel)
        if progress is not None:
            progress(done, speeds.size)
    return BifurcationSweep(preset, speeds, motion, poincare, status, facts)


def onset_speeds(sweep: BifurcationSweep) -> dict[str, float | None]:
    """First speed (rad/s) of each motion class in a sweep: ``"P2"`` (first period
    doubling), ``"QP"``, ``"chaos"``, and ``"non_P1"`` (first speed not P1 or flagged).

    Examples
    --------
    >>> s = BifurcationSweep("x", np.array([1.0, 2.0, 3.0]), ["P1", "P2", "QP"],
    ...                      np.zeros((3, 1, 2)), ["ok"] * 3, [{}] * 3)
    >>> onset_speeds(s)
    {'P2': 2.0, 'QP': 3.0, 'chaos': None, 'non_P1': 2.0}
    """
    if not isinstance(sweep, BifurcationSweep):
        raise ValueError(f"sweep must be a BifurcationSweep, got {type(sweep).__name__}")
    non_p1 = [float(w) for w, mo in zip(sweep.speeds, sweep.motion)
              if mo not in ("P1", "flagged", "unknown")]
    return {"P2": sweep.first_speed("P2"), "QP": sweep.first_speed("QP"),
            "chaos": sweep.first_speed("chaos"), "non_P1": min(non_p1) if non_p1 else None}
