"""Transient features: fixed columns, argument checks, an analytic run-up, and the physics
of cracked and rubbing lab run-ups against a healthy one."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rotorfault.features.transient import (
    MATCHED_CAP,
    MODEL_COLUMNS,
    RATIO_FLOOR,
    matched_2x_statistic,
    run_critical,
    transient_feature_table,
    transient_features,
)
from rotorfault.simulate import make_record
from rotorfault.simulate.presets import get_preset
from rotorfault.simulate.run_up import simulate_run_ups
from rotorfault.simulate.speed_profile import linear_ramp

FS = 2000.0
WC = get_preset("lab").first_critical_speed          # rad/s
#: Stator clearances of the rubbing run-ups (um).
RUB_CLEARANCES_UM = (230.0, 250.0, 270.0)


def _chirp(critical_hz=40.0, zeta=0.05, n=12000, two_x=0.0):
    sp = np.linspace(10.0, 60.0, n)
    th = 2 * np.pi * np.cumsum(sp) / FS
    amp = 1.0 / np.hypot(1 - (sp / critical_hz) ** 2, 2 * zeta * sp / critical_hz)
    a2 = two_x / np.hypot(1 - (2 * sp / critical_hz) ** 2, 0.1)
    x = amp * np.cos(th) + a2 * np.cos(2 * th)
    y = amp * np.sin(th) + a2 * np.sin(2 * th)
    return x, y, sp


@pytest.fixture(scope="module")
def run_ups():
    """Lab run-ups from 0.3 to 1.5 times the critical in 3 s: healthy, cracked (a/R 0.5,
    the issue's case) and rubbing at three stators (touched near the critical)."""
    recs = {"healthy": make_record("lab", omega=WC, unbalance_e=20e-6),
            "crack": make_record("lab", omega=WC, unbalance_e=20e-6, crack=True,
                                 crack_depth=0.5),
            **{f"rub_{c:.0f}": make_record("lab", omega=WC, unbalance_e=20e-6, rub=True,
                                           rub_clearance=c * 1e-6) for c in RUB_CLEARANCES_UM}}
    out = simulate_run_ups(list(recs.values()),
                           [linear_ramp(0.3 * WC, 1.5 * WC, 3.0)] * len(recs),
                           fs=FS, highest_order=5.0)
    feats = {}
    for name, res in zip(recs, out):
        assert res.facts["status"] == "ok", name
        feats[name] = transient_features(res.signals[0], res.signals[1], FS,
                                         res.omega / (2 * math.pi),
                                         reference_critical_hz=WC / (2 * math.pi))
    return feats, {n: r.facts for n, r in zip(recs, out)}


def test_columns_are_fixed_and_named():
    x, y, sp = _chirp()
    f = transient_features(x, y, FS, sp)
    assert list(f)[: len(MODEL_COLUMNS)] == list(MODEL_COLUMNS)
    assert set(f) == {*MODEL_COLUMNS, "tr_critical_hz"}
    g = transient_features(x, y, FS, sp, reference_critical_hz=40.0)
    assert "tr_resonance_shift" in g and abs(g["tr_resonance_shift"]) < 0.02


def test_analytic_run_up_gives_critical_and_amplification_factor():
    x, y, sp = _chirp(critical_hz=40.0, zeta=0.05)
    f = transient_features(x, y, FS, sp)
    assert f["tr_critical_hz"] == pytest.approx(40.0, rel=0.01)
    assert f["tr_af_1x"] == pytest.approx(1 / (2 * 0.05), rel=0.1)
    assert f["tr_bwd_fwd_1x_b3"] < -2                  # a forward circular orbit
    assert f["tr_crit_halfpower_asym"] == pytest.approx(1.0, abs=0.15)


def test_half_critical_2x_line_is_read_relative_to_1x():
    weak = transient_features(*_chirp(two_x=0.0005)[:2], FS, _chirp()[2])
    strong = transient_features(*_chirp(two_x=0.05)[:2], FS, _chirp()[2])
    assert strong["tr_2x_half_crit"] > weak["tr_2x_half_crit"] + 1.5
    assert strong["tr_2x_half_vs_away"] > 0.5


def test_cracked_run_up_has_larger_half_critical_2x_than_healthy(run_ups):
    feats, _ = run_ups
    h, c = feats["healthy"], feats["crack"]
    # issue 12: at half the critical a/R 0.5 gives 2X/1X of order 1; healthy stays ~0.01
    assert c["tr_2x_half_crit"] > h["tr_2x_half_crit"] + 1.0
    assert c["tr_2x_half_crit"] > -0.6 and h["tr_2x_half_crit"] < -1.5
    assert c["tr_2x_half_vs_away"] > 1.0 > h["tr_2x_half_vs_away"]
    assert c["tr_2x_b1"] > h["tr_2x_b1"] + 1.0          # the 0.45-0.6 Nc speed bin
    # the measured critical of both lies near the lab's linear one
    for f in (h, c):
        assert abs(f["tr_resonance_shift"]) < 0.1


def test_rub_run_up_shows_subsynchronous_and_higher_harmonics(run_ups):
    """Every rubbing run-up raises 3X (by 0.12-0.32 in log10 here) and caps the resonance.
    Its sub-synchronous motion through the critical is intermittent: it swings with small
    changes of the contact (250 um clearance, the contact law's ramp inside physics.md's
    1-2 um: log10 ratio 0.95 at 1 um, 0.38 at 1.5 um, 0.12 at 2 um; at 2 um over these three
    clearances 0.24 / 0.12 / 0.74), so it is asked of one of the three stators and never
    falls below the healthy run's."""
    feats, facts = run_ups
    h = feats["healthy"]
    assert facts["healthy"]["contact_fraction"] == 0
    rubs = [f"rub_{c:.0f}" for c in RUB_CLEARANCES_UM]
    for name in rubs:
        r = feats[name]
        assert facts[name]["contact_fraction"] > 0, name
        assert r["tr_3x_max"] > h["tr_3x_max"] + 0.1, name
        # the stator limits the resonance: a lower amplification factor, or none because
        # the 1X does not fall back to its half-power level after the peak (the stator
        # holds it up: the half-power band does not close)
        assert math.isfinite(r["tr_critical_hz"]), name
        if math.isnan(r["tr_af_1x"]):
            assert math.isnan(r["tr_crit_halfpower_asym"]), name
        else:
            assert r["tr_af_1x"] < h["tr_af_1x"], name
        assert r["tr_subsync_max"] >= h["tr_subsync_max"], name
    assert max(feats[n]["tr_subsync_max"] for n in rubs) > h["tr_subsync_max"] + 0.3


def test_feature_table_is_one_row_per_record_in_order():
    x, y, sp = _chirp()
    x2, y2, _ = _chirp(critical_hz=30.0)
    tab = transient_feature_table(np.stack([np.stack([x, y]), np.stack([x2, y2])]), FS,
                                  np.stack([sp, sp]), reference_critical_hz=[40.0, 30.0])
    assert tab.shape[0] == 2 and list(tab.columns[: len(MODEL_COLUMNS)]) == list(MODEL_COLUMNS)
    assert tab["tr_critical_hz"].to_numpy() == pytest.approx([40.0, 30.0], rel=0.02)


@pytest.mark.parametrize(("args", "says"), [
    ((np.zeros(10), np.zeros(11), 2000.0, np.ones(10)), "one length"),
    ((np.zeros(10), np.zeros(10), -1.0, np.ones(10)), "fs=-1.0 must be a positive"),
    ((np.full(10, np.nan), np.zeros(10), 2000.0, np.ones(10)), "must be finite"),
    ((np.zeros(10), np.zeros(10), 2000.0, np.zeros(10)), "speed_hz must be finite and pos"),
])
def test_bad_inputs_raise_one_line(args, says):
    with pytest.raises(ValueError, match=says):
        transient_features(*args)


def test_table_checks_shapes():
    with pytest.raises(ValueError, match="shape"):
        transient_feature_table(np.zeros((2, 3, 100)), FS, np.ones((2, 100)))
    with pytest.raises(ValueError, match="speed_hz must have shape"):
        transient_feature_table(np.zeros((2, 2, 100)), FS, np.ones((2, 99)))


def test_a_run_without_a_resonance_leaves_the_features_nan():
    n = 6000
    sp = np.linspace(10.0, 20.0, n)
    th = 2 * np.pi * np.cumsum(sp) / FS
    f = transient_features(np.cos(th), np.sin(th), FS, sp)     # flat 1X: no critical
    assert math.isnan(f["tr_critical_hz"]) and math.isnan(f["tr_af_1x"])


def _mode_run_up(two_x: float, seed: int, sigma: float = 0.05, n: int = 60000):
    """A run-up through one mode at 40 Hz (2 % damping): 1X unbalance response, a crack-like
    2X force of amplitude ``two_x`` through the same receptance, white noise."""
    sp = np.linspace(10.0, 60.0, n)
    th = 2 * np.pi * np.cumsum(sp) / FS

    def receptance(f):
        return 1.0 / (40.0 ** 2 - f ** 2 + 2j * 0.02 * 40.0 * f)

    z = receptance(sp) * sp ** 2 * np.exp(1j * th) + two_x * receptance(2 * sp) * np.exp(2j * th)
    noise = np.random.default_rng(seed).normal(0.0, sigma, (2, n))
    return z.real + noise[0], z.imag + noise[1], sp


def test_a_critically_damped_run_keeps_the_matched_2x():
    """A mode damped past 1/sqrt(2) has no 1X peak (the oil-film preset's run-ups: 1X rises
    to a plateau), so the run has no critical; the matched 2X then reads every block whose
    doubled speed the run reaches, and a crack's 2X through the same receptance still
    stands far above the noise's chi^2_4 / 2."""
    sp = np.linspace(10.0, 60.0, 60000)
    th = 2 * np.pi * np.cumsum(sp) / FS

    def receptance(f):
        return 1.0 / (40.0 ** 2 - f ** 2 + 2j * 0.9 * 40.0 * f)

    one_x = receptance(sp) * sp ** 2 * np.exp(1j * th)
    assert np.all(np.diff(np.abs(one_x)) > 0)                     # no peak in the run
    noise = np.random.default_rng(3).normal(0.0, 0.01, (2, sp.size))
    stats = []
    for two_x in (0.0, 20.0):
        z = one_x + two_x * receptance(2 * sp) * np.exp(2j * th)
        x, y = z.real + noise[0], z.imag + noise[1]
        f = transient_features(x, y, FS, sp)
        assert math.isnan(f["tr_critical_hz"]) and math.isnan(f["tr_2x_half_crit"])
        stat = matched_2x_statistic(x, y, FS, sp, None)
        assert f["tr_2x_matched"] == pytest.approx(
            math.log10(min(max(stat, RATIO_FLOOR), MATCHED_CAP)))
        stats.append(stat)
    assert stats[0] < 12.0 and stats[1] > 100.0


def _matched(two_x: float, seed: int) -> float:
    x, y, sp = _mode_run_up(two_x, seed)
    return matched_2x_statistic(x, y, FS, sp, 40.0)


def test_matched_2x_statistic_is_chi_square_under_noise_and_grows_with_the_crack():
    null = [_matched(0.0, seed) for seed in range(12)]
    # two channels, one complex amplitude each: chi^2 with 4 degrees of freedom over 2
    assert 1.0 < np.mean(null) < 3.5 and max(null) < 12.0
    weak = np.median([_matched(2.0, s) for s in range(5)])
    strong = np.median([_matched(8.0, s) for s in range(5)])
    assert 20.0 < weak < strong
    assert 8.0 < strong / weak < 24.0            # energy: 16 times for 4 times the force


def test_matched_2x_statistic_ignores_a_2x_that_does_not_resonate_at_half_critical():
    x, y, sp = _mode_run_up(0.0, 0)
    resonant = _mode_run_up(1.0, 0)
    th = 2 * np.pi * np.cumsum(sp) / FS
    amp = math.sqrt(np.sum((resonant[0] - x) ** 2 + (resonant[1] - y) ** 2) / sp.size)
    flat = amp * np.cos(2 * th), amp * np.sin(2 * th)         # same energy, no resonance
    t_flat = matched_2x_statistic(x + flat[0], y + flat[1], FS, sp, 40.0)
    t_res = matched_2x_statistic(resonant[0], resonant[1], FS, sp, 40.0)
    assert t_res > 3 * t_flat


def test_matched_2x_feature_is_capped_and_read_in_the_half_critical_window():
    x, y, sp = _mode_run_up(50.0, 0, sigma=1e-4)
    f = transient_features(x, y, FS, sp)
    assert f["tr_2x_matched"] == pytest.approx(math.log10(MATCHED_CAP))
    assert np.isfinite(f["tr_2x_matched_rel"])
    x, y, sp = _mode_run_up(50.0, 0)
    keep = sp > 33.0                     # the run starts above the matched window (0.8 N_c)
    f = transient_features(x[keep], y[keep], FS, sp[keep])
    assert math.isnan(f["tr_2x_matched"]) and math.isnan(f["tr_2x_matched_rel"])


@pytest.mark.parametrize(("critical", "says"), [(0.0, "critical_hz=0.0 must be a positive"),
                                                (math.nan, "critical_hz=nan"),
                                                (True, "critical_hz=True")])
def test_matched_2x_statistic_checks_the_critical(critical, says):
    x, y, sp = _mode_run_up(0.0, 0, n=6000)
    with pytest.raises(ValueError, match=says):
        matched_2x_statistic(x, y, FS, sp, critical)


def test_the_critical_is_the_peak_the_run_passes_when_the_1x_climbs_again():
    """A rubbing rotor's 1X climbs again towards the top speed (the stator stiffens it): the
    run's critical is still the first resonance, not the end of the run."""
    sp = np.linspace(10.0, 60.0, 200)
    first = np.abs(sp ** 2 / (40.0 ** 2 - sp ** 2 + 2j * 0.05 * 40.0 * sp))
    climbing = first + 0.6 * np.exp((sp - 40.0) / 6.0)           # past 1.3 N_c it rises
    assert climbing[-1] > first.max()                          # the largest 1X is the last
    crit = run_critical(sp, climbing)
    assert crit is not None and crit.speed_hz == pytest.approx(40.0, rel=0.02)
    # a run that ends on a rising 1X without passing a peak has no critical
    assert run_critical(sp[sp < 38.0], first[sp < 38.0]) is None
    # the features are read against that critical
    th = 2 * np.pi * np.cumsum(np.repeat(sp, 300)) / FS
    amp = np.repeat(climbing, 300)
    f = transient_features(amp * np.cos(th), amp * np.sin(th), FS, np.repeat(sp, 300))
    assert f["tr_critical_hz"] == pytest.approx(40.0, rel=0.03)
    assert np.isfinite(f["tr_af_1x"]) and np.isfinite(f["tr_2x_matched"])


@pytest.mark.parametrize(("speed", "amp", "says"), [
    (np.ones(10), np.ones(9), "one length"),
    (np.ones((2, 5)), np.ones((2, 5)), "1-D"),
    (np.r_[np.ones(9), np.nan], np.ones(10), "finite"),
])
def test_run_critical_checks_its_arrays(speed, amp, says):
    with pytest.raises(ValueError, match=says):
        run_critical(speed, amp)
