"""Dataset generation: determinism, resume, balance, physical labels, storage, noise."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from rotorfault.simulate import dataset as dsmod
from rotorfault.simulate.config import parse_config
from rotorfault.simulate.dataset import DatasetError, generate_dataset, load_dataset, summarize
from rotorfault.simulate.labels import N_CLASSES


def _files(root):
    return sorted(p.relative_to(root) for p in root.rglob("*") if p.is_file())


def _assert_identical(a, b):
    assert _files(a) == _files(b)
    for rel in _files(a):
        if rel.suffix == ".npy":
            assert (a / rel).read_bytes() == (b / rel).read_bytes(), rel
    pd.testing.assert_frame_equal(load_dataset(a).metadata, load_dataset(b).metadata)


@pytest.fixture(scope="module")
def reference(tmp_path_factory, tiny_table_module):
    root = tmp_path_factory.mktemp("ref") / "data"
    generate_dataset(root, parse_config(tiny_table_module))
    return root


def test_same_config_and_seed_give_bit_identical_dataset(reference, tiny_config, tmp_path):
    generate_dataset(tmp_path / "again", tiny_config)
    _assert_identical(reference, tmp_path / "again")


def test_drawing_the_next_shard_ahead_changes_no_bit(reference, tiny_config, tmp_path,
                                                     monkeypatch):
    """The reference was made drawing each next shard's first attempt in a thread; drawn in
    turn, the dataset is the same, and the drawn-ahead scenarios are those of a plain draw."""
    calls = []
    real = dsmod.first_scenarios
    monkeypatch.setattr(dsmod, "first_scenarios",
                        lambda cfg, shard: calls.append(shard) or real(cfg, shard))
    generate_dataset(tmp_path / "ahead", tiny_config)
    assert calls == [0, 1, 2]                         # every shard drawn ahead, in order
    _assert_identical(reference, tmp_path / "ahead")
    monkeypatch.setattr(dsmod, "_draws_ahead", lambda cfg: False)
    generate_dataset(tmp_path / "in_turn", tiny_config)
    _assert_identical(reference, tmp_path / "in_turn")


def test_different_seed_gives_different_signals(reference, tiny_table, tmp_path):
    tiny_table["seed"] = 8
    other = generate_dataset(tmp_path / "other", parse_config(tiny_table))
    ref = load_dataset(reference)
    assert not np.array_equal(ref.signals(ref.good[:1]), other.signals(other.good[:1]))


def test_interrupted_generate_resumes_to_identical_dataset(reference, tiny_config, tmp_path,
                                                           monkeypatch):
    calls = {"n": 0}
    real = dsmod.generate_shard

    def dies_on_second_shard(cfg, shard, **kw):
        calls["n"] += 1
        if calls["n"] == 2:
            raise KeyboardInterrupt
        return real(cfg, shard, **kw)

    monkeypatch.setattr(dsmod, "generate_shard", dies_on_second_shard)
    root = tmp_path / "resumed"
    with pytest.raises(KeyboardInterrupt):
        generate_dataset(root, tiny_config)
    with pytest.raises(DatasetError, match="incomplete"):
        load_dataset(root)
    assert len(list((root / "shards").glob("*.parquet"))) == 1
    (root / "shards" / ".shard-00001.npy.tmp-999").write_bytes(b"half written")
    monkeypatch.setattr(dsmod, "generate_shard", real)
    generate_dataset(root, tiny_config)
    (root / "shards" / ".shard-00001.npy.tmp-999").unlink()
    _assert_identical(reference, root)


def test_resume_recomputes_a_deleted_shard_identically(reference, tiny_config, tmp_path):
    import shutil

    root = tmp_path / "copy"
    shutil.copytree(reference, root)
    (root / "shards" / "shard-00001.parquet").unlink()
    (root / "metadata.parquet").unlink()
    generate_dataset(root, tiny_config)
    _assert_identical(reference, root)


def test_other_config_in_same_directory_is_refused(reference, tiny_table, tmp_path):
    import shutil

    root = tmp_path / "copy"
    shutil.copytree(reference, root)
    tiny_table["seed"] = 99
    with pytest.raises(DatasetError, match="different config"):
        generate_dataset(root, parse_config(tiny_table))


def test_load_dataset_rejects_a_plain_directory(tmp_path):
    with pytest.raises(DatasetError, match="not a rotorfault dataset"):
        load_dataset(tmp_path)


def test_classes_are_balanced_by_target(tmp_path, tiny_table):
    tiny_table.update(n_records=N_CLASSES, shard_size=N_CLASSES, max_attempts=1)
    tiny_table["record"]["duration_s"] = 0.05
    ds = generate_dataset(tmp_path / "bal", parse_config(tiny_table))
    counts = ds.metadata["target_class_id"].value_counts()
    assert len(counts) == N_CLASSES and set(counts) == {1}


def test_labels_are_set_only_when_physically_active(reference):
    meta = load_dataset(reference).metadata
    good = meta[meta["good"]]
    assert (good.loc[good["rub"] == 1, "contact_fraction"] > 0).all()
    assert (good.loc[good["looseness"] == 1, "liftoff_fraction"] > 0).all()
    relab = good[good["relabelled"] != ""]
    for _, row in relab.iterrows():
        for name in row["relabelled"].split(","):
            assert row[name] == 0
    # every label column agrees with the class id
    bits = sum(meta[n].astype(int) * 2**k for k, n in enumerate(
        ["unbalance", "crack", "rub", "looseness", "fluid"]))
    assert (bits == meta["class_id"]).all()


def test_metadata_stores_parameters_seed_status_and_derived_facts(reference):
    meta = load_dataset(reference).metadata
    for col in ("record_seed", "dataset_seed", "status", "motion", "contact_fraction",
                "liftoff_fraction", "omega", "m2", "k0", "unbalance_e", "crack_depth",
                "rub_clearance", "loose_gap", "fluid_added_mass_kg", "speed_ratio",
                "first_critical_rpm", "t0_s", "preset"):
        assert col in meta.columns, col
    assert meta["motion"].isin(["P1", "P2", "P3", "P4", "P5", "P6", "P7", "P8",
                                "quasi-periodic", "unknown"]).all()
    assert meta["record_seed"].nunique() == len(meta)


def test_unbalance_label_follows_balance_grade(reference):
    meta = load_dataset(reference).metadata
    cfg = load_dataset(reference).config
    assert (meta.loc[meta["unbalance"] == 1, "unbalance_grade_mm_s"]
            >= cfg.unbalance_fault_grade.low * (1 - 1e-9)).all()
    assert (meta.loc[meta["unbalance"] == 0, "unbalance_grade_mm_s"]
            <= cfg.unbalance_healthy_grade.high * (1 + 1e-9)).all()


def test_signals_are_memory_mapped_float32_shards(reference):
    ds = load_dataset(reference)
    shard = ds._shard(0)
    assert isinstance(shard, np.memmap) and shard.dtype == np.float32
    rid = int(ds.good[0])
    row = ds.metadata.iloc[rid]
    np.testing.assert_array_equal(ds.signals(rid)[0], shard[int(row["row"])])
    batches = list(ds.iter_batches(4))
    assert sum(len(ids) for ids, _ in batches) == len(ds.good)
    assert all(sig.shape[1:] == (5, ds.n_samples) for _, sig in batches)


def test_noise_is_reproducible_and_at_the_requested_snr(reference):
    ds = load_dataset(reference)
    rid = int(ds.good[0])
    clean = ds.signals(rid)[0]
    a = ds.signals(rid, snr_db=10.0)[0]
    b = ds.signals(rid, snr_db=10.0)[0]
    c = ds.signals(rid, snr_db=20.0)[0]
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    for ch in range(4):
        noise = a[ch] - clean[ch]
        snr = 10 * np.log10(clean[ch].var() / noise.var())
        assert abs(snr - 10.0) < 0.6
    np.testing.assert_array_equal(ds.signals(rid)[0], clean)  # storage stays clean


def test_flagged_records_are_never_served_as_good_data(tmp_path, tiny_table):
    tiny_table.update(n_records=3, shard_size=3, max_attempts=1)
    tiny_table["overrides"]["divergence_limit"] = 1e-6  # every disk exceeds 1 um: diverged
    ds = generate_dataset(tmp_path / "bad", parse_config(tiny_table))
    assert (ds.metadata["status"] == "diverged").all()
    assert ds.good.size == 0
    assert np.isnan(ds._shard(0)).all()
    with pytest.raises(ValueError, match="flagged"):
        ds.signals(0)
    assert summarize(ds.metadata)["flagged"].sum() == 3


def test_keyphasor_pulses_once_per_revolution(reference):
    ds = load_dataset(reference)
    rid = int(ds.good[0])
    kp = ds.keyphasor(rid)
    rises = np.flatnonzero(np.diff(kp) > 0.5)
    row = ds.metadata.iloc[rid]
    revs = row["speed_hz"] * ds.n_samples / ds.fs
    assert abs(len(rises) - revs) <= 1.0


def test_records_lie_in_the_band_they_were_drawn_for_and_the_design_reloads(reference):
    ds = load_dataset(reference)
    meta = ds.metadata
    assert set(meta["target_band"]) == {"below", "near"}          # ratio 0.6-1.2
    assert (meta["speed_band"] == meta["target_band"]).all()
    assert ((meta["speed_ratio"] >= 0.8) == (meta["target_band"] == "near")).all()
    assert ds.config.fingerprint() == ds.info["fingerprint"]
    assert ds.config.speed_rule("lab").bands == ("below", "near")


def test_inactive_summary_reports_cleared_targets_per_preset_and_band():
    from rotorfault.simulate.dataset import inactive_summary

    meta = pd.DataFrame({
        "preset": ["lab"] * 5 + ["seed001"] * 2,
        "target_band": ["below", "below", "below", "near", "near", "above", "above"],
        "target_class_id": [8, 9, 0, 8, 12, 8, 8],       # 8: looseness, 9: + unbalance
        "good": [True, True, True, True, True, True, False],
        "relabelled": ["looseness", "", "", "", "rub", "", ""]})
    table = inactive_summary(meta)
    assert table[["preset", "band"]].values.tolist() == [["lab", "below"], ["lab", "near"],
                                                          ["seed001", "above"]]
    below, near, above = (table.iloc[k] for k in range(3))
    assert below["looseness targets"] == 2 and below["looseness inactive"] == 0.5
    assert below["unbalance targets"] == 1 and below["unbalance inactive"] == 0.0
    assert near["looseness inactive"] == 0.0 and near["rub inactive"] == 1.0
    assert np.isnan(near["crack inactive"])
    assert above["records"] == 2 and above["good"] == 1 and above["looseness targets"] == 1


def test_inactive_summary_of_a_generated_dataset_matches_its_relabelled_column(reference):
    from rotorfault.simulate.dataset import inactive_summary

    meta = load_dataset(reference).metadata
    table = inactive_summary(meta)
    assert table["records"].sum() == len(meta)
    for fault in ("rub", "looseness"):
        cleared = (meta["good"] & meta["relabelled"].str.contains(fault)).sum()
        assert round((table[f"{fault} inactive"].fillna(0)
                      * table[f"{fault} targets"]).sum()) == cleared


def test_fault_activity_needs_a_datasets_metadata():
    import pandas as pd

    from rotorfault.simulate.dataset import fault_activity

    with pytest.raises(ValueError, match="lacks relabelled"):
        fault_activity(pd.DataFrame({"good": [True], "rub": [1]}))
