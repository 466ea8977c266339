"""Speed from the signals or a keyphasor: accuracy, the family rule, the confidence, the batch."""

from __future__ import annotations

import numpy as np
import pytest

from rotorfault.features import estimate_speed, extract_features, speed_from_keyphasor
from rotorfault.features.speed import LOW_CONFIDENCE, SpeedEstimate, estimate_speeds

FS = 10_000.0
T = np.arange(10_000) / FS


@pytest.mark.parametrize("fr", [17.3, 52.71, 190.4])
def test_speed_from_pure_unbalance_response(fr):
    x, y = 3 * np.cos(2 * np.pi * fr * T), 2 * np.sin(2 * np.pi * fr * T)
    assert estimate_speed(x + 1.0, y - 5.0, FS) == pytest.approx(fr, rel=1e-3)


def test_speed_with_whirl_line_comparable_to_1x():
    fr = 41.37
    x = np.cos(2 * np.pi * fr * T) + 0.6 * np.cos(4 * np.pi * fr * T)
    y = np.sin(2 * np.pi * fr * T) + 0.7 * np.cos(2 * np.pi * 0.44 * fr * T)
    assert estimate_speed(x, y, FS) == pytest.approx(fr, rel=1e-3)


def test_keyphasor_gives_the_speed_exactly():
    fr = 24.7
    kp = (np.mod(2 * np.pi * fr * T, 2 * np.pi) < 0.3).astype(float)
    assert speed_from_keyphasor(kp, FS) == pytest.approx(fr, rel=1e-4)
    noise = np.random.default_rng(0).standard_normal((2, T.size))
    assert estimate_speed(noise[0], noise[1], FS, keyphasor=kp) == pytest.approx(fr, rel=1e-4)


def test_speed_bad_input():
    with pytest.raises(ValueError, match="constant"):
        estimate_speed(np.zeros(1000), np.zeros(1000), FS)
    with pytest.raises(ValueError, match="pulse"):
        speed_from_keyphasor(np.r_[np.zeros(500), np.ones(500)], FS)
    with pytest.raises(ValueError, match="speed_range_hz"):
        estimate_speed(np.ones(1000), np.zeros(1000), FS, speed_range_hz=(10.0, 5.0))


def _circle(t=T, fr=31.0):
    return np.stack([np.cos(2 * np.pi * fr * t), np.sin(2 * np.pi * fr * t)])


@pytest.mark.parametrize("kwargs, match", [
    ({"signals": np.zeros((3, 1000))}, "signals must have shape"),
    ({"signals": np.zeros((2, 2, 3, 100))}, "signals must have shape"),
    ({"signals": np.zeros((2, 8))}, "signals has 8 samples"),
    ({"signals": "abc"}, "signals must be a numeric array"),
    ({"signals": _circle() + 0j}, "signals must be real"),
    ({"signals": np.where(np.arange(T.size) == 5, np.nan, _circle())}, "NaN"),
    ({"fs": 0.0}, "fs=0.0 must be a positive number"),
    ({"fs": "10k"}, "fs='10k'"),
    ({"speed_range_hz": (10.0, 5.0)}, "speed_range_hz=.* 0 < low < high"),
    ({"speed_range_hz": (-1.0, None)}, "speed_range_hz"),
    ({"speed_range_hz": 5.0}, "speed_range_hz=5.0 must be \\(low, high\\)"),
    ({"speed_range_hz": (1.0, 6000.0)}, "speed_range_hz=.*Nyquist"),
    ({"speed_range_hz": (1.0, 1.5)}, "too short for speed_range_hz"),
])
def test_estimate_speeds_names_the_bad_argument(kwargs, match):
    args = {"signals": _circle(), "fs": FS} | kwargs
    with pytest.raises(ValueError, match=match):
        estimate_speeds(args.pop("signals"), args.pop("fs"), **args)


def test_a_constant_record_in_a_batch_is_named():
    batch = np.stack([_circle(), np.ones((2, T.size)), _circle()])
    with pytest.raises(ValueError, match=r"record\(s\) \[1\]: x and y are constant"):
        estimate_speeds(batch, FS)
    with pytest.raises(ValueError, match="return_confidence"):
        estimate_speed(*_circle(), FS, return_confidence="yes")
    with pytest.raises(ValueError, match="x and y must be 1-D signals of the same length"):
        estimate_speed(np.ones(1000), np.ones(999), FS)


