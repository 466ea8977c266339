"""A tiny end-to-end run, made once per session and shared by the run and score tests."""

from __future__ import annotations

import copy

import pytest

from rotorfault.pipelines.run import run_pipeline
from rotorfault.pipelines.run_config import parse_run_config

#: A run config that finishes in well under a minute: one preset, short records, few trees,
#: a CNN of two epochs (on denoised waveforms).  Its figures only show the mechanics, not
#: model quality.
TINY_RUN = {
    "name": "tinyrun",
    "seed": 0,
    "generate": {
        "n_records": 64, "shard_size": 32, "presets": ["lab"], "max_attempts": 2,
        "record": {"duration_s": 0.5, "fs_hz": 5000.0},
        "speed": {"ratio": [0.5, 1.3]},
        "overrides": {"transient_s": 0.4},
    },
    "test": {"seed": 1, "n_records": 32},
    "train": {"feature": {"max_iter": 40, "balance_context": True},
              "cnn": {"epochs": 2, "width": 8, "denoise": "universal"}},
    "evaluate": {"snr_db": [0, 20, "clean"], "top_features": 3},
}


def tiny_run_table() -> dict:
    return copy.deepcopy(TINY_RUN)


@pytest.fixture
def run_table():
    """A fresh copy of the tiny run config table (a function, for several copies)."""
    return tiny_run_table


@pytest.fixture(scope="session")
def tiny_run(tmp_path_factory):
    """``(run_dir, metrics, log lines)`` of the tiny run."""
    root = tmp_path_factory.mktemp("run") / "tinyrun"
    lines: list[str] = []
    metrics = run_pipeline(parse_run_config(tiny_run_table()), root, log=lines.append,
                           progress=False)
    return root, metrics, lines
