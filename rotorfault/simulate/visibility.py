"""Fault visibility: twin records with one fault removed, the fault's clean effect energy, and
the ideal observer's detectability d' of that fault in measurement noise.

For a record and a fault present in it (crack, rub, looseness), the *twin* is the same record
(parameters, speed, unbalance, initial state, rub clearance as used, integration step) with only
that fault removed.  The fault's *effect* on a probe channel is the difference twin - record of
the two noise-free signals, less its least-squares mean and 1X line (an unknown unbalance or
static sag could produce any DC and 1X, so no detector can attribute those to the fault).  With
white measurement noise of standard deviation ``sigma_c`` on channel ``c``
(:func:`~rotorfault.simulate.noise.add_measurement_noise`), an ideal detector that knew both
waveforms separates the two hypotheses with

.. math::

    d'^2 = \\sum_{c \\in \\text{read}} \\frac{\\lVert r_c \\rVert^2}{\\sigma_c^2},\\qquad
    \\sigma_c^2 = \\frac{P_c}{10^{\\mathrm{SNR}/10}},

with ``r_c`` the residual effect and ``P_c`` the variance of the record's stored clean channel
(what the noise model scales its noise by).  So ``d'^2 = 10^(SNR/10) sum_c E_c / P_c``: storing
the effect energies ``E_c = ||r_c||^2`` and the powers ``P_c`` makes d' at any SNR a division
(:func:`fault_dprime`).  Its recall at false-alarm rate ``alpha`` is ``Phi(d' - z_alpha)``
(recall 0.9 at alpha = 0.05 needs d' = 2.93).

"The channels the model reads": the feature models read one probe plane (the disk probes
``disk_x``, ``disk_y`` by default: ``features.dataset.PROBE_CHANNELS``), the CNN both planes;
the energies are therefore stored per probe channel and summed over the channels asked for.

Two variants are stored beside the contract's d': the orbit-aware one
(:mod:`.orbit_visibility`: a change of the 1X orbit's shape counts; its names are re-exported
here) and the shaft-locked one (:mod:`.locked_visibility`: only the orders a fault locks to the
shaft count).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd

from .orbit_visibility import (  # the orbit-aware variant, re-exported here
    fault_dprime_orbit,
    has_orbit_visibility,
    orbit_column,
    orbit_columns,
    orbit_effect_energy,
)
from .records import CHANNELS, simulate_records

#: Version of what a test set's twins measure, kept in its ``dataset.json``: a dataset made
#: with another version is made again (1: per-channel effects; 2: also the orbit-aware ones;
#: 3: also the shaft-locked ones, :mod:`.locked_visibility`).
VISIBILITY_VERSION = 3
#: Faults whose visibility is measured (unbalance is a 1X fault: its effect is removed by
#: construction; the medium is not a fault).
VISIBILITY_FAULTS = ("crack", "rub", "looseness")
#: Probe channels whose effect energies and powers are stored.
EFFECT_CHANNELS = ("disk_x", "disk_y", "journal_x", "journal_y")
#: The channels the feature model reads by default (the disk probe plane).
DEFAULT_READ_CHANNELS = ("disk_x", "disk_y")


def effect_column(fault: str, channel: str | None = None) -> str:
    """Metadata column of a fault's effect energy (m^2): on one channel, or (``channel``
    None) summed over :data:`DEFAULT_READ_CHANNELS`.

    Examples
    --------
    >>> effect_column("crack"), effect_column("rub", "journal_x")
    ('effect_energy_crack', 'effect_energy_rub_journal_x')
    """
    _check_fault(fault)
    if channel is None:
        return f"effect_energy_{fault}"
    _check_channels([channel])
    return f"effect_energy_{fault}_{channel}"


def power_column(channel: str) -> str:
    """Metadata column of a channel's clean signal power (variance about its mean, m^2)."""
    _check_channels([channel])
    return f"signal_power_{channel}"


#: Metadata column naming the faults whose twin was flagged (comma-joined; their d' is NaN).
TWIN_FLAGGED_COLUMN = "twin_flagged"


