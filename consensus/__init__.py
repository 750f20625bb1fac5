"""etc-consensus: exact event-triggered and self-triggered consensus.

Implements Yi, Lu & Chen, "Event-triggered consensus for multi-agent systems
with asymmetric and reducible topologies": the graph quantities
(:mod:`consensus.diagnostics`), every triggering rule of the paper and the
Dimarogonas et al. baseline (:mod:`consensus.rules`), one exact event loop
(:func:`simulate`), and the experiments of Section 5.

>>> from consensus import example1, simulate
>>> res = simulate(example1(), "thm6", [3.147, 4.058, -3.73, 4.134], gamma=0.9)
>>> res.status
'converged'
"""

from .errors import (ConsensusError, GraphError, GraphFormatError, LimitExceededError,
                     ParameterError, RuleNotApplicableError, UnknownRuleError)
from .graph import Graph
from .presets import EXAMPLE1_X0, EXAMPLE2_X0, example1, example2
from .result import Metrics, SimulationResult
from .rules import FAMILIES, RULES, make_rule
from .simulate import random_x0, simulate

__version__ = "0.1.0"

__all__ = [
    "Graph", "simulate", "make_rule", "RULES", "FAMILIES", "random_x0",
    "SimulationResult", "Metrics", "example1", "example2", "EXAMPLE1_X0", "EXAMPLE2_X0",
    "ConsensusError", "GraphError", "GraphFormatError", "ParameterError",
    "RuleNotApplicableError", "UnknownRuleError", "LimitExceededError",
]
