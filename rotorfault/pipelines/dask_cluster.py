"""Connecting to an existing Dask distributed cluster (``--scheduler ADDRESS``)."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

#: Seconds to wait for the scheduler before giving up.
CONNECT_TIMEOUT_S = 15


@contextmanager
def connect(address: str) -> Iterator:
    """A ``distributed.Client`` on the scheduler at ``address`` (``tcp://host:8786``), closed
    on exit.

    Raises
    ------
    ValueError
        Dask distributed is not installed, or the scheduler cannot be reached.
    """
    if not isinstance(address, str) or not address.strip():
        raise ValueError("the Dask scheduler address must be a non-empty string "
                         "(e.g. tcp://127.0.0.1:8786)")
    try:
        from distributed import Client
    except ImportError:
        raise ValueError("--scheduler needs Dask distributed: pip install "
                         "'rotorfault[dask]'") from None
    try:
        client = Client(address, timeout=CONNECT_TIMEOUT_S)
    except (OSError, TimeoutError, ValueError) as exc:
        raise ValueError(f"cannot reach the Dask scheduler at {address}: {exc}") from None
    try:
        yield client
    finally:
        client.close()


@contextmanager
def executor(address: str | None) -> Iterator:
    """The Dask client at ``address``, or ``None`` (work in this process) when no address is
    given: what ``generate_dataset`` and ``run_pipeline`` take as ``executor``."""
    if address is None:
        yield None
        return
    with connect(address) as client:
        yield client


__all__ = ["connect", "executor"]
