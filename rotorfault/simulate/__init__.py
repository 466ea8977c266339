"""Simulation stage: nonlinear rotor models integrated in batches into labelled records."""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the lazily imported names, for type checkers and IDEs
    from .breathing import crack_breathing_statistics, crack_opening
    from .config import GenerationConfig, load_config
    from .crack import crack_stiffness_change
    from .dataset import Dataset, generate_dataset, load_dataset
    from .fluid import FLUIDS, Fluid, added_mass_damping, hydrodynamic_function
    from .locked_visibility import fault_dprime_locked
    from .nuisance_visibility import nuisance_dprime
    from .oil_film import force_scale, oil_film_force, static_equilibrium
    from .orbit_visibility import fault_dprime_orbit
    from .presets import Preset, get_preset, preset_names
    from .records import (
        CHANNELS,
        SimulationResult,
        keyphasor_signal,
        make_record,
        simulate_records,
    )
    from .visibility import fault_dprime, fault_effects

#: Public name -> submodule that defines it. Imported on first access, so that importing
#: one submodule (the command line does) does not import the whole stage.
_EXPORTS: dict[str, str] = {
    "crack_breathing_statistics": "breathing",
    "crack_opening": "breathing",
    "GenerationConfig": "config",
    "load_config": "config",
    "crack_stiffness_change": "crack",
    "Dataset": "dataset",
    "generate_dataset": "dataset",
    "load_dataset": "dataset",
    "FLUIDS": "fluid",
    "Fluid": "fluid",
    "added_mass_damping": "fluid",
    "hydrodynamic_function": "fluid",
    "force_scale": "oil_film",
    "oil_film_force": "oil_film",
    "static_equilibrium": "oil_film",
    "Preset": "presets",
    "get_preset": "presets",
    "preset_names": "presets",
    "CHANNELS": "records",
    "SimulationResult": "records",
    "keyphasor_signal": "records",
    "make_record": "records",
    "simulate_records": "records",
    "fault_dprime": "visibility",
    "fault_dprime_locked": "locked_visibility",
    "fault_dprime_orbit": "orbit_visibility",
    "fault_effects": "visibility",
    "nuisance_dprime": "nuisance_visibility",
}

__all__ = [
    "CHANNELS",
    "Dataset",
    "GenerationConfig",
    "FLUIDS",
    "Fluid",
    "Preset",
    "SimulationResult",
    "added_mass_damping",
    "crack_breathing_statistics",
    "crack_opening",
    "crack_stiffness_change",
    "fault_dprime",
    "fault_dprime_locked",
    "fault_dprime_orbit",
    "fault_effects",
    "force_scale",
    "generate_dataset",
    "get_preset",
    "hydrodynamic_function",
    "load_config",
    "load_dataset",
    "make_record",
    "nuisance_dprime",
    "oil_film_force",
    "preset_names",
    "keyphasor_signal",
    "simulate_records",
    "static_equilibrium",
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
