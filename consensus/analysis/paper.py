"""The published numbers of Yi, Lu & Chen, Section 5 -- in one place.

Each constant names the table (or sentence) it comes from. Tests and
``etc-consensus reproduce`` read them from here; nothing in the engine does.
All table entries are averages over 50 runs with ``x(0) ~ U[-5, 5]^m`` and
an unknown seed, so only the ``tau0`` column is deterministic.
"""

from __future__ import annotations

__all__ = ["TABLES", "SECTION5", "GAMMAS", "table_spec"]

#: gamma values of Tables 1-3.
GAMMAS = (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9)

# Columns of Tables 1-3: gamma, tau0 by (tau0), minimum event interval, number of events, T1.
_TABLE1 = (  # Table 1: Theorem 5 on Example 1
    (0.1, 0.0044, 0.0119, 112.88, 2.1021),
    (0.2, 0.0060, 0.0162, 81.12, 2.0713),
    (0.3, 0.0071, 0.0193, 67.16, 2.0524),
    (0.4, 0.0080, 0.0218, 58.78, 2.0350),
    (0.5, 0.0088, 0.0239, 53.16, 2.0239),
    (0.6, 0.0095, 0.0257, 48.82, 2.0062),
    (0.7, 0.0100, 0.0274, 45.54, 1.9944),
    (0.8, 0.0106, 0.0289, 42.84, 1.9813),
    (0.9, 0.0111, 0.0302, 40.72, 1.9748),
)
_TABLE2 = (  # Table 2: Corollary 3 on Example 1
    (0.1, 0.0044, 0.0124, 107.40, 2.5863),
    (0.2, 0.0060, 0.0234, 56.36, 2.4379),
    (0.3, 0.0071, 0.0333, 39.24, 2.3251),
    (0.4, 0.0080, 0.0390, 31.00, 2.2519),
    (0.5, 0.0088, 0.0472, 25.56, 2.1577),
    (0.6, 0.0095, 0.0478, 21.60, 2.0541),
    (0.7, 0.0100, 0.0465, 18.46, 1.9656),
    (0.8, 0.0106, 0.0482, 17.06, 1.9263),
    (0.9, 0.0111, 0.0483, 16.36, 1.9058),
)
_TABLE3 = (  # Table 3: Theorem 6 on Example 1
    (0.1, 0.0044, 0.0124, 110.70, 2.6132),
    (0.2, 0.0060, 0.0248, 53.02, 2.4840),
    (0.3, 0.0071, 0.0371, 33.66, 2.3436),
    (0.4, 0.0080, 0.0495, 23.92, 2.1949),
    (0.5, 0.0088, 0.0615, 18.52, 2.0551),
    (0.6, 0.0095, 0.0719, 16.64, 1.9798),
    (0.7, 0.0100, 0.0808, 16.32, 1.9473),
    (0.8, 0.0106, 0.0821, 14.82, 1.8461),
    (0.9, 0.0111, 0.0787, 13.74, 1.7856),
)
# Columns of Tables 4-5: rule id, minimum event interval, number of events, T1 (None = "/").
_TABLE4 = (  # Table 4: Example 1, gamma = 0.9, a = 0.0666
    ("thm5", 0.0281, 50.92, 2.4554),
    ("cor3", 0.0466, 16.36, 1.8846),
    ("thm6", 0.0774, 13.18, 1.7029),
    ("thm9", None, 21.58, 2.1580),
    ("continuous", None, None, 2.7162),
)
_TABLE5 = (  # Table 5: Example 2, gamma = 0.9, a^1 = 0.0580, a^2 = 0.0882
    ("thm7", 0.0232, 70.90, 2.3220),
    ("cor6", 0.0402, 36.42, 2.1177),
    ("thm8", 0.0559, 29.54, 2.1063),
    ("thm9", None, 33.52, 2.1549),
    ("continuous", None, None, 2.4688),
)


def _gamma_rows(rows):
    return tuple({"gamma": g, "tau0": t, "min_interval": mi, "n_events": n, "T1": T1}
                 for g, t, mi, n, T1 in rows)


def _rule_rows(rows):
    return tuple({"rule": r, "min_interval": mi, "n_events": n, "T1": T1} for r, mi, n, T1 in rows)


#: Table number -> specification and published rows.
TABLES = {
    1: {"graph": "example1", "rule": "thm5", "kind": "gamma", "rows": _gamma_rows(_TABLE1),
        "caption": "Theorem 5 on Example 1 for different gamma (Table 1)"},
    2: {"graph": "example1", "rule": "cor3", "kind": "gamma", "rows": _gamma_rows(_TABLE2),
        "caption": "Corollary 3 on Example 1 for different gamma (Table 2)"},
    3: {"graph": "example1", "rule": "thm6", "kind": "gamma", "rows": _gamma_rows(_TABLE3),
        "caption": "Theorem 6 on Example 1 for different gamma (Table 3)"},
    4: {"graph": "example1", "gamma": 0.9, "kind": "rules", "rows": _rule_rows(_TABLE4),
        "caption": "Rules compared on Example 1, gamma = 0.9 (Table 4)"},
    5: {"graph": "example2", "gamma": 0.9, "kind": "rules", "rows": _rule_rows(_TABLE5),
        "caption": "Rules compared on Example 2, gamma = 0.9 (Table 5)"},
}

#: Figures quoted in the text of Section 5.
SECTION5 = {
    "example1_a": 0.0666,             # "a = lambda_2/beta_m = 0.0666"
    "example1_consensus": 1.6304,     # "x-bar(0) = 1.6304" for the quoted x(0)
    "example1_T0": 0.1,               # "T0 = 0.1 in Theorem 9"
    "example2_a1": 0.0580,            # "a^1 = rho_2(-Q^1)/rho(Q^1) = 0.0580"
    "example2_a2": 0.0882,            # "a^2 = rho_2(-Q^2)/rho(Q^2) = 0.0882"
    "example2_consensus": 2.0409,     # "nu = 2.0409"
    "example2_T0": 0.0643,            # "T0 = 0.0643 in Theorem 9"
    "runs": 50,                       # "the average of 50 runs"
    "tol": 1e-4,                      # T1: "||x(t) - X(0)|| <= 0.0001"
}


def table_spec(n: int) -> dict:
    """The specification of Table ``n`` (1..5)."""
    from ..errors import ParameterError

    try:
        return TABLES[int(n)]
    except (KeyError, ValueError, TypeError):
        raise ParameterError(f"table: must be 1, 2, 3, 4 or 5, got {n!r}") from None