def visibility_columns(channels: Sequence[str] = EFFECT_CHANNELS) -> list[str]:
    """Every metadata column :func:`fault_effects` adds, in order (for a machine dataset:
    :func:`~rotorfault.simulate.machine_visibility.machine_fault_effects` over its probe
    channels)."""
    cols = [effect_column(f, c) for f in VISIBILITY_FAULTS for c in channels]
    cols += [effect_column(f) for f in VISIBILITY_FAULTS]
    cols += [power_column(c) for c in channels]
    return [*cols, TWIN_FLAGGED_COLUMN]


def has_visibility(metadata: pd.DataFrame, channels: Sequence[str] | None = None) -> bool:
    """Whether a dataset's metadata carries the fault-visibility columns (test sets made with
    ``generate_dataset(..., visibility=True)``), for ``channels`` (default: the presets'
    four probe channels, or any channels the metadata has powers of)."""
    if channels is None:
        channels = [c.removeprefix("signal_power_") for c in metadata.columns
                    if c.startswith("signal_power_")] or list(EFFECT_CHANNELS)
    return all(c in metadata.columns for c in visibility_columns(channels))


def probe_pairs(channels: Sequence[str]) -> list[str]:
    """Probes whose x and y are both among ``channels``, in order.

    Examples
    --------
    >>> probe_pairs(["disk_x", "disk_y", "journal_x", "journal_y"])
    ['disk', 'journal']
    """
    out = []
    for c in channels:
        probe = c[:-2]
        if probe not in out and f"{probe}_x" in channels and f"{probe}_y" in channels:
            out.append(probe)
    return out


def _check_fault(fault: str) -> None:
    if fault not in VISIBILITY_FAULTS:
        raise ValueError(f"fault={fault!r}; valid: {', '.join(VISIBILITY_FAULTS)}")


def _check_channels(channels: Sequence[str]) -> None:
    """Channel names are ``<probe>_x`` / ``<probe>_y``: the presets' four probe channels or a
    machine's (``disk1_x``, ...)."""
    if isinstance(channels, str) or len(channels) == 0:
        raise ValueError(f"channels={channels!r} must be a non-empty sequence of channel names")
    bad = [c for c in channels if not (isinstance(c, str) and len(c) > 2
                                       and c[-2:] in ("_x", "_y"))]
    if bad:
        raise ValueError(f"unknown channel(s) {', '.join(map(repr, bad))}: channels are "
                         f"<probe>_x and <probe>_y (the presets': {', '.join(EFFECT_CHANNELS)})")


def twin_record(record: dict[str, Any], fault: str) -> dict[str, Any]:
    """The record with only ``fault`` removed (a new dict; everything else unchanged).

    crack: ``crack_depth = 0`` (sound shaft); rub: no stator (``rub = False``); looseness:
    the housing bolted (``looseness = False``: the same total vertical support stiffness,
    physics.md 11).

    Examples
    --------
    >>> from rotorfault.simulate import make_record
    >>> rec = make_record("lab", speed_rpm=3000, crack=True, rub=True)
    >>> twin = twin_record(rec, "crack")
    >>> twin["crack_depth"], twin["rub"], rec["crack_depth"] > 0
    (0.0, True, True)
    """
    _check_fault(fault)
    twin = dict(record)
    if fault == "crack":
        twin["crack_depth"] = 0.0
    elif fault == "rub":
        twin["rub"] = False
    else:
        twin["looseness"] = False
    return twin


def checked_difference(difference, fs: float, speed_hz: float) -> np.ndarray:
    """A twin difference as float64, checked: at least 4 samples along the last axis, finite,
    with positive ``fs`` and ``speed_hz`` (Hz)."""
    d = np.asarray(difference, dtype=np.float64)
    if d.ndim < 1 or d.shape[-1] < 4:
        raise ValueError("difference must have at least 4 samples along its last axis")
    if not np.all(np.isfinite(d)):
        raise ValueError("difference must be finite")
    if not (math.isfinite(fs) and fs > 0 and math.isfinite(speed_hz) and speed_hz > 0):
        raise ValueError(f"fs={fs} and speed_hz={speed_hz} must be positive (Hz)")
    return d


