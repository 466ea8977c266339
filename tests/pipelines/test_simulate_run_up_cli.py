"""``rotorfault simulate --run-up``: the CSV of a run-up or coast-down, and clear refusals."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from rotorfault.pipelines.cli import main


def test_run_up_writes_time_probe_and_speed_columns(tmp_path, capsys):
    out = tmp_path / "run.csv"
    rc = main(["simulate", "--preset", "lab", "--run-up", "2000:2600", "--ramp-s", "0.5",
               "--unbalance-um", "5", "--crack-depth", "0.5", "--fs", "2000", "--keyphasor",
               "--transient", "0.3", "--out", str(out)])
    assert rc == 0
    assert "run-up 2000 -> 2600 rpm" in capsys.readouterr().out
    df = pd.read_csv(out)
    assert list(df.columns) == ["t", "x", "y", "speed_rpm", "keyphasor"]
    assert len(df) == 1000
    np.testing.assert_allclose(df["t"], np.arange(1000) / 2000.0, atol=1e-7)
    # a linear ramp in rpm: 2000 + 1200 rpm/s t
    np.testing.assert_allclose(df["speed_rpm"], 2000.0 + 1200.0 * df["t"], rtol=1e-9)
    # one keyphasor pulse per revolution: the revolutions of the ramp, int rpm dt / 60
    revs = (2000.0 * 0.5 + 0.5 * 1200.0 * 0.5**2) / 60.0
    rises = int((np.diff(df["keyphasor"].to_numpy()) > 0).sum()) + int(df["keyphasor"][0] > 0)
    assert abs(rises - revs) <= 1
    # the disk hangs below the bearing line (the sag is the DC of a probe's gap)
    assert df["y"].mean() < -50e-6 and np.all(np.isfinite(df[["x", "y"]]))


def test_coast_down_linear_and_exponential(tmp_path):
    lin = tmp_path / "down.csv"
    assert main(["simulate", "--preset", "lab", "--run-up", "3000:2400", "--ramp-s", "0.4",
                 "--fs", "2000", "--transient", "0.3", "--out", str(lin)]) == 0
    df = pd.read_csv(lin)
    assert list(df.columns) == ["t", "x", "y", "speed_rpm"]
    assert df["speed_rpm"].iloc[0] == 3000.0 and np.all(np.diff(df["speed_rpm"]) < 0)
    exp = tmp_path / "exp.csv"
    assert main(["simulate", "--preset", "seed001", "--run-up", "6000:4000",
                 "--coast-down-tau-s", "0.5", "--fs", "5000", "--out", str(exp)]) == 0
    de = pd.read_csv(exp)
    np.testing.assert_allclose(de["speed_rpm"], 6000.0 * np.exp(-de["t"] / 0.5), rtol=1e-6)
    assert len(de) == round(0.5 * np.log(1.5) * 5000)


def test_steady_simulate_still_writes_t_x_y(tmp_path):
    out = tmp_path / "steady.csv"
    assert main(["simulate", "--preset", "lab", "--speed-rpm", "2000", "--duration", "0.1",
                 "--fs", "2000", "--out", str(out)]) == 0
    assert list(pd.read_csv(out).columns) == ["t", "x", "y"]


@pytest.mark.parametrize(("args", "message"), [
    (["--run-up", "2000"], "--run-up='2000' must be FROM:TO"),
    (["--run-up", "2000:abc"], "must be FROM:TO"),
    (["--run-up", "2000:3000:4000"], "must be FROM:TO"),
    (["--run-up=-100:3000"], "two positive speeds"),
    (["--run-up", "0:3000"], "two positive speeds"),
    (["--run-up", "2000:2000"], "FROM equals TO"),
    (["--run-up", "2000:3000", "--ramp-s", "0"], "--ramp-s=0.0 must be a positive"),
    (["--run-up", "2000:3000", "--ramp-s", "-2"], "--ramp-s=-2.0 must be a positive"),
    (["--run-up", "2000:3000"], "--run-up needs --ramp-s"),
    (["--run-up", "2000:3000", "--ramp-s", "1", "--speed-rpm", "3000"], "exactly one of"),
    ([], "exactly one of --speed-rpm"),
    (["--speed-rpm", "3000", "--ramp-s", "1"], "--ramp-s needs --run-up"),
    (["--run-up", "2000:3000", "--ramp-s", "1", "--duration", "2"], "--duration applies"),
    (["--run-up", "2000:3000", "--coast-down-tau-s", "1"], "has FROM < TO"),
    (["--run-up", "3000:2000", "--coast-down-tau-s", "1", "--ramp-s", "1"], "give one of"),
    (["--run-up", "3000:2000", "--coast-down-tau-s", "0"], "--coast-down-tau-s=0.0"),
    (["--run-up", "2000:9000", "--ramp-s", "1000"], "more than 600 s"),
    (["--run-up", "2000:9000", "--ramp-s", "1", "--fs", "1000"], "fs_hz=1000 is too low"),
    (["--preset", "seed001", "--run-up", "1000:6000", "--ramp-s", "1"],
     "goes below 1764 rpm"),
    (["--preset", "lab", "--bearing", "oil_film", "--run-up", "50:3000", "--ramp-s", "1"],
     "oil-film bearings support"),
])
def test_bad_run_up_input_exits_2_with_one_line(tmp_path, capsys, args, message):
    preset = [] if "--preset" in args else ["--preset", "lab"]
    out = tmp_path / "x.csv"
    rc = main(["simulate", *preset, *args, "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2
    assert message in err and err.count("\n") == 1, err
    assert not out.exists()
