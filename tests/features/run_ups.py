"""Analytic run-ups with known answers, shared by the order-tracking, resonance and cascade
tests."""

from __future__ import annotations

import numpy as np

FS = 5000.0


def ramp(f0: float, f1: float, duration: float, fs: float = FS):
    """A linear speed ramp: time, speed (Hz) and shaft angle (rad), exact."""
    t = np.arange(int(round(duration * fs))) / fs
    rate = (f1 - f0) / duration
    return t, f0 + rate * t, 2 * np.pi * (f0 * t + 0.5 * rate * t**2)


def keyphasor_of(theta: np.ndarray) -> np.ndarray:
    """1 during the first 10 degrees of each revolution (the CSV's keyphasor column)."""
    return (np.mod(theta, 2 * np.pi) < np.radians(10.0)).astype(float)
