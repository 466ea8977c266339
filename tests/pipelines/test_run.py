"""`rotorfault run`: the whole pipeline on a tiny config, its cache, its outputs, its errors."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from rotorfault.models.persistence import read_card
from rotorfault.models.visibility import blind_bin_check
from rotorfault.pipelines.cli import main
from rotorfault.pipelines.report import SECTION_IDS
from rotorfault.pipelines.run import run_pipeline, summary_table
from rotorfault.pipelines.run_config import (
    builtin_run_config_path,
    load_run_config,
    parse_run_config,
)
from rotorfault.simulate.config import ConfigError
from rotorfault.simulate.dataset import load_dataset
from rotorfault.simulate.records import CHANNELS, make_record, simulate_records
from rotorfault.simulate.visibility import (
    effect_column,
    effect_energy,
    fault_dprime,
    has_visibility,
    twin_record,
)


def test_tiny_run_writes_report_metrics_and_the_scoring_model(tiny_run):
    root, metrics, _ = tiny_run
    assert (root / "model" / "card.json").exists()
    assert (root / "model_cnn" / "card.json").exists()
    html = (root / "report.html").read_text()
    for sid in SECTION_IDS:
        assert f'id="{sid}"' in html
    assert "ECE" in html          # the per-label table shows the calibration
    assert 'alt="reliability of the probabilities"' in html
    saved = json.loads((root / "metrics.json").read_text())
    for key in ("name", "labels", "n_train", "n_test", "models", "timings_s",
                "first_critical_rpm"):
        assert key in saved
    assert saved["n_train"] > 50 and saved["n_test"] > 25
    assert set(saved["models"]) == {"feature", "cnn"}
    for m in saved["models"].values():
        assert 0.0 <= m["exact_match"] <= 1.0 and 0.0 <= m["hamming_loss"] <= 1.0
        assert set(m["by_snr"]["raw"]) == {"0", "20", "clean"}
        assert set(m["per_label"]) == set(saved["labels"])
        for scores in m["per_label"].values():   # calibration of the probabilities
            assert 0.0 <= scores["ece"] <= 1.0 and 0.0 <= scores["brier"] <= 1.0
        for lab, curve in m["reliability"].items():
            assert sum(curve["n"]) == m["n"]            # every record in one bin
            # the ECE is the record-weighted gap of the curve
            gap = np.average(np.abs(np.subtract(curve["observed"], curve["mean_proba"])),
                             weights=curve["n"])
            assert gap == pytest.approx(m["per_label"][lab]["ece"])
        assert {"dry", "fluid"} <= set(m["by_medium"])
        counts = m["combinations"]["counts"]
        assert sum(map(sum, counts)) == m["n"]
    feat = saved["models"]["feature"]
    assert set(feat["by_snr"]["denoised"]) == {"0", "20", "clean"}
    assert set(feat["top_features"]) == set(saved["labels"])
    # the tiny models learn something: unbalance (1X size) is the easiest label
    assert feat["per_label"]["unbalance"]["roc_auc"] > 0.7
    card = read_card(root / "model")
    assert card["trained_on"]["probe"] == "both" and saved["other_probe"]["probe"] == "journal"
    # trained on both planes, at a drawn SNR and once clean: every record appears four times
    assert card["trained_on"]["n_records"] == saved["n_train"]
    assert card["trained_on"]["n_rows"] == 4 * saved["n_train"]
    table = pd.read_parquet(root / "features" / "train.parquet")
    assert table["record_id"].value_counts().eq(4).all()
    assert table.groupby("record_id")["snr_db"].apply(lambda s: s.isna().sum()).eq(2).all()
    assert card["trained_on"]["columns"] == "relative"
    assert read_card(root / "model_cnn")["trained_on"]["denoise"] == "universal"
    assert "x_amp_1x_um" not in card["feature_columns"]      # machine-independent columns
    assert "x_vel_1x_mm_s" in card["feature_columns"]


def test_metrics_json_keeps_the_visibility_contract(tiny_run):
    root, _, _ = tiny_run
    saved = json.loads((root / "metrics.json").read_text())
    vis = saved["visibility"]
    assert vis["model"] == "feature"
    assert set(vis["labels"]) == {"crack", "rub", "looseness"}
    for res in vis["labels"].values():
        assert res["a90"] is None or isinstance(res["a90"], float)
        assert 0.0 <= res["false_alarm_rate"] <= 1.0
        assert res["pod_curve"] and all(set(b) == {"dprime_lo", "dprime_hi", "n", "recall"}
                                        for b in res["pod_curve"])
        assert res["pod_curve"][0]["dprime_lo"] == 0.0
        assert res["pod_curve"][-1]["dprime_hi"] is None          # the open bin, inf
        # every noisy record with the fault is in one bin (the test SNRs 0 and 20 together)
        assert sum(b["n"] for b in res["pod_curve"]) == res["n_present"] - res["n_unknown"]
    test = load_dataset(root / "data" / "test")
    assert set(vis["exact_match_visible"]) == {"0", "20", "clean"}
    for key, row in vis["exact_match_visible"].items():
        assert set(row) == {"exact_match", "n"} and 0 < row["n"] <= len(test.good)
        assert row["n"] == round(vis["share_visible"][key] * len(test.good))
    # the same measure by preset and by fault-grade unbalance: the groups split the records
    by = vis["exact_match_visible_by"]
    assert set(by) == {"preset", "unbalance", "preset_unbalance"}
    assert set(by["preset"]) <= {"lab", "seed001"}
    assert set(by["preset_unbalance"]) <= {f"{p}, {g}" for p in by["preset"]
                                           for g in ("fault grade", "within grade")}
    for values in by.values():
        for key, row in vis["exact_match_visible"].items():
            assert sum(snrs[key]["n"] for snrs in values.values() if key in snrs) == row["n"]
    # and the run's summary says it at the lowest test SNR (no 10 dB in this run), not at an
    # SNR where no kind has visible records
    kinds = summary_table(saved).split("by kind at 0 dB: ")[1].split("\n")[0]
    assert any(f"{kind} " in kinds for kind in by["preset_unbalance"])
    empty = {**saved, "visibility": {**vis, "exact_match_visible_by": {"preset_unbalance": {
        k: {key: {"exact_match": None, "n": 0} for key in snrs}
        for k, snrs in by["preset_unbalance"].items()}}}}
    assert "by kind" not in summary_table(empty)
    # beside d', the share of each record's own harmonics the visible faults make: every
    # visible fault in one share bin, the distinct records a subset of the visible ones
    share = vis["harmonic_share"]
    assert set(share["labels"]) == set(vis["labels"])
    for res in share["labels"].values():
        assert sum(b["n"] for b in res["recall_by_share"]) == res["n_visible"] > 0
    for key, row in share["exact_match_distinct"].items():
        assert row["n"] <= vis["exact_match_visible"][key]["n"]
    assert "not masked by the rotor's own lines" in summary_table(saved)
    assert "masked by the rotor's own lines" in (root / "report.html").read_text()
    # noise-free, every fault with an effect is visible; at 0 dB fewer than at 20 dB
    assert vis["share_visible"]["0"] <= vis["share_visible"]["20"] <= 1.0
    assert vis["channels"] == ["disk_x", "disk_y"]               # what the feature model reads
    assert saved["models"]["cnn"]["visibility"]["channels"] == list(CHANNELS[:4])
    # only the test set carries the twins (training never needs them)
    assert has_visibility(test.metadata)
    assert not has_visibility(load_dataset(root / "data" / "train").metadata)
    html = (root / "report.html").read_text()
    assert 'alt="probability of detection against d&#x27;"' in html
    # beside it, the orbit-aware d' (the 1X orbit's shape counted): never fewer visible
    orbit = saved["visibility_orbit"]
    assert set(orbit["labels"]) == set(vis["labels"]) and orbit["channels"] == vis["channels"]
    for key, row in orbit["exact_match_visible"].items():
        assert row["n"] >= vis["exact_match_visible"][key]["n"]
    assert "With the 1X orbit" in html
    # and the shaft-locked d' (a moved whirl does not count): never more visible records, and
    # stored per channel at most the contract's energy
    locked = saved["visibility_locked"]
    assert set(locked["labels"]) == set(vis["labels"])
    for key, row in locked["exact_match_visible"].items():
        assert row["n"] <= vis["exact_match_visible"][key]["n"]
    meta = test.metadata
    for fault in ("crack", "rub", "looseness"):
        for ch in ("disk_x", "journal_y"):
            plain = meta[f"effect_energy_{fault}_{ch}"]
            lock = meta[f"effect_locked_{fault}_{ch}"]
            assert (plain.notna() == lock.notna()).all()
            assert (lock[plain.notna()] <= plain[plain.notna()] * (1 + 1e-9) + 1e-30).all()
    assert "Only the lines locked to the shaft" in html


def test_lowest_dprime_bin_recall_stays_at_chance(tiny_run):
    """Goal of issue 11: where d' < 1 no detector can see the fault, so the models' recall
    there may not exceed the ideal observer's (which lies between the false-alarm rate and
    Phi(1 - z_alpha)) beyond 3 binomial standard errors.  In the tiny run that bin holds a
    few records (crack and looseness on the disk probes at 0 dB; 0 to 5 of them, so the
    tolerance is wide); a leaky model failing the same check is tested in
    tests/models/test_pod.py."""
    root, metrics, _ = tiny_run
    checked = 0
    for name, model in metrics["models"].items():
        for lab, res in model["visibility"]["labels"].items():
            check = blind_bin_check(res)
            assert check["ok"], (name, lab, check)
            if check["n"]:
                checked += 1
                assert check["recall"] <= 1.0 and check["false_alarm_rate"] >= 0.0
    assert checked >= 1                      # the bin is not empty for every label


def test_stored_dprime_is_the_twin_difference_over_the_noise_actually_added(tiny_run):
    """End to end, independently of fault_effects: rebuild one cracked test record from its
    metadata, simulate it and its twin, remove mean and 1X, and divide by the standard
    deviation of the noise the dataset really adds at 0 dB."""
    root, _, _ = tiny_run
    test = load_dataset(root / "data" / "test")
    meta = test.metadata[test.metadata["good"]]
    row = meta[meta["crack"] == 1].iloc[0]
    keys = make_record("lab", omega=100.0)
    rec = {k: row[k] for k in keys if k not in ("rub", "looseness", "fluid")}
    rec.update(rub=bool(row["stator_present"]), looseness=bool(row["housing_free"]),
               fluid=bool(row["fluid"]), max_dt=float(row["dt_s"]))
    sim = simulate_records([rec, twin_record(rec, "crack")], fs=test.fs,
                           duration_s=test.n_samples / test.fs)
    rid = int(row["record_id"])
    disk = [CHANNELS.index("disk_x"), CHANNELS.index("disk_y")]
    np.testing.assert_allclose(sim.signals[0, disk], test.signals(rid)[0, :2], rtol=0,
                               atol=1e-6 * np.abs(sim.signals[0, disk]).max())
    energy = effect_energy(sim.signals[1, disk] - sim.signals[0, disk], test.fs,
                           float(row["speed_hz"]))
    assert energy.sum() == pytest.approx(row[effect_column("crack")], rel=1e-9)
    noise = (test.signals(rid, channels=["disk_x", "disk_y"], snr_db=0.0)
             - test.signals(rid, channels=["disk_x", "disk_y"]))[0]
    expected = np.sqrt(np.sum(energy / noise.var(axis=1)))
    # the sample variance of 2500 draws is within a few per cent of sigma^2
    assert fault_dprime(meta.loc[[rid]], "crack", 0.0)[0] == pytest.approx(expected, rel=0.08)


def test_rerun_is_cached_and_a_change_reruns_only_what_depends_on_it(tiny_run, run_table):
    root, metrics, _ = tiny_run
    lines: list[str] = []
    again = run_pipeline(parse_run_config(run_table()), root, log=lines.append,
                         progress=False)
    assert again["steps_run"] == []
    assert all("cached" in line for line in lines)
    assert again["models"]["feature"]["exact_match"] == metrics["models"]["feature"][
        "exact_match"]
    changed = run_table()
    changed["evaluate"]["top_features"] = 2
    lines = []
    third = run_pipeline(parse_run_config(changed), root, log=lines.append, progress=False)
    assert set(third["steps_run"]) == {"evaluate_feature", "evaluate_feature_denoised",
                                       "evaluate_cnn"}
    assert all(len(v) == 2 for v in third["models"]["feature"]["top_features"].values())
    # back to the original for the other tests of this session
    run_pipeline(parse_run_config(run_table()), root, log=lines.append, progress=False)



def test_nuisance_step_runs_alone_and_bounds_each_records_dprime(tiny_run, run_table):
    """[evaluate.nuisance] adds one cached step: the nearest fault-free record's d' of a few
    test records per fault, never above the twin's, in metrics.json and the report."""
    root, metrics, _ = tiny_run
    assert metrics["visibility_nuisance"] is None           # off by default
    table = run_table()
    table["evaluate"]["nuisance"] = {"records": 2, "generations": 2, "population": 3}
    lines: list[str] = []
    res = run_pipeline(parse_run_config(table), root, log=lines.append, progress=False)
    assert res["steps_run"] == ["nuisance"]
    nuis = res["visibility_nuisance"]
    assert nuis["snr_db"] == 10.0 and nuis["starts"] == 1 and nuis["labels"]
    rows = pd.read_parquet(root / "eval" / "nuisance.parquet")
    test_meta = load_dataset(root / "data" / "test").metadata.set_index("record_id")
    for fault, g in nuis["labels"].items():
        mine = rows[rows["fault"] == fault]
        assert g["n"] == len(mine) <= 2
        assert (test_meta.loc[mine["record_id"], fault] == 1).all()
        assert (mine["dprime_nuisance"] <= mine["dprime_twin"] * (1 + 1e-9)).all()
        assert (mine["n_evaluations"] == 2 * 3).all()
        assert g["median_dprime_nuisance"] <= g["median_dprime_twin"] * (1 + 1e-9)
        assert 0.0 <= g["model_recall"] <= 1.0
    saved = json.loads((root / "metrics.json").read_text())
    assert saved["visibility_nuisance"]["labels"].keys() == nuis["labels"].keys()
    assert "Against the nearest fault-free record" in (root / "report.html").read_text()
    assert "nuisance-searched d' at 10 dB" in summary_table(res)
    assert "nuisance-searched" not in summary_table(metrics)
    run_pipeline(parse_run_config(run_table()), root, log=lines.append, progress=False)

