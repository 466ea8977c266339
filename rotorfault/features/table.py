"""The feature table: one row per record, stable column names with units.

Column groups (``c`` is ``x`` or ``y``; amplitudes are zero-to-peak in micrometres, phases in
degrees and referenced to the record's first sample):

- ``speed_hz``, ``speed_estimated`` (1 if taken from the signals, 0 if given or keyphasor);
- ``{c}_amp_{o}x_um`` for the orders of :data:`~rotorfault.features.spectrum.DEFAULT_ORDERS`
  (``o`` = ``0p25, 0p33, 0p5, 1, 1p5, 2, 3, ... 10``) and ``{c}_ratio_{o}x`` = amplitude / 1X;
  ``{c}_phase_{k}x_rel_deg`` = phase of kX minus k times the phase of 1X (k = 2, 3: independent
  of where the record starts); ``{c}_vel_1x_mm_s`` = 1X velocity amplitude 2 pi f A_1 (mm/s);
- ``{c}_rms_um``, ``{c}_ptp_um``, ``{c}_crest``, ``{c}_kurtosis``, ``{c}_skewness``,
  ``{c}_clip_fraction``;
- ``{c}_nonsync_ratio`` (order of the largest non-synchronous peak), ``{c}_nonsync_rel``
  (its amplitude / 1X; both 0 when the spectrum has no such peak), ``{c}_harmonic_decay``
  (exponent p of A_n ~ n^-p over 1X..6X),
  ``{c}_band_sub``, ``{c}_band_1x``, ``{c}_band_2x3x``, ``{c}_band_high`` (shares of the AC
  power in 0.1-0.9X, 0.9-1.1X, 1.9-3.1X, 3.5-10.5X), ``{c}_wp{k}`` (energy shares of the
  eight level-3 db4 wavelet-packet bands, each fs/16 wide, k = 0..7, over the first 4096
  samples); ``{c}_floor_um``, the amplitude a line would show from the broadband floor alone
  (:func:`~rotorfault.features.spectrum.line_noise_floor`), and ``{c}_snr_{o}x_db``, the
  line-to-floor ratio of the orders of :data:`SNR_ORDERS` (dB; about 0 for a line that is not
  there, at any noise level);
- ``fullspec_fw_1x_um``, ``fullspec_bw_1x_um``, ``fullspec_bw_fw_1x``, and the same at 2X;
- ``orbit_major_um``, ``orbit_minor_um``, ``orbit_ellipticity``, ``orbit_orientation_deg``,
  ``orbit_precession``, ``orbit_max_radius_um``, ``orbit_max_radius_rel`` (/ 1X major),
  ``orbit_area_um2``, ``orbit_inner_loops``, ``orbit_flattening``, ``orbit_vh_ratio``,
  ``orbit_updown_asym``, ``poincare_dispersion``, ``poincare_p2``.

Orders 0.25X and 1/3X need at least 24 revolutions in the record; below that their columns
are NaN.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pywt

from ._checks import as_signal, check_fs
from .full_spectrum import forward_backward
from .orbit import orbit_shape_metrics
from .spectrum import (
    DEFAULT_ORDERS,
    MIN_LINE_SEPARATION_BINS,
    fit_lines_masked,
    floor_from_spectrum,
    harmonic_decay_exponent,
    spectral_summary,
)
from .speed import (
    _check_vibrating,
    _search_bins,
    _speeds_from_spectra,
    centred_spectrum,
    estimate_speeds,
    speed_from_keyphasor,
)
from .time_domain import _moments
from .wavelet import RULES, _packet_energies, denoise_records, wavelet_denoise

_DB4_LO = np.array(pywt.Wavelet("db4").dec_lo)
_DB4_HI = np.array(pywt.Wavelet("db4").dec_hi)
_STAT_NAMES = ("rms", "peak_to_peak", "crest_factor", "kurtosis", "skewness", "clip_fraction")


def _time_stats(x: np.ndarray) -> dict[str, np.ndarray]:
    res = np.empty((x.shape[0], 6))
    _moments(x, 1e-3, res)
    return {name: res[:, k] for k, name in enumerate(_STAT_NAMES)}


#: Samples (from the start) used for the wavelet-packet energy shares.
PACKET_SAMPLES = 4096
#: Spectral bands (orders) of the ``band_*`` columns.
BANDS = {"sub": (0.1, 0.9), "1x": (0.9, 1.1), "2x3x": (1.9, 3.1), "high": (3.5, 10.5)}
_CLOSE = (0.25, 1 / 3)           # sub-harmonics that need many revolutions to separate
_UM = 1e6
#: Orders whose line-to-floor ratio is a column (the crack's 2X and 3X, the rub's and the
#: loose pedestal's 0.5X).
SNR_ORDERS = (0.5, 2.0, 3.0)
_TINY_M = 1e-15                  # floor of the SNR's logarithm (m): a noise-free record


def order_tag(order: float) -> str:
    """Column tag of an order: ``0p25``, ``0p33``, ``0p5``, ``1``, ``1p5``, ``10``.

    Examples
    --------
    >>> [order_tag(o) for o in (0.25, 1 / 3, 1.0, 1.5)]
    ['0p25', '0p33', '1', '1p5']
    """
    if abs(order - round(order)) < 1e-9:
        return str(round(order))
    return f"{order:.2f}".rstrip("0").replace(".", "p")


def feature_names(channels=("x", "y")) -> list[str]:
    """The columns :func:`extract_features` returns, in order."""
    names = ["speed_hz", "speed_estimated"]
    for c in channels:
        names += [f"{c}_amp_{order_tag(o)}x_um" for o in DEFAULT_ORDERS]
        names += [f"{c}_ratio_{order_tag(o)}x" for o in DEFAULT_ORDERS if o != 1.0]
        names += [f"{c}_phase_2x_rel_deg", f"{c}_phase_3x_rel_deg", f"{c}_vel_1x_mm_s"]
        names += [f"{c}_rms_um", f"{c}_ptp_um", f"{c}_crest", f"{c}_kurtosis", f"{c}_skewness",
                  f"{c}_clip_fraction", f"{c}_nonsync_ratio", f"{c}_nonsync_rel",
                  f"{c}_harmonic_decay"]
        names += [f"{c}_band_{b}" for b in BANDS]
        names += [f"{c}_wp{k}" for k in range(8)]
        names += [f"{c}_floor_um"] + [f"{c}_snr_{order_tag(o)}x_db" for o in SNR_ORDERS]
    names += ["fullspec_fw_1x_um", "fullspec_bw_1x_um", "fullspec_bw_fw_1x",
              "fullspec_fw_2x_um", "fullspec_bw_2x_um", "fullspec_bw_fw_2x",
              "orbit_major_um", "orbit_minor_um", "orbit_ellipticity", "orbit_orientation_deg",
              "orbit_precession", "orbit_max_radius_um", "orbit_max_radius_rel",
              "orbit_area_um2", "orbit_inner_loops", "orbit_flattening", "orbit_vh_ratio",
              "orbit_updown_asym", "poincare_dispersion", "poincare_p2"]
    return names


def relative_feature_names(channels=("x", "y")) -> list[str]:
    """The machine-independent subset of :func:`feature_names`: orders, ratios to 1X, shapes,
    shares and 1X velocity (mm/s, the scale of ISO 20816 severity zones), without absolute
    displacements (``*_um``, ``*_um2``) or the speed itself, whose typical values belong to the
    rotors a model was trained on.

    Examples
    --------
    >>> names = relative_feature_names()
    >>> "x_ratio_2x" in names, "x_vel_1x_mm_s" in names, "x_amp_1x_um" in names
    (True, True, False)
    """
    return [n for n in feature_names(channels) if not n.endswith(("_um", "_um2"))
            and n not in ("speed_hz", "speed_estimated")]


def _denoise(sig: np.ndarray, fs: float, speed: np.ndarray, denoise) -> np.ndarray:
    """Denoise validated records: ``denoise`` is a rule name (checked by the caller) or a
    dict of :func:`wavelet_denoise` arguments."""
    if isinstance(denoise, dict):
        return wavelet_denoise(sig, **denoise)
    return denoise_records(sig, fs, speed, denoise)


def _lines(x: np.ndarray, spec: np.ndarray, fs: float, speed: np.ndarray
           ) -> tuple[np.ndarray, np.ndarray]:
    """Amplitudes and phases at DEFAULT_ORDERS, NaN for close sub-harmonics that the record is
    too short to separate."""
    n = x.shape[-1]
    orders = np.array(DEFAULT_ORDERS)
    revs = speed * n / fs
    need = MIN_LINE_SEPARATION_BINS / (1 / 3 - 1 / 4)
    active = np.ones((x.shape[0], orders.size), dtype=bool)
    active[:, np.isin(orders, _CLOSE)] = (revs >= need * (1 - 1e-9))[:, None]
    return fit_lines_masked(spec, n, fs, speed, orders, active)


def _spectral(spec: np.ndarray, fs: float, n: int, speed: np.ndarray, amp1: np.ndarray
              ) -> dict[str, np.ndarray]:
    shares, ratio, peak = spectral_summary(spec, n, fs, speed, list(BANDS.values()))
    out = {f"band_{name}": shares[:, k] for k, name in enumerate(BANDS)}
    found = np.isfinite(ratio)            # none: a clean synchronous record -> 0 and 0
    out["nonsync_ratio"] = np.where(found, ratio, 0.0)
    out["nonsync_rel"] = np.where(found & (amp1 > 0), peak / np.where(amp1 > 0, amp1, 1.0),
                                  0.0)
    return out


def extract_features(signals, fs: float, speed=None, denoise=None, *, keyphasor=None
                     ) -> pd.DataFrame:
    """Feature table of one record or a batch of x/y probe records.

    Parameters
    ----------
    signals : array_like, shape (2, n_samples) or (n_records, 2, n_samples)
        Horizontal (x) and vertical (y) displacement in metres, any DC offset.
    fs : float
        Sample rate (Hz).
    speed : float or array_like of shape (n_records,), optional
        Rotation frequency (Hz).  When omitted: from the keyphasor, or else estimated from the
        signals, all records at once, by :func:`~rotorfault.features.speed.estimate_speeds`
        (the table does not carry the estimate's confidence: call that function for it).
    denoise : str or dict, optional
        Wavelet-denoise each channel first.  A rule (``"universal"``, ``"sure"``,
        ``"bayes"``) thresholds only the detail levels above the rotor's harmonics
        (:func:`~rotorfault.features.wavelet.denoise_records`: a narrow line such as a weak 1X
        beside a strong 2X would otherwise be shrunk with the noise); a dict gives the keyword
        arguments of :func:`~rotorfault.features.wavelet.wavelet_denoise` directly.  When the
        speed is estimated, it is estimated from the raw signals.
    keyphasor : array_like, shape (n_samples,) or (n_records, n_samples), optional
        Once-per-revolution pulses, used for the speed when ``speed`` is omitted.

    Returns
    -------
    features : pandas.DataFrame
        One row per record, the columns of :func:`feature_names` (see the module docstring).

    Examples
    --------
    >>> fs, fr = 10_000.0, 29.3
    >>> t = np.arange(10_000) / fs
    >>> x = 50e-6 * np.cos(2 * np.pi * fr * t) + 10e-6 * np.cos(4 * np.pi * fr * t)
    >>> y = 50e-6 * np.sin(2 * np.pi * fr * t) - 60e-6
    >>> row = extract_features(np.stack([x, y]), fs, speed=fr).iloc[0]
    >>> [round(float(row[c]), 3) for c in ("x_amp_1x_um", "x_ratio_2x", "orbit_precession")]
    [50.0, 0.2, 1.0]
    """
    fs = check_fs(fs)
    sig = as_signal(signals, "signals")
    if sig.ndim == 2:
        sig = sig[None]
    if sig.ndim != 3 or sig.shape[1] != 2:
        raise ValueError(f"signals must have shape (2, n) or (n_records, 2, n) with x and y, "
                         f"got {np.shape(signals)}")
    n_rec, _, n = sig.shape
    if denoise is not None and not isinstance(denoise, str | dict):
        raise ValueError("denoise must be None, a rule name or a dict of wavelet_denoise "
                         "arguments")
    if isinstance(denoise, str) and denoise not in RULES:
        raise ValueError(f"unknown denoise rule {denoise!r}; valid: {', '.join(RULES)}")
    estimated = np.zeros(n_rec)
    sp = None                 # estimated block by block, from the spectra the table computes
    if speed is None:
        if keyphasor is not None:
            kp = np.atleast_2d(np.asarray(keyphasor, dtype=float))
            if kp.shape != (n_rec, n):
                raise ValueError(f"keyphasor must have shape ({n_rec}, {n}), got {kp.shape}")
            sp = np.array([speed_from_keyphasor(k, fs) for k in kp])
        else:
            estimated[:] = 1.0
            if denoise is not None:             # the speed of the raw signals
                sp = estimate_speeds(sig, fs).speed_hz
            else:
                search = _search_bins((1.0, None), fs, n)
                _check_vibrating(sig)
    else:
        sp = np.asarray(speed, dtype=float)
        if sp.ndim == 0 or sp.shape == (n_rec,):
            sp = np.broadcast_to(sp, (n_rec,)).copy()
        if sp.shape != (n_rec,) or not np.all(np.isfinite(sp)) or np.any(sp <= 0):
            raise ValueError(f"speed must be positive, one value or one per record "
                             f"({n_rec}), got {speed!r}")
    if sp is not None:
        _check_speeds(sp, fs, n)
    blocks = []
    for i in range(0, n_rec, _BLOCK):
        part = sig[i: i + _BLOCK]
        if sp is not None:
            blocks.append(_features_block(part, fs, sp[i: i + _BLOCK], estimated[i: i + _BLOCK],
                                          denoise))
            continue
        # the table's spectra of the raw signals are those estimate_speeds takes: the same
        # speeds, bit for bit, without transforming the records twice
        chans = [np.ascontiguousarray(part[:, 0]), np.ascontiguousarray(part[:, 1])]
        specs = [centred_spectrum(chans[0]), centred_spectrum(chans[1])]
        block_sp = _speeds_from_spectra(*specs, fs, n, search, offset=i).speed_hz
        _check_speeds(block_sp, fs, n)
        blocks.append(_features_block(part, fs, block_sp, estimated[i: i + _BLOCK], None,
                                      chans, specs))
    names = feature_names()
    return pd.DataFrame({name: np.concatenate([b[name] for b in blocks]) for name in names},
                        columns=names)


#: Records featurised together: large enough for the parallel kernels, small enough that the
#: temporaries stay in cache.
_BLOCK = 64


def _check_speeds(sp: np.ndarray, fs: float, n: int) -> None:
    if np.any(10.0 * sp >= 0.5 * fs):
        raise ValueError(f"fs={fs:g} Hz is below twice the 10X line of {sp.max():g} Hz "
                         f"({20 * sp.max():g} Hz needed)")
    if np.any(sp * n / fs < 4):
        raise ValueError(f"records hold {np.min(sp * n / fs):.1f} revolutions; features "
                         "need at least 4")


def _features_block(sig: np.ndarray, fs: float, sp: np.ndarray, estimated: np.ndarray,
                    denoise, chans: list[np.ndarray] | None = None,
                    specs: list[np.ndarray] | None = None) -> dict[str, np.ndarray]:
    """The feature table of a block of validated records (see :func:`extract_features`);
    ``chans`` (the contiguous x and y of ``sig``) and ``specs`` (their
    :func:`~rotorfault.features.speed.centred_spectrum`) when the caller has them."""
    n = sig.shape[-1]
    if denoise is not None:
        sig = _denoise(sig, fs, sp, denoise)
        chans = specs = None
    cols: dict[str, np.ndarray] = {"speed_hz": sp, "speed_estimated": estimated}
    phasors = {}
    if chans is None:   # each channel copied once, contiguous, for every kernel (the orbit's)
        chans = [np.ascontiguousarray(sig[:, 0]), np.ascontiguousarray(sig[:, 1])]
    for ci, c in enumerate(("x", "y")):
        x = chans[ci]
        # Hann spectrum of x - mean, one pass
        spec = centred_spectrum(x) if specs is None else specs[ci]
        amp, ph = _lines(x, spec, fs, sp)
        phasors[c] = amp * np.exp(1j * ph)
        i1 = DEFAULT_ORDERS.index(1.0)
        a1 = amp[:, i1]
        for k, o in enumerate(DEFAULT_ORDERS):
            cols[f"{c}_amp_{order_tag(o)}x_um"] = amp[:, k] * _UM
        for k, o in enumerate(DEFAULT_ORDERS):
            if o != 1.0:
                cols[f"{c}_ratio_{order_tag(o)}x"] = np.where(a1 > 0, amp[:, k] / np.where(
                    a1 > 0, a1, 1.0), np.nan)
        for k in (2, 3):
            rel = ph[:, DEFAULT_ORDERS.index(float(k))] - k * ph[:, i1]
            cols[f"{c}_phase_{k}x_rel_deg"] = np.degrees(np.angle(np.exp(1j * rel)))
        cols[f"{c}_vel_1x_mm_s"] = 2 * np.pi * sp * a1 * 1e3
        st = _time_stats(x)
        cols[f"{c}_rms_um"] = st["rms"] * _UM
        cols[f"{c}_ptp_um"] = st["peak_to_peak"] * _UM
        cols[f"{c}_crest"] = st["crest_factor"]
        cols[f"{c}_kurtosis"] = st["kurtosis"]
        cols[f"{c}_skewness"] = st["skewness"]
        cols[f"{c}_clip_fraction"] = st["clip_fraction"]
        spectral = _spectral(spec, fs, n, sp, a1)
        cols[f"{c}_nonsync_ratio"] = spectral["nonsync_ratio"]
        cols[f"{c}_nonsync_rel"] = spectral["nonsync_rel"]
        harm = amp[:, [DEFAULT_ORDERS.index(float(k)) for k in range(1, 7)]]
        cols[f"{c}_harmonic_decay"] = harmonic_decay_exponent(harm, floor=1e-6)
        for b in BANDS:
            cols[f"{c}_band_{b}"] = spectral[f"band_{b}"]
        wp = np.empty((x.shape[0], 8))
        _packet_energies(np.ascontiguousarray(x[:, :PACKET_SAMPLES]), _DB4_LO, _DB4_HI, 3, wp)
        for k in range(8):
            cols[f"{c}_wp{k}"] = wp[:, k]
        floor = floor_from_spectrum(spec, n, fs, sp)
        cols[f"{c}_floor_um"] = floor * _UM
        for o in SNR_ORDERS:
            line = amp[:, DEFAULT_ORDERS.index(o)]
            cols[f"{c}_snr_{order_tag(o)}x_db"] = 20.0 * np.log10(
                np.maximum(line, _TINY_M) / np.maximum(floor, _TINY_M))
    idx = [DEFAULT_ORDERS.index(1.0), DEFAULT_ORDERS.index(2.0)]
    fw, bw = forward_backward(phasors["x"][:, idx], phasors["y"][:, idx])
    for j, tag in enumerate(("1x", "2x")):
        cols[f"fullspec_fw_{tag}_um"] = fw[:, j] * _UM
        cols[f"fullspec_bw_{tag}_um"] = bw[:, j] * _UM
        cols[f"fullspec_bw_fw_{tag}"] = np.where(fw[:, j] > 0, bw[:, j] / np.where(
            fw[:, j] > 0, fw[:, j], 1.0), np.nan)
    harm_idx = [DEFAULT_ORDERS.index(float(k)) for k in range(1, 5)]
    om = orbit_shape_metrics(chans[0], chans[1], fs, sp, phasors["x"][:, harm_idx],
                             phasors["y"][:, harm_idx])
    cols["orbit_major_um"] = om["major"] * _UM
    cols["orbit_minor_um"] = om["minor"] * _UM
    cols["orbit_ellipticity"] = om["ellipticity"]
    cols["orbit_orientation_deg"] = np.degrees(om["orientation"])
    cols["orbit_precession"] = om["precession"]
    cols["orbit_max_radius_um"] = om["max_radius"] * _UM
    cols["orbit_max_radius_rel"] = np.where(om["major"] > 0, om["max_radius"] / np.where(
        om["major"] > 0, om["major"], 1.0), np.nan)
    cols["orbit_area_um2"] = om["area"] * _UM**2
    cols["orbit_inner_loops"] = om["inner_loops"].astype(float)
    cols["orbit_flattening"] = om["flattening"]
    cols["orbit_vh_ratio"] = om["vh_ratio"]
    cols["orbit_updown_asym"] = om["updown_asymmetry"]
    cols["poincare_dispersion"] = om["poincare_dispersion"]
    cols["poincare_p2"] = om["poincare_p2"]
    # a channel without vibration (constant to rounding) has amplitudes but no shape: the
    # ratios, phases, spectral shares and statistics of rounding noise would be garbage
    for c in ("x", "y"):
        dead = cols[f"{c}_ptp_um"] == 0
        if not dead.any():
            continue
        for name in list(cols):
            if not name.startswith(f"{c}_") or name.endswith("_um"):
                continue
            cols[name] = np.where(dead, np.nan, cols[name])
        for o in DEFAULT_ORDERS:
            key = f"{c}_amp_{order_tag(o)}x_um"
            cols[key] = np.where(dead, 0.0, cols[key])
    both = (cols["x_ptp_um"] == 0) & (cols["y_ptp_um"] == 0)
    if both.any():
        for name in list(cols):
            if name.startswith(("orbit_", "poincare_", "fullspec_bw_fw")) and not name.endswith(
                    "_um") and not name.endswith("_um2"):
                cols[name] = np.where(both, np.nan, cols[name])
    return cols
