"""The harmonic share: how much of a record's own content outside its mean and 1X a fault
makes (masking by the lines the healthy rotor makes anyway)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from rotorfault.simulate.harmonic_share import (
    dataset_residual_energy,
    fault_share,
    residual_energy,
)
from rotorfault.simulate.presets import get_preset
from rotorfault.simulate.records import CHANNELS, make_record, simulate_records
from rotorfault.simulate.visibility import effect_column, fault_effects, twin_record

FS = 5000.0
DISK = ("disk_x", "disk_y")
IDX = [CHANNELS.index(c) for c in DISK]


def test_residual_energy_keeps_only_what_is_not_mean_or_1x():
    t = np.arange(2000) / FS
    f = 23.7                                     # not a whole number of revolutions
    x = 4e-6 + 3e-6 * np.cos(2 * np.pi * f * t + 0.3) + 1e-6 * np.cos(4 * np.pi * f * t)
    y = -1e-6 + 2e-6 * np.sin(2 * np.pi * f * t)
    e = residual_energy(np.stack([x, y])[None], FS, [f])
    assert e.shape == (1, 2)
    # a 2X line of amplitude a over n samples: n a^2 / 2 (to the leakage of 47.4 revolutions)
    assert e[0, 0] == pytest.approx(2000 * 1e-12 / 2, rel=5e-3)
    assert e[0, 1] < 1e-9 * e[0, 0]


def test_share_is_the_root_of_the_summed_energies_and_nan_where_absent():
    meta = pd.DataFrame({effect_column("rub", "disk_x"): [1.0, 0.0, np.nan, 2.0],
                         effect_column("rub", "disk_y"): [3.0, 0.0, np.nan, 0.0]})
    share = fault_share(meta, "rub", [[8.0, 8.0], [1.0, 1.0], [1.0, 1.0], [0.0, 0.0]],
                        channels=DISK)
    assert share[0] == pytest.approx(0.5)
    assert share[1] == 0.0 and np.isnan(share[2]) and share[3] == np.inf


@pytest.mark.parametrize("call, message", [
    (lambda: fault_share(pd.DataFrame({"x": [1.0]}), "crack", [[1.0, 1.0]], channels=DISK),
     "visibility=True"),
    (lambda: fault_share(pd.DataFrame({effect_column("crack", c): [1.0] for c in DISK}),
                         "crack", [[1.0]], channels=DISK), r"shape \(1, 2\)"),
    (lambda: fault_share(pd.DataFrame({effect_column("crack", c): [1.0] for c in DISK}),
                         "crack", [[1.0, -1.0]], channels=DISK), ">= 0"),
    (lambda: fault_share(pd.DataFrame(), "unbalance", np.zeros((0, 2)), channels=DISK),
     "fault"),
    (lambda: residual_energy(np.zeros((2, 100)), FS, [10.0, 10.0]), "n_records, n_channels"),
    (lambda: residual_energy(np.zeros((2, 1, 100)), FS, [10.0]), r"shape \(2,\)"),
])
def test_bad_input_is_a_clear_value_error(call, message):
    with pytest.raises(ValueError, match=message):
        call()


@pytest.fixture(scope="module")
def cracked():
    """A crack on the lab rotor (linear bearings: no harmonics of its own) and on seed 001's
    oil-film rotor, each at a speed where the crack's 2X shows."""
    lab = make_record("lab", omega=0.5 * get_preset("lab").first_critical_speed,
                      unbalance_e=5e-6, crack=True, crack_depth=0.3)
    film = make_record("seed001", omega=900.0, unbalance_e=1e-5, crack=True, crack_depth=0.4)
    recs = [lab, film]
    labels = [{"crack": 1, "rub": 0, "looseness": 0}] * 2
    res = simulate_records(recs + [twin_record(r, "crack") for r in recs], fs=FS,
                           duration_s=0.4)
    assert [f["status"] for f in res.facts] == ["ok"] * 4
    eff = fault_effects(recs, labels, res.facts[:2], res.signals[:2], fs=FS, duration_s=0.4)
    speed = [r["omega"] / (2 * np.pi) for r in recs]
    own = residual_energy(res.signals[:2][:, IDX], FS, speed)
    twins = residual_energy(res.signals[2:][:, IDX], FS, speed)
    return eff, own, twins


def test_a_crack_on_linear_bearings_makes_all_of_its_records_harmonics(cracked):
    eff, own, twins = cracked
    share = fault_share(eff, "crack", own, channels=DISK)
    assert share[0] == pytest.approx(1.0, abs=0.01)
    assert twins[0].sum() < 1e-4 * own[0].sum()      # the healthy linear rotor: none


def test_an_oil_film_masks_part_of_a_cracks_2x_with_its_own(cracked):
    eff, own, twins = cracked
    share = fault_share(eff, "crack", own, channels=DISK)
    assert 0.0 < share[1] < 0.6
    assert twins[1].sum() > 0.3 * own[1].sum()        # the healthy film makes lines too


def test_dataset_residual_energy_reads_the_clean_stored_records(tiny_table, tmp_path):
    from rotorfault.simulate.config import parse_config
    from rotorfault.simulate.dataset import generate_dataset

    ds = generate_dataset(tmp_path / "d", parse_config(tiny_table))
    ids = ds.good[:3]
    e = dataset_residual_energy(ds, ids, DISK, batch_size=2)
    speed = ds.metadata.set_index("record_id").loc[ids, "speed_hz"].to_numpy()
    np.testing.assert_allclose(e, residual_energy(ds.signals(ids, channels=list(DISK)),
                                                  ds.fs, speed))
    with pytest.raises(ValueError, match="batch_size"):
        dataset_residual_energy(ds, ids, DISK, batch_size=0)