def test_a_two_plane_run_reads_both_probes_of_each_record_at_once(run_table, tmp_path, capsys):
    """features.probe = "disk+journal": one feature row per record with both planes' relative
    columns and their phasor ratios; d' over the four channels it reads; `score` reads a file
    of both planes (x2, y2) as the run read the record, and a file of one plane is one clear
    error."""
    from rotorfault.features.dataset import dataset_features
    from rotorfault.models.persistence import load
    from rotorfault.models.training import feature_design
    from rotorfault.pipelines.score import load_scoring_model, score_file, score_files

    table = run_table()
    table["features"] = {"probe": "disk+journal", "denoise": "none"}
    table["train"]["models"] = ["feature"]
    res = res_run = run_pipeline(parse_run_config(table), tmp_path / "pair",
                                 log=lambda _: None, progress=False)
    assert res["probe"] == "disk+journal" and res["other_probe"] is None
    names = set(load(tmp_path / "pair" / "model").feature_names_in_)
    assert {"x_ratio_2x", "plane2_x_ratio_2x", "plane_y_2x_logmag", "plane_x_1x_sin"} <= names
    assert not any(n.endswith("_um") for n in names)           # relative columns only
    assert res["visibility"]["channels"] == ["disk_x", "disk_y", "journal_x", "journal_y"]
    rows = pd.read_parquet(tmp_path / "pair" / "features" / "train.parquet")
    assert rows["record_id"].value_counts().max() == 2          # its drawn SNR and clean
    # `score` reads a file with both planes (x2, y2: the journal) as the run read the record
    sm = load_scoring_model(tmp_path / "pair" / "model")
    assert sm.planes == 2
    test = load_dataset(tmp_path / "pair" / "data" / "test")
    rid = int(test.good[0])
    sig = test.signals(rid, channels=["disk_x", "disk_y", "journal_x", "journal_y"])[0]
    speed = float(test.metadata.set_index("record_id").loc[rid, "speed_hz"])
    frame = pd.DataFrame({"t": np.arange(sig.shape[1]) / test.fs, "x": sig[0], "y": sig[1],
                          "journal_x": sig[2], "journal_y": sig[3]})
    path = tmp_path / "two_planes.csv"
    frame.to_csv(path, index=False)
    res = score_file(sm, path, rpm=speed * 60, columns={"x2": "journal_x", "y2": "journal_y"})
    assert res.ok, res.error
    feats = dataset_features(test.subset([rid]), probe="disk+journal")
    X, _, _ = feature_design(test.subset([rid]), feats)
    expected = sm.model.predict_proba(X.assign(fluid=0.0)[list(sm.model.feature_names_in_)])[0]
    np.testing.assert_allclose([res.proba[k] for k in sm.labels], expected, atol=0.02)
    frame[["t", "x", "y"]].to_csv(path, index=False)            # one plane only: an error
    res = score_file(dataclasses.replace(sm, one_plane=None), path, rpm=speed * 60)
    assert not res.ok and "reads two probe planes" in res.error and "x2" in res.error
    # ... for a two-plane model alone; the run's reads it with its one-plane model
    # (model/one_plane), trained on the planes of the two-plane table as rows and evaluated
    # beside it
    one = sm.one_plane
    assert one is not None and sm.for_file(path) is one and sm.for_file(tmp_path / "no") is one
    assert one.planes == 1 and not any(n.startswith("plane") for n in one.model.feature_names_in_)
    assert score_file(sm, path, rpm=speed * 60).proba == score_file(one, path,
                                                                      rpm=speed * 60).proba
    assert "feature_one_plane" in res_run["models"]
    assert set(res_run["models"]["feature_one_plane"]["by_snr"]["raw"]) == set(
        res_run["models"]["feature"]["by_snr"]["raw"])
    assert res_run["models"]["feature_one_plane"]["other_probe"]["probe"] == "journal"
    (two,) = score_files(tmp_path / "pair", [path], rpm=speed * 60)
    assert two.ok and two.planes == 1 and Path(two.model).name == "one_plane"
    feats = dataset_features(test.subset([rid]), probe="disk")
    X, _, _ = feature_design(test.subset([rid]), feats)
    expected = one.model.predict_proba(X.assign(fluid=0.0)[list(one.model.feature_names_in_)])
    np.testing.assert_allclose([two.proba[k] for k in one.labels], expected[0], atol=0.02)
    frame.to_csv(path, index=False)                             # both planes: the pair model
    (both,) = score_files(tmp_path / "pair", [path], rpm=speed * 60,
                          columns={"x2": "journal_x", "y2": "journal_y"})
    assert both.ok and both.planes == 2 and Path(both.model).name == "model"
    # a file meant as two planes that lacks one (or a mapping of a column it lacks) is the
    # two-plane model's one clear error, not silently read as one plane
    frame.drop(columns="journal_y").to_csv(path, index=False)
    part = score_file(sm, path, rpm=speed * 60, columns={"x2": "journal_x"})
    assert not part.ok and part.planes == 2 and "'y2'" in part.error
    frame[["t", "x", "y"]].to_csv(path, index=False)
    mapped = score_file(sm, path, rpm=speed * 60, columns={"x2": "jx", "y2": "jy"})
    assert not mapped.ok and "'jx' (as x2)" in mapped.error
    # the nuisance step searches on the channels the two-plane model reads (both planes)
    table["evaluate"]["nuisance"] = {"records": 1, "generations": 1, "population": 2}
    res = run_pipeline(parse_run_config(table), tmp_path / "pair", log=lambda _: None,
                       progress=False)
    assert res["steps_run"] == ["nuisance"]
    assert res["visibility_nuisance"]["probe"] == "disk+journal"
    rows = pd.read_parquet(tmp_path / "pair" / "eval" / "nuisance.parquet")
    meta = test.metadata.set_index("record_id")
    from rotorfault.simulate.visibility import fault_dprime

    for fault, g in rows.groupby("fault"):
        np.testing.assert_allclose(g["dprime_twin"], fault_dprime(
            meta.loc[g["record_id"]], fault, 10.0, channels=res["visibility"]["channels"]),
            rtol=1e-3)
    # the command line says which files its one-plane model read (not when given it alone)
    capsys.readouterr()
    assert main(["score", str(tmp_path / "pair"), str(path), "--rpm", str(speed * 60)]) == 0
    assert "hold one probe plane (no x2, y2)" in capsys.readouterr().out
    assert main(["score", str(tmp_path / "pair" / "model" / "one_plane"), str(path),
                 "--rpm", str(speed * 60)]) == 0
    assert "hold one probe plane" not in capsys.readouterr().out
    table["features"]["one_plane_model"] = False
    assert not parse_run_config(table).one_plane_model
    for bad in ("disk+disk", "disk+rotor", "disk+journal+disk"):
        table["features"]["probe"] = bad
        with pytest.raises(ConfigError, match="features.probe"):
            parse_run_config(table)
    table["features"]["probe"] = "disk+journal"
    table["evaluate"]["nuisance"] = {"records": 2}  # searched on both planes: no one-plane
    assert parse_run_config(table).nuisance["records"] == 2     # model needed
    table["features"]["one_plane_model"] = True
    assert parse_run_config(table).nuisance["records"] == 2
    table["features"]["probe"] = "disk"
    with pytest.raises(ConfigError, match="one_plane_model = true needs a two-plane"):
        parse_run_config(table)


