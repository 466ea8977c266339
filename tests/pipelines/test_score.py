"""`rotorfault score`: good files, every kind of bad file, streaming, and the round trip
generate -> export-csv -> score against evaluating the same records."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from rotorfault.features.dataset import dataset_features
from rotorfault.models.persistence import load
from rotorfault.models.training import feature_design
from rotorfault.pipelines.cli import main
from rotorfault.pipelines.score import load_scoring_model, score_file
from rotorfault.pipelines.vibration_csv import read_windows
from rotorfault.simulate.dataset import load_dataset

LABELS = ["unbalance", "crack", "rub", "looseness"]


@pytest.fixture(scope="module")
def exported(tiny_run, tmp_path_factory):
    """The tiny run's clean test records as CSV files with a keyphasor column."""
    root, _, _ = tiny_run
    out = tmp_path_factory.mktemp("csv") / "csv"
    assert main(["export-csv", str(root / "data" / "test"), "--out", str(out),
                 "--keyphasor"]) == 0
    return root, out, pd.read_csv(out / "labels.csv")


def _good_file(exported, k=0):
    _, out, labels = exported
    row = labels.iloc[k]
    return out / row["file"], row


def test_round_trip_export_then_score_matches_evaluating_the_dataset(exported, tmp_path):
    root, out, labels = exported
    model = load(root / "model")
    ds = load_dataset(root / "data" / "test")
    X, _, meta = feature_design(ds, dataset_features(ds))
    expected = pd.DataFrame(model.predict(X[list(model.feature_names_in_)]), columns=LABELS,
                            index=meta.index)
    for fluid in (0, 1):
        part = labels[labels["fluid"] == fluid]
        files = [str(out / f) for f in part["file"]]
        res = tmp_path / f"res{fluid}.csv"
        assert main(["score", str(root / "model"), *files, "--fluid", str(fluid),
                     "--out", str(res)]) == 0
        got = pd.read_csv(res)
        assert list(got.columns[:2 + 2 * len(LABELS)]) == (
            ["file", "speed_rpm"] + LABELS + [f"p_{lab}" for lab in LABELS])
        assert (got["speed_source"] == "keyphasor").all()
        ids = part["record_id"].to_numpy()
        np.testing.assert_array_equal(got[LABELS].to_numpy(), expected.loc[ids].to_numpy())
        # speed from the sampled keyphasor edges, as dataset_features takes it
        np.testing.assert_allclose(got["speed_rpm"], part["speed_rpm"], rtol=5e-4)
        p = got[[f"p_{lab}" for lab in LABELS]].to_numpy()
        assert np.all((p >= 0) & (p <= 1))


def test_score_prints_a_table_with_speed_faults_and_evidence(exported, capsys):
    root, _, _ = exported
    path, row = _good_file(exported)
    assert main(["score", str(root / "model"), str(path), "--rpm", str(row["speed_rpm"])]) == 0
    out = capsys.readouterr().out
    assert path.name in out and "(given)" in out and "scored 1 of 1" in out


def test_units_columns_and_fs_options_give_the_same_result(exported, tmp_path):
    root, _, _ = exported
    path, _ = _good_file(exported)
    sm = load_scoring_model(root / "model")
    base = score_file(sm, path)
    frame = pd.read_csv(path)
    um = frame.rename(columns={"t": "time", "x": "probe_x", "y": "probe_y"})
    um["probe_x"] *= 1e6
    um["probe_y"] *= 1e6
    um["probe_y"] += 250.0                                # a DC gap offset (um)
    alt = tmp_path / "um.csv"
    um.drop(columns=["time"]).to_csv(alt, index=False)
    fs = 1.0 / np.median(np.diff(frame["t"]))
    other = score_file(sm, alt, units="um", fs=fs,
                       columns={"t": "time", "x": "probe_x", "y": "probe_y",
                                "keyphasor": "keyphasor"})
    assert other.ok, other.error
    assert other.decision == base.decision
    for lab in LABELS:
        assert other.proba[lab] == pytest.approx(base.proba[lab], abs=0.02)
    assert other.speed_rpm == pytest.approx(base.speed_rpm, rel=1e-6)


