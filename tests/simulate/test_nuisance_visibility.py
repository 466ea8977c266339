"""Nuisance-searched visibility: the search finds what it should, never exceeds the twin's d',
and measures the physics (a linear rotor cannot mimic a crack; a stator nearly can)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from rotorfault.simulate.dataset import generate_dataset
from rotorfault.simulate.fe_linear import critical_speeds
from rotorfault.simulate.fe_rotor import build_fe_rotor
from rotorfault.simulate.machine_file import load_machine
from rotorfault.simulate.machine_records import simulate_machine_records
from rotorfault.simulate.machine_reduction import MachineRecord, count_modes
from rotorfault.simulate.machine_sampling import MachineGenerationConfig
from rotorfault.simulate.machine_visibility import machine_twin
from rotorfault.simulate.nuisance_visibility import (
    Nuisance,
    machine_candidate,
    machine_nuisances,
    nuisance_dprime,
    search_nuisance,
)
from rotorfault.simulate.visibility import effect_energy, fault_dprime

LAB = load_machine(Path(__file__).resolve().parents[2] / "examples" / "lab_rig.toml")
CFG = MachineGenerationConfig(machine=LAB, n_records=8, shard_size=8, duration_s=0.25,
                              fs_hz=5120.0, transient_s=0.2, max_attempts=2)
FS, T = 5120.0, 0.25


def test_search_recovers_a_hidden_offset_of_a_smooth_model():
    """A signal whose 2X and 3X depend on two parameters: started off the truth, the search
    finds parameters whose difference is far below the start's."""
    t = np.arange(int(FS * T)) / FS
    f = 20.0

    def model(x):                                   # x: (k, 2) -> (k, 2, n)
        a, p = x[:, :1], x[:, 1:]
        sx = a * np.cos(4 * np.pi * f * t + p) + 0.3 * a**2 * np.cos(6 * np.pi * f * t)
        sy = a * np.sin(4 * np.pi * f * t + p)
        return 1e-6 * np.stack([sx, sy], axis=1)

    truth = np.array([[1.0, 0.3]])
    target = model(truth)[0] + 1e-6 * np.cos(2 * np.pi * f * t)     # plus a 1X: ignored
    nuis = [Nuisance("a", 0.8, 0.5, 1.5), Nuisance("p", 0.0, -1.0, 1.0)]
    noise = np.full(2, 1e-16)
    rng = np.random.default_rng(0)
    d_twin, d_min, x, n_eval = search_nuisance(target, model, nuis, fs=FS, speed_hz=f,
                                               noise_var=noise, generations=25,
                                               population=12, rng=rng)
    assert n_eval == 25 * 12
    assert d_twin > 50 and d_min < 0.05 * d_twin
    np.testing.assert_allclose(x, truth[0], atol=0.02)
    again = search_nuisance(target, model, nuis, fs=FS, speed_hz=f, noise_var=noise,
                            generations=25, population=12, rng=np.random.default_rng(0))
    assert again[1] == d_min                         # seeded: reproducible



def test_screened_starts_find_the_minimum_a_local_search_misses():
    """A signal whose 2X goes with a squared parameter: the twin sits in the mirror valley
    (a = -1.5 for a truth of +1.5), where the 3X keeps a local minimum that one local search
    cannot leave; a screen of the whole box and more starts find the true valley."""
    t = np.arange(int(FS * T)) / FS
    f = 20.0

    def model(x):
        a, b = x[:, :1], x[:, 1:]
        sx = (a**2 * np.cos(4 * np.pi * f * t) + 0.3 * a * np.cos(6 * np.pi * f * t)
              + b * np.cos(8 * np.pi * f * t))
        return 1e-6 * np.stack([sx, b * np.sin(4 * np.pi * f * t)], axis=1)

    target = model(np.array([[1.5, 0.2]]))[0]
    nuis = [Nuisance("a", -1.5, -2.0, 2.0), Nuisance("b", 0.0, -1.0, 1.0)]
    kw = dict(fs=FS, speed_hz=f, noise_var=np.full(2, 1e-16), generations=15, population=8)
    one = search_nuisance(target, model, nuis, rng=np.random.default_rng(0), **kw)
    three = search_nuisance(target, model, nuis, rng=np.random.default_rng(0), starts=3, **kw)
    assert one[0] == three[0]                               # the same twin
    assert one[1] > 0.9 * one[0] and one[2][0] < 0          # stuck in the mirror valley
    assert three[1] < 0.05 * three[0] and three[2][0] > 1.4
    assert three[3] == 3 * 15 * 8 + 2 * 8                   # three searches and the screen
    again = search_nuisance(target, model, nuis, rng=np.random.default_rng(0), starts=3, **kw)
    assert again[1] == three[1]
    for bad in (0, 1.5, True):
        with pytest.raises(ValueError, match="starts"):
            search_nuisance(target, model, nuis, rng=np.random.default_rng(0), starts=bad,
                            **kw)

