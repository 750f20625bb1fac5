"""One Chromium per process for the static export: reused, queued, capped, offline.

Every export used to start its own Chromium through kaleido: one trivial PDF
cost about 3.3 s and 1 GiB (RSS summed over Chromium's processes), 8 at once
25 s each and 8 GiB, and a PDF of a 4-million-point run drove Chromium to
10 GB for more than 9 minutes. Here:

* **one browser**, kept alive between exports with kaleido 1.x's sync server
  (``kaleido.start_sync_server``), started on the first export of a process
  (a forked child starts its own);
* **one export at a time**, in order: a lock that waits at most
  :data:`QUEUE_SECONDS` (kaleido's sync server is not safe for concurrent
  callers: its answers could be handed to the wrong one), else
  :class:`~consensus.readwrite.export.ExportError` "busy";
* **a time limit** per export (:data:`RENDER_SECONDS`, kaleido's own
  ``timeout``): past it the browser is stopped (killing a render that may go
  on in the tab) and the next export starts a fresh one;
* **a memory limit**: V8's heap in the render tab is capped at
  :data:`JS_HEAP_MIB` (``--js-flags=--max-old-space-size``), so a runaway
  render dies instead of growing; callers also cap the figure's points and
  pixels (:func:`check_export_size`);
* **no network**: all traffic goes to a proxy that is nowhere
  (``--proxy-server=127.0.0.1:9`` -- the discard port -- with
  ``--proxy-bypass-list=<-loopback>``, so loopback goes there too) and host
  names do not resolve (``--host-resolver-rules``). The page and plotly.js
  are local files, MathJax is off: nothing needs the network, and a label or
  style that names a URL (blind SSRF) reaches nothing.

This module holds the process's one renderer (:func:`renderer`); the
dashboard's own modules hold no state.
"""

from __future__ import annotations

import os
import shutil
import threading
import time

from ..errors import LimitExceededError

__all__ = ["renderer", "Renderer", "offline_flags", "check_export_size", "kill_export_browsers",
           "remove_profiles",
           "MARKER_FLAG", "RENDER_SECONDS",
           "QUEUE_SECONDS", "START_SECONDS", "JS_HEAP_MIB", "BrowserStartError", "MAX_PIXELS", "MAX_POINTS"]

#: Wall time one export may take in the browser.
RENDER_SECONDS = 12.0
#: Wall time the export browser may take to start, on top of RENDER_SECONDS.
START_SECONDS = 30.0
#: Wall time an export may wait for the browser while another one renders.
QUEUE_SECONDS = 8.0
#: V8 heap of the render tab (MiB).
JS_HEAP_MIB = 1024
#: Largest image: width x height x scale^2 (16 megapixels, e.g. 4000 x 4000 at scale 1).
MAX_PIXELS = 16_000_000
#: Largest figure: points in all its traces.
MAX_POINTS = 200_000


#: The export browser's niceness (``nice -n``; 0: as the calling process).
BROWSER_NICE = 10
#: A flag Chromium ignores, by which this process finds its export browsers at exit.
MARKER_FLAG = "--etc-consensus-export-browser"


def offline_flags() -> list[str]:
    """The Chromium flags that take the export browser off the network, and cap its heap."""
    return [MARKER_FLAG, "--proxy-server=127.0.0.1:9", "--proxy-bypass-list=<-loopback>",
            "--host-resolver-rules=MAP * ~NOTFOUND , EXCLUDE localhost",
            "--disable-background-networking", "--no-pings", "--dns-prefetch-disable",
            f"--js-flags=--max-old-space-size={JS_HEAP_MIB}"]


def _browser_cls(profiles: list):
    from choreographer.browsers.chromium import Chromium

    class OfflineChromium(Chromium):
        """choreographer's Chromium, launched with :func:`offline_flags`; its profile
        directory is removed by :func:`remove_profiles`, once the browser is dead."""

        def get_cli(self):
            cli = list(super().get_cli()) + offline_flags()
            # at a lower CPU priority (its helpers inherit it): on a shared server the
            # export renders in the time the web workers leave, not in theirs
            nice = shutil.which("nice")
            return [nice, "-n", str(BROWSER_NICE), *cli] if nice and BROWSER_NICE else cli

        def pre_open(self):
            super().pre_open()
            # tempfile's own finalizer removed the profile at interpreter exit while the
            # killed browser's helpers could still write to it, and printed a traceback
            # ("Directory not empty") after a correct `etc-consensus figure`
            tmp = getattr(self.tmp_dir, "temp_dir", None)
            finalizer = getattr(tmp, "_finalizer", None)
            if finalizer is not None and finalizer.detach() is not None:
                profiles.append((os.getpid(), str(self.tmp_dir.path)))

    return OfflineChromium


def _points(fig) -> int:
    """Points in all traces of ``fig`` (the longest coordinate array of each)."""
    total = 0
    for trace in getattr(fig, "data", ()) or ():
        sizes = [0]
        for key in ("x", "y", "z", "values"):
            v = getattr(trace, key, None) if key in trace else None
            if v is not None and not isinstance(v, str) and hasattr(v, "__len__"):
                sizes.append(len(v))
        total += max(sizes)
    return total


