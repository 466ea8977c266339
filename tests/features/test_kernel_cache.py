"""Whether the feature kernels are in Numba's on-disk cache (what `score` checks before it
compiles them for half a minute)."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import numpy as np

from rotorfault.features import extract_features
from rotorfault.features.kernel_cache import (
    feature_kernels_compiled,
    kernels_compiled,
)


def _run(code: str, cache_dir, cwd) -> str:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache_dir)}
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], cwd=cwd, env=env,
                          capture_output=True, text=True, check=True).stdout.strip()


def test_a_kernel_reads_as_compiled_only_after_its_first_call(tmp_path):
    (tmp_path / "toy_kernel.py").write_text(
        "from numba import njit\n\n@njit(cache=True)\ndef twice(x):\n    return 2.0 * x\n")
    out = _run("""
        import sys
        sys.path.insert(0, ".")
        from rotorfault.features.kernel_cache import kernels_compiled
        import toy_kernel
        before = kernels_compiled([toy_kernel.twice])
        toy_kernel.twice(1.5)
        print(before, kernels_compiled([toy_kernel.twice]))
        """, tmp_path / "cache", tmp_path)
    assert out == "False True"


def test_an_empty_cache_reads_as_not_compiled(tmp_path):
    out = _run("from rotorfault.features.kernel_cache import feature_kernels_compiled\n"
               "print(feature_kernels_compiled())", tmp_path / "empty", tmp_path)
    assert out == "False"


def test_a_steady_feature_table_leaves_every_listed_kernel_compiled():
    t = np.arange(2048) / 2048.0
    xy = np.stack([np.cos(2 * np.pi * 20 * t), np.sin(2 * np.pi * 20 * t)]) * 1e-5
    extract_features(xy, 2048.0, speed=20.0)
    assert feature_kernels_compiled() is True


def test_it_cannot_tell_without_compiled_kernels():
    assert kernels_compiled([]) is None
    assert kernels_compiled([len]) is None          # a plain function (NUMBA_DISABLE_JIT=1)
