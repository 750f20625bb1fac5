"""Memory that comes back (issue 18): a worker gives glibc's free pages back after a heavy
answer. The mechanism, in a fresh process: ~200 MB of medium arrays freed under a
fragment at the heap's top stays resident until the server's after-request trim."""

from __future__ import annotations

import subprocess
import sys

import pytest

from app import memory

PROBE = r"""
import numpy as np, flask
from app import memory
memory.TRIM_EVERY = 0.0
app = flask.Flask("probe")
memory.trim_after_requests(app)
app.route("/")(lambda: "ok")
c = app.test_client()
c.get("/")                                     # the first request: the boot size
boot = memory.rss_bytes()
chunks = [np.ones(12_500) for _ in range(2000)]  # 2000 x 100 kB: in the heap (< 128 KiB)
pin = np.ones(12_500)                          # a live 100 kB fragment above them
del chunks
held = memory.rss_bytes()
c.get("/")                                     # the after-request trim
after = memory.rss_bytes()
print(boot, held, after)
"""


@pytest.mark.skipif(memory._libc() is None, reason="not glibc")
def test_the_after_request_trim_returns_freed_heap_pages():
    out = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True, timeout=120,
                         check=True).stdout.split()
    boot, held, after = (int(v) for v in out)
    assert held - boot > 150e6              # freed, but still resident (the fragment above)
    assert after - boot < 0.25 * (held - boot), (boot, held, after)


@pytest.mark.skipif(memory._libc() is None, reason="not glibc")
def test_the_allocator_settings_apply():
    assert memory.configure_allocator() is True
