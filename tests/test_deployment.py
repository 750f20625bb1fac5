"""Deployment: the Dockerfile cannot rot unseen, and the served app's safe defaults.

No Docker engine is needed: the Dockerfile is parsed and checked against
what CI really runs (.ci/run -> .ci/install) and against the app (health
route, WSGI entry point, the gunicorn flags the load test measured).
"""

from __future__ import annotations

import ast
import fnmatch
import inspect
import json
import re
import shlex
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCKERFILE = ROOT / "Dockerfile"


def _instructions(path=DOCKERFILE):
    """[(INSTRUCTION, argument text)] with line continuations joined, comments dropped."""
    out, buf = [], ""
    for line in path.read_text().splitlines():
        s = line.strip()
        if not buf and (not s or s.startswith("#")):
            continue
        if s.endswith("\\"):
            buf += s[:-1] + " "
            continue
        buf += s
        word, _, rest = buf.partition(" ")
        out.append((word.upper(), rest.strip()))
        buf = ""
    return out


def _one(name):
    found = [arg for ins, arg in _instructions() if ins == name]
    assert len(found) == 1, f"expected one {name}, got {found}"
    return found[0]


def _exec_form(arg):
    """A JSON exec-form argument, or the shell form split like a shell would."""
    return json.loads(arg) if arg.startswith("[") else shlex.split(arg)


# ---------------------------------------------------------------- Dockerfile vs CI

def _stages():
    """{stage name: [(INSTRUCTION, argument)]} in order; each stage's FROM is its first entry."""
    stages, current = {}, None
    for name, arg in _instructions():
        if name == "FROM":
            words = arg.split()
            current = words[2] if len(words) == 3 and words[1].upper() == "AS" else f"stage{len(stages)}"
            stages[current] = []
        stages[current].append((name, arg))
    return stages


def _final():
    return list(_stages().values())[-1]


def _installs(stage):
    """The ``bash .ci/install STEP`` steps of a stage's RUNs, in order."""
    steps = []
    for name, arg in stage:
        if name == "RUN":
            steps += re.findall(r"(?:^|&&\s*)bash (?:/src/)?\.ci/install (\w+)", arg)
    return steps


def test_base_is_slim_python_311_and_the_other_stages_build_on_it():
    stages = _stages()
    first, *rest = stages.values()
    assert re.fullmatch(r"python:3\.11(\.\d+)?-slim(-\w+)? AS \w+", first[0][1])
    names = list(stages)
    for i, stage in enumerate(rest, 1):
        base = stage[0][1].split()[0]
        assert base in names[:i], f"stage {names[i]} builds on {base}, not on an earlier stage"


def test_dockerfile_installs_only_through_the_ci_script():
    for name, arg in _instructions():
        if name == "RUN":
            # nothing is installed any other way, so the image and CI cannot diverge
            assert not re.search(r"\b(pip|pip3)\b.*\binstall\b|apt-get\s+install|apt\s+install", arg), arg
    stages = _stages()
    assert _installs(stages["deps"]) == ["runtime"]
    assert _installs(stages["test"]) == ["test"]              # exactly what CI runs (.ci/run)
    assert _installs(_final()) == ["package"]
    assert list(stages)[-1] == "runtime" and "wheel" in _installs(stages["wheel"])
    # installed as root: before any USER switch of the stage
    for name, stage in stages.items():
        users = [i for i, (n, _) in enumerate(stage) if n == "USER"]
        runs = [i for i, (n, a) in enumerate(stage) if n == "RUN" and ".ci/install" in a]
        assert not users or not runs or max(runs) < min(users), name


def test_dependency_layer_comes_before_the_source():
    """A source edit must not rebuild the dependencies: before `.ci/install runtime` the deps
    stage copies only the install script and what decides the versions."""
    deps = _stages()["deps"]
    at = next(i for i, (n, a) in enumerate(deps) if n == "RUN" and "install runtime" in a)
    copied = [a.split()[:-1] for n, a in deps[:at] if n == "COPY"]
    assert sorted(sum(copied, [])) == [".ci/install", "constraints.txt", "pyproject.toml"]
    assert not [a for n, a in deps if n == "COPY" and a.split()[0] == "."]
    # the runtime stage has the wheel and the gunicorn settings, not the source
    final = _final()
    assert not [a for n, a in final if n == "COPY" and a.split()[0] == "."]
    assert any(n == "COPY" and a.startswith("--from=wheel ") for n, a in final)