def _search(record: MachineRecord, labels: dict, generations: int, population: int):
    n = count_modes(LAB)
    res = simulate_machine_records(LAB, [record], fs=FS, duration_s=T, transient_s=0.3,
                                   n_modes=n)
    target, dt = res.signals[0, :2], res.facts[0]["dt_s"]
    kw = dict(fs=FS, duration_s=T, transient_s=res.facts[0]["transient_s"], max_dt=dt,
              settle=False, n_modes=n)
    nuis = machine_nuisances(CFG, record, labels, "crack")

    def simulate(X):
        out = simulate_machine_records(
            LAB, [machine_candidate(record, nuis, x, "crack") for x in X], **kw)
        return out.signals[:, :2]

    twin = simulate_machine_records(LAB, [machine_twin(record, "crack")], **kw).signals[0, :2]
    noise = np.var(target, axis=-1) * 10 ** (-10.0 / 10)        # 10 dB
    direct = math.sqrt(float((effect_energy(twin - target, FS, record.omega / (2 * math.pi))
                              / noise).sum()))
    d_twin, d_min, _, _ = search_nuisance(target, simulate, nuis, fs=FS,
                                          speed_hz=record.omega / (2 * math.pi),
                                          noise_var=noise, generations=generations,
                                          population=population,
                                          rng=np.random.default_rng(1))
    return direct, d_twin, d_min


def test_a_linear_rotor_cannot_mimic_a_crack_but_a_stator_nearly_can():
    w = 1.2 * critical_speeds(build_fe_rotor(LAB), 600.0, n_modes=2)[0].speed
    u_per = LAB.permissible_unbalance()
    base = dict(omega=w, unbalance=(0.5 * u_per,), unbalance_phase=(0.4,), crack_depth=0.35,
                crack_position=0.16, crack_angle=1.0, crack_reference="response")
    labels = {"unbalance": 0, "crack": 1}
    # crack alone: unbalance, bearings and damping change only the mean and 1X of a
    # crack-free (linear) rotor, and both are removed from the difference
    direct, d_twin, d_min = _search(MachineRecord(**base), labels, 3, 8)
    assert d_twin == pytest.approx(direct, rel=1e-6) and d_twin > 3
    assert d_min == pytest.approx(d_twin, rel=1e-6)
    # the same crack in a rubbing rotor: a stator a little nearer makes much of its 2X
    rub = MachineRecord(**base, rub_clearance=0.9 * _free_radius(MachineRecord(**base)),
                        rub_stiffness=2e6, rub_friction=0.1)
    direct, d_twin, d_min = _search(rub, {**labels, "rub": 1}, 8, 12)
    assert d_twin == pytest.approx(direct, rel=1e-6) and d_twin > 10
    assert d_min < 0.5 * d_twin          # measured: 15.0 -> 3.8


def _free_radius(record: MachineRecord) -> float:
    res = simulate_machine_records(LAB, [record], fs=FS, duration_s=T, transient_s=0.3,
                                   outputs="rub")
    return float(np.hypot(res.signals[0, 0], res.signals[0, 1]).max())


@pytest.fixture(scope="module")
def machine_test_set(tmp_path_factory):
    return generate_dataset(tmp_path_factory.mktemp("nv") / "test", CFG, visibility=True)


