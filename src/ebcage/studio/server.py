"""The studio's web server: a Starlette app on uvicorn, bound to 127.0.0.1.

``GET /`` serves the page, ``/plotly.js`` the plotly.js the reports inline (from the plotly
package: no CDN, the page works offline), ``/static/...`` the page's script and style.  The
page talks over one WebSocket, ``/ws``, in JSON:

- ``{"type": "run", "id": N, "state": {...}}``: compute (see :mod:`ebcage.studio.compute`);
  the answers come back as messages with the same ``id``.  The computations run on one worker
  thread, so the event loop never waits for them; a newer ``run`` (from any page) makes an older
  one stale: it stops at its next stage and nothing more of it is sent.
- ``{"type": "save", "what": "scene" | "result" | "report" | "png", "path": P, "overwrite": bool,
  "data": base64 (png)}``: write what is on screen; an existing file is replaced only with
  ``overwrite``, an input of the scene never.  Answered by ``saved`` or ``save-error``.
- ``{"type": "load", "path": P, "as": "scene" | "part" | "gripper"}``: a scene or result file,
  or a part or gripper file; answered by ``loaded`` with the state to run, or ``load-error``.

A request the server cannot read gets ``{"type": "error", "message": ...}``; an unexpected
failure inside a computation gets ``{"type": "failure", ...}`` and the server goes on.

Examples
--------
>>> from starlette.testclient import TestClient
>>> with TestClient(create_app({"scene": "v-push"}), base_url="http://127.0.0.1") as client:
...     page = client.get("/").text
...     js = client.get("/plotly.js")
>>> '<script src="/plotly.js"></script>' in page, js.headers["content-type"].startswith("text/javascript")
(True, True)
"""

from __future__ import annotations

import asyncio
import base64
import binascii
import contextlib
import json
import os
import socket
import sys
import threading
import traceback
from concurrent.futures import ThreadPoolExecutor
from functools import lru_cache
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Sequence, Set
from urllib.parse import urlparse

from .._files import (
    check_input_file,
    check_output_path,
    exists,
    is_file,
    json_text,
    write_bytes_atomic,
    write_text_atomic,
)
from .._version import __version__
from ..errors import EbcageError, ParameterError
from ..importing._options import split_file_spec
from ..library import scenes
from ..report.html import data_json, plotly_js
from .compute import Engine
from .state import DEFAULT_OPTIONS, load_any_scene, specs_of

__all__ = ["create_app", "serve", "free_socket", "Worker"]

_HERE = Path(__file__).with_name("templates")
_REPORT_TEMPLATES = Path(__file__).resolve().parents[1] / "report" / "templates"
#: Files the page loads besides itself and plotly.js (the report's helpers are shared).
STATIC = {"studio.js": _HERE / "studio.js", "studio.css": _HERE / "studio.css",
          "common.js": _REPORT_TEMPLATES / "common.js", "report.css": _REPORT_TEMPLATES / "report.css"}
SAVE_SUFFIXES = {"scene": (".json",), "result": (".json",), "report": (".html", ".htm"), "png": (".png",)}


class Worker:
    """One thread running :meth:`Engine.run` for the newest request: a request submitted while
    another runs makes the older one stale (it stops at its next stage, its messages dropped).
    """

    def __init__(self, engine: Engine) -> None:
        self.engine = engine
        self._cond = threading.Condition()
        self._pending: Optional[Dict[str, Any]] = None
        self._generation = 0
        self._closed = False
        self._thread = threading.Thread(target=self._loop, name="ebcage-studio-worker", daemon=True)
        self._thread.start()

    def submit(self, state: Dict[str, Any], emit: Callable[[Dict[str, Any]], None]) -> None:
        """Run ``state`` next (the request waiting, if any, is dropped; the one running turns stale)."""
        with self._cond:
            self._generation += 1
            self._pending = {"state": state, "emit": emit, "generation": self._generation}
            self._cond.notify()

    def close(self) -> None:
        """Stop the thread once the request running, if any, has stopped."""
        with self._cond:
            self._closed = True
            self._cond.notify()

    def _loop(self) -> None:
        while True:
            with self._cond:
                while self._pending is None and not self._closed:
                    self._cond.wait()
                if self._closed:
                    return
                job, self._pending = self._pending, None
            if job is None:  # woken with nothing to do
                continue
            gen = job["generation"]
            stale = lambda: gen != self._generation  # noqa: E731

            def emit(msg: Dict[str, Any], job: Dict[str, Any] = job) -> None:
                if not stale():
                    job["emit"](msg)
            try:
                self.engine.run(job["state"], emit, stale)
            except Exception as e:  # never lose the worker: report, log, go on
                traceback.print_exc(file=sys.stderr)
                try:
                    emit({"type": "failure", "message": f"internal error ({type(e).__name__}: {e}); "
                          "please report it"})
                    emit({"type": "done", "complete": False})
                except Exception:  # noqa: BLE001 - the page is gone
                    pass