def test_builtin_configs_are_valid_and_vary_the_rotor_widely():
    cfg = load_run_config(None)
    assert cfg.name == "default" and cfg.test.seed != cfg.generation.seed
    assert cfg.train_twins                  # README, "Training twins"
    assert cfg.feature_params["threshold_metric"] == "recall"     # "Spending the budget"
    assert cfg.feature_params["max_false_alarm_rate"] == 0.05
    assert set(cfg.generation.presets) == {"lab", "seed001"}
    k0 = cfg.generation.randomise["k0"]
    assert k0.high / k0.low >= 50                  # first criticals over about a decade
    study = load_run_config(builtin_run_config_path("study"))
    assert study.generation.n_records >= 5000


@pytest.mark.parametrize("change, message", [
    ({"bogus": 1}, "unknown top-level key"),
    ({"features": {"probe": "shaft"}}, "features.probe"),
    ({"features": {"denoise": "magic"}}, "features.denoise"),
    ({"features": {"train_clean_copy": "yes"}}, "features.train_clean_copy"),
    ({"features": {"train_snr_draws": 0}}, "features.train_snr_draws"),
    ({"features": {"train_snr_draws": 11}}, "features.train_snr_draws"),
    ({"train": {"models": ["cnn"]}}, "must include \"feature\""),
    ({"train": {"feature": {"trees": 3}}}, "unknown parameter"),
    ({"train": {"feature": {"n_folds": 0}}}, "train.feature: n_folds=0"),
    ({"train": {"feature": {"max_iter": 2.5}}}, "train.feature: max_iter=2.5"),
    ({"train": {"feature": {"label_powerset": 1}}}, "train.feature: label_powerset must be"),
    ({"train": {"feature": {"balance_context": "yes"}}}, "train.feature.balance_context"),
    ({"train": {"feature": {"max_false_alarm_rate": 0}}},
     "train.feature: max_false_alarm_rate=0"),
    ({"train": {"feature": {"threshold_metric": "recall"}}},
     "train.feature: threshold_metric='recall' .* needs max_false_alarm_rate"),
    ({"train": {"cnn": {"denoise": "median"}}}, "train.cnn.denoise"),
    ({"train": {"cnn": {"denoise": ["universal"]}}}, "train.cnn.denoise"),
    ({"features": {"denoise": {"rule": "sure"}}}, "features.denoise"),
    ({"test": {"seed": 0}}, "must differ"),
    ({"evaluate": {"snr_db": [0, "loud"]}}, "evaluate.snr_db"),
    ({"evaluate": {"nuisance": {"starts": 0}}}, "evaluate.nuisance.starts"),
    ({"evaluate": {"nuisance": {"measure": "orbit"}}}, "evaluate.nuisance.measure"),
    ({"evaluate": {"nuisance": {"record": 4}}}, "unknown parameter"),
    ({"evaluate": {"nuisance": {"other_faults": "all"}}}, "evaluate.nuisance.other_faults"),
    ({"generate": {"n_records": -1}}, "n_records"),
    ({"train": {"twins": "yes"}}, "train.twins"),
    ({"name": "../x"}, "plain"),
])
def test_bad_run_config_is_one_clear_error(change, message, run_table):
    table = run_table()
    table.update(change)
    with pytest.raises(ConfigError, match=message.replace("(", r"\(")):
        parse_run_config(table)


