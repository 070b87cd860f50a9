"""Frames for ``render_mode="rgb_array"`` (and ``"human"``), drawn with Pillow in a few milliseconds:

- a top view that follows the miner: the path (the part done darker), the miner as an oriented body with
  its two tracks, the buffer and the ship (arrows at the edge when out of view), and a scale bar;
- a side view of the whole water column: the lift pipe in the vertical plane from the ship towards the
  buffer, the hose unrolled from the buffer along its horizontal arc (so that it never folds back at a
  turn) with its buoyancy modules, the miner at its end and the seafloor, with a depth scale;
- a text display: time, progress along the path, the lift pipe's deflection against its limit, the three
  hose-force components against the reward's band, and the track and ship commands.

Each panel is drawn on its own image and pasted, so nothing leaves its panel; text, offsets and line
widths scale with the frame's height. Text is Pillow's own font (scalable, bundled with Pillow)."""

from __future__ import annotations

from collections.abc import Mapping
from functools import lru_cache

import numpy as np
from PIL import Image, ImageDraw, ImageFont

WIDTH, HEIGHT = 640, 360
# The top view's half-width around the miner, m: a lane's width and the buffer's 50 m trail both fit.
TOP_HALF_WIDTH_M = 40.0

BG = (248, 248, 246)
PANEL = (236, 238, 240)
WATER = (214, 230, 242)
PATH = (175, 175, 175)
PATH_DONE = (70, 150, 80)
MINER = (40, 120, 50)
TRACK = (30, 40, 30)
BUFFER = (225, 120, 20)
SHIP = (30, 90, 200)
LIFT = (60, 60, 60)
HOSE = (150, 60, 160)
MODULE = (240, 200, 40)
FLOOR = (150, 110, 60)
TEXT = (20, 20, 20)
WARN = (200, 40, 30)


@lru_cache(maxsize=16)
def _font(size: int) -> ImageFont.FreeTypeFont | ImageFont.ImageFont:
    return ImageFont.load_default(size=size)


def _scaled(draw: ImageDraw.ImageDraw, px: float) -> int:
    """``px`` of the 640 x 360 layout at this frame's size: text, offsets and line widths grow with it."""
    return max(1, int(round(px * getattr(draw, "scale", 1.0))))


@lru_cache(maxsize=1024)
def _glyph(font: ImageFont.FreeTypeFont, ch: str) -> tuple[Image.Image, float]:
    """One character as an anti-aliased mask and its advance, px: pasting cached glyphs is far cheaper than
    rendering each string with FreeType (docs/performance.md#rendering), and a frame has a dozen strings."""
    ascent, descent = font.getmetrics()
    advance = font.getlength(ch)
    mask = Image.new("L", (int(advance) + 3, ascent + descent))
    ImageDraw.Draw(mask).text((0, 0), ch, fill=255, font=font)
    return mask, advance


class _Draw(ImageDraw.ImageDraw):
    """ImageDraw whose ``text`` pastes cached glyphs (no kerning, which these labels and digits do not
    need); every other drawing call is Pillow's."""

    def __init__(self, image: Image.Image) -> None:
        super().__init__(image)
        self.canvas = image

    def text(self, xy, text, fill=None, font=None, **_: object) -> None:  # type: ignore[override]
        x, y = float(xy[0]), int(round(xy[1]))
        for ch in text:
            mask, advance = _glyph(font, ch)
            if ch != " ":
                left = int(round(x))
                self.canvas.paste(fill, (left, y, left + mask.width, y + mask.height), mask)
            x += advance


def _nice_length(target_m: float) -> float:
    """1, 2 or 5 times a power of ten, the largest not above ``target_m``."""
    power = 10.0 ** np.floor(np.log10(max(target_m, 1e-9)))
    return max(s * power for s in (1.0, 2.0, 5.0) if s * power <= target_m)


def _arrow_to(draw: ImageDraw.ImageDraw, box: tuple[int, int, int, int], centre: np.ndarray, target: np.ndarray,
              colour: tuple[int, int, int], label: str, font, label_dy: float) -> None:
    """An arrow at the box's edge pointing at an out-of-view ``target`` (pixels)."""
    x0, y0, x1, y1 = box
    d = target - centre
    d = d / max(np.abs(d).max(), 1e-9)
    half = np.array([(x1 - x0) / 2 - 14, (y1 - y0) / 2 - 14])
    tip = centre + d * half
    back = tip - d * 10
    side = np.array([-d[1], d[0]]) * 5
    draw.polygon([tuple(tip), tuple(back + side), tuple(back - side)], fill=colour)
    draw.text(tuple(back - d * 12 - np.array([6, 6 - label_dy])), label, fill=colour, font=font)