@lru_cache(maxsize=None)
def _static(name: str) -> str:
    return STATIC[name].read_text(encoding="utf-8")


def _page(initial: Dict[str, Any]) -> str:
    import jinja2
    from markupsafe import Markup

    from ..library.specs import gripper_names, part_names
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(str(_HERE)), autoescape=True,
                             undefined=jinja2.StrictUndefined)
    boot = {"initial": initial, "scenes": scenes.names(), "parts": part_names(), "grippers": gripper_names(),
            "version": __version__, "defaults": DEFAULT_OPTIONS}
    return env.get_template("studio.html.j2").render(version=__version__, boot=Markup(data_json(boot)))


def _inputs(state: Dict[str, Any]) -> List[str]:
    """The files a state reads (a save never writes over one of them)."""
    out = []
    for key in ("scene", "object", "gripper"):
        v = state.get(key)
        if isinstance(v, str) and v:
            ref = split_file_spec(v)
            path = ref[0] if ref else v
            if is_file(path):
                out.append(path)
    return out


def save(engine: Engine, msg: Dict[str, Any], root: Path) -> Dict[str, Any]:
    """Write what ``msg`` asks for (see the module docstring); the answer message."""
    what = msg.get("what")
    if what not in SAVE_SUFFIXES:
        raise ParameterError(f"save: what must be one of {', '.join(SAVE_SUFFIXES)}, got {what!r}")
    raw = msg.get("path")
    if not isinstance(raw, str) or not raw.strip():
        raise ParameterError("save: give a file name")
    path = Path(raw.strip()).expanduser()
    path = path if path.is_absolute() else root / path
    last = engine.last
    inputs = _inputs(last["state"].__dict__) if last else []
    target = check_output_path(path, f"save {what}", inputs=inputs, suffixes=SAVE_SUFFIXES[what])
    if target.exists() and msg.get("overwrite") is not True:
        raise ParameterError(f"save {what}: {str(path)!r} exists; tick 'overwrite' to replace it")
    if what == "png":
        try:
            data = base64.b64decode(str(msg.get("data", "")), validate=True)
        except (binascii.Error, ValueError):
            raise ParameterError("save png: the image data is not base64") from None
        if not data.startswith(b"\x89PNG"):
            raise ParameterError("save png: the image data is not a PNG")
        write_bytes_atomic(path, data)
        return {"type": "saved", "what": what, "path": str(path)}
    if last is None:
        raise ParameterError(f"save {what}: nothing computed yet")
    run = last["run"]
    if what == "scene":
        json_text(run.scene.to_dict(), path)
    elif what == "result":
        run.result.to_json(path)
    else:
        from ..report import run_html
        paths = {k[0]: e for k, e in list(run.escapes.items()) if e.found}  # a copy: the worker may add one
        write_text_atomic(path, run_html(run.result, escape_paths=paths))
    return {"type": "saved", "what": what, "path": str(path)}


