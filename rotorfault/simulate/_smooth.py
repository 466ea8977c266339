"""Branch-free C1 smoothing of piecewise-linear contact laws (physics.md 4.2 and 5.1)."""

from ._jit import jit


@jit
def smooth_ramp(u, width):
    """C1 ramp centred on 0: ``0`` for ``u <= -width/2``, ``u`` for ``u >= width/2`` and the
    parabola ``(u + width/2)**2 / (2 width)`` in between.  ``width > 0`` (m).

    It equals ``max(u, 0)`` outside the band, so forces built on it are exactly zero out of
    contact.  Written with ``min``/``max`` only, so it has no data-dependent branch.
    """
    a = min(max(u + 0.5 * width, 0.0), width)
    return a * a / (2.0 * width) + max(u - 0.5 * width, 0.0)
