"""Controls -> diagnostics, rule list, formula, x(0) and the four Simulate panels."""

from __future__ import annotations

from dash import dcc, html, ClientsideFunction, Input, Output, State, ctx, no_update
from dash.exceptions import PreventUpdate

from consensus import RULES, ConsensusError

from .. import ids
from ..components.diagnostics import render_diagnostics
from ..components.agents import agent_options, agents_placeholder
from ..compute.simulation import (answer_budgets, make_x0, paper_example, parse_a, parse_gamma,
                                  simulate_request)
from ..compute.distributed import (PARAMETERS, is_distributed, parameter_ranges, rule_parameters,
                                   distributed_request)
from ..compute.distributed import SYMBOLS as _SYMBOLS
from ..compute.distributed import formula_markdown as distributed_formula
from ..components.distributed_params import hidden as _hidden, shown as _shown
from ..messages import error, info
from ..components.rule_options import (applicability, best_rule, checklist_options, rule_options,
                                      unused_reason)
from ..components.controls import A_TITLE, GAMMA_TITLE
from ..state import graph_from_store
from ..limits.validation import callback
from ..compute.answer_cache import AnswerCache, answer_key

__all__ = ["register", "formula_markdown", "route_error", "theorem_name", "x0_mode_options",
           "distributed_row_props", "rule_for_graph"]


def distributed_row_props(graph, rule_ids):
    """(row style, [field style, placeholder, title] per parameter of :data:`PARAMETERS`):
    only the fields that the per-agent rules among ``rule_ids`` (one id or several: the
    Simulate rule, and on the Compare tab the ticked ones) use are shown, each with its
    admissible range on this graph (``lambda_2``, the degrees) and its default, as the
    first of those rules that uses it defines them."""
    rules = [r for r in dict.fromkeys([rule_ids] if isinstance(rule_ids, str) else rule_ids or [])
             if is_distributed(r)]
    if not rules:
        return _hidden(), [(_hidden(), "default", "") for _ in PARAMETERS]
    ranges = {}
    for rid in rules:
        try:
            found = parameter_ranges(graph, rid)
        except ConsensusError:
            continue
        for p in rule_parameters(rid):
            if p in found:
                ranges.setdefault(p, (rid, found[p]))
    props = []
    for p in PARAMETERS:
        if p == "ties":
            props.append((_shown(), "simultaneous", "ties: agents due at the same instant. "
                          "blank = simultaneous (each decides from the values held just "
                          "before; sampled: once per sample); 'sequential' = one at a "
                          "time, lowest index first (the engine before issue 21)"))
            continue
        if p not in ranges:
            props.append((_hidden(), "default", ""))
            continue
        rid, r = ranges[p]
        default = "continuous" if p == "period" else \
            ("none" if r.default is None else f"{r.default:.4g}")
        where = f" = ({r.low:g}, {r.bound})" if r.bound else ""
        whose = f" ({', '.join(q for q in rules if p in rule_parameters(q))})" if len(rules) > 1 else ""
        span = r.text().replace("inf", "∞")     # the box's width: the row stays one line
        title = (f"{p}{whose}: admissible {span}{where} on this graph; blank = {default}"
                 + (f" ({r.note})" if r.note else ""))
        props.append((_shown(), f"{span} · {default}", title))
    return _shown(), props


def formula_markdown(rule_id: str) -> str:
    """Markdown (MathJax) for a rule's triggering condition and its equation number."""
    if is_distributed(rule_id):
        return distributed_formula(rule_id)
    cls = RULES.get(rule_id)
    if cls is None:
        return ""
    tex = cls.condition_tex or r"\text{(no condition)}"
    proven = getattr(cls, "proven_for", "") or cls.requires
    return (f"**{cls.theorem}** — {cls.name}  \n"
            f"{cls.equation} · {cls.mode} · proven for: {proven}\n\n"
            f"$$ {tex} $$")