def test_nuisance_dprime_starts_at_the_twin_and_never_exceeds_it(machine_test_set):
    ds = machine_test_set
    meta = ds.metadata.set_index("record_id", drop=False)
    cracked = meta[meta["good"] & (meta["crack"] == 1)
                   & meta["effect_energy_crack"].notna()].index[:2]
    assert len(cracked) == 2
    out = nuisance_dprime(ds, "crack", cracked, generations=2, population=4)
    contract = fault_dprime(meta.loc[cracked], "crack", 10.0, channels=("disk_x", "disk_y"))
    # the metadata's effect used the float64 record, the search reads the stored float32 one
    np.testing.assert_allclose(out["dprime_twin"], contract, rtol=1e-4)
    assert np.all(out["dprime_nuisance"] <= out["dprime_twin"])
    assert out["n_evaluations"].tolist() == [8, 8]
    assert {"nuisance_unbalance_total", "nuisance_bearing_stiffness_scale"} <= set(out)
    again = nuisance_dprime(ds, "crack", cracked, generations=2, population=4)
    np.testing.assert_array_equal(out["dprime_nuisance"], again["dprime_nuisance"])
    from rotorfault.simulate.locked_visibility import fault_dprime_locked

    locked = nuisance_dprime(ds, "crack", cracked, generations=2, population=4,
                             measure="locked")
    np.testing.assert_allclose(locked["dprime_twin"], fault_dprime_locked(
        meta.loc[cracked], "crack", 10.0, channels=("disk_x", "disk_y")), rtol=1e-3)
    assert np.all(locked["dprime_nuisance"] <= locked["dprime_twin"])
    default = nuisance_dprime(ds, "crack", generations=1, population=1)
    assert sorted(default["record_id"]) == sorted(
        meta[meta["good"] & (meta["crack"] == 1) & meta["effect_energy_crack"].notna()].index)


def test_nuisance_dprime_refuses_what_it_cannot_search(machine_test_set, tmp_path,
                                                       tiny_table):
    ds = machine_test_set
    meta = ds.metadata
    healthy = int(meta[meta["crack"] == 0]["record_id"].iloc[0])
    with pytest.raises(ValueError, match="not good records with a measured crack"):
        nuisance_dprime(ds, "crack", [healthy])
    with pytest.raises(ValueError, match="fault="):
        nuisance_dprime(ds, "bearing")
    with pytest.raises(ValueError, match="snr_db"):
        nuisance_dprime(ds, "crack", snr_db=math.inf)
    with pytest.raises(ValueError, match="generations and population"):
        nuisance_dprime(ds, "crack", generations=0)
    with pytest.raises(ValueError, match="measure="):
        nuisance_dprime(ds, "crack", measure="orbit")
    from rotorfault.simulate.config import parse_config

    plain = generate_dataset(tmp_path / "p", parse_config({**tiny_table, "n_records": 2}))
    with pytest.raises(ValueError, match="has no twins"):
        nuisance_dprime(plain, "crack")


def test_presets_records_are_searched_from_their_metadata(tmp_path, tiny_table):
    """A presets test set: each record is rebuilt from its metadata row, so its twin's d' is
    the metadata's (the tiny config's records are too short to settle, so the physics of
    the search is checked on the machine above)."""
    from rotorfault.simulate.config import parse_config

    ds = generate_dataset(tmp_path / "p", parse_config({**tiny_table, "n_records": 16}),
                          visibility=True)
    meta = ds.metadata.set_index("record_id", drop=False)
    cracked = meta[meta["good"] & (meta["crack"] == 1) & meta["effect_energy_crack"].notna()]
    ids = list(cracked.index[:3])
    assert len(ids) == 3 and cracked.loc[ids, "stator_present"].any()
    out = nuisance_dprime(ds, "crack", ids, generations=3, population=6)
    contract = fault_dprime(meta.loc[ids], "crack", 10.0)
    np.testing.assert_allclose(out["dprime_twin"], contract, rtol=1e-4)
    assert np.all(out["dprime_nuisance"] <= out["dprime_twin"])
    assert {"nuisance_unbalance_e", "nuisance_unbalance_phase", "nuisance_rub_clearance"
            } <= set(out)
    journal = nuisance_dprime(ds, "crack", ids[:1], generations=1, population=2,
                              probe="journal")
    np.testing.assert_allclose(journal["dprime_twin"], fault_dprime(
        meta.loc[ids[:1]], "crack", 10.0, channels=("journal_x", "journal_y")), rtol=1e-4)
    both = nuisance_dprime(ds, "crack", ids[:1], generations=2, population=3,
                           probe="disk+journal")        # a model of two planes at once
    np.testing.assert_allclose(both["dprime_twin"], fault_dprime(
        meta.loc[ids[:1]], "crack", 10.0, channels=("disk_x", "disk_y", "journal_x",
                                                    "journal_y")), rtol=1e-4)
    assert both["dprime_twin"].iloc[0] > journal["dprime_twin"].iloc[0]
    assert both["dprime_nuisance"].iloc[0] <= both["dprime_twin"].iloc[0]
    with pytest.raises(ValueError, match="unknown probe 'shaft'"):
        nuisance_dprime(ds, "crack", ids[:1], generations=1, population=2, probe="shaft")
    for bad in ("disk+disk", "disk+journal+disk", "disk+shaft", ""):
        with pytest.raises(ValueError, match="probe"):
            nuisance_dprime(ds, "crack", ids[:1], generations=1, population=2, probe=bad)


