"""Serving the page: uvicorn in a background thread, on a socket bound before it starts.

Against clients that hold connections open (slowloris) or send too much, the server is
bounded at the root, with uvicorn's own settings where it has them and a guarded HTTP
protocol (:class:`_GuardedH11`) for what it lacks:

* headers: at most ``HEADER_BYTES`` (``h11_max_incomplete_event_size``) and complete
  within ``HEADER_SECONDS`` of the connection (or of the last response), else the
  connection is closed — uvicorn's ``timeout_keep_alive`` only covers idle connections
  *after* a response;
* connections: at most ``MAX_CONNECTIONS`` open; one more closes the oldest connection
  that has no request in progress (idle or still sending headers), so a flood of
  half-open connections can never lock out the page or its Stop; uvicorn's
  ``limit_concurrency`` answers 503 beyond that;
* bodies: at most ``app.MAX_BODY`` bytes, refused from ``Content-Length`` before reading
  and counted while reading, each part within ``app.BODY_SECONDS`` (see ``app.py``).
"""
from __future__ import annotations

import ipaddress
import secrets
import socket
import threading

from ..errors import GraphError

DEFAULT_HOST, DEFAULT_PORT = "127.0.0.1", 8765
HEADER_SECONDS = 10.0      # a request's headers must be complete this long after it began
HEADER_BYTES = 16 * 1024   # request line + headers
MAX_CONNECTIONS = 128      # open at once (a process has ~1024 file descriptors)
KEEP_ALIVE_SECONDS = 5     # an idle connection after a response
BACKLOG = 128


def check_token(token, host: str) -> str | None:
    """``--token`` as given, refusing an empty one: it would let anyone in off loopback
    (and a gate with an empty key is no gate on loopback either)."""
    if token is not None and (not isinstance(token, str) or not token.strip()):
        raise GraphError("an empty token would let anyone in; give a non-empty --token, or leave it out "
                         + ("to get a generated one" if not is_loopback(host) else "on loopback"), "--token")
    return token


def is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def missing_extra() -> GraphError:
    return GraphError("the live page needs the 'view' extra: pip install -e '.[view]' (starlette, uvicorn)",
                      "--serve")


class PageServer:
    """The API and page for ``source`` on ``host:port`` (port 0: any free port).

    Binds at construction (a port in use is a GraphError, exit 2), serves from
    :meth:`start` in a daemon thread, :meth:`close` stops it.  On a host other than
    loopback a token is required: ``token`` or a generated one (``self.token``).
    """

    def __init__(self, source, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT, token: str | None = None,
                 extra_routes=()):
        try:
            import uvicorn
            from .app import make_app
        except ImportError:
            raise missing_extra() from None
        token = check_token(token, host)
        if token is None and not is_loopback(host):
            token = secrets.token_urlsafe(18)
        self.token = token
        family = socket.AF_INET6 if ":" in host else socket.AF_INET
        self._sock = socket.socket(family, socket.SOCK_STREAM)
        self._sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            self._sock.bind((host, port))
        except OSError as exc:
            self._sock.close()
            raise GraphError(f"cannot listen on {host}:{port}: {exc.strerror or exc}; choose another --port",
                             "--port") from None
        self._sock.listen(BACKLOG)
        self.host, self.port = host, self._sock.getsockname()[1]
        # Loopback without a token: accept only loopback Host headers (a DNS-rebinding page cannot pass)
        hosts = None if token else ["127.0.0.1", "localhost", "[::1]", host]
        config = uvicorn.Config(make_app(source, token, hosts, extra_routes), log_level="warning", access_log=False,
                                lifespan="off", timeout_graceful_shutdown=1, http=_guarded_protocol(),
                                limit_concurrency=MAX_CONNECTIONS + 1, timeout_keep_alive=KEEP_ALIVE_SECONDS,
                                h11_max_incomplete_event_size=HEADER_BYTES, backlog=BACKLOG)
        self._server = uvicorn.Server(config)
        self._thread = threading.Thread(target=self._server.run, kwargs={"sockets": [self._sock]},
                                        name="ikaros-view", daemon=True)

    @property
    def url(self) -> str:
        host = f"[{self.host}]" if ":" in self.host else self.host
        base = f"http://{host}:{self.port}/"
        return base + (f"?token={self.token}" if self.token else "")

    def start(self) -> "PageServer":
        self._thread.start()
        return self

    def close(self) -> None:
        self._server.should_exit = True
        if self._thread.is_alive():
            self._thread.join(timeout=3)
        self._sock.close()


def _guarded_protocol():
    """uvicorn's h11 protocol with a header timeout and a connection cap (module docstring)."""
    from uvicorn.protocols.http.h11_impl import H11Protocol

    class _GuardedH11(H11Protocol):
        def connection_made(self, transport):
            super().connection_made(transport)
            self._opened = self.loop.time()
            self._header_timer = None
            self._arm()
            if len(self.connections) > MAX_CONNECTIONS:
                self._evict()

        def data_received(self, data):
            super().data_received(data)
            if self._busy():
                self._disarm()
            elif self._header_timer is None:
                self._arm()

        def connection_lost(self, exc):
            self._disarm()
            super().connection_lost(exc)

        def on_response_complete(self):
            super().on_response_complete()
            self._opened = self.loop.time()   # idle now: the keep-alive timeout takes over

        def _busy(self) -> bool:
            """A request's headers are in and its response is not done."""
            return self.cycle is not None and not self.cycle.response_complete

        def _arm(self):
            self._header_timer = self.loop.call_later(HEADER_SECONDS, self._header_timeout)

        def _disarm(self):
            if self._header_timer is not None:
                self._header_timer.cancel()
                self._header_timer = None

        def _header_timeout(self):
            self._header_timer = None
            if not self._busy():
                self.transport.close()

        def _evict(self):
            idle = [c for c in self.connections if isinstance(c, _GuardedH11) and not c._busy()
                    and not c.transport.is_closing()]
            victim = min(idle, key=lambda c: c._opened) if idle else self
            victim._disarm()
            victim.transport.close()

    return _GuardedH11
