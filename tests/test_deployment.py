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

def test_base_is_slim_python_311():
    assert re.fullmatch(r"python:3\.11(\.\d+)?-slim(-\w+)?", _one("FROM"))


def test_dockerfile_installs_exactly_what_ci_installs():
    ins = _instructions()
    runs = [arg for name, arg in ins if name == "RUN"]
    assert any(re.search(r"(^|&&\s*)bash \.ci/install(\s|$)", r) for r in runs), runs
    # nothing is installed any other way, so the two cannot diverge
    for r in runs:
        assert not re.search(r"\b(pip|pip3)\b.*\binstall\b|apt-get\s+install|apt\s+install", r), r
    # the whole repository is copied before the install runs
    names = [name for name, _ in ins]
    copy_at = next(i for i, (n, a) in enumerate(ins) if n == "COPY" and a.split()[0] == ".")
    install_at = next(i for i, (n, a) in enumerate(ins) if n == "RUN" and ".ci/install" in a)
    assert copy_at < install_at
    # installed as root: before any USER switch
    assert "USER" in names and install_at < names.index("USER")


def test_ci_run_uses_the_same_install_script():
    run = (ROOT / ".ci" / "run").read_text()
    assert re.search(r"^bash \.ci/install$", run, re.M)
    install = (ROOT / ".ci" / "install").read_text()
    assert re.search(r"apt-get install .*\bchromium\b.*\bchromium-driver\b", install)   # static export
    assert re.search(r"pip install .*-e '\.\[test\]'", install)                         # from the repo


def test_runs_as_a_non_root_user():
    users = [arg for name, arg in _instructions() if name == "USER"]
    assert users and users[-1].split(":")[0] not in ("root", "0")
    user = users[-1].split(":")[0]
    assert any(name == "RUN" and "useradd" in arg and user in arg for name, arg in _instructions())


def test_cmd_is_gunicorn_on_all_interfaces_serving_the_wsgi_app():
    cmd = _exec_form(_one("CMD"))
    assert cmd[0] == "gunicorn" and cmd[-1] == "app.wsgi:server"
    assert cmd[cmd.index("--bind") + 1] == "0.0.0.0:8050"
    assert "8050" in _one("EXPOSE").split()


def test_cmd_flags_are_the_ones_the_load_test_measured():
    sys.path.insert(0, str(ROOT / "tests" / "load"))
    try:
        import dashload
    finally:
        sys.path.remove(str(ROOT / "tests" / "load"))
    cmd = _exec_form(_one("CMD"))
    load = dashload.gunicorn_command(port=1, workers=int(cmd[cmd.index("--workers") + 1]))
    load = load[load.index("gunicorn") + 1:]

    def flags(argv):
        argv = list(argv)
        i = argv.index("--bind")
        del argv[i:i + 2]
        return argv

    assert flags(cmd[1:]) == flags(load)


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
    needed = [".ci/install", "pyproject.toml", "README.md", "consensus/__init__.py",
              "app/wsgi.py", "assets/style.css"]
    for path in needed:
        assert (ROOT / path).exists(), path
        for pat in patterns:
            pat = pat.lstrip("/").replace("**/", "")
            hit = fnmatch.fnmatch(path, pat) or any(fnmatch.fnmatch(part, pat)
                                                    for part in Path(path).parts[:1])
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
    from app.server import MAX_REQUEST_BYTES, MAX_UPLOAD_BYTES
    from consensus.readwrite.io import MAX_FILE_BYTES

    assert MAX_UPLOAD_BYTES == MAX_FILE_BYTES == 5 * 2**20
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
