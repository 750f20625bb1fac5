"""The per-agent rules' ids, without their classes.

Whether a rule id names a per-agent rule is asked by every ``simulate``, ``figure`` and
scenario; answering it from :data:`~consensus.distributed.rules.DIST_RULES` imported the
rules' module (its dataclasses and scipy.sparse) into runs of the paper's centralised
rules, which use none of it (issue 20). ``rules.py`` checks at import that its
registry has exactly these ids.
"""

from __future__ import annotations

__all__ = ["DIST_IDS", "is_distributed"]

#: The ids of :data:`~consensus.distributed.rules.DIST_RULES`, in its order.
DIST_IDS = ("dfj-dist", "seyboth", "dfj-dyn", "seyboth-dyn")


def is_distributed(rule_id) -> bool:
    """Whether ``rule_id`` names a per-agent rule (case and spaces ignored).

    >>> is_distributed(" Seyboth"), is_distributed("thm5")
    (True, False)
    """
    return str(rule_id).strip().lower() in DIST_IDS
