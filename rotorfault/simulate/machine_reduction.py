"""Reduced (pseudo-modal) model of one machine record for time integration.

The finite-element rotor of a record (its bearings scaled, disks immersed, and so on) is
projected on its lowest undamped modes at standstill, on its bearings (an oil film linearised
at the record's speed), mass-normalised: ``q = Phi eta``, ``Phi^T M Phi = I``.  The reduced
model keeps the damping, the gyroscopic matrix (times the speed) and the stiffness without
the nonlinear parts; every nonlinear force acts at its physical node through the rows of
``Phi`` there (``shared/machine.md``, "Reduction for time integration"):

- oil film at a bearing node, relative to its pedestal (:func:`.oil_film.capone_force`);
- rub at a node against a stator concentric with the bearing centre line (:func:`.rub.rub_force`);
- looseness of a pedestal on its base (:func:`.looseness.pedestal_force`);
- a breathing crack in the shaft element at a position (:func:`.crack.cracked_shaft_force`
  applied to the element's generalised deflections, opening by :func:`.crack.opening_cosine`
  and :func:`.crack.breathing_function`);
- fluid around an immersed disk (:func:`.fluid.fluid_force`, the added mass in ``M``).

Modes are kept up to ``cutoff_hz`` (by default 2.5 times the 10X line at the fastest
operating speed), so everything the features analyse is represented.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.linalg import eigh

from .crack import BREATHING_MODELS, BREATHING_REFERENCES, CRACK_COUPLINGS, crack_compliances
from .fe_linear import _film_jacobians, _relative, _scatter, static_deflection
from .fe_rotor import FERotor, build_fe_rotor
from .fluid import added_mass_damping, fluid_force, get_fluid
from .machine_description import MachineDescription
from .rub import contact_ramp_width

#: Highest order the features analyse; the modal cut-off sits above it at the fastest speed.
HIGHEST_ORDER = 10.0
CUTOFF_FACTOR = 2.5
#: Fewest modes kept whatever the cut-off.
MIN_MODES = 4


@dataclass(frozen=True)
class MachineRecord:
    """Physical description of one record of a machine (SI units).

    Parameters
    ----------
    omega : float
        Spin speed (rad/s).
    unbalance : tuple of float
        ``m e`` of each disk (kg m), in the description's disk order.
    unbalance_phase : tuple of float
        Angle of each unbalance at ``t = 0`` (rad).
    bearing_stiffness_scale, bearing_damping_scale, shaft_damping_scale : float
        What a description gets only roughly: factors on the linear bearing coefficients and
        on the Rayleigh shaft damping.
    disk_mass_scale : tuple of float or None
        Factor on each disk's mass and inertias (None: all 1).
    crack_depth : float
        Crack depth over shaft diameter ``a / D`` (0: no crack).
    crack_position : float
        Axial position of the crack (m).
    crack_angle : float
        Angle of the crack normal at ``t = 0`` (rad); ``theta_c = omega t + crack_angle``.
    crack_loss_scale : float
        Factor in (0, 1] on the open crack's stiffness loss from the straight-front
        compliance of its depth (physics.md 3.4): a curved front, or another code's way of
        putting the compliance into the beam, loses less stiffness at the same depth.
    crack_model, crack_reference : str
        Breathing model (``"cosine"``, ``"switching"``) and how the opening is referenced
        (``"weight"``: the static bending at the crack; ``"response"``: the actual bending).
    crack_coupling : str
        How the open crack's stiffness loss, fixed to the shaft, enters the fixed axes:
        ``"full"`` (the law of physics.md 3) or ``"diagonal"`` (its cross term dropped, as some
        codes do; :data:`.crack.CRACK_COUPLINGS`).
    rub_clearance : float or None
        Radial clearance of the stator from the bearing centre line (m); None: no rub.
    rub_stiffness, rub_friction, rub_damping : float
        Contact stiffness (N/m), Coulomb coefficient, contact damping (N s/m).
    loose_gap : float or None
        Lift of the loose pedestal before the bolt head stops it (m); None: bolted.
    loose_kappa : float
        Stiffness ratio of the loose pedestal while lifted.
    medium : str
        ``"air"`` (dry) or a liquid of :data:`~rotorfault.simulate.fluid.FLUIDS` around the
        disks the description lets run immersed.
    fluid_swirl : float
        Swirl ratio of the liquid (physics.md 6.3).
    modal_damping : float
        Damping ratio added to every retained mode (stationary, ``2 zeta omega_i`` on the
        diagonal of the reduced damping): the damping a machine run assumes for a description
        too lightly damped to simulate (:func:`~.machine_sampling.needs_assumed_damping`);
        0 adds none.
    """

    omega: float
    unbalance: tuple[float, ...]
    unbalance_phase: tuple[float, ...]
    bearing_stiffness_scale: float = 1.0
    bearing_damping_scale: float = 1.0
    shaft_damping_scale: float = 1.0
    disk_mass_scale: tuple[float, ...] | None = None
    crack_depth: float = 0.0
    crack_position: float = 0.0
    crack_angle: float = 0.0
    crack_loss_scale: float = 1.0
    crack_model: str = "cosine"
    crack_reference: str = "weight"
    crack_coupling: str = "full"
    rub_clearance: float | None = None
    rub_stiffness: float = 1e6
    rub_friction: float = 0.1
    rub_damping: float = 0.0
    loose_gap: float | None = None
    loose_kappa: float = 0.1
    medium: str = "air"
    fluid_swirl: float = 0.45
    modal_damping: float = 0.0


@dataclass
class ReducedRecord:
    """Arrays of one record for the machine kernel (see :mod:`.machine_integrate`).

    All matrices act on the modal coordinates ``eta`` (shape ``(r,)``); ``rows_*`` are rows of
    ``Phi`` (physical dof = row @ eta).
    """

    stiffness: np.ndarray          # (r, r)
    damping: np.ndarray            # (r, r), C + the fluid's nothing (fluid acts as a site)
    gyroscopic: np.ndarray         # (r, r)
    constant_force: np.ndarray     # (r,) gravity and buoyancy
    unbalance_cos: np.ndarray      # (r,) times omega^2 cos(omega t)
    unbalance_sin: np.ndarray      # (r,) times omega^2 sin(omega t)
    rows_probe: np.ndarray         # (n_probes, 2, r)
    rows_film: np.ndarray          # (n_films, 2, r) journal relative to pedestal
    film: np.ndarray               # (n_films, 2): sigma / omega (N s), clearance (m)
    rows_rub: np.ndarray           # (2, r)
    rows_loose: np.ndarray         # (r,) pedestal y
    rows_crack: np.ndarray         # (8, r): x1 a1 x2 a2 y1 b1 y2 b2 of the crack element
    crack_element: np.ndarray      # (4, 4) one-plane stiffness of the crack element
    rows_fluid: np.ndarray         # (n_disks, 2, r)
    fluid: np.ndarray              # (n_disks, 2): added mass (kg), damping (N s/m)
    params: dict[str, float] = field(default_factory=dict)
    state0: np.ndarray | None = None   # (2 r,)
    natural_frequencies: np.ndarray | None = None   # (r,) rad/s of the basis
    max_rate: float = 0.0          # largest |eigenvalue| of the linearised reduced model, 1/s
    decay_rate: float = 0.0        # slowest decay, -max Re(eigenvalue), rub not engaged, 1/s


def modal_cutoff_hz(machine: MachineDescription) -> float:
    """Default modal cut-off: ``2.5 x`` the 10X line at the fastest operating speed (Hz)."""
    return CUTOFF_FACTOR * HIGHEST_ORDER * machine.operation.speed_rpm[1] / 60.0


def count_modes(machine: MachineDescription, cutoff_hz: float | None = None) -> int:
    """Number of modes of the nominal machine below the cut-off (at least ``MIN_MODES``)."""
    rotor = build_fe_rotor(machine)
    cutoff = modal_cutoff_hz(machine) if cutoff_hz is None else cutoff_hz
    k = _basis_stiffness(rotor, machine.operation.speed_rpm[1] * 2 * math.pi / 60.0)
    w = np.sqrt(np.abs(eigh(k, rotor.mass, eigvals_only=True)))
    return max(MIN_MODES, int(np.sum(w < 2 * math.pi * cutoff)))


def _basis_stiffness(rotor: FERotor, omega: float) -> np.ndarray:
    """Stiffness the modes are computed with: films linearised (symmetric part) at ``omega``."""
    k = rotor.stiffness.copy()
    films = rotor.oil_film_bearings()
    if films:
        q = static_deflection(rotor, omega)
        for j in films:
            kf, _ = _film_jacobians(rotor, j, omega, _relative(rotor, j, q))
            _scatter(rotor, j, 0.5 * (kf + kf.T), k)
    return k


def _fluid_matrices(rotor: FERotor, fluid: np.ndarray, omega: float, swirl: float
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Stiffness and damping (n_dof x n_dof) of the linear fluid force law at the disks,
    ``-dF/dq`` and ``-dF/dv`` (exact: the law is linear)."""
    k = np.zeros((rotor.n_dof, rotor.n_dof))
    c = np.zeros_like(k)
    for i, node in enumerate(rotor.disk_nodes):
        ma, cf = fluid[i]
        if ma == 0.0 and cf == 0.0:
            continue
        dofs = [4 * node, 4 * node + 1]
        for j, unit in enumerate(np.eye(4)):
            fx, fy = fluid_force(*unit, omega, ma, cf, swirl)
            target = k if j < 2 else c
            target[dofs, dofs[j % 2]] -= (fx, fy)
    return k, c