def check_export_size(fig, width: int, height: int, scale: float) -> None:
    """Refuse a static export beyond :data:`MAX_PIXELS` or :data:`MAX_POINTS`.

    Raises
    ------
    LimitExceededError
        Naming the size and the cap.
    """
    pixels = float(width) * float(height) * float(scale) ** 2
    if pixels > MAX_PIXELS:
        raise LimitExceededError(f"export: {width} x {height} at scale {scale:g} is "
                                 f"{pixels / 1e6:.1f} megapixels, beyond the cap of "
                                 f"{MAX_PIXELS / 1e6:g}; use a smaller size or scale")
    n = _points(fig)
    if n > MAX_POINTS:
        raise LimitExceededError(f"export: the figure has {n:,} points, beyond the export's cap "
                                 f"of {MAX_POINTS:,}")


class Renderer:
    """The process's export browser (see the module docstring)."""

    def __init__(self):
        self._lock = threading.Lock()
        self._pid = None
        self._exit_hook = False
        #: (pid, path) of the export browsers' profile directories (see remove_profiles)
        self._profiles = []

    def _ensure_started(self):
        import kaleido

        server = kaleido._global_server          # the singleton start_sync_server opens
        if self._pid != os.getpid():
            if self._pid is not None:           # a forked child: the parent's thread is not here
                server._initialized = False
            self._pid = os.getpid()
        if not server.is_running():
            _mute_browser_failures()
            kaleido.start_sync_server(n=1, timeout=RENDER_SECONDS, mathjax=False,
                                      browser_cls=_browser_cls(self._profiles),
                                      silence_warnings=True)
            _stop_before_exit(self)

    def stop(self) -> None:
        """Kill this process's export browser and forget kaleido's server; never waits.

        kaleido's own ``stop_sync_server`` joins its server thread, and that join never
        returned once the browser was gone or half-alive (a finished dash server's
        browser, or a render past its time limit). The browser is killed instead
        (:func:`kill_export_browsers`), and the server is marked closed: its thread is a
        daemon, left idle, and the next export starts a fresh one.
        """
        kill_export_browsers()
        _abandon_server()
        remove_profiles(self._profiles)

    def render(self, fig, opts: dict) -> bytes:
        """``fig`` as bytes in ``opts["format"]``, one export at a time.

        Raises
        ------
        LimitExceededError
            When another export holds the browser for :data:`QUEUE_SECONDS`,
            or this one takes longer than :data:`RENDER_SECONDS`.
        """
        import kaleido

        if not self._lock.acquire(timeout=QUEUE_SECONDS):
            raise LimitExceededError(f"export: the renderer is busy with other exports "
                                     f"(waited {QUEUE_SECONDS:g} s); try again in a moment")
        try:
            self._ensure_started()
            try:
                return _bounded_call(kaleido.calc_fig_sync, fig, opts)
            except (TimeoutError, _async_timeout()) as exc:
                self.stop()                          # kill a render that may go on in the tab
                raise LimitExceededError(f"export: rendering took longer than the limit of "
                                         f"{RENDER_SECONDS:g} s") from exc
            except Exception:
                self.stop()                          # a broken browser is replaced next time
                raise
        finally:
            self._lock.release()


def _mute_browser_failures() -> None:
    """Don't print choreographer's ``BrowserFailedError`` when it ends kaleido's server
    thread: :func:`_bounded_call` reports it as :class:`BrowserStartError` (one line in
    the CLI, a message in the dashboard). Every other thread exception is printed.

    choreographer's and kaleido's loggers are set to ERROR, unless the caller set a level
    for them: their warnings ("Wait expired, Browser is being closed by watchdog.") told
    of a browser this module killed or reports on itself, and reached the CLI's stderr.
    """
    import logging

    for name in ("choreographer", "kaleido"):
        log = logging.getLogger(name)
        if log.level == logging.NOTSET:
            log.setLevel(logging.ERROR)
    previous = threading.excepthook
    if getattr(previous, "_etc_consensus", False):
        return

    def hook(args):
        if type(args.exc_value).__name__ == "BrowserFailedError":
            return
        previous(args)

    hook._etc_consensus = True
    threading.excepthook = hook


class BrowserStartError(RuntimeError):
    """The export browser's server thread ended: Chromium closed right after starting."""


