"""Computed order tracking and transient features, on analytic run-ups with known answers."""

from __future__ import annotations

import time

import numpy as np
import pytest

from rotorfault.features import (
    BodeTable,
    bode_table,
    critical_speeds,
    full_spectrum_cascade,
    half_critical_2x_peak,
    keyphasor_edges,
    orbits_at_speeds,
    order_spectra,
    resample_to_angle,
    resonance_shift,
    shaft_angle,
    subsynchronous_onset,
    subsynchronous_ratio,
    waterfall,
)

FS = 5000.0


def ramp(f0: float, f1: float, duration: float, fs: float = FS):
    """A linear speed ramp: time, speed (Hz) and shaft angle (rad), exact."""
    t = np.arange(int(round(duration * fs))) / fs
    rate = (f1 - f0) / duration
    return t, f0 + rate * t, 2 * np.pi * (f0 * t + 0.5 * rate * t**2)


def keyphasor_of(theta: np.ndarray) -> np.ndarray:
    """1 during the first 10 degrees of each revolution (the CSV's keyphasor column)."""
    return (np.mod(theta, 2 * np.pi) < np.radians(10.0)).astype(float)


def sdof_run_up(zeta: float = 0.05, duration: float = 20.0):
    """Steady-state unbalance response of a single-DOF isotropic rotor swept slowly through its
    critical: |X| = m e w^2 / sqrt((k - m w^2)^2 + (c w)^2), a forward circular orbit."""
    m, k, e = 10.0, 1.0e6, 1.0e-4
    wn = np.sqrt(k / m)
    c = 2 * zeta * np.sqrt(k * m)
    fn = wn / (2 * np.pi)
    t, sp, theta = ramp(0.5 * fn, 1.5 * fn, duration)
    w = 2 * np.pi * sp
    amp = m * e * w**2 / np.sqrt((k - m * w**2) ** 2 + (c * w) ** 2)
    lag = np.arctan2(c * w, k - m * w**2)
    return t, sp, theta, amp * np.cos(theta - lag), amp * np.sin(theta - lag), wn


class TestShaftAngle:
    def test_speed_channel_integrates_a_ramp_exactly(self):
        _, sp, theta = ramp(10.0, 40.0, 2.0)
        np.testing.assert_allclose(shaft_angle(FS, speed_hz=sp), theta, rtol=0, atol=1e-9)

    def test_keyphasor_angle_is_whole_revolutions_at_the_pulses(self):
        _, _, theta = ramp(10.0, 40.0, 2.0)
        kp = keyphasor_of(theta)
        edges = keyphasor_edges(kp, FS)
        got = shaft_angle(FS, keyphasor=kp)
        # the first rising edge is at revolution 1 (the record starts inside a pulse)
        idx = np.round(edges * FS).astype(int)
        np.testing.assert_allclose(got[idx] - theta[idx] + 2 * np.pi, 0.0, atol=2 * np.pi * 40 / FS)

    @pytest.mark.parametrize(("kwargs", "match"), [
        ({}, "exactly one"),
        ({"speed_hz": np.ones(10), "keyphasor": np.ones(10)}, "exactly one"),
        ({"speed_hz": -np.ones(10)}, ">= 0"),
        ({"keyphasor": np.zeros(100)}, "constant"),
        ({"keyphasor": np.r_[np.zeros(50), np.ones(50)]}, "1 pulse"),
    ])
    def test_bad_speed_reference_is_refused(self, kwargs, match):
        with pytest.raises(ValueError, match=match):
            shaft_angle(FS, **kwargs)

    def test_resampled_run_up_is_a_pure_cosine_of_angle(self):
        t, sp, theta = ramp(20.0, 60.0, 2.0)
        a = resample_to_angle(np.cos(3 * theta + 0.2), FS, speed_hz=sp, samples_per_rev=32)
        assert a.angle[0] == 0.0 and np.all(np.diff(a.time_s) > 0)
        np.testing.assert_allclose(a.signals, np.cos(3 * a.angle + 0.2), atol=5e-5)

    def test_mismatched_lengths_are_refused(self):
        with pytest.raises(ValueError, match="speed_hz has 10 samples, the signals 100"):
            resample_to_angle(np.zeros(100), FS, speed_hz=np.ones(10))


