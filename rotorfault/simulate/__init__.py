"""Simulation stage: nonlinear rotor models integrated in batches into labelled records."""

from .crack import crack_stiffness_change
from .fluid import FLUIDS, Fluid, added_mass_damping, hydrodynamic_function
from .oil_film import force_scale, oil_film_force, static_equilibrium
from .presets import Preset, get_preset, preset_names
from .records import CHANNELS, SimulationResult, make_record, simulate_records

__all__ = [
    "CHANNELS",
    "FLUIDS",
    "Fluid",
    "Preset",
    "SimulationResult",
    "added_mass_damping",
    "crack_stiffness_change",
    "force_scale",
    "get_preset",
    "hydrodynamic_function",
    "make_record",
    "oil_film_force",
    "preset_names",
    "simulate_records",
    "static_equilibrium",
]
