"""Time integration of machine records: the reduced model against the full finite-element
model, RK4 against a tight reference, and the fault signatures on the lab rig's machine form."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rotorfault.features import order_amplitudes
from rotorfault.simulate.fe_linear import (
    critical_speeds,
    damped_modes,
    static_deflection,
    unbalance_response,
)
from rotorfault.simulate.fe_rotor import build_fe_rotor
from rotorfault.simulate.machine_file import load_machine
from rotorfault.simulate.machine_integrate import machine_derivatives
from rotorfault.simulate.machine_records import _param_row, simulate_machine_records
from rotorfault.simulate.machine_reduction import MachineRecord, count_modes, reduce_record

LAB = load_machine(Path(__file__).resolve().parents[2] / "examples" / "lab_rig.toml")
CRITICAL = critical_speeds(build_fe_rotor(LAB), 600.0, n_modes=2)[0].speed   # rad/s


def _record(ratio, **kw):
    base = dict(omega=ratio * CRITICAL, unbalance=(2e-6,), unbalance_phase=(0.3,))
    base.update(kw)
    return MachineRecord(**base)


def _orders(res, b, omega, orders=(1, 2, 3)):
    amp, _ = order_amplitudes(res.signals[b], res.fs, omega / (2 * np.pi), list(orders))
    return amp


def test_reduced_model_keeps_the_full_models_modes_and_1x_response():
    n = count_modes(LAB)
    rec = _record(0.8, unbalance=(30e-6,))
    red = reduce_record(LAB, rec, n)
    # linear reduced model at speed: its lowest modes are the full model's
    a = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-red.stiffness, -(red.damping + rec.omega * red.gyroscopic)]])
    lam = np.linalg.eigvals(a)
    lam = lam[lam.imag > 0]
    reduced = np.sort(lam[np.argsort(np.abs(lam))][:4].imag)
    full = np.sort(damped_modes(build_fe_rotor(LAB), rec.omega, 4).frequencies)
    np.testing.assert_allclose(reduced, full, rtol=5e-3)
    # integrated steady 1X at the probe equals the full model's linear response
    res = simulate_machine_records(LAB, [rec], duration_s=0.4, transient_s=0.1)
    z = unbalance_response(build_fe_rotor(LAB), rec.omega, np.array([30e-6]), np.array([0.3]))
    node = build_fe_rotor(LAB).probe_nodes[0]
    amp = _orders(res, 0, rec.omega, (1,))[:, 0]
    np.testing.assert_allclose(amp, np.abs(z[[4 * node, 4 * node + 1]]), rtol=1e-2)
    assert res.facts[0]["motion"] == "P1" and res.facts[0]["poincare_drift"] < 1e-3


def test_rk4_agrees_with_a_tight_reference_on_a_cracked_rubbing_record():
    rec = _record(0.5, unbalance=(5e-6,), crack_depth=0.3, crack_position=0.15,
                  rub_clearance=75e-6, rub_stiffness=2e6)
    res = simulate_machine_records(LAB, [rec], duration_s=0.3, transient_s=0.2, settle=False)
    n = res.facts[0]["n_modes"]
    red = reduce_record(LAB, rec, n)
    p = _param_row(red.params, rec)
    damp = red.damping + rec.omega * red.gyroscopic
    out, work = np.empty(2 * n), np.empty(16)
    kt, dt = np.ascontiguousarray(red.stiffness.T), np.ascontiguousarray(damp.T)

    def rhs(t, s):
        machine_derivatives(t, s, p, kt, dt, red.constant_force,
                            red.unbalance_cos, red.unbalance_sin, red.rows_film, red.film,
                            red.rows_rub, red.rows_loose, red.rows_crack, red.crack_element,
                            red.rows_fluid, red.fluid, out, work)
        return out.copy()

    t0 = res.facts[0]["t0_s"]
    times = t0 + np.arange(res.signals.shape[-1]) / res.fs
    sol = solve_ivp(rhs, (0.0, times[-1]), red.state0, method="DOP853", rtol=1e-10,
                    atol=1e-14, t_eval=times)
    ref = np.stack([red.rows_probe[0, 0] @ sol.y[:n], red.rows_probe[0, 1] @ sol.y[:n]])
    w = rec.omega / (2 * np.pi)
    a_rk4, _ = order_amplitudes(res.signals[0], res.fs, w, [1, 2])
    a_ref, _ = order_amplitudes(ref, res.fs, w, [1, 2])
    assert a_rk4[:, 1].max() > 0.05 * a_rk4[:, 0].max()       # a 2X worth checking
    np.testing.assert_allclose(a_rk4, a_ref, rtol=1e-2)


def test_crack_shows_2x_near_half_the_critical():
    healthy, cracked = _record(0.5), _record(0.5, crack_depth=0.3, crack_position=0.15)
    res = simulate_machine_records(LAB, [healthy, cracked], duration_s=0.5, transient_s=0.5)
    a_h, a_c = _orders(res, 0, healthy.omega), _orders(res, 1, cracked.omega)
    assert a_h[:, 1].max() < 1e-3 * a_h[:, 0].max()           # linear rotor: no 2X
    assert a_c[:, 1].max() > a_c[:, 0].max()                   # 2X resonance at half critical
    f = res.facts[1]
    assert 0.4 < f["crack_open_mean"] < 0.6 and f["crack_breathing"] > 0.3   # weight breathing


def test_rub_contact_makes_harmonics_and_a_far_stator_changes_nothing():
    base = _record(0.8, unbalance=(30e-6,))
    z = unbalance_response(build_fe_rotor(LAB), base.omega, np.array([30e-6]), np.array([0.3]))
    node = build_fe_rotor(LAB).probe_nodes[0]
    sag = 77.2e-6
    reach = sag + abs(z[4 * node + 1])                       # lowest point of the free orbit
    rub = dataclasses.replace(base, rub_clearance=0.9 * reach, rub_stiffness=2e6)
    far = dataclasses.replace(base, rub_clearance=10 * reach, rub_stiffness=2e6)
    # one window for all three (settling would start a stator's records later)
    res = simulate_machine_records(LAB, [base, rub, far], duration_s=0.4, transient_s=0.3,
                                   settle=False)
    assert res.facts[1]["contact_fraction"] > 0.02 and res.facts[2]["contact_fraction"] == 0
    a0, a1 = _orders(res, 0, base.omega), _orders(res, 1, base.omega)
    assert (a1[:, 1] + a1[:, 2]).max() > 0.01 * a1[:, 0].max()
    assert (a0[:, 1] + a0[:, 2]).max() < 1e-4 * a0[:, 0].max()
    np.testing.assert_array_equal(res.signals[2], res.signals[0])


def test_a_light_rub_on_a_millimetre_clearance_keeps_its_harmonics(monkeypatch):
    """The contact law's ramp (physics.md 4.2) is at most RUB_RAMP_M (2 um), not 1 % of the
    clearance: on a 1.6 mm clearance, 1 % is 16 um, as deep as this rub goes (21 um), and
    the softened contact lost a third of the 2X.  Measured, vertical / horizontal 2X over 1X:
    16 um ramp 0.00113 / 0.00312, 2 um 0.00166 / 0.00462, 0.5 um 0.00173 / 0.00479."""
    import rotorfault.simulate.rub as rub_law

    rotor = build_fe_rotor(LAB)
    omega, u = 0.8 * CRITICAL, 1e-3
    z = unbalance_response(rotor, omega, np.array([u]), np.array([0.3]))
    node = rotor.disk_nodes[0]
    turn = np.exp(1j * np.linspace(0.0, 2 * np.pi, 721))
    sag = static_deflection(rotor, omega)[4 * node + 1]
    reach = np.hypot((z[4 * node] * turn).real, sag + (z[4 * node + 1] * turn).real).max()
    assert 1.5e-3 < reach < 1.7e-3                             # a machine's clearance
    rec = _record(0.8, unbalance=(u,), rub_clearance=reach - 25e-6, rub_stiffness=2e6)
    ratios = []
    for ramp in (rub_law.RUB_RAMP_M, 0.25 * rub_law.RUB_RAMP_M, 1.0):
        monkeypatch.setattr(rub_law, "RUB_RAMP_M", ramp)   # 1.0: 1 % of the clearance
        res = simulate_machine_records(LAB, [rec], duration_s=0.4, transient_s=0.3,
                                       settle=False)
        assert res.facts[0]["status"] == "ok" and res.facts[0]["contact_fraction"] > 0.01
        a = _orders(res, 0, omega)
        ratios.append(a[:, 1] / a[:, 0])
    law, fine, wide = ratios
    np.testing.assert_allclose(law, fine, rtol=0.08)          # converged in the ramp
    assert np.all(wide < 0.75 * fine)                         # 1 % softens the contact


def test_loose_pedestal_lifts_near_the_critical_with_large_unbalance():
    loose = _record(1.05, unbalance=(60e-6,), loose_gap=30e-6, loose_kappa=0.1)
    res = simulate_machine_records(LAB, [loose], duration_s=0.3, transient_s=0.3)
    assert res.facts[0]["status"] == "ok" and res.facts[0]["liftoff_fraction"] > 0.05


def test_immersion_lowers_the_natural_frequency_by_the_added_mass():
    n = count_modes(LAB)
    dry = reduce_record(LAB, _record(0.8), n).natural_frequencies[0]
    wet = reduce_record(LAB, _record(0.8, medium="water"), n).natural_frequencies[0]
    # physics.md 11.3: water adds 0.291 kg to the 1 kg disk: sqrt(m / (m + Ma)) ~ 0.88
    assert 0.84 < wet / dry < 0.92


def test_a_record_gives_the_same_bits_in_any_batch():
    a = _record(0.6, crack_depth=0.2, crack_position=0.1)
    b = _record(1.3, unbalance=(20e-6,))
    one = simulate_machine_records(LAB, [a], duration_s=0.1, transient_s=0.05)
    two = simulate_machine_records(LAB, [b, a], duration_s=0.1, transient_s=0.05)
    np.testing.assert_array_equal(one.signals[0], two.signals[1])


def test_bad_records_are_refused_naming_the_field():
    with pytest.raises(ValueError, match="one entry per disk"):
        simulate_machine_records(LAB, [MachineRecord(omega=300.0, unbalance=(1e-6, 1e-6),
                                                     unbalance_phase=(0.0, 0.0))])
    with pytest.raises(ValueError, match="crack_depth"):
        simulate_machine_records(LAB, [_record(0.5, crack_depth=0.8)])
    with pytest.raises(ValueError, match="fs_hz"):
        simulate_machine_records(LAB, [_record(2.4)], fs=2000.0)
    assert math.isfinite(CRITICAL)


def test_oil_film_machine_runs_on_its_film_and_whirls_past_the_threshold():
    import sys
    sys.path.insert(0, str(Path(__file__).parent))
    from test_fe_rotor import _oil_rig

    from rotorfault.simulate.fe_linear import RPM, first_instability

    rig = _oil_rig()
    rotor = build_fe_rotor(rig)
    threshold = first_instability(rotor, np.linspace(1000, 30000, 30) / RPM, 4).speed
    below = MachineRecord(omega=0.4 * threshold, unbalance=(1e-5,), unbalance_phase=(0.0,))
    above = dataclasses.replace(below, omega=1.15 * threshold)
    res = simulate_machine_records(rig, [below, above], duration_s=0.5, transient_s=0.5)
    f0, f1 = res.facts
    assert f0["status"] == f1["status"] == "ok" and f0["motion"] == "P1"
    assert 0.5 < f0["max_eccentricity"] < 0.95                 # floating on the film
    node = rotor.probe_nodes[0]
    z = unbalance_response(rotor, below.omega, np.array([1e-5]))
    np.testing.assert_allclose(_orders(res, 0, below.omega, (1,))[:, 0],
                               np.abs(z[[4 * node, 4 * node + 1]]), rtol=0.1)
    # past the threshold the film whirls below 1X (oil whip): sub-synchronous motion appears
    assert f1["motion"] != "P1"
    assert _orders(res, 1, above.omega, (0.5,))[:, 0].max() > 0.05 * _orders(
        res, 1, above.omega, (1,))[:, 0].max()


def test_a_cracked_record_settles_as_long_as_its_slowest_mode_needs():
    """The warm start leaves a crack's start transient (its sag and breathing) to ring down
    with the rotor's own damping: 0.3 s on the lab rig leaves it in the window."""
    from rotorfault.simulate.records import WARM_EFOLDS

    healthy = _record(1.2)
    cracked = _record(1.2, crack_depth=0.4, crack_position=0.16)
    res = simulate_machine_records(LAB, [healthy, cracked], duration_s=0.5, transient_s=0.3)
    rate = reduce_record(LAB, cracked, res.facts[1]["n_modes"]).decay_rate
    assert 2.0 < rate < 10.0                                   # 1/s: 2 % damping, first mode
    assert res.facts[0]["transient_s"] == 0.3                  # linear: starts steady
    assert res.facts[1]["transient_s"] >= WARM_EFOLDS / rate
    assert res.facts[1]["motion"] == "P1"
    short = simulate_machine_records(LAB, [cracked], duration_s=0.5, transient_s=0.3,
                                     settle=False)
    long = simulate_machine_records(LAB, [cracked], duration_s=0.5, transient_s=4.0,
                                    settle=False)

    def residual(sig, t0):            # what is left after the mean and the 1X..3X lines
        t = t0 + np.arange(sig.shape[-1]) / res.fs
        cols = [np.ones_like(t)] + [f(k * cracked.omega * t) for k in (1, 2, 3)
                                    for f in (np.cos, np.sin)]
        a = np.stack(cols, axis=1)
        return np.linalg.norm(sig.T - a @ np.linalg.lstsq(a, sig.T, rcond=None)[0])

    ref = _orders(long, 0, cracked.omega)
    np.testing.assert_allclose(_orders(res, 1, cracked.omega), ref, rtol=0.02,
                               atol=1e-3 * ref.max())
    steady = residual(long.signals[0], long.facts[0]["t0_s"])     # the crack's 4X, 5X, ...
    settled = residual(res.signals[1], res.facts[1]["t0_s"])
    ringing = residual(short.signals[0], short.facts[0]["t0_s"])
    assert ringing > 100 * steady and settled < 0.1 * ringing   # 5 e-folds from the start
    assert short.facts[0]["motion"] != "P1"


