"""A finished episode as files: a JSON trajectory, and a self-contained HTML replay.

The HTML is viser's own offline player: the episode is drawn step by step into a scene that no browser is
connected to, with a pause of dt between steps, and viser writes its client page with the recording inside
(no server, no network: it opens from disk). One such studio server per process draws one export at a time.
"""

from __future__ import annotations

import threading

import viser

from server.live import viser_adapter
from server.live.episodes import Recording
from server.live.scene import EpisodeScene, camera_for

EXPORT_EVERY = 1  # control steps per recorded frame: every step, so the replay is exact


class Exporter:
    def __init__(self) -> None:
        self._server: viser.ViserServer | None = None
        self._lock = threading.Lock()

    def html(self, rec: Recording) -> str:
        with self._lock:
            server = self._studio()
            server.scene.reset()
            viser_adapter.collect_garbage(server)  # drop the last export's removed nodes
            position, look_at = camera_for(rec.scenario)
            server.initial_camera.position = position
            server.initial_camera.look_at = look_at
            recording = server.get_scene_serializer()
            scene = EpisodeScene(server.scene)
            scene.begin(rec)
            dt = rec.trajectory.dt
            for j in range(1, rec.steps + 1, EXPORT_EVERY):
                recording.insert_sleep(dt * EXPORT_EVERY)
                scene.show(j)
            if rec.steps % EXPORT_EVERY:
                scene.show(rec.steps)
            page = recording.as_html()
            server.scene.reset()
            return page

    def stop(self) -> None:
        with self._lock:
            if self._server is not None:
                viser_adapter.stop_server(self._server)
                self._server = None

    def _studio(self) -> viser.ViserServer:
        if self._server is None:
            self._server = viser_adapter.start_server(host="127.0.0.1", port=0)
            self._server.scene.set_up_direction("+z")
        return self._server
