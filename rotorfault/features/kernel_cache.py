"""Whether compiled kernels are already in Numba's on-disk cache.

The kernels of the feature stage are compiled on their first call and cached on disk
(``cache=True``); the first feature table after an install therefore spends about half a
minute compiling (``rotorfault score`` of one file: 34 s cold, 4.7 s warm on two cores,
``benchmarks/bench_cli.py``). A command can check this first and say why it is about to go
quiet.
"""

from __future__ import annotations

from collections.abc import Iterable
from importlib import import_module
from pathlib import Path
from typing import Any

#: The cached kernels every steady feature table calls (module of this package: names), as a
#: ``score`` of one file with its speed given compiles them: denoising, run-ups and a speed
#: estimated from the signals add others.
FEATURE_TABLE_KERNELS = {
    "orbit": ("_turning_number", "_count_crossings", "_orbit_shape", "_loops_batch"),
    "spectrum": ("_kernel_pair", "_fit_lines", "_spectral_summary", "_floor_rows"),
    "time_domain": ("_moments",),
    "wavelet": ("_dwt_step", "_packet_energies"),
}


def kernels_compiled(kernels: Iterable[Any]) -> bool | None:
    """Whether every one of ``kernels`` has an index in Numba's on-disk cache.

    Parameters
    ----------
    kernels : iterable of numba dispatchers
        Functions compiled with ``njit(cache=True)``.

    Returns
    -------
    bool or None
        True when each has its cache index (a later call loads instead of compiling), False
        when one has none yet, None when it cannot be told: no kernels, a plain function
        (``NUMBA_DISABLE_JIT=1``), or a Numba whose cache objects lack the attributes read
        here.
    """
    paths = []
    for kernel in kernels:
        try:
            paths.append(Path(kernel._cache._cache_file._index_path))
        except AttributeError:
            return None
    if not paths:
        return None
    return all(p.is_file() for p in paths)


def feature_table_kernels() -> list[Any]:
    """The dispatchers of :data:`FEATURE_TABLE_KERNELS`."""
    return [getattr(import_module(f"{__package__}.{module}"), name)
            for module, names in FEATURE_TABLE_KERNELS.items() for name in names]


def feature_kernels_compiled() -> bool | None:
    """:func:`kernels_compiled` of :func:`feature_table_kernels`: False on the first feature
    table after an install (or with an empty ``NUMBA_CACHE_DIR``)."""
    return kernels_compiled(feature_table_kernels())


__all__ = ["FEATURE_TABLE_KERNELS", "feature_kernels_compiled",
           "feature_table_kernels", "kernels_compiled"]
