"""The other faults as nuisances too: fault-free candidates that add or remove a rub or a loose
housing (the presets).

:func:`~.nuisance_visibility.nuisance_dprime` searches, by default, fault-free records with the
record's other faults as they are (their parameters unknown, their presence known).  A
multi-label detector knows neither: a crack-free record with a light rub may look like a
cracked one without.  With ``other_faults="searched"`` every combination of the other faults'
presence is searched as well; this module makes the candidates of a combination whose presence
differs from the record's (a *structure*).  A fault a structure adds is drawn as the sampler
draws it: a stator at a clearance ratio of the rub-free orbit (:func:`~.sampling._free_orbit`)
with a contact-stiffness factor and a friction; a loose housing's stiffness ratio and gap; its
search starts in the middle of each range.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from .config import GenerationConfig
from .config_values import Interval
from .nuisance_visibility import Nuisance, _changed
from .sampling import _free_orbit
from .visibility import _check_fault, twin_record

#: Faults whose presence a structure may switch (the crack is the measured fault or kept).
SWITCHED_FAULTS = ("rub", "looseness")


def structure_tag(switches: dict[str, int]) -> str:
    """Column-safe name of a structure, its faults in alphabetical order.

    Examples
    --------
    >>> structure_tag({"rub": 1, "looseness": 0})
    'looseness0_rub1'
    """
    return "_".join(f"{k}{int(v)}" for k, v in sorted(switches.items()))


def preset_structures(record: dict[str, Any], fault: str) -> list[dict[str, int]]:
    """Every combination of the presence of the faults other than ``fault`` that a structure
    switches, the record's own first."""
    _check_fault(fault)
    others = [f for f in SWITCHED_FAULTS if f != fault]
    own = {f: int(bool(record[f])) for f in others}
    combos = [dict(zip(others, c)) for c in itertools.product((0, 1), repeat=len(others))]
    return [own] + [c for c in combos if c != own]


def _added(cfg: GenerationConfig, base: dict[str, Any], fault: str) -> list[Nuisance]:
    """Nuisances of a fault a structure adds, each starting mid-range in search coordinates
    (not :func:`~.nuisance_visibility._interval`, which starts at a value in natural units:
    its log of the geometric middle can differ from the middle of the logs in the last bit)."""

    def mid(name: str, iv: Interval, scale: float = 1.0) -> Nuisance:
        lo, hi = iv.low * scale, iv.high * scale
        if iv.log:
            a, b = math.log(lo), math.log(hi)
            return Nuisance(name, 0.5 * (a + b), a, b, True)
        return Nuisance(name, 0.5 * (lo + hi), lo, hi, False)

    if fault == "rub":
        return [mid("rub_clearance_ratio", cfg.rub_clearance_ratio),
                mid("rub_stiffness", cfg.rub_stiffness_factor, float(base["rub_stiffness"])),
                mid("rub_friction", cfg.rub_friction)]
    return [mid("loose_kappa", cfg.loose_kappa), mid("loose_gap", cfg.loose_gap)]


def preset_structure(cfg: GenerationConfig, record: dict[str, Any], kept: Sequence[Nuisance],
                     fault: str, switches: dict[str, int]
                     ) -> tuple[list[Nuisance], Callable[[np.ndarray], dict[str, Any]],
                                list[str]]:
    """The nuisances and the candidate maker of one structure.

    Parameters
    ----------
    cfg : GenerationConfig
    record : dict
        The faulty record.
    kept : sequence of Nuisance
        The record's own nuisances (:func:`~.nuisance_visibility.preset_nuisances`).
    fault : str
        The measured fault (removed from every candidate).
    switches : dict
        Presence (0/1) of each switched fault in the structure.

    Returns
    -------
    nuisances : list of Nuisance
        ``kept`` less the parameters of the faults the structure removes, plus those of the
        faults it adds.
    candidate : callable
        ``candidate(x)``: the fault-free record of the structure at search coordinates ``x``.
    added : list of str
        Names of the added faults' parameters (their values are absolute, not offsets).
    """
    base = cfg.base_values(record["preset"])
    removed = [f for f, on in switches.items() if not on and record[f]]
    adds = [f for f, on in switches.items() if on and not record[f]]
    prefix = {"rub": "rub_", "looseness": "loose_"}
    nuis = [n for n in kept if not any(n.name.startswith(prefix[f]) for f in removed)]
    added: list[Nuisance] = []
    for f in adds:
        added += _added(cfg, base, f)
    nuis = nuis + added
    added_names = [n.name for n in added]

    def candidate(x: np.ndarray) -> dict[str, Any]:
        rec = twin_record(record, fault)
        for f, on in switches.items():
            rec[f] = bool(on)
        values = _changed(nuis, x)
        for n, v in zip(nuis, x):
            if n.name in added_names:                   # always set: no record value
                values[n.name] = math.exp(v) if n.log else float(v)
        ratio = values.pop("rub_clearance_ratio", None)
        rec.update(values)
        if ratio is not None:
            r_static, r_free = _free_orbit(rec)
            rec["rub_clearance"] = r_static + ratio * (r_free - r_static)
        return rec

    return nuis, candidate, added_names


__all__ = ["SWITCHED_FAULTS", "preset_structure", "preset_structures", "structure_tag"]
