"""Batched RK4 of reduced machine records (the finite-element counterpart of :mod:`.integrate`).

The step plan (:func:`.step_plan.plan_steps`), the anti-alias filter and decimation
(:func:`.integrate.fir_decimate`), the keyphasor-synchronous Poincare sampling
(:func:`.integrate.hermite`) and the record status codes are those of the 4-DOF integrator;
so are the force laws, called at their physical nodes through the mode-shape rows of
:mod:`.machine_reduction`.  One parallel iteration per record: a record's output depends only on
its own arrays, whatever batch it is computed in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._jit import jit, jit_parallel, prange
from .crack import breathing_function, cracked_shaft_force, opening_cosine
from .fluid import fluid_force
from .integrate import (
    DRY_WHIP_BACKWARD,
    DRY_WHIP_CONTACT,
    STATUS_DIVERGED,
    STATUS_DRY_WHIP,
    STATUS_ECCENTRICITY,
    STATUS_NONFINITE,
    STATUS_OK,
    fir_decimate,
    hermite,
)
from .looseness import pedestal_force
from .machine_reduction import ReducedRecord
from .oil_film import capone_force
from .rub import rub_force
from .speed_profile import KIND_CONSTANT, N_PROFILE, PR_KIND, PR_W0, profile_at
from .step_plan import FIR_HALF_TAPS_PER_Q, StepPlan, anti_alias_taps

#: Scalar parameters of a machine record, in kernel order.
MACHINE_PARAM_NAMES = (
    "omega", "crack_on", "crack_rxi", "crack_reta", "crack_angle", "crack_model",
    "crack_reference", "crack_length", "crack_tx", "crack_ty", "rub_on", "rub_kc", "rub_delta",
    "rub_fric", "rub_rd", "rub_w", "rub_vs", "rub_cc", "loose_on", "loose_kb", "loose_kappa",
    "loose_gap", "loose_w", "fluid_swirl", "limit_eccentricity", "limit_penetration",
    "limit_displacement", "crack_cross",
)
(P_OMEGA, P_CRACK, P_RXI, P_RETA, P_CANGLE, P_CMODEL, P_CREF, P_CLEN, P_CTX, P_CTY, P_RUB,
 P_KC, P_DELTA, P_FRIC, P_RD, P_RW, P_VS, P_CC, P_LOOSE, P_KB, P_KAPPA, P_GAP, P_LW, P_SWIRL,
 P_LIM_ECC, P_LIM_PEN, P_LIM_DISP, P_CCROSS) = range(len(MACHINE_PARAM_NAMES))
#: Terms of the switching breathing model's series (as the presets).
CRACK_TERMS = 18
#: Per-record statistics columns.
(MS_STATUS, MS_CONTACT, MS_LIFTOFF, MS_MAX_ECC, MS_MAX_PEN, MS_N_POINCARE, MS_FAIL_TIME,
 MS_MAX_DISP, MS_OPEN_MEAN, MS_OPEN_SQ) = range(10)
N_MACHINE_STATS = 10


@jit
def _dot(row, v, r):
    acc = 0.0
    for j in range(r):
        acc += row[j] * v[j]
    return acc


@jit
def _add_force(acc, row_x, row_y, fx, fy, r):
    for j in range(r):
        acc[j] += row_x[j] * fx + row_y[j] * fy


@jit
def crack_opening_at(s, p, rows_crack, cos_u, sin_u, r):
    """Breathing function ``f`` of the record's crack for state ``s`` (0 without a crack)."""
    if p[P_CRACK] < 0.5:
        return 0.0
    cb = math.cos(p[P_CANGLE])
    sb = math.sin(p[P_CANGLE])
    cos_c = cos_u * cb - sin_u * sb
    sin_c = sin_u * cb + cos_u * sb
    if p[P_CREF] > 0.5:   # actual bending: tension side is minus the curvature
        le = p[P_CLEN]
        dx = -(_dot(rows_crack[3], s, r) - _dot(rows_crack[1], s, r)) / le
        dy = -(_dot(rows_crack[7], s, r) - _dot(rows_crack[5], s, r)) / le
    else:                 # weight-dominated: the static bending at the crack
        dx = p[P_CTX]
        dy = p[P_CTY]
    cphi = opening_cosine(cos_c, sin_c, dx, dy, 1)
    return breathing_function(cphi, int(p[P_CMODEL]), CRACK_TERMS, 1.0)


