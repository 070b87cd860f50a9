"""Frames for ``render_mode="rgb_array"``: a top view (path, miner, buffer, ship) and a side view (pipe
shape, seafloor), drawn straight into a numpy image so a frame costs about a millisecond, not a
matplotlib figure's tens."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

WIDTH, HEIGHT = 640, 320
_BG = np.array([250, 250, 250], np.uint8)
_PATH = np.array([150, 150, 150], np.uint8)
_MINER = np.array([30, 140, 40], np.uint8)
_BUFFER = np.array([230, 120, 20], np.uint8)
_SHIP = np.array([30, 90, 200], np.uint8)
_PIPE = np.array([60, 60, 60], np.uint8)
_FLOOR = np.array([150, 110, 60], np.uint8)


def _to_pixels(xy: np.ndarray, lo: np.ndarray, scale: float, box: tuple[int, int, int, int]) -> np.ndarray:
    x0, y0, w, h = box
    px = x0 + (xy[:, 0] - lo[0]) * scale
    py = y0 + h - (xy[:, 1] - lo[1]) * scale
    return np.stack([px, py], axis=1)


def _polyline(img: np.ndarray, pts: np.ndarray, colour: np.ndarray) -> None:
    if len(pts) < 2:
        return
    seg = np.diff(pts, axis=0)
    steps = np.maximum(np.ceil(np.abs(seg).max(axis=1)), 1).astype(int)
    t = np.concatenate([np.linspace(0.0, 1.0, s, endpoint=False) for s in steps])
    start = np.repeat(pts[:-1], steps, axis=0)
    delta = np.repeat(seg, steps, axis=0)
    p = np.rint(start + delta * t[:, None]).astype(int)
    keep = (p[:, 0] >= 0) & (p[:, 0] < img.shape[1]) & (p[:, 1] >= 0) & (p[:, 1] < img.shape[0])
    img[p[keep, 1], p[keep, 0]] = colour


def _dot(img: np.ndarray, p: np.ndarray, colour: np.ndarray, r: int = 4) -> None:
    x, y = int(round(p[0])), int(round(p[1]))
    y0, y1, x0, x1 = max(y - r, 0), min(y + r + 1, img.shape[0]), max(x - r, 0), min(x + r + 1, img.shape[1])
    img[y0:y1, x0:x1] = colour


def _fit(points: np.ndarray, box: tuple[int, int, int, int], margin: float = 10.0) -> tuple[np.ndarray, float]:
    lo, hi = points.min(axis=0) - margin, points.max(axis=0) + margin
    scale = min(box[2] / max(hi[0] - lo[0], 1e-9), box[3] / max(hi[1] - lo[1], 1e-9))
    return lo, scale


def frame(data: Mapping) -> np.ndarray:
    """An (HEIGHT, WIDTH, 3) uint8 frame of one env from ``VecEnvCore.render_data``."""
    img = np.empty((HEIGHT, WIDTH, 3), np.uint8)
    img[:] = _BG
    top_box = (5, 5, WIDTH // 2 - 10, HEIGHT - 10)
    side_box = (WIDTH // 2 + 5, 5, WIDTH // 2 - 10, HEIGHT - 10)
    path = np.asarray(data["path_xy_m"])
    miner, buffer, ship = (np.asarray(data[k])[:2] for k in ("miner_m", "buffer_m", "ship_m"))
    lo, scale = _fit(np.vstack([path, miner, buffer, ship]), top_box)
    _polyline(img, _to_pixels(path, lo, scale, top_box), _PATH)
    for p, c in ((ship, _SHIP), (buffer, _BUFFER), (miner, _MINER)):
        _dot(img, _to_pixels(p[None, :], lo, scale, top_box)[0], c)
    yaw = float(data["miner_yaw_rad"])
    nose = miner + 8.0 * np.array([np.cos(yaw), np.sin(yaw)])
    _polyline(img, _to_pixels(np.vstack([miner, nose]), lo, scale, top_box), _MINER)

    # Side view: horizontal distance from the ship against depth, the seafloor as a line.
    pipe = np.asarray(data["pipe_m"])
    horizontal = np.hypot(pipe[:, 0] - pipe[0, 0], pipe[:, 1] - pipe[0, 1])
    side = np.stack([horizontal, pipe[:, 2]], axis=1)
    floor = float(data["seafloor_z_m"])
    lo_s, scale_s = _fit(np.vstack([side, [[0.0, floor], [0.0, 0.0]]]), side_box)
    x_max = lo_s[0] + side_box[2] / scale_s
    _polyline(img, _to_pixels(np.array([[lo_s[0], floor], [x_max, floor]]), lo_s, scale_s, side_box), _FLOOR)
    _polyline(img, _to_pixels(side, lo_s, scale_s, side_box), _PIPE)
    img[:, WIDTH // 2] = _PATH
    return img