def test_run_cli_refuses_a_foreign_directory_and_a_bad_config(tmp_path, capsys):
    (tmp_path / "busy").mkdir()
    (tmp_path / "busy" / "precious.txt").write_text("keep me")
    bad = tmp_path / "bad.toml"
    bad.write_text("name = 'x'\n[features]\nprobe = 'shaft'\n")
    assert main(["run", "--config", str(bad), "--out", str(tmp_path / "o")]) == 2
    assert "features.probe" in capsys.readouterr().err
    good = tmp_path / "good.toml"
    good.write_text("name = 'x'\n")
    assert main(["run", "--config", str(good), "--out", str(tmp_path / "busy")]) == 2
    assert "not a rotorfault run directory" in capsys.readouterr().err
    assert (tmp_path / "busy" / "precious.txt").read_text() == "keep me"


def test_metrics_report_the_context_auc_the_feature_models_trained_under(tiny_run):
    from rotorfault.models.context import context_summary

    root, metrics, _ = tiny_run
    assert read_card(root / "model")["trained_on"]["balance_context"] is True
    meta = load_dataset(root / "data" / "train").metadata
    good = meta[meta["good"]].reset_index(drop=True)
    expected = context_summary(good, good[list(metrics["labels"])].astype(int),
                               balanced=True, seed=0)
    saved = json.loads((root / "metrics.json").read_text())["context_auc"]
    assert saved["goal"] == 0.6 and set(saved["weighted"]) == set(metrics["labels"])
    for kind in ("unweighted", "weighted"):
        for label, auc in expected[kind].items():
            assert saved[kind][label] == (pytest.approx(auc) if auc == auc else None)


