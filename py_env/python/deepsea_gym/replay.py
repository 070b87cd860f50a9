"""Views of a recorded run: the record an evaluation keeps for them (``replay.npz``), a video of its frames
(``deepsea evaluate ... --video FILE.mp4``) and a self-contained 3D replay page (``deepsea evaluate ...
--html``, ``deepsea view RUN_DIR``).

The record is the system every ``frame_interval_s`` simulated seconds (the pipe's joint points, the
buoyancy modules, the miner, buffer and ship, the hose force, the commands; 5 s by default) with the
run's fixed scenery (the path, the seafloor, the miner's size, the limits), and the deflection and hose
forces at every sample of the time series for the page's plots. Video frames are ``render.frame``'s, the
same picture as the env's ``render()``. The page is one HTML file with plotly.js inside it, so it opens
offline; it reads ``#frame=K`` from its address to start at frame K (how its browser test takes two
screenshots).

The encoder (imageio-ffmpeg, its ffmpeg binary included) and plotly are the ``views`` extra:
``pip install "deepsea-gym[views]"``."""

from __future__ import annotations

import html
import json
import zipfile
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from . import ConfigError
from .outputs import replacing

REPLAY_FILE = "replay.npz"
PAGE_FILE = "replay.html"
DEFAULT_FRAME_INTERVAL_S = 5.0
DEFAULT_VIDEO_FPS = 20
VIDEO_SUFFIXES = (".mp4",)
INSTALL_VIEWS = 'pip install "deepsea-gym[views]"'

# Per frame, from the time series (the names of evaluate's timeseries.csv).
FRAME_COLUMNS = ("t_s", "miner_x_m", "miner_y_m", "miner_z_m", "miner_yaw_deg", "buffer_x_m", "buffer_y_m",
                 "buffer_z_m", "ship_x_m", "ship_y_m", "ship_z_m", "path_s_m", "cross_track_m", "lift_deflection_deg",
                 "hose_force_long_n", "hose_force_lat_n", "hose_force_vert_n", "track_command_left_m_s",
                 "track_command_right_m_s", "ship_command_vx_m_s", "ship_command_vy_m_s")
# At every sample, for the page's plots.
PLOT_COLUMNS = ("t_s", "lift_deflection_deg", "hose_force_long_n", "hose_force_lat_n", "hose_force_vert_n")
SCENE_KEYS = ("path_xy_m", "path_length_m", "seafloor_z_m", "buffer_index", "lift_deflection_limit_deg",
              "miner_size_m", "miner_tracks_m", "hose_band_n")


def check_frame_interval(value: float, name: str = "frame_interval_s") -> float:
    value = float(value)
    if not (np.isfinite(value) and value > 0):
        raise ConfigError(f"{name} = {value!r}: must be a finite number of simulated seconds > 0")
    return value


def frame_rows(t_s: np.ndarray, frame_interval_s: float) -> np.ndarray:
    """The first row at or after each multiple of ``frame_interval_s`` from the first time, and the last row."""
    t = np.asarray(t_s, dtype=np.float64)
    if t.size == 0:
        return np.zeros(0, dtype=np.int64)
    marks = np.arange(t[0], t[-1], check_frame_interval(frame_interval_s))
    rows = np.searchsorted(t, marks - 1e-9)
    return np.unique(np.concatenate([rows, [t.size - 1]])).astype(np.int64)


