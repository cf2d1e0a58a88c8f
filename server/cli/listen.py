"""The service's listening socket, bound before anything else starts.

uvicorn binds its port only after the app's startup (migrations, the executor's workers, the live view) has run,
so a taken port showed up as an error after "startup complete", and the process still exited 0. Binding here
first refuses a taken port at once, saying how to choose another, and hands the bound socket to uvicorn, so no
other program can take the port between the check and the serving.
"""

from __future__ import annotations

import errno
import socket


class PortUnavailable(OSError):
    pass


PORT_HINT = "choose another port with --port N or EVONAV_PORT=N (0 picks a free one)"
HOST_HINT = (
    "choose the bind address with --host or EVONAV_HOST (127.0.0.1, the default, serves only this machine; "
    "0.0.0.0 serves every interface)"
)


def bind(host: str, port: int) -> socket.socket:
    """A listening TCP socket on host:port (port 0: a free one), or PortUnavailable saying what to do instead."""
    try:
        family, kind, proto, _, address = socket.getaddrinfo(
            host, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE
        )[0]
    except socket.gaierror as e:
        raise PortUnavailable(f"cannot listen on {host!r}: {e.strerror}; {HOST_HINT}") from e
    sock = socket.socket(family, kind, proto)
    # As uvicorn does: a port left in TIME_WAIT by a server that just stopped can be bound again at once. Linux
    # still refuses a port that another socket listens on.
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind(address)
        sock.listen(2048)
    except OSError as e:
        sock.close()
        raise PortUnavailable(why(e.errno, host, port, e.strerror)) from e
    sock.setblocking(False)
    return sock


def why(code: int | None, host: str, port: int, strerror: str | None) -> str:
    """What a failed bind means, and which setting changes it."""
    if code == errno.EADDRINUSE:
        return f"port {port} on {host} is already in use by another program; {PORT_HINT}"
    if code == errno.EACCES:
        return f"port {port} on {host} needs privileges this user lacks (ports below 1024 do); {PORT_HINT}"
    if code == errno.EADDRNOTAVAIL:
        return f"{host} is not an address of this machine; {HOST_HINT}"
    return f"cannot listen on {host}:{port}: {strerror}; {PORT_HINT}, or {HOST_HINT}"


def dashboard_url(sock: socket.socket) -> str:
    """Where a browser on this machine finds the dashboard served on `sock`."""
    host, port = sock.getsockname()[:2]
    if host in ("0.0.0.0", "::"):
        host = "127.0.0.1"  # every interface: this machine reaches it on loopback (and others on its addresses)
    if ":" in host:
        host = f"[{host}]"
    return f"http://{host}:{port}/"
