"""Simulation stage: nonlinear rotor models integrated in batches into labelled records."""

from .breathing import crack_breathing_statistics, crack_opening
from .config import GenerationConfig, load_config
from .crack import crack_stiffness_change
from .dataset import Dataset, generate_dataset, load_dataset
from .fluid import FLUIDS, Fluid, added_mass_damping, hydrodynamic_function
from .oil_film import force_scale, oil_film_force, static_equilibrium
from .presets import Preset, get_preset, preset_names
from .records import (
    CHANNELS,
    SimulationResult,
    keyphasor_signal,
    make_record,
    simulate_records,
)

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
    "force_scale",
    "generate_dataset",
    "get_preset",
    "hydrodynamic_function",
    "load_config",
    "load_dataset",
    "make_record",
    "oil_film_force",
    "preset_names",
    "keyphasor_signal",
    "simulate_records",
    "static_equilibrium",
]
