"""The 3D scene of one viewer, to scale in metres (z up): the world once, then the robot step by step.

The world: floor, walls, obstacles, the destination with its goal radius, the start region (or start poses).
Per step: the robot with its heading; its trail (in chunks, so each step re-sends a few hundred bytes, not the
whole path); the sonar readings as measured (noisy ones too); the 360 path qualities as a closed polar ring
around the robot (radius grows with quality; a Catmull-Rom spline, about 4 KB a step); the chosen heading; and
the odometry's estimated pose as a ghost beside the true one when the two differ.

Every node lives under the client's own scene (viser's per-client scope), so viewers never see each other's.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from server.live.episodes import Recording
from sim.platform import Platform
from sim.policy import N_PATHS
from sim.scenario import Circle, Scenario

TRAIL_CHUNK = 64  # segments per trail node: a finished chunk is never sent again
RING_BASE_M = 0.05  # the ring's radius beyond the body at quality 0 ...
RING_SPAN_M = 0.45  # ... and how much further it reaches at quality 1
ODOMETRY_SHOWN_M = 0.01  # the estimated pose is drawn when it is this far from the true one (or turned 2 deg)
ODOMETRY_TURN_RAD = math.radians(2.0)
ROBOT_HEIGHT_M = 0.12
WALL_M = 0.04

FLOOR = (236, 236, 230)
WALL = (90, 90, 100)
OBSTACLE = (160, 110, 80)
GOAL = (40, 170, 80)
START = (70, 120, 220)
ROBOT = (230, 120, 30)
GHOST = (140, 140, 220)
TRAIL = (220, 60, 40)
RING = (30, 110, 200)
SONAR = (120, 40, 160)
CHOSEN = (20, 20, 20)


def _yaw(theta: float) -> tuple[float, float, float, float]:
    return (math.cos(theta / 2), 0.0, 0.0, math.sin(theta / 2))


def _ring_angles() -> tuple[np.ndarray, np.ndarray]:
    a = np.radians(np.arange(N_PATHS, dtype=np.float64))
    return np.cos(a), np.sin(a)


class EpisodeScene:
    """Draws recordings into one scene (`viser` SceneApi: a client's, or the exporter's)."""

    def __init__(self, scene: Any) -> None:
        self.scene = scene
        self._world_key: str | None = None
        self._world_nodes: list[Any] = []
        self._trail_nodes: list[Any] = []
        self._open = 0  # the first trail chunk that is not complete yet
        self._shown = -1  # last pose drawn
        self._cos, self._sin = _ring_angles()
        self._rec: Recording | None = None

    @property
    def world_key(self) -> str | None:
        return self._world_key

    # -- the world ------------------------------------------------------------------------------------------

    def world(self, scenario: Scenario, platform: Platform) -> None:
        """Draw the arena once per world (a new episode in the same world keeps it)."""
        key = scenario.model_dump_json() + platform.name
        if key == self._world_key:
            return
        self._world_key = key
        for node in self._world_nodes:
            node.remove()
        self._world_nodes = []
        sc = _Recorded(self.scene, self._world_nodes)
        w, h = scenario.arena.width_m, scenario.arena.height_m
        sc.add_box("/world/floor", FLOOR, (w, h, 0.01), position=(w / 2, h / 2, -0.005), cast_shadow=False)
        for i, (cx, cy, dx, dy) in enumerate(
            [(w / 2, -WALL_M / 2, w + 2 * WALL_M, WALL_M), (w / 2, h + WALL_M / 2, w + 2 * WALL_M, WALL_M),
             (-WALL_M / 2, h / 2, WALL_M, h), (w + WALL_M / 2, h / 2, WALL_M, h)]
        ):  # fmt: skip
            sc.add_box(f"/world/wall{i}", WALL, (dx, dy, 0.25), position=(cx, cy, 0.125))
        for i, ob in enumerate(scenario.obstacles):
            if isinstance(ob, Circle):
                sc.add_cylinder(f"/world/obstacle{i}", ob.radius_m, 0.3, OBSTACLE, position=(ob.x, ob.y, 0.15))
            else:
                sc.add_box(f"/world/obstacle{i}", OBSTACLE, (ob.side_m, ob.side_m, 0.3), position=(ob.x, ob.y, 0.15))
        d = scenario.destination
        sc.add_cylinder("/world/goal", scenario.goal_radius_m, 0.004, GOAL, opacity=0.45, position=(d.x, d.y, 0.002))
        sc.add_cylinder("/world/destination", 0.02, 0.4, GOAL, position=(d.x, d.y, 0.2))
        for i, r in enumerate(scenario.starts.regions):
            sc.add_box(
                f"/world/start{i}",
                START,
                (max(r.x_max - r.x_min, 0.02), max(r.y_max - r.y_min, 0.02), 0.003),
                opacity=0.3,
                position=((r.x_min + r.x_max) / 2, (r.y_min + r.y_max) / 2, 0.0015),
                cast_shadow=False,
            )
        for i, p in enumerate(scenario.starts.poses):
            sc.add_cylinder(f"/world/start{i}", 0.05, 0.003, START, opacity=0.5, position=(p.x, p.y, 0.0015))
            sc.add_label(f"/world/start{i}/label", p.label, position=(0.0, 0.0, 0.1))
        self._robot(platform)

    def _robot(self, platform: Platform) -> None:
        sc = self.scene
        self.robot = sc.add_frame("/robot", show_axes=False)
        if platform.footprint == "box":
            length = platform.length_front_m + platform.length_rear_m
            centre = (platform.length_front_m - platform.length_rear_m) / 2
            sc.add_box("/robot/body", ROBOT, (length, platform.width_m, ROBOT_HEIGHT_M),
                       position=(centre, 0.0, ROBOT_HEIGHT_M / 2))  # fmt: skip
            nose = platform.length_front_m
        else:
            sc.add_cylinder("/robot/body", platform.radius_m, ROBOT_HEIGHT_M, ROBOT,
                            position=(0.0, 0.0, ROBOT_HEIGHT_M / 2))  # fmt: skip
            nose = platform.radius_m
        z = ROBOT_HEIGHT_M + 0.005
        sc.add_line_segments("/robot/heading", np.array([[[0, 0, z], [nose, 0, z]]], np.float32), (20, 20, 20),
                             thickness=0.02)  # fmt: skip
        self._body_radius = platform.radius_m
        self._mounts = np.array([(s.x, s.y, math.radians(s.angle_deg)) for s in platform.sonar.sonars])
        n = len(self._mounts)
        self.sonar = sc.add_line_segments("/robot/sonar", np.zeros((n, 2, 3), np.float32), SONAR, thickness=0.008)
        self.ring = sc.add_spline_catmull_rom(
            "/robot/ring", self._ring_points(np.zeros(N_PATHS)), closed=True, thickness=0.01, color=RING
        )
        self.chosen = sc.add_line_segments(
            "/robot/chosen", np.array([[[0, 0, 0.03], [0.3, 0, 0.03]]], np.float32), CHOSEN, thickness=0.015
        )
        self.ghost = sc.add_frame("/odometry", show_axes=False, visible=False)
        sc.add_cylinder("/odometry/body", platform.radius_m, 0.02, GHOST, opacity=0.5, position=(0, 0, 0.01))
        sc.add_line_segments("/odometry/heading", np.array([[[0, 0, 0.025], [nose, 0, 0.025]]], np.float32), GHOST,
                             thickness=0.015)  # fmt: skip

    def _ring_points(self, quality: np.ndarray) -> np.ndarray:
        q = np.nan_to_num(np.clip(quality, 0.0, 1.0))
        r = self._body_radius + RING_BASE_M + RING_SPAN_M * q
        return np.stack([r * self._cos, r * self._sin, np.full(N_PATHS, 0.03)], axis=1).astype(np.float32)

    # -- an episode -----------------------------------------------------------------------------------------

    def begin(self, rec: Recording) -> None:
        """A new episode: the world (when it changed), an empty trail, the robot at its start."""
        self.world(rec.scenario, rec.platform)
        for node in self._trail_nodes:
            node.remove()
        self._trail_nodes = []
        self._open = 0
        self._shown = -1
        self._rec = rec
        self.show(0)

    def show(self, j: int) -> None:
        """The robot at pose j (0..T) with what it sensed there and the qualities it chose its next step by."""
        rec = self._rec
        assert rec is not None
        tr = rec.trajectory
        steps = tr.path.shape[0]
        j = max(0, min(j, steps))
        x, y, h = (float(v) for v in tr.true_pose[j])
        self.robot.position = (x, y, 0.0)
        self.robot.wxyz = _yaw(h)
        self._trail(j)
        if j >= 1:
            self.sonar.points = self._sonar_points(tr.sonar[j - 1])
        if j < steps:
            self.ring.points = self._ring_points(tr.quality[j])
            path = math.radians(float(tr.path[j]))
            reach = self._body_radius + 0.1 + 0.5 * float(tr.speed[j]) / max(rec.platform.max_speed_mps, 1e-9)
            self.chosen.points = np.array(
                [[[0, 0, 0.03], [reach * math.cos(path), reach * math.sin(path), 0.03]]], np.float32
            )
        ex, ey, eh = (float(v) for v in tr.estimated_pose[j])
        turned = abs((eh - h + math.pi) % (2 * math.pi) - math.pi)
        apart = math.hypot(ex - x, ey - y) > ODOMETRY_SHOWN_M or turned > ODOMETRY_TURN_RAD
        if apart:
            self.ghost.position = (ex, ey, 0.0)
            self.ghost.wxyz = _yaw(eh)
        if self.ghost.visible != apart:
            self.ghost.visible = apart
        self._shown = j

    def _sonar_points(self, readings: np.ndarray) -> np.ndarray:
        m = self._mounts
        r = np.asarray(readings, dtype=np.float64)
        start = np.stack([m[:, 0], m[:, 1], np.full(len(m), 0.08)], axis=1)
        end = start + np.stack([r * np.cos(m[:, 2]), r * np.sin(m[:, 2]), np.zeros(len(m))], axis=1)
        return np.stack([start, end], axis=1).astype(np.float32)

    def _trail(self, j: int) -> None:
        """Chunk c holds the segments from pose c*TRAIL_CHUNK on; only chunks not complete yet are sent."""
        tr = self._rec.trajectory
        if j < self._shown:  # stepped back (a restart): the trail starts again
            for node in self._trail_nodes:
                node.remove()
            self._trail_nodes, self._open = [], 0
        if j == 0:
            return
        last = (j - 1) // TRAIL_CHUNK
        for c in range(self._open, last + 1):
            a, b = c * TRAIL_CHUNK, min(j, (c + 1) * TRAIL_CHUNK)
            xy = tr.true_pose[a : b + 1, :2]
            pts = np.zeros((b - a, 2, 3), np.float32)
            pts[:, 0, :2], pts[:, 1, :2] = xy[:-1], xy[1:]
            pts[:, :, 2] = 0.01
            if c < len(self._trail_nodes):
                self._trail_nodes[c].points = pts
            else:
                self._trail_nodes.append(self.scene.add_line_segments(f"/trail/{c}", pts, TRAIL, thickness=0.012))
        self._open = last + 1 if j >= (last + 1) * TRAIL_CHUNK else last


class _Recorded:
    """A scene that remembers the nodes added through it (the world's, to remove them when it changes)."""

    def __init__(self, scene: Any, nodes: list[Any]) -> None:
        self._scene, self._nodes = scene, nodes

    def __getattr__(self, name: str) -> Any:
        add = getattr(self._scene, name)

        def recorded(*args: Any, **kwargs: Any) -> Any:
            node = add(*args, **kwargs)
            self._nodes.append(node)
            return node

        return recorded


def camera_for(scenario: Scenario) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """A view of the whole arena from above its near edge: (camera position, the point it looks at)."""
    w, h = scenario.arena.width_m, scenario.arena.height_m
    return (w / 2, -0.3 * h, 0.85 * max(w, h)), (w / 2, 0.45 * h, 0.0)