class Replay:
    """The frames of a run: ``frames`` (name -> array with one entry per frame), ``plots`` (name -> array
    at every sample), ``scene`` (the fixed scenery) and ``meta`` (path, controller, status, interval)."""

    def __init__(self, frames: Mapping[str, np.ndarray], plots: Mapping[str, np.ndarray], scene: Mapping[str, Any],
                 meta: Mapping[str, Any]) -> None:
        self.frames = {k: np.asarray(v) for k, v in frames.items()}
        self.plots = {k: np.asarray(v) for k, v in plots.items()}
        self.scene = dict(scene)
        self.meta = dict(meta)

    def __len__(self) -> int:
        return int(self.frames["t_s"].shape[0])

    @classmethod
    def from_result(cls, result: Mapping[str, np.ndarray], summary: Mapping[str, Any], scene: Mapping[str, Any],
                    frame_interval_s: float = DEFAULT_FRAME_INTERVAL_S) -> Replay:
        """The frames of an evaluation's time series (``result``, with ``pipe_shape_m`` and
        ``pipe_modules_m`` at every sample) every ``frame_interval_s``."""
        missing = [c for c in FRAME_COLUMNS + ("pipe_shape_m", "pipe_modules_m") if c not in result]
        if missing:
            raise ConfigError(f"replay: the run has no {', '.join(missing)} (a coupled evaluation records them)")
        missing = [k for k in SCENE_KEYS if k not in scene]
        if missing:
            raise ConfigError(f"replay: the scene has no {', '.join(missing)}")
        rows = frame_rows(result["t_s"], frame_interval_s)
        frames: dict[str, np.ndarray] = {c: np.asarray(result[c], dtype=np.float64)[rows] for c in FRAME_COLUMNS}
        # float32 keeps 0.5 mm at 5 km depth: plenty for a picture, half the file.
        frames["pipe_m"] = np.asarray(result["pipe_shape_m"])[rows].astype(np.float32)
        frames["modules_m"] = np.asarray(result["pipe_modules_m"])[rows].astype(np.float32)
        plots = {c: np.asarray(result[c], dtype=np.float64) for c in PLOT_COLUMNS}
        meta = {"path": summary.get("path"), "controller": summary.get("controller"), "status": summary.get("status"),
                "time_s": summary.get("time_s"), "frame_interval_s": float(frame_interval_s)}
        return cls(frames, plots, scene, meta)

    def save(self, out_dir: Path) -> Path:
        """``out_dir/replay.npz``, written whole or not at all (a temporary file renamed into place)."""
        out_dir = Path(out_dir)
        out_dir.mkdir(parents=True, exist_ok=True)
        target = out_dir / REPLAY_FILE
        arrays = {f"frame_{k}": v for k, v in self.frames.items()}
        arrays.update({f"plot_{k}": v for k, v in self.plots.items()})
        arrays["scene_json"] = np.array(json.dumps(self.scene))
        arrays["meta_json"] = np.array(json.dumps(self.meta))
        with replacing(target) as tmp:
            with open(tmp, "wb") as f:
                np.savez_compressed(f, **arrays)
        return target

    @classmethod
    def load(cls, run_dir: Path) -> Replay:
        """The record ``deepsea evaluate --out RUN_DIR`` wrote into RUN_DIR."""
        run_dir = Path(run_dir)
        source = run_dir / REPLAY_FILE if run_dir.is_dir() else run_dir
        if not source.is_file():
            raise ConfigError(f"run {str(run_dir)!r}: no {REPLAY_FILE} there (deepsea evaluate --out DIR writes one)")
        try:
            with np.load(source, allow_pickle=False) as z:
                frames = {k[len("frame_"):]: z[k] for k in z.files if k.startswith("frame_")}
                plots = {k[len("plot_"):]: z[k] for k in z.files if k.startswith("plot_")}
                scene = json.loads(str(z["scene_json"]))
                meta = json.loads(str(z["meta_json"]))
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as e:
            raise ConfigError(f"{str(source)!r}: not a readable replay record ({e})") from None
        missing = [c for c in FRAME_COLUMNS + ("pipe_m", "modules_m") if c not in frames]
        if missing:
            raise ConfigError(f"{str(source)!r}: not a replay record (no {', '.join(missing)})")
        return cls(frames, plots, scene, meta)

    def render_data(self, k: int) -> dict[str, Any]:
        """Frame ``k`` in the keys of the env's ``render_data`` (what ``render.frame`` draws)."""
        f, s = self.frames, self.scene
        return {
            "path_xy_m": np.asarray(s["path_xy_m"], dtype=np.float64),
            "miner_m": [f["miner_x_m"][k], f["miner_y_m"][k], f["miner_z_m"][k]],
            "miner_yaw_rad": float(np.radians(f["miner_yaw_deg"][k])),
            "buffer_m": [f["buffer_x_m"][k], f["buffer_y_m"][k], f["buffer_z_m"][k]],
            "ship_m": [f["ship_x_m"][k], f["ship_y_m"][k], f["ship_z_m"][k]],
            "pipe_m": f["pipe_m"][k].astype(np.float64),
            "modules_m": f["modules_m"][k].astype(np.float64).tolist(),
            "seafloor_z_m": s["seafloor_z_m"],
            "time_s": f["t_s"][k],
            "path_s_m": f["path_s_m"][k],
            "path_length_m": s["path_length_m"],
            "cross_track_m": f["cross_track_m"][k],
            "lift_deflection_deg": f["lift_deflection_deg"][k],
            "lift_deflection_limit_deg": s["lift_deflection_limit_deg"],
            "buffer_index": s["buffer_index"],
            "hose_force_body_n": [f["hose_force_long_n"][k], f["hose_force_lat_n"][k], f["hose_force_vert_n"][k]],
            "hose_band_n": s["hose_band_n"],
            "command_m_s": [f["track_command_left_m_s"][k], f["track_command_right_m_s"][k],
                            f["ship_command_vx_m_s"][k], f["ship_command_vy_m_s"][k]],
            "miner_size_m": s["miner_size_m"],
            "miner_tracks_m": s["miner_tracks_m"],
        }


