"""The live view through the dashboard's port: a real server, a real websocket client through the relay.

Replays of stored episodes and networks stream their episode (the robot walks the stored trajectory, the ring
and the sonar change), the exports hold the episode, and closed clients leave nothing behind.
"""

from __future__ import annotations

import asyncio
import base64
import io
import json
import re
import time
from typing import Any

import msgspec
import numpy as np
import pytest
import websockets
import zstandard
from server_harness import LiveServer, wait_until
from viser_client import SUBPROTOCOL, Recorder, watch
from viser_client import run as arun


def ws_url(server: LiveServer, path: str) -> str:
    return server.url.replace("http://", "ws://") + path


def run_of(server: LiveServer, experiment: dict[str, Any], kind: str) -> dict[str, Any]:
    return next(r for r in server.runs(experiment["id"]) if r["kind"] == kind)


def positions(rec: Recorder) -> np.ndarray:
    return np.array([p[:2] for p in rec.updates("/robot", "position")], dtype=np.float64)


def test_the_page_is_viser_s_own_client_served_without_caching(trained: tuple[LiveServer, dict]) -> None:
    server, _ = trained
    for path in ("/viser/", "/viser/run/1/", "/viser/run/1/episode/3/", "/viser/network/1/preset/lab/"):
        r = server.get(path)
        assert r.status_code == 200, path
        assert r.headers["cache-control"] == "no-cache"
        assert r.headers["content-type"].startswith("text/html")
        assert b"<html" in r.content[:200]
        # Offline: the page loads no script or style from anywhere else.
        assert not re.search(rb"<script[^>]+src=[\"']https?://", r.content)
    assert server.get("/viser", follow_redirects=False).headers["location"] == "/viser/"
    bad = server.get("/viser/run/abc/")
    assert bad.status_code == 404 and "not an integer" in bad.json()["detail"]
    assert "end with a slash" in server.get("/viser/run/1").json()["detail"]


def test_the_relay_keeps_viser_s_subprotocol_and_refuses_others(trained: tuple[LiveServer, dict]) -> None:
    server, _ = trained

    async def handshake(subprotocols: list[str], path: str = "/viser") -> tuple[str | None, int | None]:
        try:
            async with websockets.connect(ws_url(server, path), subprotocols=subprotocols, open_timeout=10) as ws:
                try:
                    await asyncio.wait_for(ws.recv(), 10)
                except websockets.ConnectionClosed:
                    return ws.subprotocol, ws.close_code
                return ws.subprotocol, None
        except websockets.InvalidStatus as e:
            return None, e.response.status_code

    assert arun(handshake([SUBPROTOCOL])) == (SUBPROTOCOL, None)
    assert arun(handshake(["chat"]))[1] in (403, 1002)
    assert arun(handshake([SUBPROTOCOL], "/viser/run/nope"))[1] in (403, 1008)
    # A client of another viser version is turned away by viser itself, through the relay.
    assert arun(handshake(["viser-v0.0.1"]))[1] == 1002


def test_replaying_a_stored_episode_streams_that_episode(trained: tuple[LiveServer, dict]) -> None:
    server, exp = trained
    run = run_of(server, exp, "neuroevolution")
    k = 5
    stored = server.get(f"/api/runs/{run['id']}/episodes/{k}/trajectory.json").json()
    true_xy = np.array(stored["trajectory"]["true_pose"])[:, :2]
    rec = arun(
        watch(ws_url(server, f"/viser/run/{run['id']}/episode/{k}"), until=lambda r: len(positions(r)) > 15, timeout=30)
    )
    xy = positions(rec)
    assert len(xy) > 15, [m["type"] for m in rec.messages][:50]
    # Every pose the viewer showed is one of the stored episode's poses, in order, starting from its start.
    index = [int(np.argmin(np.hypot(*(true_xy - p).T))) for p in xy]
    assert np.allclose(xy, true_xy[index], atol=1e-6)
    assert index[0] == 0 and index == sorted(index) and index[-1] > 10
    # The ring of path qualities and the sonar readings change as it plays.
    rings = rec.updates("/robot/ring", "points")
    sonar = rec.updates("/robot/sonar", "points")
    assert len(rings) > 10 and len({np.asarray(r).tobytes() for r in rings}) > 5
    assert len({np.asarray(s).tobytes() for s in sonar}) > 5
    # The world is drawn to scale: the arena's floor, every obstacle, the goal.
    scenario = stored["scenario"]
    boxes = {m["name"] for m in rec.of("BoxMessage")} | {m["name"] for m in rec.of("CylinderMessage")}
    assert {"/world/floor", "/world/goal"} <= boxes
    assert sum(n.startswith("/world/obstacle") for n in boxes) == len(scenario["obstacles"])
    # viser's share button calls a server outside this machine: it is hidden.
    assert rec.of("ThemeConfigurationMessage")[-1]["show_share_button"] is False
    panel = rec.panel_text()
    assert f"**Episode** {k}" in panel and "**Learner** neuroevolution" in panel and "Objective so far" in panel


