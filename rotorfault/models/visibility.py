"""Probability of detection against fault visibility (the way non-destructive testing reports
detection, MIL-HDBK-1823A): recall in bins of the ideal observer's d', a90, false alarms, and
exact match over the records whose faults a detector could see.

The d' of a fault in a record at an SNR comes from the record's one-fault-removed twin
(:func:`~rotorfault.simulate.visibility.fault_dprime`): the detectability an ideal detector
that knew both noise-free waveforms would get.  That detector's recall at false-alarm rate
``alpha`` is ``Phi(d' - z_alpha)`` (:func:`ideal_recall`); a model's measured recall in a d'
bin is its probability of detection there.  Where d' < 1 nothing can see the fault, so a model's
recall there must stay near its false-alarm rate: more means labels leaked into the inputs or
d' was computed wrong.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike
from scipy.special import ndtr, ndtri

#: d' bin edges of the PoD curves (the last bin is open: d' >= 50, clean records included).
DPRIME_EDGES = (0.0, 1.0, 2.0, 3.0, 5.0, 10.0, 20.0, 50.0, math.inf)
#: d' from which a fault counts as visible (exact match over visible records).
VISIBLE_DPRIME = 10.0
#: Recall level whose d' is reported (a90).
POD_LEVEL = 0.9
#: False-alarm rate of the ideal observer where the model's own is 0 or 1.
DEFAULT_ALPHA = 0.05
_CURVE_COLUMNS = ["dprime_lo", "dprime_hi", "n", "recall"]


def _check_edges(edges: Sequence[float]) -> np.ndarray:
    e = np.asarray(edges, dtype=float)
    if (e.ndim != 1 or e.size < 2 or np.any(np.isnan(e)) or e[0] != 0.0
            or np.any(np.diff(e) <= 0)):
        raise ValueError(f"edges={tuple(edges)!r} must rise strictly from 0 (at least two)")
    return e


def _check_pair(dprime: ArrayLike, hit: ArrayLike, what: str) -> tuple[np.ndarray, np.ndarray]:
    d = np.asarray(dprime, dtype=float)
    h = np.asarray(hit)
    if d.ndim != 1 or h.shape != d.shape:
        raise ValueError(f"dprime and {what} must be 1-D arrays of the same length")
    if np.any(np.isnan(d)) or np.any(d < 0):
        raise ValueError("dprime must be >= 0 (inf for clean records), without NaN: drop the "
                         "records whose d' is unknown first")
    if not np.all(np.isin(h, (0, 1))):
        raise ValueError(f"{what} must hold 0/1 values")
    return d, h.astype(float)


def _binned(d: np.ndarray, values: np.ndarray, edges: Sequence[float]) -> pd.DataFrame:
    e = _check_edges(edges)
    k = np.clip(np.searchsorted(e, d, side="right") - 1, 0, e.size - 2)
    if e[-1] != math.inf:                       # beyond a finite last edge: not binned
        keep = d < e[-1]
        k, values = k[keep], values[keep]
    n = np.bincount(k, minlength=e.size - 1)
    total = np.bincount(k, weights=values, minlength=e.size - 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        recall = np.where(n > 0, total / np.maximum(n, 1), np.nan)
    return pd.DataFrame({"dprime_lo": e[:-1], "dprime_hi": e[1:], "n": n.astype(int),
                         "recall": np.round(recall, 12)})


def pod_curve(dprime: ArrayLike, detected: ArrayLike, *,
              edges: Sequence[float] = DPRIME_EDGES) -> pd.DataFrame:
    """A model's probability of detection (recall) in bins of d'.

    Parameters
    ----------
    dprime : array_like of shape (n,)
        d' of the fault in each record (and SNR) where it is present; ``inf`` for clean.
    detected : array_like of shape (n,)
        1 where the model predicted the fault.
    edges : sequence of float
        Bin edges, rising from 0; ``inf`` last keeps every record.

    Returns
    -------
    curve : DataFrame, one row per bin
        ``dprime_lo``, ``dprime_hi``, ``n`` (records in ``[lo, hi)``) and ``recall`` (their
        share detected; NaN where ``n`` is 0).

    Examples
    --------
    >>> pod_curve([0.5, 0.7, 4.0, 30.0], [0, 1, 1, 1], edges=[0, 1, 10, np.inf])
       dprime_lo  dprime_hi  n  recall
    0        0.0        1.0  2     0.5
    1        1.0       10.0  1     1.0
    2       10.0        inf  1     1.0
    """
    d, hit = _check_pair(dprime, detected, "detected")
    return _binned(d, hit, edges)


def ideal_recall(dprime: ArrayLike, alpha: float = DEFAULT_ALPHA) -> np.ndarray:
    """Recall ``Phi(d' - z_alpha)`` of the ideal observer at false-alarm rate ``alpha``.

    Examples
    --------
    >>> round(float(ideal_recall(2.9264, 0.05)), 4)     # d' = z_0.05 + z_0.9
    0.9
    >>> float(ideal_recall(0.0, 0.2))                   # blind: recall = false alarms
    0.2
    """
    if not (isinstance(alpha, int | float | np.floating) and 0.0 < alpha < 1.0):
        raise ValueError(f"alpha={alpha!r} must lie in (0, 1)")
    d = np.asarray(dprime, dtype=float)
    if np.any(np.isnan(d)) or np.any(d < 0):
        raise ValueError("dprime must be >= 0, without NaN")
    return np.round(ndtr(d + ndtri(alpha)), 12)       # z_alpha = -ndtri(alpha)


def ideal_pod_curve(dprime: ArrayLike, alpha: float = DEFAULT_ALPHA, *,
                    edges: Sequence[float] = DPRIME_EDGES) -> pd.DataFrame:
    """The ideal observer's PoD curve over the same records: per bin, the mean of
    :func:`ideal_recall` of its records (columns as :func:`pod_curve`)."""
    d, _ = _check_pair(dprime, np.zeros(np.shape(dprime), dtype=int), "dprime")
    return _binned(d, ideal_recall(d, alpha), edges)


def bin_positions(curve: pd.DataFrame) -> np.ndarray:
    """The d' at which each bin of a curve stands: its midpoint, the lower edge of an open
    last bin (used for a90 and the figures)."""
    lo, hi = curve["dprime_lo"].to_numpy(float), curve["dprime_hi"].to_numpy(float)
    return np.where(np.isfinite(hi), 0.5 * (lo + hi), lo)


def monotone_recall(curve: pd.DataFrame) -> np.ndarray:
    """A PoD curve's recall made non-decreasing in d': the least-squares fit, weighted by each
    bin's records, among non-decreasing curves (pool adjacent violators; NaN for empty bins).

    A detector's probability of detection does not fall as the fault gets more visible, so a
    bin below an earlier one is that bin's sampling noise (or a plateau): pooling them reads
    the level both hold together, and one lucky record in a near-empty low bin cannot stand
    for the curve.

    Examples
    --------
    >>> curve = pod_curve([0.5, 1.5, 1.5, 2.5, 2.5, 2.5], [1, 0, 0, 1, 1, 1],
    ...                   edges=[0, 1, 2, 3])
    >>> monotone_recall(curve)          # recall 1, 0, 1: the first two bins pooled
    array([0.33333333, 0.33333333, 1.        ])
    """
    missing = [c for c in _CURVE_COLUMNS if c not in curve]
    if missing:
        raise ValueError(f"curve lacks {', '.join(missing)} (make it with pod_curve)")
    n = curve["n"].to_numpy(float)
    recall = curve["recall"].to_numpy(float)
    keep = n > 0
    out = np.full(recall.shape, np.nan)
    blocks: list[list[float]] = []               # [weighted mean, weight, bins] per block
    for value, weight in zip(recall[keep], n[keep]):
        blocks.append([value, weight, 1])
        while len(blocks) > 1 and blocks[-2][0] > blocks[-1][0]:
            v2, w2, c2 = blocks.pop()
            v1, w1, c1 = blocks.pop()
            blocks.append([(v1 * w1 + v2 * w2) / (w1 + w2), w1 + w2, c1 + c2])
    out[keep] = np.repeat([b[0] for b in blocks], [b[2] for b in blocks])
    return np.round(out, 12)


def a90(curve: pd.DataFrame, level: float = POD_LEVEL) -> float | None:
    """The d' where a PoD curve reaches ``level``: on its :func:`monotone_recall`, interpolated
    linearly between the positions (:func:`bin_positions`) of consecutive non-empty bins.

    Returns the position of the first non-empty bin if that already reaches ``level``, and
    None if no bin does.  On the monotone curve, a near-empty low bin that happened to detect
    its one record, or a bin that reaches ``level`` where the bins beyond it (holding more
    records) fall back below it, gives no a90: recall at and beyond an a90 holds ``level``
    over those bins together.

    Examples
    --------
    >>> curve = pod_curve([0.5, 1.5, 1.5, 2.5], [0, 1, 0, 1], edges=[0, 1, 2, 3])
    >>> a90(curve)                      # recall 0, 0.5, 1 at d' = 0.5, 1.5, 2.5
    2.3
    >>> a90(pod_curve([0.5], [0], edges=[0, 1])) is None
    True
    >>> a90(pod_curve([0.5, 1.5, 1.5, 1.5], [1, 0, 1, 1], edges=[0, 1, 2])) is None
    True
    """
    if not 0.0 < level <= 1.0:
        raise ValueError(f"level={level!r} must lie in (0, 1]")
    missing = [c for c in _CURVE_COLUMNS if c not in curve]
    if missing:
        raise ValueError(f"curve lacks {', '.join(missing)} (make it with pod_curve)")
    keep = curve["n"].to_numpy() > 0
    x, y = bin_positions(curve)[keep], monotone_recall(curve)[keep]
    for i in range(x.size):
        if y[i] >= level:
            if i == 0:
                return float(x[0])
            t = (level - y[i - 1]) / (y[i] - y[i - 1])
            return float(round(x[i - 1] + t * (x[i] - x[i - 1]), 12))
    return None


def false_alarm_rate(y_true: ArrayLike, y_pred: ArrayLike) -> float:
    """Share of the records without a label that are predicted to have it (NaN if every
    record has it).

    Examples
    --------
    >>> false_alarm_rate([0, 0, 0, 1], [1, 0, 0, 1])
    0.3333333333333333
    """
    t, p = np.asarray(y_true), np.asarray(y_pred)
    if t.ndim != 1 or p.shape != t.shape:
        raise ValueError("y_true and y_pred must be 1-D arrays of the same length")
    if not (np.all(np.isin(t, (0, 1))) and np.all(np.isin(p, (0, 1)))):
        raise ValueError("y_true and y_pred must hold 0/1 values")
    neg = t == 0
    return float(p[neg].mean()) if neg.any() else float("nan")


def _snr_keys(snr_db: np.ndarray) -> np.ndarray:
    """SNR keys as in the evaluation's ``by_snr_db``: ``"%g"`` of the dB value, ``"clean"``."""
    return np.array(["clean" if math.isinf(v) else f"{v:g}" for v in snr_db], dtype=object)


def _key_order(key: str) -> float:
    return math.inf if key == "clean" else float(key)


def exact_match_visible(Y_true: ArrayLike, Y_pred: ArrayLike, present: ArrayLike,
                        dprime: ArrayLike, snr_db: ArrayLike, *,
                        threshold: float = VISIBLE_DPRIME) -> dict[str, dict[str, float]]:
    """Exact match per SNR over the records whose present faults are all visible.

    Parameters
    ----------
    Y_true, Y_pred : array_like of shape (n, k)
        0/1 labels and predictions (every label counts for the exact match).
    present : array_like of shape (n, m)
        1 where a visibility-measured fault (crack, rub, looseness) is present.
    dprime : array_like of shape (n, m)
        Its d' (NaN where absent or unknown).
    snr_db : array_like of shape (n,)
        SNR of each row (dB; ``inf`` for clean).
    threshold : float
        A present fault is visible at ``d' >= threshold``.

    Returns
    -------
    by_snr : dict
        SNR key (``"0"``, ``"10"``, ..., ``"clean"``) -> ``{"exact_match", "n"}`` over the
        rows whose present faults all reach ``threshold`` (rows with none of them included;
        a present fault of unknown d' excludes its row); ``exact_match`` NaN where ``n`` is 0.

    Examples
    --------
    >>> Y = [[1, 0], [0, 1], [0, 1]]
    >>> exact_match_visible(Y, [[1, 0], [0, 0], [0, 1]], [[0], [1], [1]],
    ...                     [[np.nan], [3.0], [12.0]], [0.0, 0.0, 0.0])
    {'0': {'exact_match': 1.0, 'n': 2}}
    """
    yt, yp = np.asarray(Y_true), np.asarray(Y_pred)
    pres, d = np.asarray(present), np.asarray(dprime, dtype=float)
    snr = np.asarray(snr_db, dtype=float)
    if yt.ndim != 2 or yp.shape != yt.shape:
        raise ValueError("Y_true and Y_pred must be 0/1 matrices of the same shape")
    n = yt.shape[0]
    if pres.ndim != 2 or pres.shape[0] != n or d.shape != pres.shape:
        raise ValueError(f"present and dprime must have shape ({n}, m), the same")
    if snr.shape != (n,) or np.any(np.isnan(snr)):
        raise ValueError(f"snr_db must have shape ({n},), without NaN")
    visible = np.all((pres == 0) | (np.nan_to_num(d, nan=-1.0) >= threshold), axis=1)
    hit = np.all(yt == yp, axis=1)
    keys = _snr_keys(snr)
    out = {}
    for key in sorted(set(keys), key=_key_order):
        sel = (keys == key) & visible
        out[key] = {"exact_match": float(hit[sel].mean()) if sel.any() else float("nan"),
                    "n": int(sel.sum())}
    return out


def _records(curve: pd.DataFrame) -> list[dict[str, float | int | None]]:
    return [{"dprime_lo": float(r.dprime_lo), "dprime_hi": float(r.dprime_hi), "n": int(r.n),
             "recall": None if math.isnan(r.recall) else float(r.recall)}
            for r in curve.itertuples()]


def visibility_report(Y_true: ArrayLike, Y_pred: ArrayLike, label_names: Sequence[str],
                      dprime: Mapping[str, ArrayLike], snr_db: ArrayLike, *,
                      edges: Sequence[float] = DPRIME_EDGES,
                      threshold: float = VISIBLE_DPRIME,
                      groups: Mapping[str, ArrayLike] | None = None) -> dict:
    """PoD curves, a90, false alarms and exact match over visible records.

    Parameters
    ----------
    Y_true, Y_pred : array_like of shape (n, k)
        0/1 labels and predictions, columns in ``label_names`` order; one row per record and
        SNR.
    label_names : sequence of str, length k
    dprime : mapping label -> array_like of shape (n,)
        d' of each visibility-measured label (crack, rub, looseness) in each row: finite at a
        noisy row, ``inf`` at a clean one, NaN where the fault is absent or unknown.
    snr_db : array_like of shape (n,)
        The row's SNR (dB; ``inf``: clean).
    edges, threshold
        d' bins (:data:`DPRIME_EDGES`) and the visibility threshold (:data:`VISIBLE_DPRIME`).
    groups : mapping name -> array_like of shape (n,), optional
        A grouping of the rows (e.g. the preset, whether the record's unbalance is fault
        grade): the exact match over visible records is also reported inside each group.

    Returns
    -------
    report : dict (JSON-able; NaN where undefined)
        ``labels``: label -> ``a90`` (float or None), ``false_alarm_rate``, ``pod_curve``
        (list of ``{"dprime_lo", "dprime_hi", "n", "recall"}``), ``ideal_alpha``,
        ``ideal_a90``, ``ideal_curve`` (the ideal observer's recall over the same records,
        as ``pod_curve``), ``n_present``, ``n_unknown`` (present with unknown d'),
        ``false_alarm_rate_by_snr``, ``blind`` (the lowest bin: ``n``, ``recall``, the
        false-alarm rate at the SNR mix of its records, ``false_alarm_rate_matched``, and the
        ideal observer's recall there at that rate, ``ideal_recall``; see
        :func:`blind_bin_check`);
        ``exact_match_visible`` (:func:`exact_match_visible`), ``share_visible`` (SNR key ->
        share of rows whose present faults are all visible), ``dprime_edges`` and
        ``visible_dprime``; with ``groups``, ``exact_match_visible_by``: group name -> group
        value -> :func:`exact_match_visible` over that group's rows (where the shortfall
        sits: the model or the physics of a kind of record).  PoD curves and false alarms are
        over the noisy rows (the test SNRs together); clean rows count in the exact match
        only.
    """
    yt, yp = np.asarray(Y_true), np.asarray(Y_pred)
    names = list(label_names)
    if yt.ndim != 2 or yp.shape != yt.shape or yt.shape[1] != len(names):
        raise ValueError(f"Y_true and Y_pred must have shape (n, {len(names)}) alike")
    if not (np.all(np.isin(yt, (0, 1))) and np.all(np.isin(yp, (0, 1)))):
        raise ValueError("Y_true and Y_pred must hold 0/1 values")
    n = yt.shape[0]
    snr = np.asarray(snr_db, dtype=float)
    if snr.shape != (n,) or np.any(np.isnan(snr)) or np.any(snr == -math.inf):
        raise ValueError(f"snr_db must have shape ({n},), finite dB or inf (clean)")
    unknown = [lab for lab in dprime if lab not in names]
    if unknown or not dprime:
        raise ValueError(f"dprime must map some of {', '.join(names)} to arrays "
                         f"(unknown: {', '.join(unknown)})")
    _check_edges(edges)
    group_values = {}
    for gname, values in (groups or {}).items():
        arr = np.asarray(values, dtype=object)
        if arr.shape != (n,):
            raise ValueError(f"groups[{gname!r}] must have shape ({n},), got {arr.shape}")
        group_values[str(gname)] = arr.astype(str)
    noisy = np.isfinite(snr)
    keys = _snr_keys(snr)
    vis_labels = [lab for lab in names if lab in dprime]
    dmat = np.column_stack([np.asarray(dprime[lab], dtype=float) for lab in vis_labels])
    if dmat.shape != (n, len(vis_labels)):
        raise ValueError(f"each dprime array must have shape ({n},)")
    labels = {}
    for j, lab in enumerate(vis_labels):
        i = names.index(lab)
        d, t, p = dmat[:, j], yt[:, i], yp[:, i]
        if np.any(~np.isnan(d[t == 0])) or np.any(d[~np.isnan(d)] < 0):
            raise ValueError(f"dprime[{lab!r}] must be NaN where the label is absent, >= 0 "
                             "elsewhere")
        known = (t == 1) & ~np.isnan(d)
        rows = known & noisy
        fa = false_alarm_rate(t[noisy], p[noisy]) if noisy.any() else float("nan")
        alpha = fa if 0.0 < fa < 1.0 else DEFAULT_ALPHA
        curve = pod_curve(d[rows], p[rows], edges=edges)
        ideal = ideal_pod_curve(d[rows], alpha, edges=edges)
        fa_by = {key: false_alarm_rate(t[keys == key], p[keys == key])
                 for key in sorted(set(keys[noisy]), key=_key_order)}
        low = rows & (d < edges[1])
        mix = [(keys == key) & low for key in fa_by]
        matched = (sum(m.sum() * fa_by[key] for m, key in zip(mix, fa_by)) / low.sum()
                   if low.any() else float("nan"))
        blind_alpha = matched if 0.0 < matched < 1.0 else DEFAULT_ALPHA
        labels[lab] = {
            "a90": a90(curve), "false_alarm_rate": fa, "pod_curve": _records(curve),
            "ideal_alpha": alpha, "ideal_a90": a90(ideal), "ideal_curve": _records(ideal),
            "n_present": int(((t == 1) & noisy).sum()),
            "n_unknown": int(((t == 1) & np.isnan(d) & noisy).sum()),
            "false_alarm_rate_by_snr": fa_by,
            "blind": {"n": int(low.sum()),
                      "recall": float(p[low].mean()) if low.any() else float("nan"),
                      "false_alarm_rate_matched": float(matched),
                      "ideal_recall": (float(ideal_recall(d[low], blind_alpha).mean())
                                       if low.any() else float("nan"))},
        }
    present = np.column_stack([yt[:, names.index(lab)] for lab in vis_labels])
    visible = np.all((present == 0) | (np.nan_to_num(dmat, nan=-1.0) >= threshold), axis=1)
    share = {key: float(visible[keys == key].mean())
             for key in sorted(set(keys), key=_key_order)}
    out = {"labels": labels,
           "exact_match_visible": exact_match_visible(yt, yp, present, dmat, snr,
                                                      threshold=threshold),
           "share_visible": share, "dprime_edges": [float(e) for e in edges],
           "visible_dprime": float(threshold)}
    if group_values:
        out["exact_match_visible_by"] = {
            gname: {value: exact_match_visible(yt[arr == value], yp[arr == value],
                                               present[arr == value], dmat[arr == value],
                                               snr[arr == value], threshold=threshold)
                    for value in sorted(set(arr))}
            for gname, arr in group_values.items()}
    return out


#: Names of the two unbalance grades of :func:`record_kinds` (label 1 and 0).
UNBALANCE_GRADES = ("fault grade", "within grade")
#: Why the unbalance grade is one of the groupings (the report and the benchmarks say it).
UNBALANCE_KIND_NOTE = (
    "A fault-grade unbalance makes a large 1X: at a given SNR the noise grows with it, a crack "
    "under a whirl much larger than its sag hardly breathes (physics.md 3.5), and on an oil "
    "film or against a stator a fault-free rotor makes harmonics of its own.")


def record_kinds(preset: ArrayLike, unbalance: ArrayLike) -> dict[str, np.ndarray]:
    """Groupings of records for :func:`visibility_report`'s ``groups``: where a visible
    shortfall sits, by preset and by unbalance grade (why: :data:`UNBALANCE_KIND_NOTE`).

    Parameters
    ----------
    preset : array_like of shape (n,)
        The record's preset (or machine) name.
    unbalance : array_like of shape (n,)
        Its 0/1 unbalance label (1: fault grade).

    Returns
    -------
    groups : dict
        ``preset``, ``unbalance`` (:data:`UNBALANCE_GRADES`) and ``preset_unbalance``
        (``"<preset>, <grade>"``), each an array of str of shape (n,).

    Examples
    --------
    >>> record_kinds(["lab", "seed001"], [1, 0])["preset_unbalance"].tolist()
    ['lab, fault grade', 'seed001, within grade']
    """
    names = np.asarray(preset).astype(str)
    label = np.asarray(unbalance)
    if names.ndim != 1 or label.shape != names.shape:
        raise ValueError(f"preset and unbalance must be 1-D of the same length, got "
                         f"{names.shape} and {label.shape}")
    if not np.all(np.isin(label, (0, 1))):
        raise ValueError("unbalance must hold 0/1 labels")
    grade = np.where(label == 1, *UNBALANCE_GRADES)
    return {"preset": names, "unbalance": grade,
            "preset_unbalance": np.char.add(np.char.add(names, ", "), grade)}


def blind_bin_check(label_report: Mapping, *, n_sigma: float = 3.0) -> dict[str, float | bool]:
    """Whether a model's recall in the lowest d' bin (d' < 1: nothing can see the fault
    there) stays within what the ideal observer gets there.

    In that bin the ideal observer's recall lies between the false-alarm rate and
    ``Phi(1 - z_alpha)`` (0.26 at 5 %): a model whose recall there is above the ideal one
    (beyond binomial noise) sees what no detector can, so labels leaked into its inputs or
    d' was computed wrong.  The check is one-sided: missing more than the ideal observer is
    only a weaker model.

    Parameters
    ----------
    label_report : mapping
        One label of :func:`visibility_report` (``report["labels"][label]``).
    n_sigma : float
        Binomial standard errors allowed.

    Returns
    -------
    check : dict
        ``n``, ``recall``, ``false_alarm_rate`` (at the SNR mix of the bin's records),
        ``ideal_recall`` (the ideal observer's mean recall over the bin's records at that
        rate), ``tolerance`` (``n_sigma sqrt(p (1 - p) / n) + 1 / n``, ``p`` the ideal
        recall) and ``ok`` (``recall <= ideal_recall + tolerance``; True for an empty bin).

    Examples
    --------
    >>> blind = {"n": 100, "recall": 0.95, "false_alarm_rate_matched": 0.1,
    ...          "ideal_recall": 0.1}
    >>> blind_bin_check({"blind": blind})["ok"]
    False
    """
    if not (isinstance(n_sigma, int | float) and n_sigma > 0):
        raise ValueError(f"n_sigma={n_sigma!r} must be a positive number")
    blind = label_report["blind"]
    n = int(blind["n"])
    if n == 0:
        return {"n": 0, "recall": float("nan"), "false_alarm_rate": float("nan"),
                "ideal_recall": float("nan"), "tolerance": float("nan"), "ok": True}
    recall, ideal = float(blind["recall"]), float(blind["ideal_recall"])
    tol = n_sigma * math.sqrt(max(ideal * (1.0 - ideal), 0.0) / n) + 1.0 / n
    return {"n": n, "recall": recall,
            "false_alarm_rate": float(blind["false_alarm_rate_matched"]),
            "ideal_recall": ideal, "tolerance": round(tol, 12),
            "ok": bool(recall <= ideal + tol)}


def pod_table(report: Mapping) -> pd.DataFrame:
    """The PoD curves of a :func:`visibility_report` as one long table: ``label``,
    ``dprime_lo``, ``dprime_hi``, ``n``, ``recall``, ``ideal_recall``."""
    frames = []
    for lab, res in report["labels"].items():
        model = pd.DataFrame(res["pod_curve"], columns=_CURVE_COLUMNS)
        ideal = pd.DataFrame(res["ideal_curve"], columns=_CURVE_COLUMNS)
        frames.append(model.assign(label=lab, ideal_recall=ideal["recall"]))
    return pd.concat(frames, ignore_index=True)[["label", *_CURVE_COLUMNS, "ideal_recall"]]


__all__ = ["DEFAULT_ALPHA", "DPRIME_EDGES", "POD_LEVEL", "UNBALANCE_GRADES",
           "UNBALANCE_KIND_NOTE", "VISIBLE_DPRIME", "a90", "bin_positions", "blind_bin_check",
           "exact_match_visible", "false_alarm_rate", "ideal_pod_curve", "ideal_recall",
           "monotone_recall", "pod_curve", "pod_table", "record_kinds", "visibility_report"]