def formula_component(rule_id: str):
    """The formula card's content: a *new* Markdown component per rule.

    MathJax typesets a ``dcc.Markdown`` once; when only its text changed, the
    browser kept showing the first rule's typeset condition under the new
    heading. A component whose ``id`` names the rule is mounted afresh, and
    typeset afresh, whenever the rule changes.
    """
    key = "".join(ch for ch in str(rule_id) if ch.isalnum()) or "none"
    return dcc.Markdown(formula_markdown(rule_id), mathjax=True, id=f"formula-tex-{key}")


def theorem_name(rule_id) -> str:
    """What the user reads for a rule: its theorem ("Theorem 5"), not its id."""
    cls = RULES.get(rule_id) if isinstance(rule_id, str) else None
    return cls.theorem if cls is not None else str(rule_id)


def _why(reason):
    """The short word beside a disabled field (the whole reason is on hover)."""
    return html.Span("not used", className="field-why", title=reason) if reason else ""


def rule_for_graph(current, why, shown=None):
    """The rule for a new graph and the message beside the rule control.

    ``why`` is :func:`app.components.rule_options.applicability` of the new graph, ``shown``
    the rule message on the page. A switch says so, and remembers the rule the user had
    chosen (``data-wanted``); while the switched-to rule is still chosen, a later graph on
    which the chosen rule applies again switches back, and says so (issue 17, trap 6: a
    drawn graph that briefly lost its spanning tree left Theorem 9 in place of Theorem 5,
    silently, for good). Once the user picks another rule the message is cleared in the
    browser (app/callbacks/stale.py), and what it remembered with it.
    """
    props = shown.get("props", {}) if isinstance(shown, dict) else {}
    wanted = props.get("data-wanted") if props.get("data-switched") == current else None
    if wanted not in RULES and not is_distributed(wanted):
        wanted = None
    if wanted is not None and wanted != current:
        back = best_rule(wanted, why)
        if back == wanted:
            return wanted, info(f"{theorem_name(wanted)} applies again: switched back from "
                                f"{theorem_name(current)}", switched=wanted)
        new = best_rule(current, why)
        return new, info(f"{theorem_name(wanted)} does not apply here ({why.get(wanted)}): "
                         f"{theorem_name(new)} in its place", switched=new, wanted=wanted)
    new = best_rule(current, why)
    if new == current:
        return new, ""
    return new, info(f"{theorem_name(current)} does not apply here ({why.get(current)}): "
                     f"switched to {theorem_name(new)}", switched=new, wanted=current)


def x0_mode_options(paper_applies: bool) -> list[dict]:
    """The x(0) radio: "paper" can be chosen only on one of the paper's examples."""
    paper = {"label": " paper", "value": "paper"} if paper_applies else \
        {"label": " paper (Examples 1, 2 only)", "value": "paper", "disabled": True}
    return [paper, {"label": " random", "value": "random"}, {"label": " edit", "value": "edit"}]


def route_error(exc) -> str:
    """Which message slot an error belongs beside: 'a', 'run' (t_end/tol), 'dist' (a
    per-agent rule's parameter: ``σ (sigma): ...``) or 'sim'."""
    text = str(exc)
    if any(text.startswith(f"{sym} ({p}):") for p, sym in _SYMBOLS.items()) \
            or text.startswith("c0, c1:"):
        return "dist"
    if text.startswith("a:") or text.startswith("a^") or " a " in text[:12]:
        return "a"
    if text.startswith(("t_end", "tol")):
        return "run"
    return "sim"


def follows_the_drag(graph) -> bool:
    """Whether the Simulate panels follow the γ slider while it is dragged (its
    ``drag_value``, a run per move, the newest answer shown) on ``graph``: up to
    :data:`~app.limits.validation.HEAVY_AGENTS` agents and links. Above, runs are heavy
    (one slot and one waiter per worker: a drag's later requests were answered "busy",
    the last one too) and the panels wait for the release (``value``). The other panels
    (diagnostics, Compare: every selected rule again) always wait for the release."""
    from ..limits.validation import HEAVY_AGENTS, HEAVY_LINKS

    return graph.n_agents <= HEAVY_AGENTS and graph.n_edges <= HEAVY_LINKS