# --- 1X not the largest line: analytic probe pairs with DC offsets and noise ----------------

def _noisy(x, y, seed, dc=(5.0, -8.0), level=0.05):
    """Probe-like signals: a large DC gap offset on each probe and white noise."""
    rng = np.random.default_rng(seed)
    return (x + dc[0] + level * rng.standard_normal(x.size),
            y + dc[1] + level * rng.standard_normal(y.size))


def _ellipse(amp_fwd, amp_bwd, f, phase=0.0):
    """x, y of a whirl line: forward circle of radius ``amp_fwd`` plus backward ``amp_bwd``."""
    w = 2 * np.pi * f * T + phase
    return (amp_fwd * np.cos(w) + amp_bwd * np.cos(w),
            amp_fwd * np.sin(w) - amp_bwd * np.sin(w))


@pytest.mark.parametrize("fr", [23.17, 61.9, 148.3])
def test_half_order_subharmonic_larger_than_1x(fr):
    # looseness-like period doubling: a vertical (rectilinear) 0.5X twice the forward 1X, with
    # 1.5X and 2X; the comb alone takes 0.5X for the speed (0.5X, 1X, 1.5X look like 1X, 2X, 3X)
    x1, y1 = _ellipse(0.45, 0.05, fr, 0.3)
    x2, y2 = _ellipse(0.04, 0.03, 2 * fr, 1.1)
    y_half = 1.0 * np.cos(np.pi * fr * T + 0.7) + 0.15 * np.cos(3 * np.pi * fr * T + 0.2)
    x, y = _noisy(x1 + x2 + 0.05 * np.cos(3 * np.pi * fr * T), y1 + y2 + y_half, seed=1)
    assert estimate_speed(x, y, FS) == pytest.approx(fr, rel=1e-3)


@pytest.mark.parametrize("fr", [31.4, 88.8, 170.2])
def test_one_third_order_subharmonic_larger_than_1x(fr):
    x1, y1 = _ellipse(0.35, 0.03, fr)
    x3, y3 = _ellipse(0.6, 0.45, fr / 3, 0.4)          # period-3, weakly forward
    x23, y23 = _ellipse(0.08, 0.06, 2 * fr / 3, 1.0)
    x, y = _noisy(x1 + x3 + x23, y1 + y3 + y23, seed=2)
    assert estimate_speed(x, y, FS) == pytest.approx(fr, rel=1e-3)


@pytest.mark.parametrize("ratio", [0.43, 0.38, 0.46])
def test_oil_whirl_much_larger_than_1x(ratio):
    fr = 97.3
    x1, y1 = _ellipse(0.3, 0.01, fr, 0.2)
    xw, yw = _ellipse(1.0, 0.02, ratio * fr, 1.3)       # forward whirl, not locked
    x2, y2 = _ellipse(0.02, 0.01, 2 * fr)
    x, y = _noisy(x1 + xw + x2, y1 + yw + y2, seed=3)
    assert estimate_speed(x, y, FS) == pytest.approx(fr, rel=1e-3)


@pytest.mark.parametrize("fr", [19.7, 44.44, 120.5])
def test_crack_2x_larger_than_weak_1x(fr):
    x1, y1 = _ellipse(0.35, 0.05, fr, 0.5)
    x2, y2 = _ellipse(0.8, 0.2, 2 * fr, 2.0)
    x3, y3 = _ellipse(0.06, 0.02, 3 * fr, 0.1)
    x, y = _noisy(x1 + x2 + x3, y1 + y2 + y3, seed=4)
    assert estimate_speed(x, y, FS) == pytest.approx(fr, rel=1e-3)


def test_unbalance_with_harmonics_is_not_doubled():
    # a healthy-looking record: elliptical 1X with an oil-film 2X at 0.15 of it (the largest
    # healthy ratio of physics.md 7), purely forward, stays 1X
    fr = 55.5
    x1, y1 = _ellipse(0.8, 0.35, fr)
    x2, y2 = _ellipse(0.13, 0.0, 2 * fr)
    x, y = _noisy(x1 + x2, y1 + y2, seed=5)
    assert estimate_speed(x, y, FS) == pytest.approx(fr, rel=1e-3)


# --- simulated records ---------------------------------------------------------------------