def test_metrics_count_the_training_records_each_fault_is_active_in(tiny_run):
    root, metrics, _ = tiny_run
    meta = load_dataset(root / "data" / "train").metadata
    good = meta[meta["good"]]
    activity = metrics["train_fault_activity"]
    assert set(activity) == {"unbalance", "crack", "rub", "looseness"}
    for fault, row in activity.items():
        assert row["active"] == int(good[fault].sum())
        cleared = good["relabelled"].str.split(",").map(lambda v, f=fault: f in v)
        assert row["targets"] == row["active"] + int(cleared.sum())


def test_a_fault_seldom_active_in_training_gets_a_note():
    from rotorfault.pipelines.run import activity_notes
    from rotorfault.simulate.dataset import fault_activity

    n = 40
    meta = pd.DataFrame({"good": [True] * n, "unbalance": [1] * n, "crack": [0] * n,
                         "rub": [1] * 20 + [0] * 20,
                         "looseness": [1] * 2 + [0] * (n - 2),
                         "relabelled": [""] * 20 + ["looseness"] * 18 + ["rub"] * 2})
    notes = activity_notes(fault_activity(meta))
    assert len(notes) == 1                    # rub: 20 of 22; looseness: 2 of 20
    assert notes[0].startswith("note: looseness is physically active in only 2 of the 20 ")
    assert "the loose housing never lifted" in notes[0]


