"""RGB frames of a SILP state: the arm, the obstacle, the goal and the workspace, seen from
above (left half) and from the side (right half), for gymnasium's ``render_mode="rgb_array"``
(video recorders) and quick looks. Orthographic, numpy only; no window, no OpenGL.

Frame layout (``WIDTH`` x ``HEIGHT`` pixels, 320 x 240): two panels of 160 x 240. The top
view maps world x to the right and y upwards, the side view x to the right and z upwards, at
``SCALE`` pixels per metre. The arm is the polyline through its link frames (the chain of
``Robot.fk``), the TCP a dark dot, the goal a green disc of the success radius, the obstacle
a red box, the workspace a grey outline and the table (z = 0) a brown line.
"""

from __future__ import annotations

import numpy as np

from silp import _silp, obs

WIDTH, HEIGHT = 320, 240
"""Frame size in pixels (width, height)."""
SCALE = 105.0
"""Pixels per metre in both panels."""
PANEL = WIDTH // 2
ORIGIN_TOP = (-0.62, -0.99)
"""World (x, y) at the top view's lower-left pixel."""
ORIGIN_SIDE = (-0.62, -0.6)
"""World (x, z) at the side view's lower-left pixel."""

BACKGROUND = (250, 250, 247)
WORKSPACE_COLOR = (150, 150, 150)
TABLE_COLOR = (140, 100, 60)
OBSTACLE_COLOR = (205, 60, 50)
GOAL_COLOR = (40, 170, 70)
ARM_COLOR = (40, 90, 200)
TCP_COLOR = (20, 20, 40)
WORKSPACE = ((0.0, 0.8), (-0.3, 0.8), (0.0, 0.6))
"""The paper's end-effector workspace (x, y, z ranges, m)."""


def _pixel(panel: int, u: float, v: float) -> tuple[float, float]:
    """(column, row) of world coordinates (u, v) in panel 0 (top: u = x, v = y) or 1 (side:
    u = x, v = z)."""
    ou, ov = ORIGIN_TOP if panel == 0 else ORIGIN_SIDE
    return panel * PANEL + (u - ou) * SCALE, HEIGHT - 1 - (v - ov) * SCALE


def _box(img: np.ndarray, panel: int, u: tuple[float, float], v: tuple[float, float], color, fill: bool) -> None:
    c0, r1 = _pixel(panel, u[0], v[0])
    c1, r0 = _pixel(panel, u[1], v[1])
    lo_c, hi_c = panel * PANEL, (panel + 1) * PANEL
    c0, c1 = int(np.clip(round(c0), lo_c, hi_c - 1)), int(np.clip(round(c1), lo_c, hi_c - 1))
    r0, r1 = int(np.clip(round(r0), 0, HEIGHT - 1)), int(np.clip(round(r1), 0, HEIGHT - 1))
    if fill:
        img[r0 : r1 + 1, c0 : c1 + 1] = color
    else:
        img[r0, c0 : c1 + 1] = color
        img[r1, c0 : c1 + 1] = color
        img[r0 : r1 + 1, c0] = color
        img[r0 : r1 + 1, c1] = color


def _disc(img: np.ndarray, panel: int, u: float, v: float, radius_px: float, color) -> None:
    c, r = _pixel(panel, u, v)
    rr = int(np.ceil(radius_px))
    r0, r1 = max(int(r) - rr, 0), min(int(r) + rr + 1, HEIGHT)
    c0, c1 = max(int(c) - rr, panel * PANEL), min(int(c) + rr + 1, (panel + 1) * PANEL)
    if r0 >= r1 or c0 >= c1:
        return
    ys, xs = np.ogrid[r0:r1, c0:c1]
    img[r0:r1, c0:c1][(ys - r) ** 2 + (xs - c) ** 2 <= radius_px**2] = color


def _segment(img: np.ndarray, panel: int, a: tuple[float, float], b: tuple[float, float], half_px: float, color) -> None:
    (ca, ra), (cb, rb) = _pixel(panel, *a), _pixel(panel, *b)
    pad = int(np.ceil(half_px)) + 1
    r0, r1 = max(int(min(ra, rb)) - pad, 0), min(int(max(ra, rb)) + pad + 1, HEIGHT)
    c0, c1 = max(int(min(ca, cb)) - pad, panel * PANEL), min(int(max(ca, cb)) + pad + 1, (panel + 1) * PANEL)
    if r0 >= r1 or c0 >= c1:
        return
    ys, xs = np.ogrid[r0:r1, c0:c1]
    dc, dr = cb - ca, rb - ra
    n2 = dc * dc + dr * dr
    t = np.clip(((xs - ca) * dc + (ys - ra) * dr) / n2, 0.0, 1.0) if n2 > 0 else 0.0
    d2 = (xs - ca - t * dc) ** 2 + (ys - ra - t * dr) ** 2
    img[r0:r1, c0:c1][d2 <= half_px**2] = color


def render_rgb(robot: _silp.Robot, state: np.ndarray, success_radius: float = _silp.DEFAULT_SUCCESS_RADIUS) -> np.ndarray:
    """A (HEIGHT, WIDTH, 3) uint8 frame of the 15-d ``state`` (joints, TCP, obstacle box
    ``(xmin, xmax, ymin, ymax, zmin, zmax)``, goal) with ``robot``'s links."""
    s = np.asarray(state, dtype=np.float64)
    if s.shape != (15,):
        from silp.errors import ShapeError

        raise ShapeError(f"state: expected shape (15,), got {s.shape}")
    img = np.empty((HEIGHT, WIDTH, 3), np.uint8)
    img[:] = BACKGROUND
    img[:, PANEL - 1] = WORKSPACE_COLOR
    (wx, wy, wz), ob, goal = WORKSPACE, s[obs.OBSTACLE], s[obs.GOAL]
    frames = robot.fk(robot.full_joints(s[obs.JOINTS]))[:, :3, 3]
    r_goal = max(success_radius * SCALE, 1.5)
    views = ((0, (0, 1), (wx, wy), ((ob[0], ob[1]), (ob[2], ob[3]))), (1, (0, 2), (wx, wz), ((ob[0], ob[1]), (ob[4], ob[5]))))
    for panel, (i, j), (wu, wv), (ou, ov) in views:
        _box(img, panel, wu, wv, WORKSPACE_COLOR, fill=False)
        if panel == 1:
            _segment(img, 1, (ORIGIN_SIDE[0], 0.0), (ORIGIN_SIDE[0] + PANEL / SCALE, 0.0), 1.0, TABLE_COLOR)
        _box(img, panel, ou, ov, OBSTACLE_COLOR, fill=True)
        _disc(img, panel, goal[i], goal[j], r_goal, GOAL_COLOR)
        for a, b in zip(frames[:-1], frames[1:]):
            _segment(img, panel, (a[i], a[j]), (b[i], b[j]), 2.5, ARM_COLOR)
        ee = s[obs.EE]
        _disc(img, panel, ee[i], ee[j], 3.0, TCP_COLOR)
    return img
