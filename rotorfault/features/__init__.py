"""Feature stage: the quantities a vibration analyst reads, from x/y shaft vibration.

Pure functions on arrays (time on the last axis by default, explicit ``fs``), re-exported here:

- speed: :func:`estimate_speed`, :func:`speed_from_keyphasor`
- spectra: :func:`amplitude_spectrum`, :func:`order_spectrum`, :func:`order_lines`,
  :func:`nonsynchronous_peak`, :func:`harmonic_decay_exponent`, :func:`band_energy_fractions`
- full spectrum: :func:`full_spectrum`, :func:`order_whirl`, :func:`forward_backward`
- orbits: :func:`orbit_metrics`, :func:`filtered_orbit`, :func:`ellipse_from_phasors`,
  :func:`inner_loops`
- time domain: :func:`time_statistics`
- wavelets: :func:`wavelet_denoise`, :func:`denoise_records`, :func:`noise_sigma`,
  :func:`packet_band_energies`
- the feature table: :func:`extract_features`, :func:`feature_names`, :func:`relative_feature_names`
"""

from .full_spectrum import forward_backward, full_spectrum, order_whirl
from .orbit import ellipse_from_phasors, filtered_orbit, inner_loops, orbit_metrics
from .orders import order_amplitudes
from .spectrum import (
    DEFAULT_ORDERS,
    amplitude_spectrum,
    band_energy_fractions,
    harmonic_decay_exponent,
    nonsynchronous_peak,
    order_lines,
    order_spectrum,
)
from .speed import estimate_speed, speed_from_keyphasor
from .table import extract_features, feature_names, relative_feature_names
from .time_domain import time_statistics
from .wavelet import denoise_records, noise_sigma, packet_band_energies, wavelet_denoise

__all__ = [
    "DEFAULT_ORDERS",
    "amplitude_spectrum",
    "band_energy_fractions",
    "ellipse_from_phasors",
    "estimate_speed",
    "extract_features",
    "feature_names",
    "relative_feature_names",
    "filtered_orbit",
    "forward_backward",
    "full_spectrum",
    "harmonic_decay_exponent",
    "inner_loops",
    "noise_sigma",
    "nonsynchronous_peak",
    "orbit_metrics",
    "order_amplitudes",
    "order_lines",
    "order_spectrum",
    "order_whirl",
    "packet_band_energies",
    "speed_from_keyphasor",
    "time_statistics",
    "wavelet_denoise",
    "denoise_records",
]
