"""Fault visibility: the residual effect energy, the noise sigma, d', the twins' physics and
the columns a test set carries."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from rotorfault.simulate.config import parse_config
from rotorfault.simulate.dataset import generate_dataset, load_dataset
from rotorfault.simulate.locked_visibility import (
    fault_dprime_locked,
    locked_column,
    locked_columns,
    locked_effect_energy,
)
from rotorfault.simulate.noise import add_measurement_noise, noise_rng
from rotorfault.simulate.presets import get_preset
from rotorfault.simulate.records import CHANNELS, make_record, simulate_records
from rotorfault.simulate.visibility import (
    EFFECT_CHANNELS,
    VISIBILITY_FAULTS,
    effect_column,
    effect_energy,
    fault_dprime,
    fault_dprime_orbit,
    fault_effects,
    has_orbit_visibility,
    has_visibility,
    noise_sigma,
    orbit_columns,
    orbit_effect_energy,
    power_column,
    twin_record,
    visibility_columns,
)

FS = 5000.0
WC = get_preset("lab").first_critical_speed


def _meta(energy, power, fault="crack", channels=("disk_x", "disk_y")):
    """Metadata rows with given per-channel energies and powers (rows x channels)."""
    energy, power = np.atleast_2d(energy), np.atleast_2d(power)
    cols = {effect_column(fault, c): energy[:, k] for k, c in enumerate(channels)}
    cols.update({power_column(c): power[:, k] for k, c in enumerate(channels)})
    return pd.DataFrame(cols)


def test_dc_and_1x_effect_has_zero_energy_and_zero_dprime():
    t = np.arange(2000) / FS
    f = 23.7                                     # not a whole number of revolutions
    diff = np.stack([4e-6 + 3e-6 * np.cos(2 * np.pi * f * t + 0.3),
                     -1e-6 + 2e-6 * np.sin(2 * np.pi * f * t - 1.1)])
    energy = effect_energy(diff, FS, f)
    assert energy.shape == (2,)
    assert np.all(energy < 1e-12 * np.sum(diff**2, axis=1))
    d = fault_dprime(_meta(energy, [1e-12, 1e-12]), "crack", 40.0)
    assert d[0] == pytest.approx(0.0, abs=1e-6)


def test_2x_sinusoid_gives_the_analytic_norm_and_dprime():
    n, f, amp = 5000, 25.0, 2e-6                  # 25 whole revolutions
    t = np.arange(n) / FS
    effect = amp * np.sin(2 * np.pi * 2 * f * t + 0.7)
    diff = 5e-6 + 3e-6 * np.cos(2 * np.pi * f * t) + effect   # plus DC and 1X
    energy = float(effect_energy(diff, FS, f))
    assert energy == pytest.approx(n * amp**2 / 2, rel=1e-9)
    # independent: the residual of numpy's least squares on [1, cos, sin]
    basis = np.stack([np.ones(n), np.cos(2 * np.pi * f * t), np.sin(2 * np.pi * f * t)], 1)
    resid = diff - basis @ np.linalg.lstsq(basis, diff, rcond=None)[0]
    assert energy == pytest.approx(float(resid @ resid), rel=1e-9)
    # d' at 10 dB on one channel of power P: ||r|| / sigma, sigma^2 = P / 10
    power = 9e-12
    d = fault_dprime(_meta([[energy, 0.0]], [[power, power]]), "crack", 10.0)
    assert d[0] == pytest.approx(np.sqrt(n * amp**2 / 2) / np.sqrt(power / 10.0), rel=1e-9)


def test_dprime_sums_channels_scales_with_snr_and_handles_clean_and_absent():
    meta = _meta([[1.0, 3.0], [np.nan, np.nan], [0.0, 0.0], [2.0, 0.0]],
                 [[1.0, 4.0], [1.0, 1.0], [1.0, 1.0], [0.0, 1.0]])
    d0 = fault_dprime(meta, "crack", 0.0)
    assert d0[0] == pytest.approx(np.sqrt(1.0 / 1.0 + 3.0 / 4.0))
    assert np.isnan(d0[1]) and d0[2] == 0.0
    assert d0[3] == np.inf                       # a channel without variation gets no noise
    assert fault_dprime(meta, "crack", 20.0)[0] == pytest.approx(10 * d0[0])
    clean = fault_dprime(meta, "crack", None)
    assert clean[0] == np.inf and clean[2] == 0.0 and np.isnan(clean[1])
    per_row = fault_dprime(meta, "crack", [0.0, 0.0, 0.0, np.inf])
    assert per_row[0] == pytest.approx(d0[0])
    one = fault_dprime(meta, "crack", 0.0, channels=["disk_y"])
    assert one[0] == pytest.approx(np.sqrt(3.0 / 4.0))


def test_noise_sigma_is_the_sigma_the_noise_model_adds():
    rng = np.random.default_rng(3)
    clean = rng.normal(size=(3, 400)) * np.array([[1e-6], [4e-6], [0.0]]) + 5e-5
    clean[2] = 0.0                               # a rigid housing's channel: no noise
    snr = 7.5
    noisy = add_measurement_noise(clean, snr, noise_rng(0, 9, snr))
    draws = noise_rng(0, 9, snr).standard_normal(clean.shape)
    sigma = noise_sigma(clean.var(axis=-1), snr)
    np.testing.assert_allclose(noisy - clean, sigma[:, None] * draws, rtol=1e-6, atol=1e-18)
    assert sigma[2] == 0.0


@pytest.mark.parametrize("call, message", [
    (lambda: effect_energy(np.zeros(3), FS, 10.0), "at least 4 samples"),
    (lambda: effect_energy(np.zeros(100), FS, 10.0), "less than one revolution"),
    (lambda: effect_energy(np.full(100, np.nan), FS, 100.0), "finite"),
    (lambda: effect_energy(np.zeros(100), FS, -1.0), "positive"),
    (lambda: noise_sigma(-1.0, 10.0), "signal_power"),
    (lambda: noise_sigma(1.0, np.inf), "snr_db"),
    (lambda: twin_record({}, "unbalance"), "fault="),
    (lambda: fault_dprime(_meta([[1.0, 1.0]], [[1.0, 1.0]]), "rub", 0.0), "lacks"),
    (lambda: fault_dprime(_meta([[1.0, 1.0]], [[1.0, 1.0]]), "crack", 0.0,
                          channels=["shaft"]), "unknown channel"),
    (lambda: fault_dprime(_meta([[1.0, 1.0]], [[1.0, 1.0]]), "crack", [0.0, 1.0]),
     "one per row"),
    (lambda: fault_dprime(_meta([[1.0, 1.0]], [[1.0, 1.0]]), "crack", np.nan), "NaN"),
])
def test_bad_input_is_a_clear_value_error(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def _lab(ratio, **kw):
    return make_record("lab", omega=ratio * WC, transient_s=1.0, **kw)


@pytest.fixture(scope="module")
def simulated():
    """Crack of two depths at half the critical speed (its 2X resonance), a rub whose stator
    the orbit never reaches, one that it does, a loose housing that lifts."""
    recs = [_lab(0.5, unbalance_e=5e-6, crack=True, crack_depth=0.2),
            _lab(0.5, unbalance_e=5e-6, crack=True, crack_depth=0.5),
            _lab(0.8, unbalance_e=5e-6, rub=True, rub_clearance=1e-3),
            _lab(0.8, unbalance_e=30e-6, rub=True, rub_clearance=95e-6),
            _lab(1.1, unbalance_e=30e-6, looseness=True, loose_gap=30e-6)]
    labels = [{"crack": 1, "rub": 0, "looseness": 0}] * 2 + [
        {"crack": 0, "rub": 1, "looseness": 0}] * 2 + [{"crack": 0, "rub": 0, "looseness": 1}]
    res = simulate_records(recs, fs=FS, duration_s=0.4)
    assert [f["status"] for f in res.facts] == ["ok"] * 5
    eff = fault_effects(recs, labels, res.facts, res.signals, fs=FS, duration_s=0.4)
    return recs, res, eff


def test_effects_have_the_documented_columns_and_nan_where_the_fault_is_absent(simulated):
    _, res, eff = simulated
    assert list(eff.columns) == (visibility_columns()[:-1] + orbit_columns(["disk", "journal"])
                                 + locked_columns(EFFECT_CHANNELS) + ["twin_flagged"])
    assert has_visibility(eff) and has_orbit_visibility(eff, ["disk_x", "disk_y"])
    assert eff[effect_column("crack")].notna().tolist() == [True, True, False, False, False]
    assert eff[effect_column("looseness")].notna().tolist() == [False] * 4 + [True]
    total = eff[[effect_column("crack", c) for c in ("disk_x", "disk_y")]].sum(axis=1)
    np.testing.assert_allclose(eff[effect_column("crack")][:2], total[:2])
    # the powers are those of the stored (float32) channels, as the noise model sees them
    k = CHANNELS.index("disk_y")
    stored = res.signals[3, k].astype(np.float32).astype(np.float64)
    assert eff.loc[3, power_column("disk_y")] == stored.var()
    assert (eff["twin_flagged"] == "").all()


def test_deeper_crack_has_the_larger_effect_at_the_same_speed(simulated):
    _, _, eff = simulated
    shallow, deep = eff[effect_column("crack")][:2]
    assert deep > 2.0 * shallow > 0.0
    d = fault_dprime(eff.iloc[:2], "crack", 0.0)
    assert d[1] > d[0] > 1.0                    # a real crack is visible at 0 dB on 2 s


def test_rub_twin_equals_the_record_when_the_stator_is_never_touched(simulated):
    _, res, eff = simulated
    assert res.facts[2]["contact_fraction"] == 0.0 and res.facts[3]["contact_fraction"] > 0.0
    assert all(eff.loc[2, effect_column("rub", c)] == 0.0 for c in EFFECT_CHANNELS)
    assert fault_dprime(eff.iloc[[2]], "rub", 40.0)[0] == 0.0
    assert fault_dprime(eff.iloc[[3]], "rub", 0.0)[0] > 3.0     # contact: clearly visible


def test_looseness_shows_on_the_journal_more_than_on_the_disk(simulated):
    _, _, eff = simulated
    row = eff.iloc[[4]]
    assert (fault_dprime(row, "looseness", 10.0, channels=["journal_x", "journal_y"])[0]
            > 10.0 * fault_dprime(row, "looseness", 10.0)[0])


def test_twin_takes_the_records_step_and_a_smaller_one_reruns_both(simulated, monkeypatch):
    recs, res, _ = simulated
    from rotorfault.simulate import visibility as vis

    seen = []
    real = vis.simulate_records
    dt = res.facts[0]["dt_s"]

    def spy(records, **kw):
        seen.append([r["max_dt"] for r in records])
        if len(seen) == 1:                        # the twin needs half the record's step
            records = [{**r, "max_dt": dt / 2} for r in records]
        return real(records, **kw)

    monkeypatch.setattr(vis, "simulate_records", spy)
    labels = [{"crack": 1, "rub": 0, "looseness": 0}]
    eff = fault_effects(recs[:1], labels, res.facts[:1], res.signals[:1], fs=FS,
                        duration_s=0.4)
    assert seen[0] == [dt]                        # first the twin alone, at the record's step
    assert seen[1] == [dt / 2] * 2                # then the record and its twin at the finer
    monkeypatch.setattr(vis, "simulate_records", real)
    same = fault_effects(recs[:1], labels, res.facts[:1], res.signals[:1], fs=FS,
                         duration_s=0.4)
    # the step barely changes a settled effect (the RK4 error is far below the effect)
    assert eff.loc[0, effect_column("crack")] == pytest.approx(
        same.loc[0, effect_column("crack")], rel=1e-3)


def test_flagged_records_and_twins_carry_nan(simulated):
    recs, res, _ = simulated
    facts = [dict(res.facts[0], status="diverged")]
    eff = fault_effects(recs[:1], [{"crack": 1, "rub": 0, "looseness": 0}], facts,
                        res.signals[:1], fs=FS, duration_s=0.4)
    assert eff.drop(columns="twin_flagged").isna().all(axis=None)


def test_test_set_generation_stores_effects_deterministically(tiny_table, tmp_path):
    cfg = parse_config(tiny_table)
    a = generate_dataset(tmp_path / "a", cfg, visibility=True)
    meta = a.metadata
    assert has_visibility(meta) and a.info["visibility"] is True
    good = meta["good"].to_numpy()
    for fault in VISIBILITY_FAULTS:
        present = good & (meta[fault].to_numpy() == 1)
        assert meta.loc[present, effect_column(fault)].notna().all()
        assert meta.loc[~present, effect_column(fault)].isna().all()
    assert meta.loc[good, power_column("disk_x")].gt(0).all()
    b = load_dataset(generate_dataset(tmp_path / "b", cfg, visibility=True).path)
    pd.testing.assert_frame_equal(meta, b.metadata)
    # the training set (default) carries no twins; a dataset made without them is another one
    plain = generate_dataset(tmp_path / "plain", cfg)
    assert not has_visibility(plain.metadata) and plain.info["visibility"] is False
    np.testing.assert_array_equal(plain.signals(plain.good), a.signals(a.good))
    with pytest.raises(ValueError, match="fault visibility off"):
        generate_dataset(tmp_path / "plain", cfg, visibility=True)


def test_orbit_aware_dprime_counts_more_than_the_per_channel_one(simulated):
    """The orbit-aware fit removes a subspace of what the per-channel fit removes (a mean per
    channel and one 1X orbit of the twin's shape, against a 1X line per channel), so its
    d' is never smaller; where the twin's 1X orbit shape is unchanged by the fault, the two
    differ by what the fault did to that shape."""
    _, _, eff = simulated
    for fault in ("crack", "rub", "looseness"):
        present = eff[effect_column(fault)].notna()
        if not present.any():
            continue
        rows = eff[present]
        for channels in (["disk_x", "disk_y"], ["journal_x", "journal_y"]):
            plain = fault_dprime(rows, fault, 10.0, channels=channels)
            orbit = fault_dprime_orbit(rows, fault, 10.0, channels=channels)
            assert np.all(orbit >= plain * (1 - 1e-9))
            np.testing.assert_allclose(fault_dprime_orbit(rows, fault, 20.0, channels=channels)
                                       / np.where(orbit > 0, orbit, 1.0),
                                       np.where(orbit > 0, np.sqrt(10.0), 0.0), rtol=1e-12)
    with pytest.raises(ValueError, match="orbit-aware"):
        fault_dprime_orbit(eff.drop(columns=orbit_columns(["disk"])), "crack", 10.0)


def test_orbit_effect_energy_removes_an_unbalance_but_not_a_shape_change():
    t = np.arange(4000) / 2000.0
    w = 2 * np.pi * 25.0
    twin = np.stack([2.0 * np.cos(w * t + 0.3), 1.0 * np.sin(w * t + 0.3)])   # an ellipse
    power = twin.var(axis=1)
    scaled = 0.2 * np.stack([2.0 * np.cos(w * t + 1.1), np.sin(w * t + 1.1)]) + 0.5
    assert orbit_effect_energy(scaled, twin, 2000.0, 25.0, power) < 1e-18
    rounder = np.stack([0.0 * t, 0.3 * np.sin(w * t + 0.3)])                 # y 1X only
    e = orbit_effect_energy(rounder, twin, 2000.0, 25.0, power)
    assert e > 0.1 * np.sum(rounder ** 2 / power[:, None])
    assert effect_energy(rounder, 2000.0, 25.0).sum() < 1e-18             # the contract's: 0
    harmonic = np.stack([0.1 * np.cos(2 * w * t), 0.0 * t])                 # a 2X is kept whole
    np.testing.assert_allclose(orbit_effect_energy(harmonic, twin, 2000.0, 25.0, power),
                               np.sum(harmonic ** 2 / power[:, None]), rtol=1e-9)
    with pytest.raises(ValueError, match="shape"):
        orbit_effect_energy(harmonic[:1], twin, 2000.0, 25.0, power)
    # a static sag far above the 1X and a record of 23.7 revolutions: the twin's 1X orbit is
    # still found exactly, so an unbalance-like change leaves nothing
    t = np.arange(1896) / 2000.0
    sagged = twin[:, :1896] + np.array([[3.0], [-80.0]])
    scaled = 0.3 * np.stack([2.0 * np.cos(w * t - 0.5), np.sin(w * t - 0.5)]) + 1.0
    assert orbit_effect_energy(scaled, sagged, 2000.0, 25.0, power) < 1e-16


def test_shaft_locked_effect_of_a_periodic_crack_is_nearly_all_of_it(simulated):
    """A breathing crack at half the critical is periodic: its effect is its 2X, 3X, ...
    lines, so the shaft-locked energy is almost the contract's; it can never exceed it."""
    _, _, eff = simulated
    for c in EFFECT_CHANNELS:
        plain, lock = eff.loc[1, effect_column("crack", c)], eff.loc[1, locked_column("crack", c)]
        assert 0.95 * plain <= lock <= plain * (1 + 1e-9)
    np.testing.assert_allclose(fault_dprime_locked(eff.iloc[:2], "crack", 10.0),
                               fault_dprime(eff.iloc[:2], "crack", 10.0), rtol=0.03)
    assert np.isnan(fault_dprime_locked(eff.iloc[[4]], "crack", 10.0)[0])   # no crack there


def test_shaft_locked_energy_keeps_orders_and_drops_a_whirl():
    fs, f = 2000.0, 25.0
    t = np.arange(4000) / fs
    lines = 2.0 * np.cos(2 * np.pi * 2 * f * t + 0.3) + np.sin(2 * np.pi * 0.5 * f * t)
    whirl = 3.0 * np.sin(2 * np.pi * 0.37 * f * t)           # clear of the 0.5X line
    dc_1x = 5.0 + 4.0 * np.cos(2 * np.pi * f * t)
    e = locked_effect_energy(np.stack([lines + dc_1x, whirl + dc_1x, lines + whirl]), fs, f)
    np.testing.assert_allclose(e[0], np.sum(lines**2), rtol=1e-6)   # 2X and 0.5X: all of it
    assert e[1] < 0.02 * np.sum(whirl**2)                           # a whirl at 0.37X: no
    np.testing.assert_allclose(e[2], np.sum(lines**2), rtol=0.03)
    with pytest.raises(ValueError, match="two revolutions"):
        locked_effect_energy(lines[:100], fs, f)
    with pytest.raises(ValueError, match="orders"):
        locked_effect_energy(lines, fs, f, orders=[2.0, -1.0])
