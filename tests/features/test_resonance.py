"""Resonance features (critical speeds, half-critical 2X, sub-synchronous onset, resonance
shift) on analytic run-ups with known answers."""

from __future__ import annotations

import numpy as np
import pytest
from run_ups import FS, ramp

from rotorfault.features import (
    bode_table,
    critical_speeds,
    half_critical_2x_peak,
    order_spectra,
    resonance_shift,
    subsynchronous_onset,
    subsynchronous_ratio,
)
from rotorfault.features.resonance import _crossing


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


def test_half_power_speeds_from_the_vertex_when_the_peak_step_is_below_the_level():
    """A jittery 1X curve whose peak step lies under the half-power level of the parabola's
    vertex (a sharp resonance between two coarse steps): the half-power speeds are read from
    the vertex, on the right side of the critical, and the amplification factor is finite."""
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