def test_the_exports_download_and_hold_the_episode(trained: tuple[LiveServer, dict]) -> None:
    server, exp = trained
    curves = server.get(f"/api/experiments/{exp['id']}/curves", params={"runs": "true"}).json()
    for kind in ("neuroevolution", "policy-gradient", "random", "rule-based"):
        run = run_of(server, exp, kind)
        curve = next(c for c in curves["learners"] if c["kind"] == kind)["run_values"][0]["values"]
        for k in (0, 7):
            r = server.get(f"/api/runs/{run['id']}/episodes/{k}/trajectory.json")
            assert r.status_code == 200 and r.headers["content-type"] == "application/json"
            assert r.headers["content-disposition"].startswith("attachment; filename=")
            episode = r.json()
            # Replayed exactly: the objective is the learning curve's point for that episode.
            assert episode["result"]["objective"] == curve[k], (kind, k)
            tr = episode["trajectory"]
            steps = episode["result"]["steps"]
            assert len(tr["true_pose"]) == len(tr["estimated_pose"]) == steps + 1
            assert len(tr["quality"]) == len(tr["sonar"]) == len(tr["path"]) == steps
            assert len(tr["quality"][0]) == 360
            assert episode["caption"]["episode"] == k and episode["caption"]["learner"] == kind
            assert episode["replay"]["noise_level"] == pytest.approx(0.05)

    run = run_of(server, exp, "neuroevolution")
    page = server.get(f"/api/runs/{run['id']}/episodes/3/replay.html")
    assert page.status_code == 200 and page.headers["content-type"].startswith("text/html")
    assert page.headers["content-disposition"].endswith('.html"')
    html = page.text
    assert not re.search(r"<script[^>]+src=[\"']https?://", html)  # self-contained
    embedded = re.search(r'window.__VISER_EMBED_DATA__="([^"]+)"', html)
    assert embedded is not None
    messages, duration = _viser_recording(base64.b64decode(embedded.group(1)))
    episode = server.get(f"/api/runs/{run['id']}/episodes/3/trajectory.json").json()
    steps = episode["result"]["steps"]
    assert duration == pytest.approx(steps * episode["trajectory"]["dt"])
    shown = np.array(
        [m["position"][:2] for _, m in messages if m.get("name") == "/robot" and m["type"] == "SetPositionMessage"]
    )
    # The stored poses in order, from the start to the end (viser skips a position equal to the last one,
    # which a robot turning in place or pressed against an obstacle sends).
    true_xy = np.array(episode["trajectory"]["true_pose"])[:, :2]
    index = [int(np.argmin(np.hypot(*(true_xy - p).T))) for p in shown]
    assert np.allclose(shown, true_xy[index]) and index == sorted(index)
    assert index[0] == 0 and np.allclose(shown[-1], true_xy[-1])
    assert len(shown) >= 0.9 * len(np.unique(true_xy, axis=0))


