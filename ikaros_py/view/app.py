"""The page's HTTP/JSON API (starlette), over a live run or a recording.

Routes (``source`` is a :class:`~.bridge.LiveBridge` or a :class:`~.recording_view.ReplaySource`):

=========================  ===========================================================
``GET /``                  the page (``static/index.html``; its script and style beside it)
``GET /api/state``         ``{"tick", "state": running|paused|stopped, "ticks_per_s", ...}``
``GET /api/graph``         modules, groups, connections (with delays), outputs, views
``GET /api/outputs``       ``?names=a.b,c.d`` → ``{"a.b": {"shape", "dtype", "value"}, ...}``
``GET /api/image/N.png``   an image output (``.jpg`` too), encoded here, off the tick path
``GET /api/history``       ``?names=...&seconds=S``: the last S s (simulated) up to the cursor, or
                           in a live run up to now (the bridge keeps 60 s of every viewed output)
``GET /api/diagram.svg``   the graph drawn (ikaros_py/diagram.py); ``?expand=all`` or ``=G1,G2``
``POST /api/control``      ``{"action": play|pause|step|stop}`` (+ ``realtime``, live ``save_state``: the
                           state into the record directory, answered as ``saved``; in view
                           ``seek`` with ``tick``, ``open`` with ``variant``, ``speed``)
``GET /api/params``        every run-time (live) parameter with its value
``POST /api/params``       ``{"NAME.PARAM": value, ...}`` → 200, or 400 ``{"error"}``
=========================  ===========================================================

With a token (any ``--host`` other than loopback, or ``--token``) every request must
carry it: header ``X-Ikaros-Token``, ``Authorization: Bearer``, query ``?token=`` (which
also sets a cookie so the page's own requests carry it), else 401.  Nothing else is
served: no route maps a request to a file except the three fixed static files.

Bodies are bounded (:class:`_BodyLimit`: ``MAX_BODY`` bytes, 413 from ``Content-Length``
before reading, or as soon as the count passes it; each part within ``BODY_SECONDS``)
and parsed by :func:`parse_json`, which answers 400 with a message for anything that is
not plain JSON (too deep, a number too long, not UTF-8).  The read routes never take a
server thread: they answer from the bridge's copied snapshot on the event loop.
"""
from __future__ import annotations

import asyncio
import hmac
import json
from importlib import resources

import numpy as np
from starlette.applications import Starlette
from starlette.requests import Request
from starlette.responses import JSONResponse, Response
from starlette.routing import Route

from ..errors import GraphError
from .bridge import NotCopiedYet, array_json

STATIC = {"index.html": "text/html; charset=utf-8", "app.js": "text/javascript; charset=utf-8",
          "style.css": "text/css; charset=utf-8"}
COOKIE = "ikaros_token"
MAX_NAMES = 256
MAX_BODY = 1 << 20          # bytes of a POST body (a control or a parameter edit is a few hundred)
BODY_SECONDS = 10.0         # for each part of a body to arrive
MAX_DEPTH = 64              # nesting of a JSON body
MAX_DIGITS = 400            # of a number in a JSON body (a float has ~17 significant)
OUTPUT_WAIT = 5.0           # seconds an output request waits (on the event loop, no thread) for a new copy


class BadBody(ValueError):
    """A request body that is not the JSON asked for (400, with this message)."""


def _static(name: str) -> bytes:
    return resources.files("ikaros_py.view").joinpath("static", name).read_bytes()


def _error(message: str, status: int = 400) -> JSONResponse:
    return JSONResponse({"error": message}, status_code=status)


class _Json(JSONResponse):
    def render(self, content) -> bytes:
        return json.dumps(content, allow_nan=False, separators=(",", ":")).encode()