def effect_energy(difference: np.ndarray, fs: float, speed_hz: float) -> np.ndarray:
    """Energy of a signal difference after least-squares removal of its mean and 1X line,
    per channel.

    Parameters
    ----------
    difference : ndarray of shape (..., n_samples)
        Noise-free difference of two records (m), e.g. ``(n_channels, n_samples)``.
    fs : float
        Sample rate (Hz).
    speed_hz : float
        Rotation frequency (Hz) of the 1X line.

    Returns
    -------
    energy : ndarray of shape (...)
        ``sum_t r(t)^2`` (m^2) with ``r`` the residual of the least-squares fit of
        ``a + b cos(2 pi f t) + c sin(2 pi f t)``.

    Examples
    --------
    >>> t = np.arange(1000) / 1000.0
    >>> dc_1x = 3.0 + 2.0 * np.cos(2 * np.pi * 10 * t + 0.4)
    >>> float(effect_energy(dc_1x, 1000.0, 10.0)) < 1e-20
    True
    >>> round(float(effect_energy(dc_1x + np.sin(2 * np.pi * 20 * t), 1000.0, 10.0)), 6)
    500.0
    """
    d = checked_difference(difference, fs, speed_hz)
    n = d.shape[-1]
    if speed_hz * n / fs < 1.0:
        raise ValueError(f"a record of {n} samples at fs={fs:g} Hz holds less than one "
                         f"revolution at {speed_hz:g} Hz: its 1X line cannot be separated")
    t = np.arange(n) / fs
    basis = np.stack([np.ones(n), np.cos(2 * np.pi * speed_hz * t),
                      np.sin(2 * np.pi * speed_hz * t)], axis=1)
    q, _ = np.linalg.qr(basis)
    resid = d - (d @ q) @ q.T
    return np.einsum("...i,...i->...", resid, resid)


def noise_sigma(signal_power, snr_db) -> np.ndarray:
    """Standard deviation (m) of the white noise that
    :func:`~rotorfault.simulate.noise.add_measurement_noise` adds to a channel of clean
    variance ``signal_power`` (m^2) at ``snr_db``: ``sqrt(P / 10^(SNR/10))``.

    Examples
    --------
    >>> float(noise_sigma(4.0, 20.0))
    0.2
    """
    p = np.asarray(signal_power, dtype=float)
    snr = np.asarray(snr_db, dtype=float)
    if np.any(~np.isfinite(p) | (p < 0)):
        raise ValueError("signal_power must be finite and >= 0 (m^2)")
    if not np.all(np.isfinite(snr)):
        raise ValueError("snr_db must be finite (clean records have no noise)")
    return np.sqrt(p / 10.0 ** (snr / 10.0))


def simulate_twins(jobs: Sequence[tuple[int, str]], facts: Sequence[dict[str, Any]],
                   reference: dict[int, np.ndarray], simulate
                   ) -> tuple[dict[int, np.ndarray], dict[tuple[int, str], tuple]]:
    """Integrate the twins ``jobs`` (``(record index, fault)``) at their records' steps.

    ``simulate(items)`` integrates ``items``, a list of ``(record index, fault, max_dt)``:
    the record with that fault removed (``fault`` None: the record itself), with its step
    capped at ``max_dt``; it returns ``(signals, facts)``, one per item.  Each twin gets its
    record's step (``facts[b]["dt_s"]``); where a twin needs a smaller stable step, its
    record is integrated again with its twins at that step, so that every effect is a
    difference of two runs at one step.  Returns the reference signal of each record
    (``reference``, updated where a record was integrated again) and ``(signals, facts)`` of
    each twin.
    """
    sig, fac = simulate([(b, f, facts[b]["dt_s"]) for b, f in jobs])
    twin = {job: (sig[j], fac[j]) for j, job in enumerate(jobs)}
    reference = dict(reference)
    redo = sorted({b for b, f in jobs if twin[(b, f)][1]["dt_s"] != facts[b]["dt_s"]})
    if redo:               # a twin needs a smaller step: rerun its record and twins at it
        group = {b: [job for job in jobs if job[0] == b] for b in redo}
        step = {b: min(twin[job][1]["dt_s"] for job in group[b]) for b in redo}
        items = [(b, None, step[b]) for b in redo]
        items += [(b, f, step[b]) for b in redo for _, f in group[b]]
        sig2, fac2 = simulate(items)
        for k, b in enumerate(redo):
            reference[b] = sig2[k]
        k = len(redo)
        for b in redo:
            for job in group[b]:
                twin[job] = (sig2[k], fac2[k])
                k += 1
    return reference, twin