def test_the_runtime_install_reads_nothing_but_pyproject_and_the_lock():
    install = (ROOT / ".ci" / "install").read_text()
    runtime = install[install.index("    runtime)"):install.index(";;", install.index("    runtime)"))]
    assert "runtime_dependencies" in runtime and "chromium" in runtime and "driver" not in runtime
    body = install[install.index("runtime_dependencies() {"):]
    body = body[:body.index("\n}\n")]
    assert "pyproject.toml" in body and '"${PIP[@]}" -r' in body
    assert re.search(r"PIP=\(python -m pip install .*-c constraints\.txt\)", install)


def test_ci_run_uses_the_same_install_script():
    run = (ROOT / ".ci" / "run").read_text()
    assert re.search(r"^bash \.ci/install test$", run, re.M)
    install = (ROOT / ".ci" / "install").read_text()
    assert re.search(r"apt_install chromium chromium-driver", install)     # static export + browser tests
    assert re.search(r"\"\$\{PIP\[@\]\}\" -e '\.\[test\]'", install)         # from the repo, at the lock


def test_runs_as_a_non_root_user():
    final = _final()
    users = [arg for name, arg in final if name == "USER"]
    assert users and users[-1].split(":")[0] not in ("root", "0")
    user = users[-1].split(":")[0]
    assert any(name == "RUN" and "useradd" in arg and user in arg for name, arg in _instructions())


def _final_cmd():
    (cmd,) = [_exec_form(a) for n, a in _final() if n == "CMD"]
    return cmd


def _config(**env):
    """gunicorn.conf.py's settings as gunicorn reads them, with only ``env`` set."""
    import os
    import runpy
    from unittest import mock

    clean = {k: v for k, v in os.environ.items() if k not in ("WEB_CONCURRENCY", "GUNICORN_CMD_ARGS")}
    with mock.patch.dict(os.environ, {**clean, **env}, clear=True):
        return runpy.run_path(str(ROOT / "gunicorn.conf.py"))


def test_cmd_is_gunicorn_on_all_interfaces_serving_the_wsgi_app_and_pins_nothing():
    cmd = _final_cmd()
    assert cmd == ["gunicorn", "--config", "/app/gunicorn.conf.py", "app.wsgi:server"]
    assert any(n == "COPY" and a.split() == ["gunicorn.conf.py", "/app/gunicorn.conf.py"] for n, a in _final())
    assert _config()["bind"] == ["0.0.0.0:8050"]
    assert "8050" in _one("EXPOSE").split()


def test_config_defaults_are_the_flags_the_load_test_measured():
    sys.path.insert(0, str(ROOT / "tests" / "load"))
    try:
        import dashload
    finally:
        sys.path.remove(str(ROOT / "tests" / "load"))
    conf = _config()
    load = dashload.gunicorn_command(port=1, workers=conf["workers"])
    load = load[load.index("gunicorn") + 1:]
    flags = dict(zip(load[::1], load[1:] + [None]))
    assert flags["--workers"] == str(conf["workers"]) == "4"
    assert flags["--threads"] == str(conf["threads"]) and flags["--timeout"] == str(conf["timeout"])
    assert "--preload" in load and conf["preload_app"] is True
    assert flags["--log-level"] == conf["loglevel"]
    assert flags["--max-requests"] == str(conf["max_requests"]) == "2000"
    assert flags["--max-requests-jitter"] == str(conf["max_requests_jitter"])
    assert conf["graceful_timeout"] < 5                       # a stop within docker stop's 5 s aim


def test_config_follows_the_environment():
    assert _config(WEB_CONCURRENCY="2")["workers"] == 2
    assert _config(WEB_CONCURRENCY=" 7 ")["workers"] == 7


@pytest.mark.parametrize("bad", ["0", "65", "-1", "1.5"])
def test_config_refuses_a_bad_worker_count_in_one_line(bad, capsys):
    with pytest.raises(SystemExit) as exc:
        _config(WEB_CONCURRENCY=bad)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "WEB_CONCURRENCY must be a whole number from 1 to 64" in err


def test_healthcheck_polls_the_route_the_app_serves():
    from app.server import HEALTH_PATH

    hc = _one("HEALTHCHECK")
    url = re.search(r"https?://[^'\" ]+", hc).group(0)
    assert url == f"http://127.0.0.1:8050{HEALTH_PATH}"
    app = _app()
    assert HEALTH_PATH in {r.rule for r in app.server.url_map.iter_rules()}
    # the probe itself is valid Python run by the image's interpreter
    cmd = _exec_form(hc[hc.index("CMD") + 3:].strip())
    assert cmd[:2] == ["python", "-c"]
    ast.parse(cmd[2])


