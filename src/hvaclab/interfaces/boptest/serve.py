"""
Running the BOPTEST service: the listening socket and uvicorn.

In the foreground (:func:`serve`, ``hvaclab serve``) or in a background thread
(:func:`serve_in_thread`, the tests'). uvicorn is optional (``pip install hvaclab[serve]``) and
imported when a server is started.
"""

from __future__ import annotations

import contextlib
import ipaddress
import re
import socket
import threading
import time
from collections.abc import Iterator

from hvaclab.errors import ConfigError
from hvaclab.interfaces.boptest.app import create_app, require_extra
from hvaclab.interfaces.boptest.registry import IDLE_TIMEOUT, MAX_TESTS
from hvaclab.weather import Weather

_LABEL = r"[A-Za-z0-9](?:[A-Za-z0-9-]{0,61}[A-Za-z0-9])?"
_HOSTNAME = re.compile(rf"^(?=.{{1,253}}$){_LABEL}(?:\.{_LABEL})*$")


def check_address(host: str, port: int, *, allow_zero_port: bool = False) -> tuple[str, int]:
    """
    Validate a listening address: an IP address or host name, a port in 1..65535.

    Raises
    ------
    ConfigError
        Naming the bad value.
    """
    if not isinstance(host, str) or not host.strip():
        raise ConfigError(f"host {host!r} must be an IP address or a host name")
    host = host.strip()
    try:
        ipaddress.ip_address(host)
    except ValueError:
        if not _HOSTNAME.match(host):
            raise ConfigError(f"host {host!r} is neither an IP address nor a host name") from None
    low = 0 if allow_zero_port else 1
    if isinstance(port, bool) or not isinstance(port, int) or not low <= port <= 65535:
        raise ConfigError(f"port {port!r} must be an integer in {low}..65535")
    return host, port


def _listen(host: str, port: int) -> socket.socket:
    sock = None
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
        sock = socket.socket(infos[0][0], socket.SOCK_STREAM)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        # Accepted connections inherit this; without it a response's header and body writes
        # meet the client's delayed ACK (Nagle) and every request takes about 40 ms.
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        sock.bind(infos[0][4])
    except OSError as exc:
        if sock is not None:
            sock.close()
        raise ConfigError(f"cannot listen on {host}:{port} ({exc})") from None
    sock.listen(128)
    sock.set_inheritable(True)
    return sock


def _uvicorn_server(app, log_level: str):
    uvicorn = require_extra("uvicorn")
    config = uvicorn.Config(app, log_level=log_level, access_log=False, lifespan="off")
    return uvicorn.Server(config)


def serve(
    host: str = "127.0.0.1",
    port: int = 5000,
    *,
    max_tests: int = MAX_TESTS,
    idle_timeout: float = IDLE_TIMEOUT,
    log_level: str = "info",
    weather: str | Weather | None = None,
) -> None:
    """
    Run the service with uvicorn until interrupted (``hvaclab serve``).

    Parameters
    ----------
    host : str, default "127.0.0.1"
        Address to listen on (an IP address or a host name; ``0.0.0.0`` for all interfaces).
    port : int, default 5000
        TCP port (BOPTEST v0.x used 5000).
    max_tests : int, default 64
        Cap on concurrent tests.
    idle_timeout : float, default 3600
        Idle time after which a test expires. [s]
    log_level : str, default "info"
        uvicorn's log level.
    weather : str or Weather, optional
        The year of weather (``hvaclab serve --weather FILE.epw``); default the synthetic
        Tirana year.

    Raises
    ------
    ConfigError
        For a bad host or port, an address that cannot be bound, or missing FastAPI/uvicorn.
    """
    host, port = check_address(host, port)
    if log_level not in ("critical", "error", "warning", "info", "debug", "trace"):
        raise ConfigError(f"log_level {log_level!r} is not a uvicorn log level")
    app = create_app(max_tests=max_tests, idle_timeout=idle_timeout, weather=weather)
    server = _uvicorn_server(app, log_level)
    sock = _listen(host, port)  # bound here so a busy port is a ConfigError, not an exit
    try:
        server.run(sockets=[sock])
    finally:
        sock.close()


@contextlib.contextmanager
def serve_in_thread(
    app=None, host: str = "127.0.0.1", port: int = 0, *, log_level: str = "warning"
) -> Iterator[str]:
    """
    Run the service in a background thread for the duration of a ``with`` block.

    Parameters
    ----------
    app : fastapi.FastAPI, optional
        Default: a new :func:`~.app.create_app`.
    host : str, default "127.0.0.1"
    port : int, default 0
        0 picks a free port.
    log_level : str, default "warning"

    Yields
    ------
    str
        The base URL, e.g. ``"http://127.0.0.1:54321"``.

    Examples
    --------
    >>> with serve_in_thread() as url:                      # doctest: +SKIP
    ...     result = client.run(make(reference_id(), command_min=0.23), url)
    """
    host, port = check_address(host, port, allow_zero_port=True)
    app = app if app is not None else create_app()
    server = _uvicorn_server(app, log_level)
    sock = _listen(host, port)
    bound_host, bound_port = sock.getsockname()[:2]
    thread = threading.Thread(
        target=server.run, kwargs={"sockets": [sock]}, name="hvaclab-serve", daemon=True
    )
    thread.start()
    deadline = time.monotonic() + 10.0
    while not server.started:
        if not thread.is_alive() or time.monotonic() > deadline:
            sock.close()
            raise ConfigError(f"the service did not start on {host}:{bound_port}")
        time.sleep(0.005)
    shown = f"[{bound_host}]" if ":" in bound_host else bound_host
    try:
        yield f"http://{shown}:{bound_port}"
    finally:
        server.should_exit = True
        thread.join(timeout=10.0)
        sock.close()