def load(msg: Dict[str, Any], root: Path) -> Dict[str, Any]:
    """The state that loads ``msg["path"]`` as a scene/result, a part or a gripper."""
    raw, kind = msg.get("path"), msg.get("as", "scene")
    if not isinstance(raw, str) or not raw.strip():
        raise ParameterError("load: give a file name")
    if kind not in ("scene", "part", "gripper"):
        raise ParameterError(f"load: as must be scene, part or gripper, got {kind!r}")
    text = raw.strip()
    ref = split_file_spec(text)
    p = Path(ref[0] if ref else text).expanduser()
    if not p.is_absolute():
        p = root / p
    full = str(p) + (text[len(ref[0]):] if ref else "")
    if kind != "scene":
        check_input_file(p, f"{kind} file")
        return {"type": "loaded", "as": kind, "state": {"object" if kind == "part" else "gripper": full}}
    if text in scenes.names() and not exists(p):
        full = text
    scene = load_any_scene(full)
    state: Dict[str, Any] = {"scene": full, **specs_of(scene), "potential": None, "pose": None}
    doc = json.loads(Path(full).read_text(encoding="utf-8")) if is_file(full) else {}
    if isinstance(doc, dict) and "cages" in doc:  # a result: its run's options
        state["options"] = {k: doc[k] for k in ("samples", "seed", "slices", "threshold") if doc.get(k) is not None}
    return {"type": "loaded", "as": kind, "state": state}


class _Session:
    """One page's WebSocket: its requests are read here, and every answer (the worker thread's
    too) goes out through one queue, in order.
    """

    def __init__(self, websocket: Any, engine: Engine, worker: Worker, io: ThreadPoolExecutor, base: Path) -> None:
        self.websocket, self.engine, self.worker, self.io, self.base = websocket, engine, worker, io, base
        self.loop = asyncio.get_running_loop()
        self.queue: "asyncio.Queue[Dict[str, Any]]" = asyncio.Queue()
        self.closed = threading.Event()
        self.pending: "Set[asyncio.Task[None]]" = set()

    async def _sender(self) -> None:
        while True:
            await self.websocket.send_text(data_json(await self.queue.get()))

    def post(self, msg: Dict[str, Any]) -> None:  # from the worker thread
        if not self.closed.is_set():
            try:
                self.loop.call_soon_threadsafe(self.queue.put_nowait, msg)
            except RuntimeError:  # the loop has stopped
                pass

    async def _answer(self, fn: Callable[..., Dict[str, Any]], msg: Dict[str, Any], failed: str) -> None:
        try:
            out = await self.loop.run_in_executor(self.io, fn, msg)
        except EbcageError as e:
            out = {"type": failed, "message": str(e)}
        except Exception as e:  # noqa: BLE001 - the server must go on
            traceback.print_exc(file=sys.stderr)
            out = {"type": failed, "message": f"internal error ({type(e).__name__}: {e})"}
        out["what"] = msg.get("what", out.get("what"))
        self.queue.put_nowait(out)

    def _request(self, text: str) -> None:
        """Start what one message asks for: a run on the worker, a save or a load on the I/O thread."""
        try:
            msg = json.loads(text)
            if not isinstance(msg, dict):
                raise ValueError("not an object")
        except (ValueError, RecursionError) as e:
            self.queue.put_nowait({"type": "error", "message": f"not a JSON object: {e}"})
            return
        kind = msg.get("type")
        if kind == "run":
            rid = msg.get("id")
            state: Dict[str, Any] = msg["state"] if isinstance(msg.get("state"), dict) else {}

            def reply(m: Dict[str, Any], rid: Any = rid) -> None:
                self.post(dict(m, id=rid))
            self.worker.submit(state, reply)
        elif kind == "save":
            self.pending.add(asyncio.create_task(
                self._answer(lambda m: save(self.engine, m, self.base), msg, "save-error")))
        elif kind == "load":
            self.pending.add(asyncio.create_task(self._answer(lambda m: load(m, self.base), msg, "load-error")))
        else:
            self.queue.put_nowait({"type": "error", "message": f"unknown request type {kind!r}; "
                                   "expected run, save or load"})
        self.pending = {t for t in self.pending if not t.done()}

    async def run(self) -> None:
        """Read requests until the page goes away."""
        from starlette.websockets import WebSocketDisconnect

        send_task = asyncio.create_task(self._sender())
        try:
            while True:
                self._request(await self.websocket.receive_text())
        except WebSocketDisconnect:
            pass
        finally:
            self.closed.set()
            send_task.cancel()


