"""The playback row under the drawing: play/pause, the time slider, the clock, stepping
through triggering instants (a per-agent run: its broadcasts), the GIF export; and the
explanation of the instant (or broadcast) shown.

Layout only; the callbacks are in :mod:`app.callbacks.playback` (Play runs in the
browser, ``assets/playback.js``).
"""

from __future__ import annotations

from types import MappingProxyType

from dash import dcc, html

from .. import ids
from ..compute.playback import PLAY_INTERVAL_MS, playback_config

__all__ = ["playback_row", "event_explanation", "broadcast_explanation", "number"]


def playback_row():
    return html.Div([
        html.Div([
            html.Button("▶ Play", id=ids.PLAY_BTN, className="btn btn-primary play",
                        title=f"play the run from t = 0 to t_final in "
                              f"{playback_config()['duration_ms'] / 1000:g} s (in the browser)"),
            html.Div(dcc.Slider(id=ids.PLAY_SLIDER, min=0, max=1, step=0.001, value=0,
                                marks=None, updatemode="drag", allow_direct_input=False),
                     className="grow"),
            html.Span("t = 0", id=ids.PLAY_LABEL, className="play-label"),
            dcc.Checklist(id=ids.PLAY_COLOUR, options=[{"label": " colour = state", "value": "on"}],
                          value=["on"], className="inline-check"),
        ], className="row playback"),
        html.Div([
            html.Button("◀ event", id=ids.EVENT_PREV, className="btn event-prev",
                        title="the previous triggering instant; on a per-agent run the previous "
                              "broadcast (key ← or [)"),
            html.Button("event ▶", id=ids.EVENT_NEXT, className="btn event-next",
                        title="the next triggering instant; on a per-agent run the next broadcast "
                              "(key → or ])"),
            html.Button("⬇ GIF", id=ids.PLAY_GIF_BTN, className="btn play-gif",
                        title="download the playback as an animated GIF"),
            html.Span(id=ids.PLAY_GIF_MSG, className="play-gif-msg"),
        ], className="row playback-steps"),
        html.Div(id=ids.PLAY_BROADCAST_NOTE, className="play-bcast-note"),
        html.Div(id=ids.EVENT_PANEL, className="event-panel"),
        dcc.Interval(id=ids.PLAY_INTERVAL, interval=PLAY_INTERVAL_MS, disabled=True),
        dcc.Store(id=ids.PLAY_CONFIG, data=playback_config()),
        dcc.Store(id=ids.PLAY_CLOCK, data=None),
        dcc.Store(id=ids.EVENT_STEP, data=None),
        dcc.Download(id=ids.PLAY_GIF_DOWNLOAD),
    ], className="playback-area")


#: Inline styles of the panel (the page's stylesheet is the layout's; these keep the
#: tables inside the left column, scrolling sideways when the graph has long labels).
_PANEL = MappingProxyType({"fontSize": "12px", "lineHeight": "1.35"})
_SCROLL = MappingProxyType({"overflowX": "auto", "maxWidth": "100%"})


def number(v) -> str:
    """A value as the panel prints it (6 significant digits)."""
    if v is None:
        return "—"
    return f"{v:.6g}"


def _cell(v, cls=None):
    return html.Td(number(v), className=cls)