def measure_effects(labels: Sequence[dict[str, int]], facts: Sequence[dict[str, Any]],
                    signals: np.ndarray, ok: Sequence[int], simulate, energy, *,
                    channels: Sequence[str] = CHANNELS,
                    stored: Sequence[str] = EFFECT_CHANNELS,
                    read: Sequence[str] = DEFAULT_READ_CHANNELS, orbit=None,
                    locked=None) -> pd.DataFrame:
    """The :func:`visibility_columns` of records: powers of the ``ok`` records, twins of their
    present faults (:func:`simulate_twins` with ``simulate``) and each effect's energy per
    channel.

    ``signals`` (records, ``channels``, samples) are the records' clean signals; the powers
    and energies are stored for the ``stored`` channels, and ``effect_energy_<fault>`` sums
    the ``read`` ones.  ``energy(record index, difference)`` measures the twin - record
    difference of shape ``(len(stored), n_samples)`` (steady: :func:`effect_energy`;
    run-ups: :func:`~rotorfault.simulate.transient_visibility.block_effect_energy`).  The
    presets, their run-ups and the machines (:mod:`.machine_visibility`) all measure
    through this one function.  With ``orbit`` (``orbit(record index)`` -> ``(fs,
    speed_hz, one_plane)``) also the orbit-aware effect of each probe
    (:func:`orbit_columns`: :func:`orbit_effect_energy` where the rotor has one unbalance
    plane, else the contract's per-channel removal, whitened alike).  With ``locked``
    (``locked(record index, difference)`` -> energies per stored channel, steady:
    :func:`~.locked_visibility.locked_effect_energy`) also the shaft-locked effects
    (:func:`~.locked_visibility.locked_columns`)."""
    from .locked_visibility import locked_column, locked_columns

    cidx = [list(channels).index(c) for c in stored]
    probes = probe_pairs(stored)
    out = pd.DataFrame(np.nan, index=range(len(labels)),
                       columns=visibility_columns(stored)[:-1]
                       + (orbit_columns(probes) if orbit is not None else [])
                       + (locked_columns(stored) if locked is not None else []))
    out[TWIN_FLAGGED_COLUMN] = ""
    for b in ok:
        kept = signals[b, cidx].astype(np.float32).astype(np.float64)   # as stored
        for c, p in zip(stored, kept.var(axis=-1)):
            out.loc[b, power_column(c)] = p
    jobs = [(b, f) for b in ok for f in VISIBILITY_FAULTS if int(labels[b].get(f, 0))]
    if not jobs:
        return out
    reference, twin = simulate_twins(jobs, facts, {b: signals[b] for b in ok}, simulate)
    for b, f in jobs:
        t_sig, t_facts = twin[(b, f)]
        if t_facts["status"] != "ok" or not np.all(np.isfinite(reference[b])):
            flagged = out.loc[b, TWIN_FLAGGED_COLUMN]
            out.loc[b, TWIN_FLAGGED_COLUMN] = f if not flagged else f"{flagged},{f}"
            continue
        diff = t_sig[cidx] - reference[b][cidx]
        e = energy(b, diff)
        for c, value in zip(stored, e):
            out.loc[b, effect_column(f, c)] = value
        out.loc[b, effect_column(f)] = sum(e[list(stored).index(c)] for c in read)
        if locked is not None:
            e_locked = locked(b, diff)
            for c, value in zip(stored, e_locked):
                out.loc[b, locked_column(f, c)] = value
            out.loc[b, locked_column(f)] = sum(e_locked[list(stored).index(c)] for c in read)
        if orbit is not None:
            fs, speed_hz, one_plane = orbit(b)
            for probe in probes:
                pair = [list(stored).index(f"{probe}_{a}") for a in "xy"]
                power = out.loc[b, [power_column(stored[k]) for k in pair]].to_numpy(float)
                if one_plane:
                    value = orbit_effect_energy(diff[pair], t_sig[cidx][pair], fs, speed_hz,
                                                power)
                else:                  # two planes: any x/y 1X is an unbalance's
                    value = float(np.sum(e[pair] / power))
                out.loc[b, orbit_column(f, probe)] = value
    return out


