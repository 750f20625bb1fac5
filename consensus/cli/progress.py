"""The progress line of a long command, on stderr (tqdm).

Shown with ``--progress``, or on a terminal once the work has taken :data:`DELAY`
seconds (a command that ends sooner prints nothing); never on stdout, so ``--json``
stays one object. :func:`bar` counts units of work (a sweep's runs);
:func:`clock` shows the time spent against the budget for work that does not
report its steps (``simulate``: one call of the engine). tqdm is imported only
when a line is shown.
"""

from __future__ import annotations

import sys
import threading
from contextlib import contextmanager

__all__ = ["DELAY", "wanted", "bar", "clock"]

#: Seconds before the line appears on a terminal without ``--progress``.
DELAY = 3.0


def wanted(args) -> bool | None:
    """True with ``--progress``, None (on a terminal, after :data:`DELAY`) otherwise, False
    when stderr is not a terminal."""
    if getattr(args, "progress", False):
        return True
    return None if sys.stderr.isatty() else False


class _Silent:
    """What :func:`bar` returns when no line is shown."""

    def update(self, n=1):
        pass

    def close(self):
        pass

    def set_postfix_str(self, s):
        pass


def bar(total: int, desc: str, unit: str, show: bool | None):
    """A tqdm bar of ``total`` units on stderr (``show``: :func:`wanted`); close it when done."""
    if show is False:
        return _Silent()
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, dynamic_ncols=True,
                delay=0.0 if show else DELAY, mininterval=0.5, leave=True)


@contextmanager
def clock(desc: str, budget: float | None, show: bool | None, every: float = 0.5):
    """A line with the seconds spent (of ``budget``), refreshed by a thread while the
    body runs."""
    if show is False:
        yield
        return
    from tqdm import tqdm

    total = None if budget is None else float(budget)
    line = tqdm(total=total, desc=desc, unit="s", file=sys.stderr, dynamic_ncols=True,
                delay=0.0 if show else DELAY, mininterval=0.0,
                bar_format="{desc}: {elapsed} of " + (f"{budget:g} s budget" if total else "no budget")
                           + (" |{bar}|" if total else ""))
    done = threading.Event()
    wait = 0.0 if show else DELAY

    def tick():
        while not done.wait(every):
            spent = line.format_dict["elapsed"]
            if spent >= wait:
                line.n = min(spent, total) if total else 0
                line.refresh()

    t = threading.Thread(target=tick, daemon=True)
    t.start()
    try:
        yield
    finally:
        done.set()
        t.join()
        line.close()
