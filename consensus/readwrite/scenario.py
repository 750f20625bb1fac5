"""Shareable scenarios: graph, rule, gamma, a, x0 and seed, as JSON or a URL query.

A per-agent rule (``dfj-dist``, ``seyboth``, ``dfj-dyn``, ``seyboth-dyn``) keeps its
parameters (``sigma``, ``a``, ``c0``, ``c1``, ``alpha``, ``beta``, ``theta``,
``eta0``, ``period``) in ``params``; ``gamma`` does not apply to it. Its tie semantics
(:func:`~consensus.distributed.engine.simulate_distributed`'s ``ties``) is the key
``ties`` (JSON and URL), always written for a per-agent rule. A scenario built in code
without it gets the engine's default, ``"simultaneous"``; a file or link *without* the
key was written before issue 21, when the engine was sequential, so reading one gives
``"sequential"``: an old scenario reproduces the run it was saved from.

A :class:`Scenario` is small, immutable and validated on construction. It
encodes to a JSON file (:meth:`Scenario.to_json`) and to a URL query string
(:meth:`Scenario.to_query`); decoding either and calling :meth:`Scenario.run`
reproduces the same run exactly (floats are written with ``repr``, which
round-trips). Decoding never executes anything: JSON only, with size and
depth caps.

>>> s = Scenario(graph="example1", rule="thm5", gamma=0.9, seed=3)
>>> Scenario.from_query(s.to_query()) == s
True
"""

from __future__ import annotations

import base64
import json
import zlib
from dataclasses import asdict, dataclass
from urllib.parse import parse_qs, urlencode

import numpy as np

from ..errors import ParameterError
from ..centralised.rules import make_rule
from ..centralised.rules.base import check_gamma

__all__ = ["Scenario", "MAX_SCENARIO_BYTES"]

MAX_SCENARIO_BYTES = 2 * 1024 * 1024
_KEYS = ("graph", "rule", "gamma", "a", "x0", "seed", "t_end", "tol", "params", "ties")
#: The tie semantics of a per-agent scenario file or link without the ``ties`` key
#: (written before issue 21 by the sequential engine).
LEGACY_TIES = "sequential"
#: Parameters of the per-agent rules a scenario may carry (URL keys of the same names).
DIST_PARAM_KEYS = ("sigma", "a", "c0", "c1", "alpha", "beta", "theta", "eta0", "period")


def _graph_payload(graph) -> dict:
    """A compact, JSON-ready description of a graph (edges in 0-based indices)."""
    out = {"n": graph.n_agents, "labels": list(graph.labels),
           "edges": [[s, t, w] for s, t, w in graph.edges()], "name": graph.name}
    if graph.positions:
        out["pos"] = {lab: [float(x), float(y)] for lab, (x, y) in graph.positions.items()}
    return out


