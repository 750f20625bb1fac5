"""Registry from rule id (the CLI contract) to rule class.

>>> sorted(RULES)[:4]
['continuous', 'cor1', 'cor2', 'cor3']
>>> make_rule("thm5", gamma=0.5)
Theorem5(gamma=0.5, a=None)
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import fields
from importlib import import_module

from ...errors import ParameterError, UnknownRuleError
from .base import Rule

__all__ = ["RULES", "ALIASES", "FAMILIES", "make_rule", "rule_class"]

#: id -> (module, class, family), in the order the paper presents them. A rule's module
#: is imported when its class is first asked for: a run of thm5 loads the error-norm
#: rules only (the sixteen dataclasses together were most of this package's import,
#: issue 20). tests/centralised/test_rules.py checks each entry against its class.
_WHERE = {
    "thm1": ("error_norm", "Theorem1", "error_norm"),
    "thm4": ("error_norm", "Theorem4", "error_norm"),
    "thm5": ("error_norm", "Theorem5", "error_norm"),
    "thm7": ("error_norm", "Theorem7", "error_norm"),
    "cor1": ("lyapunov", "Corollary1", "lyapunov"),
    "cor2": ("lyapunov", "Corollary2", "lyapunov"),
    "cor3": ("lyapunov", "Corollary3", "lyapunov"),
    "cor6": ("lyapunov", "Corollary6", "lyapunov"),
    "thm6": ("simple", "Theorem6", "simple"),
    "thm8": ("simple", "Theorem8", "simple"),
    "cor4": ("simple", "Corollary4", "simple"),
    "thm9": ("periodic", "PeriodicRule", "periodic"),
    "cor5": ("band", "BandRule", "band"),
    "continuous": ("continuous", "ContinuousControl", "continuous"),
    "dimarogonas": ("dimarogonas", "DimarogonasRule", "dimarogonas"),
    "dimarogonas_self": ("dimarogonas", "DimarogonasSelfTriggered", "dimarogonas"),
}


class _Registry(Mapping):
    """``RULES``: id -> rule class, read-only, each class imported on first access.

    A mapping like the dict it was (``in``, ``[]``, ``get``, ``items``, iteration in the
    paper's order); ``in`` and iteration import nothing.
    """

    def __init__(self, where):
        self._where = where
        self._loaded: dict[str, type[Rule]] = {}

    def __getitem__(self, key) -> type[Rule]:
        cls = self._loaded.get(key)
        if cls is None:
            module, name, _ = self._where[key]
            cls = self._loaded[key] = getattr(import_module(f".{module}", __package__), name)
        return cls

    def __contains__(self, key) -> bool:
        return key in self._where

    def __iter__(self):
        return iter(self._where)

    def __len__(self) -> int:
        return len(self._where)

    def __repr__(self) -> str:
        return repr(dict(self))


#: id -> rule class, in the order the paper presents them.
RULES: Mapping[str, type[Rule]] = _Registry(_WHERE)

#: Long, descriptive names accepted wherever an id is.
ALIASES = {
    "error_norm_event": "thm1", "error_norm_event_reducible": "thm4",
    "error_norm_self": "thm5", "error_norm_self_reducible": "thm7",
    "lyapunov_event": "cor1", "lyapunov_event_reducible": "cor2",
    "lyapunov_self": "cor3", "lyapunov_self_reducible": "cor6",
    "simple": "thm6", "simple_reducible": "thm8", "simple_symmetric": "cor4",
    "periodic": "thm9", "band": "cor5", "topology_band": "cor5",
    "continuous_control": "continuous",
    "dimarogonas_event": "dimarogonas",
}

#: family -> ids, for grouped selectors.
FAMILIES: dict[str, list[str]] = {}
for _id, (_, _, _family) in _WHERE.items():
    FAMILIES.setdefault(_family, []).append(_id)


def rule_class(rule_id: str) -> type[Rule]:
    """The class registered under ``rule_id`` (or one of its aliases)."""
    key = str(rule_id).strip().lower()
    key = ALIASES.get(key, key)
    try:
        return RULES[key]
    except KeyError:
        raise UnknownRuleError(
            f"rule: unknown rule {rule_id!r}; choose one of {', '.join(RULES)}"
        ) from None


def make_rule(rule_id: str, gamma: float = 0.9, **params) -> Rule:
    """Build a rule by id with validated parameters.

    ``a`` is accepted only by the error-norm rules; ``None`` or ``"auto"``
    means the default. Unknown parameters raise :class:`ParameterError`.
    """
    cls = rule_class(rule_id)
    params = {k: v for k, v in params.items() if v is not None}
    if "a" in params and not cls.uses_a:
        if params["a"] in ("auto",):
            params.pop("a")
        else:
            raise ParameterError(f"a: rule {cls.id} has no parameter a (only thm1, thm4, thm5, thm7 use it)")
    allowed = {f.name for f in fields(cls)}
    unknown = set(params) - allowed
    if unknown:
        raise ParameterError(f"{sorted(unknown)[0]}: not a parameter of rule {cls.id}")
    return cls(gamma=gamma, **params)
