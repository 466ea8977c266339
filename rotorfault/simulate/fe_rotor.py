"""Finite-element rotor of a machine description: mesh and global matrices.

The shaft is meshed with Timoshenko elements (:mod:`.beam`) with a node at every section
boundary, disk, bearing and probe (and at a rub position), elements no longer than a tenth of
the bearing span unless a section gives ``elements``.  Each shaft node carries
``(x, y, a, b)``: displacements (m) and section rotations in the ``x-z`` and ``y-z`` planes
(rad); a pedestal adds ``(x, y)`` of its mass.  The linear model is

``M q'' + (C + Omega G) q' + K q = f_gravity + f_unbalance(t) + f_bearing(q, q', Omega)``

with ``f_bearing`` the oil-film forces (:mod:`.oil_film`), zero for linear bearings, whose
coefficients are in ``K`` and ``C``.  Positions are measured in the fixed frame from the
bearing centre line (ground), so gravity sag shows as a static ``y`` offset, as in the presets.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .beam import shaft_element
from .machine_description import Bearing, MachineDescription

#: Degrees of freedom of a shaft node, in order.
NODE_DOFS = ("x", "y", "a", "b")
#: The mesh keeps elements no longer than this fraction of the bearing span.
MAX_ELEMENT_SPAN_FRACTION = 0.1
GRAVITY = 9.81


@dataclass(frozen=True)
class FERotor:
    """Assembled linear finite-element model of a machine (SI units).

    Attributes
    ----------
    machine : MachineDescription
    nodes : ndarray of shape (n_nodes,)
        Axial node positions (m).
    mass, stiffness, damping, gyroscopic : ndarray of shape (n_dof, n_dof)
        ``K`` and ``C`` include the linear bearings and the pedestals; ``G`` multiplies the
        spin speed.
    gravity_force : ndarray of shape (n_dof,)
        Consistent nodal weight (N, N m), zero for a vertical rotor.
    disk_nodes, bearing_nodes, probe_nodes : tuple of int
        Node of each disk, bearing and probe, in description order.
    pedestal_dofs : tuple of int or None
        For each bearing, the index of its pedestal's ``x`` dof (``y`` follows), or ``None``.
    """

    machine: MachineDescription
    nodes: np.ndarray
    mass: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    gyroscopic: np.ndarray
    gravity_force: np.ndarray
    disk_nodes: tuple[int, ...]
    bearing_nodes: tuple[int, ...]
    probe_nodes: tuple[int, ...]
    pedestal_dofs: tuple[int | None, ...]

    @property
    def n_dof(self) -> int:
        return self.mass.shape[0]

    @property
    def n_nodes(self) -> int:
        return self.nodes.size

    def dof(self, node: int, name: str) -> int:
        """Global index of dof ``name`` (``"x"``, ``"y"``, ``"a"``, ``"b"``) at ``node``."""
        return 4 * node + NODE_DOFS.index(name)

    def translation(self, direction: str) -> np.ndarray:
        """Rigid-body translation vector along ``"x"`` or ``"y"`` (pedestals included)."""
        v = np.zeros(self.n_dof)
        k = NODE_DOFS.index(direction)
        v[k:4 * self.n_nodes:4] = 1.0
        for p in self.pedestal_dofs:
            if p is not None:
                v[p + k] = 1.0
        return v

    def oil_film_bearings(self) -> list[int]:
        """Indices of the bearings with an oil film."""
        return [i for i, b in enumerate(self.machine.bearings) if b.type == "oil_film"]


def mesh_nodes(machine: MachineDescription) -> np.ndarray:
    """Axial node positions (m): every key point, elements no longer than the limit.

    Examples
    --------
    >>> from rotorfault.simulate.machine_file import builtin_machine
    >>> m = builtin_machine()
    >>> nodes = mesh_nodes(m)
    >>> nodes.size, float(np.diff(nodes).max())
    (13, 0.125)
    """
    keys = {0.0, machine.length}
    keys.update(s.end for s in machine.shaft)
    keys.update(d.position for d in machine.disks)
    keys.update(b.position for b in machine.bearings)
    keys.update(p.position for p in machine.probes)
    rub = machine.faults.rub
    if rub is not None and not isinstance(rub.at, str):
        keys.add(float(rub.at))
    points = np.unique(np.round(np.array(sorted(keys)), 12))
    bpos = [b.position for b in machine.bearings]
    span = max(bpos) - min(bpos)
    default_len = MAX_ELEMENT_SPAN_FRACTION * (span if span > 0 else machine.length)
    nodes = [points[0]]
    for lo, hi in zip(points[:-1], points[1:]):
        section = machine.shaft_section_at(0.5 * (lo + hi))
        target = (section.length / section.elements if section.elements
                  else default_len)
        n = max(1, math.ceil((hi - lo) / target - 1e-9))
        nodes.extend(lo + (hi - lo) * np.arange(1, n + 1) / n)
    return np.array(nodes)


def _node_at(nodes: np.ndarray, position: float) -> int:
    i = int(np.argmin(np.abs(nodes - position)))
    if abs(nodes[i] - position) > 1e-9:
        raise AssertionError(f"no mesh node at {position} m")
    return i


def _bearing_coefficients(b: Bearing) -> tuple[np.ndarray, np.ndarray]:
    return np.array(b.stiffness, dtype=float), np.array(b.damping, dtype=float)


def build_fe_rotor(machine: MachineDescription, *, shear: bool = True,
                   bearing_stiffness_scale: float = 1.0, bearing_damping_scale: float = 1.0,
                   ) -> FERotor:
    """Assemble the finite-element model of ``machine``.

    Parameters
    ----------
    machine : MachineDescription
    shear : bool
        Timoshenko elements (default); ``False`` for Euler-Bernoulli with rotary inertia.
    bearing_stiffness_scale, bearing_damping_scale : float
        Factors on every linear bearing's coefficients (a machine run randomises them).

    Returns
    -------
    FERotor

    Examples
    --------
    >>> from rotorfault.simulate.machine_file import builtin_machine
    >>> m = builtin_machine()
    >>> rotor = build_fe_rotor(m)
    >>> rotor.n_dof, round(float(rotor.translation("y") @ rotor.mass @ rotor.translation("y")
    ...                          - 10.0), 2)     # rotor mass + the 10 kg pedestal - 10 kg
    (54, 109.26)
    """
    if bearing_stiffness_scale <= 0 or bearing_damping_scale < 0:
        raise ValueError("bearing_stiffness_scale must be > 0 and bearing_damping_scale >= 0")
    nodes = mesh_nodes(machine)
    n_nodes = nodes.size
    pedestal_dofs: list[int | None] = []
    n_dof = 4 * n_nodes
    for b in machine.bearings:
        if b.pedestal is not None:
            pedestal_dofs.append(n_dof)
            n_dof += 2
        else:
            pedestal_dofs.append(None)
    mass = np.zeros((n_dof, n_dof))
    stiff = np.zeros((n_dof, n_dof))
    gyro = np.zeros((n_dof, n_dof))
    damp = np.zeros((n_dof, n_dof))
    mat = machine.material
    alpha, beta = machine.shaft_damping
    for e in range(n_nodes - 1):
        lo, hi = nodes[e], nodes[e + 1]
        sec = machine.shaft_section_at(0.5 * (lo + hi))
        me, ke, ge = shaft_element(mat.youngs_modulus, mat.shear_modulus, mat.density,
                                   hi - lo, sec.outer_diameter, sec.inner_diameter, shear=shear)
        i, j = 4 * e, 4 * (e + 1)
        idx = np.array([i, i + 2, j, j + 2, i + 1, i + 3, j + 1, j + 3])
        ix = np.ix_(idx, idx)
        mass[ix] += me
        stiff[ix] += ke
        gyro[ix] += ge
        damp[ix] += alpha * me + beta * ke
    disk_nodes = []
    for d in machine.disks:
        n = _node_at(nodes, d.position)
        disk_nodes.append(n)
        x, y, a, b = 4 * n, 4 * n + 1, 4 * n + 2, 4 * n + 3
        mass[x, x] += d.mass
        mass[y, y] += d.mass
        mass[a, a] += d.diametral_inertia
        mass[b, b] += d.diametral_inertia
        gyro[a, b] += d.polar_inertia
        gyro[b, a] -= d.polar_inertia
    bearing_nodes = []
    for b, ped in zip(machine.bearings, pedestal_dofs):
        n = _node_at(nodes, b.position)
        bearing_nodes.append(n)
        shaft_xy = [4 * n, 4 * n + 1]
        if b.type == "linear":
            kb, cb = _bearing_coefficients(b)
            kb, cb = kb * bearing_stiffness_scale, cb * bearing_damping_scale
            if ped is None:
                stiff[np.ix_(shaft_xy, shaft_xy)] += kb
                damp[np.ix_(shaft_xy, shaft_xy)] += cb
            else:
                both = shaft_xy + [ped, ped + 1]
                stiff[np.ix_(both, both)] += np.block([[kb, -kb], [-kb, kb]])
                damp[np.ix_(both, both)] += np.block([[cb, -cb], [-cb, cb]])
        if ped is not None:
            p = b.pedestal
            mass[ped, ped] += p.mass
            mass[ped + 1, ped + 1] += p.mass
            stiff[ped, ped] += p.kx
            stiff[ped + 1, ped + 1] += p.ky
            damp[ped, ped] += p.cx
            damp[ped + 1, ped + 1] += p.cy
    probe_nodes = tuple(_node_at(nodes, p.position) for p in machine.probes)
    rotor = FERotor(machine, nodes, mass, stiff, damp, gyro, np.zeros(n_dof),
                    tuple(disk_nodes), tuple(bearing_nodes), probe_nodes, tuple(pedestal_dofs))
    if machine.operation.gravity:
        rotor = replace(rotor, gravity_force=-GRAVITY * (mass @ rotor.translation("y")))
    return rotor