class TestBodeTable:
    def test_chirp_with_2x_is_tracked_to_1e_3(self):
        _, sp, theta = ramp(20.0, 80.0, 20.0)
        x = 10e-6 * np.cos(theta + 0.3) + 3e-6 * np.cos(2 * theta - 1.0)
        b = bode_table(np.stack([x, -x]), FS, speed_hz=sp, orders=[0.5, 1, 2])
        assert isinstance(b, BodeTable) and b.amplitude.shape == (2, b.speed_hz.size, 3)
        np.testing.assert_allclose(b.amplitude[0, :, 1:], np.broadcast_to([10e-6, 3e-6],
                                   (b.speed_hz.size, 2)), rtol=1e-3)
        assert np.all(b.amplitude[:, :, 0] < 1e-3 * 10e-6)            # no 0.5X
        np.testing.assert_allclose(b.phase[0, :, 1:], np.broadcast_to([0.3, -1.0],
                                   (b.speed_hz.size, 2)), atol=1e-3)
        np.testing.assert_allclose(b.phasor(1.0)[1] / b.phasor(1.0)[0], -1.0,
                                   atol=1e-9)                          # the y channel is -x
        # block speed: 2 revolutions over their duration, on the ramp
        np.testing.assert_allclose(b.speed_hz, 20.0 + 3.0 * b.time_s, rtol=1e-4)

    def test_keyphasor_and_speed_channel_tracking_agree(self):
        _, sp, theta = ramp(20.0, 80.0, 20.0)
        x = 10e-6 * np.cos(theta + 0.3) + 3e-6 * np.cos(2 * theta - 1.0)
        by_speed = bode_table(x, FS, speed_hz=sp, orders=[1, 2], hop_revs=1)
        by_kp = bode_table(x, FS, keyphasor=keyphasor_of(theta), orders=[1, 2], hop_revs=1)
        # the first keyphasor pulse is at revolution 1: its block k is the speed's block k + 1
        n = by_kp.speed_hz.size
        ref = slice(1, n + 1)
        # keyphasor edges are quantised to half a sample: up to pi f_r / fs rad of angle
        np.testing.assert_allclose(by_kp.speed_hz, by_speed.speed_hz[ref], rtol=1e-2)
        np.testing.assert_allclose(by_kp.amplitude, by_speed.amplitude[ref], rtol=1.5e-2)
        dphi = np.angle(np.exp(1j * (by_kp.phase - by_speed.phase[ref])))
        assert np.abs(dphi[:, 0]).max() < 0.05 and np.abs(dphi[:, 1]).max() < 0.1

    def test_a_coast_down_is_tracked_like_a_run_up(self):
        _, sp, theta = ramp(80.0, 20.0, 10.0)
        b = bode_table(np.cos(theta), FS, speed_hz=sp, orders=[1])
        assert b.speed_hz[0] > b.speed_hz[-1]
        np.testing.assert_allclose(b.amplitude[:, 0], 1.0, rtol=1e-3)

    def test_a_20_s_5_khz_run_up_is_tracked_in_under_a_second(self):
        _, sp, theta = ramp(10.0, 100.0, 20.0)
        xy = np.stack([np.cos(theta), np.sin(theta)])
        bode_table(xy[:, :5000], FS, speed_hz=sp[:5000])                # warm-up
        start = time.perf_counter()
        bode_table(xy, FS, speed_hz=sp, orders=[0.5, 1, 2])
        assert time.perf_counter() - start < 1.0

    @pytest.mark.parametrize(("kwargs", "match"), [
        ({"orders": [0.5], "revs_per_step": 1}, "multiples of 1/revs_per_step"),
        ({"orders": [40]}, "samples_per_rev"),
        ({"orders": [1, 1]}, "distinct"),
        ({"revs_per_step": 0}, "revs_per_step=0"),
        ({"revs_per_step": 10_000}, "fewer than revs_per_step"),
    ])
    def test_bad_arguments_are_refused(self, kwargs, match):
        _, sp, theta = ramp(20.0, 40.0, 1.0)
        with pytest.raises(ValueError, match=match):
            bode_table(np.cos(theta), FS, speed_hz=sp, **kwargs)


