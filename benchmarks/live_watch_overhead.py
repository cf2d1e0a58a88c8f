"""Training throughput with a viewer watching the run, against the same run unwatched (target: within 5%).

A real server with one worker (so the runs never compete with each other), workers at nice 0. Each repeat
trains the same experiment twice, once unwatched and once with a viewer connected through the dashboard's
port for the whole run (a websocket client that reads everything viser sends, as a browser would), in
alternating order. Throughput is measured two ways: the run's episodes over its own training time
(started_at to finished_at: wall time, which on a shared machine also measures the neighbours), and its
episodes per CPU second of its worker process (read from /proc while it trains: the training's own work,
which a viewer must not slow down). The server process's CPU per second of training is printed too: the
viewer's playback, the relay and the frames cost the server, not the worker. The watched run's curve must
equal the unwatched one's: watching changes nothing.

    .venv/bin/python benchmarks/live_watch_overhead.py --episodes 3000 --repeats 3
"""

from __future__ import annotations

import argparse
import asyncio
import os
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


def cpu_s(pid: int) -> float | None:
    """utime + stime of a process, in seconds (None once it has gone)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
    except FileNotFoundError:
        return None
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def train(server: Server, episodes: int, watched: bool) -> tuple[float, float, float, list[float], dict]:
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
    samples = []  # (episodes done, worker CPU s, server CPU s, wall s) while it trains
    while client.get(f"/api/experiments/{exp['id']}").json()["status"] in ("queued", "running"):
        run = client.get(f"/api/experiments/{exp['id']}/runs").json()[0]
        worker = cpu_s(run["worker_pid"]) if run["worker_pid"] else None
        if worker is not None and run["status"] == "running":
            samples.append((run["episodes_done"], worker, cpu_s(server.process.pid), time.monotonic()))
        time.sleep(0.5)
    (e0, w0, s0, t0), (e1, w1, s1, t1) = samples[1], samples[-1]  # the first sample may precede the first point
    live = client.get("/api/live").json()
    if viewer is not None:
        viewer.stopping.set()
        viewer.join(5)
        live |= {"viewer_mb": viewer.bytes / 1e6, "viewer_messages": viewer.messages}
    run = client.get(f"/api/experiments/{exp['id']}/runs").json()[0]
    seconds = (datetime.fromisoformat(run["finished_at"]) - datetime.fromisoformat(run["started_at"])).total_seconds()
    curve = client.get(f"/api/experiments/{exp['id']}/curves", params={"runs": "true"}).json()
    values = curve["learners"][0]["run_values"][0]["values"]
    return episodes / seconds, (e1 - e0) / (w1 - w0), (s1 - s0) / (t1 - t0), values, live


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=3000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    data = Path(tempfile.mkdtemp(prefix="evonav-live-bench-"))
    server = Server(data, workers=1, worker_nice=0)
    rates: dict[bool, list[float]] = {False: [], True: []}
    per_cpu: dict[bool, list[float]] = {False: [], True: []}
    server_cpu: dict[bool, list[float]] = {False: [], True: []}
    try:
        for r in range(args.repeats):
            order = (False, True) if r % 2 == 0 else (True, False)
            curves = {}
            for watched in order:
                rate, cpu_rate, server_load, curves[watched], live = train(server, args.episodes, watched)
                rates[watched].append(rate)
                per_cpu[watched].append(cpu_rate)
                server_cpu[watched].append(server_load)
                extra = f"  frames so far {live['frames']}, dropped {live['dropped']}" if watched else ""
                if watched:
                    extra += f", viewer got {live['viewer_mb']:.1f} MB in {live['viewer_messages']} messages"
                kind = "watched  " if watched else "unwatched"
                line = f"{rate:7.1f} episodes/s wall, {cpu_rate:7.1f} per worker CPU s"
                line += f", server CPU {100 * server_load:4.1f}%"
                print(f"repeat {r}: {kind} {line}{extra}", flush=True)
            assert curves[True] == curves[False], "watching changed the run"
    finally:
        server.close()
        shutil.rmtree(data, ignore_errors=True)
    for name, values in (("wall", rates), ("per worker CPU second", per_cpu)):
        quiet, watched = statistics.median(values[False]), statistics.median(values[True])
        print(f"{name}: median unwatched {quiet:.1f} episodes/s, watched {watched:.1f}: "
              f"watched / unwatched = {watched / quiet:.3f} ({100 * (watched / quiet - 1):+.1f}%)")  # fmt: skip
    print(f"server CPU while training: median {100 * statistics.median(server_cpu[False]):.1f}% of a core "
          f"unwatched, {100 * statistics.median(server_cpu[True]):.1f}% watched")  # fmt: skip


if __name__ == "__main__":
    main()
