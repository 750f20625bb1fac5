"""Exact state at a playback instant, from the piecewise-linear record in the store."""

from __future__ import annotations

import numpy as np

__all__ = ["state_at_fraction"]


def state_at_fraction(sim: dict, frac: float):
    """``(x(t), t)`` with ``t = frac * t_final``, interpolated exactly between events."""
    t = float(np.clip(frac or 0.0, 0.0, 1.0)) * float(sim["t_final"])
    times = np.asarray(sim["times"], dtype=float)
    states = np.asarray(sim["states"], dtype=float)
    x = np.array([np.interp(t, times, states[:, j]) for j in range(states.shape[1])])
    return x, t
