"""The package's own exceptions.

Every error raised at a public entry point is one of these. They subclass
:class:`ValueError` (or :class:`TypeError`), so callers that already catch
those keep working, and the CLI and the dashboard can turn any of them into
one line that names what is wrong and where.
"""

from __future__ import annotations

__all__ = [
    "ConsensusError",
    "GraphError",
    "GraphFormatError",
    "ParameterError",
    "UnknownRuleError",
    "RuleNotApplicableError",
    "LimitExceededError",
]


class ConsensusError(ValueError):
    """Base class of every error this package raises on bad input."""


class GraphError(ConsensusError):
    """A matrix, edge list or graph object that is not a valid weighted digraph."""


class GraphFormatError(GraphError):
    """A graph file that cannot be read: wrong format, malformed or unsafe."""


class ParameterError(ConsensusError):
    """A rule or simulation parameter out of its admissible range (γ, a, x0, ...)."""


class UnknownRuleError(ConsensusError):
    """A rule id that is not in the registry."""


class RuleNotApplicableError(ConsensusError):
    """A rule used outside the graph class its theorem is proven for."""


class LimitExceededError(ConsensusError):
    """An input beyond a configured cap (agents, edges, bytes, nesting depth)."""
