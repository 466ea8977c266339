"""Order phasors fitted on the raw samples: a least-squares order track without resampling.

Computed order tracking (:func:`~rotorfault.features.order_tracking.order_spectra`) resamples
each signal to a uniform shaft-angle grid and takes an FFT per block.  On a coarse grid (16
samples per revolution, enough to resolve 7X) the noise of the samples between the grid
points is not averaged away, and the noise above the grid's Nyquist order folds into the low
orders: at 17-80 Hz and 2 kHz the detection statistic of a 2X line reaches 0.48 of what the
samples allow (``benchmarks/bench_transient.py``).  Detection of a weak order line wants
every sample.

:func:`block_order_phasors` fits, in each block of whole shaft revolutions, the mean and the
cosine and sine of every half order up to a ceiling on the raw samples, with the shaft angle
at each sample, and returns the complex phasor of each order (``x ~ Re(c exp(i k theta))``)
with its noise variance: the least-squares covariance ``sigma^2 (B^T B)^-1`` with
``sigma^2`` the block's broadband noise, read from the residual's projections on the odd
quarter orders (0.25X, 0.75X, ... up to :data:`MAX_NOISE_ORDERS` of them below the Nyquist
share: between the fitted half orders) as their median power over ``ln 2`` (for white noise
the power of a projection is exponential; the median ignores a few narrow lines the fit does
not hold, such as an oil whip or a rub's quasi-periodic whirl), pooled over the block and
its neighbours (:data:`NOISE_BLOCKS`); the quarter orders beside the mean and the drifting
orders, which their fit takes noise from, are left out. One compiled kernel fits every
block. This is the Gaussian maximum-likelihood estimate of a line of a slowly varying
amplitude, the building block of a generalised likelihood-ratio detector
(:func:`~rotorfault.features.transient.matched_2x_statistic`).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numpy as np
from numba import njit

from ._checks import check_count, check_fs
from .order_tracking import shaft_angle

#: Highest order fitted by default (half orders up to it; lowered per block to stay below
#: :data:`NYQUIST_SHARE` of the sample rate).
DEFAULT_MAX_ORDER = 8.0
#: A fitted order's frequency stays below this share of the sample rate in its block.
NYQUIST_SHARE = 0.45
#: Orders whose phasor may drift across a block (a linear and a quadratic term in the shaft
#: angle beside the constant one): through a run-up the 1X changes by several per cent in
#: four revolutions near a resonance, and a rectangular least-squares block would leak a
#: drifting 1X into every other order (1.8e-3 of a 2 %-damped peak in 0.5X with the linear
#: term alone, under 1e-3 with both).
DRIFT_ORDERS = (1.0, 2.0)
#: The noise of a block is read at up to this many odd quarter orders (0.25X, 0.75X, ...):
#: between the half orders, where neither the fitted lines nor a rub's or a loose
#: housing's sub-harmonics (multiples of 0.5X) sit.
MAX_NOISE_ORDERS = 128
#: Blocks whose noise projections are pooled for a block's noise (the block and its
#: neighbours; odd).
NOISE_BLOCKS = 3


@dataclass(frozen=True)
class OrderPhasors:
    """Per-block order phasors of :func:`block_order_phasors`.

    Attributes
    ----------
    speed_hz : ndarray of shape (n_blocks,)
        Mean rotation frequency of each block (Hz).
    orders : ndarray of shape (n_orders,)
        The orders of ``phasors`` (multiples of the shaft speed).
    phasors : ndarray of shape (n_channels, n_blocks, n_orders), complex
        ``c`` with ``x(t) ~ Re(c exp(i k theta(t)))`` in each block (signal units); NaN where
        an order lies above :data:`NYQUIST_SHARE` of the sample rate in that block.
    noise_var : ndarray of shape (n_channels, n_blocks, n_orders)
        ``E|c - E c|^2`` of each phasor under the block's white-noise level (signal units
        squared); NaN where the phasor is.
    sigma2 : ndarray of shape (n_channels, n_blocks)
        The blocks' broadband noise variance per sample.
    n_samples : ndarray of shape (n_blocks,)
        Samples in each block.
    """

    speed_hz: np.ndarray
    orders: np.ndarray
    phasors: np.ndarray
    noise_var: np.ndarray
    sigma2: np.ndarray
    n_samples: np.ndarray

    def order(self, k: float) -> int:
        """Index of order ``k`` in :attr:`orders` (ValueError when it was not fitted)."""
        hit = np.flatnonzero(np.isclose(self.orders, k))
        if hit.size == 0:
            raise ValueError(f"order {k!r} was not fitted; fitted: {self.orders.tolist()}")
        return int(hit[0])


@njit(cache=True, nogil=True, error_model="numpy")
def _fit_blocks(x, theta, edges, n_keep, n_orders, drift, n_free, noise_order
                ):  # pragma: no cover (compiled)
    """Least-squares fit per block: mean, cosine and sine of the first ``n_keep[k]`` half
    orders, and a linear and a quadratic term in the angle of the ``drift`` ones; the
    residual's noise from its projections on those of the first ``n_free[k]`` odd quarter
    orders where ``noise_order``.  Returns the phasors' real and imaginary parts (n_ch, n_blocks,
    n_orders), ``(B^T B)^-1_aa + (B^T B)^-1_bb`` per order (n_blocks, n_orders) and the noise
    projections' power per sample (n_ch, n_blocks, len(noise_order); NaN: not read)."""
    n_ch, n = x.shape
    n_blocks = edges.size - 1
    re = np.zeros((n_ch, n_blocks, n_orders))
    im = np.zeros((n_ch, n_blocks, n_orders))
    var_a = np.zeros((n_blocks, n_orders))
    noise_power = np.full((n_ch, n_blocks, noise_order.size), np.nan)
    for k in range(n_blocks):
        lo, hi, m = edges[k], edges[k + 1], n_keep[k]
        nd = 0
        for d in drift:
            if d < m:
                nd += 1
        p = 1 + 2 * m + 4 * nd
        length = hi - lo
        if m == 0 or length < p + 8 or n_free[k] < 1:
            continue
        basis = np.empty((length, p))
        mid = 0.5 * (theta[lo] + theta[hi - 1])
        width = theta[hi - 1] - theta[lo]
        for t in range(length):
            th = theta[lo + t]
            step_c, step_s = math.cos(0.5 * th), math.sin(0.5 * th)
            c, s = 1.0, 0.0
            basis[t, 0] = 1.0
            for j in range(m):
                c, s = c * step_c - s * step_s, s * step_c + c * step_s
                basis[t, 1 + j] = c
                basis[t, 1 + m + j] = s
            ramp = (th - mid) / width                      # -1/2 ... 1/2 over the block
            curve = ramp * ramp - 1.0 / 12.0               # its mean over the block is ~0
            col = 1 + 2 * m
            for d in drift:
                if d < m:
                    basis[t, col] = ramp * basis[t, 1 + d]
                    basis[t, col + nd] = ramp * basis[t, 1 + m + d]
                    basis[t, col + 2 * nd] = curve * basis[t, 1 + d]
                    basis[t, col + 3 * nd] = curve * basis[t, 1 + m + d]
                    col += 1
        gram_inv = np.linalg.inv(basis.T @ basis)
        block = np.ascontiguousarray(x[:, lo:hi].T)                 # (length, n_ch)
        coef = gram_inv @ (basis.T @ block)                         # (p, n_ch)
        resid = block - basis @ coef                                # (length, n_ch)
        nf = n_free[k]
        proj = np.zeros((n_ch, nf), dtype=np.complex128)
        for t in range(length):
            th = theta[lo + t]
            w = complex(math.cos(0.25 * th), -math.sin(0.25 * th))
            step = complex(math.cos(0.5 * th), -math.sin(0.5 * th))
            for q in range(nf):
                for ch in range(n_ch):
                    proj[ch, q] += resid[t, ch] * w
                w *= step
        for ch in range(n_ch):
            for q in range(nf):
                if noise_order[q]:
                    noise_power[ch, k, q] = abs(proj[ch, q]) ** 2 / length
            for j in range(m):
                re[ch, k, j] = coef[1 + j, ch]
                im[ch, k, j] = -coef[1 + m + j, ch]
        for j in range(m):
            var_a[k, j] = gram_inv[1 + j, 1 + j] + gram_inv[1 + m + j, 1 + m + j]
    return re, im, var_a, noise_power