@jit
def machine_derivatives_speed(s, p, w, alpha, cos_u, sin_u, stiff, damp, gyro, f0, unb_c,
                              unb_s, rows_film, film, rows_rub, rows_loose, rows_crack, crack_k,
                              rows_fluid, fluid, out, work):
    """``d(eta, eta_dot)/dt`` of one reduced record at the spin speed ``w`` (rad/s), angular
    acceleration ``alpha`` (rad/s^2) and shaft angle ``phi`` given as ``cos_u, sin_u``
    (``work``: scratch of length >= 16).

    ``stiff`` and ``damp`` are the *transposed* reduced stiffness and ``C + omega_0 G`` of the
    record at its parameter speed ``omega_0 = p[P_OMEGA]`` (row ``j`` holds column ``j``), and
    ``gyro`` the transposed ``G``: at another speed the gyroscopic moments gain
    ``(w - omega_0) G eta_dot``.  The unbalance force is ``w^2 (unb_c cos phi + unb_s sin phi)
    + alpha (unb_c sin phi - unb_s cos phi)`` (the tangential term of the angular acceleration,
    physics.md 1.2); the oil film, rub and fluid see ``w``.  With ``w = omega_0`` and
    ``alpha = 0`` the arithmetic is exactly that of a steady record.  The fluid's added mass and
    damping stay those of ``omega_0`` (as the presets', physics.md 11.3).
    """
    r = stiff.shape[0]
    vel = s[r:]
    w2 = w * w
    acc = out[r:]
    for i in range(r):
        out[i] = vel[i]
        acc[i] = f0[i] + w2 * (unb_c[i] * cos_u + unb_s[i] * sin_u)
    if alpha != 0.0:
        for i in range(r):
            acc[i] += alpha * (unb_c[i] * sin_u - unb_s[i] * cos_u)
    # column sweeps over transposed matrices: independent rows, SIMD without reassociation
    dw = w - p[P_OMEGA]
    if dw == 0.0:
        for j in range(r):
            sj = s[j]
            vj = vel[j]
            kt = stiff[j]
            dt = damp[j]
            for i in range(r):
                acc[i] -= kt[i] * sj + dt[i] * vj
    else:                 # off the parameter speed: the gyroscopic moments of (w - omega_0)
        for j in range(r):
            sj = s[j]
            vj = vel[j]
            gj = dw * vj
            kt = stiff[j]
            dt = damp[j]
            gt = gyro[j]
            for i in range(r):
                acc[i] -= kt[i] * sj + dt[i] * vj + gt[i] * gj
    for k in range(rows_film.shape[0]):
        c = film[k, 1]
        cw = c * w
        x = _dot(rows_film[k, 0], s, r)
        y = _dot(rows_film[k, 1], s, r)
        vx = _dot(rows_film[k, 0], vel, r)
        vy = _dot(rows_film[k, 1], vel, r)
        fx, fy = capone_force(x / c, y / c, vx / cw, vy / cw)
        sigma = film[k, 0] * w
        _add_force(acc, rows_film[k, 0], rows_film[k, 1], sigma * fx, sigma * fy, r)
    if p[P_RUB] > 0.5:
        x = _dot(rows_rub[0], s, r)
        y = _dot(rows_rub[1], s, r)
        vx = _dot(rows_rub[0], vel, r)
        vy = _dot(rows_rub[1], vel, r)
        px, py, _ = rub_force(x, y, vx, vy, w, p[P_KC], p[P_DELTA], p[P_FRIC], p[P_RD], 0.0,
                              0.0, p[P_RW], p[P_VS], p[P_CC])
        _add_force(acc, rows_rub[0], rows_rub[1], px, py, r)
    if p[P_LOOSE] > 0.5:
        yb = _dot(rows_loose, s, r)
        support = pedestal_force(yb, p[P_KB], p[P_KAPPA], p[P_GAP], p[P_LW])
        for j in range(r):
            acc[j] -= rows_loose[j] * support
    if p[P_CRACK] > 0.5:
        f_open = crack_opening_at(s, p, rows_crack, cos_u, sin_u, r)
        cb = math.cos(p[P_CANGLE])
        sb = math.sin(p[P_CANGLE])
        cos_c = cos_u * cb - sin_u * sb
        sin_c = sin_u * cb + cos_u * sb
        for i in range(8):
            work[i] = _dot(rows_crack[i], s, r)
        for i in range(4):
            gx = 0.0
            gy = 0.0
            for j in range(4):
                gx += crack_k[i, j] * work[j]
                gy += crack_k[i, j] * work[4 + j]
            # k0 = 0: the law returns minus the open crack's stiffness loss times deflection
            fx, fy = cracked_shaft_force(gx, gy, cos_c, sin_c, f_open, 0.0, p[P_RXI],
                                         p[P_RETA], p[P_CCROSS])
            _add_force(acc, rows_crack[i], rows_crack[4 + i], -fx, -fy, r)
    for k in range(rows_fluid.shape[0]):
        ma = fluid[k, 0]
        cf = fluid[k, 1]
        if ma > 0.0 or cf > 0.0:
            x = _dot(rows_fluid[k, 0], s, r)
            y = _dot(rows_fluid[k, 1], s, r)
            vx = _dot(rows_fluid[k, 0], vel, r)
            vy = _dot(rows_fluid[k, 1], vel, r)
            fx, fy = fluid_force(x, y, vx, vy, w, ma, cf, p[P_SWIRL])
            _add_force(acc, rows_fluid[k, 0], rows_fluid[k, 1], fx, fy, r)


