"""Feature stage: the quantities a vibration analyst reads, from x/y shaft vibration.

Pure functions on arrays (time on the last axis by default, explicit ``fs``), re-exported here:

- speed: :func:`estimate_speed`, :func:`estimate_speeds` (:class:`SpeedEstimate`),
  :func:`speed_from_keyphasor`
- spectra: :func:`amplitude_spectrum`, :func:`order_spectrum`, :func:`order_lines`,
  :func:`nonsynchronous_peak`, :func:`harmonic_decay_exponent`, :func:`band_energy_fractions`
- full spectrum: :func:`full_spectrum`, :func:`order_whirl`, :func:`forward_backward`
- orbits: :func:`orbit_metrics`, :func:`filtered_orbit`, :func:`ellipse_from_phasors`,
  :func:`inner_loops`
- order tracking: :func:`shaft_angle`, :func:`keyphasor_edges`, :func:`resample_to_angle`,
  :func:`order_spectra`, :func:`bode_table`, :func:`block_order_phasors` (least squares on
  the raw samples, :class:`OrderPhasors`)
- resonances of run-ups and coast-downs: :func:`critical_speeds`, :func:`half_critical_2x_peak`,
  :func:`subsynchronous_ratio`, :func:`subsynchronous_onset`, :func:`resonance_shift`
- cascades and orbits at speeds: :func:`waterfall`, :func:`full_spectrum_cascade`,
  :func:`orbits_at_speeds`
- time domain: :func:`time_statistics`
- wavelets: :func:`wavelet_denoise`, :func:`denoise_records`, :func:`noise_sigma`,
  :func:`packet_band_energies`
- the feature table: :func:`extract_features`, :func:`feature_names`, :func:`relative_feature_names`
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

# ``full_spectrum`` names a submodule and the function it defines: imported now, so that a
# later import of the submodule (``table`` does one) cannot rebind the package attribute to
# the module (the import system binds a submodule to its package when it first loads it).
from .full_spectrum import full_spectrum

if TYPE_CHECKING:  # the lazily imported names, for type checkers and IDEs
    from .cascades import (
        Cascade,
        OrbitSlice,
        full_spectrum_cascade,
        orbits_at_speeds,
        waterfall,
    )
    from .full_spectrum import forward_backward, order_whirl
    from .orbit import ellipse_from_phasors, filtered_orbit, inner_loops, orbit_metrics
    from .order_phasors import OrderPhasors, block_order_phasors
    from .order_tracking import (
        AngleSignals,
        BodeTable,
        OrderSpectra,
        bode_table,
        keyphasor_edges,
        order_spectra,
        resample_to_angle,
        shaft_angle,
    )
    from .orders import order_amplitudes
    from .resonance import (
        CriticalSpeed,
        critical_speeds,
        half_critical_2x_peak,
        resonance_shift,
        subsynchronous_onset,
        subsynchronous_ratio,
    )
    from .spectrum import (
        DEFAULT_ORDERS,
        amplitude_spectrum,
        band_energy_fractions,
        harmonic_decay_exponent,
        line_noise_floor,
        nonsynchronous_peak,
        order_lines,
        order_spectrum,
    )
    from .speed import SpeedEstimate, estimate_speed, estimate_speeds, speed_from_keyphasor
    from .table import extract_features, feature_names, relative_feature_names
    from .time_domain import time_statistics
    from .wavelet import denoise_records, noise_sigma, packet_band_energies, wavelet_denoise

#: Public name -> submodule that defines it. Imported on first access, so that importing
#: one submodule (the command line does) does not import the whole stage.
_EXPORTS: dict[str, str] = {
    "forward_backward": "full_spectrum",
    "order_whirl": "full_spectrum",
    "ellipse_from_phasors": "orbit",
    "filtered_orbit": "orbit",
    "inner_loops": "orbit",
    "orbit_metrics": "orbit",
    "order_amplitudes": "orders",
    "OrderPhasors": "order_phasors",
    "block_order_phasors": "order_phasors",
    "AngleSignals": "order_tracking",
    "BodeTable": "order_tracking",
    "OrderSpectra": "order_tracking",
    "bode_table": "order_tracking",
    "keyphasor_edges": "order_tracking",
    "order_spectra": "order_tracking",
    "resample_to_angle": "order_tracking",
    "shaft_angle": "order_tracking",
    "CriticalSpeed": "resonance",
    "critical_speeds": "resonance",
    "half_critical_2x_peak": "resonance",
    "resonance_shift": "resonance",
    "subsynchronous_onset": "resonance",
    "subsynchronous_ratio": "resonance",
    "Cascade": "cascades",
    "OrbitSlice": "cascades",
    "full_spectrum_cascade": "cascades",
    "orbits_at_speeds": "cascades",
    "waterfall": "cascades",
    "DEFAULT_ORDERS": "spectrum",
    "amplitude_spectrum": "spectrum",
    "band_energy_fractions": "spectrum",
    "harmonic_decay_exponent": "spectrum",
    "line_noise_floor": "spectrum",
    "nonsynchronous_peak": "spectrum",
    "order_lines": "spectrum",
    "order_spectrum": "spectrum",
    "estimate_speed": "speed",
    "estimate_speeds": "speed",
    "SpeedEstimate": "speed",
    "speed_from_keyphasor": "speed",
    "extract_features": "table",
    "feature_names": "table",
    "relative_feature_names": "table",
    "time_statistics": "time_domain",
    "denoise_records": "wavelet",
    "noise_sigma": "wavelet",
    "packet_band_energies": "wavelet",
    "wavelet_denoise": "wavelet",
}

__all__ = [
    "DEFAULT_ORDERS",
    "amplitude_spectrum",
    "band_energy_fractions",
    "ellipse_from_phasors",
    "SpeedEstimate",
    "estimate_speed",
    "estimate_speeds",
    "extract_features",
    "feature_names",
    "relative_feature_names",
    "filtered_orbit",
    "forward_backward",
    "full_spectrum",
    "harmonic_decay_exponent",
    "line_noise_floor",
    "inner_loops",
    "noise_sigma",
    "nonsynchronous_peak",
    "orbit_metrics",
    "OrderPhasors",
    "block_order_phasors",
    "order_amplitudes",
    "AngleSignals",
    "BodeTable",
    "Cascade",
    "CriticalSpeed",
    "OrbitSlice",
    "OrderSpectra",
    "bode_table",
    "critical_speeds",
    "full_spectrum_cascade",
    "half_critical_2x_peak",
    "keyphasor_edges",
    "order_spectra",
    "orbits_at_speeds",
    "resample_to_angle",
    "resonance_shift",
    "shaft_angle",
    "subsynchronous_onset",
    "subsynchronous_ratio",
    "waterfall",
    "order_lines",
    "order_spectrum",
    "order_whirl",
    "packet_band_energies",
    "speed_from_keyphasor",
    "time_statistics",
    "wavelet_denoise",
    "denoise_records",
]


def __getattr__(name: str) -> Any:
    """Import a public name from its submodule on first use (PEP 562)."""
    try:
        module = _EXPORTS[name]
    except KeyError:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
    value = getattr(import_module(f".{module}", __name__), name)
    globals()[name] = value  # later lookups skip this function
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
