"""The gunicorn master's last step before it forks: give the first answers once, there.

Under ``gunicorn --preload`` the master builds the app and forks the workers from it,
and whatever the master has loaded the workers share (copy-on-write). A worker's first
answers used to load the rest on their own: measured in one process, the page's layout
and callback map, then one answer of each kind on Example 1, imported 494 more modules
(plotly's figure and JSON code, the parts of scipy the diagnostics use, numba and the
compiled event loop: issue 23) and grew the process by 127 MiB, in every worker
separately. A worker booted at 161-174 MiB and reached 211-226 MiB after its first
requests, 1.29-1.38 times its size at boot (issue 18, docs/RELIABILITY.md).

:func:`answer_before_fork` gives those answers in the master instead, through the app's
own Flask test client (the same dispatch, validation and serialisation as a request
from a browser), loads the compiled event loop there, and then freezes the garbage
collector's view of everything that exists (:func:`gc.freeze`), so that a worker's
collections do not write to the pages it shares with the master. The answers leave the
master's recent-answers cache holding Example 1's default scenario, which every worker
then inherits (the same answer it would compute).

The per-process warm-ups (the sweep's fork server, the event loop's background thread,
the allocator's boot size) must not run in the master: a thread or a child process does
not survive the fork. The requests sent here carry :data:`WARM_UP_KEY` in their WSGI
environ, which those hooks skip (:func:`is_warm_up`); a client cannot set it (the
headers of a real request arrive as ``HTTP_*`` keys).

Only ``app/wsgi.py``, gunicorn's entry point, calls it; ``etc-consensus serve`` and the
tests build the app without it.
"""

from __future__ import annotations

import gc
import json
import time

__all__ = ["WARM_UP_KEY", "is_warm_up", "answer_before_fork", "CallbackBodies", "WARM_UP_ANSWERS"]

#: The WSGI environ key of :func:`answer_before_fork`'s requests.
WARM_UP_KEY = "etc_consensus.warm_up"

#: The answers given before the fork: (callback, changed prop, values). Example 1 under
#: each rule family a first page shows (the paper's rules, continuous control, a per-agent
#: rule), its diagnostics and formula, and a comparison.
WARM_UP_ANSWERS = (
    ("simulate", "gamma-slider.value", {}),
    ("simulate", "rule.value", {"rule__value": "thm7"}),
    ("simulate", "rule.value", {"rule__value": "continuous"}),
    ("simulate", "rule.value", {"rule__value": "seyboth"}),
    ("diagnostics", "gamma-slider.value", {}),
    ("formula", "rule.value", {"rule__value": "thm5"}),
    ("compare", "compare-run.n_clicks", {"compare-run__n_clicks": 1, "tabs__value": "compare"}),
)


def is_warm_up(request) -> bool:
    """Whether ``request`` (Flask's) is one of :func:`answer_before_fork`'s own."""
    return bool(request.environ.get(WARM_UP_KEY))


def _props_by_id(node, out=None):
    out = {} if out is None else out
    if isinstance(node, dict):
        props = node.get("props")
        if isinstance(props, dict):
            if "id" in props and isinstance(props["id"], str):
                out[props["id"]] = props
            for v in props.values():
                _props_by_id(v, out)
    elif isinstance(node, list):
        for v in node:
            _props_by_id(v, out)
    return out


def _outputs(output: str):
    if output.startswith("..") and output.endswith(".."):
        parts = output[2:-2].split("...")
        return [dict(zip(("id", "property"), p.rsplit(".", 1))) for p in parts]
    return dict(zip(("id", "property"), output.rsplit(".", 1)))


class CallbackBodies:
    """The request bodies the browser's renderer sends, built from the app's callback map
    (``/_dash-dependencies``) and initial props (``/_dash-layout``).

    ``deps`` and ``layout`` are those two documents, parsed. :meth:`body` gives the body
    of the callback named ``key`` in :data:`CALLBACKS`, with the page's initial values
    except those overridden (``"component__prop": value``).
    """

    #: A callback by a piece of its output's id.
    CALLBACKS = {"simulate": "fig-traj.figure...", "diagnostics": "diagnostics.children",
                 "formula": "rule-formula.children", "compare": "fig-compare.figure"}

    def __init__(self, deps: list, layout: dict):
        self.props = _props_by_id(layout)
        self.all_deps = deps
        self.deps = {key: self.find(needle) for key, needle in self.CALLBACKS.items()}

    def find(self, needle: str) -> dict:
        """The server-side callback whose output contains ``needle``."""
        found = [d for d in self.all_deps if needle in d["output"] and not d.get("clientside_function")]
        if not found:
            raise RuntimeError(f"no callback for {needle!r} in /_dash-dependencies")
        return found[0]

    def _value(self, cid, prop, over):
        if (cid, prop) in over:
            return over[(cid, prop)]
        return self.props.get(cid, {}).get(prop)

    def body(self, key: str, changed: list[str], **over) -> dict:
        over = {tuple(k.split("__")): v for k, v in over.items()}
        dep = self.deps[key]
        body = {"output": dep["output"], "outputs": _outputs(dep["output"]),
                "inputs": [{**i, "value": self._value(i["id"], i["property"], over)} for i in dep["inputs"]],
                "changedPropIds": changed}
        if dep.get("state"):
            body["state"] = [{**s, "value": self._value(s["id"], s["property"], over)} for s in dep["state"]]
        return body


def answer_before_fork(app, answers=WARM_UP_ANSWERS) -> dict:
    """Give ``answers`` once in this process (gunicorn's master, before it forks), load the
    compiled event loop, then :func:`gc.freeze`. Returns what was done: the answers' HTTP
    statuses, the seconds it took and the modules it added. An answer that fails is
    reported, never raised: the server starts regardless, its workers then load the rest
    themselves."""
    import sys

    from consensus.centralised import compiled

    t0, n0 = time.perf_counter(), len(sys.modules)
    report = {"statuses": [], "event_loop_s": 0.0}
    try:
        report["event_loop_s"] = round(compiled.warm(), 3)
    except Exception as exc:  # noqa: BLE001 -- the workers warm it themselves then
        report["event_loop_error"] = f"{type(exc).__name__}: {exc}"
    client = app.server.test_client()
    env = {WARM_UP_KEY: True}
    try:
        page = client.get("/", environ_base=env)
        report["statuses"].append(page.status_code)
        bodies = CallbackBodies(json.loads(client.get("/_dash-dependencies", environ_base=env).data),
                                json.loads(client.get("/_dash-layout", environ_base=env).data))
        for key, changed, over in answers:
            resp = client.post("/_dash-update-component", json=bodies.body(key, [changed], **over),
                               environ_base=env)
            report["statuses"].append(resp.status_code)
    except Exception as exc:  # noqa: BLE001 -- see the docstring
        report["error"] = f"{type(exc).__name__}: {exc}"
    gc.collect()
    gc.freeze()
    report["modules_added"] = len(sys.modules) - n0
    report["seconds"] = round(time.perf_counter() - t0, 3)
    return report
