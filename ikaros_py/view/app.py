"""The page's HTTP/JSON API (starlette), over a live run or a recording.

Routes (``source`` is a :class:`~.bridge.LiveBridge` or a :class:`~.replay.ReplaySource`):

=========================  ===========================================================
``GET /``                  the page (``static/index.html``; its script and style beside it)
``GET /api/state``         ``{"tick", "state": running|paused|stopped, "ticks_per_s", ...}``
``GET /api/graph``         modules, groups, connections (with delays), outputs, views
``GET /api/outputs``       ``?names=a.b,c.d`` → ``{"a.b": {"shape", "dtype", "value"}, ...}``
``GET /api/image/N.png``   an image output (``.jpg`` too), encoded here, off the tick path
``GET /api/history``       view only: ``?names=...&seconds=S``, the last S seconds up to the cursor
``POST /api/control``      ``{"action": play|pause|step|stop}`` (+ ``realtime``; in view
                           ``seek`` with ``tick``, ``open`` with ``variant``, ``speed``)
``GET /api/params``        every run-time (live) parameter with its value
``POST /api/params``       ``{"NAME.PARAM": value, ...}`` → 200, or 400 ``{"error"}``
=========================  ===========================================================

With a token (any ``--host`` other than loopback, or ``--token``) every request must
carry it: header ``X-Ikaros-Token``, ``Authorization: Bearer``, query ``?token=`` (which
also sets a cookie so the page's own requests carry it), else 401.  Nothing else is
served: no route maps a request to a file except the three fixed static files.
"""
from __future__ import annotations

import hmac
import json
from importlib import resources

import numpy as np
from starlette.applications import Starlette
from starlette.requests import Request
from starlette.responses import JSONResponse, Response
from starlette.routing import Route

from ..errors import GraphError
from .bridge import array_json

STATIC = {"index.html": "text/html; charset=utf-8", "app.js": "text/javascript; charset=utf-8",
          "style.css": "text/css; charset=utf-8"}
COOKIE = "ikaros_token"
MAX_NAMES = 256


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

    def state(request):
        return _Json(source.state_dict())

    def graph(request):
        return _Json(source.graph())

    def outputs(request):
        names = [n for n in request.query_params.get("names", "").split(",") if n]
        if not names:
            return _error("give ?names=INSTANCE.OUTPUT,... (see /api/graph for the outputs)")
        if len(names) > MAX_NAMES:
            return _error(f"at most {MAX_NAMES} names per request")
        try:
            tick, values, seconds = source.outputs(names)
        except KeyError as exc:
            return _error(f"no output '{exc.args[0]}' to show (see /api/graph)", 404)
        out = {n: array_json(v) for n, v in values.items()}
        return _Json(out, headers={"X-Ikaros-Tick": str(tick), "X-Ikaros-Time": repr(float(seconds))})

    def image(request):
        name, ext = request.path_params["name"], request.path_params["ext"]
        try:
            tick, values, _ = source.outputs([name])
        except KeyError:
            return _error(f"no output '{name}' to show", 404)
        try:
            data = encode_image(values[name], ext)
        except ValueError as exc:
            return _error(str(exc))
        return Response(data, media_type="image/png" if ext == "png" else "image/jpeg",
                        headers={"X-Ikaros-Tick": str(tick), "Cache-Control": "no-store"})

    async def control(request):
        body = await _body(request)
        if not isinstance(body, dict) or "action" not in body:
            return _error('expected {"action": "play"|"pause"|"step"|"stop"}')
        from starlette.concurrency import run_in_threadpool
        try:
            return _Json(await run_in_threadpool(source.control, body))
        except ValueError as exc:
            return _error(str(exc))

    def history(request):
        names = [n for n in request.query_params.get("names", "").split(",") if n]
        if not hasattr(source, "history"):
            return _error("history is served for recordings (ikaros-py view); a live page keeps its own", 404)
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
        return _Json({"time": h["time"], "values": {n: array_json(v)["value"] for n, v in h["values"].items()}})

    def params(request):
        return _Json(source.params())

    async def set_params(request):
        body = await _body(request)
        if not isinstance(body, dict) or not body:
            return _error('expected a mapping of NAME.PARAM to values, e.g. {"attentive_tracker.alpha": 0.5}')
        from starlette.concurrency import run_in_threadpool
        try:
            applied = await run_in_threadpool(source.set_params, body)
        except GraphError as exc:
            return _error(exc.message)
        return _Json({"applied": applied, "tick": source.state_dict()["tick"]})

    routes = [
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
    def handler(request):
        if request.path_params["ext"] not in ("png", "jpg"):
            return _error("images are served as .png or .jpg", 404)
        return image(request)
    return handler


async def _body(request: Request):
    # JSON only: a form or text/plain POST from another site's page (no CORS preflight) is refused
    if request.headers.get("content-type", "").split(";")[0].strip() != "application/json":
        return None
    try:
        return json.loads(await request.body() or b"null")
    except (json.JSONDecodeError, UnicodeDecodeError):
        return None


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
