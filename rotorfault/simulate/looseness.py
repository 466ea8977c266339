"""Pedestal looseness with a gap, smoothed (physics.md 5.1).

The bearing housing has a vertical coordinate ``y_b`` measured from its unloaded contact
position.  Its support force is piecewise linear: ``k_b y_b`` while pressed on the foundation
(``y_b <= 0``), ``kappa k_b y_b`` while lifted (loose bolt) and ``kappa k_b g + k_b (y_b - g)``
once it hits the bolt head at ``y_b = g``.  The same law is
``k_b y_b - (1 - kappa) k_b [max(y_b, 0) - max(y_b - g, 0)]``; each ``max`` is replaced by the
C1 ramp of width ``w``.

References
----------
A. Muszynska, P. Goldman (1995), "Chaotic responses of unbalanced rotor/bearing/stator systems
with looseness or rubs", Chaos Solitons Fractals 5(9), 1683-1704.
"""

from __future__ import annotations

from ._jit import jit
from ._smooth import smooth_ramp


@jit
def pedestal_force(yb, kb, kappa, gap, width):
    """Force (N) of the loose pedestal's base on the housing, as a spring force: the housing
    feels ``-pedestal_force(yb, ...)`` (upwards when pressed down, ``yb < 0``).

    Parameters
    ----------
    yb : float
        Housing vertical position from the unloaded contact position (m).
    kb : float
        Bolted stiffness of the housing on its base (N/m).
    kappa : float
        Stiffness ratio while lifted (0 < kappa <= 1; 1 = bolted).
    gap : float
        Lift before the bolt head stops the housing (m).
    width : float
        Smoothing width of the corners (m).

    Returns
    -------
    force : float
        ``k_b yb`` pressed, ``kappa k_b yb`` lifted, ``kappa k_b g + k_b (yb - g)`` on the bolt
        head, with C1 corners of width ``width``.

    Examples
    --------
    >>> round(pedestal_force(-10e-6, 1e6, 0.1, 30e-6, 1e-6), 6)    # pressed: k_b yb
    -10.0
    >>> round(pedestal_force(10e-6, 1e6, 0.1, 30e-6, 1e-6), 6)     # lifted: kappa k_b yb
    1.0
    """
    soft = (1.0 - kappa) * kb
    return kb * yb - soft * (smooth_ramp(yb, width) - smooth_ramp(yb - gap, width))