def _top_view(draw: ImageDraw.ImageDraw, data: Mapping, box: tuple[int, int, int, int]) -> None:
    x0, y0, x1, y1 = box
    u = lambda v: _scaled(draw, v)  # noqa: E731
    draw.rectangle(box, fill=BG)
    miner = np.asarray(data["miner_m"], float)[:2]
    scale = (x1 - x0) / (2 * TOP_HALF_WIDTH_M)  # px per m
    centre = np.array([(x0 + x1) / 2, (y0 + y1) / 2])

    def px(xy: np.ndarray) -> np.ndarray:
        xy = np.atleast_2d(xy)
        return np.stack([centre[0] + (xy[:, 0] - miner[0]) * scale, centre[1] - (xy[:, 1] - miner[1]) * scale], axis=1)

    path = np.asarray(data["path_xy_m"], float)
    s_path = np.linspace(0.0, float(data["path_length_m"]), len(path))
    done = s_path <= float(data["path_s_m"])
    pts = px(path)
    draw.line([tuple(p) for p in pts], fill=PATH, width=u(3))
    if done.sum() >= 2:
        draw.line([tuple(p) for p in pts[done]], fill=PATH_DONE, width=u(3))

    font = _font(u(11))
    inside = lambda p: x0 + 4 <= p[0] <= x1 - 4 and y0 + 4 <= p[1] <= y1 - 4  # noqa: E731
    labels = []
    for k, (key, colour, label, r) in enumerate((("ship_m", SHIP, "ship", u(6)), ("buffer_m", BUFFER, "buffer", u(5)))):
        p = px(np.asarray(data[key], float)[:2])[0]
        if inside(p):
            draw.ellipse([p[0] - r, p[1] - r, p[0] + r, p[1] + r], fill=colour)
            labels.append((p, r, colour, label, k))
        else:
            _arrow_to(draw, box, centre, p, colour, label, font, u(12) * k)

    # The miner: its body and two tracks, turned with its yaw.
    length, width = data["miner_size_m"]
    track_width, spacing = data["miner_tracks_m"]
    yaw = float(data["miner_yaw_rad"])
    rot = np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])

    def rect(cx: float, cy: float, half_l: float, half_w: float) -> list[tuple[float, float]]:
        corners = np.array([[half_l, half_w], [-half_l, half_w], [-half_l, -half_w], [half_l, -half_w]]) + [cx, cy]
        return [tuple(p) for p in px(miner + corners @ rot.T)]

    for side in (-1.0, 1.0):
        draw.polygon(rect(0.0, side * spacing / 2, length / 2, track_width / 2), fill=TRACK)
    draw.polygon(rect(0.0, 0.0, length / 2 * 0.9, (spacing - track_width) / 2), fill=MINER)
    nose = px(miner + rot @ np.array([length / 2 + 2.0, 0.0]))[0]
    draw.line([tuple(centre), tuple(nose)], fill=(255, 255, 255), width=u(2))

    # The labels after every glyph, each on a white backing, moved off the miner's disc when they would
    # overlap it (at a turn the ship and the buffer pass over the miner).
    clear = 0.5 * np.hypot(length, width) * scale + u(4)
    for p, r, colour, label, k in labels:
        at = np.array([p[0] + r + u(2), p[1] - u(6) + u(12) * k])
        box_w, box_h = font.getlength(label), u(12)
        middle = at + np.array([box_w / 2, box_h / 2]) - centre
        distance = float(np.linalg.norm(middle))
        if distance < clear + box_w / 2:
            direction = middle / distance if distance > 1e-9 else np.array([1.0, 0.0])
            at = centre + direction * (clear + box_w / 2) - np.array([box_w / 2, box_h / 2])
        # Inside the panel: a glyph near its edge keeps its label in view.
        at = np.clip(at, [x0 + 2, y0 + 2], [x1 - box_w - 2, y1 - box_h - 2])
        draw.rectangle([at[0] - 1, at[1], at[0] + box_w + 1, at[1] + box_h], fill=BG)
        draw.text(tuple(at), label, fill=colour, font=font)

    # Scale bar.
    bar_m = _nice_length(0.25 * (x1 - x0) / scale)
    bx, by = x0 + u(10), y1 - u(14)
    draw.line([(bx, by), (bx + bar_m * scale, by)], fill=TEXT, width=u(2))
    for x in (bx, bx + bar_m * scale):
        draw.line([(x, by - u(4)), (x, by + u(4))], fill=TEXT, width=1)
    draw.text((bx, by - u(16)), f"{bar_m:g} m", fill=TEXT, font=font)
    title = "top view (follows the miner)"
    draw.rectangle([x0 + u(4), y0 + u(3), x0 + u(8) + font.getlength(title), y0 + u(17)], fill=BG)
    draw.text((x0 + u(6), y0 + u(4)), title, fill=TEXT, font=font)


