"""Recent answers by scenario: a class asks the same questions (issue 18).

Thirty students who open the page, pick Example 2 or set γ = 0.5 when the lecturer
says so send the same Simulate request thirty times. An answer is a pure function of
the request's inputs (the graph store, x(0), the rule and its parameters, t_end, tol,
the agents picked) as long as no wall-time budget cut its run short, so each web
process keeps its recent answers, up to :data:`MAX_BYTES` of them, least recently
used out first. A run stopped by its wall-time budget (``deterministic`` false: a
busier machine would stop it elsewhere) is not kept.

An answer is kept as the JSON Dash would send (plotly's encoder, orjson), not as
Python objects: a dict of figures takes about twice its JSON's size in memory (200
Example 1 answers: 10.0 MB of JSON, 21.0 MB of RSS as objects, 12.8 MB as bytes), so
the bound in bytes is the memory it holds. A hit decodes it again (well under a
millisecond for Example 1's 50 kB).

One cache per app (made in the callbacks' ``register``), no module-level state; a
worker's cache is its own (gunicorn's workers share nothing).

>>> cache = AnswerCache(max_bytes=20)
>>> key = answer_key("example1", [1, 2], "thm5", 0.5)
>>> cache.get(key) is None
True
>>> cache.put(key, {"stats": [1]})
>>> cache.get(key), cache.nbytes
({'stats': [1]}, 13)
>>> cache.put(answer_key("other"), {"stats": [2, 3]})    # 15 more bytes: the first goes out
>>> cache.get(key) is None, len(cache)
(True, 1)
"""

from __future__ import annotations

import hashlib
import json
import threading
from collections import OrderedDict

from plotly.io.json import from_json_plotly, to_json_plotly

__all__ = ["AnswerCache", "answer_key", "MAX_BYTES", "MAX_ENTRY_BYTES"]

#: Bytes of answers one web process keeps (their JSON as sent, uncompressed): about 160
#: Example 1 answers (a lesson's scenarios), about 10 MiB of each worker's memory
#: (docs/RELIABILITY.md, "A class of 30": a worker boots at 160-175 MB).
MAX_BYTES = 8 * 1024 * 1024
#: An answer larger than this is not kept (a 200-agent run's few MB would push out
#: hundreds of small ones).
MAX_ENTRY_BYTES = 2 * 1024 * 1024


def answer_key(*inputs) -> str:
    """A digest of a request's inputs (any JSON values; dict keys in sorted order)."""
    text = json.dumps(inputs, sort_keys=True, separators=(",", ":"), allow_nan=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()


class AnswerCache:
    """A thread-safe LRU map from :func:`answer_key` digests to answers, kept as their
    JSON bytes and bounded in bytes."""

    def __init__(self, max_bytes: int = MAX_BYTES, max_entry_bytes: int = MAX_ENTRY_BYTES):
        self.max_bytes = int(max_bytes)
        self.max_entry_bytes = min(int(max_entry_bytes), self.max_bytes)
        self._items: OrderedDict[str, bytes] = OrderedDict()
        self._bytes = 0
        self._lock = threading.Lock()
        self.hits = 0
        self.misses = 0

    def __len__(self) -> int:
        return len(self._items)

    @property
    def nbytes(self) -> int:
        """Bytes of JSON held now (at most ``max_bytes``)."""
        return self._bytes

    def get(self, key: str):
        """The answer kept under ``key`` (decoded afresh; now the most recently used), or None."""
        with self._lock:
            raw = self._items.get(key)
            if raw is None:
                self.misses += 1
                return None
            self._items.move_to_end(key)
            self.hits += 1
        return from_json_plotly(raw)

    def put(self, key: str, answer) -> None:
        """Keep ``answer`` (JSON-serialisable, figures as dicts) under ``key`` as its JSON,
        the least recently used going out; an answer over ``max_entry_bytes`` is not kept."""
        raw = to_json_plotly(answer).encode()
        if len(raw) > self.max_entry_bytes:
            return
        with self._lock:
            old = self._items.pop(key, None)
            if old is not None:
                self._bytes -= len(old)
            self._items[key] = raw
            self._bytes += len(raw)
            while self._bytes > self.max_bytes and self._items:
                _, gone = self._items.popitem(last=False)
                self._bytes -= len(gone)
