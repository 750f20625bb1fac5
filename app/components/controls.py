"""Simulation controls: rule, gamma, a, t_end, tol and x(0) in one compact card, and the
card that typesets the rule's triggering condition.

Layout only; the callbacks are in :mod:`app.callbacks.simulation`. The number fields
carry no ``min``/``max``: the browser would turn an out-of-range entry into ``None``
before any callback saw it, and the user would get the wrong message (or none). Every
range is checked server-side, and the message names the field and its range.
"""

from __future__ import annotations

from dash import dcc, html

from .. import ids
from .common import card, field, msg_slot
from .distributed_params import distributed_params_row

__all__ = ["controls_card", "formula_card", "GAMMA_TITLE", "A_TITLE"]

#: The fields' hover text where their rule uses them (a disabled field says why instead).
GAMMA_TITLE = "gamma in (0, 1)"
A_TITLE = "coupling parameter of the error-norm rules; 'auto' = lambda2/beta_m per SCC"


def controls_card(rule_options, rule="thm5", gamma=0.9):
    gamma_marks = {v / 10: f"{v / 10:g}" for v in range(1, 10, 2)}
    rule_field = field("Rule", dcc.Dropdown(id=ids.RULE, options=rule_options, value=rule,
                                            clearable=False, searchable=False, maxHeight=420,
                                            optionHeight=30),
                       className="rule-field")
    gamma_field = field("γ", html.Div([
        html.Div(dcc.Slider(id=ids.GAMMA_SLIDER, min=0.01, max=0.99, step=0.001, value=gamma,
                            marks=gamma_marks, updatemode="mouseup", allow_direct_input=False),
                 className="grow"),
        dcc.Input(id=ids.GAMMA_INPUT, type="text", inputMode="decimal", value=gamma,
                  debounce=True, className="num"),
        html.Span(id=ids.GAMMA_WHY, className="field-why-slot"),
    ], id=ids.GAMMA_BOX, className="row tight", title=GAMMA_TITLE), className="gamma-field",
        title=GAMMA_TITLE)
    a_field = field("a", html.Div([
        dcc.Input(id=ids.A_INPUT, type="text", value="auto", debounce=True, className="num"),
        html.Span(id=ids.A_WHY, className="field-why-slot")], id=ids.A_BOX, className="row tight",
        title=A_TITLE),
        title=A_TITLE)
    # text fields, checked on the server: a number field empties itself on "abc" (the
    # browser sends None), and what was typed is lost (issue 17, trap 8); a text field
    # keeps it, and the message beside it names the field and what it needs
    t_field = field("t_end", dcc.Input(id=ids.T_END, type="text", inputMode="decimal", value=20,
                                       debounce=True, className="num"))
    tol_field = field("tol", dcc.Input(id=ids.TOL, type="text", inputMode="decimal", value=1e-4,
                                       debounce=True, className="num"))
    x0_field = field("x(0)", html.Div([
        dcc.RadioItems(id=ids.X0_MODE, options=[
            {"label": " paper", "value": "paper"},
            {"label": " random, seed", "value": "random"},
            {"label": " edit", "value": "edit"},
        ], value="paper", inline=True, className="radio"),
        dcc.Input(id=ids.X0_SEED, type="text", inputMode="numeric", value=0, debounce=True,
                  className="num"),
        dcc.Input(id=ids.X0_TEXT, type="text", value="", debounce=True, className="x0-text",
                  placeholder="comma-separated x(0), one per agent"),
    ], className="row tight x0-row"), title="initial values", className="x0-field")
    # the card's messages share one line under its controls (each names its field), so a
    # message does not push the plots below a projector's fold; a long one is cut with an
    # ellipsis and shown whole on hover
    messages = html.Div([msg_slot(i) for i in (ids.RULE_MSG, ids.GAMMA_MSG, ids.A_MSG,
                                               ids.RUN_MSG, ids.X0_MSG)], className="msg-row")
    return card(
        "Triggering rule & parameters",
        html.Div([rule_field, gamma_field, a_field, t_field, tol_field], className="controls-grid"),
        x0_field,
        distributed_params_row(),
        messages,
        className="controls-card",
    )


def formula_card():
    return card("Triggering condition",
                html.Div(id=ids.FORMULA, className="formula"),
                className="formula-card")
