"""Rotor-stator rub with Coulomb friction, smoothed for fixed-step integration (physics.md 4).

Normal force ``F_N = k_c R_w(d)`` on the penetration ``d = r - delta`` measured from the stator
centre, with the C1 ramp ``R_w`` (exactly zero out of contact), friction
``f_c F_N tanh(v_rel / v_s)`` along the direction of spin, and optional contact damping.

References
----------
F. Chu, Z. Zhang (1998), "Bifurcation and chaos in a rub-impact Jeffcott rotor system",
J. Sound Vib. 210(1), 1-18.
A. Muszynska (1989), "Rotor-to-stationary element rub-related vibration phenomena in rotating
machinery - literature survey", Shock Vib. Dig. 21(3), 3-11.
"""

from __future__ import annotations

import math

from ._jit import jit
from ._smooth import smooth_ramp

#: Widest ramp of the contact law (m; physics.md 4.2: ``w = 1-2 um``, about 1 % of the
#: clearance).  The ramp is ``ratio * clearance`` up to this, for the presets and machines
#: alike.  Uncapped, a millimetre clearance gave a ramp as deep as a light rub goes (16 um on
#: the two-disk rig, whose light rubs reach 22 um): the contact force then grows with the
#: square of the penetration over most of the contact, and the rub's harmonics fall
#: (rub-only records of the rig, vertical 2X / 1X median 0.0085 at 1 %, 0.019 at 2 um).
RUB_RAMP_M = 2e-6
#: Ramp width as a fraction of the clearance below the cap (physics.md 4.2).
RUB_RAMP_RATIO = 0.01


def contact_ramp_width(clearance: float, ratio: float = RUB_RAMP_RATIO) -> float:
    """Ramp width ``w`` of the contact law for a clearance (m; physics.md 4.2).

    Parameters
    ----------
    clearance : float
        Radial clearance ``delta`` (m), > 0.
    ratio : float, default 0.01
        Ramp width as a fraction of the clearance, in (0, 1].

    Returns
    -------
    width : float
        ``min(ratio * clearance, RUB_RAMP_M)`` (m).

    Examples
    --------
    >>> round(contact_ramp_width(95e-6) * 1e6, 3), round(contact_ramp_width(1.6e-3) * 1e6, 3)
    (0.95, 2.0)
    """
    clearance, ratio = float(clearance), float(ratio)
    if not (math.isfinite(clearance) and clearance > 0.0):
        raise ValueError(f"clearance must be a positive length in m, got {clearance!r}")
    if not (math.isfinite(ratio) and 0.0 < ratio <= 1.0):
        raise ValueError(f"ratio must be in (0, 1], got {ratio!r}")
    return min(ratio * clearance, RUB_RAMP_M)


@jit
def rub_force(x2, y2, vx2, vy2, omega, kc, delta, fric, rd, xs, ys, width, vs_frac, cc):
    """Smoothed rub force on the disk (scalar kernel, SI units).

    Parameters
    ----------
    x2, y2, vx2, vy2 : float
        Disk centre position (m) and velocity (m/s), bearing-centre-line frame.
    omega : float
        Spin speed (rad/s).
    kc, delta, fric : float
        Stator contact stiffness (N/m), radial clearance from the stator centre (m) and
        Coulomb friction coefficient.
    rd : float
        Rub surface radius (m): the surface speed is ``omega rd``.
    xs, ys : float
        Stator centre (m).
    width : float
        Ramp width ``w`` of the contact law (m).
    vs_frac : float
        Width of the tanh friction law as a fraction of ``omega rd``.
    cc : float
        Contact damping (N s/m), active only in contact.

    Returns
    -------
    px, py : float
        Force on the disk (N).
    penetration : float
        ``r - delta`` (m); positive in contact.
    """
    rx = x2 - xs
    ry = y2 - ys
    r = max(math.hypot(rx, ry), 1e-15)
    d = r - delta
    nx = rx / r
    ny = ry / r
    fn = kc * smooth_ramp(d - 0.5 * width, width)
    ddot = nx * vx2 + ny * vy2
    fn = max(fn + cc * ddot * min(max(d / width, 0.0), 1.0), 0.0)
    surface = omega * rd
    s = math.tanh((surface + (rx * vy2 - ry * vx2) / r) / max(vs_frac * surface, 1e-12))
    return -fn * (nx - fric * s * ny), -fn * (ny + fric * s * nx), d
