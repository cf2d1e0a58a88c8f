"""Navigation metrics of one episode beyond the objective: SPL (success weighted by path length).

SPL (Anderson et al. 2018, "On evaluation of embodied navigation agents") scores an episode
S * l / max(p, l): S is 1 when the robot reached the destination, l the shortest path from the start to the
goal, p the path the robot drove. Over episodes it rewards reaching the goal and doing so without detours.

Here l is the straight line from the start to the edge of the goal circle (the objective's d_best), not a
shortest path around the obstacles: no such path is computed. Every path around obstacles is at least as long
as the straight line, so this SPL is a lower bound of the SPL with true shortest paths; in worlds where the
straight line is blocked (fence, dense) it charges a detour the world forces as if it were the robot's.
"""

from __future__ import annotations


def spl(reached: bool, shortest_m: float, path_length_m: float) -> float:
    """S * l / max(p, l); an episode that starts inside the goal circle (l = 0) and reaches it scores 1."""
    if not reached:
        return 0.0
    if shortest_m <= 0.0:
        return 1.0
    return shortest_m / max(path_length_m, shortest_m)
