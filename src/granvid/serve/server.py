"""Running the dashboard on uvicorn: in the foreground (``granvid serve``) or on a background
thread of ``granvid watch --serve``.

It binds 127.0.0.1 by default; any other address needs a token (``--token`` or
``$GRANVID_SERVE_TOKEN``): the dashboard shows camera pictures, so it is never open to a network
by accident.
"""

from __future__ import annotations

import ipaddress
import os
import socket
import threading
import time
from pathlib import Path
from typing import Any

from granvid.errors import DependencyError, GranvidError, ParameterError

__all__ = ["serve", "BackgroundServer", "check_bind", "TOKEN_ENV"]

TOKEN_ENV = "GRANVID_SERVE_TOKEN"


def _is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def check_bind(host: str, port: int, token: str | None) -> str | None:
    """The token to use (``token``, else ``$GRANVID_SERVE_TOKEN``, else None) after checking
    the address: a non-loopback ``host`` without a token, or a port outside 0..65535, is a
    :class:`ParameterError`."""
    if not 0 <= port <= 65535:
        raise ParameterError(f"--port must be 0..65535, got {port}")
    token = token or os.environ.get(TOKEN_ENV) or None
    if token is not None and len(token) < 8:
        raise ParameterError("the dashboard token must be at least 8 characters")
    if not _is_loopback(host) and token is None:
        raise ParameterError(
            f"--host {host} opens the dashboard to the network: give --token or ${TOKEN_ENV} "
            "(or keep the default --host 127.0.0.1)"
        )
    return token


def _config(app: Any, host: str, port: int) -> Any:
    try:
        import uvicorn
    except ImportError as e:  # pragma: no cover - the serve extra is missing
        raise DependencyError("granvid serve needs uvicorn: pip install 'granvid[serve]'") from e
    return uvicorn.Config(app, host=host, port=port, log_level="warning", access_log=False,
                          lifespan="off")  # fmt: skip


def _check_free(host: str, port: int) -> None:
    """Fail in one line when the address is taken (uvicorn would log and exit instead)."""
    if port == 0:
        return
    with socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET) as s:
        try:
            s.bind((host, port))
        except OSError as e:
            raise GranvidError(f"cannot listen on {host}:{port}: {e.strerror}") from None


def serve(
    db: str | Path | None,
    results: str | Path | None,
    *,
    host: str = "127.0.0.1",
    port: int = 8000,
    token: str | None = None,
) -> None:
    """Serve the dashboard until SIGINT or SIGTERM, then shut uvicorn down cleanly (open
    requests finished, the MJPEG streams closed) and return."""
    import signal

    stop = threading.Event()
    old = {
        sig: signal.signal(sig, lambda *_: stop.set()) for sig in (signal.SIGINT, signal.SIGTERM)
    }
    server = BackgroundServer(db, results, host=host, port=port, token=token)
    try:
        server.start()
        while not stop.wait(0.5):
            if not server.thread.is_alive():
                raise GranvidError(f"the dashboard on {server.url} stopped")
    finally:
        server.stop()
        for sig, h in old.items():
            signal.signal(sig, h)


class BackgroundServer:
    """The dashboard on a daemon thread (``watch --serve``): :meth:`start` returns once it
    listens (its ``port`` known, 0 asks for a free one); :meth:`stop` ends it."""

    def __init__(
        self,
        db: str | Path | None,
        results: str | Path | None = None,
        *,
        host: str = "127.0.0.1",
        port: int = 8000,
        token: str | None = None,
    ) -> None:
        from granvid.serve.app import create_app

        self.token = check_bind(host, port, token)
        self.host = host
        _check_free(host, port)
        self.app = create_app(db, results, token=self.token)
        import uvicorn

        self.server = uvicorn.Server(_config(self.app, host, port))
        # uvicorn leaves the signals alone off the main thread: the caller (watch) owns them
        self.thread = threading.Thread(target=self.server.run, name="granvid-serve",
                                       daemon=True)  # fmt: skip
        self.port = port

    @property
    def url(self) -> str:
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"http://{host}:{self.port}/"

    def start(self, timeout: float = 20.0) -> BackgroundServer:
        self.thread.start()
        end = time.monotonic() + timeout
        while not self.server.started:
            if not self.thread.is_alive() or time.monotonic() > end:
                raise GranvidError(f"the dashboard did not start on {self.host}:{self.port}")
            time.sleep(0.02)
        socks = [s for srv in self.server.servers for s in srv.sockets]
        if socks:
            self.port = socks[0].getsockname()[1]
        return self

    def stop(self, timeout: float = 5.0) -> None:
        self.server.should_exit = True
        self.thread.join(timeout)
