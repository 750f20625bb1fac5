"""Exact state at a playback instant, from the frames in the playback store."""

from __future__ import annotations

from .budget import state_at_fraction

__all__ = ["state_at_fraction"]