def _viser_recording(blob: bytes) -> tuple[list[tuple[float, dict]], float]:
    """Decode viser's .viser format (viser/infra/_infra.py StateSerializer.serialize)."""
    inner_size = int.from_bytes(blob[:8], "little")
    reader = zstandard.ZstdDecompressor().stream_reader(io.BytesIO(blob[8:]))
    inner = reader.read(inner_size)
    n = int.from_bytes(inner[:8], "little")
    payload = msgspec.msgpack.decode(inner[8 : 8 + n])
    return [(t, m) for t, m in payload["messages"]], payload["durationSeconds"]


def test_replaying_a_network_on_another_preset_and_platform(trained: tuple[LiveServer, dict]) -> None:
    server, exp = trained
    network = run_of(server, exp, "neuroevolution")["network_id"]
    r = server.get(f"/api/networks/{network}/replay", params={"preset": "lab", "platform": "compact", "seed": 2})
    assert r.status_code == 200
    episode = r.json()
    assert episode["scenario"]["name"] == "lab" and episode["platform"] == "compact"
    assert episode["caption"]["network_id"] == network
    again = server.get(f"/api/networks/{network}/replay", params={"preset": "lab", "platform": "compact", "seed": 2})
    assert again.json()["trajectory"] == episode["trajectory"]  # the seed fixes the start and the noise

    lab_xy = np.array(episode["trajectory"]["true_pose"])[:, :2]
    rec = arun(
        watch(
            ws_url(server, f"/viser/network/{network}/preset/lab/platform/compact/seed/2"),
            until=lambda r: len(positions(r)) > 8,
            timeout=30,
        )
    )
    xy = positions(rec)
    assert len(xy) > 8 and np.allclose(xy[0], lab_xy[0])
    bad = server.get(f"/api/networks/{network}/replay", params={"preset": "lab", "obstacles": 3})
    assert bad.status_code == 422 and "density" in bad.text
    assert server.get("/api/networks/999/replay").status_code == 404
    assert server.get(f"/api/runs/{run_of(server, exp, 'random')['id']}/episodes/99").status_code == 404


def test_several_viewers_at_once_and_nothing_left_when_they_close(trained: tuple[LiveServer, dict]) -> None:
    server, exp = trained
    run = run_of(server, exp, "rule-based")

    async def three() -> list[Recorder]:
        urls = [f"/viser/run/{run['id']}/episode/{k}" for k in (1, 2)] + [f"/viser/run/{run['id']}"]
        return await asyncio.gather(
            *(watch(ws_url(server, u), until=lambda r: len(positions(r)) > 5, timeout=30) for u in urls)
        )

    recs = arun(three())
    assert all(len(positions(r)) > 5 for r in recs)
    # Each viewer drew its own episode: their starts differ.
    assert not np.allclose(positions(recs[0])[0], positions(recs[1])[0])
    wait_until(lambda: server.get("/api/live").json()["viewers"] == 0, 15, "the viewers' sessions to end")
    state = server.get("/api/live").json()
    assert state["watched_runs"] == []


def test_a_finished_run_shows_its_last_episode(trained: tuple[LiveServer, dict]) -> None:
    server, exp = trained
    run = run_of(server, exp, "policy-gradient")
    last = server.get(f"/api/runs/{run['id']}/episodes/{run['episodes'] - 1}/trajectory.json").json()
    rec = arun(watch(ws_url(server, f"/viser/run/{run['id']}"), until=lambda r: len(positions(r)) > 3, timeout=30))
    assert np.allclose(positions(rec)[0], np.array(last["trajectory"]["true_pose"])[0, :2])


def test_episode_info_links_the_viewer_and_the_downloads(trained: tuple[LiveServer, dict]) -> None:
    server, exp = trained
    run = run_of(server, exp, "policy-gradient")
    info = server.get(f"/api/runs/{run['id']}/episodes/2").json()
    assert info["viewer"] == f"/viser/run/{run['id']}/episode/2/"
    assert len(info["network"]) == 41 and info["stochastic"] is True
    assert info["seed"] == run["seed"]
    for link in info["downloads"].values():
        assert server.get(link).status_code == 200
    assert json.loads(server.get(info["downloads"]["json"]).text)["caption"]["run_id"] == run["id"]
    assert server.get(f"/api/runs/{run['id']}/episodes/-1").status_code == 422
    _ = time  # noqa: F841
