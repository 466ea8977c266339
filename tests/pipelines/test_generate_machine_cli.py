"""``rotorfault generate --machine FILE``: a described machine's labelled dataset from the
[generate] (or, with --run-ups, [transient]) table of a run config, and clear refusals."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rotorfault.pipelines.cli import main
from rotorfault.simulate.dataset import load_dataset

ROOT = Path(__file__).resolve().parents[2]
LAB_FILE = str(ROOT / "examples" / "lab_rig.toml")
SMALL = """
[generate]
n_records = 64
shard_size = 4
seed = 5
[generate.record]
duration_s = 0.25
fs_hz = 5120.0
[transient]
n_records = 4
test_n_records = 2
profile = "run_up"
speed_ratio = [0.4, 1.3]
ramp_s = 0.6
fs_hz = 2000.0
"""


def test_generate_a_machine_dataset_with_the_configs_generate_table(tmp_path, capsys):
    cfg = tmp_path / "small.toml"
    cfg.write_text(SMALL)
    out = tmp_path / "ds"
    assert main(["generate", "--machine", LAB_FILE, "--config", str(cfg), "--n", "6",
                 "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "6 records" in text and "dataset:" in text
    ds = load_dataset(out)
    assert ds.machine == "lab rig" and len(ds) == 6 and not ds.transient
    assert ds.config.seed == 5 and ds.fs == 5120.0 and ds.n_samples == 1280
    assert ds.channels == ("disk_x", "disk_y")
    assert set(ds.fault_labels) == {"unbalance", "crack", "rub", "looseness"}
    assert "fluid" in ds.config.labels                     # the medium: known context
    good = ds.good
    assert good.size >= 5 and np.all(np.isfinite(ds.signals(good)))
    # run-ups of the config's [transient] table
    ramp = tmp_path / "ramps"
    assert main(["generate", "--machine", LAB_FILE, "--config", str(cfg), "--run-ups",
                 "--n", "2", "--out", str(ramp)]) == 0
    rd = load_dataset(ramp)
    assert rd.transient and len(rd) == 2 and rd.fs == 2000.0
    speed = np.asarray(rd.speed_hz([int(rd.good[0])]))[0]
    assert speed[-1] > 2.5 * speed[0]                   # 0.4 -> 1.3 of the critical


@pytest.mark.parametrize("argv, message", [
    (["--run-ups"], "--run-ups needs --machine"),
    (["--machine", "no_such_machine.toml"], "no_such_machine.toml"),
    (["--machine", LAB_FILE, "--n", "0"], "--n 0 must be >= 1"),
    (["--machine", LAB_FILE, "--run-ups"], "has no [transient] section"),
])
def test_generate_machine_refusals_are_one_line(tmp_path, capsys, argv, message):
    rc = main(["generate", "--out", str(tmp_path / "x"), *argv])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and message in err and len(err.splitlines()) == 1
    assert not (tmp_path / "x").exists()
