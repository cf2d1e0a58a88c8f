"""The live view: episodes drawn in a viser 3D scene, served through the dashboard's own port.

One `viser.ViserServer` per server process listens on 127.0.0.1 (its own port, never exposed); the dashboard
serves viser's bundled client at `/viser/` and relays its websocket at `/viser` (relay.py). Each browser is
one viser client with a scene and a panel of its own (session.py): it says what it watches by the path it
connects to (targets.py), and everything it had is dropped when it disconnects.

Training runs about 1000x faster than real time, so watching a run means: its worker records an episode now
and then (only while someone watches), the server keeps the latest one per run (hub.py, latest wins), and the
viewer plays it at real-time speed, then the next. Replays drive a stored episode again exactly
(episodes.py); exports write one as JSON or as a self-contained HTML replay (exports.py).
"""