@dataclass(frozen=True)
class Scenario:
    """Everything needed to reproduce one run.

    ``graph`` is a preset or generator spec (``"example1"``, ``"ring:6"``) or a
    dict ``{"n", "labels", "edges": [[source, target, weight], ...]}``.
    """

    graph: object = "example1"
    rule: str = "thm5"
    gamma: float = 0.9
    a: object = None
    x0: tuple | None = None
    seed: int | None = None
    t_end: float = 50.0
    tol: float = 1e-4
    params: dict | None = None
    ties: str | None = None

    @property
    def distributed(self) -> bool:
        """Whether ``rule`` is a per-agent rule (run by the asynchronous engine)."""
        from ..distributed.ids import is_distributed

        return is_distributed(self.rule)

    def __post_init__(self):
        object.__setattr__(self, "gamma", check_gamma(self.gamma))
        if self.distributed:
            self._check_distributed()
        else:
            if self.params:
                raise ParameterError(f"scenario params: only the per-agent rules take params "
                                     f"(rule {self.rule!r} is centralised; use gamma and a)")
            object.__setattr__(self, "params", None)
            if self.ties is not None:
                raise ParameterError(f"scenario ties: only the per-agent rules take ties "
                                     f"(rule {self.rule!r} is centralised)")
            make_rule(self.rule, gamma=self.gamma, a=self.a)  # validates id and a
        if isinstance(self.graph, dict):
            for key in ("n", "edges"):
                if key not in self.graph:
                    raise ParameterError(f"scenario graph: missing {key!r}")
        elif not isinstance(self.graph, str):
            raise ParameterError("scenario graph: must be a preset name or an edge-list object")
        if self.x0 is not None:
            try:
                x0 = tuple(float(v) for v in self.x0)
            except (TypeError, ValueError):
                raise ParameterError("scenario x0: values must be numbers") from None
            if not all(np.isfinite(x0)):
                raise ParameterError("scenario x0: values must be finite")
            from ..limits import check_values

            check_values(x0, "scenario x0")
            object.__setattr__(self, "x0", x0)
        if self.seed is not None:
            try:
                seed = int(self.seed)
            except (TypeError, ValueError):
                raise ParameterError(f"scenario seed: must be an integer, got {self.seed!r}") from None
            if seed < 0:
                raise ParameterError(f"scenario seed: must be >= 0, got {seed}")
            object.__setattr__(self, "seed", seed)
        if isinstance(self.a, list):
            try:
                object.__setattr__(self, "a", tuple(float(v) for v in self.a))
            except (TypeError, ValueError):
                raise ParameterError("scenario a: values must be numbers") from None
        for key in ("t_end", "tol"):
            value = getattr(self, key)
            try:
                v = float(value)
            except (TypeError, ValueError):
                raise ParameterError(f"scenario {key}: must be a number, got {value!r}") from None
            if not (v > 0 and np.isfinite(v)):
                raise ParameterError(f"scenario {key}: must be positive and finite, got {value!r}")
            object.__setattr__(self, key, v)

    def _check_distributed(self):
        from ..distributed.rules import make_distributed_rule

        params = self.params if self.params is not None else {}
        if not isinstance(params, dict):
            raise ParameterError("scenario params: must be an object {name: number}")
        params = dict(params)
        if self.a is not None:  # a single a of the dfj rules may stand beside the others
            if isinstance(self.a, (list, tuple)):
                raise ParameterError("scenario a: the per-agent rules take one number")
            if "a" in params and params["a"] != self.a:
                raise ParameterError("scenario a: given twice (a and params.a differ)")
            params["a"] = self.a
            object.__setattr__(self, "a", None)
        clean = {}
        for key, value in params.items():
            if key not in DIST_PARAM_KEYS:
                raise ParameterError(f"scenario params: unknown parameter {key!r} (allowed: "
                                     f"{', '.join(DIST_PARAM_KEYS)})")
            if value is None:
                continue
            if isinstance(value, bool):
                raise ParameterError(f"scenario params.{key}: must be a number, got {value!r}")
            try:
                v = float(value)
            except (TypeError, ValueError):
                raise ParameterError(f"scenario params.{key}: must be a number, "
                                     f"got {value!r}") from None
            if not np.isfinite(v):
                raise ParameterError(f"scenario params.{key}: must be finite, got {value!r}")
            clean[key] = v
        object.__setattr__(self, "rule", str(self.rule).strip().lower())
        make_distributed_rule(self.rule, **clean)  # validates names and graph-free ranges
        from ..distributed.engine import TIES, check_ties

        try:
            ties = TIES[0] if self.ties is None else check_ties(self.ties)
        except ParameterError:
            raise ParameterError(f"scenario ties: 'simultaneous' or 'sequential', "
                                 f"got {self.ties!r}") from None
        object.__setattr__(self, "ties", ties)
        object.__setattr__(self, "params", dict(sorted(clean.items())))

    def build_rule(self):
        """The rule object: a centralised rule, or a per-agent one with ``params``."""
        if self.distributed:
            from ..distributed.rules import make_distributed_rule

            return make_distributed_rule(self.rule, **(self.params or {}))
        return make_rule(self.rule, gamma=self.gamma, a=self.a)

    # ------------------------------------------------------------ building
    @classmethod
    def from_graph(cls, graph, **kwargs) -> "Scenario":
        """A scenario for a :class:`~consensus.network.graph.Graph` object (stored as its edge list)."""
        return cls(graph=_graph_payload(graph), **kwargs)

    def build_graph(self, allow_files: bool = False):
        """The :class:`~consensus.network.graph.Graph` this scenario names.

        A string names a preset or a generator (``"ring:6"``). Only with
        ``allow_files=True`` (the CLI, on the user's own machine) may it be a
        file path: a scenario from a URL or an upload never reads the server's files.
        """
        from ..network.graph import Graph

        if isinstance(self.graph, str):
            from .spec import is_builtin_spec, parse_graph_spec

            if not allow_files and not is_builtin_spec(self.graph):
                raise ParameterError(
                    f"scenario graph: {self.graph!r} is not a preset or generator "
                    "(example1, example2, ring:N, ...); files cannot be named here")
            return parse_graph_spec(self.graph)
        g = self.graph
        try:
            n = int(g["n"])
            labels = [str(v) for v in (g.get("labels") or [str(i + 1) for i in range(n)])]
            pos = {str(k): (float(v[0]), float(v[1])) for k, v in (g.get("pos") or {}).items()}
            edges = [tuple(e) for e in g["edges"]]
        except (TypeError, ValueError, KeyError, IndexError, AttributeError):
            raise ParameterError("scenario graph: malformed edge-list object") from None
        return Graph.from_edges(edges, n_agents=n, name=str(g.get("name", ""))).with_(
            labels=labels, positions=pos)

    def initial_state(self, graph=None) -> np.ndarray:
        """The run's x(0): the scenario's ``x0``; else ``random_x0(m, seed)``; else, with
        neither, the paper's x(0) on its Examples 1 and 2 (Section 5) and seed 0's draw
        on any other graph. The dashboard opens the examples on the same x(0), so
        ``etc-consensus simulate --graph example1 --rule thm5`` is the run on its screen.
        """
        graph = graph or self.build_graph()
        if self.x0 is not None:
            return np.asarray(self.x0, dtype=float)
        if self.seed is None:
            from ..network.presets import paper_initial_state

            paper = paper_initial_state(graph)
            if paper is not None:
                return paper
        from ..centralised.simulate import random_x0

        return random_x0(graph.n_agents, self.seed if self.seed is not None else 0)

    def initial_state_source(self, graph=None) -> str:
        """Where :meth:`initial_state` takes x(0) from, in words: ``"given"``,
        ``"random, seed 3"``, ``"the paper's (Example 1, Section 5)"``.

        >>> Scenario(graph="example1", rule="thm5").initial_state_source()
        "the paper's (Example 1, Section 5)"
        >>> Scenario(graph="ring:5", rule="thm5").initial_state_source()
        'random, seed 0'
        """
        if self.x0 is not None:
            return "given"
        if self.seed is None:
            from ..network.presets import paper_example

            name = paper_example(graph or self.build_graph())
            if name is not None:
                return f"the paper's (Example {name[-1]}, Section 5)"
        return f"random, seed {self.seed if self.seed is not None else 0}"

    def run(self, allow_files: bool = False, **kwargs):
        """Simulate the scenario (extra keyword arguments go to :func:`~consensus.simulate`,
        or to :func:`~consensus.distributed.engine.simulate_distributed` for a per-agent rule)."""
        graph = self.build_graph(allow_files=allow_files)
        rule = self.build_rule()
        if self.distributed:
            from ..distributed.engine import simulate_distributed

            kwargs.setdefault("ties", self.ties)
            return simulate_distributed(graph, rule, self.initial_state(graph), t_end=self.t_end,
                                        tol=self.tol, **kwargs)
        from ..centralised.simulate import simulate

        return simulate(graph, rule, self.initial_state(graph), t_end=self.t_end, tol=self.tol,
                        **kwargs)

    # ------------------------------------------------------------ JSON
    def to_dict(self) -> dict:
        d = asdict(self)
        d["a"] = list(self.a) if isinstance(self.a, tuple) else self.a
        d["x0"] = list(self.x0) if self.x0 is not None else None
        if self.params is None:
            d.pop("params")
        else:
            d["params"] = dict(self.params)
        if self.ties is None:
            d.pop("ties")
        return {"scenario": 1, **d}

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=1)

    @classmethod
    def from_dict(cls, data) -> "Scenario":
        if not isinstance(data, dict):
            raise ParameterError("scenario: expected a JSON object")
        unknown = set(data) - set(_KEYS) - {"scenario"}
        if unknown:
            raise ParameterError(f"scenario: unknown key {sorted(unknown)[0]!r}")
        kw = {k: data[k] for k in _KEYS if k in data}
        from ..distributed.ids import is_distributed

        if is_distributed(kw.get("rule", "")) and "ties" not in kw:
            kw["ties"] = LEGACY_TIES
        return cls(**kw)

    @classmethod
    def from_json(cls, text) -> "Scenario":
        if isinstance(text, bytes):
            if len(text) > MAX_SCENARIO_BYTES:
                raise ParameterError("scenario: file is too large")
            try:
                text = text.decode("utf-8")
            except UnicodeDecodeError:
                raise ParameterError("scenario: not UTF-8 text") from None
        from ..limits import loads_bounded

        return cls.from_dict(loads_bounded(text, "scenario", error=ParameterError))

    @classmethod
    def read(cls, path) -> "Scenario":
        from pathlib import Path

        p = Path(path)
        if not p.is_file():
            raise ParameterError(f"--scenario: {path}: no such file")
        if p.stat().st_size > MAX_SCENARIO_BYTES:
            raise ParameterError(f"--scenario: {path}: file is too large")
        try:
            return cls.from_json(p.read_bytes())
        except ParameterError as exc:
            raise ParameterError(f"{path}: {exc}") from None

    # ------------------------------------------------------------ URL
    def to_query(self) -> str:
        """URL query string (without ``?``); custom graphs travel zlib+base64url-compressed."""
        q = {"rule": self.rule, "gamma": repr(self.gamma)}
        if isinstance(self.graph, str):
            q["graph"] = self.graph
        else:
            raw = zlib.compress(json.dumps(self.graph, separators=(",", ":")).encode(), 9)
            q["g"] = base64.urlsafe_b64encode(raw).decode().rstrip("=")
        if self.a is not None:
            q["a"] = ",".join(repr(float(v)) for v in np.atleast_1d(self.a))
        if self.x0 is not None:
            q["x0"] = ",".join(repr(v) for v in self.x0)
        if self.seed is not None:
            q["seed"] = str(self.seed)
        if self.t_end != 50.0:
            q["t_end"] = repr(self.t_end)
        if self.tol != 1e-4:
            q["tol"] = repr(self.tol)
        if self.distributed:
            q.pop("gamma")
            for key, value in (self.params or {}).items():
                q[key] = repr(float(value))
            q["ties"] = self.ties
        return urlencode(q)

    @classmethod
    def from_query(cls, query: str) -> "Scenario":
        query = query[1:] if query.startswith("?") else query
        if len(query) > MAX_SCENARIO_BYTES:
            raise ParameterError("scenario URL: too long")
        q = {k: v[-1] for k, v in parse_qs(query, keep_blank_values=True).items()}
        kw = {}
        if "g" in q:
            try:
                pad = "=" * (-len(q["g"]) % 4)
                raw = zlib.decompressobj().decompress(
                    base64.urlsafe_b64decode(q["g"] + pad), MAX_SCENARIO_BYTES)
                from ..limits import loads_bounded

                kw["graph"] = loads_bounded(raw, "scenario URL: the graph parameter 'g' is corrupt",
                                            error=ParameterError)
            except ParameterError:
                raise
            except (ValueError, zlib.error, RecursionError):
                raise ParameterError("scenario URL: the graph parameter 'g' is corrupt") from None
        elif "graph" in q:
            kw["graph"] = q["graph"]
        for key in ("rule", "gamma", "seed", "t_end", "tol"):
            if key in q:
                kw[key] = q[key]
        from ..distributed.ids import is_distributed

        if is_distributed(q.get("rule", "")):
            try:
                kw["params"] = {k: float(q[k]) for k in DIST_PARAM_KEYS
                                if k in q and q[k] not in ("", "auto")}
            except ValueError:
                raise ParameterError("scenario URL: a numeric parameter is not a number") from None
            q.pop("a", None)
            kw["ties"] = q.get("ties") or LEGACY_TIES
        elif q.get("ties"):
            kw["ties"] = q["ties"]
        try:
            if "gamma" in kw:
                kw["gamma"] = float(kw["gamma"])
            for key in ("t_end", "tol"):
                if key in kw:
                    kw[key] = float(kw[key])
            if "a" in q and q["a"] not in ("", "auto"):
                vals = [float(v) for v in q["a"].split(",")]
                kw["a"] = vals[0] if len(vals) == 1 else tuple(vals)
            if "x0" in q and q["x0"]:
                kw["x0"] = tuple(float(v) for v in q["x0"].split(","))
        except ValueError:
            raise ParameterError("scenario URL: a numeric parameter is not a number") from None
        return cls(**kw)
