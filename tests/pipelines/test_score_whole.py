"""Scoring a steady file longer than one record: its windows joined into one record when they
are one steady motion (`score_whole`), window by window otherwise or on request."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from rotorfault.features.dataset import PRESET_PLANE_PAIR, probe_pair
from rotorfault.features.plane_ratios import two_plane_features
from rotorfault.features.table import extract_features
from rotorfault.pipelines.cli import main
from rotorfault.pipelines.csv_io import probe_xy, write_record_csv
from rotorfault.pipelines.score import load_scoring_model, score_file
from rotorfault.pipelines.score_whole import (
    COHERENT_PHASE_RAD,
    coherent_windows,
    window_phases,
)
from rotorfault.simulate.dataset import load_dataset
from rotorfault.simulate.records import simulate_records
from rotorfault.simulate.training_twins import preset_record_from_row

WINDOWS = 3


@pytest.fixture(scope="module")
def long_record(tiny_run, tmp_path_factory):
    """One of the tiny run's test records simulated for three record lengths (noise-free),
    its planes as the run's model reads them, written as CSV with a keyphasor."""
    root, _, _ = tiny_run
    ds = load_dataset(root / "data" / "test")
    row = ds.metadata[ds.metadata["good"]].iloc[0]
    rec = preset_record_from_row(row)
    sim = simulate_records([{**rec, "max_dt": float(row["dt_s"])}], fs=ds.fs,
                           duration_s=WINDOWS * ds.n_samples / ds.fs)
    sig = np.asarray(sim.signals[0], dtype=float)
    sm = load_scoring_model(root / "model")
    planes = probe_pair(PRESET_PLANE_PAIR) if sm.planes == 2 else ("disk",)
    xy = [probe_xy(sig, p, channels=ds.channels) for p in planes]
    path = tmp_path_factory.mktemp("long") / "long.csv"
    t = np.arange(sig.shape[-1]) / ds.fs
    write_record_csv(path, t, *xy[0], keyphasor=sim.keyphasor(0),
                     second_plane=xy[1] if len(xy) == 2 else None)
    return sm, path, np.stack([c for pair in xy for c in pair]), ds.fs, float(row["speed_rpm"])


def _predict(sm, planes, fs, speed_hz):
    feats = (two_plane_features(planes[None], fs, speed_hz) if sm.planes == 2
             else extract_features(planes[None], fs, speed=speed_hz))
    X = feats.assign(fluid=0.0)[list(sm.model.feature_names_in_)]
    return sm.model.predict_proba(X)[0]


def test_a_steady_file_is_read_whole_as_one_record(long_record):
    sm, path, planes, fs, rpm = long_record
    res = score_file(sm, path, rpm=rpm)
    assert res.ok, res.error
    assert res.read == "whole" and res.read_note == "" and res.n_windows == WINDOWS
    assert res.to_dict()["read"] == "whole"
    expected = _predict(sm, planes[:, : WINDOWS * (planes.shape[1] // WINDOWS)], fs, rpm / 60)
    np.testing.assert_allclose([res.proba[lab] for lab in res.labels], expected, atol=1e-9)
    # the keyphasor's speed over the whole file, and an estimate over all of it, join too
    by_key = score_file(sm, path)
    assert by_key.read == "whole" and by_key.speed_source == "keyphasor"
    assert by_key.speed_rpm == pytest.approx(rpm, rel=1e-4)


def test_windows_on_request_average_the_windows_probabilities(long_record):
    sm, path, planes, fs, rpm = long_record
    res = score_file(sm, path, rpm=rpm, read="windows")
    assert res.ok and res.read == "windows" and res.n_windows == WINDOWS
    n = planes.shape[1] // WINDOWS
    per = [_predict(sm, planes[:, k * n:(k + 1) * n], fs, rpm / 60) for k in range(WINDOWS)]
    np.testing.assert_allclose([res.proba[lab] for lab in res.labels], np.mean(per, axis=0),
                               atol=1e-9)


def test_a_speed_off_by_half_a_percent_is_read_window_by_window(long_record):
    sm, path, _, _, rpm = long_record
    res = score_file(sm, path, rpm=rpm * 1.005)
    assert res.ok and res.read == "windows"
    assert "1X phase moves" in res.read_note


def test_spliced_copies_of_a_record_are_not_one_motion(long_record, tmp_path):
    """Three copies of the first window end to end: the same speed in each window, but not
    over the file (its keyphasor's pulses come irregularly at the splices), and at the true
    speed the 1X jumps in phase at every splice."""
    sm, path, _, _, rpm = long_record
    frame = pd.read_csv(path)
    n = len(frame) // WINDOWS
    spliced = pd.concat([frame.iloc[:n]] * WINDOWS, ignore_index=True)
    spliced["t"] = frame["t"].iloc[: len(spliced)].to_numpy()
    out = tmp_path / "spliced.csv"
    spliced.to_csv(out, index=False, float_format="%.9e")
    res = score_file(sm, out)
    assert res.ok and res.read == "windows" and "is not its windows'" in res.read_note
    given = score_file(sm, out, rpm=rpm)
    assert given.ok and given.read == "windows" and "1X phase moves" in given.read_note


def test_phases_and_the_coherence_rule():
    fs, f, n = 1000.0, 12.0, 1000          # whole revolutions a window: no leakage
    t = np.arange(4 * n) / fs
    x = np.cos(2 * np.pi * f * t + 0.4) + 0.2 * np.cos(2 * np.pi * 2 * f * t)
    ph, amp = window_phases(np.stack([x, 0.5 * x]), fs, f, n)
    np.testing.assert_allclose(ph, 0.4, atol=1e-9)
    np.testing.assert_allclose(amp[:, 0], 1.0, atol=1e-9)
    assert coherent_windows(np.stack([x, 0.5 * x]), fs, f, n) == (True, "")
    # a speed error that turns the outer windows just past the limit is refused
    df = 1.05 * COHERENT_PHASE_RAD / (2 * np.pi * 1.5)      # windows at 0.5 .. 3.5 s
    ok, why = coherent_windows(np.cos(2 * np.pi * (f + df) * t)[None], fs, f, n)
    assert not ok and "deg" in why
    ok, _ = coherent_windows(np.cos(2 * np.pi * (f + 0.9 * df) * t)[None], fs, f, n)
    assert ok
    # no 1X at all (a flat channel): nothing keeps the windows in phase
    assert coherent_windows(np.zeros((1, 4 * n)), fs, f, n)[0] is False


@pytest.mark.parametrize("kwargs, match", [
    (dict(window=7), "window"), (dict(window=1000, n=3500), "window"),
    (dict(speed_hz=-1.0), "speed_hz"), (dict(fs=math.inf), "fs"),
])
def test_window_phases_refuses_bad_arguments(kwargs, match):
    n = kwargs.pop("n", 4000)
    args = dict(fs=1000.0, speed_hz=12.5, window=1000) | kwargs
    with pytest.raises(ValueError, match=match):
        window_phases(np.ones((1, n)), **args)


def test_read_is_validated_and_offered_on_the_command_line(long_record, tmp_path, capsys):
    sm, path, _, _, _ = long_record
    with pytest.raises(ValueError, match="read="):
        score_file(sm, path, read="all")
    out = tmp_path / "res.csv"
    assert main(["score", sm.path, str(path), "--read", "windows", "--out", str(out)]) == 0
    got = pd.read_csv(out)
    assert got["read"].tolist() == ["windows"] and got["n_windows"].tolist() == [WINDOWS]
    with pytest.raises(SystemExit):
        main(["score", sm.path, str(path), "--read", "all"])
    assert "--read" in capsys.readouterr().err
