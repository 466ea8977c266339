"""The transient part of ``rotorfault run`` ([transient] in the run config) and ``rotorfault
score`` of run-up files: config checks, a tiny end-to-end run (model_transient with its card,
the report section), and score reading a run-up CSV as a transient."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest

from rotorfault.models.persistence import read_card
from rotorfault.models.transient_training import TRAIN_SNR_DRAWS
from rotorfault.pipelines.cli import main
from rotorfault.pipelines.run import run_pipeline
from rotorfault.pipelines.run_config import (
    builtin_run_config_path,
    load_run_config,
    parse_run_config,
)
from rotorfault.pipelines.score import load_scoring_model, results_frame, score_file
from rotorfault.pipelines.score_transient import file_speed_profile
from rotorfault.simulate import make_record
from rotorfault.simulate.config import ConfigError
from rotorfault.simulate.presets import get_preset
from rotorfault.simulate.run_up import simulate_run_up
from rotorfault.simulate.speed_profile import linear_ramp

#: Seconds, not minutes: short steady records, 1 s run-ups at 2 kHz, few trees.
TINY = {
    "name": "tinytransient", "seed": 0,
    "generate": {"n_records": 32, "shard_size": 32, "presets": ["lab"], "max_attempts": 2,
                 "record": {"duration_s": 0.5, "fs_hz": 5000.0},
                 "speed": {"ratio": [0.5, 1.3]}, "overrides": {"transient_s": 0.4},
                 "randomise": {"k0": [0.8, 1.25]}},
    "test": {"seed": 1, "n_records": 16},
    "transient": {"n_records": 32, "test_n_records": 16, "shard_size": 32, "ramp_s": 1.0,
                  "fs_hz": 2000.0},
    "features": {"probe": "disk", "denoise": "none"},
    "train": {"models": ["feature"], "feature": {"max_iter": 15}},
    "evaluate": {"snr_db": [10, "clean"], "top_features": 2},
}
WC = get_preset("lab").first_critical_speed


def _table(**transient):
    t = json.loads(json.dumps(TINY))
    t["transient"].update(transient)
    return t


@pytest.mark.parametrize(("section", "says"), [
    ({"n_record": 3}, "[transient]: unknown key(s) n_record"),
    ({"seed": 5, "test_seed": 5}, "transient.test_seed=5 must differ from transient.seed"),
    ({"n_records": 0}, "transient.n_records=0 must be an integer >= 1"),
    ({"ramp_s": -2.0}, "transient.ramp_s=-2.0 is outside the allowed range"),
    ({"profile": "sweep"}, "transient.profile='sweep' is not one of run_up, coast_down"),
])
def test_bad_transient_run_section_is_one_line(section, says):
    with pytest.raises(ConfigError) as err:
        parse_run_config(_table(**section))
    assert says in str(err.value) and "\n" not in str(err.value)


def test_transient_sets_have_their_own_seeds_and_the_scenarios_of_generate():
    cfg = parse_run_config(_table())
    assert cfg.transient.seed == 10 and cfg.transient_test.seed == 11
    assert cfg.transient.transient.ramp_s == 1.0 and cfg.transient.n_records == 32
    assert cfg.transient.presets == cfg.generation.presets
    assert cfg.transient.randomise == cfg.generation.randomise
    assert parse_run_config({k: v for k, v in TINY.items() if k != "transient"}).transient is None


def test_builtin_transient_config_is_small_and_valid():
    cfg = load_run_config(builtin_run_config_path("transient"))
    assert cfg.transient is not None and cfg.transient.n_records <= 320
    # run-up samples per record bound the transient part's cost (9 s at 2 kHz: 243 s of steps
    # on 2 cores beside a benchmark)
    tr = cfg.transient.transient
    assert tr.fs_hz <= 2000.0 and tr.ramp_s * tr.fs_hz <= 18_000


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "tinytransient"
    metrics = run_pipeline(parse_run_config(_table()), out, progress=False, log=lambda s: None)
    return metrics, out


def _run_up_csv(path, *, crack=False, keyphasor=False, ramp=(0.3, 1.5)):
    rec = make_record("lab", omega=WC, unbalance_e=20e-6, transient_s=0.4, crack=crack)
    res = simulate_run_up(rec, linear_ramp(ramp[0] * WC, ramp[1] * WC, 1.5), fs=5000.0)
    frame = pd.DataFrame({"t": res.t, "x": res.channel("disk_x"), "y": res.channel("disk_y")})
    if keyphasor:
        frame["keyphasor"] = res.keyphasor()
    else:
        frame["speed_rpm"] = res.speed_rpm
    frame.to_csv(path, index=False)
    return path


def test_tiny_run_writes_the_transient_model_and_report_section(tiny_run):
    metrics, out = tiny_run
    card = read_card(out / "model_transient")
    assert card["kind"] == "transient"
    assert card["trained_on"]["transient"]["ramp_s"] == 1.0
    assert "tr_2x_half_crit" in card["feature_columns"]
    assert "tr_resonance_shift" not in card["feature_columns"]     # a scorer does not know it
    tr = metrics["transient"]
    assert tr["n_train"] >= 10 and tr["n_test"] >= 1
    assert set(tr["transient_model"]["per_label"]) == {"unbalance", "crack", "rub",
                                                       "looseness"}
    assert set(tr["steady_model"]["per_label"]) == set(tr["transient_model"]["per_label"])
    assert "10" in tr["transient_model"]["label_accuracy_by_snr"]
    assert json.loads((out / "metrics.json").read_text())["transient"]["ramp_s"] == 1.0

    def refuse(name):
        raise AssertionError(f"eval/transient.json holds {name}: not strict JSON")

    evaluation = json.loads((out / "eval" / "transient.json").read_text(),
                            parse_constant=refuse)
    assert set(evaluation["per_label"]) == set(tr["transient_model"]["per_label"])
    # the run-up test set carries its twins: d' of each present fault, PoD and a90
    vis = evaluation["visibility"]
    assert vis["labels"] and set(vis["labels"]) <= {"crack", "rub", "looseness"}
    for res in vis["labels"].values():
        assert {"a90", "false_alarm_rate", "pod_curve"} <= set(res)
        assert sum(b["n"] for b in res["pod_curve"]) == res["n_present"]
    assert {"10", "clean"} <= set(vis["exact_match_visible"])
    # every training run-up at TRAIN_SNR_DRAWS SNRs and once clean, grouped by record
    trained = card["trained_on"]
    assert trained["n_rows"] == trained["n_records"] * (TRAIN_SNR_DRAWS + 1)
    assert trained["n_records"] == tr["n_train"]
    html = (out / "report.html").read_text()
    assert 'id="transient"' in html and "transient model (run-ups)" in html
    assert "Run-ups against what the physics makes visible" in html
    assert (out / "data" / "transient_test" / "metadata.parquet").exists()
    assert {"generate_transient_train", "train_transient"} <= set(metrics["timings_s"])


def test_score_reads_a_run_up_as_transient(tiny_run, tmp_path):
    _, out = tiny_run
    model = load_scoring_model(out / "model_transient")
    assert model.kind == "transient"
    for name, kp in (("speed.csv", False), ("kp.csv", True)):
        res = score_file(model, _run_up_csv(tmp_path / name, keyphasor=kp))
        assert res.ok, res.error
        assert res.mode == "transient" and res.n_windows == 1
        assert set(res.proba) == {"unbalance", "crack", "rub", "looseness"}
        # a 1.5 s ramp through the critical shifts the 1X peak up by some 10 %
        assert res.critical_rpm == pytest.approx(WC * 60 / (2 * math.pi), rel=0.15)
    frame = results_frame([res])
    assert frame["mode"].tolist() == ["transient"]
    # a steady file is refused by a transient model, in one line
    steady = _run_up_csv(tmp_path / "flat.csv", ramp=(1.0, 1.02))
    bad = score_file(model, steady)
    assert not bad.ok and "not a transient" in bad.error and "\n" not in bad.error


def test_steady_model_says_the_file_is_a_transient(tiny_run, tmp_path, capsys):
    _, out = tiny_run
    path = _run_up_csv(tmp_path / "ru.csv")
    res = score_file(load_scoring_model(out / "model"), path)
    assert res.ok and res.mode == "steady-windows"
    assert "is a transient (run-up" in res.mode_note and "\n" not in res.mode_note
    rc = main(["score", str(out / "model"), str(path)])
    said = capsys.readouterr().out
    assert rc == 0 and "is a transient (run-up" in said
    rc = main(["score", str(out / "model_transient"), str(path)])
    said = capsys.readouterr().out
    assert rc == 0 and "was read as a transient" in said


def test_file_speed_profile_reads_the_change_over_the_file(tmp_path):
    prof = file_speed_profile(_run_up_csv(tmp_path / "a.csv"))
    assert prof["source"] == "speed_rpm" and prof["transient"]
    assert prof["last_rpm"] > 3 * prof["first_rpm"]
    n = 4000
    pd.DataFrame({"t": np.arange(n) / 5000.0, "x": np.zeros(n), "y": np.zeros(n)}).to_csv(
        tmp_path / "b.csv", index=False)
    assert file_speed_profile(tmp_path / "b.csv") is None
