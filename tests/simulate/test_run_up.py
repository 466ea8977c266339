"""Run-ups and coast-downs: speed profiles, the transient kernel path, and the resonances a
run-up passes (the 1X Bode peak at the first critical, the crack's 2X at half of it)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rotorfault.simulate import make_record, simulate_records
from rotorfault.simulate import model as m
from rotorfault.simulate.build import parameter_row, static_state
from rotorfault.simulate.integrate import integrate_batch
from rotorfault.simulate.linear import first_critical_speed
from rotorfault.simulate.records import keyphasor_from_angle, keyphasor_signal
from rotorfault.simulate.run_up import min_supported_speed, simulate_run_up
from rotorfault.simulate.speed_profile import (
    N_PROFILE,
    PR_W0,
    constant_speed,
    evaluate_row,
    exponential_coast_down,
    linear_ramp,
)
from rotorfault.simulate.step_plan import plan_steps


def per_revolution_order(angle: np.ndarray, x: np.ndarray, omega: np.ndarray, order: float
                         ) -> tuple[np.ndarray, np.ndarray]:
    """Amplitude of the ``order`` line in each complete revolution (a one-revolution DFT
    against the shaft angle, mean removed), and the mean speed of the revolution."""
    rev = np.floor(angle / (2 * np.pi)).astype(np.int64)
    speeds, amps = [], []
    for r in np.unique(rev)[1:-1]:
        sel = rev == r
        xs = x[sel] - x[sel].mean()
        amps.append(abs(2.0 * np.mean(xs * np.exp(-1j * order * angle[sel]))))
        speeds.append(omega[sel].mean())
    return np.array(speeds), np.array(amps)


@pytest.fixture(scope="module")
def lab_critical() -> float:
    return first_critical_speed(parameter_row(make_record("lab", omega=300.0)))


class TestSpeedProfiles:
    def test_linear_ramp_closed_forms(self):
        p = linear_ramp(100.0, 300.0, 4.0)
        t = np.array([-1.0, 0.0, 1.0, 2.5, 4.0, 5.0])
        np.testing.assert_allclose(p.omega(t), [100, 100, 150, 225, 300, 300], rtol=1e-15)
        np.testing.assert_allclose(p.alpha(t), [0, 0, 50, 50, 50, 0], rtol=1e-15)
        # phi = w0 t + a t^2 / 2 on the ramp, then w1 (t - T) beyond it
        np.testing.assert_allclose(p.angle(t), [-100, 0, 125, 250 + 156.25, 800, 1100],
                                   rtol=1e-14)

    def test_ramp_down_and_coast_down(self):
        p = linear_ramp(400.0, 100.0, 3.0)
        assert p.alpha(1.0) == -100.0 and p.omega(3.0) == 100.0
        assert p.angle(3.0) == pytest.approx(0.5 * (400 + 100) * 3.0, rel=1e-14)
        e = exponential_coast_down(400.0, 100.0, 2.0)
        t = np.linspace(0.0, e.duration_s, 7)
        np.testing.assert_allclose(e.omega(t), 400.0 * np.exp(-t / 2.0), rtol=1e-14)
        assert e.alpha(0.0) == 0.0                      # the deceleration starts after t = 0
        np.testing.assert_allclose(e.alpha(t[1:]), -200.0 * np.exp(-t[1:] / 2.0), rtol=1e-14)
        np.testing.assert_allclose(e.angle(t), 800.0 * (1 - np.exp(-t / 2.0)), rtol=1e-13)
        assert e.omega(e.duration_s) == pytest.approx(100.0, rel=1e-13)

    @pytest.mark.parametrize("profile", [linear_ramp(150.0, 420.0, 2.0),
                                         linear_ramp(420.0, 150.0, 2.0),
                                         exponential_coast_down(420.0, 150.0, 1.5),
                                         constant_speed(300.0, 2.0)])
    def test_angle_integrates_speed_and_alpha_differentiates_it(self, profile):
        t = np.linspace(0.0, profile.duration_s, 200_001)
        w = profile.omega(t)
        trapezoid = np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * np.diff(t))])
        np.testing.assert_allclose(profile.angle(t), trapezoid, rtol=1e-9, atol=1e-9)
        mid = 0.5 * (t[1:] + t[:-1])
        np.testing.assert_allclose(np.diff(w) / np.diff(t), profile.alpha(mid),
                                   rtol=1e-5, atol=1e-9)

    @pytest.mark.parametrize(("make", "message"), [
        (lambda: linear_ramp(100.0, 100.0, 1.0), "equals omega_to"),
        (lambda: linear_ramp(100.0, 200.0, 0.0), "ramp_s=0.0"),
        (lambda: linear_ramp(-1.0, 200.0, 1.0), "omega_from=-1.0"),
        (lambda: linear_ramp(100.0, math.nan, 1.0), "omega_to=nan"),
        (lambda: exponential_coast_down(100.0, 200.0, 1.0), "must exceed"),
        (lambda: exponential_coast_down(200.0, 100.0, -1.0), "tau_s=-1.0"),
        (lambda: constant_speed(100.0, "x"), "duration_s='x'"),
    ])
    def test_bad_arguments_are_refused_by_name(self, make, message):
        with pytest.raises(ValueError, match=message):
            make()

    def test_kernel_row_offsets_the_start(self):
        row = linear_ramp(100.0, 200.0, 1.0).kernel_row(2.0)
        w, a, phi = evaluate_row(row, [1.0, 2.0, 2.5, 3.0])
        assert w.tolist() == [100.0, 100.0, 150.0, 200.0]
        assert a.tolist() == [0.0, 0.0, 100.0, 100.0]     # the ramp acts on (2, 3]
        # a steady 100 rad/s up to t = 2, then the ramp's integral
        np.testing.assert_allclose(phi, [100.0, 200.0, 200.0 + 62.5, 350.0], rtol=1e-15)


def test_unbalance_force_has_the_tangential_acceleration_term():
    """With alpha the disk is driven by m2 e alpha (sin theta, -cos theta) more (physics.md
    1.2, general form); nothing else changes."""
    p = parameter_row(make_record("lab", omega=300.0, unbalance_e=30e-6))
    s = static_state(p)
    theta = 0.7
    base, acc = np.empty(m.N_STATE), np.empty(m.N_STATE)
    m.rotor_derivatives_speed(s, p, 300.0, 0.0, math.cos(theta), math.sin(theta), 1.0, 0.0,
                              base)
    m.rotor_derivatives_speed(s, p, 300.0, 50.0, math.cos(theta), math.sin(theta), 1.0, 0.0,
                              acc)
    f = p[m.M2] * p[m.UNB_E] * 50.0 / p[m.M2]
    diff = acc - base
    np.testing.assert_allclose(diff[[7, 8]], [f * math.sin(theta), -f * math.cos(theta)],
                               rtol=1e-9)
    assert np.all(diff[:7] == 0) and diff[9] == 0
    # and alpha = 0 at p[OMEGA] is the steady right-hand side, bit for bit
    steady = np.empty(m.N_STATE)
    m.rotor_derivatives_at(s, p, math.cos(theta), math.sin(theta), 1.0, 0.0, steady)
    assert steady.tobytes() == base.tobytes()


@pytest.mark.parametrize("warm", [True, False])
@pytest.mark.parametrize("kwargs", [
    {"preset": "lab", "omega": 250.0, "crack": True, "unbalance_e": 3e-6},
    {"preset": "seed001", "omega": 500.0, "rub": True},
])
def test_constant_profile_is_the_steady_record_bit_for_bit(kwargs, warm):
    rec = make_record(**kwargs)
    steady = simulate_records([rec], fs=4000.0, duration_s=0.25, warm_start=warm,
                              settle=False)
    run = simulate_run_up(rec, constant_speed(rec["omega"], 0.25), fs=4000.0,
                          warm_start=warm)
    assert run.signals.tobytes() == steady.signals[0].tobytes()
    assert np.array_equal(run.keyphasor(), steady.keyphasor(0))
    assert np.all(run.omega == rec["omega"])


def test_integrate_batch_constant_rows_are_the_default():
    rec = make_record("lab", omega=330.0, looseness=True)
    p = parameter_row(rec)[None]
    plan = plan_steps(p[:, m.OMEGA], 4000.0, 0.1, 0.2, steps_per_rev=256, max_dt=2e-5)
    s0 = static_state(p[0])[None]
    rows = np.zeros((1, N_PROFILE))
    rows[:, PR_W0] = p[:, m.OMEGA]
    a = integrate_batch(p, s0, plan)
    b = integrate_batch(p, s0, plan, profiles=rows)
    assert a.signals.tobytes() == b.signals.tobytes()
    assert np.array_equal(a.poincare, b.poincare, equal_nan=True)
    with pytest.raises(ValueError, match="profiles must have shape"):
        integrate_batch(p, s0, plan, profiles=np.zeros((2, N_PROFILE)))
    bad = linear_ramp(300.0, 330.0, 1.0).kernel_row()[None].copy()
    bad[0, 3] = 0.0                                     # a ramp of no length
    with pytest.raises(ValueError, match="kernel_row"):
        integrate_batch(p, s0, plan, profiles=bad)


def test_run_up_angle_is_the_closed_form_and_keyphasor_counts_revolutions():
    w0, w1, ramp = 200.0, 300.0, 1.0
    rec = make_record("lab", omega=w0, unbalance_e=5e-6, transient_s=0.3)
    res = simulate_run_up(rec, linear_ramp(w0, w1, ramp), fs=4000.0)
    t0 = res.facts["t0_s"]
    a = (w1 - w0) / ramp
    expected = w0 * t0 + w0 * res.t + 0.5 * a * res.t**2
    np.testing.assert_allclose(res.angle, expected, rtol=1e-13)
    assert res.t[-1] == pytest.approx(ramp - 1 / 4000.0)
    np.testing.assert_allclose(res.speed_rpm, (w0 + a * res.t) * 60 / (2 * np.pi), rtol=1e-13)
    kp = res.keyphasor()
    rises = np.flatnonzero(np.diff(kp) > 0) + 1
    marks = np.floor(res.angle / (2 * np.pi))
    assert rises.size == marks[-1] - marks[0]           # one pulse per revolution
    assert np.all(np.diff(marks[rises - 1]) == 1)


def test_keyphasor_from_angle_matches_the_steady_keyphasor():
    t0, n, fs, w = 0.37, 5000, 5000.0, 2 * np.pi * 31.0
    angle = w * (t0 + np.arange(n) / fs)
    assert np.array_equal(keyphasor_from_angle(angle), keyphasor_signal(w, t0, n, fs))
    with pytest.raises(ValueError, match="half a revolution"):
        keyphasor_from_angle(np.array([0.0, 4.0]))


def test_run_up_is_deterministic():
    rec = make_record("lab", omega=250.0, crack=True, rub=True, unbalance_e=10e-6,
                      transient_s=0.3)
    prof = linear_ramp(250.0, 320.0, 0.5)
    a = simulate_run_up(rec, prof, fs=4000.0)
    b = simulate_run_up(rec, prof, fs=4000.0)
    assert a.signals.tobytes() == b.signals.tobytes() and a.facts == b.facts


def test_slow_run_up_1x_peak_at_the_first_critical(lab_critical):
    """Lab rotor, 5 um unbalance, 0.75 -> 1.25 of the critical at 10 rad/s^2: the 1X envelope
    of the horizontal disk probe peaks within 2 % of the linear first critical speed (the
    horizontal mode)."""
    wc = lab_critical
    rec = make_record("lab", omega=0.75 * wc, unbalance_e=5e-6)
    res = simulate_run_up(rec, linear_ramp(0.75 * wc, 1.25 * wc, 0.5 * wc / 10.0),
                          fs=2000.0)
    assert res.facts["status"] == "ok"
    speed, amp = per_revolution_order(res.angle, res.channel("disk_x"), res.omega, 1)
    peak = speed[np.argmax(amp)]
    error = (peak - wc) / wc
    print(f"1X peak {peak:.2f} rad/s vs linear critical {wc:.2f} rad/s: {100 * error:+.2f} %")
    assert abs(error) < 0.02
    # the ramp delays the peak in the sweep direction, it does not move it down
    assert error > 0
    # and the Bode peak is a resonance: far above the amplitude at the ends of the ramp
    assert amp.max() > 4 * max(amp[0], amp[-1])


def test_coast_down_1x_peak_lags_below_the_critical(lab_critical):
    wc = lab_critical
    rec = make_record("lab", omega=1.25 * wc, unbalance_e=5e-6)
    res = simulate_run_up(rec, linear_ramp(1.25 * wc, 0.75 * wc, 0.5 * wc / 10.0),
                          fs=2000.0)
    speed, amp = per_revolution_order(res.angle, res.channel("disk_x"), res.omega, 1)
    error = (speed[np.argmax(amp)] - wc) / wc
    print(f"coast-down 1X peak error {100 * error:+.2f} %")
    assert -0.02 < error < 0


def test_cracked_run_up_2x_peak_at_half_the_critical(lab_critical):
    """Lab rotor, crack a/R 0.5, 2 um unbalance, 0.4 -> 0.6 of the critical at 5 rad/s^2: the
    2X envelope of the horizontal probe peaks within 3 % of half the critical; the healthy
    rotor has (almost) no 2X."""
    wc = lab_critical
    prof = linear_ramp(0.4 * wc, 0.6 * wc, 0.2 * wc / 5.0)
    rec = make_record("lab", omega=0.4 * wc, unbalance_e=2e-6, crack=True)
    res = simulate_run_up(rec, prof, fs=1000.0)
    speed, amp = per_revolution_order(res.angle, res.channel("disk_x"), res.omega, 2)
    peak = speed[np.argmax(amp)]
    error = (peak - 0.5 * wc) / (0.5 * wc)
    print(f"2X peak {peak:.2f} rad/s vs half the critical {0.5 * wc:.2f} rad/s: "
          f"{100 * error:+.2f} %")
    assert abs(error) < 0.03
    healthy = simulate_run_up({**rec, "crack_depth": 0.0}, prof, fs=1000.0)
    _, amp_h = per_revolution_order(healthy.angle, healthy.channel("disk_x"), healthy.omega, 2)
    assert amp_h.max() < 0.01 * amp.max()


def test_oil_film_speed_range_is_checked():
    seed = make_record("seed001", omega=500.0)
    low = min_supported_speed(seed)
    assert 150.0 < low < 200.0
    with pytest.raises(ValueError, match="oil film supports"):
        simulate_run_up(seed, linear_ramp(500.0, 150.0, 0.2), fs=5000.0)
    assert min_supported_speed(make_record("lab", omega=300.0)) == 0.0


def test_coast_down_on_the_oil_film_follows_the_profile():
    seed = make_record("seed001", omega=600.0)
    prof = exponential_coast_down(600.0, 300.0, 0.5)
    res = simulate_run_up(seed, prof, fs=5000.0)
    assert res.facts["status"] == "ok"
    np.testing.assert_allclose(res.omega, 600.0 * np.exp(-res.t / 0.5), rtol=1e-12)
    assert res.signals.shape == (5, round(prof.duration_s * 5000.0))
    assert np.all(np.isfinite(res.signals))


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"profile": "ramp"}, "must be a SpeedProfile"),
    ({"fs": 0.0}, "fs=0.0"),
    ({"fs": 300.0}, "fs_hz=300 is too low"),
])
def test_simulate_run_up_refuses_bad_arguments(kwargs, message):
    rec = make_record("lab", omega=200.0)
    args = {"profile": linear_ramp(200.0, 250.0, 0.5), "fs": 4000.0, **kwargs}
    with pytest.raises(ValueError, match=message):
        simulate_run_up(rec, args.pop("profile"), **args)


@pytest.mark.parametrize("fields, says", [
    (("constant", 300.0, 310.0, 1.0), "omega_start == omega_end"),
    (("linear", 300.0, 300.0, 1.0), "omega_start != omega_end"),
    (("exponential", 300.0, 600.0, 1.0, 0.5), "omega_start > omega_end"),
    (("exponential", 600.0, 300.0, 1.0, 0.1), "tau_s ln"),     # would reach 0.03 rad/s
])
def test_profile_fields_must_describe_one_profile(fields, says):
    """A hand-built profile whose fields disagree (an exponential coast-down whose duration
    overshoots omega_end would run far below the speeds checked) is refused."""
    from rotorfault.simulate.speed_profile import SpeedProfile

    with pytest.raises(ValueError, match=says):
        SpeedProfile(*fields)