def create_app(initial: Optional[Dict[str, Any]] = None, root: Optional[Path] = None,
               allowed_hosts: Sequence[str] = ("127.0.0.1", "localhost")) -> Any:
    """The studio's Starlette app; ``initial`` is the state the page starts with, ``root`` the
    folder relative save and load paths are taken from (default: the working directory),
    ``allowed_hosts`` the names a request may address the server by.
    """
    from starlette.applications import Starlette
    from starlette.middleware import Middleware
    from starlette.middleware.trustedhost import TrustedHostMiddleware
    from starlette.responses import HTMLResponse, Response
    from starlette.routing import Route, WebSocketRoute
    from starlette.websockets import WebSocket

    initial = dict(initial or {})
    base = Path(root or os.getcwd())
    engine = Engine()
    worker = Worker(engine)
    io = ThreadPoolExecutor(1, thread_name_prefix="ebcage-studio-io")

    async def page(request: Any) -> Any:
        return HTMLResponse(_page(initial))

    async def plotly(request: Any) -> Any:
        return Response(plotly_js(), media_type="text/javascript", headers={"Cache-Control": "max-age=3600"})

    async def static(request: Any) -> Any:
        name = request.path_params["name"]
        if name not in STATIC:
            return Response("not found", status_code=404, media_type="text/plain")
        kind = "text/css" if name.endswith(".css") else "text/javascript"
        return Response(_static(name), media_type=kind)

    async def ws(websocket: WebSocket) -> None:
        # a WebSocket is not bound by the same-origin policy: refuse one opened by another site's page
        origin = websocket.headers.get("origin")
        if origin is not None and urlparse(origin).netloc != websocket.headers.get("host"):
            await websocket.close(code=1008)
            return
        await websocket.accept()
        await _Session(websocket, engine, worker, io, base).run()

    @contextlib.asynccontextmanager
    async def lifespan(app: Any) -> Any:
        try:
            yield
        finally:
            worker.close()
            io.shutdown(wait=False)

    # only this machine's names: a page of another site rebound to 127.0.0.1 is refused (DNS rebinding)
    hosts = [Middleware(TrustedHostMiddleware, allowed_hosts=list(allowed_hosts))]
    app = Starlette(routes=[Route("/", page), Route("/plotly.js", plotly), Route("/static/{name}", static),
                            WebSocketRoute("/ws", ws)], middleware=hosts, lifespan=lifespan)
    app.state.engine, app.state.worker = engine, worker
    return app


#: How the port is named in messages: the API's ``port`` (the command line says ``--port``).
PORT = "port="


def free_socket(port: int = 0) -> socket.socket:
    """A listening TCP socket on 127.0.0.1 (``port`` 0: a free one the system picks)."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind(("127.0.0.1", port))
    except OSError as e:
        sock.close()
        raise ParameterError(f"{PORT}{port}: cannot listen on 127.0.0.1:{port} ({e.strerror})") from None
    sock.listen(64)
    return sock


def serve(initial: Optional[Dict[str, Any]] = None, port: int = 0, open_browser: bool = True,
          announce: Callable[[str], None] = print) -> None:
    """Run the studio until interrupted: listen on 127.0.0.1 (a free port unless ``port``),
    ``announce`` the address, open it in the browser unless told not to.
    """
    import uvicorn
    sock = free_socket(port)
    url = f"http://127.0.0.1:{sock.getsockname()[1]}/"
    app = create_app(initial)
    config = uvicorn.Config(app, log_level="warning", ws="websockets-sansio", lifespan="on")
    server = uvicorn.Server(config)
    announce(f"ebcage studio: {url}  (Ctrl-C stops it)")
    if open_browser:
        import webbrowser
        threading.Timer(0.5, webbrowser.open, (url,)).start()
    server.run(sockets=[sock])
