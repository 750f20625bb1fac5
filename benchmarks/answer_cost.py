"""Server CPU per γ change: what one student's answer costs the server (issue 18).

The Simulate panels' callback (``gamma-slider.value``) posted as the browser posts it,
through Flask's test client in this process, on Example 1 under Theorem 5 and Example 2
under Theorem 7: CPU seconds (``time.process_time``, so the machine's other load does not
count, this process's threads do) and bytes per answer, for

* ``new``: γ values never asked before (a fresh run, its figures, their JSON);
* ``again``: the same γ values asked a second time (a class following the lecturer:
  the process's recent answers, app.compute.answer_cache).

    python -m benchmarks.answer_cost [--n 40]

Run it against another checkout with ``PYTHONPATH=<checkout> python <this file>`` to
compare two versions side by side (docs/RELIABILITY.md, "A class of 30").
"""

from __future__ import annotations

import argparse
import json
import statistics
import time


def _bodies(client, n, gammas):
    deps = json.loads(client.get("/_dash-dependencies").data)
    dep = next(d for d in deps if "fig-traj.figure" in d["output"] and not d.get("clientside_function"))
    layout = json.loads(client.get("/_dash-layout").data)
    props = {}

    def walk(node):
        if isinstance(node, dict):
            p = node.get("props", {})
            if isinstance(p, dict) and "id" in p and isinstance(p["id"], str):
                props[p["id"]] = p
            for v in (p.values() if isinstance(p, dict) else []):
                walk(v)
        elif isinstance(node, list):
            for v in node:
                walk(v)

    walk(layout)
    return dep, props


def answer_cost(graph_name: str, rule: str, n: int = 40) -> dict:
    from app.server import create_app
    from app.state import graph_to_store
    from consensus.network import presets

    app = create_app()
    client = app.server.test_client()
    dep, props = _bodies(client, n, None)
    graph = presets.preset(graph_name)
    from consensus import EXAMPLE1_X0, EXAMPLE2_X0

    x0 = list(EXAMPLE1_X0 if graph_name == "example1" else EXAMPLE2_X0)
    over = {("graph-store", "data"): graph_to_store(graph), ("x0-store", "data"): x0,
            ("rule", "value"): rule}

    def body(gamma):
        vals = {**over, ("gamma-slider", "value"): gamma}
        def items(lst):
            return [{**d, "value": vals.get((d["id"], d["property"]),
                                            props.get(d["id"], {}).get(d["property"]))} for d in lst]
        outs = [dict(zip(("id", "property"), o.rsplit(".", 1)))
                for o in dep["output"].strip(".").split("...")]
        return json.dumps({"output": dep["output"], "outputs": outs, "inputs": items(dep["inputs"]),
                           "state": items(dep.get("state", [])),
                           "changedPropIds": ["gamma-slider.value"]})

    def post(gamma):
        t = time.process_time()
        r = client.post("/_dash-update-component", data=body(gamma), content_type="application/json")
        assert r.status_code == 200, r.data[:200]
        return time.process_time() - t, len(r.data)

    for g in (0.201, 0.202, 0.203):               # warm: imports, caches, numba
        post(g)
    gammas = [round(0.3 + 0.01 * k, 3) for k in range(n)]
    new = [post(g) for g in gammas]
    again = [post(g) for g in gammas]
    return {"graph": graph_name, "rule": rule, "n": n,
            "new_cpu_ms": round(1e3 * statistics.median(c for c, _ in new), 1),
            "again_cpu_ms": round(1e3 * statistics.median(c for c, _ in again), 1),
            "bytes": int(statistics.median(b for _, b in new))}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, default=40, help="γ values per case")
    a = p.parse_args(argv)
    import os

    print(f"# load average {os.getloadavg()[0]:.2f}, {os.cpu_count()} CPUs")
    for graph, rule in (("example1", "thm5"), ("example2", "thm7")):
        print(json.dumps(answer_cost(graph, rule, a.n)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
