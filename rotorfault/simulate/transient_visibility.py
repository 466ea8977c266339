"""Fault visibility of run-ups and coast-downs: one-fault-removed twins under the same profile.

The steady definition (:mod:`~rotorfault.simulate.visibility`) removes from a fault's effect
(twin - record, noise free) its least-squares mean and 1X line, because an unknown unbalance or
sag could produce any DC and 1X.  Through a run-up the 1X response of an unknown unbalance is
not one line: its amplitude and phase follow the rotor's receptance across the speed range.
Here the mean and the 1X line are removed *per block* of :data:`EFFECT_BLOCK_REVS` whole
shaft revolutions (:func:`block_effect_energy`): whatever a slowly varying DC and 1X could
explain (any unbalance, any change of the 1X Bode that a crack's lower stiffness makes near the
critical) is not counted, and what stays is the effect's content at the other orders: a crack's
2X resonance at half the critical, a rub's or a loose housing's harmonics and sub-harmonics.
With white measurement noise the ideal observer's d' is then the steady formula
(:func:`~rotorfault.simulate.visibility.fault_dprime`): the columns stored are the same.

Twins are integrated by :func:`~rotorfault.simulate.run_up.simulate_run_ups` under the
record's own profile with the record's step; where a twin needs a smaller stable step, the
record is integrated again with its twins at that step (as the steady twins).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd

from .records import CHANNELS
from .run_up import simulate_run_ups
from .speed_profile import SpeedProfile
from .visibility import measure_effects, twin_record

#: Revolutions per block over which a run-up effect's mean and 1X line are removed.
EFFECT_BLOCK_REVS = 1


def block_effect_energy(difference, angle, revs_per_block: int = EFFECT_BLOCK_REVS
                        ) -> np.ndarray:
    """Energy of a run-up's signal difference after removing, in each block of whole shaft
    revolutions, its least-squares mean and 1X line.

    Parameters
    ----------
    difference : array_like of shape (..., n_samples)
        Noise-free difference of two records (m), e.g. ``(n_channels, n_samples)``.
    angle : array_like of shape (n_samples,)
        Shaft angle at each sample (rad, increasing or decreasing monotonically).
    revs_per_block : int
        Revolutions per block; the samples after the last whole block join the last block.

    Returns
    -------
    energy : ndarray of shape (...)
        ``sum_t r(t)^2`` (m^2), ``r`` the residual of the per-block fit of
        ``a + b cos(angle) + c sin(angle)``.

    Examples
    --------
    >>> fs = 1000.0
    >>> t = np.arange(4000) / fs
    >>> angle = 2 * np.pi * (10 * t + 2 * t**2)                   # 10 -> 26 Hz
    >>> slow_1x = (1 + t) * np.cos(angle + 0.3 * t)               # amplitude and phase drift
    >>> float(block_effect_energy(slow_1x, angle)) < 1e-3 * float(np.sum(slow_1x**2))
    True
    >>> two_x = 0.1 * np.cos(2 * angle)
    >>> round(float(block_effect_energy(slow_1x * 0 + two_x, angle) / np.sum(two_x**2)), 2)
    1.0
    """
    d = np.asarray(difference, dtype=np.float64)
    th = np.asarray(angle, dtype=np.float64)
    if d.ndim < 1 or th.ndim != 1 or d.shape[-1] != th.size:
        raise ValueError(f"difference (..., n) and angle (n,) must share the sample axis, got "
                         f"{d.shape} and {th.shape}")
    if not (np.all(np.isfinite(d)) and np.all(np.isfinite(th))):
        raise ValueError("difference and angle must be finite")
    if isinstance(revs_per_block, bool) or not isinstance(revs_per_block, int | np.integer) \
            or revs_per_block < 1:
        raise ValueError(f"revs_per_block={revs_per_block!r} must be a positive integer")
    revs = np.abs(th - th[0]) / (2 * math.pi)
    n_blocks = int(revs[-1] // revs_per_block)
    if n_blocks < 1:
        raise ValueError(f"the record turns {revs[-1]:.2f} revolutions, fewer than one block "
                         f"of {revs_per_block}: its 1X cannot be separated")
    block = np.minimum((revs // revs_per_block).astype(int), n_blocks - 1)
    flat = d.reshape(-1, th.size)
    energy = np.zeros(flat.shape[0])
    edges = np.flatnonzero(np.diff(block)) + 1
    for idx in np.split(np.arange(th.size), edges):
        basis = np.stack([np.ones(idx.size), np.cos(th[idx]), np.sin(th[idx])], axis=1)
        q, _ = np.linalg.qr(basis)
        part = flat[:, idx]
        resid = part - (part @ q) @ q.T
        energy += np.einsum("ij,ij->i", resid, resid)
    return energy.reshape(d.shape[:-1])


def run_up_fault_effects(records: Sequence[dict[str, Any]], profiles: Sequence[SpeedProfile],
                         labels: Sequence[dict[str, int]], facts: Sequence[dict[str, Any]],
                         signals: np.ndarray, angles: Sequence[np.ndarray], *, fs: float,
                         highest_order: float) -> pd.DataFrame:
    """Simulate the one-fault-removed twins of run-up records and measure each fault's effect.

    Parameters
    ----------
    records, profiles : sequences of length B
        The records as simulated and their speed profiles (None for a record that was not
        simulated).
    labels : sequence of dict
        Final labels (a fault is present where its label is 1).
    facts : sequence of dict
        The run-ups' facts (``status``, ``dt_s``).
    signals : ndarray of shape (B, len(CHANNELS), n_samples)
        The records' clean signals (m) as simulated.
    angles : sequence of ndarray of shape (n_samples,)
        Shaft angle of each record at its samples (rad).
    fs : float
        Sample rate (Hz).
    highest_order : float
        As the records were simulated with (``simulate_run_ups``).

    Returns
    -------
    effects : DataFrame of B rows, columns
        :func:`~rotorfault.simulate.visibility.visibility_columns`, as the steady
        :func:`~rotorfault.simulate.visibility.fault_effects`, with the effect energies of
        :func:`block_effect_energy`.
    """
    n_rec = len(records)
    if not (len(profiles) == len(labels) == len(facts) == len(angles) == n_rec):
        raise ValueError("records, profiles, labels, facts and angles must have one length")
    sig = np.asarray(signals, dtype=np.float64)
    if sig.ndim != 3 or sig.shape[:2] != (n_rec, len(CHANNELS)):
        raise ValueError(f"signals must have shape ({n_rec}, {len(CHANNELS)}, n_samples), "
                         f"got {sig.shape}")
    ok = [b for b in range(n_rec) if facts[b]["status"] == "ok" and profiles[b] is not None]

    def simulate(items):
        recs = [{**(records[b] if f is None else twin_record(records[b], f)), "max_dt": dt}
                for b, f, dt in items]
        res = simulate_run_ups(recs, [profiles[b] for b, _, _ in items], fs=fs,
                               highest_order=highest_order)
        return [r.signals for r in res], [r.facts for r in res]

    def energy(b, diff):
        return block_effect_energy(diff, angles[b])

    return measure_effects(labels, facts, sig, ok, simulate, energy)


__all__ = ["EFFECT_BLOCK_REVS", "block_effect_energy", "run_up_fault_effects"]
