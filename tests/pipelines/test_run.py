"""`rotorfault run`: the whole pipeline on a tiny config, its cache, its outputs, its errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from rotorfault.models.persistence import read_card
from rotorfault.pipelines.cli import main
from rotorfault.pipelines.report import SECTION_IDS
from rotorfault.pipelines.run import run_pipeline
from rotorfault.pipelines.run_config import (
    builtin_run_config_path,
    load_run_config,
    parse_run_config,
)
from rotorfault.simulate.config import ConfigError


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
    # trained on both planes: every record appears twice in the training features
    assert card["trained_on"]["n_records"] == 2 * saved["n_train"]
    assert card["trained_on"]["columns"] == "relative"
    assert read_card(root / "model_cnn")["trained_on"]["denoise"] == "universal"
    assert "x_amp_1x_um" not in card["feature_columns"]      # machine-independent columns
    assert "x_vel_1x_mm_s" in card["feature_columns"]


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


def test_builtin_configs_are_valid_and_vary_the_rotor_widely():
    cfg = load_run_config(None)
    assert cfg.name == "default" and cfg.test.seed != cfg.generation.seed
    assert set(cfg.generation.presets) == {"lab", "seed001"}
    k0 = cfg.generation.randomise["k0"]
    assert k0.high / k0.low >= 50                  # first criticals over about a decade
    study = load_run_config(builtin_run_config_path("study"))
    assert study.generation.n_records >= 5000


@pytest.mark.parametrize("change, message", [
    ({"bogus": 1}, "unknown top-level key"),
    ({"features": {"probe": "shaft"}}, "features.probe"),
    ({"features": {"denoise": "magic"}}, "features.denoise"),
    ({"train": {"models": ["cnn"]}}, "must include \"feature\""),
    ({"train": {"feature": {"trees": 3}}}, "unknown parameter"),
    ({"train": {"cnn": {"denoise": "median"}}}, "train.cnn.denoise"),
    ({"train": {"cnn": {"denoise": ["universal"]}}}, "train.cnn.denoise"),
    ({"features": {"denoise": {"rule": "sure"}}}, "features.denoise"),
    ({"test": {"seed": 0}}, "must differ"),
    ({"evaluate": {"snr_db": [0, "loud"]}}, "evaluate.snr_db"),
    ({"generate": {"n_records": -1}}, "n_records"),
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