@jit
def machine_derivatives(t, s, p, stiff, damp, f0, unb_c, unb_s, rows_film, film, rows_rub,
                        rows_loose, rows_crack, crack_k, rows_fluid, fluid, out, work):
    """``d(eta, eta_dot)/dt`` of one reduced record at its steady speed ``p[P_OMEGA]`` and time
    ``t`` (shaft angle ``omega t``): :func:`machine_derivatives_speed` with ``alpha = 0``.

    ``stiff`` and ``damp`` are the *transposed* reduced stiffness and ``C + omega G`` of the
    record (row ``j`` holds column ``j``); the unbalance force is
    ``omega^2 (unb_c cos(omega t) + unb_s sin(omega t))``.
    """
    w = p[P_OMEGA]
    machine_derivatives_speed(s, p, w, 0.0, math.cos(w * t), math.sin(w * t), stiff, damp,
                              damp, f0, unb_c, unb_s, rows_film, film, rows_rub, rows_loose,
                              rows_crack, crack_k, rows_fluid, fluid, out, work)


@jit
def _rk4_machine_step(t, s, p, h, prof, stiff, damp, gyro, f0, unb_c, unb_s, rows_film, film,
                      rows_rub, rows_loose, rows_crack, crack_k, rows_fluid, fluid, k1, k2, k3,
                      k4, tmp, work):
    """One RK4 step of a record under the speed profile ``prof``
    (:func:`~.speed_profile.profile_at`; a constant row gives the steady ``omega t``)."""
    n = s.shape[0]
    w0, a0, ph0 = profile_at(prof, t)
    wh, ah, phh = profile_at(prof, t + 0.5 * h)
    w1, a1, ph1 = profile_at(prof, t + h)
    ch = math.cos(phh)
    sh = math.sin(phh)
    machine_derivatives_speed(s, p, w0, a0, math.cos(ph0), math.sin(ph0), stiff, damp, gyro,
                              f0, unb_c, unb_s, rows_film, film, rows_rub, rows_loose,
                              rows_crack, crack_k, rows_fluid, fluid, k1, work)
    for i in range(n):
        tmp[i] = s[i] + 0.5 * h * k1[i]
    machine_derivatives_speed(tmp, p, wh, ah, ch, sh, stiff, damp, gyro, f0, unb_c, unb_s,
                              rows_film, film, rows_rub, rows_loose, rows_crack, crack_k,
                              rows_fluid, fluid, k2, work)
    for i in range(n):
        tmp[i] = s[i] + 0.5 * h * k2[i]
    machine_derivatives_speed(tmp, p, wh, ah, ch, sh, stiff, damp, gyro, f0, unb_c, unb_s,
                              rows_film, film, rows_rub, rows_loose, rows_crack, crack_k,
                              rows_fluid, fluid, k3, work)
    for i in range(n):
        tmp[i] = s[i] + h * k3[i]
    machine_derivatives_speed(tmp, p, w1, a1, math.cos(ph1), math.sin(ph1), stiff, damp, gyro,
                              f0, unb_c, unb_s, rows_film, film, rows_rub, rows_loose,
                              rows_crack, crack_k, rows_fluid, fluid, k4, work)
    for i in range(n):
        s[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@jit
def _machine_state_bad(s, rows_probe, limit, r):
    for i in range(s.shape[0]):
        if not math.isfinite(s[i]):
            return STATUS_NONFINITE
    for k in range(rows_probe.shape[0]):
        if math.hypot(_dot(rows_probe[k, 0], s, r), _dot(rows_probe[k, 1], s, r)) > limit:
            return STATUS_DIVERGED
    return STATUS_OK


@jit_parallel
def _machine_kernel(state0, params, stiff, damp, gyro, f0, unb_c, unb_s, rows_probe,
                    rows_film, film, rows_rub, rows_loose, rows_crack, crack_k, rows_fluid,
                    fluid, dt, n_transient, q, taps_bank, n_out, signals, poincare, stats,
                    profiles, coarse, n_coarse):
    n_rec = state0.shape[0]
    r = stiff.shape[1]
    n_probe = rows_probe.shape[1]
    n_ch = 2 * n_probe
    two_pi = 2.0 * math.pi
    for b in prange(n_rec):
        p = params[b]
        prof = profiles[b]
        # once-per-revolution samples at steady speed only
        max_poincare = poincare.shape[1] if int(prof[PR_KIND]) == KIND_CONSTANT else 0
        s = state0[b].copy()
        h = dt[b]
        qb = q[b]
        half = FIR_HALF_TAPS_PER_Q * qb
        taps = taps_bank[qb, :2 * half + 1]
        n_window = n_out * qb
        n_raw = n_window + 2 * half
        raw = np.empty((n_ch, n_raw))
        k1 = np.empty(2 * r)
        k2 = np.empty(2 * r)
        k3 = np.empty(2 * r)
        k4 = np.empty(2 * r)
        tmp = np.empty(2 * r)
        prev = np.empty(2 * r)
        work = np.empty(16)
        args = (stiff[b], damp[b], gyro[b], f0[b], unb_c[b], unb_s[b], rows_film[b], film[b],
                rows_rub[b], rows_loose[b], rows_crack[b], crack_k[b], rows_fluid[b], fluid[b])
        omega = p[P_OMEGA]
        limit = p[P_LIM_DISP]
        status = STATUS_OK
        fail_time = -1.0
        n_pre = n_transient[b] - half
        # coarse settling: steps of m h over the first m n_coarse fine steps' time
        m = coarse[b]
        big = m * h
        for i in range(n_coarse[b]):
            _rk4_machine_step((i * m) * h, s, p, big, prof, *args, k1, k2, k3, k4, tmp, work)
            if i % 64 == 0:
                status = _machine_state_bad(s, rows_probe[b], limit, r)
                if status != STATUS_OK:
                    fail_time = ((i + 1) * m) * h
                    break
        for i in range(n_coarse[b] * m if status == STATUS_OK else n_pre, n_pre):
            _rk4_machine_step(i * h, s, p, h, prof, *args, k1, k2, k3, k4, tmp, work)
            if i % 64 == 0:
                status = _machine_state_bad(s, rows_probe[b], limit, r)
                if status != STATUS_OK:
                    fail_time = (i + 1) * h
                    break
        n_contact = 0
        n_backward = 0
        n_lift = 0
        max_ecc = 0.0
        max_pen = -np.inf
        max_disp = 0.0
        open_sum = 0.0
        open_sq = 0.0
        n_p = 0
        if status == STATUS_OK:
            for j in range(n_raw):
                step = n_pre + j
                t = step * h
                for k in range(n_probe):
                    raw[2 * k, j] = _dot(rows_probe[b, k, 0], s, r)
                    raw[2 * k + 1, j] = _dot(rows_probe[b, k, 1], s, r)
                in_window = j >= half and j < half + n_window
                if in_window:
                    status = _machine_state_bad(s, rows_probe[b], limit, r)
                    for k in range(n_probe):
                        max_disp = max(max_disp, math.hypot(raw[2 * k, j], raw[2 * k + 1, j]))
                    for k in range(rows_film.shape[1]):
                        c = film[b, k, 1]
                        ecc = math.hypot(_dot(rows_film[b, k, 0], s, r),
                                         _dot(rows_film[b, k, 1], s, r)) / c
                        max_ecc = max(max_ecc, ecc)
                        if ecc > p[P_LIM_ECC]:
                            status = STATUS_ECCENTRICITY
                    if p[P_RUB] > 0.5:
                        x = _dot(rows_rub[b, 0], s, r)
                        y = _dot(rows_rub[b, 1], s, r)
                        pen = math.hypot(x, y) - p[P_DELTA]
                        max_pen = max(max_pen, pen)
                        if pen > 0.0:
                            n_contact += 1
                            vx = _dot(rows_rub[b, 0], s[r:], r)
                            vy = _dot(rows_rub[b, 1], s[r:], r)
                            if x * vy - y * vx < 0.0:
                                n_backward += 1
                        if pen > p[P_LIM_PEN]:
                            status = STATUS_DRY_WHIP
                    if p[P_LOOSE] > 0.5 and _dot(rows_loose[b], s, r) > 0.0:
                        n_lift += 1
                    if p[P_CRACK] > 0.5:
                        _, _, angle = profile_at(prof, t)
                        f_open = crack_opening_at(s, p, rows_crack[b], math.cos(angle),
                                                  math.sin(angle), r)
                        open_sum += f_open
                        open_sq += f_open * f_open
                    if status != STATUS_OK:
                        fail_time = t
                        break
                if j == n_raw - 1:
                    break
                for c in range(2 * r):
                    prev[c] = s[c]
                _rk4_machine_step(t, s, p, h, prof, *args, k1, k2, k3, k4, tmp, work)
                if in_window and max_poincare > 0:
                    # the count at the step's end from the next step's index, as its start
                    # will be (not ``t + h``): a mark on a step boundary is sampled once
                    rev_a = math.floor(omega * t / two_pi)
                    rev_b = math.floor(omega * ((step + 1) * h) / two_pi)
                    if rev_b > rev_a and n_p < max_poincare:
                        u = (rev_b * two_pi / omega - t) / h
                        for k in range(min(n_probe, 2)):
                            for c in range(2):
                                row = rows_probe[b, k, c]
                                y0 = _dot(row, prev, r)
                                v0 = _dot(row, prev[r:], r)
                                y1 = _dot(row, s, r)
                                v1 = _dot(row, s[r:], r)
                                poincare[b, n_p, 2 * k + c] = hermite(y0, v0, y1, v1, h, u)
                        n_p += 1
        if status == STATUS_OK:
            status = _machine_state_bad(s, rows_probe[b], limit, r)
            if status != STATUS_OK:
                fail_time = (n_pre + n_raw) * h
        if (status == STATUS_OK and n_contact >= DRY_WHIP_CONTACT * n_window
                and n_backward > DRY_WHIP_BACKWARD * n_contact):
            status = STATUS_DRY_WHIP
            fail_time = (n_pre + half + n_window) * h
        stats[b, MS_STATUS] = status
        stats[b, MS_FAIL_TIME] = fail_time
        stats[b, MS_CONTACT] = n_contact / n_window
        stats[b, MS_LIFTOFF] = n_lift / n_window
        stats[b, MS_MAX_ECC] = max_ecc
        stats[b, MS_MAX_PEN] = max_pen if p[P_RUB] > 0.5 else np.nan
        stats[b, MS_N_POINCARE] = n_p
        stats[b, MS_MAX_DISP] = max_disp
        stats[b, MS_OPEN_MEAN] = open_sum / n_window
        stats[b, MS_OPEN_SQ] = open_sq / n_window
        if status != STATUS_OK:
            for c in range(n_ch):
                for k in range(n_out):
                    signals[b, c, k] = np.nan
            continue
        for c in range(n_ch):
            fir_decimate(raw[c], taps, qb, signals[b, c])


@dataclass
class MachineBatchResult:
    """Output of :func:`integrate_machine_batch`: probe signals ``(B, 2 n_probes, n_out)`` (m,
    ``x, y`` of each probe), once-per-revolution samples ``(B, n_rev, 4)`` of the first two
    probes, and the per-record statistics (see the ``MS_*`` columns)."""

    signals: np.ndarray
    poincare: np.ndarray
    stats: np.ndarray
    t0: np.ndarray
    plan: StepPlan


def _stack(records: list[ReducedRecord], name: str) -> np.ndarray:
    return np.ascontiguousarray(np.stack([getattr(r, name) for r in records]), dtype=np.float64)


def integrate_machine_batch(records: list[ReducedRecord], params: np.ndarray, plan: StepPlan,
                            profiles: np.ndarray | None = None) -> MachineBatchResult:
    """Integrate reduced records (same machine, same number of modes) with fixed-step RK4.

    Parameters
    ----------
    records : list of ReducedRecord
    params : ndarray of shape (B, len(MACHINE_PARAM_NAMES))
    plan : StepPlan
        From :func:`.step_plan.plan_steps` for these records (for the highest speed of each
        profile).
    profiles : ndarray of shape (B, N_PROFILE), optional
        Speed profile of each record
        (:meth:`~rotorfault.simulate.speed_profile.SpeedProfile.kernel_row` on the integrator's
        clock, starting at ``params``' ``omega``); default: every record at its constant
        ``omega``, bit for bit the steady arithmetic.  A record under another profile has no
        Poincare samples.
    """
    n_rec = len(records)
    if n_rec == 0:
        raise ValueError("records is empty")
    sizes = {r.stiffness.shape[0] for r in records}
    if len(sizes) != 1:
        raise ValueError(f"records of one batch need the same number of modes, got {sizes}")
    params = np.ascontiguousarray(params, dtype=np.float64)
    if params.shape != (n_rec, len(MACHINE_PARAM_NAMES)):
        raise ValueError(f"params must have shape ({n_rec}, {len(MACHINE_PARAM_NAMES)})")
    if not np.all(np.isfinite(params)):
        raise ValueError("params must be finite")
    omega = params[:, P_OMEGA]
    if profiles is None:
        profiles = np.zeros((n_rec, N_PROFILE))
        profiles[:, PR_W0] = omega
    profiles = np.ascontiguousarray(profiles, dtype=np.float64)
    if profiles.shape != (n_rec, N_PROFILE) or not np.all(np.isfinite(profiles)):
        raise ValueError(f"profiles must be finite, of shape ({n_rec}, {N_PROFILE})")
    if not np.array_equal(profiles[:, PR_W0], omega):
        raise ValueError("each profile must start at its record's omega")
    damp = np.stack([(r.damping + w * r.gyroscopic).T for r, w in zip(records, omega)])
    stiff = np.stack([r.stiffness.T for r in records])
    gyro = np.stack([r.gyroscopic.T for r in records])
    q_max = int(plan.q.max())
    bank = np.zeros((q_max + 1, 2 * FIR_HALF_TAPS_PER_Q * q_max + 1))
    for qq in np.unique(plan.q):
        taps = anti_alias_taps(int(qq))
        bank[qq, : taps.size] = taps
    n_probe = records[0].rows_probe.shape[0]
    duration = plan.n_out / plan.fs
    n_rev = int(np.ceil(omega.max() * duration / (2 * np.pi))) + 2
    signals = np.empty((n_rec, 2 * n_probe, plan.n_out))
    poincare = np.full((n_rec, n_rev, 4), np.nan)
    stats = np.zeros((n_rec, N_MACHINE_STATS))
    state0 = _stack(records, "state0")
    raw_coarse = np.ones(n_rec) if plan.coarse is None else np.asarray(plan.coarse)
    raw_n = np.zeros(n_rec) if plan.n_coarse is None else np.asarray(plan.n_coarse)
    coarse = np.ascontiguousarray(raw_coarse, dtype=np.int64)
    n_coarse = np.ascontiguousarray(raw_n, dtype=np.int64)
    if (coarse.shape != (n_rec,) or n_coarse.shape != (n_rec,)
            or not (np.array_equal(coarse, raw_coarse) and np.array_equal(n_coarse, raw_n))
            or np.any(coarse < 1) or np.any(n_coarse < 0)
            or np.any(coarse * n_coarse > plan.n_transient - FIR_HALF_TAPS_PER_Q * plan.q)):
        raise ValueError("the plan's coarse steps must be whole numbers (a factor >= 1, a "
                         "count >= 0) lying inside each record's transient")
    _machine_kernel(state0, params, np.ascontiguousarray(stiff), np.ascontiguousarray(damp),
                    np.ascontiguousarray(gyro), _stack(records, "constant_force"),
                    _stack(records, "unbalance_cos"), _stack(records, "unbalance_sin"),
                    _stack(records, "rows_probe"),
                    _stack(records, "rows_film"), _stack(records, "film"),
                    _stack(records, "rows_rub"), _stack(records, "rows_loose"),
                    _stack(records, "rows_crack"), _stack(records, "crack_element"),
                    _stack(records, "rows_fluid"), _stack(records, "fluid"), plan.dt,
                    plan.n_transient, plan.q, bank, plan.n_out, signals, poincare, stats,
                    profiles, coarse, n_coarse)
    return MachineBatchResult(signals, poincare, stats, plan.n_transient * plan.dt, plan)