def test_a_long_file_is_scored_in_windows_and_read_in_chunks(exported, tmp_path):
    root, _, _ = exported
    path, _ = _good_file(exported)
    frame = pd.read_csv(path)
    n = len(frame)
    dt = frame["t"].iloc[1] - frame["t"].iloc[0]
    long = pd.concat([frame] * 3, ignore_index=True)
    long["t"] = np.arange(len(long)) * dt
    lpath = tmp_path / "long.csv"
    long.to_csv(lpath, index=False, float_format="%.9e")
    sm = load_scoring_model(root / "model")
    res = score_file(sm, lpath)
    assert res.ok and res.n_windows == 3 and res.duration_s == pytest.approx(3 * n * dt)
    assert not res.truncated
    cut = score_file(sm, lpath, max_windows=2)
    assert cut.n_windows == 2 and cut.truncated and cut.to_dict()["truncated"]
    whole = list(read_windows(lpath, window=n))
    chunked = list(read_windows(lpath, window=n, chunk_rows=777))
    assert len(whole) == len(chunked) == 3
    for a, b in zip(whole, chunked):
        np.testing.assert_array_equal(a.x, b.x)
        np.testing.assert_array_equal(a.keyphasor, b.keyphasor)


def _bad_files(tmp_path, good: pd.DataFrame) -> dict[str, tuple[object, str]]:
    """name -> (file content or a DataFrame, expected message part)."""
    n = len(good)
    nonnum = good.astype(object)
    nonnum.loc[n // 2, "x"] = "oops"
    nan = good.copy()
    nan.loc[100:140, "y"] = np.nan
    back = good.copy()
    back.loc[50, "t"] = back.loc[48, "t"]
    jitter = good.copy()
    jitter.loc[n // 3:, "t"] += 0.6 * (good["t"].iloc[1] - good["t"].iloc[0])
    short = good.iloc[:200]
    slow = good.iloc[::12].copy()                       # fs / 12: below 20x the speed
    return {
        "empty.csv": ("", "empty"),
        "header_only.csv": ("t,x,y\n", "no data rows"),
        "missing.csv": (good.drop(columns=["y"]), "missing column"),
        "nonnumeric.csv": (nonnum, "is not a number"),
        "nanrun.csv": (nan, "missing or non-finite"),
        "backwards.csv": (back, "not increasing"),
        "nonuniform.csv": (jitter, "not uniform"),
        "short.csv": (short, "too short"),
        "slow.csv": (slow, "too low"),
    }


def test_each_bad_file_gives_one_line_and_the_others_are_scored(exported, tmp_path, capsys):
    root, _, _ = exported
    path, _ = _good_file(exported)
    good = pd.read_csv(path)
    bad = _bad_files(tmp_path, good)
    files = []
    for name, (content, _) in bad.items():
        p = tmp_path / name
        if isinstance(content, str):
            p.write_text(content)
        else:
            content.to_csv(p, index=False)
        files.append(str(p))
    res = tmp_path / "res.json"
    code = main(["score", str(root / "model"), str(path), *files, "--out", str(res)])
    assert code == 1
    err = [e for e in capsys.readouterr().err.splitlines()
           if e.startswith("rotorfault score:")]
    assert len(err) == len(bad)
    for name, (_, message) in bad.items():
        line = next((e for e in err if name in e), None)
        assert line is not None and message in line, (name, line)
    results = json.loads(res.read_text())["results"]
    assert [r["ok"] for r in results] == [True] + [False] * len(bad)
    assert results[0]["decision"] and results[0]["speed_source"] == "keyphasor"


@pytest.mark.parametrize("model_kind", ["not_a_model", "cnn"])
def test_a_model_that_cannot_score_files_is_a_usage_error(exported, tmp_path, capsys,
                                                           model_kind):
    root, _, _ = exported
    path, _ = _good_file(exported)
    model = tmp_path / "fake"
    if model_kind == "not_a_model":
        model.mkdir()
        (model / "model.skops").write_text("nope")
        message = "not a rotorfault model"
    else:
        model = root / "model_cnn"
        message = "needs a feature model"
    assert main(["score", str(model), str(path)]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1


def test_a_missing_file_and_bad_options(exported, tmp_path, capsys):
    root, _, _ = exported
    path, _ = _good_file(exported)
    assert main(["score", str(root / "model"), str(path), str(tmp_path / "nope.csv")]) == 1
    assert "no such file" in capsys.readouterr().err
    assert main(["score", str(root / "model"), str(path), "--out", "x.txt"]) == 2
    assert main(["score", str(root / "model"), str(path), "--rpm", "-5"]) == 2
    assert "rpm" in capsys.readouterr().err
    assert main(["score", str(root / "model"), str(path), "--columns", "q=time"]) == 2
    assert "unknown column role" in capsys.readouterr().err


def _csv(path, text):
    path.write_text(text)
    return path


def test_reader_tolerates_header_spaces_bom_and_crlf(tmp_path):
    t = np.arange(50) / 1000.0
    body = "".join(f"{a:.4f}, {np.sin(a * 60):.6e}, {np.cos(a * 60):.6e}\r\n" for a in t)
    p = _csv(tmp_path / "a.csv", "\ufeff t , x , y \r\n" + body)
    (w,) = read_windows(p, window=50)
    assert w.fs == pytest.approx(1000.0) and w.x.size == 50
    np.testing.assert_allclose(w.y, np.cos(t * 60), atol=1e-6)


def test_reader_checks_fs_against_the_time_column_and_time_across_chunks(tmp_path):
    t = np.arange(400) / 1000.0
    frame = pd.DataFrame({"t": t, "x": np.sin(t), "y": np.cos(t)})
    frame.to_csv(tmp_path / "ok.csv", index=False)
    with pytest.raises(ValueError, match="disagrees with the t column"):
        list(read_windows(tmp_path / "ok.csv", fs=2000.0, window=100))
    assert len(list(read_windows(tmp_path / "ok.csv", fs=1000.0, window=100))) == 4
    back = frame.copy()
    back.loc[200:, "t"] -= 0.05                       # jumps back exactly at a chunk boundary
    back.to_csv(tmp_path / "back.csv", index=False)
    with pytest.raises(ValueError, match="not increasing at row 202"):
        list(read_windows(tmp_path / "back.csv", window=100, chunk_rows=200))


def test_a_dead_keyphasor_falls_back_to_the_estimate_and_rpm_ignores_it(exported, tmp_path):
    root, _, _ = exported
    path, row = _good_file(exported)
    frame = pd.read_csv(path)
    frame["keyphasor"] = 0.0
    dead = tmp_path / "dead.csv"
    frame.to_csv(dead, index=False)
    sm = load_scoring_model(root / "model")
    res = score_file(sm, dead)
    assert res.ok and res.speed_source.startswith("estimated (keyphasor unusable")
    frame["keyphasor"] = np.nan
    frame.to_csv(dead, index=False)
    assert score_file(sm, dead, rpm=float(row["speed_rpm"])).ok
    assert "keyphasor" in score_file(sm, dead).error


def test_a_wrong_time_unit_is_caught_before_scoring(exported, tmp_path):
    root, _, _ = exported
    path, _ = _good_file(exported)
    frame = pd.read_csv(path)
    frame["t"] *= 1000.0                               # milliseconds
    ms = tmp_path / "ms.csv"
    frame.to_csv(ms, index=False)
    res = score_file(load_scoring_model(root / "model"), ms)
    assert not res.ok and "too low for this model" in res.error and res.proba == {}


def test_an_empty_directory_is_reported_and_the_rest_scored(exported, tmp_path, capsys):
    root, _, _ = exported
    path, _ = _good_file(exported)
    (tmp_path / "empty").mkdir()
    assert main(["score", str(root / "model"), str(tmp_path / "empty"), str(path)]) == 1
    captured = capsys.readouterr()
    assert "holds no .csv files" in captured.err and "scored 1 of 1" in captured.out


def test_a_file_at_another_sample_rate_is_resampled_to_the_models(exported, tmp_path, capsys):
    """The wavelet-packet bands are in Hz, so a file recorded at twice the model's rate is
    brought down to it first; its decisions are the original file's."""
    from scipy.signal import resample_poly

    root, _, _ = exported
    path, _ = _good_file(exported)
    frame = pd.read_csv(path)
    dt = frame["t"].iloc[1] - frame["t"].iloc[0]
    fast = pd.DataFrame({"t": np.arange(2 * len(frame)) * dt / 2,
                         "x": resample_poly(frame["x"].to_numpy(), 2, 1),
                         "y": resample_poly(frame["y"].to_numpy(), 2, 1),
                         "keyphasor": np.repeat(frame["keyphasor"].to_numpy(), 2)})
    fpath = tmp_path / "fast.csv"
    fast.to_csv(fpath, index=False, float_format="%.9e")
    sm = load_scoring_model(root / "model")
    base, res = score_file(sm, path), score_file(sm, fpath)
    assert base.ok and res.ok, res.error
    assert base.features_fs_hz == base.fs_hz == pytest.approx(sm.fs_hz)
    assert res.fs_hz == pytest.approx(2 * sm.fs_hz) and res.features_fs_hz == pytest.approx(
        sm.fs_hz)
    assert res.decision == base.decision
    # measured: probabilities within 0.057 of the original file's (the tiny run's model,
    # trained with its noise-free copies; 0.010 before them): resampling moves the features
    # by its passband ripple, and a model of a few dozen records has steep probabilities
    assert max(abs(res.proba[k] - base.proba[k]) for k in LABELS) < 0.08
    assert main(["score", str(root / "model"), str(fpath)]) == 0
    assert "resampled to the model's sample rate: fast.csv" in capsys.readouterr().out
    frame["t"] /= 100.0                              # a time column in the wrong unit
    wrong = tmp_path / "wrong.csv"
    frame.to_csv(wrong, index=False, float_format="%.9e")
    bad = score_file(sm, wrong)
    assert not bad.ok and "too high for this model" in bad.error


def test_an_estimated_speed_carries_its_confidence_and_a_low_one_is_flagged(exported,
                                                                               tmp_path,
                                                                               capsys):
    root, _, labels = exported
    # a healthy record (no crack 2X, rub or looseness sub-harmonics to compete with 1X)
    faults = [c for c in ("unbalance", "crack", "rub", "looseness") if c in labels.columns]
    healthy = [k for k in range(len(labels))
               if not labels.iloc[k][[f for f in faults if f != "unbalance"]].any()]
    path, row = _good_file(exported, healthy[0] if healthy else 0)
    frame = pd.read_csv(path).drop(columns=["keyphasor"])
    plain = tmp_path / "plain.csv"
    frame.to_csv(plain, index=False, float_format="%.9e")
    # a forward 0.5X stronger than 1X and as forward (oil-film period doubling): the
    # estimate is half the speed, with a low confidence and the true speed as the runner-up
    # (at 1.6 times the record's speed, so that half of it holds the revolutions the model needs)
    rpm = 1.6 * float(row["speed_rpm"])
    fr = rpm / 60.0
    t = frame["t"].to_numpy()
    w = 2 * np.pi * fr * t
    amb = frame.copy()
    amb["x"] = 40e-6 * (np.cos(w) + 1.3 * np.cos(w / 2 + 0.9) + 0.1 * np.cos(1.5 * w))
    amb["y"] = 40e-6 * (np.sin(w) + 1.3 * np.sin(w / 2 + 0.9) + 0.1 * np.sin(1.5 * w)) - 1e-4
    ambiguous = tmp_path / "ambiguous.csv"
    amb.to_csv(ambiguous, index=False, float_format="%.9e")
    sm = load_scoring_model(root / "model")
    good = score_file(sm, plain)
    assert good.ok and good.speed_source == "estimated"
    # within 0.5 %, the bench_speed criterion (95 % of simulated records meet it)
    assert good.speed_rpm == pytest.approx(row["speed_rpm"], rel=5e-3)
    assert 0.5 <= good.speed_confidence <= 1 and not good.low_confidence_speed
    assert good.speed_note() == ""
    low = score_file(sm, ambiguous)
    assert low.ok, low.error
    assert low.speed_rpm == pytest.approx(rpm / 2, rel=5e-3)    # not rpm, nor rpm / 3
    assert low.low_confidence_speed and low.speed_confidence < 0.5
    assert low.speed_alternative_rpm == pytest.approx(rpm, rel=5e-3)
    note = low.speed_note()
    assert note.startswith("low-confidence speed estimate") and f"{rpm:.0f} rpm also" in note
    given = score_file(sm, ambiguous, rpm=rpm)
    assert np.isnan(given.speed_confidence) and not given.low_confidence_speed
    # in the CSV and JSON results: added after the existing columns and keys
    out = tmp_path / "res.csv"
    assert main(["score", str(root / "model"), str(path), str(plain), str(ambiguous),
                 "--out", str(out)]) == 0
    got = pd.read_csv(out, keep_default_na=False, na_values=[""])
    assert list(got.columns[-6:]) == ["speed_source", "n_windows", "evidence", "error",
                                      "speed_confidence", "speed_note"]
    assert np.isnan(got["speed_confidence"][0])                   # keyphasor: not estimated
    assert got["speed_confidence"][1] == pytest.approx(good.speed_confidence, abs=1e-3)
    assert got["speed_note"].fillna("").tolist() == ["", "", note]
    out_json = tmp_path / "res.json"
    capsys.readouterr()
    assert main(["score", str(root / "model"), str(ambiguous), "--out", str(out_json)]) == 0
    assert f"note: ambiguous.csv: {note}" in capsys.readouterr().out    # said on the terminal
    (result,) = json.loads(out_json.read_text())["results"]
    assert result["low_confidence_speed"] is True and result["speed_note"] == note
    assert result["speed_confidence"] == pytest.approx(low.speed_confidence)
    assert {"speed_rpm", "speed_source", "faults", "proba"} <= set(result)


def test_score_says_when_it_compiles_its_kernels_first(exported, capsys, monkeypatch):
    from rotorfault.features import kernel_cache

    root, _, _ = exported
    path, row = _good_file(exported)
    args = ["score", str(root / "model"), str(path), "--rpm", str(row["speed_rpm"])]
    for compiled in (False, True, None):
        monkeypatch.setattr(kernel_cache, "feature_kernels_compiled", lambda c=compiled: c)
        assert main(args) == 0
        err = capsys.readouterr().err
        assert ("compiling the feature kernels, once after an install" in err) is (
            compiled is False), (compiled, err)
