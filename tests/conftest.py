"""Shared fixtures: tiny, fast generation configs."""

from __future__ import annotations

import pytest

from rotorfault.simulate.config import parse_config

#: A small config for mechanics tests (determinism, resume, storage); short transients make it
#: fast, so its records are not for physics checks.
TINY = {
    "name": "tiny",
    "seed": 7,
    "n_records": 12,
    "shard_size": 5,
    "presets": ["lab"],
    "max_attempts": 2,
    "record": {"duration_s": 0.1, "fs_hz": 5000.0},
    "speed": {"ratio": [0.6, 1.2]},
    "overrides": {"transient_s": 0.3},
}


@pytest.fixture(scope="module")
def tiny_table_module():
    """The tiny config mapping, for module-scoped fixtures (do not mutate)."""
    import copy

    return copy.deepcopy(TINY)


@pytest.fixture
def tiny_table():
    """A fresh copy of the tiny config mapping."""
    import copy

    return copy.deepcopy(TINY)


@pytest.fixture
def tiny_config(tiny_table):
    return parse_config(tiny_table)
