"""Batched fixed-step RK4 integration with in-kernel anti-alias decimation (physics.md 8).

Each record of a batch is integrated independently (its own step, on one thread), so a
record's output depends only on its own parameters: the same record gives the same bits
whatever batch it is computed in.  The threads take the records round robin, most work first,
so that they finish together.  The step follows physics.md 8.1
(``dt = min(2 pi / (steps_per_rev omega), max_dt)``), rounded down so that the sensor rate is an
integer fraction ``fs = 1 / (q dt)`` of the integration rate.  The kept window starts at
``transient_s``; the integration starts there or earlier or later (the plan's ``n_lead``: a
warm-started record settles for less than ``transient_s``, an unsettled one for more) without
moving the window (8.3).  The window is low-pass filtered by a zero-phase (centred,
linear-phase) Kaiser FIR, flat to 0.02 dB up to ``0.38 fs`` and 80 dB down from ``0.6 fs``, and
sampled at ``fs`` (8.5); it is stored in polyphase order so that the filter runs on contiguous
samples.  Every kept integration step is checked: non-finite state, divergence, eccentricity
above the bearing limit and rub penetration beyond the contact law's range flag the record (and
stop its integration); so does dry whip (physics.md 4.3), recognised as backward whirl about the
stator during most of a window spent mostly in contact, or as a run-away while rubbing.
A record may follow a speed profile (a run-up or coast-down, :mod:`.speed_profile`): its
stages then take the speed, angular acceleration and integrated shaft angle from the profile
(:func:`_rk4_step_profile`); a constant profile, the default, runs the steady arithmetic.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from numba import njit

from ._jit import jit, jit_parallel, prange
from .model import (
    C_BETA,
    H_FREE,
    LIM_DISP,
    LIM_ECC,
    LIM_PEN,
    N_DOF,
    N_PARAMS,
    N_STATE,
    OIL,
    OIL_C,
    OMEGA,
    RUB_DELTA,
    RUB_ON,
    RUB_XS,
    RUB_YS,
    UNB_PHASE,
    journal_eccentricity,
    rotor_derivatives_at,
    rotor_derivatives_speed,
    rub_penetration,
)
from .speed_profile import (
    KIND_CONSTANT,
    KIND_EXPONENTIAL,
    KIND_LINEAR,
    N_PROFILE,
    PR_KIND,
    PR_RAMP,
    PR_TAU,
    PR_W0,
    profile_at,
)
from .step_plan import (
    FIR_HALF_TAPS_PER_Q,
    StepPlan,
    anti_alias_taps,
)

#: Record status codes written by the kernel.
STATUS_NAMES = ("ok", "non_finite", "diverged", "bearing_eccentricity", "dry_whip")
STATUS_OK, STATUS_NONFINITE, STATUS_DIVERGED, STATUS_ECCENTRICITY, STATUS_DRY_WHIP = range(5)

#: Dry whip: at least this contact fraction with at least this share of it whirling backwards.
DRY_WHIP_CONTACT = 0.5
DRY_WHIP_BACKWARD = 0.5

# columns of the per-record statistics array
(ST_STATUS, ST_CONTACT, ST_LIFTOFF, ST_MAX_ECC, ST_MAX_PEN, ST_N_POINCARE, ST_FAIL_TIME,
 ST_MAX_DISP) = range(8)
N_STATS = 8


@njit(cache=True, nogil=True, fastmath=False, error_model="numpy", inline="always")
def _rk4_step(t, s, p, h, k1, k2, k3, k4, tmp, trig, cb, sb):
    """One RK4 step (inlined into the kernel's loops: no call per step).  ``trig`` holds
    ``cos, sin`` of the unbalance angle at ``t`` (in) and is updated to ``t + h`` (out); the
    two half-step stages share one evaluation of it, and ``cb, sb`` are ``cos, sin`` of the
    crack offset.  The angles are computed from the step's time, never accumulated, so they do
    not drift."""
    w = p[OMEGA]
    phase = p[UNB_PHASE]
    ch = math.cos(w * (t + 0.5 * h) + phase)
    sh = math.sin(w * (t + 0.5 * h) + phase)
    c1 = math.cos(w * (t + h) + phase)
    s1 = math.sin(w * (t + h) + phase)
    rotor_derivatives_at(s, p, trig[0], trig[1], cb, sb, k1)
    for i in range(N_STATE):
        tmp[i] = s[i] + 0.5 * h * k1[i]
    rotor_derivatives_at(tmp, p, ch, sh, cb, sb, k2)
    for i in range(N_STATE):
        tmp[i] = s[i] + 0.5 * h * k2[i]
    rotor_derivatives_at(tmp, p, ch, sh, cb, sb, k3)
    for i in range(N_STATE):
        tmp[i] = s[i] + h * k3[i]
    rotor_derivatives_at(tmp, p, c1, s1, cb, sb, k4)
    trig[0] = c1
    trig[1] = s1
    for i in range(N_STATE):
        s[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@jit
def _rk4_step_profile(t, s, p, h, k1, k2, k3, k4, tmp, trig, cb, sb, prof):
    """:func:`_rk4_step` under a speed profile ``prof`` (a run-up or coast-down,
    :mod:`~rotorfault.simulate.speed_profile`): the same stages with the speed, the angular
    acceleration and the integrated shaft angle of the profile at ``t``, ``t + h/2`` and
    ``t + h`` (``trig[2:4]``: speed and acceleration at ``t``, in and out)."""
    phase = p[UNB_PHASE]
    wh, ah, phh = profile_at(prof, t + 0.5 * h)
    w1, a1, ph1 = profile_at(prof, t + h)
    ch = math.cos(phh + phase)
    sh = math.sin(phh + phase)
    c1 = math.cos(ph1 + phase)
    s1 = math.sin(ph1 + phase)
    rotor_derivatives_speed(s, p, trig[2], trig[3], trig[0], trig[1], cb, sb, k1)
    for i in range(N_STATE):
        tmp[i] = s[i] + 0.5 * h * k1[i]
    rotor_derivatives_speed(tmp, p, wh, ah, ch, sh, cb, sb, k2)
    for i in range(N_STATE):
        tmp[i] = s[i] + 0.5 * h * k2[i]
    rotor_derivatives_speed(tmp, p, wh, ah, ch, sh, cb, sb, k3)
    for i in range(N_STATE):
        tmp[i] = s[i] + h * k3[i]
    rotor_derivatives_speed(tmp, p, w1, a1, c1, s1, cb, sb, k4)
    trig[0] = c1
    trig[1] = s1
    trig[2] = w1
    trig[3] = a1
    for i in range(N_STATE):
        s[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@jit
def hermite(y0, v0, y1, v1, h, u):
    """Cubic Hermite interpolation at fraction ``u`` of a step ``h``."""
    u2 = u * u
    u3 = u2 * u
    return ((2 * u3 - 3 * u2 + 1) * y0 + (u3 - 2 * u2 + u) * h * v0
            + (-2 * u3 + 3 * u2) * y1 + (u3 - u2) * h * v1)


@jit
def fir_decimate(raw, taps, q, out):
    """``out[k] = sum_i taps[i] raw[k q + i]`` for every output sample ``k`` (the zero-phase
    anti-alias filter of a kept window and its margins, sampled at every ``q``-th step).
    Taps outside, samples inside: independent accumulators, no serial add chain."""
    n_out = out.shape[0]
    for k in range(n_out):
        out[k] = taps[0] * raw[k * q]
    for i in range(1, taps.shape[0]):
        ti = taps[i]
        for k in range(n_out):
            out[k] += ti * raw[k * q + i]


@jit
def _state_bad(s, limit):
    z = 0.0
    for i in range(N_STATE):
        z += s[i] - s[i]        # +0 for every finite entry: NaN if any is NaN or infinite
    if z != 0.0:
        return STATUS_NONFINITE
    if abs(s[2]) > limit or abs(s[3]) > limit:
        return STATUS_DIVERGED
    return STATUS_OK


#: Relative margin of the squared-radius gates of the window statistics (see the kernel).
GATE_MARGIN = 1.0 - 1e-9
#: Output samples per block of the polyphase FIR (its working set stays in the L1 cache).
FIR_BLOCK = 512


@jit
def fir_decimate_polyphase(raw, taps, out):
    """:func:`fir_decimate` on a window stored in polyphase order: ``raw[r, m]`` is step
    ``m q + r`` (shape ``(q, n_out + 2 FIR_HALF_TAPS_PER_Q)``), so that
    ``out[k] = sum_i taps[i] raw[i % q, k + i // q]`` reads contiguous samples through
    slices (SIMD, no negative-index wraparound checks), while every ``out[k]`` adds the same
    products in the same order as :func:`fir_decimate` (bit-identical).  Blocks of
    :data:`FIR_BLOCK` outputs keep the data in cache."""
    q = raw.shape[0]
    n_out = out.shape[0]
    n_taps = taps.shape[0]
    t0 = taps[0]
    for k0 in range(0, n_out, FIR_BLOCK):
        k1 = min(k0 + FIR_BLOCK, n_out)
        n = k1 - k0
        dst = out[k0:k1]
        src = raw[0, k0:k1]
        for k in range(n):
            dst[k] = t0 * src[k]
        for i in range(1, n_taps):
            ti = taps[i]
            a = i // q
            src = raw[i % q, k0 + a:k1 + a]
            for k in range(n):
                dst[k] += ti * src[k]


@jit
def _integrate_record(b, state0, params, dt, n_transient, n_lead, q, taps_bank, n_out,
                      signals, poincare, stats, profiles):
    """Integrate record ``b`` of the batch (see :func:`integrate_batch`) and write its
    signals, Poincare samples and statistics (no Poincare samples under a speed profile)."""
    p = params[b]
    prof = profiles[b]
    steady = int(prof[PR_KIND]) == KIND_CONSTANT
    max_poincare = poincare.shape[1] if steady else 0
    s = state0[b].copy()
    h = dt[b]
    qb = q[b]
    half = FIR_HALF_TAPS_PER_Q * qb
    n_taps = 2 * half + 1
    taps = taps_bank[qb, :n_taps]
    n_window = n_out * qb                    # integration steps inside the kept window
    n_raw = n_window + 2 * half              # plus the filter margins on both sides
    n_ch = N_DOF if p[H_FREE] > 0.5 else N_DOF - 1   # a rigid housing channel is zero
    # the window in polyphase order: raw[c, r, m] is step m qb + r (fir_decimate_polyphase)
    raw = np.empty((n_ch, qb, n_out + 2 * FIR_HALF_TAPS_PER_Q))
    k1 = np.empty(N_STATE)
    k2 = np.empty(N_STATE)
    k3 = np.empty(N_STATE)
    k4 = np.empty(N_STATE)
    tmp = np.empty(N_STATE)
    prev = np.empty(N_STATE)
    trig = np.empty(4)
    if steady:
        trig[0] = math.cos(p[OMEGA] * (-n_lead[b] * h) + p[UNB_PHASE])
        trig[1] = math.sin(p[OMEGA] * (-n_lead[b] * h) + p[UNB_PHASE])
        trig[2] = p[OMEGA]
        trig[3] = 0.0
    else:
        w_start, a_start, phi_start = profile_at(prof, -n_lead[b] * h)
        trig[0] = math.cos(phi_start + p[UNB_PHASE])
        trig[1] = math.sin(phi_start + p[UNB_PHASE])
        trig[2] = w_start
        trig[3] = a_start
    cb = math.cos(p[C_BETA])
    sb = math.sin(p[C_BETA])
    limit = p[LIM_DISP]
    omega = p[OMEGA]
    rub_on = p[RUB_ON] > 0.5
    free = p[H_FREE] > 0.5
    lim_ecc = p[LIM_ECC]
    lim_pen = p[LIM_PEN]
    xs = p[RUB_XS]
    ys = p[RUB_YS]
    delta = p[RUB_DELTA]
    oil = p[OIL] > 0.5
    clearance = p[OIL_C]
    ecc_gate = 0.0
    disp_gate = 0.0
    pen_gate = 0.0
    status = STATUS_OK
    fail_time = -1.0
    lead = n_lead[b]                 # the initial state is at t = -lead h (may be > 0)
    n_pre = lead + n_transient[b] - half
    for i in range(n_pre):
        if steady:
            _rk4_step((i - lead) * h, s, p, h, k1, k2, k3, k4, tmp, trig, cb, sb)
        else:
            _rk4_step_profile((i - lead) * h, s, p, h, k1, k2, k3, k4, tmp, trig, cb, sb, prof)
        if i % 64 == 0:
            status = _state_bad(s, limit)
            if status != STATUS_OK:
                fail_time = (i + 1 - lead) * h
                if status == STATUS_DIVERGED and rub_on and rub_penetration(s, p) > 0.0:
                    status = STATUS_DRY_WHIP   # ran away while rubbing: dry whip
                break
    n_contact = 0
    n_backward = 0
    n_lift = 0
    max_ecc = 0.0
    max_pen = -np.inf
    max_disp = 0.0
    n_p = 0
    two_pi = 2.0 * math.pi
    rev_steps = two_pi / omega / h           # steps per revolution
    quiet = 0
    rev_b = 0.0
    if status == STATUS_OK:
        r = 0                                # polyphase position of step j: j = m qb + r
        col = 0
        for j in range(n_raw):
            t = (n_pre + j - lead) * h
            for c in range(n_ch):
                raw[c, r, col] = s[c]
            r += 1
            if r == qb:
                r = 0
                col += 1
            in_window = j >= half and j < half + n_window
            if in_window:
                status = _state_bad(s, limit)
                # each hypot below only where its result can matter: the squared radius
                # decides whether the step can reach the running maximum or a limit (with a
                # 1e-9 margin, far wider than its rounding), so the statistics are exactly
                # those of a hypot at every step
                if oil:
                    yr = s[1] - s[4]
                    if s[0] * s[0] + yr * yr >= ecc_gate:
                        ecc = journal_eccentricity(s, p)
                        max_ecc = max(max_ecc, ecc)
                        if ecc > lim_ecc:
                            status = STATUS_ECCENTRICITY
                        g = min(max_ecc, lim_ecc) * clearance * GATE_MARGIN
                        ecc_gate = g * g
                if s[2] * s[2] + s[3] * s[3] >= disp_gate:
                    max_disp = max(max_disp, math.hypot(s[2], s[3]))
                    g = max_disp * GATE_MARGIN
                    disp_gate = g * g
                if rub_on:
                    dx = s[2] - xs
                    dy = s[3] - ys
                    if dx * dx + dy * dy >= pen_gate:
                        pen = rub_penetration(s, p)
                        max_pen = max(max_pen, pen)
                        if pen > 0.0:
                            n_contact += 1
                            # whirl direction about the stator centre (negative: backward)
                            if (dx * s[8] - dy * s[7]) < 0.0:
                                n_backward += 1
                        if pen > lim_pen:
                            status = STATUS_DRY_WHIP
                        g = max(min(max_pen + delta, delta) * GATE_MARGIN, 0.0)
                        pen_gate = g * g
                if free and s[4] > 0.0:
                    n_lift += 1
                if status != STATUS_OK:
                    fail_time = t
                    break
            if j == n_raw - 1:
                break
            # once-per-revolution (keyphasor) samples inside the window; between two
            # revolution marks the steps more than two steps away from the next one cannot
            # cross it and are not tested (``quiet``).  The revolution count at the end of
            # the step is that of the next step's start, from the same step index (not
            # ``t + h``, which rounds differently): the count is then monotone in the step,
            # so a mark on a step boundary (a whole number of steps per revolution) is
            # sampled exactly once
            crossing = False
            if in_window and n_p < max_poincare:
                if quiet > 0:
                    quiet -= 1
                else:
                    rev_a = math.floor(omega * t / two_pi)
                    rev_b = math.floor(omega * ((n_pre + j + 1 - lead) * h) / two_pi)
                    crossing = rev_b > rev_a
                    if crossing:
                        for c in range(N_STATE):
                            prev[c] = s[c]
                        quiet = int(rev_steps) - 3
                    else:
                        quiet = int(((rev_a + 1.0) * two_pi / omega - (t + h)) / h) - 2
            if steady:
                _rk4_step(t, s, p, h, k1, k2, k3, k4, tmp, trig, cb, sb)
            else:
                _rk4_step_profile(t, s, p, h, k1, k2, k3, k4, tmp, trig, cb, sb, prof)
            if crossing:
                u = (rev_b * two_pi / omega - t) / h
                for c in range(4):
                    poincare[b, n_p, c] = hermite(prev[c], prev[c + N_DOF], s[c],
                                                  s[c + N_DOF], h, u)
                n_p += 1
    if status == STATUS_OK:
        status = _state_bad(s, limit)          # the filter's trailing margin
        if status != STATUS_OK:
            fail_time = (n_pre + n_raw - lead) * h
    if (status == STATUS_OK and n_contact >= DRY_WHIP_CONTACT * n_window
            and n_backward > DRY_WHIP_BACKWARD * n_contact):
        status = STATUS_DRY_WHIP
        fail_time = (n_pre + half + n_window - lead) * h
    stats[b, ST_STATUS] = status
    stats[b, ST_FAIL_TIME] = fail_time
    stats[b, ST_CONTACT] = n_contact / n_window
    stats[b, ST_LIFTOFF] = n_lift / n_window
    stats[b, ST_MAX_ECC] = max_ecc
    stats[b, ST_MAX_PEN] = max_pen if rub_on else np.nan
    stats[b, ST_N_POINCARE] = n_p
    stats[b, ST_MAX_DISP] = max_disp
    if status != STATUS_OK:
        for c in range(N_DOF):
            for k in range(n_out):
                signals[b, c, k] = np.nan
        return
    for c in range(n_ch):
        fir_decimate_polyphase(raw[c], taps, signals[b, c])
    for c in range(n_ch, N_DOF):             # rigid housing: the channel is exactly zero
        for k in range(n_out):
            signals[b, c, k] = 0.0


@jit_parallel
def _integrate_kernel(state0, params, dt, n_transient, n_lead, q, taps_bank, n_out, signals,
                      poincare, stats, order, n_threads, profiles):
    """Every record of the batch, ``n_threads`` at a time: thread ``k`` integrates records
    ``order[k], order[k + n_threads], ...`` (``order``: most work first, so the threads end
    together); each record's result depends on the record only."""
    n_rec = state0.shape[0]
    for k in prange(n_threads):
        for i in range(k, n_rec, n_threads):
            _integrate_record(order[i], state0, params, dt, n_transient, n_lead, q,
                              taps_bank, n_out, signals, poincare, stats, profiles)


@dataclass
class BatchResult:
    """Output of :func:`integrate_batch`.

    Attributes
    ----------
    signals : ndarray of shape (B, N_DOF, n_out)
        Decimated positions (m) in :data:`~rotorfault.simulate.model.DOF_NAMES` order; NaN for
        flagged records.
    poincare : ndarray of shape (B, n_rev, 4)
        Once-per-revolution samples of ``x1, y1, x2, y2`` (m); rows beyond ``n_poincare`` unused.
    status : ndarray of shape (B,) of int
        Index into :data:`STATUS_NAMES`.
    contact_fraction, liftoff_fraction, max_eccentricity, max_penetration, max_displacement,
    fail_time : ndarray of shape (B,)
        Diagnostics over the kept window (integration steps).
    n_poincare : ndarray of shape (B,) of int
    t0 : ndarray of shape (B,)
        Time (s) of the first kept sample (shaft angle ``omega t0`` there).
    """

    signals: np.ndarray
    poincare: np.ndarray
    status: np.ndarray
    contact_fraction: np.ndarray
    liftoff_fraction: np.ndarray
    max_eccentricity: np.ndarray
    max_penetration: np.ndarray
    max_displacement: np.ndarray
    fail_time: np.ndarray
    n_poincare: np.ndarray
    t0: np.ndarray
    plan: StepPlan


def integrate_batch(params: np.ndarray, state0: np.ndarray, plan: StepPlan,
                    profiles: np.ndarray | None = None) -> BatchResult:
    """Integrate a batch of records with fixed-step RK4.

    Parameters
    ----------
    params : ndarray of shape (B, N_PARAMS)
        Parameter rows (see :data:`~rotorfault.simulate.model.PARAM_NAMES`).
    state0 : ndarray of shape (B, N_STATE)
        Initial states (m, m/s) at ``plan.t_start`` (``t = 0`` without a lead).
    plan : StepPlan
        From :func:`plan_steps`.
    profiles : ndarray of shape (B, N_PROFILE), optional
        Speed profile of each record
        (:meth:`~rotorfault.simulate.speed_profile.SpeedProfile.kernel_row`, on the
        integrator's clock); default: every record at its constant ``omega``.  A constant row
        runs the steady arithmetic (bit for bit); a record under another profile takes its
        speed, acceleration and shaft angle from the profile and has no Poincare samples.
        ``plan`` must then be made for the highest speed of each profile.

    Returns
    -------
    BatchResult
    """
    params = np.ascontiguousarray(params, dtype=np.float64)
    state0 = np.ascontiguousarray(state0, dtype=np.float64)
    if params.ndim != 2 or params.shape[1] != N_PARAMS:
        raise ValueError(f"params must have shape (B, {N_PARAMS}), got {params.shape}")
    n_rec = params.shape[0]
    if state0.shape != (n_rec, N_STATE):
        raise ValueError(f"state0 must have shape ({n_rec}, {N_STATE}), got {state0.shape}")
    if not np.all(np.isfinite(params)) or not np.all(np.isfinite(state0)):
        raise ValueError("params and state0 must be finite")
    if profiles is None:
        profiles = np.zeros((n_rec, N_PROFILE))
        profiles[:, PR_W0] = params[:, OMEGA]
    profiles = np.ascontiguousarray(profiles, dtype=np.float64)
    if profiles.shape != (n_rec, N_PROFILE):
        raise ValueError(f"profiles must have shape ({n_rec}, {N_PROFILE}), got "
                         f"{profiles.shape}")
    if not np.all(np.isfinite(profiles)):
        raise ValueError("profiles must be finite")
    kind = profiles[:, PR_KIND]
    if (not np.all(np.isin(kind, (KIND_CONSTANT, KIND_LINEAR, KIND_EXPONENTIAL)))
            or np.any(profiles[kind != KIND_CONSTANT, PR_W0] <= 0)
            or np.any(profiles[kind == KIND_LINEAR, PR_RAMP] <= 0)
            or np.any(profiles[kind == KIND_EXPONENTIAL, PR_TAU] <= 0)):
        raise ValueError("profiles must be rows of SpeedProfile.kernel_row (known kind, "
                         "positive speed, ramp time and time constant)")
    for name in ("dt", "q", "n_transient", "lead"):
        arr = getattr(plan, name)
        if np.shape(arr) != (n_rec,):
            raise ValueError(f"plan.{name} must have shape ({n_rec},), got {np.shape(arr)}: "
                             "make the plan with plan_steps for this batch")
    if (np.any(plan.q < 2) or plan.n_out < 1 or np.any(plan.dt <= 0)
            or np.any(plan.n_settle < FIR_HALF_TAPS_PER_Q * plan.q)):
        raise ValueError("plan needs q >= 2, dt > 0 and n_out >= 1 (use plan_steps)")
    q_max = int(plan.q.max()) if n_rec else 1
    bank = np.zeros((q_max + 1, 2 * FIR_HALF_TAPS_PER_Q * q_max + 1))
    for qq in np.unique(plan.q):
        taps = anti_alias_taps(int(qq))
        bank[qq, : taps.size] = taps
    omega = params[:, OMEGA]
    duration = plan.n_out / plan.fs
    n_rev = int(np.ceil(omega.max() * duration / (2 * np.pi))) + 2 if n_rec else 1
    signals = np.empty((n_rec, N_DOF, plan.n_out))
    poincare = np.full((n_rec, n_rev, 4), np.nan)
    stats = np.zeros((n_rec, N_STATS))
    # the work of a record is its step count times the cost of a step: deal the records out
    # to the threads most work first, round robin, so that they finish together
    work = (plan.n_settle + plan.n_out * plan.q) * (1.0 + params[:, OIL])
    order = np.argsort(-work, kind="stable").astype(np.int64)
    n_threads = max(1, min(numba.get_num_threads(), n_rec))
    _integrate_kernel(state0, params, plan.dt, plan.n_transient, plan.lead, plan.q, bank,
                      plan.n_out, signals, poincare, stats, order, n_threads, profiles)
    return BatchResult(
        signals=signals,
        poincare=poincare,
        status=stats[:, ST_STATUS].astype(np.int64),
        contact_fraction=stats[:, ST_CONTACT],
        liftoff_fraction=stats[:, ST_LIFTOFF],
        max_eccentricity=stats[:, ST_MAX_ECC],
        max_penetration=stats[:, ST_MAX_PEN],
        max_displacement=stats[:, ST_MAX_DISP],
        fail_time=stats[:, ST_FAIL_TIME],
        n_poincare=stats[:, ST_N_POINCARE].astype(np.int64),
        t0=plan.n_transient * plan.dt,
        plan=plan,
    )
