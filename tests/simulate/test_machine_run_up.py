"""Run-ups of a described machine: the speed-dependent terms of the machine kernel, the steady
record as a constant profile, RK4 against a tight reference under a ramp, and the physics a
run-up of the lab rig's machine form passes (the 1X Bode peak at the first critical, the
crack's 2X at half of it)."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rotorfault.features import bode_table
from rotorfault.simulate.fe_linear import critical_speeds
from rotorfault.simulate.fe_rotor import build_fe_rotor
from rotorfault.simulate.machine_file import load_machine
from rotorfault.simulate.machine_integrate import machine_derivatives_speed
from rotorfault.simulate.machine_records import _param_row, simulate_machine_records
from rotorfault.simulate.machine_reduction import MachineRecord, count_modes, reduce_record
from rotorfault.simulate.machine_run_up import simulate_machine_run_up, simulate_machine_run_ups
from rotorfault.simulate.speed_profile import (
    constant_speed,
    evaluate_row,
    exponential_coast_down,
    linear_ramp,
)

LAB = load_machine(Path(__file__).resolve().parents[2] / "examples" / "lab_rig.toml")
CRITICAL = critical_speeds(build_fe_rotor(LAB), 600.0, n_modes=2)[0].speed   # rad/s
N_MODES = count_modes(LAB)


def _record(**kw) -> MachineRecord:
    base = dict(omega=0.8 * CRITICAL, unbalance=(5e-6,), unbalance_phase=(0.3,))
    base.update(kw)
    return MachineRecord(**base)


def _rhs_parts(rec: MachineRecord):
    red = reduce_record(LAB, rec, N_MODES)
    p = _param_row(red.params, rec)
    damp = np.ascontiguousarray((red.damping + rec.omega * red.gyroscopic).T)
    return red, p, np.ascontiguousarray(red.stiffness.T), damp, np.ascontiguousarray(
        red.gyroscopic.T)


def _derivative(red, p, kt, dt, gt, s, w, alpha, angle):
    out, work = np.empty(2 * N_MODES), np.empty(16)
    machine_derivatives_speed(s, p, w, alpha, math.cos(angle), math.sin(angle), kt, dt, gt,
                              red.constant_force, red.unbalance_cos, red.unbalance_sin,
                              red.rows_film, red.film, red.rows_rub, red.rows_loose,
                              red.rows_crack, red.crack_element, red.rows_fluid, red.fluid, out,
                              work)
    return out


def test_speed_terms_of_the_machine_right_hand_side():
    """At another speed the gyroscopic moments are those of ``C + w G`` and the unbalance
    force gains ``m e alpha (sin theta, -cos theta)`` at its disk (physics.md 1.2)."""
    rec = _record(unbalance=(30e-6,))
    red, p, kt, dt, gt = _rhs_parts(rec)
    rng = np.random.default_rng(3)
    s = red.state0 + 1e-6 * rng.standard_normal(2 * N_MODES)
    angle, w = 0.9, 1.3 * rec.omega
    # the record reduced at w (same standstill basis: no oil film on the lab rig)
    red_w, p_w, kt_w, dt_w, gt_w = _rhs_parts(dataclasses.replace(rec, omega=w))
    moved = _derivative(red, p, kt, dt, gt, s, w, 0.0, angle)
    direct = _derivative(red_w, p_w, kt_w, dt_w, gt_w, s, w, 0.0, angle)
    np.testing.assert_allclose(moved, direct, rtol=1e-9, atol=1e-9 * np.abs(direct).max())
    # the acceleration term: modal force of m e alpha (sin, -cos) at the disk's rows
    alpha = 40.0
    diff = _derivative(red, p, kt, dt, gt, s, w, alpha, angle) - moved
    theta = angle + rec.unbalance_phase[0]
    me = rec.unbalance[0]
    rows = red.rows_fluid[0]                     # the disk's x and y rows of Phi
    force = me * alpha * (rows[0] * math.sin(theta) - rows[1] * math.cos(theta))
    np.testing.assert_allclose(diff[N_MODES:], force, rtol=1e-7, atol=1e-9 * np.abs(force).max())
    assert np.all(diff[:N_MODES] == 0)
    # and w = omega_0, alpha = 0 is the steady right-hand side, bit for bit
    steady = _derivative(red, p, kt, dt, gt, s, rec.omega, 0.0, rec.omega * 0.25)
    again = _derivative(red, p, kt, dt, dt, s, rec.omega, 0.0, rec.omega * 0.25)
    assert steady.tobytes() == again.tobytes()


@pytest.mark.parametrize("kw", [
    {},
    {"crack_depth": 0.3, "crack_position": 0.15, "rub_clearance": 80e-6, "rub_stiffness": 2e6},
    {"medium": "water"},
])
def test_constant_profile_is_the_steady_record_bit_for_bit(kw):
    if kw.get("medium", "air") != "air" and LAB.faults.fluid is None:
        pytest.skip("the lab rig has no fluid section")
    rec = _record(**kw)
    steady = simulate_machine_records(LAB, [rec], duration_s=0.2, transient_s=0.1)
    ramp = simulate_machine_run_up(LAB, rec, constant_speed(rec.omega, 0.2), transient_s=0.1)
    assert ramp.facts["status"] == steady.facts[0]["status"] == "ok"
    assert ramp.signals.tobytes() == steady.signals[0].tobytes()
    for key in ("contact_fraction", "max_displacement_m", "t0_s", "dt_s"):
        assert ramp.facts[key] == steady.facts[0][key]


def test_rk4_run_up_agrees_with_a_tight_reference():
    """A cracked, rubbing record ramped 0.6 -> 0.9 of the critical in 0.3 s: the kernel against
    DOP853 of the same right-hand side with the profile's speed, acceleration and angle."""
    rec = _record(omega=0.6 * CRITICAL, crack_depth=0.3, crack_position=0.15,
                  rub_clearance=70e-6, rub_stiffness=2e6)
    prof = linear_ramp(0.6 * CRITICAL, 0.9 * CRITICAL, 0.3)
    res = simulate_machine_run_up(LAB, rec, prof, transient_s=0.1, fs=5000.0)
    assert res.facts["status"] == "ok" and res.facts["contact_fraction"] > 0
    red, p, kt, dt, gt = _rhs_parts(rec)
    row = prof.kernel_row(res.facts["t0_s"])

    def rhs(t, s):
        w, a, phi = evaluate_row(row, np.array([t]))
        return _derivative(red, p, kt, dt, gt, s, float(w[0]), float(a[0]), float(phi[0]))

    times = res.facts["t0_s"] + res.t
    sol = solve_ivp(rhs, (0.0, times[-1]), red.state0, method="DOP853", rtol=1e-10,
                    atol=1e-14, t_eval=times, max_step=2e-4)
    ref = np.stack([red.rows_probe[0, 0] @ sol.y[:N_MODES], red.rows_probe[0, 1] @ sol.y[:N_MODES]])
    speed_hz = res.omega / (2 * np.pi)
    b_rk4 = bode_table(res.signals, res.fs, speed_hz=speed_hz, orders=[1, 2], revs_per_step=4)
    b_ref = bode_table(ref, res.fs, speed_hz=speed_hz, orders=[1, 2], revs_per_step=4)
    assert b_rk4.amplitude[..., 1].max() > 0.05 * b_rk4.amplitude[..., 0].max()   # a 2X
    scale = b_ref.amplitude.max(axis=1, keepdims=True)
    np.testing.assert_allclose(b_rk4.amplitude / scale, b_ref.amplitude / scale, atol=1e-2)


