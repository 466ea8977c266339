"""Computed order tracking: shaft angle, angle resampling and the Bode table, on analytic
run-ups with known answers."""

from __future__ import annotations

import time

import numpy as np
import pytest
from run_ups import FS, keyphasor_of, ramp

from rotorfault.features import (
    BodeTable,
    bode_table,
    keyphasor_edges,
    resample_to_angle,
    shaft_angle,
)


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