def register(app) -> None:
    #: this app's recent Simulate answers (app.compute.answer_cache): per app and process
    answers = AnswerCache()
    app.server.extensions["etc_answers"] = answers     # read by the tests and the load test
    # gamma slider <-> field, in the browser (assets/gamma_sync.js): saves a round trip
    app.clientside_callback(
        ClientsideFunction(namespace="etc", function_name="syncGamma"),
        Output(ids.GAMMA_SLIDER, "value"),
        Output(ids.GAMMA_INPUT, "value"),
        Output(ids.GAMMA_MSG, "children"),
        Input(ids.GAMMA_SLIDER, "value"),
        Input(ids.GAMMA_INPUT, "value"),
        Input(ids.GAMMA_SLIDER, "drag_value"),
        prevent_initial_call=True,
    )

    @callback(
        app,
        Output(ids.RULE, "options"),
        Output(ids.RULE, "value"),
        Output(ids.RULE_MSG, "children"),
        Output(ids.COMPARE_RULES, "options"),
        Output(ids.COMPARE_RULES, "value"),
        Output(ids.SWEEP_RULE, "options"),
        Output(ids.SWEEP_RULE, "value"),
        Input(ids.GRAPH_STORE, "data"),
        State(ids.RULE, "value"),
        State(ids.GAMMA_SLIDER, "value"),
        State(ids.COMPARE_RULES, "value"),
        State(ids.SWEEP_RULE, "value"),
        State(ids.RULE_MSG, "children"),
        prevent_initial_call=True,
        message=(ids.RULE_MSG, "children"),
    )
    def rules_for_graph(store, current, gamma, compared, swept, shown=None):
        d = graph_from_store(store).diagnostics
        why = applicability(d, gamma or 0.9)
        new, msg = rule_for_graph(current, why, shown)
        opts = rule_options(why)
        mapped = list(dict.fromkeys(best_rule(r, why) for r in compared or []))
        # a per-agent rule's sweep varies one of its parameters (app/compute/sweep_per_agent.py)
        return opts, new, msg, checklist_options(why), mapped, opts, best_rule(swept, why)

    @callback(
        app,
        Output(ids.GAMMA_SLIDER, "disabled"),
        Output(ids.GAMMA_INPUT, "disabled"),
        Output(ids.GAMMA_BOX, "title"),
        Output(ids.GAMMA_WHY, "children"),
        Output(ids.A_INPUT, "disabled"),
        Output(ids.A_BOX, "title"),
        Output(ids.A_WHY, "children"),
        Input(ids.RULE, "value"),
        Input(ids.COMPARE_RULES, "value"),
        Input(ids.TABS, "value"),
    )
    def fields_in_use(rule_id, compared=None, tab=None):
        """γ and a are disabled where no rule that runs uses them, with the reason (issue 17,
        trap 6: γ = 0.3 under seyboth silently changed nothing)."""
        rules = list(compared or []) if tab == "compare" else [rule_id]
        g_why, a_why = unused_reason("gamma", rules), unused_reason("a", rules)
        return (g_why is not None, g_why is not None, g_why or GAMMA_TITLE, _why(g_why),
                a_why is not None, a_why or A_TITLE, _why(a_why))

    @callback(
        app,
        Output(ids.DIST_ROW, "style"),
        *[Output(f"{ids.DIST_FIELDS[p]}-field", "style") for p in PARAMETERS],
        *[Output(ids.DIST_FIELDS[p], "placeholder") for p in PARAMETERS],
        *[Output(ids.DIST_FIELDS[p], "title") for p in PARAMETERS],
        Input(ids.RULE, "value"),
        Input(ids.GRAPH_STORE, "data"),
        Input(ids.COMPARE_RULES, "value"),
        Input(ids.TABS, "value"),
    )
    def distributed_row(rule_id, store, compared=None, tab=None):
        # on the Compare tab the ticked per-agent rules read these fields too (compare.py)
        rules = [rule_id, *(compared or [] if tab == "compare" else [])]
        row, props = distributed_row_props(graph_from_store(store), rules)
        return (row, *[p[0] for p in props], *[p[1] for p in props], *[p[2] for p in props])

    @callback(app, Output(ids.FORMULA, "children"), Input(ids.RULE, "value"))
    def formula(rule_id):
        return formula_component(rule_id)

    @callback(
        app,
        Output(ids.X0_STORE, "data"),
        Output(ids.X0_TEXT, "value"),
        Output(ids.X0_MSG, "children"),
        Output(ids.X0_MODE, "value", allow_duplicate=True),
        Output(ids.X0_MODE, "options"),
        Input(ids.GRAPH_STORE, "data"),
        Input(ids.X0_MODE, "value"),
        Input(ids.X0_SEED, "value"),
        Input(ids.X0_TEXT, "value"),
        State(ids.X0_STORE, "data"),
        prevent_initial_call=True,
        message=(ids.X0_MSG, "children"),
    )
    def initial_state(store, mode, seed, text, current):
        graph = graph_from_store(store)
        applies = paper_example(graph) is not None
        # the radio says what is used: "paper" only where the paper gives x(0)
        shown_mode = "random" if mode == "paper" and not applies else mode
        if mode == "edit" and ctx.triggered_id == ids.X0_MODE:
            # switching to "edit" starts from the x(0) in use, exactly (repr round-trips),
            # whatever the box held: nothing changes until a value is typed
            if isinstance(current, list) and len(current) == graph.n_agents:
                return no_update, ", ".join(repr(float(v)) for v in current), "", no_update, \
                    x0_mode_options(applies)
        try:
            x0, note = make_x0(graph, mode, seed, text)
        except ConsensusError as exc:
            if ctx.triggered_id != ids.GRAPH_STORE:   # the typed text and the radio stay
                return no_update, no_update, error(exc), no_update, x0_mode_options(applies)
            # the graph changed under an edited x(0) of the wrong length: it must change too
            x0, _ = make_x0(graph, "random", 0, None)
            note = f"{exc}: random x(0), seed 0, used"
            shown_mode = "random"
        # the box shows x(0) to 6 digits; what runs (the store) is x0 itself
        shown = ", ".join(f"{v:g}" for v in x0)
        return x0, (no_update if mode == "edit" and ctx.triggered_id == ids.X0_TEXT else shown), \
            (info(note) if note else ""), \
            (shown_mode if shown_mode != mode else no_update), x0_mode_options(applies)

    @callback(
        app,
        Output(ids.AGENTS, "options"),
        Output(ids.AGENTS, "value"),
        Output(ids.AGENTS, "placeholder"),
        Input(ids.GRAPH_STORE, "data"),
        State(ids.AGENTS, "value"),
        prevent_initial_call=True,
    )
    def agents_for_graph(store, picked):
        graph = graph_from_store(store)
        kept = [p for p in (picked or []) if p in set(graph.labels)]
        return agent_options(graph.labels), (kept if kept != (picked or []) else no_update), \
            agents_placeholder(graph.n_agents)

    @callback(
        app,
        Output(ids.DIAGNOSTICS, "children"),
        Input(ids.GRAPH_STORE, "data"),
        Input(ids.GAMMA_SLIDER, "value"),
        Input(ids.A_INPUT, "value"),
        Input(ids.X0_STORE, "data"),
    )
    def diagnostics(store, gamma, a, x0):
        graph = graph_from_store(store)
        d = graph.diagnostics
        try:
            gamma = parse_gamma(gamma)
        except ConsensusError:
            gamma = 0.9                       # the gamma field shows its own message
        try:
            a_val = parse_a(a)
            a_val = a_val[-1] if isinstance(a_val, tuple) else a_val
        except ConsensusError:
            a_val = None
        try:
            s = d.summary(gamma or 0.9, a_val)
        except (ConsensusError, ValueError):
            s = d.summary(gamma or 0.9)
        nu = None
        if x0 is not None and len(x0) == graph.n_agents:
            nu = d.consensus_value(x0)
        return render_diagnostics(s, graph.labels, nu)

    @callback(
        app,
        Output(ids.FIG_TRAJ, "figure"),
        Output(ids.FIG_LYAP, "figure"),
        Output(ids.FIG_INT, "figure"),
        Output(ids.STATS, "data"),
        Output(ids.SIM_STORE, "data"),
        Output(ids.SIM_MSG, "children"),
        Output(ids.A_MSG, "children"),
        Output(ids.RUN_MSG, "children"),
        Output(ids.DIST_MSG, "children"),
        Input(ids.GRAPH_STORE, "data"),
        Input(ids.X0_STORE, "data"),
        Input(ids.RULE, "value"),
        Input(ids.GAMMA_SLIDER, "value"),
        Input(ids.A_INPUT, "value"),
        Input(ids.T_END, "value"),
        Input(ids.TOL, "value"),
        Input(ids.AGENTS, "value"),
        *[Input(ids.DIST_FIELDS[p], "value") for p in PARAMETERS],
        Input(ids.GAMMA_SLIDER, "drag_value"),          # last: the others keep their places
        prevent_initial_call=True,
        message=(ids.SIM_MSG, "children"),
        heavy=True,
    )
    def simulate_panels(store, x0, rule_id, gamma, a, t_end, tol, agents=None, *rest):
        dist_values, dragged = rest[:len(PARAMETERS)], (rest[len(PARAMETERS):] or (None,))[0]
        fired = ctx.triggered_prop_ids
        if f"{ids.GAMMA_SLIDER}.drag_value" in fired and f"{ids.GAMMA_SLIDER}.value" not in fired:
            # the slider held and moved: follow it on small graphs (follows_the_drag), and
            # leave the release (value) to answer on heavy ones. A drag back to the value
            # it started from runs too (the release then changes no value, and the panels
            # must not keep the last other γ's run): answered from the recent answers
            if dragged is None or not follows_the_drag(graph_from_store(store)):
                raise PreventUpdate
            gamma = dragged
        # everything is recomputed from the scenario (graph, rule, gamma, a, x0, t_end, tol,
        # agents, the per-agent parameters: all small): no run data is posted back; a
        # class's repeated scenarios are answered from this process's recent answers
        key = answer_key("simulate", answer_budgets(), store, x0, rule_id, gamma, a, t_end, tol,
                         agents, list(dist_values))
        out = answers.get(key)
        try:
            if out is None:
                graph = graph_from_store(store)
                # a heavy graph (> 60 agents) runs and draws in a low-priority child with a
                # deadline
                if is_distributed(rule_id):      # per-agent rule: exact asynchronous engine
                    values = dict(zip(PARAMETERS, dist_values))
                    out = distributed_request(graph, rule_id, values, x0, t_end, tol)
                else:
                    out = simulate_request(graph, rule_id, gamma, a, x0, t_end, tol, agents=agents)
                if out.get("deterministic"):
                    answers.put(key, out)
        except ConsensusError as exc:
            slot = route_error(exc)
            msgs = {"sim": no_update, "a": "", "run": "", "dist": ""}
            msgs[slot] = error(exc)
            return (no_update,) * 5 + (msgs["sim"], msgs["a"], msgs["run"], msgs["dist"])
        note = out["note"]        # e.g. stopped by the request's event/wall-time budget
        note = info(note) if note else ""
        return out["traj"], out["lyap"], out["int"], out["stats"], out["playback"], note, "", "", ""