@pytest.fixture(scope="module")
def simulated():
    from rotorfault.simulate import get_preset, make_record, simulate_records

    wc = get_preset("lab").first_critical_speed
    recs = {
        "healthy": make_record("seed001", omega=700.0, unbalance_e=5e-6),
        # seed001 Table 1: e = 50 um doubles the period from about 600 rad/s, 0.5X above 1X
        # (750 rad/s: the simulator's 600-700 rad/s records of it diverge)
        "p2": make_record("seed001", omega=750.0, unbalance_e=50e-6),
        # lab breathing crack near omega_c / 2 with a small unbalance: strong 2X
        "crack": make_record("lab", omega=0.5 * wc, unbalance_e=2e-6, crack=True,
                             crack_depth=0.5),
        "loose": make_record("lab", omega=1.1 * wc, unbalance_e=30e-6, looseness=True,
                             loose_gap=30e-6),
    }
    res = simulate_records(list(recs.values()), fs=FS, duration_s=1.0)
    return recs, res


def _simulated_estimate(simulated, name):
    from rotorfault.simulate import CHANNELS
    from rotorfault.simulate.noise import add_measurement_noise

    recs, res = simulated
    k = list(recs).index(name)
    assert res.facts[k]["status"] == "ok", name
    sig = add_measurement_noise(res.signals[k], 20.0, np.random.default_rng(k))
    est = estimate_speed(sig[CHANNELS.index("disk_x")], sig[CHANNELS.index("disk_y")], FS)
    return est, recs[name]["omega"] / (2 * np.pi)


@pytest.mark.parametrize("name", ["healthy", "crack", "loose"])
def test_speed_on_simulated_records(simulated, name):
    est, fr = _simulated_estimate(simulated, name)
    assert est == pytest.approx(fr, rel=1e-3)


@pytest.mark.xfail(strict=True, reason="known limit: seed001 oil-film period doubling has a "
                   "0.5X as forward as 1X, so nothing in x, y tells it from a rotor at half "
                   "the speed (estimate_speeds docstring, Limits)")
def test_speed_on_simulated_period_doubling(simulated):
    est, fr = _simulated_estimate(simulated, "p2")
    assert est == pytest.approx(fr, rel=1e-3)


# --- accuracy with noise, the family rule, the confidence -----------------------------------

def _at_snr(x, y, snr_db, seed):
    """White noise at ``snr_db`` on each channel (signal power about its mean)."""
    rng = np.random.default_rng(seed)
    scale = np.sqrt(np.array([x.var(), y.var()]) / 10 ** (snr_db / 10))
    return x + scale[0] * rng.standard_normal(x.size), y + scale[1] * rng.standard_normal(y.size)


def _unbalance_with_harmonics(fr):
    x1, y1 = _ellipse(1.0, 0.3, fr, 0.4)
    x2, y2 = _ellipse(0.15, 0.05, 2 * fr, 1.0)
    x3, y3 = _ellipse(0.05, 0.0, 3 * fr, 2.0)
    return x1 + x2 + x3, y1 + y2 + y3


@pytest.mark.parametrize("snr_db", [None, 10.0, 0.0])
@pytest.mark.parametrize("fr", [12.3, 47.91, 333.3])
def test_speed_accuracy_clean_and_noisy(fr, snr_db):
    x, y = _unbalance_with_harmonics(fr)
    if snr_db is not None:
        x, y = _at_snr(x, y, snr_db, seed=int(fr))
    sp, conf = estimate_speed(x + 3.0, y - 2.0, FS, return_confidence=True)
    assert sp == pytest.approx(fr, rel=2e-4)
    assert conf >= LOW_CONFIDENCE


def test_clean_unbalance_is_exact_and_fully_confident():
    fr = 73.123
    est = estimate_speeds(np.stack(_ellipse(2.0, 0.5, fr, 0.3)), FS)
    assert est.speed_hz[0] == pytest.approx(fr, rel=1e-7)      # exact Hann interpolation
    assert est.confidence[0] == 1.0 and np.isnan(est.alternative_hz[0]) and not est.low[0]


