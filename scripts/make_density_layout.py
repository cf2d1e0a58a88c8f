"""Generate sim/presets/density-obstacles.json: the fixed obstacle list behind `dense` and `density`.

Run once; the output is checked in so that a preset is the same world on every machine. The list is nested:
the `density` preset with n obstacles uses the first n, so the sweep of figure 10 adds obstacles to one world
rather than drawing a new world at each count.

    python scripts/make_density_layout.py > sim/presets/density-obstacles.json
"""

import json
import math

import numpy as np

COUNT = 20  # the paper sweeps 0-20 obstacles (figure 10)
ARENA = 5.0
BAND = (1.1, 4.0)  # between the start band at the bottom and the destination at the top
RADIUS = (0.10, 0.20)
# Surface-to-surface gaps: the first 15 (the `dense` world) leave at least 0.5 m, room for the 0.30 m compact
# robot with 0.1 m to spare on each side; the last 5 fill in down to 0.3 m, barely the robot's width, the
# "too cluttered" end of figure 10.
GAPS = [0.5] * 15 + [0.3] * 5


def main() -> None:
    rng = np.random.default_rng(20090601)
    placed: list[tuple[float, float, float]] = []
    for _ in range(1_000_000):
        if len(placed) == COUNT:
            break
        gap = GAPS[len(placed)]
        r = float(rng.uniform(*RADIUS))
        x = float(rng.uniform(r + gap, ARENA - r - gap))
        y = float(rng.uniform(*BAND))
        if all(math.hypot(x - a, y - b) >= r + c + gap for a, b, c in placed):
            placed.append((x, y, r))
    else:
        raise SystemExit(f"placed only {len(placed)} of {COUNT} obstacles: loosen the constraints")
    obstacles = [{"shape": "circle", "x": round(x, 3), "y": round(y, 3), "radius_m": round(r, 3)} for x, y, r in placed]
    rows = ",\n".join("  " + json.dumps(o) for o in obstacles)
    print('{"obstacles": [\n' + rows + "\n]}")


if __name__ == "__main__":
    main()