def _peak_rad_s(res, order: float, revs: int = 2) -> tuple[float, np.ndarray]:
    """Speed (rad/s) of the ``order`` Bode peak of the first probe's x, and its envelope."""
    table = bode_table(res.signals[0], res.fs, speed_hz=res.omega / (2 * np.pi),
                       orders=[order], revs_per_step=revs)
    amp = table.amplitude[:, 0]
    return float(2 * np.pi * table.speed_hz[np.argmax(amp)]), amp


def test_slow_run_up_1x_peak_at_the_first_critical():
    """5 um unbalance, 0.75 -> 1.25 of the critical at 10 rad/s^2: the 1X Bode peak of the
    horizontal probe within 2 % of the linear first critical, delayed in the sweep direction;
    a coast-down through it peaks below."""
    up = linear_ramp(0.75 * CRITICAL, 1.25 * CRITICAL, 0.5 * CRITICAL / 10.0)
    down = linear_ramp(1.25 * CRITICAL, 0.75 * CRITICAL, 0.5 * CRITICAL / 10.0)
    res_up, res_down = simulate_machine_run_ups(LAB, [_record(), _record()], [up, down],
                                                fs=2000.0, transient_s=0.3)
    peak, amp = _peak_rad_s(res_up, 1.0)
    error = (peak - CRITICAL) / CRITICAL
    print(f"machine 1X peak {peak:.2f} rad/s vs critical {CRITICAL:.2f}: {100 * error:+.2f} %")
    assert 0 < error < 0.02
    assert amp.max() > 4 * max(amp[0], amp[-1])
    peak_down, _ = _peak_rad_s(res_down, 1.0)
    assert -0.02 < (peak_down - CRITICAL) / CRITICAL < 0