def test_other_faults_searched_adds_structures_and_keeps_the_records_own(tmp_path, tiny_table):
    """other_faults="searched": the record's own structure gives exactly the default search,
    every other combination of rub and looseness is searched too, and the nearest d' is the
    smallest of them; a structure that adds a stator places it as the sampler does."""
    from rotorfault.simulate.config import parse_config
    from rotorfault.simulate.nuisance_structures import preset_structure, preset_structures
    from rotorfault.simulate.nuisance_visibility import preset_nuisances
    from rotorfault.simulate.sampling import _free_orbit
    from rotorfault.simulate.training_twins import preset_record_from_row

    cfg = parse_config({**tiny_table, "n_records": 16})
    ds = generate_dataset(tmp_path / "p", cfg, visibility=True)
    meta = ds.metadata.set_index("record_id", drop=False)
    cracked = meta[meta["good"] & (meta["crack"] == 1) & meta["effect_energy_crack"].notna()
                   & ~meta["stator_present"].astype(bool)]
    rid = int(cracked.index[0])
    kw = dict(generations=2, population=3)
    kept = nuisance_dprime(ds, "crack", [rid], **kw)
    both = nuisance_dprime(ds, "crack", [rid], other_faults="searched", **kw)
    loose = int(bool(meta.loc[rid, "housing_free"]))
    tags = [c for c in both if c.startswith("dprime_as_")]
    assert len(tags) == 4
    assert both[f"dprime_as_looseness{loose}_rub0"].iloc[0] == kept["dprime_nuisance"].iloc[0]
    assert both["dprime_twin"].iloc[0] == kept["dprime_twin"].iloc[0]
    assert both["dprime_nuisance"].iloc[0] == min(both[t].iloc[0] for t in tags)
    assert both["n_evaluations"].iloc[0] == 4 * kept["n_evaluations"].iloc[0]
    record = preset_record_from_row(meta.loc[rid])
    labels = {n: int(meta.loc[rid, n]) for n in ("unbalance", "crack", "rub", "looseness")}
    own = preset_nuisances(cfg, record, labels, "crack")
    switches = {"rub": 1, "looseness": loose}
    assert preset_structures(record, "crack")[0] == {"rub": 0, "looseness": loose}
    nuis, candidate, added = preset_structure(cfg, record, own, "crack", switches)
    assert added == ["rub_clearance_ratio", "rub_stiffness", "rub_friction"]
    x = np.array([n.value for n in nuis])
    x[[n.name for n in nuis].index("rub_clearance_ratio")] = 0.5
    rec = candidate(x)
    r_static, r_free = _free_orbit(rec)
    assert rec["rub"] and rec["crack_depth"] == 0.0
    assert rec["rub_clearance"] == pytest.approx(r_static + 0.5 * (r_free - r_static))
    with pytest.raises(ValueError, match="other_faults"):
        nuisance_dprime(ds, "crack", [rid], other_faults="all", **kw)


def test_a_drawn_crack_loss_factor_is_unknown_to_an_observer_of_another_fault():
    import dataclasses

    rec = MachineRecord(omega=300.0, unbalance=(1e-5,), unbalance_phase=(0.0,),
                        crack_depth=0.3, crack_position=0.16, crack_loss_scale=0.4,
                        rub_clearance=1e-4)
    labels = {"unbalance": 0, "crack": 1, "rub": 1}
    names = [n.name for n in machine_nuisances(CFG, rec, labels, "rub")]
    assert "crack_depth" in names and "crack_loss_scale" not in names   # nominal: fixed
    wide = dataclasses.replace(CFG, crack_loss=(0.1, 1.0))
    nuis = machine_nuisances(wide, rec, labels, "rub")
    (loss,) = [n for n in nuis if n.name == "crack_loss_scale"]
    assert loss.log and loss.value == pytest.approx(math.log(0.4))
    assert (loss.low, loss.high) == pytest.approx((math.log(0.1), 0.0))
    # the search moves it within its range, and the candidate is a valid record
    x = np.array([n.value for n in nuis])
    x[nuis.index(loss)] = loss.high
    assert machine_candidate(rec, nuis, x, "rub").crack_loss_scale == 1.0
    assert "crack_loss_scale" not in [n.name for n in machine_nuisances(wide, rec, labels,
                                                                        "crack")]
