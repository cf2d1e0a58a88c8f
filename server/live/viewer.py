"""The viser server of this process: started in the FastAPI lifespan, on 127.0.0.1, on a port of its own.

Browsers never reach it directly: relay.py serves its client through the dashboard's port and relays the
websocket here, adding the path the browser asked for (what to watch). Each client gets a `Session` on
connect and loses it on disconnect. The share button is hidden and the share requests are not served: they
would call a server outside this machine.
"""

from __future__ import annotations

import logging
import threading
import warnings
from typing import Any

import viser

from server.db.engine import Database
from server.live import viser_adapter
from server.live.hub import FrameHub
from server.live.session import Session
from server.live.targets import BadTarget, parse

log = logging.getLogger(__name__)

# A player may be between two steps when its browser leaves; what it sends then goes nowhere, as it should.
warnings.filterwarnings("ignore", message=r"Queued a \w+ on a closed connection", category=UserWarning)


class LiveView:
    def __init__(self, db: Database, hub: FrameHub, *, port: int = 0) -> None:
        self.db = db
        self.hub = hub
        self._port = port
        self._server: viser.ViserServer | None = None
        self._sessions: dict[int, Session] = {}
        self._gone: set[int] = set()  # disconnected before their connect callback ran (viser runs both on a pool)
        self._lock = threading.Lock()

    def start(self) -> None:
        server = viser_adapter.start_server(host="127.0.0.1", port=self._port, label="evonav")
        try:
            viser_adapter.check(server)  # a viser whose internals moved is refused here, saying which
        except viser_adapter.ViserInternalsMoved:
            viser_adapter.stop_server(server)
            raise
        server.gui.configure_theme(show_share_button=False, control_width="medium")
        viser_adapter.disable_sharing(server)
        server.on_client_connect(self._connected)
        server.on_client_disconnect(self._disconnected)
        server.scene.set_up_direction("+z")
        self._server = server

    def stop(self) -> None:
        with self._lock:
            sessions = list(self._sessions.values())
            self._sessions.clear()
        for session in sessions:
            session.close()
        if self._server is not None:
            viser_adapter.stop_server(self._server)
            self._server = None

    @property
    def port(self) -> int:
        assert self._server is not None, "the live view is not started"
        return self._server.get_port()

    @property
    def sessions(self) -> int:
        with self._lock:
            return len(self._sessions)

    # -- clients --------------------------------------------------------------------------------------------

    def _connected(self, client: Any) -> None:
        path = self._request_path(client.client_id)
        try:
            target = parse(path)
        except BadTarget as e:  # the relay checks paths first; this is someone on the internal port
            client.gui.add_markdown(f"**Nothing to show:** {e}")
            return
        session = Session(client, target, self.db, self.hub)
        with self._lock:
            if client.client_id in self._gone:
                self._gone.discard(client.client_id)
                return
            self._sessions[client.client_id] = session
        session.start()

    def _disconnected(self, client: Any) -> None:
        with self._lock:
            session = self._sessions.pop(client.client_id, None)
            if session is None:
                self._gone.add(client.client_id)
        if session is not None:
            session.close()

    def _request_path(self, client_id: int) -> str:
        # The relay puts the browser's target in the path of its upstream connection.
        assert self._server is not None
        return viser_adapter.request_path(self._server, client_id)
