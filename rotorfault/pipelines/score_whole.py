"""Reading a steady vibration file longer than one record as one record.

A model is trained on records of one length (its card's ``record_duration_s``).  A longer
file used to be cut into windows of that length, each featurised on its own, and their
probabilities averaged: the noise on every line stays that of one window.  When the windows
are one steady motion, joining them and fitting every line over all of them lowers the noise
on the lines by the square root of the number of windows, as a longer record of the same
rotor would (a crack's 2X or a rub's high harmonics rise out of it).  Measured on the default
run's model and its test scenarios recorded for 8 s (``benchmarks/bench_long_records.py``,
251 records): exact match at 0 / 10 / 20 dB 0.418 / 0.514 / 0.582 with the windows'
probabilities averaged, 0.466 / 0.546 / 0.594 read whole (the first window alone: 0.390 /
0.522 / 0.574); crack accuracy 0.610 / 0.757 / 0.825 -> 0.689 / 0.789 / 0.837.

The windows are joined only when the file is steady enough for it: the 1X phasor of each
window, referred to the file's start at the joined record's speed, keeps its phase to within
:data:`COHERENT_PHASE_RAD` (pi / 20), so that the 10X, the highest line the features read,
moves by at most half a cycle either way over the whole record.  A speed that drifts, a
speed given a little off, a file spliced from several recordings or a run-up fail it, and
are read window by window as before (``ScoreResult.read_note`` says why).
"""

from __future__ import annotations

import math

import numpy as np

#: How a steady file longer than one record is read: ``"whole"`` (its windows joined into
#: one record when they are one steady motion, :func:`coherent_windows`) or ``"windows"``
#: (each window featurised, the probabilities averaged).
READ_MODES = ("whole", "windows")
#: The highest order the features read (the 10X line).
COHERENT_ORDER = 10
#: Largest deviation (rad) of a window's 1X phase from the windows' mean phase: the 10X then
#: moves by at most half a cycle either way over the joined record.
COHERENT_PHASE_RAD = math.pi / (2 * COHERENT_ORDER)


def window_phases(signals, fs: float, speed_hz: float, window: int) -> np.ndarray:
    """The 1X phase (rad) of each consecutive window of ``window`` samples, per channel,
    referred to the first sample at ``speed_hz``.

    Parameters
    ----------
    signals : array_like of shape (n_channels, n_samples)
        ``n_samples`` a multiple of ``window``.
    fs : float
        Sample rate (Hz).
    speed_hz : float
        Shaft speed (Hz) the phases are read at.
    window : int
        Samples per window.

    Returns
    -------
    phases : ndarray of shape (n_windows, n_channels)
    amplitudes : ndarray of shape (n_windows, n_channels)
        The 1X amplitudes (units of ``signals``).

    Examples
    --------
    >>> fs, f = 1000.0, 12.5
    >>> t = np.arange(3000) / fs
    >>> ph, amp = window_phases(np.cos(2 * np.pi * f * t + 0.3)[None], fs, f, 1000)
    >>> np.round(ph[:, 0], 3).tolist(), np.round(amp[:, 0], 3).tolist()
    ([0.3, 0.3, 0.3], [1.0, 1.0, 1.0])
    """
    sig = np.asarray(signals, dtype=float)
    if sig.ndim != 2:
        raise ValueError(f"signals must have shape (n_channels, n_samples), got {sig.shape}")
    if not (math.isfinite(fs) and fs > 0) or not (math.isfinite(speed_hz) and speed_hz > 0):
        raise ValueError(f"fs={fs} and speed_hz={speed_hz} must be positive numbers of Hz")
    if not isinstance(window, int | np.integer) or window < 8 or sig.shape[1] % window:
        raise ValueError(f"window={window!r} must be an integer >= 8 dividing the "
                         f"{sig.shape[1]} samples")
    n_win = sig.shape[1] // window
    t = np.arange(sig.shape[1]) / fs
    ref = np.exp(-2j * np.pi * speed_hz * t)
    blocks = sig.reshape(sig.shape[0], n_win, window)
    blocks = blocks - blocks.mean(axis=2, keepdims=True)
    phasor = 2.0 * np.einsum("cks,ks->kc", blocks, ref.reshape(n_win, window)) / window
    return np.angle(phasor), np.abs(phasor)