def test_wsgi_entry_point_is_a_flask_app():
    import flask

    import app.wsgi

    assert isinstance(app.wsgi.server, flask.Flask)


def test_dockerignore_keeps_what_the_build_needs():
    patterns = [p.strip() for p in (ROOT / ".dockerignore").read_text().splitlines()
                if p.strip() and not p.startswith("#")]
    assert ".git" in patterns
    needed = [".ci/install", ".ci/lock", "pyproject.toml", "setup.py", "MANIFEST.in", "README.md",
              "constraints.txt", "gunicorn.conf.py", "consensus/__init__.py", "app/wsgi.py",
              "assets/style.css", "docs/REPRODUCTION.md", "tests/test_deployment.py",
              "tests/load/dashload.py", "Dockerfile", ".dockerignore"]
    for path in needed:
        assert (ROOT / path).exists(), path
        for pat in patterns:
            pat = pat.lstrip("/").replace("**/", "")
            hit = fnmatch.fnmatch(path, pat) or any(fnmatch.fnmatch(part, pat)
                                                    for part in Path(path).parts[:1]) \
                or path.startswith(pat.rstrip("/") + "/")
            assert not hit, f".dockerignore pattern {pat!r} would drop {path}"


# ---------------------------------------------------------------- safe defaults, via Flask's test client

def _app():
    from app import create_app

    return create_app()


@pytest.fixture(scope="module")
def client():
    return _app().server.test_client()


def test_health_endpoint(client):
    r = client.get("/health")
    assert r.status_code == 200 and r.get_json() == {"status": "ok"}
    assert r.mimetype == "application/json"


@pytest.mark.parametrize("path", ["/", "/health", "/_dash-layout", "/_dash-dependencies",
                                  "/assets/style.css", "/no-such-page-xyz"])
def test_security_headers_on_every_response(client, path):
    r = client.get(path)
    assert r.status_code in (200, 404)
    assert r.headers["X-Content-Type-Options"] == "nosniff"
    assert r.headers["X-Frame-Options"] == "DENY"
    csp = dict(d.strip().split(" ", 1) for d in r.headers["Content-Security-Policy"].split(";"))
    assert csp["frame-ancestors"] == "'none'"
    assert csp["default-src"] == "'self'" and csp["object-src"] == "'none'"
    scripts = csp["script-src"].split()
    assert "'unsafe-eval'" not in scripts and "'unsafe-inline'" not in scripts
    assert all(s == "'self'" or s.startswith("'sha256-") for s in scripts)


def test_csp_hashes_the_inline_scripts_the_page_really_has(client):
    import base64
    import hashlib

    html = client.get("/").get_data(as_text=True)
    csp = client.get("/").headers["Content-Security-Policy"]
    inline = re.findall(r"<script(?![^>]*\bsrc=)(?![^>]*application/json)[^>]*>(.*?)</script>",
                        re.sub(r"<!--.*?-->", "", html, flags=re.S), re.S)
    assert inline, "expected Dash's inline renderer bootstrap"
    for body in inline:
        digest = base64.b64encode(hashlib.sha256(body.encode()).digest()).decode()
        assert f"'sha256-{digest}'" in csp


def test_request_size_cap(client):
    from app import ids
    from app.limits.caps import MAX_UPLOAD_BYTES as CAP
    from app.server import MAX_REQUEST_BYTES, MAX_UPLOAD_BYTES

    # the dashboard's own cap (issue 20: the package's readers have none)
    assert MAX_UPLOAD_BYTES == CAP == 5 * 2**20
    assert client.application.config["MAX_CONTENT_LENGTH"] == MAX_REQUEST_BYTES
    head = (b'{"output":"..graph-store.data@x...' + ids.UPLOAD_MSG.encode()
            + b'.children..","inputs":[{"id":"upload","property":"contents","value":"')
    big = head + b"x" * (MAX_REQUEST_BYTES + 1)
    # the upload's request (it names its outputs first): the answer is the message beside it
    r = client.post("/_dash-update-component", data=big, content_type="application/json")
    assert r.status_code == 200
    msg = r.get_json()["response"][ids.UPLOAD_MSG]["children"]["props"]
    assert "5 MB" in msg["children"] and "msg-error" in msg["className"]
    assert set(r.get_json()["response"]) == {ids.UPLOAD_MSG}      # the graph store is untouched
    # any other callback that large (a big store posted back): a plain 413, not a false
    # "upload larger than 5 MB" message (issue 11.1)
    other = b'{"output":"..fig-traj.figure...sim-msg.children..","inputs":[' + b" " * (MAX_REQUEST_BYTES + 1)
    r = client.post("/_dash-update-component", data=other, content_type="application/json")
    assert r.status_code == 413 and b"upload" not in r.data
    from app.server import _too_large_response

    with client.application.test_request_context("/elsewhere", method="POST"):
        assert _too_large_response().status_code == 413


