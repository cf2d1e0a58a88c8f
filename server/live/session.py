"""One viewer: a browser's own scene and panel, and the player that walks recorded episodes at real time.

A session belongs to one viser client. Its thread asks its source for an episode (a watched run's latest
frame, or a stored episode or network replayed), plays it at the chosen speed (1x is real time: one control
step every dt seconds), and then takes the next. Everything it made (scene, panel, thread, its watch on a run)
goes when the browser goes: `close` is called on disconnect.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from typing import Any

import numpy as np
from sqlalchemy import select

from server.db.engine import Database
from server.db.models import RunRecord
from server.errors import NotFound, ServiceError
from server.live import episodes
from server.live.episodes import Recording
from server.live.hub import FrameHub
from server.live.polar import polar_svg
from server.live.scene import EpisodeScene, camera_for
from server.live.targets import Target
from server.status import TERMINAL, Status

log = logging.getLogger(__name__)

RENDER_S = 0.05  # at most 20 scene updates a second, whatever the speed
WAIT_S = 0.5  # how often a waiting session looks again (for a frame, a run to start, its own closing)
PAUSE_AFTER_S = 1.5  # the end of an episode stays on screen this long before the next one
SPEEDS = ("1x", "2x", "4x", "8x", "16x")


class Session:
    def __init__(self, client: Any, target: Target, db: Database, hub: FrameHub) -> None:
        self.client = client
        self.target = target
        self.db = db
        self.hub = hub
        self.scene = EpisodeScene(client.scene)
        self.speed = 1.0
        self.playing = True
        self._closed = threading.Event()
        self._jump = threading.Event()
        self._restart = threading.Event()
        self._wake = threading.Event()
        self._watching: int | None = None
        self.played = 0  # episodes played to their end or left for a newer one
        self._gui()
        self._thread = threading.Thread(target=self._main, name=f"evonav-live-{client.client_id}", daemon=True)

    # -- the panel ------------------------------------------------------------------------------------------

    def _gui(self) -> None:
        gui = self.client.gui
        self.caption = gui.add_markdown("Connecting…")
        self.stats = gui.add_markdown("")
        self.polar = gui.add_html(polar_svg(None))
        self.play_button = gui.add_button("Pause")
        self.speed_buttons = gui.add_button_group("Playback", SPEEDS)
        self.latest_button = gui.add_button("Jump to latest episode", visible=self.target.kind in ("run", "latest"))
        self.restart_button = gui.add_button("Play again")

        @self.play_button.on_click
        def _(_: Any) -> None:
            self.playing = not self.playing
            self.play_button.label = "Pause" if self.playing else "Play"
            self._wake.set()

        @self.speed_buttons.on_click
        def _(event: Any) -> None:
            self.speed = float(event.target.value.rstrip("x"))

        @self.latest_button.on_click
        def _(_: Any) -> None:
            self._jump.set()
            self._wake.set()

        @self.restart_button.on_click
        def _(_: Any) -> None:
            self._restart.set()
            self.playing = True
            self.play_button.label = "Pause"
            self._wake.set()

    def _say(self, status: str, rec: Recording | None = None) -> None:
        lines = rec.caption.lines() if rec is not None else []
        self.caption.content = "  \n".join([*lines, f"*{status}*"])

    # -- life -----------------------------------------------------------------------------------------------

    def start(self) -> None:
        self._thread.start()

    def close(self) -> None:
        self._closed.set()
        self._wake.set()
        self.hub.wake()
        if threading.current_thread() is not self._thread:
            self._thread.join(5.0)

    @property
    def closed(self) -> bool:
        return self._closed.is_set()

    def _main(self) -> None:
        try:
            if self.target.kind in ("run", "latest"):
                self._watch()
            else:
                self._replay()
        except ServiceError as e:
            self._say(e.detail)
        except Exception:
            if not self.closed:
                log.exception("the live view of %s failed", self.target.path() or "the latest run")
                self._say("the live view failed; see the server log")
        finally:
            if self._watching is not None:
                self.hub.unwatch(self._watching)
                self._watching = None

    # -- sources --------------------------------------------------------------------------------------------

    def _replay(self) -> None:
        self._say("preparing the replay…")
        with self.db.read() as s:
            if self.target.kind == "episode":
                ctx = episodes.run_context(s, self.target.run_id)
                replay = episodes.stored_replay(s, self.target.run_id, self.target.episode)
            else:
                rec = episodes.replay_network(s, self.target)
        if self.target.kind == "episode":
            rec = episodes.replay_episode(ctx, replay)
        status = "replay of a stored episode" if self.target.kind == "episode" else "replay of a stored network"
        while not self.closed:
            self._play(rec, status)
            self.playing = False
            self.play_button.label = "Play"
            while not self.closed and not self._restart.is_set() and not self.playing:
                self._wake.wait(WAIT_S)
                self._wake.clear()
            self.playing = True
            self.play_button.label = "Pause"

    def _watch(self) -> None:
        run_id = self.target.run_id
        while run_id is None and not self.closed:
            run_id = self._newest_running()
            if run_id is None:
                self._say("waiting for a run to train")
                self._wake.wait(2.0)
                self._wake.clear()
        if self.closed:
            return
        with self.db.read() as s:
            ctx = episodes.run_context(s, run_id)
        self._watching = run_id
        self.hub.watch(run_id)
        serial = 0
        replayed: int | None = None
        while not self.closed:
            latest = self.hub.newer(run_id, serial, WAIT_S)
            if latest is not None:
                serial = latest.serial
                self._jump.clear()
                self._play(episodes.from_frame(ctx, latest.frame, latest.serial), "live: the run is training")
                continue
            status, last = self._run_state(run_id)
            if status in TERMINAL and last is not None:
                if replayed != last or self._restart.is_set() or self._jump.is_set():
                    self._jump.clear()
                    with self.db.read() as s:
                        replay = episodes.stored_replay(s, run_id, last)
                    replayed = last
                    self._play(episodes.replay_episode(ctx, replay), f"the run is {status}: its last episode")
            elif status in TERMINAL:
                self._say(f"the run is {status}; it has no stored episode to show", None)
            elif status == Status.queued:
                self._say("the run is queued: it will show when it trains")
            elif serial == 0:
                self._say("the run is training: its worker is recording an episode for this view")

    def _newest_running(self) -> int | None:
        with self.db.read() as s:
            return s.scalar(
                select(RunRecord.id).where(RunRecord.status == Status.running).order_by(RunRecord.id.desc()).limit(1)
            )

    def _run_state(self, run_id: int) -> tuple[str, int | None]:
        with self.db.read() as s:
            run = s.get(RunRecord, run_id)
            if run is None:
                raise NotFound(f"run {run_id} was deleted")
            return run.status, episodes.last_stored_episode(s, run_id)

    # -- playing --------------------------------------------------------------------------------------------

    def _play(self, rec: Recording, status: str) -> None:
        """Walk `rec` at real time x speed; returns at its end, or early on a jump, a restart or closing."""
        self._restart.clear()
        world = self.scene.world_key
        with self.client.atomic():
            self.scene.begin(rec)
        if self.scene.world_key != world:  # a new world: look at all of it
            position, look_at = camera_for(rec.scenario)
            with self.client.atomic():
                self.client.camera.up_direction = (0.0, 0.0, 1.0)
                self.client.camera.position = position
                self.client.camera.look_at = look_at
        self._say(status, rec)
        steps = rec.steps
        dt = rec.trajectory.dt
        position = 0.0
        last = time.monotonic()
        shown = -1
        while not self.closed:
            now = time.monotonic()
            if self.playing:
                position += (now - last) * self.speed / dt
            last = now
            if self._restart.is_set():
                self._restart.clear()
                position, shown = 0.0, -1
            if self._jump.is_set() and self.target.kind in ("run", "latest"):
                self.played += 1
                return
            j = min(int(position), steps)
            if j != shown:
                with self.client.atomic():
                    self.scene.show(j)
                    self._panel(rec, j)
                shown = j
            if j >= steps:
                self.played += 1
                self._wake.wait(PAUSE_AFTER_S)
                self._wake.clear()
                return
            self._wake.wait(RENDER_S)
            self._wake.clear()

    def _panel(self, rec: Recording, j: int) -> None:
        now = episodes.objective_so_far(rec, j)
        tr = rec.trajectory
        steps = rec.steps
        rows = [
            f"**Time** {now['time_s']:.1f} s of {steps * tr.dt:.1f} s · step {j}/{steps}",
            f"**Robot speed** {now['speed_mps']:.2f} m/s · playing at {self.speed:g}x",
            f"**Collision time** {now['collision_time_s']:.1f} s",
            f"**Objective so far** {now['objective']:.2f}",
        ]
        if j >= steps:
            s = rec.summary
            rows.append(
                f"**Objective at the end** {s['objective']:.2f} ({'reached' if s['reached'] else 'not reached'})"
            )
        self.stats.content = "  \n".join(rows)
        quality = tr.quality[j] if j < steps else None
        chosen = int(tr.path[j]) if j < steps else None
        ex, ey, eh = (float(v) for v in tr.estimated_pose[j])
        d = rec.scenario.destination
        bearing = math.degrees(math.atan2(d.y - ey, d.x - ex) - eh) % 360.0
        self.polar.content = polar_svg(None if quality is None else np.asarray(quality), chosen, bearing)
