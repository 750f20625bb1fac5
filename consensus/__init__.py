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

import sys
from importlib import import_module
from types import ModuleType

from .errors import (ConsensusError, GraphError, GraphFormatError, LimitExceededError,
                     ParameterError, RuleNotApplicableError, UnknownRuleError)

__version__ = "0.1.0"

#: Public name -> the module that defines it. Loaded on first access (PEP 562), so
#: ``import consensus`` costs the exceptions only, and a command pays for what it uses.
_LAZY = {
    "Graph": ".graph",
    "EXAMPLE1_X0": ".presets", "EXAMPLE2_X0": ".presets", "example1": ".presets",
    "example2": ".presets",
    "Metrics": ".result", "SimulationResult": ".result",
    "FAMILIES": ".rules", "RULES": ".rules", "make_rule": ".rules",
    "random_x0": ".simulate", "simulate": ".simulate",
}

__all__ = [
    "Graph", "simulate", "make_rule", "RULES", "FAMILIES", "random_x0",
    "SimulationResult", "Metrics", "example1", "example2", "EXAMPLE1_X0", "EXAMPLE2_X0",
    "ConsensusError", "GraphError", "GraphFormatError", "ParameterError",
    "RuleNotApplicableError", "UnknownRuleError", "LimitExceededError",
]


def __getattr__(name):
    try:
        module = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
    value = getattr(import_module(module, __name__), name)
    globals()[name] = value   # cache: the next access is a plain lookup
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))


class _Package(ModuleType):
    """The package module, which keeps ``consensus.simulate`` the function.

    Importing the submodule :mod:`consensus.simulate` makes the import system
    bind it as the package's attribute ``simulate``, which would hide the
    function of that name (formerly rebound by an eager import here).
    """

    def __setattr__(self, name, value):
        if isinstance(value, ModuleType) and name in _LAZY \
                and value.__name__ == f"{__name__}.{name}":
            value = getattr(value, name)
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package