def event_explanation(info: dict):
    """The instant ``info`` (:func:`app.compute.playback.step_record`) as the page shows it."""
    k, n = info["index"], info["n_events"]
    labels = info["labels"]
    head = html.Div([
        # "of N" is the statistics' number (issue 17, trap 2: it said "instant 1 of 52"
        # beside 53 events); both counts named
        html.B(f"instant {k + 1} of {n} (t = 0 included)"
               + (f" · event {k} of {n - 1} after t = 0" if k else "")
               + f": t_{k} = {number(info['t'])}"),
        html.Span(f"  ·  {info['theorem']} {info['equation']}"),
        html.Span(f"  ·  interval t_{k} − t_{k - 1} = {number(info['t'] - info['t_prev'])}"
                  if info["t_prev"] is not None else ""),
    ], className="event-head")
    rows = [html.Tr([html.Th("agent"), html.Th("sent before"), html.Th("x(t_k) = sent now"),
                     html.Th("u before"), html.Th("u now")])]
    for i, lab in enumerate(labels):
        before = info["broadcast_before"][i] if info["broadcast_before"] else None
        ub = info["u_before"][i] if info["u_before"] else None
        rows.append(html.Tr([html.Td(lab), _cell(before, "b-before"), _cell(info["x"][i], "b-after"),
                             _cell(ub, "u-before"), _cell(info["u_after"][i], "u-after")]))
    jump = html.Div(html.Table(rows, className="event-jump"), style=dict(_SCROLL))
    note = ("x is continuous at the instant; what jumps is what the agents use: each broadcasts "
            "x(t_k), and the control u = L x(broadcast) changes.")
    if k == 0:
        cond = html.Div("t_0 = 0: every agent broadcasts x(0) and the control u = L x(0) starts; "
                        "no condition has fired yet.", className="event-cond")
        return html.Div([head, html.Div(note, className="event-note"), jump, cond], style=dict(_PANEL))
    rel = info["relation"]
    roots = set(info.get("root_sccs") or [])
    crow = [html.Tr([html.Th("SCC"), html.Th("left"), html.Th(""), html.Th("right"), html.Th("")])]
    fired = set(info["fired"])
    for s in info["sides"]:
        name = f"SCC {s['scc']}" + (" (root)" if s["scc"] in roots and info["n_scc"] > 1 else "")
        if info["n_scc"] == 1 or len(info["sides"]) == 1:
            name = "graph"
        crow.append(html.Tr([
            html.Td(f"{name}: {', '.join(s['agents'])}"), _cell(s["lhs"], "lhs"), html.Td(rel),
            _cell(s["rhs"], "rhs"),
            html.Td("fired (equality)" if s["scc"] in fired and rel != "=" else
                    "fired (smallest)" if s["scc"] in fired else "",
                    className="fired" if s["scc"] in fired else None),
        ], className="scc-row", **{"data-scc": str(s["scc"])}))
    which = ", ".join(f"SCC {f}" for f in info["fired"]) if info["n_scc"] > 1 else "the graph"
    title = (f"condition at t = t_{k} on the segment from t_{k - 1}: {which} fired"
             if rel != "=" else f"interval rule: t_{k} − t_{k - 1} is the smallest allowed "
                                f"interval ({which})")
    sides = html.Div([html.Div(f"left: {info['lhs_text']}"),
                      html.Div(f"right: {info['rhs_text']}")], className="event-sides")
    cond = html.Div([html.Div(html.B(title)), sides,
                     html.Div(html.Table(crow, className="event-condition"), style=dict(_SCROLL))],
                    className="event-cond")
    return html.Div([head, html.Div(note, className="event-note"), jump, cond], style=dict(_PANEL))


_KIND = MappingProxyType({
    "crossing": "the two sides meet at t_k: the first root of agent {j}'s condition since its "
                "segment began at t = {t0} (quiet before)",
    "jump": "met at once: agent {cause}'s broadcast at this same instant changed z_{j}, and "
            "agent {j}'s condition was met from the start of its new segment",
    "sample": "sampled rule (h = {h}): t_k = {n}·h is the first sample since t = {t0} at which "
              "agent {j}'s condition is met (quiet at the earlier samples)",
})


def _shared_instant(info: dict):
    """The head's note when broadcast ``k`` shares its instant with others (issue 21): how
    many, and which step of the instant it belongs to (a cascade decides step by step)."""
    size = int(info.get("instant_size") or 1)
    if size <= 1:
        return None
    labels = info["labels"]
    with_ = ", ".join(labels[a] for a in info.get("step_agents") or ())
    return html.Span(f"  ·  one instant shared by {size} broadcasts; step {int(info['step']) + 1}"
                     f" of it: agents {with_}", className="bcast-shared")