def test_cracked_run_up_2x_peak_at_half_the_critical():
    """Crack a/D 0.3 near mid-span, 2 um unbalance, 0.4 -> 0.6 of the critical: the 2X Bode
    peak within 3 % of half the critical; the healthy rotor has (almost) no 2X."""
    prof = linear_ramp(0.4 * CRITICAL, 0.6 * CRITICAL, 0.2 * CRITICAL / 5.0)
    cracked = _record(omega=0.4 * CRITICAL, unbalance=(2e-6,), crack_depth=0.3,
                      crack_position=0.15)
    healthy = dataclasses.replace(cracked, crack_depth=0.0)
    res_c, res_h = simulate_machine_run_ups(LAB, [cracked, healthy], [prof, prof], fs=1000.0,
                                            transient_s=0.3)
    peak, amp = _peak_rad_s(res_c, 2.0)
    error = (peak - 0.5 * CRITICAL) / (0.5 * CRITICAL)
    print(f"machine 2X peak {peak:.2f} rad/s vs half the critical: {100 * error:+.2f} %")
    assert abs(error) < 0.03
    _, amp_h = _peak_rad_s(res_h, 2.0)
    assert amp_h.max() < 0.01 * amp.max()
    assert 0.4 < res_c.facts["crack_open_mean"] < 0.6


def test_coast_down_is_deterministic_and_follows_its_profile():
    prof = exponential_coast_down(1.2 * CRITICAL, 0.8 * CRITICAL, 0.5)
    rec = _record(omega=1.0)
    a = simulate_machine_run_up(LAB, rec, prof, fs=2000.0, transient_s=0.1)
    b = simulate_machine_run_up(LAB, rec, prof, fs=2000.0, transient_s=0.1)
    assert a.signals.tobytes() == b.signals.tobytes()
    w_expected = 1.2 * CRITICAL * np.exp(-a.t / 0.5)
    np.testing.assert_allclose(a.omega, w_expected, rtol=1e-12)
    assert a.keyphasor().sum() > 0 and a.probe(LAB.probes[0].name).shape == (2, a.t.size)


@pytest.mark.parametrize("kwargs, message", [
    ({"records": []}, "non-empty list"),
    ({"profiles": []}, "one SpeedProfile per record"),
    ({"fs": 100.0}, "fs_hz=100 is too low"),
    ({"transient_s": -1.0}, "transient_s=-1.0 must be >= 0"),
    ({"profiles": [linear_ramp(100.0, 200.0, 0.5), linear_ramp(100.0, 200.0, 0.6)]},
     "same duration_s"),
])
def test_machine_run_ups_refuse_bad_arguments(kwargs, message):
    args = {"records": [_record(), _record()],
            "profiles": [linear_ramp(100.0, 200.0, 0.5)] * 2, "fs": 2000.0}
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        simulate_machine_run_ups(LAB, **args)