def _bounded_call(fn, fig, opts):
    """``fn(fig, opts=opts)`` in a helper thread, waited for at most
    :data:`START_SECONDS` + :data:`RENDER_SECONDS`.

    kaleido bounds a render by its own ``timeout``, but when Chromium closes right after
    starting (seen with a temporary folder whose path is too long for Chromium's
    singleton socket) kaleido's server thread ends and ``calc_fig_sync`` waits for it
    forever: the CLI hung, and the dashboard's export held the renderer's lock for good.
    The helper thread is left blocked on the dead server's queue (a daemon, one per such
    failure); the caller stops the renderer, and the next export starts a new browser.
    """
    import kaleido

    out = {}

    def call():
        try:
            out["value"] = fn(fig, opts=opts)
        except BaseException as exc:  # noqa: BLE001 -- handed to the caller
            out["error"] = exc

    worker = threading.Thread(target=call, daemon=True, name="etc-consensus-export")
    worker.start()
    server_thread = getattr(kaleido._global_server, "_thread", None)
    end = time.monotonic() + START_SECONDS + RENDER_SECONDS
    while worker.is_alive() and time.monotonic() < end:
        worker.join(0.1)
        if worker.is_alive() and server_thread is not None and not server_thread.is_alive():
            raise BrowserStartError(f"the export browser closed right after starting (is "
                                    f"TMPDIR={os.environ.get('TMPDIR', '/tmp')!r} short enough "
                                    f"for Chromium's socket path?)")
    if worker.is_alive():
        raise TimeoutError("render")
    if "error" in out:
        raise out["error"]
    return out["value"]


def _children(pid: int) -> set[int]:
    kids = set()
    try:
        tasks = os.listdir(f"/proc/{pid}/task")
    except OSError:
        return kids
    for task in tasks:
        try:
            with open(f"/proc/{pid}/task/{task}/children") as fh:
                kids.update(int(p) for p in fh.read().split())
        except OSError:
            pass
    return kids


def _alive(pid: int) -> bool:
    """``pid`` exists and is not a zombie (a zombie writes no more files)."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except (OSError, IndexError):
        return False


def kill_export_browsers(wait: float = 2.0) -> int:
    """SIGKILL this process's export browsers (children carrying :data:`MARKER_FLAG`)
    and all their descendants (Chromium's zygotes, renderers and GPU process), and wait
    up to ``wait`` seconds until they are gone.

    Returns how many browsers were killed. Linux only (it reads ``/proc``); elsewhere 0.
    """
    import signal
    import time

    browsers = []
    for pid in _children(os.getpid()):
        try:
            with open(f"/proc/{pid}/cmdline", "rb") as fh:
                if MARKER_FLAG.encode() in fh.read():
                    browsers.append(pid)
        except OSError:
            pass
    tree, todo = set(), list(browsers)
    while todo:                          # the whole tree first: orphans are hard to find
        pid = todo.pop()
        if pid not in tree:
            tree.add(pid)
            todo.extend(_children(pid))
    for pid in tree:
        try:
            os.kill(pid, signal.SIGKILL)
        except OSError:
            pass
    end = time.monotonic() + wait
    while any(_alive(p) for p in tree) and time.monotonic() < end:
        time.sleep(0.01)
    return len(browsers)


def remove_profiles(profiles: list, tries: int = 10) -> None:
    """Remove the profile directories in ``profiles`` that this process's export
    browsers used (:class:`Renderer`; call after :func:`kill_export_browsers`).

    Entries of other processes (a forked child inherits the list) are left alone; a
    directory that can't be removed is left in the temporary folder, without an error.
    """
    import shutil
    import time

    me = os.getpid()
    for entry in list(profiles):
        pid, path = entry
        if pid != me:
            continue
        dirs = [path]
        try:     # Chromium's singleton socket lives in a directory of its own, which a
            # killed browser leaves in the temporary folder: one per export browser
            sock = os.path.dirname(os.readlink(os.path.join(path, "SingletonSocket")))
            if os.path.basename(sock).startswith("org.chromium.Chromium."):
                dirs.append(sock)
        except OSError:
            pass
        for d in dirs:
            for _ in range(tries):
                shutil.rmtree(d, ignore_errors=True)
                if not os.path.exists(d):
                    break
                time.sleep(0.05)
        profiles.remove(entry)


def _abandon_server() -> None:
    """Mark kaleido's sync server closed without joining its thread (see Renderer.stop)."""
    import kaleido

    server = kaleido._global_server
    if server.is_running():
        try:
            server._task_queue.put(None)      # the old loop may finish by itself
        except AttributeError:
            pass
        server._initialized = False


def _kill_and_abandon(r: "Renderer") -> None:
    kill_export_browsers()
    _abandon_server()
    remove_profiles(r._profiles)


def _stop_before_exit(r: "Renderer") -> None:
    """Kill the export browser when the interpreter exits, *before* it joins its threads.

    choreographer waits for the browser process in a worker thread that Python joins at
    exit, and kaleido's own close waits the same way; when Chromium does not exit by
    itself the process hung after its last test (found with two dash servers' exports in
    one pytest run). ``atexit`` runs too late (after the join), so this uses the hook
    ``concurrent.futures`` uses for the same reason, and kills rather than closes.
    """
    import functools
    import threading

    hook = getattr(threading, "_register_atexit", None)
    if hook is not None and not r._exit_hook:
        try:
            hook(functools.partial(_kill_and_abandon, r))   # kaleido's atexit close then finds nothing open
            r._exit_hook = True
        except RuntimeError:          # already shutting down
            pass


def _async_timeout():
    import asyncio

    return asyncio.TimeoutError


_RENDERER = Renderer()


def renderer() -> Renderer:
    """This process's :class:`Renderer`."""
    return _RENDERER