def test_safe_defaults_debug_off_and_loopback():
    from app.entry import build_parser
    from app.server import run

    params = inspect.signature(run).parameters
    assert params["host"].default == "127.0.0.1" and params["debug"].default is False
    args = build_parser().parse_args(["serve"])
    assert args.host == "127.0.0.1" and not args.debug
    assert "debug=True" not in (ROOT / "app" / "wsgi.py").read_text()


def test_no_eval_exec_pickle_or_unsafe_yaml_anywhere():
    """User data is never executed: no eval/exec/pickle/marshal/shelve/yaml in the code."""
    banned_calls = {"eval", "exec", "compile", "__import__"}
    banned_modules = {"pickle", "cPickle", "dill", "marshal", "shelve", "yaml", "joblib"}
    bad = []
    for folder in ("consensus", "app"):
        for path in (ROOT / folder).rglob("*.py"):
            tree = ast.parse(path.read_text(), str(path))
            for node in ast.walk(tree):
                if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) \
                        and node.func.id in banned_calls:
                    bad.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.func.id}()")
                if isinstance(node, (ast.Import, ast.ImportFrom)):
                    names = [a.name for a in node.names] if isinstance(node, ast.Import) \
                        else [node.module or ""]
                    bad += [f"{path.relative_to(ROOT)}:{node.lineno} import {n}" for n in names
                            if n.split(".")[0] in banned_modules]
                if isinstance(node, ast.Attribute) and node.attr in ("read_pickle", "literal_eval"):
                    bad.append(f"{path.relative_to(ROOT)}:{node.lineno} .{node.attr}")
    assert bad == []


# ---------------------------------------------------------------- the lock (constraints.txt)

def _lock_tool():
    import importlib.machinery
    import importlib.util

    loader = importlib.machinery.SourceFileLoader("ci_lock", str(ROOT / ".ci" / "lock"))
    spec = importlib.util.spec_from_loader("ci_lock", loader)
    module = importlib.util.module_from_spec(spec)
    loader.exec_module(module)
    return module


def test_the_lock_says_how_to_regenerate_it():
    head = (ROOT / "constraints.txt").read_text().split("\n\n")[0]
    assert "/tmp/lock-env/bin/pip install -e '.[test]' && /tmp/lock-env/bin/python .ci/lock" in head
    assert ".ci/lock" in (ROOT / "README.md").read_text()


def test_every_declared_requirement_is_locked_within_its_range():
    lock = _lock_tool()
    pins = lock.read_lock((ROOT / "constraints.txt").read_text())
    assert all(re.fullmatch(r"[\w.!+]+", v) for v in pins.values())    # exact versions only
    for req in lock.declared():
        if req.marker is not None and not req.marker.evaluate({"extra": ""}):
            continue
        name = lock.canonicalize_name(req.name)
        assert name in pins, f"{req.name} is declared but not locked (run .ci/lock)"
        assert req.specifier.contains(pins[name], prereleases=True), (str(req), pins[name])


def test_the_installed_environment_is_the_lock():
    """CI and the image install with -c constraints.txt: what runs is what is locked."""
    lock = _lock_tool()
    installed = lock.closure()
    locked = lock.read_lock((ROOT / "constraints.txt").read_text())
    diff = {n: (locked.get(n), installed.get(n)) for n in set(locked) | set(installed)
            if locked.get(n) != installed.get(n)}
    assert not diff, f"(locked, installed) differ: {diff}; bash .ci/install test, or regenerate the lock"


# ---------------------------------------------------------------- the image's command, run outside Docker