def _record_machine(machine: MachineDescription, rec: MachineRecord) -> MachineDescription:
    if rec.disk_mass_scale is None:
        return machine
    disks = tuple(replace(d, mass=d.mass * s, polar_inertia=d.polar_inertia * s,
                          diametral_inertia=d.diametral_inertia * s)
                  for d, s in zip(machine.disks, rec.disk_mass_scale))
    return replace(machine, disks=disks)


def _element_of(rotor: FERotor, position: float) -> int:
    e = int(np.searchsorted(rotor.nodes, position, side="right") - 1)
    return min(max(e, 0), rotor.n_nodes - 2)


def check_record(machine: MachineDescription, rec: MachineRecord) -> None:
    """Raise ``ValueError`` naming the field when ``rec`` does not fit ``machine``."""
    nd = len(machine.disks)
    if not (math.isfinite(rec.omega) and rec.omega > 0):
        raise ValueError(f"omega={rec.omega!r} must be a speed > 0 (rad/s)")
    if len(rec.unbalance) != nd or len(rec.unbalance_phase) != nd:
        raise ValueError(f"unbalance and unbalance_phase need one entry per disk ({nd})")
    if any(u < 0 or not math.isfinite(u) for u in rec.unbalance):
        raise ValueError("unbalance (kg m) must be finite and >= 0")
    if rec.disk_mass_scale is not None and len(rec.disk_mass_scale) != nd:
        raise ValueError(f"disk_mass_scale needs one entry per disk ({nd})")
    for name in ("bearing_stiffness_scale", "shaft_damping_scale"):
        if not getattr(rec, name) > 0:
            raise ValueError(f"{name} must be > 0")
    if not rec.bearing_damping_scale >= 0:
        raise ValueError("bearing_damping_scale must be >= 0")
    if not 0.0 <= rec.modal_damping < 1.0:
        raise ValueError(f"modal_damping={rec.modal_damping!r} (a damping ratio) must lie in "
                         "[0, 1)")
    if not 0.0 <= rec.crack_depth <= 0.5:
        raise ValueError(f"crack_depth={rec.crack_depth} (a/D) must lie in [0, 0.5]")
    if not 0.0 < rec.crack_loss_scale <= 1.0:
        raise ValueError(f"crack_loss_scale={rec.crack_loss_scale!r} must lie in (0, 1]")
    if rec.crack_depth > 0 and not 0.0 < rec.crack_position < machine.length:
        raise ValueError(f"crack_position={rec.crack_position} m must lie inside the shaft")
    if rec.crack_model not in BREATHING_MODELS:
        raise ValueError(f"crack_model={rec.crack_model!r}; valid: {', '.join(BREATHING_MODELS)}")
    if rec.crack_coupling not in CRACK_COUPLINGS:
        raise ValueError(f"crack_coupling={rec.crack_coupling!r}; valid: "
                         f"{', '.join(CRACK_COUPLINGS)}")
    if rec.crack_reference not in BREATHING_REFERENCES:
        raise ValueError(f"crack_reference={rec.crack_reference!r}; valid: "
                         f"{', '.join(BREATHING_REFERENCES)}")
    if rec.rub_clearance is not None:
        if machine.faults.rub is None:
            raise ValueError(f"machine {machine.name!r} has no [faults.rub]")
        if not rec.rub_clearance > 0:
            raise ValueError("rub_clearance must be > 0 (m)")
    if rec.loose_gap is not None:
        if machine.faults.looseness is None:
            raise ValueError(f"machine {machine.name!r} has no [faults.looseness]")
        if not (rec.loose_gap > 0 and 0 < rec.loose_kappa <= 1):
            raise ValueError("loose_gap must be > 0 and loose_kappa in (0, 1]")
    if rec.medium != "air":
        if machine.faults.fluid is None:
            raise ValueError(f"machine {machine.name!r} has no [faults.fluid] for "
                             f"medium={rec.medium!r}")
        get_fluid(rec.medium)


