"""Leakage-safe train/test splits of a generated dataset: by record (each record has its own
simulation seed), or holding out a whole speed range or a whole half of the randomised rotor
parameters, so that a score measures generalisation, not memorisation."""

from __future__ import annotations

import numpy as np
import pandas as pd

#: Split kinds understood by :func:`holdout_split`.
SPLITS = ("record", "speed", "rotor")


def holdout_split(metadata: pd.DataFrame, by: str = "record", *, test_fraction: float = 0.3,
                  seed: int = 0, parameter: str = "factor_k0") -> tuple[np.ndarray, np.ndarray]:
    """Record ids of a train and a test set.

    Parameters
    ----------
    metadata : pandas.DataFrame
        ``Dataset.metadata`` (only good records are used).
    by : {"record", "speed", "rotor"}
        ``record``: a random split of records (no simulation seed in both);
        ``speed``: the test set is the fastest ``test_fraction`` of the records by speed /
        first critical speed; ``rotor``: the test set is the records whose randomised rotor
        ``parameter`` factor lies above its ``1 - test_fraction`` quantile, i.e. a part of the
        parameter range never seen in training.
    test_fraction : float
        Share of the good records in the test set, in (0, 1).
    seed : int
        Seed of the ``record`` split.
    parameter : str
        Metadata column of the ``rotor`` split (a ``factor_*`` column of the sampler).

    Returns
    -------
    train_ids, test_ids : ndarray of int

    Examples
    --------
    >>> meta = pd.DataFrame({"record_id": range(10), "good": True,
    ...                      "speed_ratio": np.linspace(0.3, 2.0, 10)})
    >>> tr, te = holdout_split(meta, "speed", test_fraction=0.3)
    >>> te.tolist()
    [7, 8, 9]
    """
    if by not in SPLITS:
        raise ValueError(f"unknown split {by!r}; valid: {', '.join(SPLITS)}")
    if not 0 < test_fraction < 1:
        raise ValueError(f"test_fraction={test_fraction} must lie in (0, 1)")
    good = metadata[metadata["good"]] if "good" in metadata else metadata
    ids = good["record_id"].to_numpy()
    if ids.size < 2:
        raise ValueError("need at least two good records to split")
    if by == "record":
        order = np.random.default_rng(seed).permutation(ids.size)
        n_test = max(1, int(round(test_fraction * ids.size)))
        test = np.zeros(ids.size, dtype=bool)
        test[order[:n_test]] = True
    else:
        column = "speed_ratio" if by == "speed" else parameter
        if column not in good:
            raise ValueError(f"metadata has no column {column!r} for the {by!r} split"
                             + ("; was the rotor randomised?" if by == "rotor" else ""))
        values = good[column].to_numpy(dtype=float)
        if np.unique(values).size < 2:
            raise ValueError(f"{column} takes a single value: nothing to hold out")
        test = values > np.quantile(values, 1.0 - test_fraction)
        if test.all() or not test.any():
            raise ValueError(f"the {by!r} split leaves one side empty")
    return ids[~test], ids[test]
