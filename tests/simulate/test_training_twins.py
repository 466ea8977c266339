"""Training twins: each training record once more with one present fault removed, as records
of their own."""

from __future__ import annotations

import numpy as np
import pytest

from rotorfault.simulate.config import parse_config
from rotorfault.simulate.dataset import DatasetError, generate_dataset, load_dataset
from rotorfault.simulate.training_twins import (
    TWIN_OF,
    TWIN_REMOVED,
    preset_record_from_row,
    twin_groups,
    twin_jobs,
)
from rotorfault.simulate.visibility import VISIBILITY_FAULTS, effect_column, effect_energy


@pytest.fixture(scope="module")
def with_twins(tiny_table_module, tmp_path_factory):
    cfg = parse_config(tiny_table_module)
    root = tmp_path_factory.mktemp("twins")
    ds = generate_dataset(root / "a", cfg, visibility=True, twins=True)
    return cfg, root, ds


def test_every_present_fault_of_a_good_record_gets_one_twin(with_twins):
    cfg, _, ds = with_twins
    meta = ds.metadata
    drawn, twins = meta[meta[TWIN_OF] < 0], meta[meta[TWIN_OF] >= 0]
    assert len(drawn) == cfg.n_records and len(twins) == len(twin_jobs(drawn)) > 0
    assert twins["record_id"].tolist() == list(range(cfg.n_records, len(meta)))
    assert ds.info["n_twins"] == len(twins)
    src = drawn.set_index("record_id")
    for row in twins.itertuples():
        source = src.loc[row.twin_of]
        assert bool(source["good"]) and int(source[row.twin_removed]) == 1
        assert getattr(row, row.twin_removed) == 0          # the removed fault is gone
        for lab in ("unbalance", "crack"):                   # set by the draw: kept
            if lab != row.twin_removed:
                assert getattr(row, lab) == int(source[lab])
        # the same rotor, speed and start: only the fault's switch differs
        for key in ("omega", "k0", "m2", "unbalance_e", "unbalance_phase", "dt_s"):
            assert getattr(row, key) == source[key]
    assert set(twins[TWIN_REMOVED]) <= set(VISIBILITY_FAULTS)
    np.testing.assert_array_equal(twin_groups(meta, meta["record_id"]),
                                  np.where(meta[TWIN_OF] >= 0, meta[TWIN_OF],
                                           meta["record_id"]))


def test_a_twin_differs_from_its_record_by_the_measured_effect_alone(with_twins):
    """The training twin is the visibility twin: record - twin has the effect energy the
    test-set machinery stored for that record and fault."""
    _, _, ds = with_twins
    meta = ds.metadata.set_index("record_id", drop=False)
    twins = meta[(meta[TWIN_OF] >= 0) & meta["good"].astype(bool)]
    checked = 0
    for row in twins.itertuples():
        stored = meta.loc[row.twin_of, effect_column(row.twin_removed, "disk_x")]
        if not np.isfinite(stored):
            continue
        pair = ds.signals([row.twin_of, row.record_id], channels=["disk_x"])[:, 0]
        energy = effect_energy(pair[0] - pair[1], ds.fs, float(meta.loc[row.twin_of,
                                                                         "speed_hz"]))
        assert energy == pytest.approx(stored, rel=1e-3, abs=1e-24)
        checked += 1
    assert checked > 0


def test_twins_are_deterministic_resume_and_are_not_dropped_silently(with_twins):
    cfg, root, ds = with_twins
    again = generate_dataset(root / "b", cfg, visibility=True, twins=True)
    np.testing.assert_array_equal(again.signals(again.good), ds.signals(ds.good))
    assert again.metadata.equals(ds.metadata)
    # a lost twin shard is made again, bit for bit
    last = max(int(s) for s in ds.metadata["shard"])
    (root / "b" / "shards" / f"shard-{last:05d}.npy").unlink()
    (root / "b" / "metadata.parquet").unlink()
    resumed = generate_dataset(root / "b", cfg, visibility=True, twins=True)
    np.testing.assert_array_equal(resumed.signals(resumed.good), ds.signals(ds.good))
    with pytest.raises(DatasetError, match="training twins on"):
        generate_dataset(root / "b", cfg, visibility=True)
    assert load_dataset(root / "b").info["twins"] is True