def make_app(source, token: str | None = None, hosts=None, extra_routes=()) -> Starlette:
    """The app; ``hosts``: the Host header values accepted (against DNS rebinding), None = any.

    ``extra_routes``: more starlette Routes mounted beside these, behind the same host check
    and token (the Ikaros command line's routes, ``view/ikaros_routes.py``)."""
    files = {name: _static(name) for name in STATIC}    # read once: requests never reach the disk

    def page(request):
        name = request.path_params.get("name", "index.html")
        return Response(files[name], media_type=STATIC[name], headers={"Cache-Control": "no-store"})

    # The read routes are async: they run on the event loop and never wait on a tick, so a
    # slow tick cannot fill the server's threads (sources answer from copies, at once).
    async def state(request):
        return _Json(source.state_dict())

    async def graph(request):
        try:
            return _Json(source.graph())
        except GraphError as exc:
            return _error(exc.message, 409)

    async def outputs(request):
        names = [n for n in request.query_params.get("names", "").split(",") if n]
        if not names:
            return _error("give ?names=INSTANCE.OUTPUT,... (see /api/graph for the outputs)")
        if len(names) > MAX_NAMES:
            return _error(f"at most {MAX_NAMES} names per request")
        got = await _copied(source, names)
        if isinstance(got, Response):
            return got
        tick, values, seconds = got
        out = {n: array_json(v) for n, v in values.items()}
        return _Json(out, headers={"X-Ikaros-Tick": str(tick), "X-Ikaros-Time": repr(float(seconds))})

    async def image(request):
        name, ext = request.path_params["name"], request.path_params["ext"]
        got = await _copied(source, [name])
        if isinstance(got, Response):
            return got
        tick, values, _ = got
        from starlette.concurrency import run_in_threadpool
        try:
            data = await run_in_threadpool(encode_image, values[name], ext)     # off the event loop
        except ValueError as exc:
            return _error(str(exc))
        return Response(data, media_type="image/png" if ext == "png" else "image/jpeg",
                        headers={"X-Ikaros-Tick": str(tick), "Cache-Control": "no-store"})

    async def control(request):
        try:
            body = await _body(request)
        except BadBody as exc:
            return _error(str(exc))
        if not isinstance(body, dict) or "action" not in body:
            return _error('expected {"action": "play"|"pause"|"step"|"stop"}')
        from starlette.concurrency import run_in_threadpool
        try:
            return _Json(await run_in_threadpool(source.control, body))
        except ValueError as exc:
            return _error(str(exc))

    async def history(request):
        names = [n for n in request.query_params.get("names", "").split(",") if n]
        if not hasattr(source, "history"):
            return _error("this source keeps no history", 404)
        try:
            seconds = float(request.query_params.get("seconds", "20"))
        except ValueError:
            seconds = float("nan")
        if not names or len(names) > MAX_NAMES or not 0 < seconds < 1e9:
            return _error("give ?names=A.B,...&seconds=S (S > 0)")
        try:
            h = source.history(names, seconds)
        except KeyError as exc:
            return _error(f"no output '{exc.args[0]}' in the recording", 404)
        except GraphError as exc:
            return _error(exc.message, 409)
        return _Json({"time": h["time"], "values": {n: array_json(v)["value"] for n, v in h["values"].items()}})

    async def params(request):
        try:
            return _Json(source.params())
        except GraphError as exc:
            return _error(exc.message, 409)

    async def set_params(request):
        try:
            body = await _body(request)
        except BadBody as exc:
            return _error(str(exc))
        if not isinstance(body, dict) or not body:
            return _error('expected a mapping of NAME.PARAM to values, e.g. {"attentive_tracker.alpha": 0.5}')
        from starlette.concurrency import run_in_threadpool
        try:
            applied = await run_in_threadpool(source.set_params, body)
        except GraphError as exc:
            return _error(exc.message)
        return _Json({"applied": applied, "tick": source.state_dict()["tick"]})

    # -- the diagram: the same SVG as `ikaros-py graph -o x.svg` ---------------
    def diagram(request):
        graph = source.diagram_graph()
        if graph is None:
            return _error("this recording keeps no description of its graph: no diagram", 404)
        expand = request.query_params.get("expand", "")
        opened = "all" if expand == "all" else {g for g in expand.split(",") if g in graph.groups}
        from ..diagram import to_svg
        svg = to_svg(graph, opened, colors=source.graph().get("colors"))
        return Response(svg, media_type="image/svg+xml", headers={"Cache-Control": "no-store"})

    routes = [
        Route("/api/diagram.svg", diagram),
        Route("/", page),
        Route("/index.html", page),
        Route("/static/{name:str}", _checked_static(page)),
        Route("/api/state", state),
        Route("/api/graph", graph),
        Route("/api/outputs", outputs),
        Route("/api/history", history),
        Route("/api/image/{name:str}.{ext:str}", _checked_ext(image)),
        Route("/api/control", control, methods=["POST"]),
        Route("/api/params", params, methods=["GET"]),
        Route("/api/params", set_params, methods=["POST"]),
        *extra_routes,
    ]
    app = Starlette(routes=routes)
    app.add_middleware(_BodyLimit)
    if hosts:
        from starlette.middleware.trustedhost import TrustedHostMiddleware
        app.add_middleware(TrustedHostMiddleware, allowed_hosts=list(hosts))
    if token:
        app.add_middleware(_TokenGate, token=token)
    return app


