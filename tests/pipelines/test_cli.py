"""The command line: presets, simulate, generate, export-csv, and clear errors (exit code 2)."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from rotorfault.pipelines.cli import main
from rotorfault.simulate.dataset import load_dataset


def test_presets_json_lists_both_presets_with_first_critical(capsys):
    assert main(["presets", "--json"]) == 0
    items = {p["name"]: p for p in json.loads(capsys.readouterr().out)}
    assert {"seed001", "lab"} <= set(items)
    assert abs(items["lab"]["first_critical_rpm"] - 3453) < 5
    assert items["seed001"]["parameters"]["m2"] == 32.0


def test_simulate_writes_t_x_y_csv_in_seconds_and_metres(tmp_path, capsys):
    out = tmp_path / "rec.csv"
    rc = main(["simulate", "--preset", "lab", "--speed-rpm", "1726", "--crack-depth", "0.5",
               "--unbalance-um", "2", "--duration", "0.2", "--out", str(out)])
    assert rc == 0
    frame = pd.read_csv(out)
    assert list(frame.columns) == ["t", "x", "y"]
    assert len(frame) == 2000
    np.testing.assert_allclose(np.diff(frame["t"]), 1e-4, atol=1e-9)
    # disk probe, bearing-centre-line frame: the static sag (about 68 um) is a DC offset
    assert -80e-6 < frame["y"].mean() < -55e-6
    assert "motion P1" in capsys.readouterr().out


def test_simulate_probe_and_noise_options(tmp_path):
    base = ["simulate", "--preset", "lab", "--speed-rpm", "4000", "--unbalance-um", "30",
            "--looseness-gap-um", "30", "--duration", "0.1"]
    assert main([*base, "--probe", "housing", "--out", str(tmp_path / "h.csv")]) == 0
    housing = pd.read_csv(tmp_path / "h.csv")
    assert (housing["x"] == 0).all() and housing["y"].std() > 0
    assert main([*base, "--snr", "10", "--seed", "3", "--keyphasor",
                 "--out", str(tmp_path / "n.csv")]) == 0
    noisy = pd.read_csv(tmp_path / "n.csv")
    assert list(noisy.columns) == ["t", "x", "y", "keyphasor"]
    assert set(np.unique(noisy["keyphasor"])) == {0.0, 1.0}


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--preset", "lab", "--speed-rpm", "3000", "--crack-depth", "1.5"], "crack_depth=1.5"),
        (["--preset", "lab", "--speed-rpm", "-1"], "--speed-rpm=-1"),
        (["--preset", "lab", "--speed-rpm", "3000", "--rub-clearance-um", "0"],
         "rub_clearance=0"),
        (["--preset", "lab", "--speed-rpm", "3000", "--fs", "500"], "fs_hz=500 is too low"),
    ],
)
def test_simulate_bad_values_exit_2_with_one_line(tmp_path, capsys, args, message):
    rc = main(["simulate", *args, "--out", str(tmp_path / "x.csv")])
    err = capsys.readouterr().err
    assert rc == 2
    assert message in err and err.count("\n") == 1
    assert not (tmp_path / "x.csv").exists()


def test_generate_then_export_csv_round_trip(tmp_path, capsys, tiny_table, write_toml):
    cfg = write_toml(tmp_path / "tiny.toml", tiny_table)
    data = tmp_path / "data"
    assert main(["generate", "--out", str(data), "--config", str(cfg), "--n", "6"]) == 0
    out = capsys.readouterr().out
    assert "class" in out and "6 records" in out
    ds = load_dataset(data)
    assert len(ds) == 6
    good = ds.metadata[ds.metadata["good"]]
    assert f"rub {int(good['rub'].sum())}/" in out.split("physically active / drawn")[1]
    csvdir = tmp_path / "csv"
    assert main(["export-csv", str(data), "--out", str(csvdir)]) == 0
    labels = pd.read_csv(csvdir / "labels.csv")
    assert len(labels) == len(ds.good)
    first = labels.iloc[0]
    frame = pd.read_csv(csvdir / first["file"])
    sig = ds.signals(int(first["record_id"]))[0]
    np.testing.assert_allclose(frame["x"], sig[0], rtol=1e-7, atol=1e-15)
    np.testing.assert_allclose(frame["y"], sig[1], rtol=1e-7, atol=1e-15)
    row = ds.metadata.iloc[int(first["record_id"])]
    for lab in ("unbalance", "crack", "rub", "looseness", "fluid"):
        assert first[lab] == row[lab]
    # both probe planes, as a two-plane model reads them: the journal's as x2, y2
    assert main(["export-csv", str(data), "--out", str(tmp_path / "two"),
                 "--probe", "disk+journal", "--keyphasor"]) == 0
    two = pd.read_csv(tmp_path / "two" / first["file"])
    assert list(two.columns) == ["t", "x", "y", "x2", "y2", "keyphasor"]
    channels = list(ds.channels)
    for col, ch in (("x", "disk_x"), ("y", "disk_y"), ("x2", "journal_x"), ("y2", "journal_y")):
        np.testing.assert_allclose(two[col], sig[channels.index(ch)], rtol=1e-7, atol=1e-15)
    assert pd.read_csv(tmp_path / "two" / "labels.csv")["probe"].iloc[0] == "disk+journal"


def test_generate_twins_adds_the_records_twins_and_refuses_run_ups(tmp_path, capsys,
                                                                      tiny_table, write_toml):
    cfg = write_toml(tmp_path / "tiny.toml", tiny_table)
    data = tmp_path / "data"
    assert main(["generate", "--out", str(data), "--config", str(cfg), "--n", "6",
                 "--twins"]) == 0
    out = capsys.readouterr().out
    ds = load_dataset(data)
    n_twins = int((ds.metadata["twin_of"] >= 0).sum())
    assert n_twins == ds.info["n_twins"] > 0 and len(ds) == 6 + n_twins
    assert f"{len(ds)} records" in out and f"{n_twins} of them twins" in out
    assert main(["generate", "--out", str(tmp_path / "m"), "--machine", "two_disk_rig",
                 "--run-ups", "--twins"]) == 2
    assert "--twins" in capsys.readouterr().err


def test_generate_bad_config_fails_before_work(tmp_path, capsys, tiny_table, write_toml):
    tiny_table["overrides"]["m1"] = -4.0
    cfg = write_toml(tmp_path / "bad.toml", tiny_table)
    rc = main(["generate", "--out", str(tmp_path / "d"), "--config", str(cfg)])
    err = capsys.readouterr().err
    assert rc == 2 and "overrides.m1=-4" in err and "allowed range" in err
    assert not (tmp_path / "d").exists()


def test_console_script_reports_errors_without_traceback(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "rotorfault.pipelines.cli", "generate",
                           "--out", str(tmp_path / "d"), "--config", str(tmp_path / "no.toml")],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert "does not exist" in proc.stderr and "Traceback" not in proc.stderr


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--rub-friction", "0.2"], "--rub-friction needs --rub-clearance-um"),
        (["--crack-model", "switching"], "--crack-model needs --crack-depth"),
        (["--fluid-swirl", "0.3"], "--fluid-swirl needs --fluid"),
        (["--probe", "housing"], "--probe housing needs --looseness-gap-um"),
        (["--snr", "nan"], "--snr=nan must be a finite"),
        (["--duration", "1e6"], "exceeds 600 s"),
    ],
)
def test_simulate_severity_flags_need_their_fault(tmp_path, capsys, args, message):
    rc = main(["simulate", "--preset", "lab", "--speed-rpm", "3000", *args,
               "--out", str(tmp_path / "x.csv")])
    assert rc == 2 and message in capsys.readouterr().err


def test_simulate_bad_output_path_fails_before_work(tmp_path, capsys):
    rc = main(["simulate", "--preset", "lab", "--speed-rpm", "3000",
               "--out", str(tmp_path / "missing" / "x.csv")])
    assert rc == 2 and "does not exist" in capsys.readouterr().err
    rc = main(["simulate", "--preset", "lab", "--speed-rpm", "3000", "--out", str(tmp_path)])
    assert rc == 2 and "is a directory" in capsys.readouterr().err


def test_export_csv_refuses_to_overwrite_without_flag(tmp_path, capsys, tiny_table, write_toml):
    cfg = write_toml(tmp_path / "tiny.toml", tiny_table)
    data = tmp_path / "data"
    assert main(["generate", "--out", str(data), "--config", str(cfg), "--n", "3"]) == 0
    out = tmp_path / "csv"
    out.mkdir()
    (out / "keep.txt").write_text("earlier work")
    capsys.readouterr()
    assert main(["export-csv", str(data), "--out", str(out)]) == 2
    assert "--overwrite" in capsys.readouterr().err
    assert (out / "keep.txt").read_text() == "earlier work"
    assert main(["export-csv", str(data), "--out", str(out), "--overwrite"]) == 0
    assert not (out / "keep.txt").exists() and (out / "labels.csv").exists()


def test_generate_on_a_damaged_dataset_reports_the_missing_shard(tmp_path, capsys, tiny_table,
                                                                 write_toml):
    cfg = write_toml(tmp_path / "tiny.toml", tiny_table)
    data = tmp_path / "data"
    assert main(["generate", "--out", str(data), "--config", str(cfg), "--n", "6"]) == 0
    (data / "shards" / "shard-00001.npy").unlink()
    capsys.readouterr()
    assert main(["export-csv", str(data), "--out", str(tmp_path / "csv")]) == 2
    assert "shard-00001.npy is missing" in capsys.readouterr().err
    # re-running generate rebuilds it (the shard's parquet is there, so remove it too)
    (data / "shards" / "shard-00001.parquet").unlink()
    assert main(["generate", "--out", str(data), "--config", str(cfg), "--n", "6"]) == 0


def test_features_command_writes_a_parquet_table(tmp_path, capsys, tiny_table, write_toml):
    tiny_table["record"]["duration_s"] = 0.5
    cfg = write_toml(tmp_path / "tiny.toml", tiny_table)
    data = tmp_path / "data"
    assert main(["generate", "--out", str(data), "--config", str(cfg), "--n", "4"]) == 0
    out = tmp_path / "feat.parquet"
    assert main(["features", str(data), "--out", str(out), "--snr", "20",
                 "--denoise", "bayes"]) == 0
    table = pd.read_parquet(out)
    ds = load_dataset(data)
    assert list(table["record_id"]) == list(ds.good)
    assert (table["snr_db"] == 20).all()
    truth = ds.metadata.iloc[ds.good]["speed_hz"].to_numpy()
    np.testing.assert_allclose(table["speed_hz"], truth, rtol=1e-4)     # from the keyphasor
    assert main(["features", str(data), "--out", str(tmp_path / "f.csv")]) == 2
    assert "must end in .parquet" in capsys.readouterr().err


def test_train_then_evaluate_writes_model_and_report(tmp_path, capsys, tiny_table, write_toml):
    tiny_table.update(n_records=40, shard_size=40)
    tiny_table["record"]["duration_s"] = 0.5
    cfg = write_toml(tmp_path / "tiny.toml", tiny_table)
    data = tmp_path / "data"
    assert main(["generate", "--out", str(data), "--config", str(cfg)]) == 0
    model = tmp_path / "model"
    assert main(["train", "--data", str(data), "--out", str(model), "--snr-range", "20,40",
                 "--seed", "1"]) == 0
    card = json.loads((model / "card.json").read_text())
    assert card["label_names"] == ["unbalance", "crack", "rub", "looseness"]
    assert card["training_data_fingerprint"] == load_dataset(data).info["fingerprint"]
    report = tmp_path / "report"
    assert main(["evaluate", "--model", str(model), "--data", str(data), "--out", str(report),
                 "--snr", "10", "30"]) == 0
    metrics = json.loads((report / "metrics.json").read_text())
    assert 0.0 <= metrics["exact_match"] <= 1.0 and metrics["n"] == 2 * len(
        load_dataset(data).good)
    for name in ("per_label", "combinations", "by_snr", "by_medium", "by_speed_band",
                 "by_preset", "reliability"):
        assert (report / f"{name}.csv").exists()
    curves = pd.read_csv(report / "reliability.csv")
    assert set(curves["label"]) == set(card["label_names"])
    assert (curves.groupby("label")["n"].sum() == metrics["n"]).all()
    capsys.readouterr()
    assert main(["evaluate", "--model", str(data), "--data", str(data),
                 "--out", str(tmp_path / "r2")]) == 2
    assert "not a rotorfault model" in capsys.readouterr().err
    assert main(["train", "--data", str(data), "--out", str(tmp_path / "m2"),
                 "--snr-range", "40"]) == 2


def test_train_cnn_and_from_a_feature_table(tmp_path, capsys, tiny_table, write_toml):
    tiny_table.update(n_records=24, shard_size=24)
    tiny_table["record"]["duration_s"] = 0.5
    tiny_table["speed"] = {"ratio": [0.9, 1.2]}            # >= 16 revolutions in 0.5 s
    cfg = write_toml(tmp_path / "tiny.toml", tiny_table)
    data = tmp_path / "data"
    assert main(["generate", "--out", str(data), "--config", str(cfg)]) == 0
    assert main(["train", "--data", str(data), "--model", "cnn", "--out",
                 str(tmp_path / "cnn"), "--denoise", "universal"]) == 0
    card = json.loads((tmp_path / "cnn" / "card.json").read_text())
    # layout 2: 4 probe shapes, 2 context, 4 residuals, 4 averages, 2 context; 64 x 16 points
    assert card["model_file"] == "weights.pt" and card["input_layout"] == [16, 1024]
    assert card["trained_on"]["denoise"] == "universal"
    assert main(["evaluate", "--model", str(tmp_path / "cnn"), "--data", str(data),
                 "--out", str(tmp_path / "rep")]) == 0
    assert json.loads((tmp_path / "rep" / "metrics.json").read_text())["n"] == len(
        load_dataset(data).good)
    feats = tmp_path / "f.parquet"
    assert main(["features", str(data), "--out", str(feats)]) == 0
    assert main(["train", "--data", str(data), "--features", str(feats),
                 "--out", str(tmp_path / "fm")]) == 0
    # a table keeps how it was made: the model is then featurised the same way everywhere
    jfeats = tmp_path / "j.parquet"
    assert main(["features", str(data), "--out", str(jfeats), "--probe", "journal",
                 "--denoise", "sure"]) == 0
    assert main(["train", "--data", str(data), "--features", str(jfeats),
                 "--out", str(tmp_path / "jm")]) == 0
    made = json.loads((tmp_path / "jm" / "card.json").read_text())["trained_on"]
    assert made["denoise"] == "sure" and made["probe"] == "journal"
    assert json.loads((tmp_path / "fm" / "card.json").read_text())["trained_on"][
        "denoise"] is None
    capsys.readouterr()
    assert main(["train", "--data", str(data), "--model", "cnn", "--features", str(feats),
                 "--out", str(tmp_path / "x")]) == 2
    assert "--features needs --model feature" in capsys.readouterr().err
    assert main(["train", "--data", str(data), "--features", str(feats), "--denoise", "sure",
                 "--out", str(tmp_path / "x")]) == 2
    assert "--denoise applies when features are computed" in capsys.readouterr().err


def test_train_holdout_is_what_evaluate_scores(tmp_path, capsys, tiny_table, write_toml):
    tiny_table.update(n_records=40, shard_size=40)
    tiny_table["record"]["duration_s"] = 0.5
    tiny_table["speed"] = {"ratio": [0.5, 1.5]}
    cfg = write_toml(tmp_path / "tiny.toml", tiny_table)
    data = tmp_path / "data"
    assert main(["generate", "--out", str(data), "--config", str(cfg)]) == 0
    ds = load_dataset(data)
    model = tmp_path / "model"
    assert main(["train", "--data", str(data), "--out", str(model), "--snr-range", "clean",
                 "--holdout", "speed", "--test-fraction", "0.25"]) == 0
    card = json.loads((model / "card.json").read_text())
    held = card["holdout"]["test_ids"]
    ratio = ds.metadata.set_index("record_id")["speed_ratio"]
    assert card["holdout"]["by"] == "speed"
    assert card["trained_on"]["n_records"] == len(ds.good) - len(held)
    assert ratio.loc[held].min() > ratio.loc[sorted(set(ds.good) - set(held))].max()
    capsys.readouterr()
    report = tmp_path / "report"
    assert main(["evaluate", "--model", str(model), "--data", str(data), "--out",
                 str(report)]) == 0
    assert "held out in training" in capsys.readouterr().err
    assert json.loads((report / "metrics.json").read_text())["n"] == len(held)
    assert main(["evaluate", "--model", str(model), "--data", str(data), "--out",
                 str(tmp_path / "all"), "--all-records"]) == 0
    assert "optimistic" in capsys.readouterr().err
    assert json.loads((tmp_path / "all" / "metrics.json").read_text())["n"] == len(ds.good)
    assert main(["train", "--data", str(data), "--out", str(tmp_path / "m3"),
                 "--holdout", "speed", "--test-fraction", "1.5"]) == 2


def _stage_choices(name: str) -> tuple[str, ...]:
    from rotorfault.features.wavelet import RULES
    from rotorfault.pipelines.csv_io import PLANE_PAIRS, PROBES
    from rotorfault.simulate.fluid import FLUIDS
    from rotorfault.simulate.presets import preset_names

    return {"preset": tuple(preset_names()), "fluid": tuple(sorted(FLUIDS)),
            "export probe": PROBES + PLANE_PAIRS, "denoise": tuple(RULES)}[name]


@pytest.mark.parametrize(("argv", "choices"), [
    (["simulate", "--speed-rpm", "1", "--out", "x.csv", "--preset", "nope"], "preset"),
    (["simulate", "--preset", "lab", "--speed-rpm", "1", "--out", "x.csv", "--fluid", "mud"],
     "fluid"),
    (["export-csv", "d", "--out", "o", "--probe", "z"], "export probe"),
    (["features", "d", "--out", "f.parquet", "--denoise", "hard"], "denoise"),
    (["train", "--data", "d", "--out", "m", "--denoise", "hard"], "denoise"),
])
def test_choices_looked_up_late_are_the_stages_own(argv, choices, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "invalid choice" in err
    listed = err.split("(choose from ")[1].split(")")[0]
    assert listed == ", ".join(repr(c) for c in _stage_choices(choices))


def test_a_valid_late_choice_is_accepted(tmp_path):
    out = tmp_path / "rec.csv"
    assert main(["simulate", "--preset", "seed001", "--speed-rpm", "6000", "--fluid", "water",
                 "--probe", "journal", "--duration", "0.1", "--out", str(out)]) == 0
    assert out.exists()


def test_train_adds_a_noise_free_copy_unless_told_not_to(tmp_path, capsys, tiny_table,
                                                         write_toml):
    tiny_table.update(n_records=24, shard_size=24)
    tiny_table["record"]["duration_s"] = 0.5
    tiny_table["speed"] = {"ratio": [0.5, 1.5]}
    data = tmp_path / "data"
    assert main(["generate", "--out", str(data), "--config",
                 str(write_toml(tmp_path / "tiny.toml", tiny_table))]) == 0
    n_good = len(load_dataset(data).good)
    for k, (flags, rows) in enumerate((([], 2 * n_good), (["--no-clean-copy"], n_good),
                                       (["--balance-context"], 2 * n_good))):
        out = tmp_path / f"model{k}"
        assert main(["train", "--data", str(data), "--out", str(out), *flags]) == 0
        trained = json.loads((out / "card.json").read_text())["trained_on"]
        assert trained["n_records"] == n_good and trained["n_rows"] == rows
        assert trained["clean_copy"] is ("--no-clean-copy" not in flags)
        assert trained["balance_context"] is ("--balance-context" in flags)
    capsys.readouterr()
    assert main(["train", "--data", str(data), "--model", "cnn", "--balance-context",
                 "--out", str(tmp_path / "x")]) == 2
    assert "--balance-context applies to the feature model" in capsys.readouterr().err
    assert main(["train", "--data", str(data), "--model", "cnn", "--no-clean-copy",
                 "--out", str(tmp_path / "x")]) == 2
    assert "--no-clean-copy applies when the feature model" in capsys.readouterr().err
