"""Rule selector options grouped by family, with applicability on hover."""

from __future__ import annotations

from types import MappingProxyType

from dash import html

from consensus import FAMILIES, RULES

__all__ = ["FAMILY_TITLES", "rule_options", "checklist_options", "best_rule", "applicability"]

FAMILY_TITLES = MappingProxyType({
    "error_norm": "Error-norm rules (Thm 1, 4, 5, 7)",
    "lyapunov": "Lyapunov-derivative rules (Cor 1, 2, 3, 6)",
    "simple": "Simple self-triggered (Thm 6, 8, Cor 4)",
    "periodic": "Periodic (Thm 9)",
    "band": "Topology-only band (Cor 5)",
    "continuous": "Continuous control",
    "dimarogonas": "Baseline: Dimarogonas et al. 2012",
})


def applicability(diagnostics, gamma: float = 0.9) -> dict:
    """rule id -> None (applies) or the reason it does not."""
    out = {}
    for rid, cls in RULES.items():
        try:
            out[rid] = cls(gamma=gamma).applicability(diagnostics)
        except Exception as exc:  # a rule that cannot even judge: treat as not applicable
            out[rid] = str(exc)
    return out


def rule_options(why: dict) -> list[dict]:
    """Dropdown options: a disabled header per family, then its rules."""
    opts = []
    for fam, ids in FAMILIES.items():
        opts.append({"label": html.Span(FAMILY_TITLES.get(fam, fam), className="opt-family"),
                     "value": f"__family_{fam}", "disabled": True})
        for rid in ids:
            cls = RULES[rid]
            reason = why.get(rid)
            title = (f"{cls.theorem}: {cls.name}; not applicable: {reason}" if reason
                     else f"{cls.theorem}: {cls.name} ({cls.mode}); applies to this graph")
            label = html.Span([
                html.Span(cls.theorem, className="opt-theorem"),
                html.Span(f" · {cls.mode}", className="opt-mode"),
                html.Span(" ✕ n/a" if reason else " ✓", className="opt-na" if reason else "opt-ok"),
            ], title=title)
            opts.append({"label": label, "value": rid, "disabled": bool(reason), "title": title})
    return opts


def checklist_options(why: dict) -> list[dict]:
    """Checklist options for compare mode (inapplicable rules disabled, reason on hover)."""
    opts = []
    for fam, ids in FAMILIES.items():
        for rid in ids:
            cls = RULES[rid]
            reason = why.get(rid)
            title = f"not applicable: {reason}" if reason else f"{cls.name}"
            opts.append({"label": html.Span(f"{rid} — {cls.theorem}", title=title),
                         "value": rid, "disabled": bool(reason)})
    return opts


def best_rule(current: str, why: dict) -> str:
    """Keep ``current`` if it applies, else the first applicable rule of its family
    (thm5 -> thm7 on a reducible graph), else the periodic rule."""
    if current in RULES and why.get(current) is None:
        return current
    fam = RULES[current].family if current in RULES else None
    # prefer the same mode (self-triggered stays self-triggered)
    mode = RULES[current].mode if current in RULES else None
    cands = [r for r in FAMILIES.get(fam, []) if why.get(r) is None]
    same = [r for r in cands if RULES[r].mode == mode]
    if same or cands:
        return (same or cands)[0]
    return "thm9"
