"""Recall and exact match against the harmonic share: is a visible fault masked by the lines
the healthy rotor makes anyway?

d' bins (:mod:`.visibility`) separate the faults noise hides from those it does not.  Among
the visible ones (d' >= :data:`~.visibility.VISIBLE_DPRIME`), the share of the record's own
harmonic content that the fault makes
(:func:`~rotorfault.simulate.harmonic_share.fault_share`) separates the faults that stand out
from the rotor's own lines from those that change them by a few per cent, which a model that
learnt the healthy rotor from examples cannot tell from a rotor a few per cent softer or stiffer.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from numbers import Real

import numpy as np
from numpy.typing import ArrayLike

from ..simulate.harmonic_share import DISTINCT_SHARE, SHARE_EDGES
from .visibility import VISIBLE_DPRIME, _binned, _key_order, _snr_keys, exact_match_visible


def recall_by_share(share: ArrayLike, detected: ArrayLike, *,
                    edges: Sequence[float] = SHARE_EDGES) -> list[dict]:
    """A model's recall in bins of the harmonic share.

    Parameters
    ----------
    share : array_like of shape (n,)
        The share of each present fault (>= 0, ``inf`` allowed, no NaN).
    detected : array_like of shape (n,)
        1 where the model called the fault.
    edges : sequence of float
        Bin edges rising from 0 (:data:`~rotorfault.simulate.harmonic_share.SHARE_EDGES`).

    Returns
    -------
    curve : list of dict
        ``{"share_lo", "share_hi", "n", "recall"}`` per bin (``recall`` None where ``n`` is 0).

    Examples
    --------
    >>> [(r["n"], r["recall"]) for r in recall_by_share([0.02, 0.5, 0.9], [0, 1, 1],
    ...                                                  edges=(0.0, 0.1, 1.0))]
    [(1, 0.0), (2, 1.0)]
    """
    s = np.asarray(share, dtype=float)
    h = np.asarray(detected)
    if s.ndim != 1 or h.shape != s.shape:
        raise ValueError("share and detected must be 1-D arrays of the same length")
    if np.any(np.isnan(s)) or np.any(s < 0):
        raise ValueError("share must be >= 0 without NaN: drop the faults of unknown share")
    if not np.all(np.isin(h, (0, 1))):
        raise ValueError("detected must hold 0/1 values")
    curve = _binned(s, h.astype(float), edges)
    return [{"share_lo": float(r.dprime_lo), "share_hi": float(r.dprime_hi), "n": int(r.n),
             "recall": None if np.isnan(r.recall) else float(r.recall)}
            for r in curve.itertuples()]


def share_report(Y_true: ArrayLike, Y_pred: ArrayLike, label_names: Sequence[str],
                 dprime: Mapping[str, ArrayLike], share: Mapping[str, ArrayLike],
                 snr_db: ArrayLike, *, threshold: float = VISIBLE_DPRIME,
                 distinct: float = DISTINCT_SHARE,
                 groups: Mapping[str, ArrayLike] | None = None) -> dict:
    """Recall by harmonic share of the visible faults, and exact match over the records whose
    present faults are all visible and distinct.

    Parameters
    ----------
    Y_true, Y_pred, label_names
        As :func:`~.visibility.visibility_report`'s: 0/1 matrices of shape (n, k), one row
        per record and SNR, columns in ``label_names`` order.
    dprime, share : mapping label -> array_like of shape (n,)
        d' and harmonic share of each visibility-measured label in each row (NaN where the
        fault is absent or unknown; d' ``inf`` at a clean row).  The same labels in both.
    snr_db : array_like of shape (n,)
        The row's SNR (dB; ``inf``: clean).
    threshold : float
        A present fault is visible at ``d' >= threshold``.
    distinct : float
        A visible fault is distinct at ``share >= distinct``.
    groups : mapping name -> array_like of shape (n,), optional
        As :func:`~.visibility.visibility_report`'s: the exact match is also given per group.

    Returns
    -------
    report : dict (JSON-able; NaN where undefined)
        ``labels``: label -> ``recall_by_share`` (:func:`recall_by_share` over the visible
        faults, every SNR together, clean included) and ``n_visible``;
        ``exact_match_distinct``: SNR key -> ``{"exact_match", "n"}`` over the rows whose
        present faults are all visible and distinct (rows without any included);
        ``share_distinct``: SNR key -> the share of rows counted there; ``distinct_share``
        and ``visible_dprime``; with ``groups``, ``exact_match_distinct_by``.
    """
    yt, yp = np.asarray(Y_true), np.asarray(Y_pred)
    names = list(label_names)
    if yt.ndim != 2 or yp.shape != yt.shape or yt.shape[1] != len(names):
        raise ValueError(f"Y_true and Y_pred must have shape (n, {len(names)}) alike")
    if set(dprime) != set(share) or not share or any(lab not in names for lab in share):
        raise ValueError(f"dprime and share must map the same labels among "
                         f"{', '.join(names)}")
    if (isinstance(distinct, bool) or not isinstance(distinct, Real)
            or not 0.0 <= float(distinct) < np.inf):
        raise ValueError(f"distinct={distinct!r} must be a finite share >= 0")
    n = yt.shape[0]
    snr = np.asarray(snr_db, dtype=float)
    if snr.shape != (n,) or np.any(np.isnan(snr)):
        raise ValueError(f"snr_db must have shape ({n},), without NaN")
    vis_labels = [lab for lab in names if lab in share]
    dmat = np.column_stack([np.asarray(dprime[lab], dtype=float) for lab in vis_labels])
    smat = np.column_stack([np.asarray(share[lab], dtype=float) for lab in vis_labels])
    if dmat.shape != (n, len(vis_labels)) or smat.shape != dmat.shape:
        raise ValueError(f"each dprime and share array must have shape ({n},)")
    labels = {}
    for j, lab in enumerate(vis_labels):
        i = names.index(lab)
        sel = ((yt[:, i] == 1) & (np.nan_to_num(dmat[:, j], nan=-1.0) >= threshold)
               & ~np.isnan(smat[:, j]))
        labels[lab] = {"recall_by_share": recall_by_share(smat[sel, j], yp[sel, i]),
                       "n_visible": int(sel.sum())}
    present = np.column_stack([yt[:, names.index(lab)] for lab in vis_labels])
    # a present fault counts as visible here only if it is distinct too
    qualified = np.where(np.nan_to_num(smat, nan=-1.0) >= distinct, dmat, 0.0)
    keys = _snr_keys(snr)
    ok = np.all((present == 0) | (qualified >= threshold), axis=1)
    out = {"labels": labels,
           "exact_match_distinct": exact_match_visible(yt, yp, present, qualified, snr,
                                                       threshold=threshold),
           "share_distinct": {key: float(ok[keys == key].mean())
                              for key in sorted(set(keys), key=_key_order)},
           "distinct_share": float(distinct), "visible_dprime": float(threshold)}
    if groups:
        by = {}
        for gname, values in groups.items():
            arr = np.asarray(values, dtype=object).astype(str)
            if arr.shape != (n,):
                raise ValueError(f"groups[{gname!r}] must have shape ({n},), got {arr.shape}")
            by[str(gname)] = {value: exact_match_visible(
                yt[arr == value], yp[arr == value], present[arr == value],
                qualified[arr == value], snr[arr == value], threshold=threshold)
                for value in sorted(set(arr))}
        out["exact_match_distinct_by"] = by
    return out


__all__ = ["recall_by_share", "share_report"]
