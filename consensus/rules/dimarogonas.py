"""Baseline: the centralised rule of Dimarogonas, Frazzoli & Johansson (IEEE TAC 2012).

For undirected graphs, their event condition (6) is ``||e(t)|| <= sigma ||L x(t)|| / ||L||``
with ``e(t) = x(t_i) - x(t)``. Along ``x(t_i + s) = x + s u`` (``u = L x``) it is

    (||u||^2 ||L||^2 - sigma^2 ||L u||^2) s^2 - 2 sigma^2 u^T L u s - sigma^2 ||u||^2 <= 0,

whose positive root is their self-triggered time, eq. (13), as quoted in
Section 4.1 of Yi, Lu & Chen:

    tau = (2 sigma^2 u^T L u + sqrt(Delta)) / (2 (||u||^2 ||L||^2 - sigma^2 ||L u||^2)),
    Delta = 4 sigma^4 (u^T L u)^2 + 4 sigma^2 ||u||^2 (||u||^2 ||L||^2 - sigma^2 ||L u||^2)

(signs in our convention, where ``L`` is negative semi-definite). The quote
prints ``4 sigma^4 ||L^2 x||^2`` in the second term of ``Delta``; that is not
homogeneous in ``x`` and is not the root of (6), so the derived form is used.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..roots import first_crossing
from .base import GraphClass, Rule, base_state

__all__ = ["DimarogonasRule", "DimarogonasSelfTriggered", "self_triggered_time"]


def self_triggered_time(uu, uLu, LuLu, sigma2, normL2):
    """Eq. (13): the positive root of condition (6), from ``||u||^2``, ``u^T L u``,
    ``||L u||^2``, ``sigma^2`` and ``||L||^2``; broadcasts over runs."""
    den = uu * normL2 - sigma2 * LuLu
    delta = 4 * sigma2 * sigma2 * uLu * uLu + 4 * sigma2 * uu * den
    with np.errstate(divide="ignore", invalid="ignore"):
        closed = (2 * sigma2 * uLu + np.sqrt(np.maximum(delta, 0.0))) / (2 * den)
    # den <= 0: the quadratic opens downwards (or is linear): its first crossing
    return np.where(den <= 0, first_crossing(den, -2 * sigma2 * uLu, -sigma2 * uu), closed)


@dataclass(frozen=True)
class DimarogonasRule(Rule):
    """Event-triggered form, eq. (6) of Dimarogonas et al., monitored along the trajectory."""

    id: ClassVar[str] = "dimarogonas"
    name: ClassVar[str] = "Dimarogonas et al. (2012), event-triggered"
    family: ClassVar[str] = "dimarogonas"
    theorem: ClassVar[str] = "Dimarogonas, Frazzoli & Johansson 2012, eq. (6)"
    equation: ClassVar[str] = "(6) of [Dvd]"
    mode: ClassVar[str] = "event-triggered"
    requires: ClassVar[str] = GraphClass.SYMMETRIC
    suggest: ClassVar[dict] = {"asymmetric": "thm1 or thm5", "reducible": "thm4 or thm7"}
    condition_tex: ClassVar[str] = r"\|x(t_i)-x(t)\| \le \sigma\,\frac{\|L x(t)\|}{\|L\|}"

    def _prepare(self, graph, d, x0):
        return base_state(graph, d, x0, constant=d.norm_L)

    def next_interval(self, x, u, state):
        if state.settled(x - state.nu).all():
            return float("inf")
        from .monitor import quadratic_through

        lap, nl, sig = state.graph.laplacian, state.constant, self.gamma
        h = 1.0 / max(state.diagnostics.max_in_degree, 1e-300)
        p = []
        for s in (0.0, h, 2 * h):
            xt = x + s * u
            err = x - xt
            Lxt = lap @ xt
            p.append(float(err @ err) - sig * sig * float(Lxt @ Lxt) / (nl * nl))
        return float(first_crossing(*quadratic_through(*p, h)))


@dataclass(frozen=True)
class DimarogonasSelfTriggered(DimarogonasRule):
    """Self-triggered form, eq. (13) of Dimarogonas et al. (derived root of (6))."""

    id: ClassVar[str] = "dimarogonas_self"
    name: ClassVar[str] = "Dimarogonas et al. (2012), self-triggered"
    theorem: ClassVar[str] = "Dimarogonas, Frazzoli & Johansson 2012, eq. (13)"
    equation: ClassVar[str] = "(13) of [Dvd]"
    mode: ClassVar[str] = "self-triggered"

    def next_interval(self, x, u, state):
        if state.settled(x - state.nu).all():
            return float("inf")
        Lu = state.graph.laplacian @ u
        return float(self_triggered_time(float(u @ u), float(u @ Lu), float(Lu @ Lu),
                                         self.gamma ** 2, state.constant ** 2))