@pytest.mark.parametrize("fr", [21.7, 64.2, 151.9])
def test_forward_half_order_of_40_percent_does_not_halve_the_speed(fr):
    # issue 13: rub / looseness with a 0.5X of 0.4 and a 1.5X of 0.1 of 1X, all forward
    # (the estimator before gave fr / 2): the 1X family (1) outweighs the 0.5X family (0.5)
    x1, y1 = _ellipse(1.0, 0.0, fr, 0.2)
    xh, yh = _ellipse(0.4, 0.0, 0.5 * fr, 1.1)
    x3, y3 = _ellipse(0.1, 0.0, 1.5 * fr, 2.3)
    for snr_db, seed in ((None, 0), (10.0, 1), (0.0, 2)):
        x, y = x1 + xh + x3, y1 + yh + y3
        if snr_db is not None:
            x, y = _at_snr(x, y, snr_db, seed)
        est = estimate_speeds(np.stack([x, y]), FS)
        assert est.speed_hz[0] == pytest.approx(fr, rel=1e-3), snr_db
        assert est.alternative_hz[0] == pytest.approx(fr / 2, rel=1e-3)


@pytest.mark.parametrize("fr", [18.4, 55.0, 140.7])
def test_crack_2x_twice_a_more_forward_1x_is_not_taken_for_the_speed(fr):
    # 2X-dominant crack response: an elliptical 2X (major axis 1.0, forward part 0.6) above a
    # circular forward 1X of 0.5 with a small 3X.  By magnitude alone it is a rotor at 2 fr with
    # a 0.5X; 1X + 3X (forward strength 0.55 against 0.6) are the clearly more forward family
    # (directivity 0.96 against 0.2), so 1X wins
    x1, y1 = _ellipse(0.5, 0.0, fr, 0.7)
    x2, y2 = _ellipse(0.6, 0.4, 2 * fr, 0.1)
    x3, y3 = _ellipse(0.05, 0.01, 3 * fr, 1.9)
    x, y = _noisy(x1 + x2 + x3, y1 + y2 + y3, seed=6)
    sp, conf = estimate_speed(x, y, FS, return_confidence=True)
    assert sp == pytest.approx(fr, rel=1e-3)
    assert 0 < conf < 1                      # the weaker family won: not a clear case


def _period_doubling(fr, half=1.3):
    """Oil-film period doubling: a forward 0.5X ``half`` times a forward 1X, with 1.5X."""
    x1, y1 = _ellipse(1.0, 0.1, fr, 0.2)
    xh, yh = _ellipse(half, 0.13 * half, 0.5 * fr, 0.9)
    x3, y3 = _ellipse(0.1, 0.01, 1.5 * fr, 2.0)
    return _noisy(x1 + xh + x3, y1 + yh + y3, seed=7)


@pytest.mark.xfail(strict=True, reason="documented limit (estimate_speeds, Limits): a 0.5X "
                   "stronger than 1X and as forward is by amplitudes and direction a rotor at "
                   "half the speed, and the family rule takes it for 1X; give the speed")
def test_ambiguous_period_doubling():
    x, y = _period_doubling(60.0)
    assert estimate_speed(x, y, FS) == pytest.approx(60.0, rel=1e-3)


def test_confidence_is_lower_when_ambiguous_or_noisy():
    fr = 60.0
    clean = np.stack(_unbalance_with_harmonics(fr))
    noisy = np.stack(_at_snr(*clean, -12.0, seed=3))
    doubling = np.stack(_period_doubling(fr))           # 0.5X family wins by 1.4 to 1.0
    near_tie = np.stack(_period_doubling(fr, half=0.9))  # 1X family wins by 1.0 to 1.0
    est = estimate_speeds(np.stack([clean, noisy, doubling, near_tie]), FS)
    assert est.speed_hz[[0, 1, 3]] == pytest.approx(fr, rel=1e-3)
    assert est.speed_hz[2] == pytest.approx(fr / 2, rel=1e-3)   # the documented failure
    assert est.confidence[0] == 1.0
    assert est.confidence[1] < 0.9 * est.confidence[0]
    assert est.low[2:].all() and est.confidence[3] < 0.1      # a near tie: about 0
    assert est.alternative_hz[2] == pytest.approx(fr, rel=1e-3)
    assert est.alternative_hz[3] == pytest.approx(fr / 2, rel=1e-3)
    assert np.all((est.confidence >= 0) & (est.confidence <= 1))


def test_oil_whirl_speed_is_flagged_as_resting_on_the_whirl_rule():
    fr = 97.3
    x1, y1 = _ellipse(0.3, 0.01, fr, 0.2)
    xw, yw = _ellipse(1.0, 0.02, 0.43 * fr, 1.3)
    x, y = _noisy(x1 + xw, y1 + yw, seed=3)
    est = estimate_speeds(np.stack([x, y]), FS)
    assert est.speed_hz[0] == pytest.approx(fr, rel=1e-3)
    assert est.low[0] and est.alternative_hz[0] == pytest.approx(0.43 * fr, rel=1e-2)