def _need(module: str, what: str):
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError:
        raise ConfigError(f"{what} needs {module}: {INSTALL_VIEWS}") from None


def check_views_installed(video: bool, html: bool) -> None:
    """Before a run: the modules the asked-for views need (a video: imageio-ffmpeg; a replay page: plotly),
    every missing one in one message with the one install command, so that no run is made for nothing."""
    import importlib.util

    needed = ([("imageio_ffmpeg", "a video")] if video else []) + ([("plotly", "a replay page")] if html else [])
    missing = [(m, what) for m, what in needed if importlib.util.find_spec(m) is None]
    if missing:
        raise ConfigError("; ".join(f"{what} needs {m.replace('_', '-')}" for m, what in missing)
                          + f", which is not installed: {INSTALL_VIEWS}")


def check_video_file(path: Path, name: str = "--video") -> Path:
    path = Path(path)
    if path.suffix.lower() not in VIDEO_SUFFIXES:
        raise ConfigError(f"{name} = {str(path)!r}: must end in {' or '.join(VIDEO_SUFFIXES)} (H.264 video)")
    if path.is_dir():
        raise ConfigError(f"{name} = {str(path)!r}: is a folder, must be a file name")
    return path


def write_video(replay: Replay, path: Path, *, fps: int = DEFAULT_VIDEO_FPS, size: tuple[int, int] = (640, 360),
                progress: Callable[[int, int], Any] | None = None) -> Path:
    """Every frame of ``replay`` as an H.264 video at ``fps`` frames per second (each frame
    ``frame_interval_s`` of simulated time), through imageio-ffmpeg's ffmpeg. Written to a temporary file
    renamed into place when whole."""
    from .render import frame

    path = check_video_file(path)
    if not (isinstance(fps, int) and 1 <= fps <= 120):
        raise ConfigError(f"fps = {fps!r}: must be a whole number from 1 to 120")
    imageio_ffmpeg = _need("imageio_ffmpeg", "a video")
    path.parent.mkdir(parents=True, exist_ok=True)
    width, height = int(size[0]), int(size[1])
    with replacing(path) as tmp:
        # macro_block_size 8: 640 x 360 is a multiple of 8, not of ffmpeg's default 16, and no frame is rescaled.
        writer = imageio_ffmpeg.write_frames(str(tmp), (width, height), fps=fps, codec="libx264", pix_fmt_out="yuv420p",
                                             macro_block_size=8, quality=7, ffmpeg_log_level="error")
        writer.send(None)
        try:
            for k in range(len(replay)):
                writer.send(np.ascontiguousarray(frame(replay.render_data(k), (width, height))))
                if progress is not None:
                    progress(k + 1, len(replay))
        finally:
            writer.close()
    return path


def _miner_outline(x: float, y: float, z: float, yaw_rad: float, length_m: float, width_m: float) -> np.ndarray:
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    corners = np.array([[0.5, 0.5], [0.5, -0.5], [-0.5, -0.5], [-0.5, 0.5], [0.5, 0.5], [0.75, 0.0], [0.5, -0.5]])
    corners = corners * [length_m, width_m]
    return np.column_stack([x + c * corners[:, 0] - s * corners[:, 1], y + s * corners[:, 0] + c * corners[:, 1],
                            np.full(len(corners), z)])


