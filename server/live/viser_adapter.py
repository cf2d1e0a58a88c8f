"""viser behind one module: the only place that uses what viser does not offer publicly, and the check that it
is still there.

The live view needs four things viser (1.1) has no public API for, each one function here:

- `disable_sharing`: its share-URL handlers would call a server outside this machine; hiding the button
  (public) leaves them answering, so they are unregistered from its websocket server;
- `request_path`: which run a viewer watches is the path of its websocket (targets.py), and viser keeps the
  raw connection of each client but exposes nothing of its request;
- `collect_garbage`: an export draws into a scene nobody is connected to and resets it; removed nodes leave
  viser's memory only when its collector runs, on a timer;
- `client_page`: its bundled single-file client, served at /viser/ from the installed package.

`check` tries each of them on a running server and raises `ViserInternalsMoved`, naming what moved, in which
viser, and what it is for: the live view calls it when it starts, and tests/live/test_viser_adapter.py runs it
against the installed viser, so an upgrade that moves one fails there, plainly, instead of at the first viewer.
`SUBPROTOCOL` is the websocket subprotocol viser's client offers (its own version), which the relay forwards.
"""

from __future__ import annotations

import contextlib
import io
from functools import cache
from pathlib import Path
from typing import Any

import viser

VISER_VERSION = viser.__version__
SUBPROTOCOL = f"viser-v{VISER_VERSION}"
ADAPTER = "server/live/viser_adapter.py"


class ViserInternalsMoved(RuntimeError):
    """viser changed where evonav's live view reaches into it; the message names what and why."""

    def __init__(self, what: str, purpose: str, detail: str) -> None:
        super().__init__(
            f"viser {VISER_VERSION}: {what} is not where the live view expects it ({detail}); it is needed to "
            f"{purpose}. Adapt {ADAPTER} (the one module that uses viser's internals) to this viser, or install "
            "the viser pinned in pyproject.toml."
        )


def start_server(**kwargs: Any) -> viser.ViserServer:
    """A ViserServer, started without its banner. viser prints the banner, which names its own port, whatever
    `verbose` says; evonav's viser listens on an internal loopback port that the dashboard proxies under /viser/,
    so a newcomer who opens the printed one finds a bare viewer. The banner goes to stdout alone (public
    behaviour, no internals), so only the start's own output is set aside."""
    with contextlib.redirect_stdout(io.StringIO()):
        return viser.ViserServer(**kwargs, verbose=False)


def stop_server(server: viser.ViserServer) -> None:
    """Stop it without its "(viser) Server stopped" line, for the same reason."""
    with contextlib.redirect_stdout(io.StringIO()):
        server.stop()


def _share_messages() -> tuple[type, type]:
    from viser import _messages

    return _messages.ShareUrlRequest, _messages.ShareUrlDisconnect


def _websock_server(server: viser.ViserServer) -> Any:
    return server._websock_server  # noqa: SLF001 - see the module's docstring


def disable_sharing(server: viser.ViserServer) -> None:
    """Stop answering share-URL requests (they would reach outside this machine)."""
    ws = _websock_server(server)
    for message in _share_messages():
        ws.unregister_handler(message)


def request_path(server: viser.ViserServer, client_id: int) -> str:
    """The path of the websocket request that client `client_id` connected with ('' once it has gone)."""
    connection = _websock_server(server)._live_connections.get(client_id)  # noqa: SLF001
    return "" if connection is None else connection.request.path


def collect_garbage(server: viser.ViserServer) -> None:
    """Drop the scene nodes removed so far now, not when viser's timer next runs."""
    server._run_garbage_collector(force=True)  # noqa: SLF001


@cache
def client_page() -> bytes:
    """viser's bundled client: one HTML file with everything inlined (nothing from a CDN)."""
    return (Path(viser.__file__).parent / "client" / "build" / "index.html").read_bytes()


def check(server: viser.ViserServer) -> None:
    """Every internal this module uses is where it expects, on this running server; ViserInternalsMoved if not."""
    try:
        _share_messages()
    except (ImportError, AttributeError) as e:
        raise ViserInternalsMoved(
            "viser._messages.ShareUrlRequest/ShareUrlDisconnect", "refuse share URLs", repr(e)
        ) from None
    try:
        ws = _websock_server(server)
        handlers = ws._incoming_handlers  # noqa: SLF001 - unregister_handler asserts on it
        callable(ws.unregister_handler)
    except AttributeError as e:
        raise ViserInternalsMoved(
            "ViserServer._websock_server.unregister_handler", "refuse share URLs", repr(e)
        ) from None
    if not all(m in handlers for m in _share_messages()):
        raise ViserInternalsMoved("the share-URL handlers", "refuse share URLs", "they are no longer registered")
    try:
        connections = ws._live_connections  # noqa: SLF001
        connections.get(-1)
    except AttributeError as e:
        raise ViserInternalsMoved(
            "ViserServer._websock_server._live_connections", "read which run a viewer's path asks for", repr(e)
        ) from None
    if not callable(getattr(server, "_run_garbage_collector", None)):
        raise ViserInternalsMoved(
            "ViserServer._run_garbage_collector", "free an export's scene at once", "no such method"
        )
    page = Path(viser.__file__).parent / "client" / "build" / "index.html"
    if not page.is_file():
        raise ViserInternalsMoved("viser's bundled client (client/build/index.html)", "serve /viser/", "no such file")
