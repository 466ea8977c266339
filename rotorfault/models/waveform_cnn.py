"""A 1-D convolutional network on x/y waveforms resampled to a fixed number of samples per
revolution, so that what it learns does not depend on the speed."""

from __future__ import annotations

import numbers

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin, MultiOutputMixin
from sklearn.utils.validation import check_is_fitted

from ..features._checks import as_signal, check_fs
from ..simulate.labels import FAULT_LABELS


def _angle_grid_inputs(signals, fs: float, speed_hz, samples_per_rev: int, n_revs: int
                       ) -> tuple[float, np.ndarray, np.ndarray]:
    """Validated (fs, signals of shape (n_records, n_channels, n_samples), speed per record)
    for a grid of ``samples_per_rev`` points per revolution over ``n_revs`` revolutions."""
    fs = check_fs(fs)
    sig = as_signal(signals, "signals")
    if sig.ndim != 3:
        raise ValueError(f"signals must have shape (n_records, n_channels, n_samples), got "
                         f"{sig.shape}")
    speed = np.broadcast_to(np.asarray(speed_hz, dtype=float), sig.shape[:1])
    if np.any(~np.isfinite(speed)) or np.any(speed <= 0):
        raise ValueError("speed_hz must be positive")
    for name, v in (("samples_per_rev", samples_per_rev), ("n_revs", n_revs)):
        if not isinstance(v, numbers.Integral) or v < 1:
            raise ValueError(f"{name}={v!r} must be a positive integer")
    revs_available = speed * sig.shape[-1] / fs
    if np.any(revs_available < n_revs):
        raise ValueError(f"records hold {revs_available.min():.1f} revolutions; the network "
                         f"needs {n_revs}")
    # the grid may be up to twice as fine as the samples (linear interpolation between them);
    # finer would invent waveform detail
    if np.any(speed * samples_per_rev > 2.0 * fs):
        raise ValueError(f"fs={fs:g} Hz is too low for {samples_per_rev} samples per "
                         "revolution at this speed")
    return fs, sig, speed


def resample_to_revolutions(signals, fs: float, speed_hz, *, samples_per_rev: int = 64,
                            n_revs: int = 16) -> np.ndarray:
    """Waveforms on a shaft-angle grid: ``samples_per_rev`` points per revolution over the
    first ``n_revs`` revolutions, each channel centred and the record scaled by its RMS (the
    network sees the shape; absolute size is a separate matter).

    Parameters
    ----------
    signals : array_like, shape (n_records, n_channels, n_samples)
    fs : float
        Sample rate (Hz).
    speed_hz : float or array_like of shape (n_records,)
    samples_per_rev, n_revs : int

    Returns
    -------
    waveforms : ndarray of shape (n_records, n_channels, samples_per_rev * n_revs), float32

    Examples
    --------
    >>> t = np.arange(10_000) / 10_000.0
    >>> w = resample_to_revolutions(np.cos(2 * np.pi * 25 * t)[None, None], 1e4, 25.0,
    ...                             samples_per_rev=8, n_revs=2)
    >>> w.shape, [round(float(v), 2) for v in w[0, 0, :3]]
    ((1, 1, 16), [1.41, 1.0, 0.0])
    """
    fs, sig, speed = _angle_grid_inputs(signals, fs, speed_hz, samples_per_rev, n_revs)
    n = sig.shape[-1]
    t = np.arange(n) / fs
    out = np.empty((sig.shape[0], sig.shape[1], samples_per_rev * n_revs), dtype=np.float32)
    grid = np.arange(samples_per_rev * n_revs) / samples_per_rev      # revolutions
    for i in range(sig.shape[0]):
        tk = grid / speed[i]
        rec = sig[i] - sig[i].mean(axis=-1, keepdims=True)
        scale = np.sqrt(np.mean(rec**2))
        rec = rec / scale if scale > 0 else rec
        for c in range(sig.shape[1]):
            out[i, c] = np.interp(tk, t, rec[c])
    return out


#: Layout version of :func:`cnn_inputs` (1: the shapes and two context channels; 2, since
#: stop 37: also each channel's residual after its mean and 1X, that residual synchronously
#: averaged over the whole record, and two more context channels).  A trained network's
#: channel count tells which it reads (:func:`cnn_input_version`).
CNN_INPUTS_VERSION = 2
#: Most blocks of ``n_revs`` revolutions the synchronous average of :func:`cnn_inputs` takes.
MAX_SYNC_BLOCKS = 64