def test_assumed_modal_damping_gives_every_mode_its_ratio():
    n = count_modes(LAB)
    undamped = dataclasses.replace(LAB, shaft_damping=(0.0, 0.0), bearings=tuple(
        dataclasses.replace(b, damping=((0.0, 0.0), (0.0, 0.0)),
                            pedestal=None if b.pedestal is None else dataclasses.replace(
                                b.pedestal, cx=0.0, cy=0.0)) for b in LAB.bearings))
    rec = _record(0.5)
    bare = reduce_record(undamped, rec, n)
    assert bare.decay_rate < 1e-6 * bare.natural_frequencies[0]       # nothing damps it
    assert np.array_equal(reduce_record(LAB, rec, n).damping,
                          reduce_record(LAB, dataclasses.replace(rec, modal_damping=0.0),
                                        n).damping)
    zeta = 0.02
    red = reduce_record(undamped, dataclasses.replace(rec, modal_damping=zeta), n)
    # spinning slowly (gyroscopic coupling small): each mode decays at zeta omega_i
    lam = np.linalg.eigvals(np.block([[np.zeros((n, n)), np.eye(n)],
                                      [-red.stiffness, -(red.damping + rec.omega
                                                         * red.gyroscopic)]]))
    osc = lam[lam.imag > 0]
    ratio = -osc.real / np.abs(osc)
    assert ratio == pytest.approx(zeta, rel=0.02)
    assert red.decay_rate == pytest.approx(zeta * red.natural_frequencies[0], rel=0.02)
    with pytest.raises(ValueError, match="modal_damping"):
        reduce_record(LAB, dataclasses.replace(rec, modal_damping=1.5), n)
