"""Transient datasets of a described machine: every record a ramp through the machine's
critical, labelled like its steady records, stored with its profile, reproducible."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from rotorfault.features import bode_table
from rotorfault.pipelines.run_config import parse_run_config
from rotorfault.simulate.config_values import ConfigError
from rotorfault.simulate.dataset import generate_dataset, load_dataset
from rotorfault.simulate.machine_file import load_machine
from rotorfault.simulate.machine_sampling import MachineGenerationConfig, first_critical_rpm
from rotorfault.simulate.machine_transient import (
    check_machine_transient,
    machine_ramp,
    prerun_speeds,
)
from rotorfault.simulate.transient_config import TransientConfig

LAB = load_machine(Path(__file__).resolve().parents[2] / "examples" / "lab_rig.toml")
RAMP = TransientConfig(profile="run_up", speed_ratio=(0.3, 1.5), ramp_s=1.5, fs_hz=2000.0)
CFG = MachineGenerationConfig(machine=LAB, name="lab-ramps", seed=4, n_records=16,
                              shard_size=8, fs_hz=5120.0, transient_s=0.3, max_attempts=3,
                              transient=RAMP)


@pytest.fixture(scope="module")
def ramps(tmp_path_factory):
    path = tmp_path_factory.mktemp("machine_ramps") / "ds"
    return generate_dataset(path, CFG, visibility=True)


def test_every_record_runs_the_machines_ramp_and_keeps_its_profile(ramps):
    omega_c = first_critical_rpm(LAB) * 2 * math.pi / 60
    prof = machine_ramp(CFG)
    assert math.isclose(prof.omega_start, 0.3 * omega_c) and math.isclose(prof.omega_end,
                                                                          1.5 * omega_c)
    assert ramps.transient and ramps.fs == 2000.0 and ramps.n_samples == 3000
    meta = ramps.metadata
    assert (meta["transient_profile"] == "run_up").all()
    np.testing.assert_allclose(meta["first_critical_rad_s"], omega_c)
    good = ramps.good
    assert good.size >= 14
    speed = ramps.speed_hz(good)
    np.testing.assert_allclose(speed[:, 0], prof.omega_start / (2 * math.pi), rtol=1e-12)
    np.testing.assert_allclose(speed[:, -1], (prof.omega_start + (prof.omega_end
                               - prof.omega_start) * 2999 / 3000) / (2 * math.pi), rtol=1e-9)
    # the stored signals are the ramp: each healthy-enough record's 1X peaks near a critical
    sig = ramps.signals(good[:4])
    for k in range(4):
        table = bode_table(sig[k, 0], ramps.fs, speed_hz=speed[k], orders=[1])
        peak = 2 * math.pi * table.speed_hz[np.argmax(table.amplitude[:, 0])]
        assert 0.6 * omega_c < peak < 1.4 * omega_c     # its own critical (bearings drawn)


def test_labels_are_the_physics_of_the_ramp(ramps):
    meta = ramps.metadata[ramps.metadata["good"]]
    rub = meta[meta["rub"] == 1]
    assert len(rub) > 0 and (rub["contact_fraction"] > 0).all()
    assert (meta.loc[meta["looseness"] == 1, "liftoff_fraction"] > 0).all()
    # a stator placed from the widest pre-run orbit is touched near the critical, not struck
    assert (ramps.metadata["status"] != "dry_whip").all()
    # twins ran the same ramp: a present crack has an effect energy, an absent one none
    cracked = meta[meta["crack"] == 1]
    assert len(cracked) and cracked["effect_energy_crack"].gt(0).all()
    assert meta.loc[meta["crack"] == 0, "effect_energy_crack"].isna().all()


def test_machine_ramps_are_reproducible_and_the_config_round_trips(ramps, tmp_path):
    again = generate_dataset(tmp_path / "again", dataclasses.replace(CFG, n_records=8))
    a, b = ramps.signals(np.arange(8)), again.signals(np.arange(8))
    assert np.array_equal(a, b, equal_nan=True)
    cfg = load_dataset(ramps.path).config
    assert cfg.transient == RAMP and cfg.fingerprint() == CFG.fingerprint()
    # a steady config's fingerprint does not see the new field
    steady = dataclasses.replace(CFG, transient=None)
    assert "transient" not in steady.to_dict()


def test_prerun_speeds_bracket_the_critical_inside_the_ramp():
    omega_c = first_critical_rpm(LAB) * 2 * math.pi / 60
    speeds = prerun_speeds(CFG)
    np.testing.assert_allclose(speeds, [0.85 * omega_c, omega_c, 1.15 * omega_c, 1.5 * omega_c])
    low = dataclasses.replace(CFG, transient=dataclasses.replace(RAMP, speed_ratio=(0.3, 0.9)))
    assert max(prerun_speeds(low)) == pytest.approx(0.9 * omega_c)


@pytest.mark.parametrize(("transient", "says"), [
    ({"fs_hz": 500.0}, "transient.fs_hz=500 is too low: the 5X line"),
    ({"presets": ["lab"]}, "transient.presets applies to preset runs"),
    ({"ramp_s": -1.0}, "transient.ramp_s=-1.0"),
])
def test_machine_run_config_transient_errors_are_one_line(transient, says):
    raw = {"transient": {"n_records": 8, **transient}}
    with pytest.raises(ConfigError, match=says.replace("(", r"\(").replace("[", r"\[")):
        parse_run_config(raw, machine=LAB)


def test_a_machine_without_a_critical_in_reach_is_refused():
    stiff = dataclasses.replace(LAB, operation=dataclasses.replace(
        LAB.operation, speed_rpm=(100.0, 200.0), max_service_rpm=200.0))
    cfg = dataclasses.replace(CFG, machine=stiff)
    with pytest.raises(ConfigError, match="has none up to 3 times its top service speed"):
        check_machine_transient(cfg)


def test_the_example_run_up_config_describes_machine_ramps():
    from rotorfault.pipelines.run_config import load_run_config

    path = Path(__file__).resolve().parents[2] / "examples" / "configs" / "lab_rig_run_ups.toml"
    cfg = load_run_config(path, machine=LAB)
    assert cfg.transient.transient == RAMP.__class__(profile="run_up", speed_ratio=(0.3, 1.5),
                                                     ramp_s=3.0, fs_hz=2000.0)
    assert (cfg.transient.n_records, cfg.transient_test.n_records) == (384, 192)
    assert cfg.transient.seed != cfg.transient_test.seed
    assert cfg.transient.machine is LAB and cfg.transient_test.n_samples == 6000


def test_a_ramp_below_what_an_oil_film_carries_is_refused():
    import sys

    sys.path.insert(0, str(Path(__file__).parent))
    from test_fe_rotor import _oil_rig

    from rotorfault.simulate.machine_transient import lowest_supported_ratio

    rig = _oil_rig()
    slow = dataclasses.replace(CFG, machine=rig, transient=dataclasses.replace(
        RAMP, speed_ratio=(0.3, 1.2), fs_hz=5000.0))
    lowest = lowest_supported_ratio(slow)
    assert 0.3 < lowest < 1.0                        # a heavy rotor on short journal bearings
    with pytest.raises(ConfigError, match=r"oil films of 'oil rig' hold a journal near its "
                                          r"bearing wall .* below 0\.\d+ times the critical"):
        check_machine_transient(slow)
    check_machine_transient(dataclasses.replace(slow, transient=dataclasses.replace(
        slow.transient, speed_ratio=(1.01 * lowest, 1.2))))
    assert lowest_supported_ratio(CFG) == 0.0        # linear bearings carry at any speed
