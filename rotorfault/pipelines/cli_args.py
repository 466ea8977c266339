"""Shared pieces of the ``rotorfault`` command line: the usage error, choices looked up when
first needed, and the checks several commands make.  Only the standard library is imported
here, so building the parser stays instant (see :mod:`.cli`)."""

from __future__ import annotations

import argparse
from collections.abc import Callable, Iterable, Iterator, Sequence
from pathlib import Path

#: Key of the ``DataFrame.attrs`` (kept in the parquet metadata) that says how a
#: ``rotorfault features`` table was made.
FEATURE_TABLE_ATTR = "rotorfault_features"


class UsageError(ValueError):
    """Bad command-line input (exit code 2)."""


class LazyChoices(Sequence[str]):
    """The ``choices`` of an argument, computed the first time argparse reads them.

    Building the parser then imports nothing: the stage that defines the choices is imported
    when a value of the argument is checked or its help is shown. Set by :func:`lazy_choices`.

    Parameters
    ----------
    load : callable
        Returns the choices, in the order shown.
    """

    def __init__(self, load: Callable[[], Iterable[str]]) -> None:
        self._load = load
        self._items: tuple[str, ...] | None = None

    def _get(self) -> tuple[str, ...]:
        if self._items is None:
            self._items = tuple(self._load())
        return self._items

    def __getitem__(self, index):  # type: ignore[override]
        return self._get()[index]

    def __len__(self) -> int:
        return len(self._get())

    def __iter__(self) -> Iterator[str]:
        return iter(self._get())

    def __contains__(self, value: object) -> bool:
        return value in self._get()

    def __repr__(self) -> str:
        return f"LazyChoices({list(self._get())!r})"


def lazy_choices(action: argparse.Action, load: Callable[[], Iterable[str]]) -> argparse.Action:
    """Give ``action`` the choices that ``load`` returns, looked up when first needed.

    Set after ``add_argument``, which formats the argument once (and so would read them).
    """
    action.choices = LazyChoices(load)
    return action


def preset_choices() -> list[str]:
    from ..simulate.presets import preset_names

    return preset_names()


def fluid_choices() -> list[str]:
    from ..simulate.fluid import FLUIDS

    return sorted(FLUIDS)


def probe_choices() -> tuple[str, ...]:
    from .csv_io import PROBES

    return PROBES


def export_probe_choices() -> tuple[str, ...]:
    from .csv_io import PLANE_PAIRS, PROBES

    return PROBES + PLANE_PAIRS


def denoise_choices() -> tuple[str, ...]:
    from ..features.wavelet import RULES

    return tuple(RULES)


def set_workers(workers: int | None) -> None:
    if workers is None:
        return
    if workers < 1:
        raise UsageError(f"--workers={workers} must be >= 1")
    import numba

    numba.set_num_threads(min(workers, numba.config.NUMBA_NUM_THREADS))


def check_output_file(path: str) -> None:
    out = Path(path)
    if out.is_dir():
        raise UsageError(f"--out {path} is a directory; give a file name")
    if not out.parent.exists():
        raise UsageError(f"--out {path}: directory {out.parent} does not exist")


def snr_range_argument(text: str) -> tuple[float, float] | None:
    if text.lower() == "clean":
        return None
    try:
        lo, hi = (float(v) for v in text.split(","))
    except ValueError:
        raise UsageError(f"--snr-range={text!r} must be LOW,HIGH in dB (or 'clean')") from None
    return lo, hi



__all__ = ["FEATURE_TABLE_ATTR", "LazyChoices", "UsageError", "check_output_file",
           "denoise_choices", "fluid_choices", "lazy_choices", "preset_choices",
           "export_probe_choices", "probe_choices", "set_workers", "snr_range_argument"]