def fault_effects(records: Sequence[dict[str, Any]], labels: Sequence[dict[str, int]],
                  facts: Sequence[dict[str, Any]], signals: np.ndarray, *, fs: float,
                  duration_s: float) -> pd.DataFrame:
    """Simulate the one-fault-removed twins of records and measure each fault's effect.

    Parameters
    ----------
    records : sequence of dict, length B
        The records as simulated (:func:`~rotorfault.simulate.records.make_record` form).
    labels : sequence of dict, length B
        Final labels of each record (a fault is *present* where its label is 1; a labelled
        fault that was not physically active has label 0 and gets no twin).
    facts : sequence of dict, length B
        ``SimulationResult.facts`` of the records (``status``, ``dt_s``).
    signals : ndarray of shape (B, len(CHANNELS), n_samples)
        The records' clean signals (m), float64 as simulated.
    fs : float
        Sample rate (Hz).
    duration_s : float
        Kept record length (s), as the records were simulated with.

    Returns
    -------
    effects : DataFrame of B rows, columns :func:`visibility_columns`
        ``effect_energy_<fault>_<channel>`` (m^2; NaN where the fault is absent, the record
        flagged or the twin flagged), ``effect_energy_<fault>`` (the sum over the disk
        probes), ``signal_power_<channel>`` (m^2: variance of the channel as stored, float32,
        about its mean; NaN for a flagged record) and ``twin_flagged`` (faults whose twin
        was flagged, comma-joined).

    Notes
    -----
    Each twin is integrated with the same step as its record (``max_dt`` set to the record's
    step; static initial state, transient and sampling as the record).  Where a twin needs a
    smaller stable step, the record is integrated again together with its twins at that
    step, and the effects are the differences of those runs.
    """
    n_rec = len(records)
    if not (len(labels) == len(facts) == n_rec):
        raise ValueError(f"records ({n_rec}), labels ({len(labels)}) and facts "
                         f"({len(facts)}) must have the same length")
    sig = np.asarray(signals, dtype=np.float64)
    if sig.ndim != 3 or sig.shape[:2] != (n_rec, len(CHANNELS)):
        raise ValueError(f"signals must have shape ({n_rec}, {len(CHANNELS)}, n_samples), "
                         f"got {sig.shape}")
    from .locked_visibility import locked_effect_energy

    ok = [b for b in range(n_rec) if facts[b]["status"] == "ok"]

    def simulate(items):
        recs = [{**(records[b] if f is None else twin_record(records[b], f)), "max_dt": dt}
                for b, f, dt in items]
        sim = simulate_records(recs, fs=fs, duration_s=duration_s)
        return sim.signals, sim.facts

    def energy(b, diff):
        return effect_energy(diff, fs, records[b]["omega"] / (2 * math.pi))

    def orbit(b):                      # the presets have one unbalance plane: the disk
        return fs, records[b]["omega"] / (2 * math.pi), True

    def locked(b, diff):
        return locked_effect_energy(diff, fs, records[b]["omega"] / (2 * math.pi))

    return measure_effects(labels, facts, sig, ok, simulate, energy, orbit=orbit,
                           locked=locked)


