"""Recent answers by scenario: a class asks the same questions (issue 18).

Thirty students who open the page, pick Example 2 or set γ = 0.5 when the lecturer
says so send the same Simulate request thirty times. An answer is a pure function of
the request's inputs (the graph store, x(0), the rule and its parameters, t_end, tol,
the agents picked) as long as no wall-time budget cut its run short, so each web
process keeps its recent answers, up to :data:`MAX_BYTES` of them, least recently
used out first. A run stopped by its wall-time budget (``deterministic`` false: a
busier machine would stop it elsewhere) is not kept.

One cache per app (made in the callbacks' ``register``), no module-level state; a
worker's cache is its own (gunicorn's workers share nothing).

>>> cache = AnswerCache(max_bytes=100)
>>> key = answer_key("example1", [1, 2], "thm5", 0.5)
>>> cache.get(key) is None
True
>>> cache.put(key, {"stats": [1]}, size=40)
>>> cache.get(key)
{'stats': [1]}
>>> cache.put(answer_key("other"), {"stats": [2]}, size=80)    # the first one goes out
>>> cache.get(key) is None, len(cache)
(True, 1)
"""

from __future__ import annotations

import hashlib
import json
import threading
from collections import OrderedDict

__all__ = ["AnswerCache", "answer_key", "MAX_BYTES", "MAX_ENTRY_BYTES"]

#: Bytes of answers one web process keeps (their size as sent, uncompressed).
MAX_BYTES = 48 * 1024 * 1024
#: An answer larger than this is not kept (a 200-agent run's few MB would push out
#: hundreds of small ones).
MAX_ENTRY_BYTES = 4 * 1024 * 1024


def answer_key(*inputs) -> str:
    """A digest of a request's inputs (any JSON values; dict keys in sorted order)."""
    text = json.dumps(inputs, sort_keys=True, separators=(",", ":"), allow_nan=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()


class AnswerCache:
    """A thread-safe LRU map from :func:`answer_key` digests to answers, bounded in bytes."""

    def __init__(self, max_bytes: int = MAX_BYTES, max_entry_bytes: int = MAX_ENTRY_BYTES):
        self.max_bytes = int(max_bytes)
        self.max_entry_bytes = min(int(max_entry_bytes), self.max_bytes)
        self._items: OrderedDict[str, tuple[object, int]] = OrderedDict()
        self._bytes = 0
        self._lock = threading.Lock()
        self.hits = 0
        self.misses = 0

    def __len__(self) -> int:
        return len(self._items)

    def get(self, key: str):
        """The answer kept under ``key`` (now the most recently used), or None."""
        with self._lock:
            item = self._items.get(key)
            if item is None:
                self.misses += 1
                return None
            self._items.move_to_end(key)
            self.hits += 1
            return item[0]

    def put(self, key: str, answer, size: int) -> None:
        """Keep ``answer`` (``size`` bytes) under ``key``, the least recently used going out."""
        size = int(size)
        if size > self.max_entry_bytes:
            return
        with self._lock:
            old = self._items.pop(key, None)
            if old is not None:
                self._bytes -= old[1]
            self._items[key] = (answer, size)
            self._bytes += size
            while self._bytes > self.max_bytes and self._items:
                _, (_, s) = self._items.popitem(last=False)
                self._bytes -= s
