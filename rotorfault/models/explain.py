"""Per-record evidence: which features moved a decision, and how far.

For one record and one label, each feature in turn is set back to its typical training value
(:attr:`FeatureClassifier.feature_reference_`, the median) while the others keep theirs; the
drop in the label's probability is that feature's contribution.  It is a local, one-at-a-time
attribution (an occlusion test), cheap enough for every scored file: one ``predict_proba`` call
on ``n_features`` perturbed copies of the record.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from .feature_classifier import FeatureClassifier


@dataclass(frozen=True)
class Evidence:
    """One feature's part in one label's probability for one record."""

    label: str
    feature: str
    value: float
    typical: float
    delta: float            #: probability with the record's value minus with the typical one

    def __str__(self) -> str:
        return f"{self.feature} = {_fmt(self.value)} (typical {_fmt(self.typical)})"


def _fmt(v: float) -> str:
    if not math.isfinite(v):
        return "n/a"
    if v != 0 and (abs(v) >= 1e4 or abs(v) < 1e-2):
        return f"{v:.2e}"
    return f"{v:.3g}"


def feature_evidence(model: FeatureClassifier, X: pd.DataFrame, *, top: int = 3,
                     labels=None, present=None, exclude=()) -> list[dict[str, list[Evidence]]]:
    """The features that raised (or, for a label judged absent, lowered) each label's
    probability the most, per record.

    Parameters
    ----------
    model : FeatureClassifier
        Fitted, with ``feature_reference_``.
    X : DataFrame of shape (n_records, n_features)
        Feature rows in the model's column order.
    top : int, default 3
        Features kept per label.
    labels : sequence of str, optional
        Labels to explain (default: all).
    present : sequence of bool, optional
        The decision to explain per label of the model (default: each record's own
        probability against the threshold), e.g. a decision averaged over several windows.
    exclude : sequence of str
        Features never given as evidence (e.g. ``fluid``, which the user states).

    Returns
    -------
    evidence : list of dict
        One dict per record: label -> up to ``top`` :class:`Evidence`, the largest
        contributions towards the decision taken (positive ``delta`` for a label predicted
        present, negative for one predicted absent), largest first.  Missing (NaN) feature
        values are never given as evidence.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> X = pd.DataFrame({"a": rng.normal(size=300), "b": rng.normal(size=300)})
    >>> Y = np.column_stack([X["a"] > 1, X["b"] > 1]).astype(int)
    >>> clf = FeatureClassifier(max_iter=30, random_state=0).fit(X, Y)
    >>> ev = feature_evidence(clf, pd.DataFrame({"a": [2.5], "b": [0.0]}), top=1)
    >>> ev[0]["label0"][0].feature
    'a'
    """
    if not isinstance(model, FeatureClassifier) or not hasattr(model, "thresholds_"):
        raise ValueError("feature_evidence needs a fitted FeatureClassifier")
    if not hasattr(model, "feature_reference_"):
        raise ValueError("this model was fitted without feature reference values; refit it")
    if not isinstance(top, int) or top < 1:
        raise ValueError(f"top={top!r} must be a positive integer")
    if not isinstance(X, pd.DataFrame):
        raise ValueError("X must be a DataFrame with the model's feature columns")
    names = list(getattr(model, "feature_names_in_", X.columns))
    missing = [c for c in names if c not in X.columns]
    if missing:
        raise ValueError(f"X lacks {len(missing)} of the model's features, e.g. {missing[0]!r}")
    wanted = list(model.label_names_) if labels is None else list(labels)
    unknown = [lab for lab in wanted if lab not in model.label_names_]
    if unknown:
        raise ValueError(f"unknown label(s) {unknown}; valid: {', '.join(model.label_names_)}")
    cols = [model.label_names_.index(lab) for lab in wanted]
    if present is not None:
        present = np.asarray(present, dtype=bool)
        if present.shape != (len(model.label_names_),):
            raise ValueError(f"present must hold one bool per label "
                             f"({len(model.label_names_)}), got shape {present.shape}")
    excluded = np.isin(np.asarray(names, dtype=object), list(exclude))
    values = X[names].to_numpy(dtype=float)
    ref = np.asarray(model.feature_reference_, dtype=float)
    n_feat = len(names)
    out = []
    for row in values:
        perturbed = np.repeat(row[None], n_feat + 1, axis=0)
        idx = np.arange(n_feat)
        perturbed[idx + 1, idx] = ref
        p = model.predict_proba(pd.DataFrame(perturbed, columns=names))
        base, moved = p[0], p[1:]
        rec: dict[str, list[Evidence]] = {}
        for lab, k in zip(wanted, cols):
            on = present[k] if present is not None else base[k] >= model.thresholds_[k]
            delta = base[k] - moved[:, k]                  # > 0: the value raised p
            towards = np.where(np.isfinite(row) & ~excluded, delta if on else -delta, 0.0)
            order = np.argsort(-towards, kind="stable")
            rec[lab] = [Evidence(lab, names[j], float(row[j]), float(ref[j]), float(delta[j]))
                        for j in order[:top] if towards[j] > 1e-6]
        out.append(rec)
    return out


__all__ = ["Evidence", "feature_evidence"]