def _side_view(draw: ImageDraw.ImageDraw, data: Mapping, box: tuple[int, int, int, int]) -> None:
    x0, y0, x1, y1 = box
    u = lambda v: _scaled(draw, v)  # noqa: E731
    floor = float(data["seafloor_z_m"])
    pipe = np.asarray(data["pipe_m"], float)
    ship = np.asarray(data["ship_m"], float)
    miner = np.asarray(data["miner_m"], float)
    b = int(data["buffer_index"])
    # The lift pipe in the vertical plane from the ship towards the buffer; the hose unrolled from the
    # buffer along its own horizontal arc, so that it never folds back on itself when the miner turns
    # under it (a projection on one plane would fold it); the miner at the hose's end.
    towards = pipe[b, :2] - ship[:2]
    if np.linalg.norm(towards) < 1.0:
        towards = miner[:2] - ship[:2]
    towards = towards / max(np.linalg.norm(towards), 1e-9)
    h_lift = (pipe[: b + 1, :2] - ship[:2]) @ towards
    steps = np.linalg.norm(np.diff(pipe[b:, :2], axis=0), axis=1)
    h_hose = h_lift[-1] + np.concatenate([[0.0], np.cumsum(steps)])
    h_pipe = np.concatenate([h_lift, h_hose[1:]])
    h_miner = h_hose[-1]
    lo = min(h_pipe.min(), 0.0) - 20.0
    hi = max(h_pipe.max(), 0.0) + 20.0
    depth = -floor
    # Depth is squeezed to the box's height, horizontal to its width: a 5 km column and a 100 m offset
    # both stay readable (the two scales are printed).
    sx, sz = (x1 - x0 - u(50)) / (hi - lo), (y1 - y0 - u(30)) / (depth * 1.04)
    ox, oz = x0 + u(40), y0 + u(18)

    def px(h: np.ndarray, z: np.ndarray) -> list[tuple[float, float]]:
        return list(zip(ox + (np.asarray(h) - lo) * sx, oz - np.asarray(z) * sz))

    draw.rectangle([ox, oz, x1 - u(10), oz + depth * sz], fill=WATER)
    draw.rectangle([ox, oz + depth * sz, x1 - u(10), y1 - u(4)], fill=FLOOR)
    draw.line(px(h_pipe[: b + 1], pipe[: b + 1, 2]), fill=LIFT, width=u(2))
    draw.line(px(h_pipe[b:], pipe[b:, 2]), fill=HOSE, width=u(2))
    modules = np.asarray(data["modules_m"], float).reshape(-1, 3)
    r = u(3)
    for m in modules:
        # Each module at the hose node nearest it, where the unrolled hose puts that node.
        k = b + int(np.argmin(np.linalg.norm(pipe[b:] - m, axis=1)))
        (hx, hz), = px([h_pipe[k]], [m[2]])
        draw.ellipse([hx - r, hz - r, hx + r, hz + r], fill=MODULE, outline=(120, 100, 20))
    (bx, bz), = px([h_lift[-1]], [float(data["buffer_m"][2])])
    draw.rectangle([bx - u(4), bz - u(6), bx + u(4), bz + u(6)], fill=BUFFER)
    (mx, mz), = px([h_miner], [miner[2]])
    draw.rectangle([mx - u(6), mz - u(5), mx + u(6), mz + u(1)], fill=MINER)
    (sxp, szp), = px([0.0], [0.0])
    draw.polygon([(sxp - u(10), szp - u(6)), (sxp + u(10), szp - u(6)), (sxp + u(6), szp), (sxp - u(6), szp)],
                 fill=SHIP)

    font = _font(u(11))
    tick = _nice_length(depth / 4)
    for z in np.arange(0.0, depth + 1.0, tick):
        (_, yz), = px([lo], [-z])
        draw.line([(ox - u(4), yz), (ox, yz)], fill=TEXT)
        draw.text((x0 + 2, yz - u(6)), f"{z:.0f} m", fill=TEXT, font=font)
    span = _nice_length(0.3 * (hi - lo))
    draw.line([(x1 - u(14) - span * sx, y1 - u(10)), (x1 - u(14), y1 - u(10))], fill=(255, 255, 255), width=u(2))
    draw.text((x1 - u(14) - span * sx, y1 - u(24)), f"{span:g} m", fill=(255, 255, 255), font=font)
    draw.text((x0 + u(40), y0 + 2), "side view (hose unrolled; depth squeezed)", fill=TEXT, font=font)


