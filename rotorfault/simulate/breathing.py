"""How much a simulated crack actually breathes: its opening ``f(t)`` rebuilt from a record.

A crack is only visible in the vibration through the stiffness change it makes, ``f(t)
R diag(dk_xi, dk_eta) R^T`` (physics.md 3.2).  With response-dependent breathing (3.3) the
opening follows the shaft deflection; when a large 1X orbit rotates with the shaft the crack
sees an almost constant deflection direction and stays open or closed (3.5, caveat), and a
crack that stays closed is a sound shaft.  These functions recompute ``f`` from the stored
positions with the same compiled force-law kernels the integrator uses, so that an evaluation
can show which cracked records could be diagnosed at all.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike

from ._jit import jit
from .crack import BREATHING_MODELS, BREATHING_REFERENCES, breathing_function, opening_cosine

if TYPE_CHECKING:
    from .dataset import Dataset


@jit
def _opening_kernel(dx, dy, theta_c, reference, model, n_terms, exponent, out):
    for i in range(dx.size):
        c = np.cos(theta_c[i])
        s = np.sin(theta_c[i])
        out[i] = breathing_function(opening_cosine(c, s, dx[i], dy[i], reference), model,
                                    n_terms, exponent)


def crack_opening(deflection: ArrayLike, crack_angle: ArrayLike, *, reference: str = "response",
                  model: str = "cosine", n_terms: int = 18, exponent: float = 1.0) -> np.ndarray:
    """Opening ``f`` in [0, 1] of a breathing crack along a trajectory (physics.md 3.3).

    Parameters
    ----------
    deflection : array_like of shape (2, n_samples)
        Shaft deflection ``d = q2 - q1`` (disk minus journal), x and y (m).
    crack_angle : array_like of shape (n_samples,)
        Crack angle ``theta_c = omega t + phi_u + beta`` (rad) at each sample.
    reference : {"response", "weight"}
        Opening angle from the actual deflection, or weight-dominated (deflection along -Y).
    model : {"cosine", "switching"}
        Breathing function (Mayes and Davies, or Gasch's step as a Fourier series).
    n_terms : int, default 18
        Series terms of the switching model.
    exponent : float, default 1.0
        Shape exponent ``f**exponent``.

    Returns
    -------
    opening : ndarray of shape (n_samples,)
        1 where the crack is fully open, 0 where it is closed.

    Examples
    --------
    A forward synchronous whirl along the crack normal keeps the crack open all the time:

    >>> theta = np.linspace(0, 4 * np.pi, 9)
    >>> d = 50e-6 * np.stack([np.cos(theta), np.sin(theta)])
    >>> crack_opening(d, theta).round(3).tolist()
    [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]

    Under the weight-dominated rule the same crack opens and closes once per revolution:

    >>> crack_opening(d, theta, reference="weight").round(3).tolist()
    [0.5, 0.0, 0.5, 1.0, 0.5, 0.0, 0.5, 1.0, 0.5]
    """
    d = np.asarray(deflection, dtype=np.float64)
    theta = np.asarray(crack_angle, dtype=np.float64)
    if d.ndim != 2 or d.shape[0] != 2:
        raise ValueError(f"deflection must have shape (2, n_samples), got {d.shape}")
    if theta.shape != (d.shape[1],):
        raise ValueError(f"crack_angle must have shape ({d.shape[1]},), got {theta.shape}")
    if not (np.isfinite(d).all() and np.isfinite(theta).all()):
        raise ValueError("deflection and crack_angle must be finite")
    if reference not in BREATHING_REFERENCES:
        raise ValueError(f"reference={reference!r} is not one of {sorted(BREATHING_REFERENCES)}")
    if model not in BREATHING_MODELS:
        raise ValueError(f"model={model!r} is not one of {sorted(BREATHING_MODELS)}")
    if isinstance(n_terms, bool) or not isinstance(n_terms, int | np.integer) or n_terms < 1:
        raise ValueError(f"n_terms={n_terms!r} must be a positive integer")
    if not (np.isfinite(exponent) and exponent > 0):
        raise ValueError(f"exponent={exponent} must be a positive number")
    out = np.empty(theta.size)
    _opening_kernel(np.ascontiguousarray(d[0]), np.ascontiguousarray(d[1]), theta,
                    BREATHING_REFERENCES[reference], BREATHING_MODELS[model], int(n_terms),
                    float(exponent), out)
    return out


#: Columns of :func:`crack_breathing_statistics`.
BREATHING_COLUMNS = ("crack_open_mean", "crack_breathing")


def crack_breathing_statistics(dataset: Dataset, ids: ArrayLike | None = None
                               ) -> pd.DataFrame:
    """Mean opening and breathing of the crack of each record of a dataset.

    Parameters
    ----------
    dataset : rotorfault.simulate.dataset.Dataset
        A generated dataset (its stored disk and journal positions and metadata are used).
    ids : array_like of int, optional
        Record ids (default: every good record).

    Returns
    -------
    stats : DataFrame
        Indexed by ``record_id``: ``crack_open_mean`` (time-mean of ``f``, 0: closed all the
        time) and ``crack_breathing`` (standard deviation of ``f`` over the record: 0 for a
        crack that never opens or closes; 0.354 for full cosine breathing).  Both are 0 for
        records without a crack.

    Notes
    -----
    A crack that stays open still softens the shaft asymmetrically, so gravity sag makes 2X;
    one that stays closed (``crack_open_mean`` near 0) leaves no trace in the vibration.

    Examples
    --------
    >>> from rotorfault.simulate import load_dataset
    >>> stats = crack_breathing_statistics(load_dataset("data/train"))  # doctest: +SKIP
    >>> (stats["crack_open_mean"] < 0.1).sum()      # cracks closed all the time  # doctest: +SKIP
    """
    meta = dataset.metadata
    if ids is None:
        ids = meta.loc[meta["good"], "record_id"].to_numpy()
    ids = np.atleast_1d(np.asarray(ids))
    if ids.dtype.kind not in "iu":
        raise ValueError("ids must be integer record ids")
    if ids.size and (ids.min() < 0 or ids.max() >= len(meta)):
        raise ValueError(f"record ids must lie in 0..{len(meta) - 1}")
    flagged = ids[~meta["good"].to_numpy()[ids]]
    if flagged.size:
        raise ValueError(f"flagged records carry no data: {flagged[:3].tolist()}")
    channels = ["disk_x", "disk_y", "journal_x", "journal_y"]
    t = dataset.time
    rows = []
    for rid in ids:
        row = meta.iloc[int(rid)]
        if float(row["crack_depth"]) <= 0.0:
            rows.append((int(rid), 0.0, 0.0))
            continue
        q = dataset.signals(int(rid), channels=channels)[0]
        theta = row["omega"] * (row["t0_s"] + t) + row["unbalance_phase"] + row["crack_beta"]
        f = crack_opening(q[0:2] - q[2:4], theta, reference=str(row["crack_reference"]),
                          model=str(row["crack_model"]), n_terms=int(row["crack_terms"]),
                          exponent=float(row["crack_exponent"]))
        rows.append((int(rid), float(f.mean()), float(f.std())))
    return pd.DataFrame(rows, columns=["record_id", *BREATHING_COLUMNS]).set_index("record_id")
