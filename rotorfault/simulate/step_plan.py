"""The step plan of a batch of records (integration step, decimation factor, transient and
lead-in steps) and the anti-alias filter it decimates through; shared by the 4-DOF kernel
(:mod:`.integrate`) and the machine kernel (:mod:`.machine_integrate`)."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.signal import firwin

#: Half-length of the anti-alias FIR in output samples: ``M = FIR_HALF_TAPS_PER_Q * q`` steps.
FIR_HALF_TAPS_PER_Q = 16
#: Passband edge of the anti-alias filter as a fraction of the output rate ``fs``.
PASSBAND_FRACTION = 0.38


def anti_alias_taps(q: int) -> np.ndarray:
    """Zero-phase low-pass FIR for decimation by ``q``: ``32 q + 1`` Kaiser taps (beta 8), flat
    to 0.01 dB up to ``0.37 fs`` (0.02 dB at ``0.38 fs``) and at least 80 dB down from
    ``0.6 fs`` (``fs`` = output rate, so nothing above ``0.6 fs`` folds below ``0.4 fs``), unit
    DC gain.

    Examples
    --------
    >>> taps = anti_alias_taps(5)
    >>> taps.size, round(float(taps.sum()), 12)
    (161, 1.0)
    """
    if int(q) != q or q < 2:
        raise ValueError(f"q={q} must be an integer >= 2")
    taps = firwin(2 * FIR_HALF_TAPS_PER_Q * q + 1, 0.9 / q, window=("kaiser", 8.0))
    return taps / taps.sum()


@dataclass(frozen=True)
class StepPlan:
    """Integration plan of a batch: per-record step (s), decimation factor and step counts.

    The kept window of record ``b`` starts at ``t0 = n_transient[b] dt[b]``; its integration
    starts ``n_lead[b]`` steps before ``t = 0`` (negative: after ``t = 0``), i.e.
    ``n_transient + n_lead`` steps before the window, so a record can settle for longer or
    shorter than ``t0`` while the window keeps its times and phase; None means no lead (the
    integration starts at ``t = 0``).

    ``coarse[b]`` and ``n_coarse[b]`` (machine records, :func:`with_coarse_settling`): the
    first ``n_coarse`` steps of record ``b`` are of ``coarse dt`` each, covering the first
    ``coarse n_coarse`` fine steps' time; None means every step is ``dt``.
    """

    dt: np.ndarray
    q: np.ndarray
    n_transient: np.ndarray
    n_out: int
    fs: float
    n_lead: np.ndarray | None = None
    coarse: np.ndarray | None = None
    n_coarse: np.ndarray | None = None

    @property
    def lead(self) -> np.ndarray:
        """Steps integrated before ``t = 0`` (negative: the start is after ``t = 0``), shape
        ``(B,)`` (zeros without a lead)."""
        if self.n_lead is None:
            return np.zeros(np.shape(self.dt), dtype=np.int64)
        return np.asarray(self.n_lead, dtype=np.int64)

    @property
    def t_start(self) -> np.ndarray:
        """Time (s) of each record's initial state (``-n_lead dt``, 0 without a lead)."""
        return -self.lead * self.dt

    @property
    def settle_dt(self) -> np.ndarray:
        """Step (s) of each record's coarse settling, ``coarse dt`` (``dt`` where it takes no
        coarse step), shape ``(B,)``."""
        if self.coarse is None or self.n_coarse is None:
            return np.asarray(self.dt, dtype=float)
        return np.where(np.asarray(self.n_coarse) > 0, self.coarse * self.dt, self.dt)

    @property
    def n_settle(self) -> np.ndarray:
        """Steps integrated before the kept window (``n_transient + n_lead``)."""
        return self.n_transient + self.lead


