"""A real viser client for the tests, without a browser: a websocket through the dashboard's port.

It speaks viser's protocol as its own client does (viser/infra/_infra.py): the `viser-v<version>` subprotocol,
a camera message first (viser counts a client as connected after its first camera), and server messages in
windows: [8 bytes msgpack length][8 bytes compressed length][zstd msgpack][8-aligned raw buffers].
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import time
from collections.abc import Callable
from typing import Any

import msgspec
import numpy as np
import viser
import websockets
import zstandard
from viser import _messages

SUBPROTOCOL = f"viser-v{viser.__version__}"


def run(coro: Any) -> Any:
    """asyncio.run in a thread of its own, so it works even where a loop is running (Playwright's sync API)."""
    with concurrent.futures.ThreadPoolExecutor(1) as pool:
        return pool.submit(asyncio.run, coro).result()


def decode_window(data: bytes) -> list[dict[str, Any]]:
    """The messages of one window, with binary placeholders replaced by numpy arrays."""
    inner_size = int.from_bytes(data[:8], "little")
    compressed_size = int.from_bytes(data[8:16], "little")
    inner = zstandard.ZstdDecompressor().decompress(data[16 : 16 + compressed_size], max_output_size=inner_size)
    payload = msgspec.msgpack.decode(inner)
    buffers = []
    offset = 16 + compressed_size
    for n in payload["binaryBufferLengths"]:
        offset += (8 - offset % 8) % 8
        buffers.append(data[offset : offset + n])
        offset += n

    def resolve(value: Any) -> Any:
        if isinstance(value, dict):
            if "__binary_index" in value and "dtype" in value:
                return np.frombuffer(buffers[value["__binary_index"]], dtype=np.dtype(value["dtype"]))
            return {k: resolve(v) for k, v in value.items()}
        if isinstance(value, list | tuple):
            return [resolve(v) for v in value]
        return value

    return [resolve(m) for m in payload["messages"]]


def camera_message() -> bytes:
    message = _messages.ViewerCameraMessage(
        wxyz=(1.0, 0.0, 0.0, 0.0),
        position=(2.5, -2.0, 5.0),
        fov=1.0,
        near=0.01,
        far=100.0,
        image_height=480,
        image_width=640,
        look_at=(2.5, 2.5, 0.0),
        up_direction=(0.0, 0.0, 1.0),
    )
    return msgspec.msgpack.encode(message.as_serializable_dict())


class Recorder:
    """Everything a client received, by message type."""

    def __init__(self) -> None:
        self.messages: list[dict[str, Any]] = []

    def of(self, kind: str, name: str | None = None) -> list[dict[str, Any]]:
        return [m for m in self.messages if m["type"] == kind and (name is None or m.get("name") == name)]

    def panel_text(self) -> str:
        """Every text the panel's markdown showed (created, then updated)."""
        texts = [str(m["props"].get("_markdown", "")) for m in self.of("GuiMarkdownMessage")]
        texts += [str(m["updates"]["_markdown"]) for m in self.of("GuiUpdateMessage") if "_markdown" in m["updates"]]
        return "\n".join(texts)

    def updates(self, name: str, prop: str) -> list[Any]:
        """Values a scene node's property took: from its creation and from its prop updates."""
        out = []
        for m in self.messages:
            if m.get("name") != name:
                continue
            if m["type"] == "SceneNodeUpdateMessage" and prop in m.get("updates", {}):
                out.append(m["updates"][prop])
            elif prop in m.get("props", {}) and m["type"].endswith("Message"):
                out.append(m["props"][prop])
            elif prop in m and m["type"].startswith("Set"):
                out.append(m[prop])
        return out


async def watch(
    url: str, *, until: Callable[[Recorder], bool], timeout: float, subprotocol: str = SUBPROTOCOL
) -> Recorder:
    """Connect to `url` (ws://.../viser/...), receive until `until(recorder)` or `timeout` s, then close."""
    rec = Recorder()
    async with websockets.connect(url, subprotocols=[websockets.Subprotocol(subprotocol)], max_size=None) as ws:
        assert ws.subprotocol == subprotocol
        await ws.send(camera_message())
        deadline = time.monotonic() + timeout
        while not until(rec):
            left = deadline - time.monotonic()
            if left <= 0:
                break
            try:
                data = await asyncio.wait_for(ws.recv(), left)
            except TimeoutError:
                break
            if isinstance(data, bytes):
                rec.messages.extend(decode_window(data))
    return rec
