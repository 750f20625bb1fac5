"""Playback: a time slider and a play button animating the states on the drawing."""

from __future__ import annotations

from dash import ClientsideFunction, Input, Output, Patch, State, ctx, no_update

from .. import ids
from ..budget import check_playback
from ..validation import callback

__all__ = ["register", "advance", "STEPS"]

#: Frames from t = 0 to t_final.
STEPS = 120


def advance(frac: float | None) -> tuple[float, bool]:
    """Next slider position and whether playback has reached the end."""
    nxt = min(1.0, (frac or 0.0) + 1.0 / STEPS)
    return nxt, nxt >= 1.0


def register(app) -> None:
    # Linked time axes of the Simulate panels (assets/linked_zoom.js), browser-only.
    app.clientside_callback(
        ClientsideFunction(namespace="etc", function_name="linkTime"),
        Output(ids.SIM_MSG, "title"),
        Input(ids.FIG_TRAJ, "relayoutData"),
        Input(ids.FIG_LYAP, "relayoutData"),
        Input(ids.FIG_INT, "relayoutData"),
        prevent_initial_call=True,
    )

    @callback(
        app,
        Output(ids.PLAY_SLIDER, "value"),
        Output(ids.PLAY_INTERVAL, "disabled"),
        Output(ids.PLAY_BTN, "children"),
        Input(ids.PLAY_BTN, "n_clicks"),
        Input(ids.PLAY_INTERVAL, "n_intervals"),
        State(ids.PLAY_INTERVAL, "disabled"),
        State(ids.PLAY_SLIDER, "value"),
        prevent_initial_call=True,
    )
    def play(_clicks, _ticks, stopped, frac):
        if ctx.triggered_id == ids.PLAY_BTN:
            if stopped:  # start (from the beginning if at the end)
                return (0.0 if (frac or 0) >= 1.0 else no_update), False, "❚❚ Pause"
            return no_update, True, "▶ Play"
        nxt, done = advance(frac)
        return nxt, (True if done else no_update), ("▶ Play" if done else no_update)

    @callback(
        app,
        Output(ids.PLAY_LABEL, "children"),
        Output(ids.FIG_TRAJ, "figure", allow_duplicate=True),
        Input(ids.PLAY_SLIDER, "value"),
        State(ids.SIM_STORE, "data"),
        prevent_initial_call=True,
    )
    def cursor(frac, sim):
        if not sim:
            return no_update, no_update
        sim = check_playback(sim)            # a forged store is refused (no update)
        t = min(max(float(frac or 0.0), 0.0), 1.0) * float(sim["t_final"])
        patch = Patch()
        shapes = []
        if sim.get("nu") is not None:
            shapes.append({"type": "line", "xref": "x domain", "x0": 0, "x1": 1, "yref": "y",
                           "y0": sim["nu"], "y1": sim["nu"],
                           "line": {"color": "#7b8794", "dash": "dot", "width": 1}})
        if frac:
            shapes.append({"type": "line", "xref": "x", "x0": t, "x1": t, "yref": "paper",
                           "y0": 0, "y1": 1, "line": {"color": "#e63946", "width": 1.5}})
        patch["layout"]["shapes"] = shapes
        return f"t = {t:.3f}", patch
