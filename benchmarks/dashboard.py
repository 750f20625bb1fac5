"""Server-side latency of a gamma change in the dashboard (app/).

Each callback that has the gamma slider as an Input is called the way the
browser calls it: a POST to ``/_dash-update-component`` through Flask's test
client, in-process, so the time includes Dash's dispatch and the JSON
serialisation of the figures but no network and no browser rendering.
"""

from __future__ import annotations

import json
import time

import numpy as np

__all__ = ["gamma_change_latency", "available"]


def available() -> str | None:
    """None when app/ has a gamma-slider callback, else why not."""
    try:
        from app import ids
        from app.server import create_app
    except Exception as exc:  # pragma: no cover - app/ absent or broken
        return f"app/ cannot be imported ({exc})"
    app = create_app()
    if not any(ids.GAMMA_SLIDER == i["id"] for v in app.callback_map.values() for i in v["inputs"]):
        return "app/ has no callback with the gamma slider as an Input"
    return None


def _payload(key, spec, values, changed):
    def items(lst):
        return [{"id": d["id"], "property": d["property"],
                 "value": values.get(f"{d['id']}.{d['property']}")} for d in lst]

    outs = [{"id": o.split(".")[0], "property": o.split(".")[1]}
            for o in key.strip(".").split("...")] if key.startswith("..") else \
        {"id": key.split(".")[0], "property": key.split(".")[1]}
    return {"output": key, "outputs": outs, "inputs": items(spec["inputs"]),
            "state": items(spec.get("state", [])), "changedPropIds": [changed]}


def gamma_change_latency(graph, x0, rule_id, gammas=(0.5, 0.6, 0.7, 0.8, 0.9), reps=3,
                         repeat=False):
    """Median seconds per callback (and their sum) for a gamma change on ``graph``.

    Every request asks a γ not asked before (each repetition moves the γ values by
    0.001): the server's recent answers (app.compute.answer_cache) would otherwise answer
    the repetitions. ``repeat=True``: the same γ values each time, i.e. the medians of
    answers a class asks again (from the cache after the first round)."""
    from app import ids
    from app.server import create_app
    from app.state import graph_to_store

    app = create_app()
    client = app.server.test_client()
    store = graph_to_store(graph)
    values = {
        f"{ids.GRAPH_STORE}.data": store, f"{ids.X0_STORE}.data": [float(v) for v in x0],
        f"{ids.RULE}.value": rule_id, f"{ids.A_INPUT}.value": "", f"{ids.T_END}.value": 50,
        f"{ids.TOL}.value": 1e-4, f"{ids.GAMMA_INPUT}.value": None,
    }
    changed = f"{ids.GAMMA_SLIDER}.value"
    # server-side callbacks only: the slider <-> field sync runs in the browser
    # (assets/gamma_sync.js) and has no Python function to call
    targets = {k: v for k, v in app.callback_map.items()
               if "callback" in v and any(i["id"] == ids.GAMMA_SLIDER for i in v["inputs"])
               and not any(i["property"] == "n_clicks" for i in v["inputs"])}
    out = {}
    for key, spec in targets.items():
        name = key.strip(".").split("...")[0]
        times = []
        for rep in range(reps):
            for g in gammas:
                values[changed] = g if repeat else round(g + 0.001 * rep, 3)
                body = json.dumps(_payload(key, spec, values, changed))
                t = time.perf_counter()
                resp = client.post("/_dash-update-component", data=body,
                                   content_type="application/json")
                times.append(time.perf_counter() - t)
                if resp.status_code not in (200, 204):
                    raise RuntimeError(f"callback {name}: HTTP {resp.status_code}: "
                                       f"{resp.get_data(as_text=True)[:300]}")
        out[name] = float(np.median(times))
    out["total"] = float(sum(out.values()))
    return out
