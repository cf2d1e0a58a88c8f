"""Training throughput with a viewer watching the run, against the same run unwatched (target: within 5%).

A real server with one worker (so the runs never compete with each other), workers at nice 0. Each repeat
trains the same experiment twice, once unwatched and once with a viewer connected through the dashboard's
port for the whole run (a websocket client that reads everything viser sends, as a browser would), in
alternating order. Throughput is the run's episodes over its own training time (started_at to finished_at).
The watched run's curve must equal the unwatched one's: watching changes nothing.

    .venv/bin/python benchmarks/live_watch_overhead.py --episodes 3000 --repeats 3
"""

from __future__ import annotations

import argparse
import asyncio
import shutil
import statistics
import tempfile
import threading
import time
from datetime import datetime
from pathlib import Path

import httpx
import viser
import websockets
from service_common import Server

SUBPROTOCOL = f"viser-v{viser.__version__}"


def camera() -> bytes:
    import msgspec
    from viser import _messages

    message = _messages.ViewerCameraMessage((1.0, 0.0, 0.0, 0.0), (2.5, -2.0, 5.0), 1.0, 0.01, 100.0, 480, 640,
                                            (2.5, 2.5, 0.0), (0.0, 0.0, 1.0))  # fmt: skip
    return msgspec.msgpack.encode(message.as_serializable_dict())


class Viewer(threading.Thread):
    """A viewer through the relay, reading every message until told to stop."""

    def __init__(self, url: str) -> None:
        super().__init__(daemon=True)
        self.url, self.bytes, self.messages = url, 0, 0
        self.stopping = threading.Event()

    def run(self) -> None:
        asyncio.run(self._watch())

    async def _watch(self) -> None:
        subprotocols = [websockets.Subprotocol(SUBPROTOCOL)]
        async with websockets.connect(self.url, subprotocols=subprotocols, max_size=None) as ws:
            await ws.send(camera())
            while not self.stopping.is_set():
                try:
                    data = await asyncio.wait_for(ws.recv(), 0.5)
                except TimeoutError:
                    continue
                self.bytes += len(data)
                self.messages += 1


def experiment(episodes: int, name: str) -> dict:
    return {"name": name, "scenario": {"preset": "dense"}, "learners": [{"kind": "neuroevolution"}],
            "episodes": episodes, "runs": 1, "seed": 3, "eval_every": 0}  # fmt: skip


def train(server: Server, episodes: int, watched: bool) -> tuple[float, list[float], dict]:
    client = httpx.Client(base_url=server.url, timeout=30)
    exp = client.post("/api/experiments", json=experiment(episodes, "watched" if watched else "unwatched")).json()
    viewer = None
    while True:
        runs = client.get(f"/api/experiments/{exp['id']}/runs").json()
        if runs[0]["status"] != "queued":
            break
        time.sleep(0.05)
    if watched:
        viewer = Viewer(server.url.replace("http://", "ws://") + f"/viser/run/{runs[0]['id']}")
        viewer.start()
    while client.get(f"/api/experiments/{exp['id']}").json()["status"] in ("queued", "running"):
        time.sleep(0.2)
    live = client.get("/api/live").json()
    if viewer is not None:
        viewer.stopping.set()
        viewer.join(5)
        live |= {"viewer_mb": viewer.bytes / 1e6, "viewer_messages": viewer.messages}
    run = client.get(f"/api/experiments/{exp['id']}/runs").json()[0]
    seconds = (datetime.fromisoformat(run["finished_at"]) - datetime.fromisoformat(run["started_at"])).total_seconds()
    curve = client.get(f"/api/experiments/{exp['id']}/curves", params={"runs": "true"}).json()
    values = curve["learners"][0]["run_values"][0]["values"]
    return episodes / seconds, values, live


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=3000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    data = Path(tempfile.mkdtemp(prefix="evonav-live-bench-"))
    server = Server(data, workers=1, worker_nice=0)
    rates: dict[bool, list[float]] = {False: [], True: []}
    try:
        for r in range(args.repeats):
            order = (False, True) if r % 2 == 0 else (True, False)
            curves = {}
            for watched in order:
                rate, curves[watched], live = train(server, args.episodes, watched)
                rates[watched].append(rate)
                extra = f"  frames so far {live['frames']}, dropped {live['dropped']}" if watched else ""
                if watched:
                    extra += f", viewer got {live['viewer_mb']:.1f} MB in {live['viewer_messages']} messages"
                print(
                    f"repeat {r}: {'watched  ' if watched else 'unwatched'} {rate:7.1f} episodes/s{extra}", flush=True
                )
            assert curves[True] == curves[False], "watching changed the run"
    finally:
        server.close()
        shutil.rmtree(data, ignore_errors=True)
    quiet, watched = statistics.median(rates[False]), statistics.median(rates[True])
    print(f"median unwatched {quiet:.1f} episodes/s, watched {watched:.1f} episodes/s: "
          f"watched / unwatched = {watched / quiet:.3f} ({100 * (watched / quiet - 1):+.1f}%)")  # fmt: skip


if __name__ == "__main__":
    main()