# The page's own script: errors go to a visible list (the browser test reads it), and #frame=K starts there.
_PAGE_HEAD = """<script>
window.replayErrors = [];
window.addEventListener("error", function (e) { window.replayErrors.push(String(e.message)); });
window.addEventListener("unhandledrejection", function (e) { window.replayErrors.push(String(e.reason)); });
(function () {
  var report = console.error;
  console.error = function () {
    window.replayErrors.push(Array.prototype.join.call(arguments, " "));
    report.apply(console, arguments);
  };
})();
</script>"""
_PAGE_SCRIPT = """
var gd = document.getElementById("{plot_id}");
function replayShow(state) {
  var box = document.getElementById("replay-state");
  box.textContent = state + (window.replayErrors.length ? " errors: " + window.replayErrors.join(" | ") : "");
  box.dataset.state = state;
}
var wanted = /frame=(\\d+)/.exec(window.location.hash);
if (wanted && gd._transitionData && gd._transitionData._frameHash[wanted[1]]) {
  Plotly.animate(gd, [wanted[1]], {mode: "immediate", frame: {duration: 0, redraw: true}, transition: {duration: 0}})
    .then(function () { replayShow("ready frame " + wanted[1]); });
} else {
  replayShow("ready frame 0");
}
"""


def page_figure(replay: Replay):
    """The replay's plotly figure: the system in 3D beside the deflection and the hose forces, a slider
    over the frames with a play button, a cursor on every plot at the slider's time."""
    go = _need("plotly.graph_objects", "a replay page")
    from plotly.subplots import make_subplots

    f, s, p = replay.frames, replay.scene, replay.plots
    n = len(replay)
    b = int(s["buffer_index"])
    floor = float(s["seafloor_z_m"])
    length_m, width_m = s["miner_size_m"]
    path = np.asarray(s["path_xy_m"], dtype=np.float64)

    fig = make_subplots(rows=3, cols=2, column_widths=[0.58, 0.42], horizontal_spacing=0.06, vertical_spacing=0.09,
                        specs=[[{"type": "scene", "rowspan": 3}, {"type": "xy"}], [None, {"type": "xy"}],
                               [None, {"type": "xy"}]],
                        subplot_titles=("", "lift-pipe deflection, deg", "hose force on the miner, horizontal, kN",
                                        "hose force on the miner, vertical, kN"))

    def dynamic(k: int) -> list:
        pipe = f["pipe_m"][k].astype(np.float64)
        modules = f["modules_m"][k].astype(np.float64).reshape(-1, 3)
        outline = _miner_outline(f["miner_x_m"][k], f["miner_y_m"][k], f["miner_z_m"][k],
                                 np.radians(f["miner_yaw_deg"][k]), length_m, width_m)
        t = float(f["t_s"][k])
        return [
            go.Scatter3d(x=pipe[: b + 1, 0], y=pipe[: b + 1, 1], z=pipe[: b + 1, 2], mode="lines",
                         line={"color": "#3c3c3c", "width": 5}, name="lift pipe"),
            go.Scatter3d(x=pipe[b + 1:, 0], y=pipe[b + 1:, 1], z=pipe[b + 1:, 2], mode="lines",
                         line={"color": "#963ca0", "width": 5}, name="hose"),
            go.Scatter3d(x=modules[:, 0], y=modules[:, 1], z=modules[:, 2], mode="markers",
                         marker={"color": "#f0c828", "size": 4}, name="buoyancy modules"),
            go.Scatter3d(x=outline[:, 0], y=outline[:, 1], z=outline[:, 2], mode="lines",
                         line={"color": "#287832", "width": 7}, name="miner"),
            go.Scatter3d(x=[f["buffer_x_m"][k]], y=[f["buffer_y_m"][k]], z=[f["buffer_z_m"][k]], mode="markers",
                         marker={"color": "#e17814", "size": 7, "symbol": "square"}, name="buffer"),
            go.Scatter3d(x=[f["ship_x_m"][k]], y=[f["ship_y_m"][k]], z=[f["ship_z_m"][k]], mode="markers",
                         marker={"color": "#1e5ac8", "size": 8, "symbol": "diamond"}, name="ship"),
            go.Scatter(x=[t, t], y=cursor_y[0], mode="lines", line={"color": "#c82828", "width": 1}, showlegend=False),
            go.Scatter(x=[t, t], y=cursor_y[1], mode="lines", line={"color": "#c82828", "width": 1}, showlegend=False),
            go.Scatter(x=[t, t], y=cursor_y[2], mode="lines", line={"color": "#c82828", "width": 1}, showlegend=False),
        ]

    t_all = p["t_s"]
    kn = {c: p[c] / 1000.0 for c in ("hose_force_long_n", "hose_force_lat_n", "hose_force_vert_n")}
    limit = float(s["lift_deflection_limit_deg"])
    span = lambda a: [float(np.min(a)) - 0.05 * (np.ptp(a) + 1e-9), float(np.max(a)) + 0.05 * (np.ptp(a) + 1e-9)]  # noqa: E731
    cursor_y = [span(np.append(p["lift_deflection_deg"], [0.0, limit])),
                span(np.concatenate([kn["hose_force_long_n"], kn["hose_force_lat_n"]])),
                span(kn["hose_force_vert_n"])]

    # The fixed scenery and the trails (the whole run, faint), then the moving parts.
    fig.add_trace(go.Scatter3d(x=path[:, 0], y=path[:, 1], z=np.full(len(path), floor), mode="lines",
                               line={"color": "#afafaf", "width": 3, "dash": "dash"}, name="path"), row=1, col=1)
    for name, cols, colour in (("miner trail", ("miner_x_m", "miner_y_m", "miner_z_m"), "#78b482"),
                               ("buffer trail", ("buffer_x_m", "buffer_y_m", "buffer_z_m"), "#f0b478"),
                               ("ship trail", ("ship_x_m", "ship_y_m", "ship_z_m"), "#82a0dc")):
        fig.add_trace(go.Scatter3d(x=f[cols[0]], y=f[cols[1]], z=f[cols[2]], mode="lines",
                                   line={"color": colour, "width": 2}, name=name), row=1, col=1)
    fig.add_trace(go.Scatter(x=t_all, y=p["lift_deflection_deg"], mode="lines", line={"color": "#3c3c3c"},
                             name="deflection"), row=1, col=2)
    fig.add_trace(go.Scatter(x=[t_all[0], t_all[-1]], y=[limit, limit], mode="lines",
                             line={"color": "#c82828", "dash": "dot"}, name=f"limit {limit:g} deg"), row=1, col=2)
    fig.add_trace(go.Scatter(x=t_all, y=kn["hose_force_long_n"], mode="lines", line={"color": "#1e5ac8"},
                             name="hose long"), row=2, col=2)
    fig.add_trace(go.Scatter(x=t_all, y=kn["hose_force_lat_n"], mode="lines", line={"color": "#e17814"},
                             name="hose lat"), row=2, col=2)
    fig.add_trace(go.Scatter(x=t_all, y=kn["hose_force_vert_n"], mode="lines", line={"color": "#963ca0"},
                             name="hose vert"), row=3, col=2)
    first_dynamic = len(fig.data)
    cells = [(1, 1)] * 6 + [(1, 2), (2, 2), (3, 2)]
    for trace, (row, col) in zip(dynamic(0), cells):
        fig.add_trace(trace, row=row, col=col)
    indices = list(range(first_dynamic, len(fig.data)))
    fig.frames = [go.Frame(data=dynamic(k), traces=indices, name=str(k)) for k in range(n)]

    everything = [np.asarray(f["pipe_m"]).reshape(-1, 3), path_xyz(path, floor),
                  np.column_stack([f["ship_x_m"], f["ship_y_m"], f["ship_z_m"]])]
    lo, hi = np.min(np.vstack(everything), axis=0), np.max(np.vstack(everything), axis=0)
    pad = 0.05 * np.maximum(hi - lo, 10.0)
    horizontal = max(hi[0] - lo[0], hi[1] - lo[1]) + 2 * pad[0]
    # Few ticks on each axis, and no axis squeezed below a quarter of the widest: a narrow span of y (a
    # straight tow) otherwise piles its tick labels on each other.
    aspect = [max((hi[k] - lo[k] + 2 * pad[k]) / horizontal, 0.25) for k in (0, 1)] + [1.1]
    ticks = [{"nticks": min(6, max(2, round(6 * a))), "tickfont": {"size": 10}} for a in aspect]
    fig.update_scenes(xaxis={"title": "x, m", "range": [lo[0] - pad[0], hi[0] + pad[0]], **ticks[0]},
                      yaxis={"title": "y, m", "range": [lo[1] - pad[1], hi[1] + pad[1]], **ticks[1]},
                      zaxis={"title": "z, m", "range": [lo[2] - pad[2], hi[2] + pad[2]], **ticks[2]},
                      aspectmode="manual",
                      aspectratio={"x": aspect[0], "y": aspect[1], "z": aspect[2]},
                      camera={"eye": {"x": 1.5, "y": -1.5, "z": 0.5}})
    for row in (1, 2, 3):
        fig.update_xaxes(title_text="t, s" if row == 3 else None, range=[t_all[0], t_all[-1]], row=row, col=2)
    fig.update_yaxes(range=cursor_y[0], row=1, col=2)
    fig.update_yaxes(range=cursor_y[1], row=2, col=2)
    fig.update_yaxes(range=cursor_y[2], row=3, col=2)
    interval = replay.meta.get("frame_interval_s", DEFAULT_FRAME_INTERVAL_S)
    steps = [{"method": "animate", "label": f"{f['t_s'][k]:.0f}",
              "args": [[str(k)], {"mode": "immediate", "frame": {"duration": 0, "redraw": True},
                                  "transition": {"duration": 0}}]} for k in range(n)]
    # Names come from files a user may not have written (a path file's name): escaped, so plotly's own
    # markup (<b>, <a href>) in them shows as text. plotly escapes "<" and "/" in the JSON it embeds.
    shown = lambda key: html.escape(str(replay.meta.get(key)))  # noqa: E731
    title = (f"{shown('path')} ({shown('controller')}): {shown('status')} in "
             f"{float(replay.meta.get('time_s') or f['t_s'][-1]):.0f} s; a frame every {interval:g} s")
    fig.update_layout(
        title={"text": title, "x": 0.01, "y": 0.99, "yanchor": "top"},
        height=760,
        # The legend above the plots, under the title: below them it sat on the "t, s" axis title.
        margin={"l": 10, "r": 10, "t": 110, "b": 10},
        legend={"orientation": "h", "y": 1.04, "yanchor": "bottom", "x": 0.0},
        template="plotly_white",
        sliders=[
            {
                "active": 0,
                "steps": steps,
                "x": 0.08,
                "len": 0.9,
                "y": 0.0,
                "yanchor": "top",
                "currentvalue": {"prefix": "t = ", "suffix": " s"},
                "pad": {"t": 40},
            }
        ],
        updatemenus=[
            {
                "type": "buttons",
                "x": 0.0,
                "y": 0.0,
                "yanchor": "top",
                "pad": {"t": 40},
                "buttons": [
                    {
                        "label": "play",
                        "method": "animate",
                        "args": [
                            None,
                            {
                                "frame": {"duration": 100, "redraw": True},
                                "fromcurrent": True,
                                "transition": {"duration": 0},
                            },
                        ],
                    },
                    {
                        "label": "pause",
                        "method": "animate",
                        "args": [[None], {"frame": {"duration": 0, "redraw": False}, "mode": "immediate"}],
                    },
                ],
            }
        ],
    )
    return fig


def path_xyz(path_xy: np.ndarray, floor_z_m: float) -> np.ndarray:
    return np.column_stack([path_xy[:, 0], path_xy[:, 1], np.full(len(path_xy), floor_z_m)])


def write_page(replay: Replay, path: Path) -> Path:
    """``replay``'s page as one self-contained HTML file (plotly.js embedded: it opens offline)."""
    fig = page_figure(replay)
    html = fig.to_html(full_html=True, include_plotlyjs=True, div_id="replay", auto_play=False,
                       post_script=_PAGE_SCRIPT, config={"displaylogo": False})
    html = html.replace("<head>", "<head>" + _PAGE_HEAD, 1)
    # The page's state for programs (the browser test reads it), not for the eye: kept off the screen.
    html = html.replace("<body>", '<body>\n<div id="replay-state" data-state="loading" aria-hidden="true" '
                                  'style="position:absolute;left:-10000px;top:0">loading</div>', 1)
    path = Path(path)
    if path.is_dir():
        path = path / PAGE_FILE
    path.parent.mkdir(parents=True, exist_ok=True)
    with replacing(path) as tmp:
        tmp.write_text(html, encoding="utf-8")
    return path
