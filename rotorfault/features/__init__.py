"""Feature stage: quantities a vibration analyst reads, computed from x/y shaft vibration."""

from .orders import order_amplitudes

__all__ = ["order_amplitudes"]
