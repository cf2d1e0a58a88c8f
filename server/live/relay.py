"""viser through the dashboard's port: its bundled client at /viser/ and its websocket relayed at /viser.

Only the dashboard's port needs to be open (Docker, reverse proxies). The page is viser's own single-file
client from the installed package (nothing from a CDN), served with no-cache so a viser upgrade is never
met by a stale page. The client connects to its page's address without the trailing slash, so the page
/viser/run/5/ opens the websocket /viser/run/5: the relay checks that path (targets.py), opens a connection
to the internal viser server with the same path and the client's `viser-v<version>` subprotocol, and copies
messages both ways until either side closes.
"""

from __future__ import annotations

import asyncio
import contextlib

import websockets
from fastapi import APIRouter, Request, WebSocket
from fastapi.responses import HTMLResponse, RedirectResponse
from starlette.websockets import WebSocketDisconnect, WebSocketState

from server.errors import NotFound
from server.live.targets import BadTarget, parse
from server.live.viser_adapter import SUBPROTOCOL, client_page

router = APIRouter(include_in_schema=False)

NO_CACHE = {"Cache-Control": "no-cache"}
MAX_MESSAGE = 64 * 1024 * 1024  # viser's own limit is 50 MB


@router.get("/viser")
def viser_root() -> RedirectResponse:
    return RedirectResponse("/viser/", status_code=307)


@router.get("/viser/", response_class=HTMLResponse)
@router.get("/viser/{target:path}", response_class=HTMLResponse)
def viser_page(request: Request, target: str = "") -> HTMLResponse:
    try:
        parse(target)
    except BadTarget as e:
        raise NotFound(f"/viser/{target}: {e}") from None
    if target and not target.endswith("/"):
        # The client derives its websocket from the page's address; without the slash it would lose a segment.
        raise NotFound(f"/viser/{target}: the live view's pages end with a slash (/viser/{target}/)")
    return HTMLResponse(client_page(), headers=NO_CACHE)


async def relay(websocket: WebSocket) -> None:
    target = websocket.path_params.get("target", "")
    offered = [p for p in websocket.scope.get("subprotocols", []) if p.startswith("viser-v")]
    if not offered:
        await websocket.close(code=1002, reason=f"the live view speaks the {SUBPROTOCOL} subprotocol")
        return
    try:
        parse(target)
    except BadTarget as e:
        await websocket.close(code=1008, reason=str(e)[:120])
        return
    port = websocket.app.state.live.port
    try:
        upstream = await websockets.connect(
            f"ws://127.0.0.1:{port}/{target}",
            subprotocols=[websockets.Subprotocol(offered[0])],
            max_size=MAX_MESSAGE,
            compression=None,
            open_timeout=10,
        )
    except (OSError, websockets.InvalidHandshake, TimeoutError):
        await websocket.close(code=1011, reason="the live view is not available")
        return
    await websocket.accept(subprotocol=upstream.subprotocol)
    async with upstream:
        down = asyncio.create_task(_downstream(websocket, upstream))
        up = asyncio.create_task(_upstream(websocket, upstream))
        done, pending = await asyncio.wait({down, up}, return_when=asyncio.FIRST_COMPLETED)
        for task in pending:
            task.cancel()
        await asyncio.gather(*pending, return_exceptions=True)
        code, reason = 1000, ""
        if upstream.close_code is not None and upstream.close_code != 1000:
            code, reason = upstream.close_code, upstream.close_reason or ""
    if websocket.client_state == WebSocketState.CONNECTED:
        with contextlib.suppress(RuntimeError, WebSocketDisconnect):
            await websocket.close(
                code=code if 1000 <= code < 5000 and code not in (1005, 1006) else 1011, reason=reason
            )


async def _downstream(websocket: WebSocket, upstream: websockets.ClientConnection) -> None:
    with contextlib.suppress(websockets.ConnectionClosed, WebSocketDisconnect, RuntimeError):
        async for message in upstream:
            if isinstance(message, bytes):
                await websocket.send_bytes(message)
            else:
                await websocket.send_text(message)


async def _upstream(websocket: WebSocket, upstream: websockets.ClientConnection) -> None:
    with contextlib.suppress(websockets.ConnectionClosed, WebSocketDisconnect, RuntimeError):
        while True:
            message = await websocket.receive()
            if message["type"] == "websocket.disconnect":
                return
            if message.get("bytes") is not None:
                await upstream.send(message["bytes"])
            elif message.get("text") is not None:
                await upstream.send(message["text"])


router.add_api_websocket_route("/viser", relay)
router.add_api_websocket_route("/viser/{target:path}", relay)