def _display(draw: ImageDraw.ImageDraw, data: Mapping, box: tuple[int, int, int, int]) -> None:
    x0, y0, x1, y1 = box
    draw.rectangle(box, fill=PANEL)
    u = lambda v: _scaled(draw, v)  # noqa: E731
    font, bold = _font(u(11)), _font(u(12))
    s, length = float(data["path_s_m"]), float(data["path_length_m"])
    deflection, limit = float(data["lift_deflection_deg"]), float(data["lift_deflection_limit_deg"])
    left, right, vx, vy = data["command_m_s"]
    y = y0 + u(4)
    draw.text((x0 + u(6), y), f"t = {float(data['time_s']):.1f} s   path {s:.1f} of {length:.0f} m "
                           f"({100 * s / max(length, 1e-9):.0f} %)   off path {float(data['cross_track_m']):+.2f} m",
              fill=TEXT, font=bold)
    y += u(18)
    colour = WARN if deflection > 0.8 * limit else TEXT
    draw.text((x0 + u(6), y), f"lift-pipe deflection {deflection:4.2f} deg of {limit:g}", fill=colour, font=font)
    bar_x, bar_w = x0 + u(190), x1 - x0 - u(200)
    draw.rectangle([bar_x, y + u(3), bar_x + bar_w, y + u(11)], outline=TEXT)
    draw.rectangle([bar_x, y + u(3), bar_x + bar_w * min(deflection / limit, 1.0), y + u(11)], fill=colour)
    y += u(16)
    force = data["hose_force_body_n"]
    bands = data["hose_band_n"]
    for name, key, value in (("long", "long_n", force[0]), ("lat", "lat_n", force[1]), ("vert", "vert_n", force[2])):
        lo, hi = bands[key]
        colour = TEXT if lo <= value <= hi else WARN
        draw.text((x0 + u(6), y), f"hose {name:<4} {value / 1000:+6.2f} kN  band [{lo / 1000:g}, {hi / 1000:g}]",
                  fill=colour, font=font)
        # The value on a scale from the band's edges widened by half the band each side.
        span = hi - lo
        a, b = lo - 0.5 * span, hi + 0.5 * span
        to_px = lambda v, a=a, b=b: bar_x + bar_w * (min(max(v, a), b) - a) / (b - a)  # noqa: E731
        draw.rectangle([to_px(lo), y + u(3), to_px(hi), y + u(11)], fill=(200, 220, 200))
        draw.line([(to_px(value), y + 1), (to_px(value), y + u(13))], fill=colour, width=u(3))
        y += u(15)
    draw.text((x0 + u(6), y), f"tracks L {left:+.2f}  R {right:+.2f} m/s     ship vx {vx:+.2f}  vy {vy:+.2f} m/s",
              fill=TEXT, font=font)


def frame(data: Mapping, size: tuple[int, int] = (WIDTH, HEIGHT)) -> np.ndarray:
    """A (height, width, 3) uint8 frame of one env from ``VecEnvCore.render_data``; ``size`` is (width,
    height) in pixels, at least 480 x 270."""
    width, height = int(size[0]), int(size[1])
    if width < 480 or height < 270:
        from . import ConfigError

        raise ConfigError(f"render size = {size}: must be at least (480, 270) pixels")
    image = Image.new("RGB", (width, height), BG)
    scale = height / HEIGHT
    split = int(width * 0.5)
    display_h = int(round(112 * scale))
    panels = [
        (_top_view, (0, 0, split - 2, height)),
        (_side_view, (split + 2, 0, width, height - display_h - 2)),
        (_display, (split + 2, height - display_h, width, height)),
    ]
    # Each panel is drawn on its own image and pasted: nothing one draws can reach another.
    for draw_panel, (left, top, right, bottom) in panels:
        panel = Image.new("RGB", (right - left, bottom - top), BG)
        draw = _Draw(panel)
        draw.scale = scale
        draw_panel(draw, data, (0, 0, right - left - 1, bottom - top - 1))
        image.paste(panel, (left, top))
    ImageDraw.Draw(image).line([(split, 0), (split, height)], fill=PATH, width=2)
    return np.asarray(image)