def _checked_static(page):
    def handler(request):
        if request.path_params["name"] not in STATIC:
            return _error("not found", 404)
        return page(request)
    return handler


def _checked_ext(image):
    async def handler(request):
        if request.path_params["ext"] not in ("png", "jpg"):
            return _error("images are served as .png or .jpg", 404)
        return await image(request)
    return handler


async def _copied(source, names):
    """(tick, values, seconds) of ``names`` from the source's copies, or the error Response.

    An output not copied yet is asked for and waited for on the event loop (no thread),
    at most ``OUTPUT_WAIT``; during a slow tick the answer is then 503 with Retry-After:
    the output exists (never 404), its first copy comes after the tick."""
    deadline = asyncio.get_running_loop().time() + OUTPUT_WAIT
    while True:
        try:
            return source.outputs(names, wait=False)
        except KeyError as exc:
            return _error(f"no output '{exc.args[0]}' to show (see /api/graph)", 404)
        except GraphError as exc:
            return _error(exc.message, 409)
        except NotCopiedYet as exc:
            if asyncio.get_running_loop().time() >= deadline:
                return JSONResponse({"error": f"output '{exc.args[0]}' is copied after the tick in progress; "
                                     "ask again"}, status_code=503, headers={"Retry-After": "1"})
        await asyncio.sleep(0.02)


async def _body(request: Request):
    """The request's JSON body (BadBody if it is not JSON of the usual kind)."""
    # JSON only: a form or text/plain POST from another site's page (no CORS preflight) is refused
    if request.headers.get("content-type", "").split(";")[0].strip() != "application/json":
        raise BadBody("POST bodies must be JSON (Content-Type: application/json)")
    return parse_json(await request.body() or b"null")


def parse_json(raw: bytes):
    """A request body as JSON, bounded: nesting at most ``MAX_DEPTH``, numbers at most
    ``MAX_DIGITS`` characters, UTF-8; anything else is BadBody with what was wrong."""
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise BadBody("the body is not UTF-8 text") from None
    depth = _depth(text)
    if depth > MAX_DEPTH:
        raise BadBody(f"the JSON body nests {depth} levels deep; at most {MAX_DEPTH}")

    def number(kind):
        def parse(token):
            if len(token) > MAX_DIGITS:
                raise BadBody(f"a number in the JSON body has {len(token)} characters; at most {MAX_DIGITS}")
            return kind(token)
        return parse

    def constant(name):
        raise BadBody(f"{name} is not JSON")
    try:
        return json.loads(text, parse_int=number(int), parse_float=number(float), parse_constant=constant)
    except BadBody:
        raise
    except (ValueError, RecursionError) as exc:
        raise BadBody(f"the body is not valid JSON: {exc}") from None


def _depth(text: str) -> int:
    """Deepest nesting of ``[``/``{`` outside strings (a scan: no recursion, any length)."""
    depth = deepest = 0
    in_string = escaped = False
    for ch in text:
        if in_string:
            if escaped:
                escaped = False
            elif ch == "\\":
                escaped = True
            elif ch == '"':
                in_string = False
        elif ch == '"':
            in_string = True
        elif ch in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif ch in "]}":
            depth -= 1
    return deepest