def _mixed_batch(n_records, step_hz=7.3):
    """Records of every kind above, at various speeds and noise levels."""
    out = []
    for k in range(n_records):
        fr = 15.0 + step_hz * k
        kind = k % 4
        if kind == 0:
            x, y = _unbalance_with_harmonics(fr)
        elif kind == 1:
            x, y = _period_doubling(fr, half=0.3 + 0.1 * (k % 7))
        elif kind == 2:
            xw, yw = _ellipse(0.8, 0.05, 0.45 * fr)
            x, y = _ellipse(0.5, 0.1, fr)
            x, y = x + xw, y + yw
        else:
            x, y = _ellipse(0.9, 0.2, 3 * fr)
            x, y = x + _ellipse(0.4, 0.1, fr)[0], y + _ellipse(0.4, 0.1, fr)[1]
        out.append(np.stack(_at_snr(x, y, 5.0 + 3 * (k % 5), seed=k)))
    return np.stack(out)


def test_batch_equals_one_record_at_a_time_bit_for_bit():
    batch = _mixed_batch(70)                  # more than one block of 64
    est = estimate_speeds(batch, FS)
    assert isinstance(est, SpeedEstimate) and len(est) == 70
    one = [estimate_speed(r[0], r[1], FS, return_confidence=True) for r in batch]
    np.testing.assert_array_equal(est.speed_hz, [s for s, _ in one])
    np.testing.assert_array_equal(est.confidence, [c for _, c in one])
    alone = [estimate_speeds(r, FS) for r in batch[::9]]
    np.testing.assert_array_equal(est.alternative_hz[::9], [a.alternative_hz[0] for a in alone])
    # the feature table takes the same speeds
    feats = extract_features(batch[:6] * 1e-5, FS)
    np.testing.assert_array_equal(feats["speed_hz"], estimate_speeds(batch[:6] * 1e-5, FS)
                                  .speed_hz)
    assert (feats["speed_estimated"] == 1).all()


def test_speed_range_limits_the_search():
    fr = 40.0
    x, y = _unbalance_with_harmonics(fr)
    est = estimate_speeds(np.stack([x, y]), FS, speed_range_hz=(60.0, 200.0))
    assert 60.0 <= est.speed_hz[0] <= 200.0 + 1.0
    assert estimate_speeds(np.stack([x, y]), FS, speed_range_hz=(None, 100.0)).speed_hz[0] \
        == pytest.approx(fr, rel=1e-4)


def test_simulated_batch_matches_the_truth_with_confidence(simulated):
    from rotorfault.simulate import CHANNELS
    from rotorfault.simulate.noise import add_measurement_noise

    recs, res = simulated
    assert all(f["status"] == "ok" for f in res.facts)
    probes = [CHANNELS.index("disk_x"), CHANNELS.index("disk_y")]
    sig = add_measurement_noise(res.signals[:, probes], 20.0, np.random.default_rng(9))
    est = estimate_speeds(sig, FS)
    true = np.array([r["omega"] / (2 * np.pi) for r in recs.values()])
    names = list(recs)
    for name in ("healthy", "crack", "loose"):
        k = names.index(name)
        assert est.speed_hz[k] == pytest.approx(true[k], rel=1e-3), name
    assert est.confidence[names.index("healthy")] == 1.0
    # the seed001 period doubling: estimated at half the speed, and flagged
    k = names.index("p2")
    assert est.speed_hz[k] == pytest.approx(true[k] / 2, rel=1e-3)
    assert est.low[k] and est.alternative_hz[k] == pytest.approx(true[k], rel=1e-3)


def test_feature_table_estimates_from_its_own_spectra_like_estimate_speeds():
    batch = _mixed_batch(68, step_hz=1.3) * 1e-5         # two blocks of the table
    feats = extract_features(batch, FS)
    np.testing.assert_array_equal(feats["speed_hz"], estimate_speeds(batch, FS).speed_hz)
    # denoised: the speed is still that of the raw signals
    den = extract_features(batch[:3], FS, denoise="universal")
    np.testing.assert_array_equal(den["speed_hz"], feats["speed_hz"][:3])
    dead = batch.copy()
    dead[66] = 1e-4
    with pytest.raises(ValueError, match=r"record\(s\) \[66\]: x and y are constant"):
        extract_features(dead, FS)