def coherent_windows(signals, fs: float, speed_hz: float, window: int) -> tuple[bool, str]:
    """Whether consecutive windows of a file are one steady motion at ``speed_hz`` (they may
    be joined into one record), and if not, why in one line.

    The test reads the 1X phase of each window (:func:`window_phases`) on the channel whose
    1X is largest (the most precise: at 0 dB a 1-s window fixes it to about 0.01 rad) and
    asks every window to lie within :data:`COHERENT_PHASE_RAD` of the windows' circular mean.
    A speed off by ``df`` turns the phase by ``2 pi df`` per second, so over 8 s of 1-s
    windows (the outer ones 3.5 s from the middle) the test admits ``df`` below about
    0.007 Hz.

    Parameters
    ----------
    signals : array_like of shape (n_channels, n_samples)
    fs : float
    speed_hz : float
    window : int
        Samples per window (``n_samples`` a multiple of it, at least two windows).

    Returns
    -------
    coherent : bool
    reason : str
        ``""`` when coherent.

    Examples
    --------
    >>> fs, f = 1000.0, 12.5
    >>> t = np.arange(4000) / fs
    >>> coherent_windows(np.cos(2 * np.pi * f * t)[None], fs, f, 1000)
    (True, '')
    >>> coherent_windows(np.cos(2 * np.pi * 12.55 * t)[None], fs, f, 1000)[0]
    False
    """
    phases, amps = window_phases(signals, fs, speed_hz, window)
    if phases.shape[0] < 2:
        raise ValueError("coherent_windows needs at least two windows")
    c = int(np.argmax(amps.mean(axis=0)))
    if not amps[:, c].min() > 0:
        return False, "no 1X line to keep the windows in phase"
    unit = np.exp(1j * phases[:, c])
    mean = unit.mean()
    if abs(mean) < 1e-12:
        return False, "the windows' 1X phases cancel"
    dev = np.abs(np.angle(unit * np.conj(mean / abs(mean))))
    worst = float(dev.max())
    if worst > COHERENT_PHASE_RAD:
        return False, (f"the 1X phase moves by {math.degrees(worst):.1f} deg between windows "
                       f"(at most {math.degrees(COHERENT_PHASE_RAD):.0f} deg keeps the "
                       f"{COHERENT_ORDER}X in phase): the speed drifts or is not the file's")
    return True, ""


def one_steady_motion(signals, fs: float, speed_hz: float, window_speeds_hz,
                      window: int) -> tuple[bool, str]:
    """Whether consecutive windows may be joined into one record read at ``speed_hz`` (the
    whole file's speed), and if not, why in one line: that speed must be each window's to
    within half a frequency bin of a window's 10X (the median of ``window_speeds_hz``, each
    window's own speed), and the windows' 1X must keep its phase at it
    (:func:`coherent_windows`).

    Examples
    --------
    >>> fs, f = 1000.0, 12.0
    >>> x = np.cos(2 * np.pi * f * np.arange(4000) / fs)[None]
    >>> one_steady_motion(x, fs, f, [f] * 4, 1000)
    (True, '')
    >>> one_steady_motion(x, fs, f, [12.2] * 4, 1000)[1]
    "the whole file's speed (720.0 rpm) is not its windows' (732.0 rpm)"
    """
    median = float(np.median(np.asarray(window_speeds_hz, dtype=float)))
    window_s = window / fs
    if not (math.isfinite(speed_hz) and speed_hz > 0
            and COHERENT_ORDER * abs(speed_hz - median) * window_s <= 0.5):
        return False, (f"the whole file's speed ({speed_hz * 60:.1f} rpm) is not its windows' "
                       f"({median * 60:.1f} rpm)")
    return coherent_windows(signals, fs, speed_hz, window)


__all__ = ["COHERENT_ORDER", "COHERENT_PHASE_RAD", "READ_MODES", "coherent_windows",
           "one_steady_motion", "window_phases"]