def with_coarse_settling(plan: StepPlan, coarse_dt, fine_s) -> StepPlan:
    """``plan`` settling with a longer step where its output is not sampled.

    The discarded start of a record, except its last ``fine_s`` seconds and the filter's
    lead-in, is integrated in steps of ``m dt``, ``m`` the largest integer with
    ``m dt <= coarse_dt`` (the caller keeps ``coarse_dt`` within the record's stability
    limit).  The start only has to ring down: its slow modes, which set how long that takes,
    come out nearly as accurately as with ``dt`` (RK4's error grows as the fourth power of
    step times frequency) and what they carry into the window is that small error, and its
    fast ones, which the longer step gets wrong, die out within the fine tail.  ``m = 1``
    leaves the plan's arithmetic exactly as it was.

    Parameters
    ----------
    plan : StepPlan
        Without a lead (``n_lead`` None).
    coarse_dt : float or ndarray of shape (B,)
        Longest step (s) each record may settle with (within its RK4 stability limit); 0 or
        at most ``dt``: none.
    fine_s : float or ndarray of shape (B,)
        Time (s) before the window that is integrated with ``dt`` all the same.

    Examples
    --------
    >>> plan = plan_steps(np.array([100.0]), 5120.0, 1.0, 3.0, steps_per_rev=128, max_dt=1e-4)
    >>> out = with_coarse_settling(plan, 3.2e-4, 0.3)
    >>> int(out.coarse[0]), int(out.n_coarse[0])
    (3, 9205)
    """
    if plan.n_lead is not None:
        raise ValueError("coarse settling needs a plan without a lead")
    longest = np.broadcast_to(np.asarray(coarse_dt, dtype=float), plan.dt.shape)
    fine = np.broadcast_to(np.asarray(fine_s, dtype=float), plan.dt.shape)
    if not np.all(np.isfinite(longest) & (longest >= 0)):
        raise ValueError("coarse_dt must be finite and >= 0")
    if not np.all(np.isfinite(fine) & (fine >= 0)):
        raise ValueError("fine_s must be finite and >= 0")
    coarse = np.maximum(np.floor(longest / plan.dt + 1e-9), 1).astype(np.int64)
    n_fine = np.round(fine / plan.dt).astype(np.int64) + FIR_HALF_TAPS_PER_Q * plan.q
    n_coarse = np.where(coarse > 1, np.maximum(plan.n_transient - n_fine, 0) // coarse, 0)
    return replace(plan, coarse=coarse, n_coarse=n_coarse.astype(np.int64))


def plan_steps(omega, fs: float, duration_s: float, transient_s, *, steps_per_rev,
               max_dt, settle_s=None) -> StepPlan:
    """Choose per-record steps: ``dt = 1 / (q fs)`` with the smallest integer ``q`` such that
    ``dt <= min(2 pi / (steps_per_rev omega), max_dt)`` (physics.md 8.1 and 8.5).

    Parameters
    ----------
    omega : ndarray of shape (B,)
        Spin speeds (rad/s), > 0.
    fs : float
        Output (sensor) sample rate (Hz).
    duration_s : float
        Kept record length (s); ``n_out = round(duration_s * fs)`` samples.
    transient_s : float or ndarray of shape (B,)
        Discarded start (s).
    steps_per_rev : float or ndarray of shape (B,)
        Minimum integration steps per revolution.
    max_dt : float or ndarray of shape (B,)
        Largest step allowed by the stiffness of the model (s).
    settle_s : float or ndarray of shape (B,), optional
        Integrated time before the kept window (s; at least the filter's half-length): the
        integration starts at ``t = transient_s - settle_s`` (``n_lead`` steps before
        ``t = 0``), so the window keeps its times.  Default: ``transient_s`` (start at 0).

    Returns
    -------
    StepPlan

    Examples
    --------
    >>> plan = plan_steps(np.array([700.0, 1500.0]), 10_000.0, 1.0, 0.3, steps_per_rev=200,
    ...                   max_dt=2e-5)
    >>> plan.q.tolist(), plan.dt.tolist(), plan.n_out
    ([5, 5], [2e-05, 2e-05], 10000)
    """
    omega = np.asarray(omega, dtype=float)
    if omega.ndim != 1 or omega.size == 0 or not np.all(np.isfinite(omega)) or np.any(omega <= 0):
        raise ValueError("omega must be a non-empty 1-D array of positive speeds (rad/s)")
    if not (np.isfinite(fs) and fs > 0 and np.isfinite(duration_s) and duration_s * fs >= 1):
        raise ValueError(f"fs={fs} and duration_s={duration_s} must give at least one sample")
    for name, val in (("transient_s", transient_s), ("steps_per_rev", steps_per_rev),
                      ("max_dt", max_dt)):
        arr = np.asarray(val, dtype=float)
        if not np.all(np.isfinite(arr)) or np.any(arr < 0) or (name != "transient_s"
                                                               and np.any(arr == 0)):
            raise ValueError(f"{name} must be finite and positive")
    dt_rule = np.minimum(2.0 * np.pi / (np.asarray(steps_per_rev, float) * omega),
                         np.asarray(max_dt, float))
    # q >= 2: the output is always anti-alias filtered (physics.md 8.5)
    q = np.maximum(np.ceil(1.0 / (fs * dt_rule) - 1e-9), 2).astype(np.int64)
    dt = 1.0 / (q * fs)
    n_out = int(round(duration_s * fs))
    half = FIR_HALF_TAPS_PER_Q * q
    n_transient = np.maximum(np.round(np.asarray(transient_s, float) / dt).astype(np.int64),
                             half)
    n_lead = None
    if settle_s is not None:
        settle = np.asarray(settle_s, dtype=float)
        if not np.all(np.isfinite(settle)):
            raise ValueError("settle_s must be finite")
        n_settle = np.maximum(np.round(settle / dt).astype(np.int64), half)
        n_lead = np.broadcast_to(n_settle - n_transient, dt.shape).copy()
    n_transient = np.broadcast_to(n_transient, dt.shape).copy()
    return StepPlan(dt=dt, q=q, n_transient=n_transient, n_out=n_out, fs=float(fs),
                    n_lead=n_lead)


__all__ = ["FIR_HALF_TAPS_PER_Q", "PASSBAND_FRACTION", "StepPlan", "anti_alias_taps",
           "plan_steps", "with_coarse_settling"]
