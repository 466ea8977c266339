"""Scale-out on a local Dask cluster started by the test: generation writes the same dataset
bit for bit, and scoring gives the same results as in-process."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from rotorfault.pipelines.cli import main
from rotorfault.pipelines.score import score_files
from rotorfault.simulate.config import parse_config
from rotorfault.simulate.dataset import generate_dataset, load_dataset

distributed = pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None, silence_logs=40) as lc:
        yield lc.scheduler_address




def test_generate_on_dask_writes_the_same_dataset(cluster, tmp_path, tiny_table, capsys,
                                                  write_toml):
    local = generate_dataset(tmp_path / "local", parse_config(tiny_table))
    cfg = write_toml(tmp_path / "tiny.toml", tiny_table)
    assert main(["generate", "--out", str(tmp_path / "dask"), "--config", str(cfg),
                 "--scheduler", cluster]) == 0
    remote = load_dataset(tmp_path / "dask")
    assert remote.info["fingerprint"] == local.info["fingerprint"]
    np.testing.assert_array_equal(remote.signals(np.arange(len(remote)), allow_flagged=True),
                                  local.signals(np.arange(len(local)), allow_flagged=True))
    pd.testing.assert_frame_equal(remote.metadata, local.metadata)


def test_score_on_dask_matches_scoring_here(cluster, tiny_run, tmp_path):
    root, _, _ = tiny_run
    out = tmp_path / "csv"
    assert main(["export-csv", str(root / "data" / "test"), "--out", str(out)]) == 0
    files = sorted(out.glob("record-*.csv"))[:4]
    here = score_files(root / "model", files)
    there = score_files(root / "model", files, scheduler=cluster)
    assert [r.to_dict() for r in there] == [r.to_dict() for r in here]
    assert all(r.ok and r.speed_source == "estimated" for r in there)


def test_an_unreachable_scheduler_is_a_clear_error(tmp_path, tiny_table, capsys, write_toml):
    cfg = write_toml(tmp_path / "tiny.toml", tiny_table)
    assert main(["generate", "--out", str(tmp_path / "d"), "--config", str(cfg),
                 "--scheduler", "tcp://127.0.0.1:9"]) == 2
    assert "cannot reach the Dask scheduler" in capsys.readouterr().err