def block_order_phasors(x, fs: float, *, speed_hz=None, keyphasor=None,
                        revs_per_block: int = 4, max_order: float = DEFAULT_MAX_ORDER
                        ) -> OrderPhasors:
    """Least-squares phasors of the half orders in blocks of whole revolutions.

    Parameters
    ----------
    x : array_like of shape (n_samples,) or (n_channels, n_samples)
        Signals (any unit).
    fs : float
        Sample rate (Hz).
    speed_hz, keyphasor : array_like of shape (n_samples,)
        Exactly one: the rotation frequency at each sample (Hz, > 0) or once-per-revolution
        pulses (:func:`~rotorfault.features.order_tracking.shaft_angle`).
    revs_per_block : int
        Whole revolutions per (non-overlapping) block; samples after the last whole block
        are not used.  Four put 0.25X-spaced residual bins between the fitted lines.
    max_order : float
        Highest order fitted (>= 1; every half order from 0.5 up to it, and the mean).

    Returns
    -------
    OrderPhasors

    Examples
    --------
    >>> fs, n = 2000.0, 8000
    >>> sp = np.linspace(20.0, 60.0, n)
    >>> th = shaft_angle(fs, speed_hz=sp)
    >>> sig = 3.0 * np.cos(th + 0.5) + 0.2 * np.cos(2 * th - 1.0)
    >>> p = block_order_phasors(sig, fs, speed_hz=sp)
    >>> c1, c2 = p.phasors[0, :, p.order(1.0)], p.phasors[0, :, p.order(2.0)]
    >>> np.allclose(c1, 3.0 * np.exp(0.5j)), np.allclose(c2, 0.2 * np.exp(-1j))
    (True, True)
    """
    fs = check_fs(fs)
    xa = np.asarray(x, dtype=np.float64)
    xa = xa[None] if xa.ndim == 1 else xa
    if xa.ndim != 2 or xa.shape[-1] < 8:
        raise ValueError(f"x must have shape (n_samples,) or (n_channels, n_samples) with at "
                         f"least 8 samples, got {np.shape(x)}")
    if not np.all(np.isfinite(xa)):
        raise ValueError("x must be finite")
    revs_per_block = check_count(revs_per_block, "revs_per_block")
    if isinstance(max_order, bool) or not isinstance(max_order, int | float) \
            or not math.isfinite(max_order) or max_order < 1:
        raise ValueError(f"max_order={max_order!r} must be a number >= 1")
    n = xa.shape[-1]
    if speed_hz is not None and np.shape(speed_hz) != (n,):
        raise ValueError(f"speed_hz must have shape ({n},), got {np.shape(speed_hz)}")
    theta = shaft_angle(fs, speed_hz=speed_hz, keyphasor=keyphasor)
    if theta.shape != (n,):
        raise ValueError(f"the speed or keyphasor channel must have {n} samples")
    orders = np.arange(1, int(math.floor(2 * max_order)) + 1) / 2.0
    revs = (theta - theta[0]) / (2 * math.pi)
    n_blocks = int(revs[-1] // revs_per_block)
    n_ch, n_ord = xa.shape[0], orders.size
    phasors = np.full((n_ch, n_blocks, n_ord), np.nan + 0j)
    noise_var = np.full((n_ch, n_blocks, n_ord), np.nan)
    if n_blocks == 0:
        empty = np.zeros(0)
        return OrderPhasors(empty, orders, phasors, noise_var, np.zeros((n_ch, 0)),
                            np.zeros(0, dtype=int))
    block = (revs // revs_per_block).astype(int)
    edges = np.searchsorted(block, np.arange(n_blocks + 1)).astype(np.int64)
    counts = np.diff(edges)
    span = theta[np.maximum(edges[1:] - 1, 0)] - theta[edges[:-1]]
    with np.errstate(divide="ignore", invalid="ignore"):
        speeds = np.where(counts >= 2, span / (2 * math.pi) * fs / (counts - 1), np.nan)
    # the orders of each block below the Nyquist share: a prefix of ``orders`` is fitted,
    # the odd quarter orders read the noise
    limit = NYQUIST_SHARE * fs / np.where(np.isfinite(speeds), speeds, np.inf)
    n_keep = np.where(np.isfinite(speeds), np.searchsorted(orders, limit), 0).astype(np.int64)
    drift = np.array([int(round(2 * o)) - 1 for o in DRIFT_ORDERS if o <= orders[-1]],
                     dtype=np.int64)
    n_free = np.minimum(np.maximum(np.floor((limit - 0.25) / 0.5) + 1, 0), MAX_NOISE_ORDERS)
    quarter = 0.25 + 0.5 * np.arange(MAX_NOISE_ORDERS)
    beside = np.abs(quarter[:, None] - np.array([0.0, *DRIFT_ORDERS])[None, :]) < 0.3
    re, im, var_a, power = _fit_blocks(xa, theta, edges, n_keep, orders.size, drift,
                                       n_free.astype(np.int64), ~beside.any(axis=1))
    fitted = np.any(np.isfinite(power[0]), axis=-1)
    # the noise is read over the block and its neighbours (NOISE_BLOCKS): three times the
    # projections, a third of the variance of the median; blocks that were not fitted add none
    half = NOISE_BLOCKS // 2
    padded = np.pad(np.where(fitted[None, :, None], power, np.nan),
                    ((0, 0), (half, half), (0, 0)), constant_values=np.nan)
    pooled = np.concatenate([padded[:, j:j + n_blocks] for j in range(NOISE_BLOCKS)], axis=-1)
    sigma2 = np.full((n_ch, n_blocks), np.nan)
    if np.any(fitted):
        sigma2[:, fitted] = np.nanmedian(pooled[:, fitted], axis=-1) / math.log(2.0)
    for k in np.flatnonzero(fitted):
        m = n_keep[k]
        phasors[:, k, :m] = re[:, k, :m] + 1j * im[:, k, :m]
        noise_var[:, k, :m] = sigma2[:, k, None] * var_a[k, :m][None, :]
    speed_ok = np.isfinite(speeds)
    return OrderPhasors(speeds[speed_ok], orders, phasors[:, speed_ok], noise_var[:, speed_ok],
                        sigma2[:, speed_ok], counts[speed_ok])


def steady_order_phasors(x, fs: float, speed_hz: float, orders) -> np.ndarray:
    """Least-squares phasors of given orders over a steady record.

    The fit holds the mean and every half order up to the highest wanted one, solved
    together, on the samples of the longest even number of whole revolutions, with the shaft
    angle ``theta = 2 pi speed_hz t``; over them a half order above the fitted ones is
    orthogonal to the fit, while a line between the half orders (an oil whirl near 0.45X, a
    1/3X) leaks into its neighbours by about its amplitude over its distance in orders times
    the revolutions.  No noise estimate (use :func:`block_order_phasors` for one).

    Parameters
    ----------
    x : array_like of shape (n_channels, n_samples)
        Signals (any unit).
    fs : float
        Sample rate (Hz).
    speed_hz : float
        Constant rotation frequency (Hz, > 0).
    orders : sequence of float
        Half orders (0.5, 1, 1.5, ...) whose phasors are returned.

    Returns
    -------
    phasors : ndarray of shape (n_channels, len(orders)), complex
        ``c`` with ``x(t) ~ Re(c exp(i k theta(t)))``; NaN where an order lies above
        :data:`NYQUIST_SHARE` of ``fs`` or the record holds fewer than two revolutions.

    Examples
    --------
    >>> fs, f = 2000.0, 25.0
    >>> t = np.arange(3000) / fs
    >>> sig = np.array([1.0 + 3.0 * np.cos(2 * np.pi * f * t + 0.5)
    ...                 + 0.2 * np.cos(4 * np.pi * f * t - 1.0)])
    >>> c = steady_order_phasors(sig, fs, f, [1, 2])
    >>> np.allclose(c[0], [3.0 * np.exp(0.5j), 0.2 * np.exp(-1j)])
    True
    """
    fs = check_fs(fs)
    xa = np.asarray(x, dtype=np.float64)
    if xa.ndim != 2 or xa.shape[-1] < 8 or not np.all(np.isfinite(xa)):
        raise ValueError(f"x must be finite with shape (n_channels, n_samples >= 8), got "
                         f"{np.shape(x)}")
    if isinstance(speed_hz, bool) or not isinstance(speed_hz, numbers.Real) or \
            not math.isfinite(speed_hz) or speed_hz <= 0:
        raise ValueError(f"speed_hz={speed_hz!r} must be a positive number")
    wanted = np.asarray(orders, dtype=float)
    if wanted.ndim != 1 or wanted.size == 0 or not np.all(np.isfinite(wanted)) or np.any(
            wanted < 0.5) or np.any(np.abs(2 * wanted - np.round(2 * wanted)) > 1e-9):
        raise ValueError(f"orders must be half orders >= 0.5, got {orders!r}")
    out = np.full((xa.shape[0], wanted.size), np.nan + 0j)
    revs = 2 * int(speed_hz * (xa.shape[-1] - 1) / fs // 2)
    if revs < 2:
        return out
    n = min(int(math.floor(revs * fs / speed_hz)), xa.shape[-1])   # end-exclusive
    limit = NYQUIST_SHARE * fs / speed_hz
    fitted = np.arange(1, int(round(2 * wanted.max())) + 1) / 2.0
    fitted = fitted[fitted < limit]
    if fitted.size == 0:
        return out
    theta = 2 * math.pi * speed_hz * np.arange(n) / fs
    basis = np.empty((n, 1 + 2 * fitted.size))
    basis[:, 0] = 1.0
    basis[:, 1::2] = np.cos(theta[:, None] * fitted)
    basis[:, 2::2] = np.sin(theta[:, None] * fitted)
    # whole revolutions make the basis nearly orthogonal: the normal equations are well posed
    coef = np.linalg.solve(basis.T @ basis, basis.T @ xa[:, :n].T)   # (1 + 2 m, n_channels)
    phasors = coef[1::2].T - 1j * coef[2::2].T                     # (n_channels, m)
    for j, order in enumerate(wanted):
        k = np.flatnonzero(np.abs(fitted - order) < 1e-9)
        if k.size:
            out[:, j] = phasors[:, k[0]]
    return out


__all__ = ["DEFAULT_MAX_ORDER", "DRIFT_ORDERS", "MAX_NOISE_ORDERS", "NOISE_BLOCKS",
           "NYQUIST_SHARE", "OrderPhasors", "block_order_phasors", "steady_order_phasors"]