def _free_port():
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _start_image_command(workers_env: str, extra_args: str = ""):
    """The final stage's CMD with the checkout's gunicorn.conf.py, on a loopback port;
    (process, base URL, worker pids) once /health answers and the workers are up."""
    import os
    import subprocess
    import time
    import urllib.request

    cmd = [str(ROOT / "gunicorn.conf.py") if a == "/app/gunicorn.conf.py" else a for a in _final_cmd()]
    port = _free_port()
    env = {**os.environ, "WEB_CONCURRENCY": workers_env, "PYTHONUNBUFFERED": "1",
           "GUNICORN_CMD_ARGS": f"--bind 127.0.0.1:{port} {extra_args}".strip()}
    proc = subprocess.Popen([sys.executable, "-m", *cmd], cwd=ROOT, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    base, end = f"http://127.0.0.1:{port}", time.monotonic() + 90
    while time.monotonic() < end:
        if proc.poll() is not None:
            raise AssertionError(proc.stdout.read().decode(errors="replace"))
        try:
            with urllib.request.urlopen(base + "/health", timeout=2) as r:
                if r.status == 200:
                    break
        except OSError:
            pass
        time.sleep(0.2)
    else:
        proc.kill()
        raise AssertionError("gunicorn did not answer /health in 90 s")
    # the master forks its workers one after the other: the count once it holds for 1 s
    seen, since = _children(proc.pid), time.monotonic()
    while time.monotonic() - since < 1.0 and time.monotonic() < end:
        time.sleep(0.1)
        now = _children(proc.pid)
        if now != seen:
            seen, since = now, time.monotonic()
    return proc, base, seen


def _children(pid):
    try:
        return [int(p) for p in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]
    except OSError:
        return []


def _stop(proc, timeout=30):
    import signal
    import subprocess
    import time

    t0 = time.monotonic()
    proc.send_signal(signal.SIGTERM)
    try:
        proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
    out = proc.stdout.read().decode(errors="replace")
    proc.stdout.close()
    return time.monotonic() - t0, out


@pytest.mark.slow
def test_web_concurrency_sets_the_number_of_workers_and_a_stop_takes_under_5_s():
    import time
    import urllib.request

    import psutil

    proc, base, workers = _start_image_command("2")
    try:
        assert len(workers) == 2, workers
        # each worker answers a page load: its fork server (and resource tracker) start
        end = time.monotonic() + 30
        while time.monotonic() < end and not all(_children(w) for w in workers):
            urllib.request.urlopen(base + "/", timeout=30).read()
            time.sleep(0.3)
        family = [psutil.Process(p) for w in workers for p in [w, *_children(w)]]
        family += [c for w in workers for c in psutil.Process(w).children(recursive=True)]
        assert len(family) > len(workers), "no worker started its fork server"
    finally:
        took, log = _stop(proc)
    print(f"SIGTERM to exit: {took:.2f} s")
    assert proc.returncode == 0, log
    assert took < 5.0, f"SIGTERM to exit took {took:.2f} s\n{log}"
    time.sleep(0.2)
    left = [p.pid for p in family if p.is_running() and p.status() != psutil.STATUS_ZOMBIE]
    assert not left, f"outlived the stop: {left}"
    assert "Traceback" not in log, log


@pytest.mark.slow
def test_gunicorn_cmd_args_win_over_web_concurrency():
    proc, _, workers = _start_image_command("2", "--workers 3")
    took, log = _stop(proc)
    assert len(workers) == 3, (workers, log)


@pytest.mark.slow
def test_a_stopping_worker_ends_its_export_browser():
    """What gunicorn.conf.py's worker_exit runs, in a process that has exported a PNG."""
    import subprocess

    code = (
        "import os, psutil, plotly.graph_objects as go\n"
        "from consensus.readwrite.export import figure_bytes\n"
        "from app.jobs.shutdown import end_children\n"
        "png = figure_bytes(go.Figure(go.Scatter(y=[1, 2])), 'png', width=200, height=150)\n"
        "kids = psutil.Process().children(recursive=True)\n"
        "assert png[:4] == b'\\x89PNG' and any('chrom' in k.name() for k in kids), kids\n"
        "profiles = {a.split('=', 1)[1] for k in kids for a in k.cmdline() if a.startswith('--user-data-dir=')}\n"
        "end_children()\n"
        "left = [k for k in kids if k.is_running() and k.status() != 'zombie']\n"
        "print(len(kids), len(left), len(profiles), sum(os.path.exists(p) for p in profiles))\n")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    started, left, profiles, kept = map(int, out.stdout.split())
    assert started >= 1 and left == 0
    assert profiles >= 1 and kept == 0            # Chromium's profile folder removed with it