class TestCriticalSpeeds:
    def test_sdof_run_up_critical_and_amplification_factor(self):
        t, sp, _, x, y, wn = sdof_run_up(zeta=0.05)
        b = bode_table(np.stack([x, y]), FS, speed_hz=sp, orders=[1])
        for channel in range(2):
            (crit,) = critical_speeds(b.speed_hz, b.amplitude[channel, :, 0])
            assert abs(2 * np.pi * crit.speed_hz / wn - 1) < 0.01
            assert abs(crit.amplification_factor / (1 / (2 * 0.05)) - 1) < 0.05
            assert crit.lower_hz < crit.speed_hz < crit.upper_hz
            assert crit.speed_rpm == pytest.approx(60 * crit.speed_hz)
        # the phase lag passes 90 degrees at the natural frequency
        lag = -np.unwrap(b.phase[0, :, 0])
        at = np.interp(np.pi / 2, lag - lag[0], b.speed_hz)
        assert abs(2 * np.pi * at / wn - 1) < 0.01

    def test_lightly_damped_rotor_has_a_larger_factor(self):
        _, sp, _, x, _, wn = sdof_run_up(zeta=0.02, duration=20.0)
        b = bode_table(x, FS, speed_hz=sp, orders=[1])
        (crit,) = critical_speeds(b.speed_hz, b.amplitude[:, 0])
        assert abs(2 * np.pi * crit.speed_hz / wn - 1) < 0.01
        assert abs(crit.amplification_factor / 25.0 - 1) < 0.05

    def test_a_peak_at_the_end_of_the_record_has_no_factor(self):
        sp = np.linspace(10, 20, 50)
        (crit,) = critical_speeds(sp, 1.0 / np.hypot(1 - (sp / 20.5) ** 2, 0.05))
        assert np.isnan(crit.upper_hz) and np.isnan(crit.amplification_factor)

    def test_two_criticals_are_found_in_order(self):
        sp = np.linspace(5, 100, 2000)
        amp = sum(1.0 / np.hypot(1 - (sp / fc) ** 2, 2 * 0.03 * sp / fc) for fc in (30, 70))
        crits = critical_speeds(sp[::-1], amp[::-1])      # a coast-down
        assert [round(c.speed_hz) for c in crits] == [30, 70]

    def test_bad_curves_are_refused(self):
        with pytest.raises(ValueError, match="same length"):
            critical_speeds([1, 2, 3], [1, 2])
        with pytest.raises(ValueError, match="finite"):
            critical_speeds([1, 2, 3], [1, np.nan, 2])
        with pytest.raises(ValueError, match="prominence"):
            critical_speeds([1, 2, 3], [1, 2, 1], prominence=2)


def test_crack_2x_peaks_near_half_critical():
    # a 2X force into the same single-DOF rotor: the 2X response peaks at w = wn / 2
    m, k, zeta = 10.0, 1.0e6, 0.05
    wn = np.sqrt(k / m)
    fn = wn / (2 * np.pi)
    _, sp, theta = ramp(0.3 * fn, 1.2 * fn, 20.0)
    w2 = 4 * np.pi * sp
    c = 2 * zeta * np.sqrt(k * m)
    a2 = 5.0 / np.sqrt((k - m * w2**2) ** 2 + (c * w2) ** 2)
    lag2 = np.arctan2(c * w2, k - m * w2**2)
    x = 1e-6 * np.cos(theta) + a2 * np.cos(2 * theta - lag2)
    b = bode_table(x, FS, speed_hz=sp, orders=[1, 2])
    speed, amp = half_critical_2x_peak(b.speed_hz, b.amplitude[:, 1], fn)
    assert abs(speed / (fn / 2) - 1) < 0.01
    assert amp == pytest.approx(a2.max(), rel=0.01)
    with pytest.raises(ValueError, match="no speed step between"):
        half_critical_2x_peak(b.speed_hz, b.amplitude[:, 1], 10 * fn)


def test_subsynchronous_onset_where_a_045x_whirl_switches_on():
    t, sp, theta = ramp(20.0, 60.0, 10.0)
    t_on = 6.0
    whirl = np.where(t >= t_on, 0.3 * np.cos(0.45 * theta + 1.0), 0.0)
    x = np.cos(theta) + whirl
    spec = order_spectra(np.stack([x, np.sin(theta)]), FS, speed_hz=sp, revs_per_step=8)
    ratio = subsynchronous_ratio(spec)
    assert ratio.shape == (2, spec.speed_hz.size)
    assert np.all(ratio[1] < 1e-3)                        # the y channel has no whirl
    before = spec.time_s < t_on - 0.3
    after = spec.time_s > t_on + 0.3
    assert ratio[0, before].max() < 1e-3 and np.median(ratio[0, after]) > 0.25
    onset = subsynchronous_onset(spec.speed_hz, ratio[0], threshold=0.1)
    assert abs(onset / (20.0 + 4.0 * t_on) - 1) < 0.02
    assert np.isnan(subsynchronous_onset(spec.speed_hz, ratio[1]))


