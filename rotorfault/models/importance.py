"""Which features drive each label's decision: permutation importance per label."""

from __future__ import annotations

import numpy as np
import pandas as pd
from sklearn.metrics import roc_auc_score


def feature_ranking(model, X: pd.DataFrame, Y, *, n_repeats: int = 3, seed: int = 0,
                    top: int | None = None) -> pd.DataFrame:
    """Permutation importance of every feature for every label: the drop of the label's
    ROC-AUC when the feature column is shuffled (Breiman 2001), averaged over ``n_repeats``.

    Parameters
    ----------
    model : fitted FeatureClassifier
    X : DataFrame of shape (n_samples, n_features)
        Evaluation features (columns as in training).
    Y : array_like of shape (n_samples, n_labels)
        0/1 labels.
    n_repeats : int
        Shuffles per feature.
    seed : int
        Seed of the shuffles.
    top : int, optional
        Keep only the ``top`` features per label.

    Returns
    -------
    ranking : DataFrame
        Columns ``label``, ``feature``, ``importance`` (mean AUC drop), ``std``, sorted by label
        and decreasing importance.

    Examples
    --------
    >>> from rotorfault.models import FeatureClassifier
    >>> rng = np.random.default_rng(0)
    >>> X = pd.DataFrame(rng.standard_normal((300, 3)), columns=["a", "b", "c"])
    >>> Y = np.column_stack([X["a"] > 0, X["c"] > 0]).astype(int)
    >>> clf = FeatureClassifier(max_iter=30, random_state=0).fit(X, Y)
    >>> r = feature_ranking(clf, X, Y, top=1)
    >>> r["feature"].tolist()
    ['a', 'c']
    """
    if not isinstance(X, pd.DataFrame):
        raise ValueError("X must be a DataFrame (feature names are what the ranking reports)")
    y = np.asarray(Y)
    if y.ndim != 2 or y.shape[0] != len(X) or not np.all(np.isin(y, (0, 1))):
        raise ValueError(f"Y must be a 0/1 matrix with {len(X)} rows")
    if not (isinstance(n_repeats, int) and n_repeats >= 1):
        raise ValueError(f"n_repeats={n_repeats!r} must be a positive integer")
    names = list(getattr(model, "label_names_", [f"label{k}" for k in range(y.shape[1])]))
    usable = [k for k in range(y.shape[1]) if np.unique(y[:, k]).size == 2]

    def aucs(frame: pd.DataFrame) -> np.ndarray:
        p = model.predict_proba(frame)
        return np.array([roc_auc_score(y[:, k], p[:, k]) for k in usable])

    base = aucs(X)
    rng = np.random.default_rng(seed)
    rows = []
    for col in X.columns:
        drops = []
        for _ in range(n_repeats):
            shuffled = X.copy()
            shuffled[col] = rng.permutation(shuffled[col].to_numpy())
            drops.append(base - aucs(shuffled))
        drops = np.array(drops)
        for j, k in enumerate(usable):
            rows.append({"label": names[k], "feature": col, "importance": drops[:, j].mean(),
                         "std": drops[:, j].std()})
    out = pd.DataFrame(rows).sort_values(["label", "importance"], ascending=[True, False])
    if top is not None:
        out = out.groupby("label", sort=False).head(top)
    order = {n: i for i, n in enumerate(names)}
    return out.sort_values(["label", "importance"], key=lambda s: s.map(order) if
                           s.name == "label" else -s).reset_index(drop=True)
