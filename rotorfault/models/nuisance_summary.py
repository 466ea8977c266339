"""A model's detections beside the ideal observer's, with d' against the twin and against the
nearest fault-free record over the unknown parameters
(:func:`~rotorfault.simulate.nuisance_dprime`).

The twin's d' is what a detector that knew every other parameter could reach; the
nuisance-searched d' bounds what one that does not know them can (from above: a wider search
can only lower it).  A model whose recall on a set of records sits near the ideal recall of
the second kind is at the limit of what those records show.
"""

from __future__ import annotations

import numpy as np
from scipy.stats import norm

#: d' at and above which the summaries count a fault as visible (an ideal observer finds
#: 0.9 of such faults at 5 % false alarms: Phi(3 - 1.645) = 0.91).
VISIBLE_DPRIME = 3.0


def _dprimes(dprime) -> np.ndarray:
    d = np.asarray(dprime, dtype=float)
    if d.ndim != 1:
        raise ValueError(f"d' must be one value per record (1-D), got shape {d.shape}")
    if np.any(d[~np.isnan(d)] < 0):
        raise ValueError("d' must be >= 0 (NaN: not measured)")
    return d


def _alpha(alpha: float) -> float:
    a = float(alpha)
    if not 0.0 <= a <= 1.0:
        raise ValueError(f"false-alarm rate {alpha!r} must lie in [0, 1]")
    return a


def ideal_recall(dprime, alpha: float) -> float:
    """Mean recall of the ideal observer at false-alarm rate ``alpha``:
    ``Phi(d' - z_alpha)`` per record (``z_alpha`` clipped to alpha in [1e-6, 1 - 1e-6]).
    Records whose d' is NaN count as d' = 0.

    Examples
    --------
    >>> round(ideal_recall([2.9], 0.05), 2)
    0.9
    """
    d, a = _dprimes(dprime), _alpha(alpha)
    if d.size == 0:
        return float("nan")
    z = norm.ppf(1.0 - min(max(a, 1e-6), 1 - 1e-6))
    return float(np.mean(norm.cdf(np.nan_to_num(d) - z)))


def ideal_accuracy(dprime) -> float:
    """Mean accuracy of the ideal observer telling each record from its fault-free
    counterpart at equal priors, ``Phi(d' / 2)``: the best a detector can do on records that
    hold the fault half the time.

    Examples
    --------
    >>> ideal_accuracy([0.0, 100.0])
    0.75
    """
    d = _dprimes(dprime)
    if d.size == 0:
        return float("nan")
    return float(np.mean(norm.cdf(np.nan_to_num(d) / 2.0)))


def nuisance_summary(dprime_twin, dprime_nuisance, found, false_alarm_rate: float
                     ) -> dict[str, float | int]:
    """One set of faulty records: both d', the model's recall and the ideal recall at the
    model's false-alarm rate.

    Parameters
    ----------
    dprime_twin, dprime_nuisance : array_like of shape (n_records,)
        d' against the twin and against the nearest fault-free record.
    found : array_like of shape (n_records,)
        The model's decision (0/1) on each record.
    false_alarm_rate : float
        The model's false-alarm rate for the fault, read on records without it.

    Returns
    -------
    dict
        ``n``, ``median_dprime_twin``, ``median_dprime_nuisance``,
        ``share_visible_twin`` and ``share_visible_nuisance`` (d' >= :data:`VISIBLE_DPRIME`),
        ``model_recall``, ``model_false_alarm_rate``, ``ideal_recall_twin``,
        ``ideal_recall_nuisance`` (at the model's false-alarm rate).
    """
    dt, dn = _dprimes(dprime_twin), _dprimes(dprime_nuisance)
    hit = np.asarray(found, dtype=float)
    if not (dt.shape == dn.shape == hit.shape):
        raise ValueError(f"dprime_twin, dprime_nuisance and found must have one value per "
                         f"record each, got {dt.shape}, {dn.shape}, {hit.shape}")
    if not np.all(np.isin(hit, (0.0, 1.0))):
        raise ValueError("found must hold 0/1 decisions")
    if np.any(dn > dt * (1 + 1e-9)):
        raise ValueError("a nuisance-searched d' above its twin's: the twin is the search's "
                         "first candidate, so these do not belong together")
    alpha = _alpha(false_alarm_rate)
    n = int(dt.size)
    if n == 0:
        raise ValueError("no records to summarise")
    return {
        "n": n,
        "median_dprime_twin": float(np.nanmedian(dt)),
        "median_dprime_nuisance": float(np.nanmedian(dn)),
        "share_visible_twin": float(np.mean(np.nan_to_num(dt) >= VISIBLE_DPRIME)),
        "share_visible_nuisance": float(np.mean(np.nan_to_num(dn) >= VISIBLE_DPRIME)),
        "model_recall": float(hit.mean()),
        "model_false_alarm_rate": alpha,
        "ideal_recall_twin": ideal_recall(dt, alpha),
        "ideal_recall_nuisance": ideal_recall(dn, alpha),
    }


__all__ = ["VISIBLE_DPRIME", "ideal_accuracy", "ideal_recall", "nuisance_summary"]
