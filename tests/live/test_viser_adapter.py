"""viser's internals, behind server/live/viser_adapter.py: present in the installed viser, and a clear failure when
a viser has moved them.

If an upgrade of viser moves one of the four things the live view takes from its internals, the first test
here fails with ViserInternalsMoved saying which one and what it is for; the others show that the message is
that clear, and that the live view refuses to start on such a viser rather than failing at its first viewer.
"""

from __future__ import annotations

import asyncio
import threading
from collections.abc import Iterator

import pytest
import viser
import websockets
from viser_client import SUBPROTOCOL, camera_message, run

from server.live import viser_adapter
from server.live.hub import FrameHub
from server.live.viewer import LiveView
from server.live.viser_adapter import ViserInternalsMoved


@pytest.fixture
def server() -> Iterator[viser.ViserServer]:
    s = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield s
    s.stop()


def test_the_installed_viser_has_every_internal_the_live_view_uses(server: viser.ViserServer) -> None:
    viser_adapter.check(server)
    # Each use works, not only exists: the path a client connected with, sharing refused, a forced collection.
    seen: dict[int, str] = {}
    connected = threading.Event()

    @server.on_client_connect
    def _(client: viser.ClientHandle) -> None:
        seen[client.client_id] = viser_adapter.request_path(server, client.client_id)
        connected.set()

    async def connect() -> None:
        url = f"ws://127.0.0.1:{server.get_port()}/run/5/episode/3"
        async with websockets.connect(url, subprotocols=[websockets.Subprotocol(SUBPROTOCOL)]) as ws:
            await ws.send(camera_message())  # viser counts a client as connected after its first camera
            await asyncio.get_running_loop().run_in_executor(None, connected.wait, 20)

    run(connect())
    assert list(seen.values()) == ["/run/5/episode/3"]
    viser_adapter.disable_sharing(server)
    with pytest.raises(ViserInternalsMoved, match="share-URL handlers"):
        viser_adapter.check(server)  # they are gone now: a second check says so rather than passing silently
    viser_adapter.collect_garbage(server)
    assert viser_adapter.client_page().lstrip().lower().startswith(b"<!doctype html")
    assert f"viser-v{viser.__version__}" == viser_adapter.SUBPROTOCOL


@pytest.mark.parametrize(
    ("move", "says"),
    [
        (lambda s, mp: mp.delattr(s._websock_server, "_live_connections"), "which run a viewer's path asks for"),
        (lambda s, mp: mp.delattr(type(s), "_run_garbage_collector"), "free an export's scene"),
        (lambda s, mp: mp.delattr(viser._messages, "ShareUrlRequest"), "refuse share URLs"),
        (lambda s, mp: mp.delattr(s, "_websock_server"), "refuse share URLs"),
    ],
)
def test_a_viser_whose_internals_moved_fails_naming_what_and_why(
    server: viser.ViserServer, monkeypatch: pytest.MonkeyPatch, move, says: str
) -> None:
    move(server, monkeypatch)
    with pytest.raises(ViserInternalsMoved) as err:
        viser_adapter.check(server)
    text = str(err.value)
    assert says in text and f"viser {viser.__version__}" in text and "server/live/viser_adapter.py" in text


def test_the_live_view_refuses_to_start_on_such_a_viser(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delattr(viser.ViserServer, "_run_garbage_collector")
    live = LiveView(db=None, hub=FrameHub())  # type: ignore[arg-type]
    with pytest.raises(ViserInternalsMoved, match="_run_garbage_collector"):
        live.start()