def synchronous_residuals(signals, fs: float, speed_hz, *, samples_per_rev: int = 64,
                          n_revs: int = 16, max_blocks: int = MAX_SYNC_BLOCKS
                          ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """What is left of each channel after its mean and 1X line, on a shaft-angle grid.

    Each record is resampled to ``samples_per_rev`` points per revolution over as many whole
    blocks of ``n_revs`` revolutions as it holds (at most ``max_blocks``).  The mean and the
    1X line of each channel are fitted over all of them by least squares (on whole
    revolutions the constant, cosine and sine are orthogonal) and removed, as d' measures a
    fault (an unknown unbalance or sag can make any DC and 1X).  The residual is then read
    twice, both scaled by the record's residual RMS: its first block, and its average over
    the blocks (the time-synchronous average), in which every line that repeats each
    ``n_revs`` revolutions (orders ``k / n_revs``) stays and the noise falls by the square
    root of the number of blocks.

    Parameters
    ----------
    signals : array_like, shape (n_records, n_channels, n_samples)
    fs : float
        Sample rate (Hz).
    speed_hz : float or array_like of shape (n_records,)
    samples_per_rev, n_revs, max_blocks : int

    Returns
    -------
    first, average : ndarray of shape (n_records, n_channels, samples_per_rev * n_revs)
        The residual's first block and its synchronous average (float32).
    residual_share : ndarray of shape (n_records,)
        The residual's RMS over the record's RMS about its mean.
    n_blocks : ndarray of shape (n_records,)
        Blocks averaged.

    Examples
    --------
    >>> fs, f = 5000.0, 25.0
    >>> t = np.arange(5000) / fs
    >>> x = np.cos(2 * np.pi * f * t) + 0.1 * np.cos(4 * np.pi * f * t + 0.3)
    >>> first, avg, share, blocks = synchronous_residuals(x[None, None], fs, f, n_revs=4)
    >>> blocks.tolist(), round(float(share[0]), 2)       # 25 revolutions: 6 blocks of 4
    ([6], 0.1)
    """
    fs, sig, speed = _angle_grid_inputs(signals, fs, speed_hz, samples_per_rev, n_revs)
    if (isinstance(max_blocks, bool) or not isinstance(max_blocks, numbers.Integral)
            or max_blocks < 1):
        raise ValueError(f"max_blocks={max_blocks!r} must be a positive integer")
    n = sig.shape[-1]
    t = np.arange(n) / fs
    width = samples_per_rev * n_revs
    first = np.empty((sig.shape[0], sig.shape[1], width), dtype=np.float32)
    average = np.empty_like(first)
    share = np.empty(sig.shape[0])
    blocks = np.empty(sig.shape[0], dtype=int)
    for i in range(sig.shape[0]):
        nb = int(max(1, min(max_blocks, np.floor(speed[i] * n / fs * (1 + 1e-12)) // n_revs)))
        grid = np.arange(nb * width) / samples_per_rev             # revolutions
        w = np.stack([np.interp(grid / speed[i], t, ch) for ch in sig[i]])
        angle = 2 * np.pi * grid
        mean = w.mean(axis=1, keepdims=True)
        a = 2 * np.mean(w * np.cos(angle), axis=1, keepdims=True)
        b = 2 * np.mean(w * np.sin(angle), axis=1, keepdims=True)
        r = w - mean - a * np.cos(angle) - b * np.sin(angle)
        total = float(np.sqrt(np.mean((w - mean) ** 2)))
        rms = float(np.sqrt(np.mean(r**2)))
        scale = max(rms, 1e-12 * total, 1e-300)
        first[i] = r[:, :width] / scale
        average[i] = r.reshape(sig.shape[1], nb, width).mean(axis=1) / scale
        share[i] = rms / total if total > 0 else 0.0
        blocks[i] = nb
    return first, average, share, blocks


def cnn_inputs(signals, fs: float, speed_hz, fluid, *, samples_per_rev: int = 64,
               n_revs: int = 16) -> np.ndarray:
    """Network input of records (layout :data:`CNN_INPUTS_VERSION`): the revolution-resampled
    shapes of every probe channel (:func:`resample_to_revolutions`), two constant context
    channels, the medium (0 dry, 1 immersed: known context) and ``log10`` of the record's RMS
    in micrometres (its size, which the shape normalisation removes), then each channel's
    residual after its mean and 1X and that residual's synchronous average
    (:func:`synchronous_residuals`), and two more constant channels: ``log10`` of the
    residual's share of the record's RMS and of the blocks averaged.

    The residual is where a crack's 2X or a rub's harmonics sit beside the 1X that an
    unknown unbalance makes any size; the average keeps them at a lower noise (measured on
    the default run, stop 37, two seeds: crack ROC-AUC at 10 dB 0.57-0.64 against 0.47-0.49
    on the shapes alone, exact match 0.287-0.323 against 0.259).

    Parameters
    ----------
    signals : array_like, shape (n_records, n_channels, n_samples)
        Displacements (m).
    fs : float
    speed_hz : float or array_like of shape (n_records,)
    fluid : array_like of shape (n_records,)
        0/1 medium.

    Returns
    -------
    X : ndarray of shape (n_records, 3 * n_channels + 4, samples_per_rev * n_revs), float32
    """
    sig = as_signal(signals, "signals")
    shapes = resample_to_revolutions(sig, fs, speed_hz, samples_per_rev=samples_per_rev,
                                     n_revs=n_revs)
    medium = np.asarray(fluid, dtype=float).reshape(-1)
    if medium.shape != (sig.shape[0],) or not np.all(np.isin(medium, (0.0, 1.0))):
        raise ValueError(f"fluid must be 0/1, one value per record ({sig.shape[0]})")
    rms = np.sqrt(np.mean((sig - sig.mean(axis=-1, keepdims=True)) ** 2, axis=(1, 2)))
    size = np.log10(np.maximum(rms * 1e6, 1e-6))
    first, average, share, blocks = synchronous_residuals(
        sig, fs, speed_hz, samples_per_rev=samples_per_rev, n_revs=n_revs)
    width = shapes.shape[-1]

    def constant(*columns):
        ctx = np.stack(columns, axis=1).astype(np.float32)[:, :, None]
        return np.broadcast_to(ctx, ctx.shape[:2] + (width,))

    return np.concatenate([shapes, constant(medium, size), first, average,
                           constant(np.log10(np.maximum(share, 1e-6)), np.log10(blocks))],
                          axis=1)


def cnn_input_version(n_network_channels: int, n_probe_channels: int) -> int:
    """Which layout of :func:`cnn_inputs` a network with ``n_network_channels`` input
    channels reads records of ``n_probe_channels`` probe channels in (1 or 2); a clear error
    for neither.

    Examples
    --------
    >>> cnn_input_version(6, 4), cnn_input_version(16, 4)
    (1, 2)
    """
    layouts = {n_probe_channels + 2: 1, 3 * n_probe_channels + 4: 2}
    if n_network_channels not in layouts:
        raise ValueError(f"the network reads {n_network_channels} input channels, which is "
                         f"no CNN input layout of {n_probe_channels} probe channels "
                         f"({' or '.join(str(k) for k in layouts)})")
    return layouts[n_network_channels]


def _network(n_in: int, n_out: int, width: int):
    import torch.nn as nn

    return nn.Sequential(
        nn.Conv1d(n_in, width, 7, padding=3), nn.BatchNorm1d(width), nn.ReLU(),
        nn.MaxPool1d(2),
        nn.Conv1d(width, 2 * width, 5, padding=2), nn.BatchNorm1d(2 * width), nn.ReLU(),
        nn.MaxPool1d(2),
        nn.Conv1d(2 * width, 2 * width, 3, padding=1), nn.ReLU(),
        nn.AdaptiveAvgPool1d(1), nn.Flatten(), nn.Linear(2 * width, n_out))


class WaveformCNN(MultiOutputMixin, ClassifierMixin, BaseEstimator):
    """Multi-label 1-D CNN on revolution-resampled waveforms (see
    :func:`resample_to_revolutions`), trained with a binary cross-entropy per label, Adam,
    early stopping on a validation split, deterministic for a given ``random_state``.

    Parameters
    ----------
    width : int, default 16
        Channels of the first convolution (the others are twice this).
    epochs : int, default 80
    batch_size : int, default 64
    learning_rate : float, default 1e-3
    patience : int, default 12
        Epochs without validation improvement before stopping (the best weights are kept).
    validation_fraction : float, default 0.2
    device : {"auto", "cpu", "cuda"}, default "auto"
    progress : bool, default False
        Print one line per epoch (loss, validation loss).
    random_state : int, default 0
    label_names : sequence of str, optional
        Names of the columns of ``Y`` (default: the four fault labels when ``Y`` has four
        columns, else ``label0, label1, ...``); a machine's model names its own labels.

    Attributes
    ----------
    network_ : torch.nn.Module
    n_channels_, n_points_ : int
        Input layout seen in ``fit``.
    label_names_ : list of str
    thresholds_ : ndarray of shape (n_labels,)  (0.5)
    history_ : list of (train_loss, val_loss)

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> X = rng.standard_normal((64, 2, 128)).astype(np.float32)
    >>> y = (X[:, 0, :64].mean(axis=1) > 0).astype(int)
    >>> X[y == 1, 1] += np.sin(np.arange(128) * 0.5)              # a learnable pattern
    >>> m = WaveformCNN(epochs=5, random_state=0).fit(X, y[:, None])
    >>> m.predict_proba(X[:2]).shape
    (2, 1)
    """

    def __init__(self, *, width: int = 16, epochs: int = 80, batch_size: int = 64,
                 learning_rate: float = 1e-3, patience: int = 12,
                 validation_fraction: float = 0.2, device: str = "auto",
                 progress: bool = False, random_state: int = 0,
                 label_names: list[str] | None = None) -> None:
        self.width = width
        self.epochs = epochs
        self.batch_size = batch_size
        self.learning_rate = learning_rate
        self.patience = patience
        self.validation_fraction = validation_fraction
        self.device = device
        self.progress = progress
        self.random_state = random_state
        self.label_names = label_names

    def _check_params(self) -> None:
        for name, low in (("width", 1), ("epochs", 1), ("batch_size", 1), ("patience", 1)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, numbers.Integral) or v < low:
                raise ValueError(f"{name}={v!r} must be an integer >= {low}")
        if not (isinstance(self.learning_rate, numbers.Real) and self.learning_rate > 0):
            raise ValueError(f"learning_rate={self.learning_rate!r} must be > 0")
        if not (isinstance(self.validation_fraction, numbers.Real)
                and 0 < self.validation_fraction < 1):
            raise ValueError(f"validation_fraction={self.validation_fraction!r} must lie in "
                             "(0, 1)")
        if self.device not in ("auto", "cpu", "cuda"):
            raise ValueError(f"device={self.device!r} is not one of 'auto', 'cpu', 'cuda'")
        if not isinstance(self.random_state, numbers.Integral):
            raise ValueError("random_state must be an integer (the CNN is always seeded)")

    def _device(self):
        import torch

        if self.device == "auto":
            return torch.device("cuda" if torch.cuda.is_available() else "cpu")
        if self.device == "cuda" and not torch.cuda.is_available():
            raise ValueError("device='cuda' but no CUDA device is available")
        return torch.device(self.device)

    @staticmethod
    def _check_X(X, n_channels=None, n_points=None) -> np.ndarray:
        arr = np.asarray(X, dtype=np.float32)
        if arr.ndim != 3:
            raise ValueError(f"X must have shape (n_records, n_channels, n_points) (from "
                             f"resample_to_revolutions), got {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ValueError("X contains NaN or infinity")
        if n_channels is not None and arr.shape[1:] != (n_channels, n_points):
            raise ValueError(f"X has layout {arr.shape[1:]}, but the network was trained on "
                             f"({n_channels}, {n_points})")
        return arr

    def fit(self, X, y, *, groups=None) -> WaveformCNN:
        """Train the network.

        Parameters
        ----------
        X : array_like of shape (n_records, n_channels, n_points)
            Waveforms from :func:`resample_to_revolutions` (extra constant channels, e.g. the
            medium, are fine).
        y : array_like of shape (n_records, n_labels)
            0/1 labels.
        groups : array_like of shape (n_records,), optional
            Records of one group stay on one side of the validation split (a record and its
            training twins: :func:`~rotorfault.simulate.training_twins.twin_groups`), so that
            early stopping is not judged on near-copies of training records.  Default: every
            record its own group.

        Returns
        -------
        self
        """
        import torch

        self._check_params()
        X = self._check_X(X)
        Y = np.asarray(y)
        if Y.ndim == 1:
            Y = Y[:, None]
        if Y.ndim != 2 or Y.shape[0] != X.shape[0]:
            raise ValueError(f"y must have shape ({X.shape[0]}, n_labels), got {np.shape(y)}")
        if not np.all(np.isin(Y, (0, 1))):
            raise ValueError("y must hold 0/1 labels only")
        if X.shape[0] < 10:
            raise ValueError(f"need at least 10 training records, got {X.shape[0]}")
        n_labels = Y.shape[1]
        if self.label_names is not None:
            names = [str(n) for n in self.label_names]
            if len(names) != n_labels:
                raise ValueError(f"label_names has {len(names)} names for {n_labels} labels")
        elif n_labels == len(FAULT_LABELS):
            names = list(FAULT_LABELS)
        else:
            names = [f"label{k}" for k in range(n_labels)]
        self.label_names_ = names
        self.n_channels_, self.n_points_ = X.shape[1], X.shape[2]
        self.n_features_in_ = X.shape[1] * X.shape[2]
        torch.manual_seed(self.random_state)
        rng = np.random.default_rng(self.random_state)
        val, tr = self._validation_split(X.shape[0], groups, rng)
        dev = self._device()
        net = _network(X.shape[1], n_labels, self.width).to(dev)
        opt = torch.optim.Adam(net.parameters(), lr=self.learning_rate)
        loss_fn = torch.nn.BCEWithLogitsLoss()
        xt = torch.from_numpy(X).to(dev)
        yt = torch.from_numpy(Y.astype(np.float32)).to(dev)
        best, best_state, waited = np.inf, None, 0
        self.history_ = []
        for epoch in range(self.epochs):
            net.train()
            perm = rng.permutation(tr)
            total = 0.0
            for start in range(0, perm.size, self.batch_size):
                idx = torch.from_numpy(perm[start: start + self.batch_size]).to(dev)
                opt.zero_grad()
                loss = loss_fn(net(xt[idx]), yt[idx])
                loss.backward()
                opt.step()
                total += float(loss.detach()) * idx.numel()
            net.eval()
            with torch.no_grad():
                vidx = torch.from_numpy(val).to(dev)
                vloss = float(loss_fn(net(xt[vidx]), yt[vidx]))
            self.history_.append((total / max(tr.size, 1), vloss))
            if self.progress:
                print(f"epoch {epoch + 1:3d}/{self.epochs}  loss {self.history_[-1][0]:.4f}  "
                      f"val {vloss:.4f}", flush=True)
            if vloss < best - 1e-6:
                best, waited = vloss, 0
                best_state = {k: v.detach().clone() for k, v in net.state_dict().items()}
            else:
                waited += 1
                if waited >= self.patience:
                    break
        if best_state is None:
            raise ValueError("the validation loss was never finite: training diverged "
                             f"(last {self.history_[-1][1]}); lower learning_rate")
        net.load_state_dict(best_state)
        net.eval()
        self.network_ = net.cpu()
        self.thresholds_ = np.full(n_labels, 0.5)
        return self

    def _validation_split(self, n: int, groups, rng: np.random.Generator
                          ) -> tuple[np.ndarray, np.ndarray]:
        """Indices of the validation and training records: about ``validation_fraction`` of
        the records, whole groups at a time, drawn at random."""
        n_val = max(1, int(round(self.validation_fraction * n)))
        if groups is None:
            order = rng.permutation(n)
            return order[:n_val], order[n_val:]
        g = np.asarray(groups)
        if g.shape != (n,):
            raise ValueError(f"groups must have shape ({n},), got {g.shape}")
        names, inverse, counts = np.unique(g, return_inverse=True, return_counts=True)
        if names.size < 2:
            raise ValueError("groups must hold at least two groups to split off a "
                             "validation set")
        drawn = rng.permutation(names.size)
        n_groups = int(np.searchsorted(np.cumsum(counts[drawn]), n_val)) + 1
        n_groups = min(n_groups, names.size - 1)        # leave at least one group to train
        in_val = np.isin(inverse, drawn[:n_groups])
        return rng.permutation(np.flatnonzero(in_val)), rng.permutation(np.flatnonzero(~in_val))

    def predict_proba(self, X) -> np.ndarray:
        """Probability of each label, shape ``(n_records, n_labels)``."""
        import torch

        check_is_fitted(self, "network_")
        X = self._check_X(X, self.n_channels_, self.n_points_)
        with torch.no_grad():
            logits = self.network_(torch.from_numpy(X))
        return torch.sigmoid(logits).numpy().astype(np.float64)

    def predict(self, X) -> np.ndarray:
        """0/1 decision per label, shape ``(n_records, n_labels)``."""
        return (self.predict_proba(X) >= self.thresholds_).astype(int)
