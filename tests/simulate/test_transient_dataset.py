"""Transient datasets: the [transient] config section, determinism, labels like steady
records, the stored speed, and the batched run-up kernel."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from rotorfault.features.order_tracking import order_spectra
from rotorfault.simulate import make_record
from rotorfault.simulate.build import parameter_row
from rotorfault.simulate.config import ConfigError, parse_config
from rotorfault.simulate.dataset import generate_dataset, generate_shard, load_dataset
from rotorfault.simulate.labels import labels_of
from rotorfault.simulate.linear import first_critical_speed
from rotorfault.simulate.run_up import simulate_run_up, simulate_run_ups
from rotorfault.simulate.sampling import record_design, sample_scenario, target_class
from rotorfault.simulate.speed_profile import linear_ramp
from rotorfault.simulate.transient_dataset import (
    record_speed,
    sampling_config,
    scenario_profile,
)
from rotorfault.simulate.transient_visibility import run_up_fault_effects
from rotorfault.simulate.visibility import (
    VISIBILITY_FAULTS,
    effect_column,
    fault_dprime,
    has_visibility,
)

TABLE = {"n_records": 6, "shard_size": 3, "presets": ["lab"], "seed": 4, "max_attempts": 2,
         "overrides": {"transient_s": 0.4}, "randomise": {"k0": [0.8, 1.25]},
         "transient": {"ramp_s": 0.8, "fs_hz": 2000.0}}


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    root = tmp_path_factory.mktemp("tr") / "data"
    return generate_dataset(root, parse_config(TABLE))


@pytest.mark.parametrize(("section", "says"), [
    ({"ramp": 2.0}, "unknown config key transient.'ramp'"),
    ({"profile": "spin_up"}, "transient.profile='spin_up' is not one of run_up, coast_down, "
                             "coast_down_exponential"),
    ({"speed_ratio": [1.5, 0.3]}, "transient.speed_ratio: low 1.5 exceeds high 0.3"),
    ({"speed_ratio": [0.5, 0.5]}, "transient.speed_ratio must span a range"),
    ({"speed_ratio": [0.3]}, "transient.speed_ratio must be a [low, high] pair"),
    ({"ramp_s": 0.0}, "transient.ramp_s=0.0 is outside the allowed range (0, 600]"),
    ({"fs_hz": "2k"}, "transient.fs_hz must be a number"),
    ({"fs_hz": 500.0}, "transient.fs_hz=500 is too low: the 5X line"),
    ({"ramp_s": 0.01, "fs_hz": 2000.0}, "must give at least 64 samples"),
])
def test_bad_transient_section_is_one_line_naming_the_key(section, says):
    with pytest.raises(ConfigError) as err:
        parse_config({"presets": ["lab"], "transient": section})
    assert says in str(err.value) and "\n" not in str(err.value)


def test_transient_must_be_a_table():
    with pytest.raises(ConfigError, match="transient must be a table"):
        parse_config({"transient": 3})


def test_steady_config_keeps_its_fingerprint_form():
    cfg = parse_config({"presets": ["lab"]})
    assert cfg.transient is None and "transient" not in cfg.to_dict()
    tr = parse_config({"presets": ["lab"], "transient": {}})
    assert tr.to_dict()["transient"] == {"profile": "run_up", "speed_ratio": [0.3, 1.5],
                                         "ramp_s": 3.0, "fs_hz": 2000.0}
    assert tr.fingerprint() != cfg.fingerprint()
    assert tr.n_samples == 6000 and tr.sample_rate == 2000.0


def test_same_seed_and_config_give_bit_identical_data(dataset, tmp_path):
    again = generate_dataset(tmp_path / "again", parse_config(TABLE))
    for shard in range(2):
        a = (dataset.path / "shards" / f"shard-{shard:05d}.npy").read_bytes()
        b = (again.path / "shards" / f"shard-{shard:05d}.npy").read_bytes()
        assert a == b
    pd.testing.assert_frame_equal(dataset.metadata, again.metadata)
    assert again.config == dataset.config and again.config.transient is not None


def test_records_are_labelled_like_steady_ones(dataset):
    cfg = dataset.config
    steady = parse_config({k: v for k, v in TABLE.items() if k != "transient"})
    scfg = sampling_config(cfg)
    meta = dataset.metadata
    for _, row in meta.iterrows():
        rid = int(row["record_id"])
        # the label combination drawn is the steady design's, seed for seed
        assert row["target_class_id"] == target_class(steady, rid)
        assert record_design(scfg, rid).preset == "lab"
        drawn = labels_of(int(row["target_class_id"]))
        cleared = set(filter(None, row["relabelled"].split(",")))
        for name in ("unbalance", "crack", "rub", "looseness", "fluid"):
            assert row[name] == (0 if name in cleared else drawn[name])
        # severities are the steady sampler's at the top of the ramp
        scen = sample_scenario(scfg, rid, int(row["attempts"]) - 1)
        assert row["unbalance_e"] == scen.record["unbalance_e"]
        assert math.isclose(row["profile_ratio_high"], 1.5, rel_tol=1e-12)
        assert math.isclose(row["profile_ratio_low"], 0.3, rel_tol=1e-12)


def test_speed_per_sample_is_the_profile_the_integrator_ran(dataset):
    good = dataset.good
    assert good.size >= 3
    sp = dataset.speed_hz(good)
    assert sp.shape == (good.size, dataset.n_samples) and dataset.transient
    row = dataset.metadata.iloc[int(good[0])]
    w = record_speed(row, dataset.n_samples, dataset.fs)
    np.testing.assert_array_equal(sp[0], w / (2 * math.pi))
    assert math.isclose(w[0], row["profile_omega_start"], rel_tol=1e-12)
    assert np.all(np.diff(sp, axis=1) > 0)                     # a run-up
    kp = dataset.keyphasor(int(good[0]))
    revs = np.sum(w) / dataset.fs / (2 * math.pi)
    assert abs(int((np.diff(kp) > 0).sum()) - revs) <= 2
    sig = dataset.signals(good[:2], snr_db=10.0)
    assert sig.shape == (2, 5, dataset.n_samples) and np.all(np.isfinite(sig))


def test_scenario_profile_raises_the_low_end_for_an_oil_film():
    cfg = parse_config({"presets": ["seed001"], "transient": {"ramp_s": 1.0,
                                                               "fs_hz": 5000.0}})
    scen = sample_scenario(sampling_config(cfg), 0)
    prof = scenario_profile(cfg, scen)
    omega_c = scen.info["first_critical_rad_s"]
    assert prof.omega_start > 0.3 * omega_c            # 1.1 x the film's lowest speed
    assert math.isclose(prof.omega_end, 1.5 * omega_c, rel_tol=1e-12)
    down = parse_config({"presets": ["lab"], "transient": {"profile": "coast_down"}})
    prof = scenario_profile(down, sample_scenario(sampling_config(down), 0))
    assert prof.omega_start > prof.omega_end


def test_exponential_coast_down_dataset_decays_from_the_top_in_ramp_s(tmp_path):
    table = {**TABLE, "n_records": 3, "transient": {**TABLE["transient"],
                                                     "profile": "coast_down_exponential"}}
    ds = generate_dataset(tmp_path / "down", parse_config(table))
    good = ds.good
    assert good.size >= 2
    for k, rid in enumerate(good):
        row = ds.metadata.iloc[int(rid)]
        w = 2 * math.pi * ds.speed_hz(good)[k]
        t = np.arange(ds.n_samples) / ds.fs           # the profile starts at the first sample
        top, low = row["profile_omega_start"], row["profile_omega_end"]
        assert top > low and math.isclose(row["profile_ratio_high"], 1.5, rel_tol=1e-12)
        tau = row["profile_tau_s"]                          # every record lasts ramp_s
        assert math.isclose(tau * math.log(top / low), 0.8, rel_tol=1e-9)
        # omega = top exp(-t / tau): the log speed falls on a straight line of slope -1/tau
        np.testing.assert_allclose(np.log(w), math.log(top) - t / tau, rtol=0, atol=1e-9)
        assert ds.metadata.iloc[int(rid)]["transient_profile"] == "coast_down_exponential"
    # the half-speed point lies past the middle: an exponential spends longer at low speed
    w = ds.speed_hz(good)[0]
    half = 0.5 * (w[0] + w[-1])
    assert np.argmax(w < half) < 0.5 * w.size


def test_transient_visibility_twins_measure_each_present_fault(dataset):
    cfg = parse_config(TABLE)
    plain_sig, plain = generate_shard(cfg, 0)
    sig, meta = generate_shard(cfg, 0, visibility=True)
    np.testing.assert_array_equal(sig, plain_sig)          # twins do not touch the records
    assert has_visibility(meta)
    pd.testing.assert_frame_equal(meta[plain.columns], plain)
    ok = meta["status"] == "ok"
    measured = 0
    for fault in VISIBILITY_FAULTS:
        energy = meta[effect_column(fault)]
        present = ok & (meta[fault] == 1)
        assert energy[~present].isna().all()
        assert (energy[present] > 0).all()
        measured += int(present.sum())
        if present.any():                   # d' is a division: sqrt(10) per 10 dB
            d10 = fault_dprime(meta[present], fault, 10.0)
            d20 = fault_dprime(meta[present], fault, 20.0)
            np.testing.assert_allclose(d20 / d10, math.sqrt(10.0), rtol=1e-12)
    assert measured >= 1


def test_a_run_up_crack_effect_is_its_2x_resonance_near_half_the_critical():
    rec = make_record("lab", omega=300.0, unbalance_e=20e-6, transient_s=0.5, crack=True,
                      crack_depth=0.5)
    omega_c = first_critical_speed(parameter_row(rec))
    prof = linear_ramp(0.3 * omega_c, 1.2 * omega_c, 4.0)
    fs = 2000.0
    run = simulate_run_ups([rec], [prof], fs=fs, highest_order=5.0)[0]
    facts = run.facts
    labels = {"unbalance": 1, "crack": 1, "rub": 0, "looseness": 0}
    eff = run_up_fault_effects([rec], [prof], [labels], [facts], run.signals[None],
                               [run.angle], fs=fs, highest_order=5.0)
    twin = simulate_run_ups([{**rec, "crack_depth": 0.0, "max_dt": facts["dt_s"]}], [prof],
                            fs=fs, highest_order=5.0)[0]
    diff = (twin.signals - run.signals)[:2]                  # disk x, y
    spec = order_spectra(diff, run.fs, speed_hz=run.omega / (2 * math.pi), revs_per_step=4,
                         samples_per_rev=16)
    a2 = np.sqrt(np.sum(np.abs(spec.spectrum[:, :, 8]) ** 2, axis=0))
    peak = spec.speed_hz[int(np.argmax(a2))] * 2 * math.pi
    assert abs(peak / (omega_c / 2) - 1) < 0.1      # at half the critical (a 4 s ramp lags it)
    total = float(np.sum(diff ** 2))
    kept = float(eff.loc[0, effect_column("crack")])
    assert 0 < kept < total                            # the 1X the crack also changes is cut
    assert math.isnan(eff.loc[0, effect_column("rub")])


def test_batched_run_ups_equal_single_ones_bit_for_bit():
    recs = [make_record("lab", omega=300.0, unbalance_e=e, transient_s=0.3, crack=c)
            for e, c in ((5e-6, False), (20e-6, True))]
    profs = [linear_ramp(200.0, 300.0, 0.4), linear_ramp(250.0, 150.0, 0.4)]
    batch = simulate_run_ups(recs, profs, fs=4000.0)
    for rec, prof, got in zip(recs, profs, batch):
        one = simulate_run_up(rec, prof, fs=4000.0)
        np.testing.assert_array_equal(one.signals, got.signals)
        np.testing.assert_array_equal(one.omega, got.omega)
        assert one.facts.keys() == got.facts.keys()
        for key, value in one.facts.items():        # NaN == NaN (no rub: no penetration)
            assert value == got.facts[key] or (value != value and got.facts[key] != value)


@pytest.mark.parametrize(("kwargs", "says"), [
    ({"profiles": []}, "one SpeedProfile per record"),
    ({"highest_order": 0}, "highest_order=0 must be a positive number"),
    ({"profiles": [linear_ramp(200.0, 300.0, 0.4), linear_ramp(200.0, 300.0, 0.5)]},
     "same duration_s"),
])
def test_batched_run_ups_check_arguments(kwargs, says):
    recs = [make_record("lab", omega=300.0)] * 2
    args = {"profiles": [linear_ramp(200.0, 300.0, 0.4)] * 2, **kwargs}
    with pytest.raises(ValueError, match=says):
        simulate_run_ups(recs, args.pop("profiles"), fs=4000.0, **args)


def test_loaded_dataset_reopens_its_transient_config(dataset):
    again = load_dataset(dataset.path)
    assert again.config.transient == dataset.config.transient
    assert again.info["transient"]["ramp_s"] == 0.8


def test_generate_cli_refuses_a_bad_transient_section_in_one_line(tmp_path, capsys):
    from rotorfault.pipelines.cli import main

    cfg = tmp_path / "bad.toml"
    cfg.write_text('presets = ["lab"]\n[transient]\nprofile = "sweep"\n')
    rc = main(["generate", "--out", str(tmp_path / "d"), "--config", str(cfg)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "transient.profile='sweep'" in err[0]
