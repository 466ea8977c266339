"""Labelled machine records: ISO unbalance labels, balanced combinations, orbit-cut stators
placed from a rub-free pre-run, inactive faults relabelled, records reproducible."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from rotorfault.simulate.machine_file import load_machine
from rotorfault.simulate.machine_reduction import count_modes
from rotorfault.simulate.machine_sampling import (
    MachineGenerationConfig,
    generate_machine_shard,
    place_stators,
    sample_machine_scenario,
    target_labels,
)

LAB = load_machine(Path(__file__).resolve().parents[2] / "examples" / "lab_rig.toml")
CFG = MachineGenerationConfig(machine=LAB, n_records=8, shard_size=8, duration_s=0.2,
                              transient_s=0.2, max_attempts=2)


def _drawn_last(drawing: MachineGenerationConfig, plain: MachineGenerationConfig, field: str,
                crack_free: object) -> list:
    """``field`` of the cracked records among the first 64 scenarios of ``drawing``, checking
    that every record is otherwise ``plain``'s (so the draw shifted none of the others: it
    comes after them) and that the crack-free records hold ``crack_free``."""
    drawn = []
    for rid in range(64):
        a, b = sample_machine_scenario(drawing, rid), sample_machine_scenario(plain, rid)
        assert dataclasses.replace(a.record, **{field: getattr(b.record, field)}) == b.record
        if a.labels["crack"]:
            drawn.append(getattr(a.record, field))
        else:
            assert getattr(a.record, field) == crack_free
    return drawn


def test_labels_are_the_machines_fault_tables_and_balanced_in_blocks():
    assert CFG.labels == ("unbalance", "crack", "rub", "looseness", "fluid")
    combos = {tuple(target_labels(CFG, i).values()) for i in range(32)}
    assert len(combos) == 32                                  # each combination once per block
    no_faults = dataclasses.replace(LAB, faults=dataclasses.replace(LAB.faults, rub=None,
                                                                    looseness=None, fluid=None))
    assert MachineGenerationConfig(machine=no_faults).labels == ("unbalance", "crack")


def test_unbalance_label_follows_iso_21940_on_the_total_unbalance():
    u_per = LAB.permissible_unbalance()
    for rid in range(64):
        s = sample_machine_scenario(CFG, rid)
        total = sum(s.record.unbalance)
        assert (total > u_per) == bool(s.labels["unbalance"])
        assert total == pytest.approx(s.info["unbalance_ratio"] * u_per, rel=1e-12)
        lo, hi = LAB.operation.speed_rpm
        assert lo <= s.record.omega * 60 / (2 * math.pi) <= hi
        if s.labels["crack"]:
            assert 0.1 <= s.record.crack_depth <= 0.4
        else:
            assert s.record.crack_depth == 0.0


def test_orbit_cut_stator_cuts_the_stated_fraction_of_the_free_orbit():
    rid = next(i for i in range(64) if target_labels(CFG, i)["rub"]
               and not target_labels(CFG, i)["looseness"])
    scen = sample_machine_scenario(CFG, rid)
    place_stators(CFG, [scen], count_modes(LAB))
    r_max, r_min = scen.info["rub_free_r_max_m"], scen.info["rub_free_r_min_m"]
    cut = scen.info["rub_orbit_cut"]
    assert 0.1 <= cut <= 0.5 and r_max > r_min > 0            # sag: a one-sided contact
    assert scen.record.rub_clearance == pytest.approx(r_max - cut * (r_max - r_min))


def test_shard_relabels_inactive_faults_and_is_reproducible():
    sig, meta = generate_machine_shard(CFG, 0)
    assert meta["good"].sum() >= 6 and np.all(np.isnan(sig[~meta["good"].to_numpy()]))
    assert sig.shape == (8, 2, 2000) and sig.dtype == np.float32
    for _, row in meta[meta["good"]].iterrows():
        if row["rub"]:
            assert row["contact_fraction"] > 0
        if "rub" in row["relabelled"].split(","):
            assert row["rub"] == 0
        if row["looseness"]:
            assert row["liftoff_fraction"] > 0
    again, meta2 = generate_machine_shard(CFG, 0)
    np.testing.assert_array_equal(sig, again)
    assert meta["class_id"].tolist() == meta2["class_id"].tolist()
    cracked = meta["crack_depth"].to_numpy() > 0
    assert cracked.any() and (~cracked).any()
    assert set(meta.loc[cracked, "crack_coupling"]) == {"full"}     # CFG's: the law alone
    assert set(meta.loc[~cracked, "crack_coupling"]) == {""}


def test_machine_twins_measure_the_faults_effect():
    from rotorfault.simulate.fe_linear import critical_speeds
    from rotorfault.simulate.fe_rotor import build_fe_rotor
    from rotorfault.simulate.machine_records import simulate_machine_records
    from rotorfault.simulate.machine_reduction import MachineRecord
    from rotorfault.simulate.machine_visibility import machine_fault_effects

    w = 0.5 * critical_speeds(build_fe_rotor(LAB), 600.0, n_modes=2)[0].speed
    base = dict(omega=w, unbalance=(3e-6,), unbalance_phase=(0.0,))
    recs = [MachineRecord(**base, crack_depth=0.3, crack_position=0.16),
            MachineRecord(**base, crack_depth=0.1, crack_position=0.16),
            MachineRecord(**base, rub_clearance=1e-3, rub_stiffness=2e6)]     # never touched
    labels = [{"crack": 1}, {"crack": 1}, {"rub": 1}]
    n = count_modes(LAB)
    res = simulate_machine_records(LAB, recs, duration_s=0.3, transient_s=0.3, n_modes=n)
    facts = res.facts                   # each twin settles as long as its record did
    eff = machine_fault_effects(LAB, recs, labels, facts, res.signals, fs=res.fs,
                                duration_s=0.3, n_modes=n)
    deep, shallow = eff.loc[0, "effect_energy_crack"], eff.loc[1, "effect_energy_crack"]
    assert deep > 10 * shallow > 0                      # a deeper crack shows more
    # periodic breathing: its effect is lines locked to the shaft (2X, 3X, ...)
    assert 0.9 * deep <= eff.loc[0, "effect_locked_crack"] <= deep * (1 + 1e-9)
    assert eff.loc[2, "effect_energy_rub"] == 0.0       # the stator is never touched
    assert np.isnan(eff.loc[0, "effect_energy_rub"]) and eff.loc[0, "signal_power_disk_x"] > 0


def test_a_list_of_breathing_laws_is_drawn_per_cracked_record_after_every_other_draw():
    from rotorfault.simulate.config_values import ConfigError
    from rotorfault.simulate.machine_config import parse_machine_generation

    both = parse_machine_generation({"crack": {"model": ["cosine", "switching"]}}, LAB)
    one = parse_machine_generation({"crack": {"model": "switching"}}, LAB)
    assert both.crack_model == ("cosine", "switching") and one.crack_model == "switching"
    assert parse_machine_generation({"crack": {"model": ["switching"]}}, LAB).crack_model == (
        "switching")
    assert one.fingerprint() != both.fingerprint()
    from rotorfault.simulate.dataset_store import _machine_config_from_dict

    assert _machine_config_from_dict(both.to_dict()) == both       # as dataset.json keeps it
    # the law is the record's last draw: everything else is what a single law draws
    drawn = _drawn_last(both, one, "crack_model", "cosine")
    assert 0.3 < drawn.count("switching") / len(drawn) < 0.7 and len(drawn) == 32
    for bad in (["cosine", "cosine"], [], ["cosine", "hinge"], 3):
        with pytest.raises(ConfigError, match="generate.crack.model"):
            parse_machine_generation({"crack": {"model": bad}}, LAB)


def test_a_crack_loss_factor_is_drawn_after_the_others_and_weakens_its_2x():
    from rotorfault.features.spectrum import order_lines
    from rotorfault.simulate.config_values import ConfigError
    from rotorfault.simulate.dataset_store import _machine_config_from_dict
    from rotorfault.simulate.machine_config import parse_machine_generation
    from rotorfault.simulate.machine_records import simulate_machine_records
    from rotorfault.simulate.machine_reduction import MachineRecord

    nominal = parse_machine_generation({}, LAB)
    wide = parse_machine_generation({"crack": {"loss_factor": [0.1, 1.0]}}, LAB)
    assert wide.crack_loss == (0.1, 1.0) and nominal.crack_loss == (1.0, 1.0)
    assert "crack_loss" not in nominal.to_dict()            # fingerprints of before kept
    assert wide.fingerprint() != nominal.fingerprint()
    assert _machine_config_from_dict(wide.to_dict()) == wide
    drawn = _drawn_last(wide, nominal, "crack_loss_scale", 1.0)
    assert len(drawn) == 32 and 0.1 <= min(drawn) and max(drawn) <= 1.0
    assert 0.2 < np.mean(np.log(drawn) < math.log(math.sqrt(0.1))) < 0.8   # log-uniform
    fixed = parse_machine_generation({"crack": {"loss_factor": [0.5, 0.5]}}, LAB)
    for rid in range(8):                      # a single factor is applied, and draws nothing
        a, b = sample_machine_scenario(fixed, rid), sample_machine_scenario(nominal, rid)
        assert a.record.crack_loss_scale == (0.5 if a.labels["crack"] else 1.0)
        assert dataclasses.replace(a.record, crack_loss_scale=1.0) == b.record
    for bad in ([0.5, 1.5], [0.0, 1.0], [1.0, 0.5], 0.5):
        with pytest.raises(ConfigError, match="generate.crack.loss_factor"):
            parse_machine_generation({"crack": {"loss_factor": bad}}, LAB)
    # physics: the 2X the crack adds (near half the first critical) falls with the loss it is
    # given, and factor 1 is the straight-front crack itself
    base = dict(omega=1700 * math.pi / 30, unbalance=(1e-5,), unbalance_phase=(0.0,),
                crack_depth=0.4, crack_position=0.3, crack_model="cosine",
                crack_reference="weight")
    recs = [MachineRecord(**base), MachineRecord(**base, crack_loss_scale=1.0),
            MachineRecord(**base, crack_loss_scale=0.25),
            MachineRecord(**dict(base, crack_depth=0.0))]
    sig = np.asarray(simulate_machine_records(LAB, recs, fs=2000.0, duration_s=1.0,
                                              transient_s=1.0).signals)[:, :2]
    assert np.array_equal(sig[0], sig[1])
    two_x = [float(np.hypot(*order_lines(s, 2000.0, recs[0].omega / (2 * math.pi),
                                         [2])[0][:, 0])) for s in sig]
    assert two_x[3] < 0.05 * two_x[0]                       # linear rotor: no 2X uncracked
    assert 0.15 * two_x[0] < two_x[2] < 0.35 * two_x[0]     # about proportional: 0.25
    with pytest.raises(ValueError, match="crack_loss_scale"):
        simulate_machine_records(LAB, [MachineRecord(**base, crack_loss_scale=0.0)],
                                 fs=2000.0, duration_s=0.1)


def _whirl_2x(sig: np.ndarray, fs: float, omega: float) -> tuple[float, float]:
    """Forward and backward amplitudes of the 2X line of an x/y pair over whole revolutions."""
    t = np.arange(sig.shape[-1]) / fs
    keep = t < math.floor(t[-1] * omega / (2 * math.pi)) * 2 * math.pi / omega
    z = (sig[0] + 1j * sig[1])[keep]
    return (abs(np.mean(z * np.exp(-2j * omega * t[keep]))),
            abs(np.mean(z * np.exp(2j * omega * t[keep]))))


def test_a_crack_coupling_list_is_drawn_last_and_the_diagonal_crack_whirls_planar():
    from rotorfault.simulate.config_values import ConfigError
    from rotorfault.simulate.dataset_store import _machine_config_from_dict
    from rotorfault.simulate.machine_config import parse_machine_generation
    from rotorfault.simulate.machine_records import simulate_machine_records
    from rotorfault.simulate.machine_reduction import MachineRecord

    nominal = parse_machine_generation({"crack": {"loss_factor": [0.3, 1.0]}}, LAB)
    both = parse_machine_generation({"crack": {"loss_factor": [0.3, 1.0],
                                               "coupling": ["full", "diagonal"]}}, LAB)
    assert nominal.crack_coupling == "full" and both.crack_coupling == ("full", "diagonal")
    assert "crack_coupling" not in nominal.to_dict()        # fingerprints of before kept
    assert both.fingerprint() != nominal.fingerprint()
    assert _machine_config_from_dict(both.to_dict()) == both
    drawn = _drawn_last(both, nominal, "crack_coupling", "full")   # after the loss too
    from rotorfault.pipelines.run_config import load_run_config

    builtin = load_run_config(None, machine=LAB).generation      # the built-in machine config
    assert builtin.crack_coupling == ("full", "diagonal")
    assert 8 < drawn.count("diagonal") < 24 and len(drawn) == 32
    fixed = parse_machine_generation({"crack": {"coupling": "diagonal"}}, LAB)
    assert sample_machine_scenario(fixed, 1).record.crack_coupling == "diagonal"
    for bad in ("none", ["full", "full"], [], 1.0):
        with pytest.raises(ConfigError, match="generate.crack.coupling"):
            parse_machine_generation({"crack": {"coupling": bad}}, LAB)
    # physics: away from the 2X resonance the weight makes a full crack's 2X whirl forward
    # (a circle for an isotropic shaft); the diagonal-only crack makes it planar
    base = dict(omega=1200 * math.pi / 30, unbalance=(1e-5,), unbalance_phase=(0.0,),
                crack_depth=0.4, crack_position=0.3, crack_model="cosine",
                crack_reference="weight")
    recs = [MachineRecord(**base), MachineRecord(**base, crack_coupling="diagonal")]
    sig = np.asarray(simulate_machine_records(LAB, recs, fs=2000.0, duration_s=1.0,
                                              transient_s=1.0).signals)[:, :2]
    (fw_full, bw_full), (fw_diag, bw_diag) = (_whirl_2x(s, 2000.0, base["omega"]) for s in sig)
    assert bw_full < 0.2 * fw_full                          # measured 0.07
    assert 0.8 * fw_diag < bw_diag < 1.25 * fw_diag         # measured 0.97
    with pytest.raises(ValueError, match="crack_coupling"):
        simulate_machine_records(LAB, [MachineRecord(**base, crack_coupling="half")],
                                 fs=2000.0, duration_s=0.1)