def reduce_record(machine: MachineDescription, rec: MachineRecord, n_modes: int
                  ) -> ReducedRecord:
    """Build the reduced arrays of one record with ``n_modes`` modal coordinates.

    Parameters
    ----------
    machine : MachineDescription
    rec : MachineRecord
    n_modes : int
        Modal coordinates kept (use :func:`count_modes` once per machine so that every record
        of a batch has the same size).

    Returns
    -------
    ReducedRecord
    """
    check_record(machine, rec)
    w = rec.omega
    mach = _record_machine(machine, rec)
    mach = replace(mach, shaft_damping=(mach.shaft_damping[0] * rec.shaft_damping_scale,
                                        mach.shaft_damping[1] * rec.shaft_damping_scale))
    rotor = build_fe_rotor(mach, bearing_stiffness_scale=rec.bearing_stiffness_scale,
                           bearing_damping_scale=rec.bearing_damping_scale)
    nd = len(mach.disks)
    # fluid: added mass into M, damping and swirl through the fluid force law at the disk
    fluid = np.zeros((nd, 2))
    buoyancy = np.zeros(rotor.n_dof)
    mass = rotor.mass.copy()
    if rec.medium != "air":
        liquid = get_fluid(rec.medium)
        ff = mach.faults.fluid
        for i, d in enumerate(mach.disks):
            if d.name not in ff.disks:
                continue
            ma, cf = added_mass_damping(liquid.density, liquid.kinematic_viscosity, d.radius,
                                        ff.annulus_outer_radius, ff.annulus_length, w)
            fluid[i] = ma, cf
            node = rotor.disk_nodes[i]
            mass[4 * node, 4 * node] += ma
            mass[4 * node + 1, 4 * node + 1] += ma
            if mach.operation.gravity:
                buoyancy[4 * node + 1] += (liquid.density * 9.81 * math.pi * d.radius**2
                                           * ff.annulus_length)
    rotor_w = replace(rotor, mass=mass)
    # the fluid force is linear: its stiffness (swirl) and damping enter the warm start
    k_fluid, c_fluid = _fluid_matrices(rotor, fluid, w, rec.fluid_swirl)
    rotor_warm = replace(rotor_w, stiffness=rotor.stiffness + k_fluid,
                         damping=rotor.damping + c_fluid)
    # linear stiffness without the parts that are nonlinear laws (loose pedestal's base)
    k_lin = rotor.stiffness.copy()
    loose_row = None
    if rec.loose_gap is not None:
        j = [b.name for b in mach.bearings].index(mach.faults.looseness.bearing)
        ped = rotor.pedestal_dofs[j]
        loose_row = ped + 1
        k_lin[loose_row, loose_row] -= mach.bearings[j].pedestal.ky
    films = rotor.oil_film_bearings()
    q_static = np.linalg.solve(rotor_warm.stiffness, rotor.gravity_force + buoyancy)
    film_k = np.zeros_like(mass)
    film_c = np.zeros_like(mass)
    if films:
        q_static = static_deflection(replace(rotor_warm, gravity_force=rotor.gravity_force
                                             + buoyancy), w)
        for j in films:
            kf, cf = _film_jacobians(rotor, j, w, _relative(rotor, j, q_static))
            _scatter(rotor, j, kf, film_k)
            _scatter(rotor, j, cf, film_c)
    # modes of the rotor on its bearings (the film's symmetric stiffness) with any added mass
    k_basis = rotor.stiffness + 0.5 * (film_k + film_k.T)
    lam, phi = eigh(k_basis, mass)
    phi = phi[:, :n_modes]
    nat = np.sqrt(np.abs(lam[:n_modes]))

    def rows(dofs: list[int]) -> np.ndarray:
        return phi[dofs]

    red = ReducedRecord(
        stiffness=phi.T @ k_lin @ phi,
        damping=phi.T @ rotor.damping @ phi,
        gyroscopic=phi.T @ rotor.gyroscopic @ phi,
        constant_force=phi.T @ (rotor.gravity_force + buoyancy),
        unbalance_cos=np.zeros(n_modes), unbalance_sin=np.zeros(n_modes),
        rows_probe=np.stack([rows([4 * n, 4 * n + 1]) for n in rotor.probe_nodes]),
        rows_film=np.zeros((0, 2, n_modes)), film=np.zeros((0, 2)),
        rows_rub=np.zeros((2, n_modes)), rows_loose=np.zeros(n_modes),
        rows_crack=np.zeros((8, n_modes)), crack_element=np.zeros((4, 4)),
        rows_fluid=np.stack([rows([4 * n, 4 * n + 1]) for n in rotor.disk_nodes])
        if nd else np.zeros((0, 2, n_modes)),
        fluid=fluid, natural_frequencies=nat)
    modal = None
    if rec.modal_damping > 0:           # assumed damping: every retained mode, stationary
        modal = np.diag(2.0 * rec.modal_damping * nat)
        red.damping = red.damping + modal
    for i, n in enumerate(rotor.disk_nodes):
        me, ph = rec.unbalance[i], rec.unbalance_phase[i]
        px, py = phi[4 * n], phi[4 * n + 1]
        red.unbalance_cos += me * (math.cos(ph) * px + math.sin(ph) * py)
        red.unbalance_sin += me * (-math.sin(ph) * px + math.cos(ph) * py)
    if films:
        rf, fp = [], []
        for j in films:
            n = rotor.bearing_nodes[j]
            r_ = phi[[4 * n, 4 * n + 1]].copy()
            ped = rotor.pedestal_dofs[j]
            if ped is not None:
                r_ -= phi[[ped, ped + 1]]
            rf.append(r_)
            b = mach.bearings[j]
            fp.append((b.viscosity * b.radius * b.length**3 / (4.0 * b.clearance**2),
                       b.clearance))
        red.rows_film, red.film = np.stack(rf), np.array(fp)
    p: dict[str, float] = {"omega": w, "crack_on": 0.0, "rub_on": 0.0, "loose_on": 0.0}
    if mach.faults.rub is not None:          # the rub node's rows, used with or without rub
        at = mach.faults.rub.at
        names = [d.name for d in mach.disks]
        node = (rotor.disk_nodes[names.index(at)] if isinstance(at, str)
                else int(np.argmin(np.abs(rotor.nodes - at))))
        red.rows_rub = phi[[4 * node, 4 * node + 1]]
    if rec.rub_clearance is not None:
        at = mach.faults.rub.at
        names = [d.name for d in mach.disks]
        radius = mach.disks[names.index(at)].radius if isinstance(at, str) else None
        if radius is None:
            node = (rotor.disk_nodes[names.index(at)] if isinstance(at, str)
                    else int(np.argmin(np.abs(rotor.nodes - at))))
            radius = 0.5 * mach.shaft_section_at(float(rotor.nodes[node])).outer_diameter
        p.update(rub_on=1.0, rub_kc=rec.rub_stiffness, rub_delta=rec.rub_clearance,
                 rub_fric=rec.rub_friction, rub_rd=radius,
                 rub_w=contact_ramp_width(rec.rub_clearance),
                 rub_vs=1e-3, rub_cc=rec.rub_damping)
    if loose_row is not None:
        j = [b.name for b in mach.bearings].index(mach.faults.looseness.bearing)
        red.rows_loose = phi[loose_row]
        p.update(loose_on=1.0, loose_kb=mach.bearings[j].pedestal.ky,
                 loose_kappa=rec.loose_kappa, loose_gap=rec.loose_gap, loose_w=1e-6)
    if rec.crack_depth > 0:
        e = _element_of(rotor, rec.crack_position)
        i, jn = 4 * e, 4 * (e + 1)
        dofs = [i, i + 2, jn, jn + 2, i + 1, i + 3, jn + 1, jn + 3]
        red.rows_crack = phi[dofs]
        le = float(rotor.nodes[e + 1] - rotor.nodes[e])
        sec = mach.shaft_section_at(float(0.5 * (rotor.nodes[e] + rotor.nodes[e + 1])))
        from .beam import element_stiffness, section_properties
        _, inertia = section_properties(sec.outer_diameter, sec.inner_diameter)
        red.crack_element = element_stiffness(mach.material.youngs_modulus, inertia, le, 0.0)
        c55, c44 = crack_compliances(min(2.0 * rec.crack_depth, 1.0))
        radius = 0.5 * sec.outer_diameter
        nu = mach.material.poisson
        b_scale = math.pi * radius * (1.0 - nu**2) / (4.0 * le)
        b_xi, b_eta = b_scale * float(c55), b_scale * float(c44)
        # static bending at the crack: tension side = -curvature (weight-dominated breathing)
        kx = (q_static[jn + 2] - q_static[i + 2]) / le
        ky = (q_static[jn + 3] - q_static[i + 3]) / le
        loss = rec.crack_loss_scale
        p.update(crack_on=1.0, crack_rxi=loss * b_xi / (1 + b_xi),
                 crack_reta=loss * b_eta / (1 + b_eta),
                 crack_angle=rec.crack_angle,
                 crack_model=float(BREATHING_MODELS[rec.crack_model]),
                 crack_reference=float(BREATHING_REFERENCES[rec.crack_reference]),
                 crack_length=le, crack_tx=-kx, crack_ty=-ky,
                 crack_cross=CRACK_COUPLINGS[rec.crack_coupling])
    # warm start: static equilibrium plus the 1X response of the reduced linear model (films
    # linearised, fluid included), i.e. the steady state the integration would settle to
    # without the nonlinear faults
    eta0 = phi.T @ mass @ q_static
    deta0 = np.zeros(n_modes)
    k_w = phi.T @ (rotor.stiffness + k_fluid + film_k) @ phi
    c_w = phi.T @ (rotor.damping + w * rotor.gyroscopic + c_fluid + film_c) @ phi
    if modal is not None:
        c_w = c_w + modal
    if any(rec.unbalance):
        force = w * w * (red.unbalance_cos - 1j * red.unbalance_sin)
        z = np.linalg.solve(k_w - w * w * np.eye(n_modes) + 1j * w * c_w, force)
        eta0 = eta0 + z.real
        deta0 = (1j * w * z).real
    red.state0 = np.concatenate([eta0, deta0])
    # slowest decay of the warm start's linear model (what a record's start transient rings
    # down with), and the fastest linear rate, for the RK4 step: films linearised (stiffness
    # and damping), fluid, rub contact engaged
    zero, one = np.zeros((n_modes, n_modes)), np.eye(n_modes)
    lam = np.linalg.eigvals(np.block([[zero, one], [-k_w, -c_w]]))
    red.decay_rate = float(-lam.real.max())
    if rec.rub_clearance is not None:
        k_rate = k_w + rec.rub_stiffness * (red.rows_rub.T @ red.rows_rub)
        lam = np.linalg.eigvals(np.block([[zero, one], [-k_rate, -c_w]]))
    red.max_rate = float(np.abs(lam).max())
    red.params = p
    return red