def fault_dprime(metadata: pd.DataFrame, fault: str, snr_db=None, *,
                 channels: Sequence[str] = DEFAULT_READ_CHANNELS) -> np.ndarray:
    """Ideal-observer detectability d' of a fault in each record at an SNR.

    Parameters
    ----------
    metadata : DataFrame of n rows
        Rows of a dataset's metadata with the :func:`visibility_columns`.
    fault : {"crack", "rub", "looseness"}
    snr_db : float, array_like of shape (n,), or None
        SNR in dB per row (one value for all); None or ``inf``: clean (no noise).
    channels : sequence of str
        The channels the model reads (default the disk probes); d'^2 is summed over them.

    Returns
    -------
    dprime : ndarray of shape (n,)
        ``sqrt(sum_c E_c / sigma_c^2)``; NaN where the fault is absent or its twin was
        flagged; at clean rows ``inf`` where the effect is non-zero (0 where it is exactly 0).
        A channel without variation gets no noise: its non-zero effect gives ``inf``.

    Examples
    --------
    >>> meta = pd.DataFrame({"effect_energy_crack_disk_x": [4.0, np.nan],
    ...                      "effect_energy_crack_disk_y": [0.0, np.nan],
    ...                      "signal_power_disk_x": [1.0, 1.0],
    ...                      "signal_power_disk_y": [1.0, 1.0]})
    >>> fault_dprime(meta, "crack", 20.0).tolist()       # sqrt(4 / 0.01)
    [20.0, nan]
    """
    _check_fault(fault)
    return channel_dprime(metadata, [effect_column(fault, c) for c in channels], channels,
                          snr_db, "generate the dataset with visibility=True (test sets of "
                          "`rotorfault run`)")


def snr_per_row(snr_db, n: int) -> np.ndarray:
    """The SNR (dB) of each of ``n`` rows: one value for all or one per row; None (clean) is
    ``inf``; NaN and ``-inf`` are refused."""
    raw = np.full(n, np.inf) if snr_db is None else np.asarray(snr_db, dtype=float)
    snr = np.broadcast_to(raw, (n,)) if raw.ndim == 0 else raw
    if snr.shape != (n,) or np.any(np.isnan(snr)) or np.any(snr == -np.inf):
        raise ValueError(f"snr_db must be one value or one per row ({n}), not NaN or -inf")
    return snr


def channel_dprime(metadata: pd.DataFrame, energy_columns: Sequence[str],
                   channels: Sequence[str], snr_db, hint: str) -> np.ndarray:
    """``sqrt(sum_c 10^(SNR/10) E_c / P_c)`` per row, from the effect-energy columns (one per
    channel of ``channels``) and the channels' powers: the d' of :func:`fault_dprime` and its
    variants (``hint`` says how to get columns that are missing)."""
    _check_channels(channels)
    need = list(energy_columns) + [power_column(c) for c in channels]
    missing = [c for c in need if c not in metadata.columns]
    if missing:
        raise ValueError(f"metadata lacks {', '.join(missing[:3])}: {hint}")
    n = len(metadata)
    energy = metadata[list(energy_columns)].to_numpy(dtype=float)
    power = metadata[[power_column(c) for c in channels]].to_numpy(dtype=float)
    snr = snr_per_row(snr_db, n)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(power > 0, energy / power, np.where(energy > 0, np.inf, 0.0))
        ratio = np.where(np.isnan(energy), np.nan, ratio)
        gain = 10.0 ** (snr / 10.0)
        d2 = np.where(ratio == 0.0, 0.0, gain[:, None] * ratio)
    return np.sqrt(d2.sum(axis=1))


__all__ = ["DEFAULT_READ_CHANNELS", "EFFECT_CHANNELS", "TWIN_FLAGGED_COLUMN",
           "VISIBILITY_FAULTS", "VISIBILITY_VERSION", "channel_dprime", "checked_difference",
           "effect_column",
           "effect_energy", "fault_dprime",
           "fault_dprime_orbit", "has_orbit_visibility", "orbit_column", "orbit_columns",
           "orbit_effect_energy", "probe_pairs",
           "fault_effects", "has_visibility", "measure_effects", "noise_sigma", "power_column",
           "simulate_twins", "snr_per_row", "twin_record", "visibility_columns"]