def test_a_run_with_training_twins_trains_on_them_and_keeps_them_with_their_records(
        tmp_path, run_table):
    """``[train] twins = true``: the training set holds each record's one-fault-removed twins;
    the feature model trains on them (its card and the metrics count them), the CNN on the
    drawn records; a config without them reuses nothing of the set."""
    from rotorfault.simulate.training_twins import TWIN_OF

    table = run_table()
    table["generate"]["n_records"] = 32
    table["test"]["n_records"] = 16
    table["features"] = {"denoise": "none"}
    table["train"].update(models=["feature"], twins=True)
    table["evaluate"] = {"snr_db": [20], "top_features": 2}
    root = tmp_path / "run"
    metrics = run_pipeline(parse_run_config(table), root, log=lambda s: None, progress=False)
    train = load_dataset(root / "data" / "train")
    n_twins = int((train.metadata[TWIN_OF] >= 0).sum())
    assert n_twins > 0 and metrics["n_train_twins"] == n_twins
    assert metrics["n_train"] == int((train.metadata.loc[train.metadata["good"], TWIN_OF]
                                      < 0).sum())
    card = read_card(root / "model")["trained_on"]
    assert card["n_twins"] == n_twins and card["n_records"] == metrics["n_train"] + n_twins
    table["train"]["twins"] = False
    again = run_pipeline(parse_run_config(table), root, log=lambda s: None, progress=False)
    assert "generate_train" in again["steps_run"] and "n_twins" not in read_card(
        root / "model")["trained_on"]
