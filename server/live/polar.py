"""The 2D polar plot of one step's 360 path qualities, as a small inline SVG for the viewer's panel.

An SVG string (about 5 KB) rather than a plotting widget: it is redrawn at the playback rate, and viser's
plotly element would re-serialise a figure and push plotly.js to every client for the same picture.
Path i points i degrees counter-clockwise from the robot's nose, which is up.
"""

from __future__ import annotations

import math

import numpy as np

from sim.policy import N_PATHS

SIZE = 220
_C = SIZE / 2
_R = SIZE / 2 - 18
_A = np.radians(np.arange(N_PATHS, dtype=np.float64))
# Nose up, counter-clockwise to the left: screen x = -sin, screen y = -cos.
_X, _Y = -np.sin(_A), -np.cos(_A)


def _point(r: float, angle_deg: float) -> tuple[float, float]:
    a = math.radians(angle_deg)
    return _C - r * math.sin(a), _C - r * math.cos(a)


def polar_svg(quality: np.ndarray | None, chosen: int | None = None, destination_deg: float | None = None) -> str:
    grid = "".join(
        f'<circle cx="{_C}" cy="{_C}" r="{_R * f:.1f}" fill="none" stroke="#ccc" stroke-width="1"/>'
        for f in (0.25, 0.5, 0.75, 1.0)
    )
    labels = "".join(
        f'<text x="{x:.1f}" y="{y:.1f}" font-size="10" fill="#888" text-anchor="middle" '
        f'dominant-baseline="middle">{a}°</text>'
        for a in (0, 90, 180, 270)
        for x, y in [_point(_R + 10, a)]
    )
    body = ""
    if quality is not None and np.isfinite(quality).any():
        q = np.clip(np.nan_to_num(np.asarray(quality, dtype=np.float64)), 0.0, 1.0) * _R
        pts = " ".join(f"{_C + r * x:.1f},{_C + r * y:.1f}" for r, x, y in zip(q, _X, _Y, strict=True))
        body += f'<polygon points="{pts}" fill="rgba(30,110,200,0.18)" stroke="#1e6ec8" stroke-width="1.5"/>'
    if destination_deg is not None:
        x, y = _point(_R, destination_deg)
        body += f'<line x1="{_C}" y1="{_C}" x2="{x:.1f}" y2="{y:.1f}" stroke="#28aa50" stroke-dasharray="4 3"/>'
    if chosen is not None:
        x, y = _point(_R, float(chosen))
        body += f'<line x1="{_C}" y1="{_C}" x2="{x:.1f}" y2="{y:.1f}" stroke="#111" stroke-width="2"/>'
    return (
        f'<svg xmlns="http://www.w3.org/2000/svg" width="100%" viewBox="0 0 {SIZE} {SIZE}" '
        f'role="img" aria-label="path qualities, polar">{grid}{labels}{body}</svg>'
    )