class _BodyLimit:
    """ASGI middleware: a request body of at most ``MAX_BODY`` bytes (413 beyond), each part
    arriving within ``BODY_SECONDS`` (408 otherwise), read whole before the route runs."""

    def __init__(self, app):
        self.app = app

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http" or scope["method"] in ("GET", "HEAD"):
            return await self.app(scope, receive, send)
        headers = dict(scope.get("headers") or [])
        length = headers.get(b"content-length", b"").strip()
        if length and (not length.isdigit() or len(length) > 12 or int(length) > MAX_BODY):
            return await _too_large(scope, receive, send)
        chunks, size = [], 0
        while True:
            try:
                message = await asyncio.wait_for(receive(), BODY_SECONDS)
            except asyncio.TimeoutError:
                response = _error(f"the body did not arrive within {BODY_SECONDS:g} s", 408)
                return await response(scope, receive, send)
            if message["type"] != "http.request":
                return                                  # the client went away
            size += len(message.get("body", b""))
            if size > MAX_BODY:
                return await _too_large(scope, receive, send)
            chunks.append(message.get("body", b""))
            if not message.get("more_body", False):
                break
        body, sent = b"".join(chunks), False

        async def replay():
            nonlocal sent
            if not sent:
                sent = True
                return {"type": "http.request", "body": body, "more_body": False}
            return await receive()
        return await self.app(scope, replay, send)


async def _too_large(scope, receive, send):
    response = JSONResponse({"error": f"the body is larger than {MAX_BODY} bytes"}, status_code=413,
                            headers={"Connection": "close"})
    return await response(scope, receive, send)


def encode_image(arr: np.ndarray, ext: str) -> bytes:
    """PNG/JPEG bytes of an (h, w) or (h, w, 3|4) output (RGB order; floats taken as 0..1).

    Pillow (which matplotlib, a core dependency, brings) does the encoding: the kernel
    does not import OpenCV, which is the vision modules' business.
    """
    import io

    from PIL import Image
    if arr.ndim not in (2, 3) or (arr.ndim == 3 and arr.shape[2] not in (1, 3, 4)) or min(arr.shape[:2]) < 1:
        raise ValueError(f"an image output is (h, w) or (h, w, 3); this one is {tuple(arr.shape)}")
    if arr.dtype != np.uint8:
        a = np.nan_to_num(arr.astype(np.float64), nan=0.0)
        arr = np.clip(a * 255.0 if a.max(initial=0.0) <= 1.0 else a, 0, 255).astype(np.uint8)
    if arr.ndim == 3 and arr.shape[2] == 1:
        arr = arr[..., 0]
    image = Image.fromarray(np.ascontiguousarray(arr))
    buf = io.BytesIO()
    if ext == "jpg":
        image.convert("RGB").save(buf, format="JPEG", quality=85)
    else:
        image.save(buf, format="PNG", compress_level=1)     # fast: the page asks ~10 times a second
    return buf.getvalue()


class _TokenGate:
    """401 for any request without the token (header, bearer, query or the page's cookie)."""

    def __init__(self, app, token: str):
        self.app, self.token = app, token

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        request = Request(scope)
        given = (request.headers.get("x-ikaros-token") or _bearer(request.headers.get("authorization"))
                 or request.query_params.get("token") or request.cookies.get(COOKIE) or "")
        if not hmac.compare_digest(given.encode(), self.token.encode()):
            response = JSONResponse({"error": "a token is required (X-Ikaros-Token header or ?token=)"},
                                    status_code=401)
            return await response(scope, receive, send)
        if request.query_params.get("token"):
            async def send_with_cookie(message):
                if message["type"] == "http.response.start":
                    cookie = f"{COOKIE}={self.token}; Path=/; HttpOnly; SameSite=Strict".encode()
                    message.setdefault("headers", []).append((b"set-cookie", cookie))
                await send(message)
            return await self.app(scope, receive, send_with_cookie)
        return await self.app(scope, receive, send)


def _bearer(value):
    if value and value.lower().startswith("bearer "):
        return value[7:].strip()
    return None
