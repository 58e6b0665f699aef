"""Serving the page: uvicorn in a background thread, on a socket bound before it starts."""
from __future__ import annotations

import ipaddress
import secrets
import socket
import threading

from ..errors import GraphError

DEFAULT_HOST, DEFAULT_PORT = "127.0.0.1", 8765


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
        self._sock.listen(64)
        self.host, self.port = host, self._sock.getsockname()[1]
        # Loopback without a token: accept only loopback Host headers (a DNS-rebinding page cannot pass)
        hosts = None if token else ["127.0.0.1", "localhost", "[::1]", host]
        config = uvicorn.Config(make_app(source, token, hosts, extra_routes), log_level="warning", access_log=False,
                                lifespan="off", timeout_graceful_shutdown=1)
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