def test_subsynchronous_arguments_are_checked():
    with pytest.raises(ValueError, match="OrderSpectra"):
        subsynchronous_ratio(np.zeros(3))
    with pytest.raises(ValueError, match="threshold"):
        subsynchronous_onset([1, 2], [0, 1], threshold=0)
    _, sp, theta = ramp(20.0, 40.0, 2.0)
    spec = order_spectra(np.cos(theta), FS, speed_hz=sp, revs_per_step=2)
    with pytest.raises(ValueError, match="no bin"):
        subsynchronous_ratio(spec, band=(0.1, 0.4))


def test_resonance_shift_is_relative_to_the_reference():
    assert resonance_shift(47.5, 50.0) == pytest.approx(-0.05)     # looseness lowers
    np.testing.assert_allclose(resonance_shift([52.0, 49.0], 50.0), [0.04, -0.02])
    with pytest.raises(ValueError, match="reference_hz"):
        resonance_shift(50.0, 0.0)


def test_waterfall_follows_the_1x_line():
    t, sp, theta = ramp(20.0, 80.0, 8.0)
    w = waterfall(2.0 * np.cos(theta), FS, speed_hz=sp, nperseg=2048)
    peak = w.freqs_hz[w.amplitude.argmax(axis=-1)]
    np.testing.assert_allclose(peak, w.speed_hz, atol=FS / 2048)
    np.testing.assert_allclose(w.speed_hz, 20.0 + 7.5 * w.time_s, rtol=1e-6)
    assert not w.full and w.amplitude.shape == (w.speed_hz.size, 1025)


def test_full_spectrum_cascade_separates_forward_and_backward_whirl():
    t, sp, theta = ramp(20.0, 80.0, 8.0)
    x = np.cos(theta) + 0.4 * np.cos(2 * theta)
    y = np.sin(theta) - 0.4 * np.sin(2 * theta)               # 1X forward, 2X backward
    c = full_spectrum_cascade(x, y, FS, keyphasor=keyphasor_of(theta), nperseg=2048)
    assert c.full and c.freqs_hz.min() < 0
    peak = c.freqs_hz[c.amplitude.argmax(axis=-1)]
    np.testing.assert_allclose(peak, c.speed_hz, atol=2 * FS / 2048)
    back = c.amplitude[:, c.freqs_hz < 0].max(axis=-1)
    assert np.all((back > 0.3) & (back < 0.45))


def test_orbits_at_chosen_speeds():
    t, sp, theta = ramp(20.0, 80.0, 8.0)
    rng = np.random.default_rng(0)
    x = np.cos(theta) + 0.01 * rng.standard_normal(t.size)
    y = 0.5 * np.sin(theta)
    orbits = orbits_at_speeds(x, y, FS, [30.0, 60.0], speed_hz=sp, max_order=4)
    assert [round(o.speed_hz) for o in orbits] == [30, 60]
    for o in orbits:
        np.testing.assert_allclose(o.x, np.cos(o.angle), atol=0.02)
        np.testing.assert_allclose(o.y, 0.5 * np.sin(o.angle), atol=1e-6)
    with pytest.raises(ValueError, match="is not reached"):
        orbits_at_speeds(x, y, FS, [200.0], speed_hz=sp)


def test_half_power_speeds_from_the_vertex_when_the_peak_step_is_below_the_level():
    """A jittery 1X curve whose peak step lies under the half-power level of the parabola's
    vertex (a sharp resonance between two coarse steps): the half-power speeds are read from
    the vertex, on the right side of the critical, and the amplification factor is finite."""
    from rotorfault.features.order_tracking import _crossing, critical_speeds
    sp = np.array([10.0, 18.0, 20.0, 20.2, 30.0, 40.0])
    va = np.array([0.05, 0.2, 0.3, 1.0, 0.1, 0.05])
    (crit,) = critical_speeds(sp, va)
    assert crit.lower_hz < crit.speed_hz < crit.upper_hz
    assert np.isfinite(crit.amplification_factor) and crit.amplification_factor > 0
    # a level above every step on one side: interpolated from the vertex, between it and
    # the first step below
    x = _crossing(sp, va, 3, 0.9, +1, (20.5, 1.2))
    assert 20.5 < x < 30.0
    assert np.isnan(_crossing(sp, va, 3, 0.01, +1, (20.5, 1.2)))     # never falls below