def broadcast_explanation(info: dict):
    """Broadcast ``info`` of a per-agent run (:func:`app.compute.playback.step_record`,
    :meth:`consensus.distributed.broadcast_steps.BroadcastStep.to_dict`) as the page shows it: who sent,
    what it replaced, both sides of its own condition at ``t_k``, who listens."""
    k, n = info["index"], info["n_broadcasts"]
    j = info["label"]
    head = html.Div([
        html.B(f"broadcast {k + 1} of {n} after t = 0: agent {j} at t_k = {number(info['t'])}"),
        html.Span(f"  ·  {info['theorem']}: {info['condition']}"),
        html.Span(f"  ·  its previous broadcast at t = {number(info['previous_broadcast'])}"
                  if info["previous_broadcast"] is not None else "  ·  its first broadcast"),
        _shared_instant(info),
    ], className="event-head")
    sent = html.Table([
        html.Tr([html.Th("agent"), html.Th("x̂_j sent before"), html.Th("x_j(t_k) = sent now"),
                 html.Th("e_j = x̂_j − x_j (just before)"), html.Th("z_j = −u_j")]),
        html.Tr([html.Td(j), _cell(info["x_hat_before"], "b-before"), _cell(info["x"], "b-after"),
                 _cell(info["error"], "b-error"), _cell(info["z"], "b-z")],
                className="bcast-row", **{"data-agent": str(info["agent"])}),
    ], className="event-jump")
    rel = "≥" if info["relation"] == ">=" else "≤"
    crow = [html.Tr([html.Th("agent"), html.Th("left"), html.Th(""), html.Th("right")]),
            html.Tr([html.Td(j), _cell(info["lhs"], "lhs"), html.Td(rel), _cell(info["rhs"], "rhs")],
                    className="cond-row")]
    extra = []
    if info["eta"] is not None:
        extra.append(html.Div([html.Span("η_j(t_k) = "), html.Span(number(info["eta"]), className="b-eta"),
                               html.Span(",  s_j(t_k) = "),
                               html.Span(number(info["slack"]), className="b-slack")]))
    why = _KIND[info["kind"]].format(
        j=j, t0=number(info["segment_start"]), h=number(info["period"]), n=info["sample"],
        cause=(info["labels"][info["segment_cause"]] if info["segment_cause"] is not None else "—"))
    sides = html.Div([html.Div(f"left: {info['lhs_text']}"), html.Div(f"right: {info['rhs_text']}"),
                      html.Div(f"agent {j} broadcasts when left {rel} right")],
                     className="event-sides")
    cond = html.Div([html.Div(html.B(f"agent {j}'s own condition at t = t_k")), sides,
                     html.Div(html.Table(crow, className="event-condition"), style=dict(_SCROLL)),
                     *extra, html.Div(why, className="bcast-why")], className="event-cond")
    lrows = [html.Tr([html.Th("listener r"), html.Th("a_rj"), html.Th("u_r before"),
                      html.Th("u_r now")])]
    for ls in info["listeners"]:
        lrows.append(html.Tr([html.Td(ls["label"]), _cell(ls["weight"], "l-weight"),
                              _cell(ls["u_before"], "u-before"), _cell(ls["u_after"], "u-after")],
                             className="listener-row", **{"data-agent": str(ls["agent"])}))
    listen = html.Div([
        html.Div(f"who listens to {j} (a_rj > 0): each control u_r changes by a_rj (x_j − x̂_j)"
                 if info["listeners"] else f"nobody listens to {j}: no other control changes"),
        html.Div(html.Table(lrows, className="event-listeners"), style=dict(_SCROLL))
        if info["listeners"] else None,
        html.Div(f"agent {j}'s own control from t_k: u_j = {number(info['u_after'])}",
                 className="b-own"),
    ], className="event-listen")
    together = [info["labels"][a] for a in info.get("step_agents") or () if a != info["agent"]]
    if together:
        note = ("per-agent rule: each agent decides from its own state and its neighbours' "
                "broadcast values; agents " + ", ".join([j] + together) + " decided together "
                "at this instant, from the values held before it (ties: simultaneous), and only "
                "their listeners' controls change (x is continuous).")
    else:
        note = ("per-agent rule: each agent decides from its own state and its neighbours' "
                "broadcast values; only agent " + j + " sends now, and only its listeners' "
                "controls change (x is continuous).")
    return html.Div([head, html.Div(note, className="event-note"),
                     html.Div(sent, style=dict(_SCROLL)), cond, listen], style=dict(_PANEL))