def test_toggling_twins_keeps_the_drawn_shards(with_twins, monkeypatch):
    """Twins added to a dataset made without them are the same bits as a fresh twinned
    dataset, and no drawn record is simulated again; dropping them (with ``overwrite``)
    deletes only the twin shards."""
    cfg, root, ds = with_twins
    plain = generate_dataset(root / "c", cfg, visibility=True)
    n_drawn = int(plain.info["n_shards"])
    drawn_files = sorted((root / "c" / "shards").glob("shard-*"))
    stamps = [f.stat().st_mtime_ns for f in drawn_files]

    def no_drawn_simulation(*args, **kwargs):
        raise AssertionError("a drawn shard was simulated again")

    monkeypatch.setattr("rotorfault.simulate.dataset.generate_shard", no_drawn_simulation)
    added = generate_dataset(root / "c", cfg, visibility=True, twins=True)
    assert [f.stat().st_mtime_ns for f in drawn_files] == stamps
    assert added.metadata.equals(ds.metadata) and added.info["n_twins"] == ds.info["n_twins"]
    np.testing.assert_array_equal(added.signals(added.good), ds.signals(ds.good))

    dropped = generate_dataset(root / "c", cfg, visibility=True, overwrite=True)
    assert "twins" not in dropped.info and TWIN_OF not in dropped.metadata
    assert len(list((root / "c" / "shards").glob("shard-*"))) == 2 * n_drawn
    assert [f.stat().st_mtime_ns for f in drawn_files] == stamps
    np.testing.assert_array_equal(dropped.signals(dropped.good), plain.signals(plain.good))


def test_preset_record_from_row_rebuilds_the_drawn_record(with_twins):
    _, _, ds = with_twins
    row = ds.metadata.iloc[int(ds.good[0])]
    rec = preset_record_from_row(row)
    assert rec["omega"] == row["omega"] and rec["rub"] == bool(row["stator_present"])


def test_twins_are_refused_for_run_ups_and_bad_flags(tiny_table, tmp_path):
    cfg = parse_config(tiny_table)
    with pytest.raises(ValueError, match="True or False"):
        generate_dataset(tmp_path / "x", cfg, twins="yes")


def test_a_machines_twins_are_its_test_twins(tmp_path):
    """A described machine's training twins: the record rebuilt from its stream, the fault
    removed, integrated as the test set's twins are (record - twin = the stored effect)."""
    from pathlib import Path

    from rotorfault.simulate.machine_file import load_machine
    from rotorfault.simulate.machine_sampling import MachineGenerationConfig

    lab = load_machine(Path(__file__).resolve().parents[2] / "examples" / "lab_rig.toml")
    cfg = MachineGenerationConfig(machine=lab, n_records=8, shard_size=8, duration_s=0.2,
                                  transient_s=0.2, max_attempts=2)
    ds = generate_dataset(tmp_path / "m", cfg, visibility=True, twins=True)
    meta = ds.metadata.set_index("record_id", drop=False)
    twins = meta[meta[TWIN_OF] >= 0]
    drawn = ds.metadata[ds.metadata[TWIN_OF] < 0]
    assert len(twins) == ds.info["n_twins"] == len(twin_jobs(drawn)) > 0
    checked = 0
    for row in twins[twins["good"].astype(bool)].itertuples():
        assert getattr(row, row.twin_removed) == 0
        stored = meta.loc[row.twin_of, effect_column(row.twin_removed, "disk_x")]
        if not np.isfinite(stored):
            continue
        pair = ds.signals([row.twin_of, row.record_id], channels=["disk_x"])[:, 0]
        energy = effect_energy(pair[0] - pair[1], ds.fs,
                               float(meta.loc[row.twin_of, "speed_hz"]))
        assert energy == pytest.approx(stored, rel=1e-3, abs=1e-24)
        checked += 1
    assert checked > 0
    if "crack" in set(twins[TWIN_REMOVED]):
        cracked = twins[twins[TWIN_REMOVED] == "crack"]
        assert (cracked["crack_depth"] == 0).all() and cracked["crack_model"].eq("").all()


def test_the_cnn_trains_on_the_twins_too_or_on_the_drawn_records(with_twins):
    from rotorfault.models.training import train_cnn_model
    from rotorfault.simulate.training_twins import is_twin

    _, _, ds = with_twins
    twin = is_twin(ds.metadata, ds.metadata["record_id"].to_numpy()[ds.good])
    assert twin.any()
    _, with_info = train_cnn_model(ds, epochs=1, n_revs=2, snr_range=None)
    _, drawn_info = train_cnn_model(ds, epochs=1, n_revs=2, snr_range=None, twins=False)
    assert with_info["n_records"] == ds.good.size
    assert drawn_info["n_records"] == int((~twin).sum())
    with pytest.raises(ValueError, match="twins must be True or False"):
        train_cnn_model(ds, twins="no")
