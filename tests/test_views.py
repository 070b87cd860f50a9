"""Views of a run: the replay record an evaluation keeps, its video and its 3D
replay page, the page checked in a real headless browser (Debian's Chromium)."""

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import deepsea_gym
from deepsea_gym import ConfigError
from deepsea_gym.render import frame
from deepsea_gym.replay import REPLAY_FILE, Replay, frame_rows, write_page, write_video

CAP_S = 200.0
INTERVAL_S = 10.0


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("views") / "mode_II"
    summary = deepsea_gym.evaluate("II", out=out, plot=False, frame_interval_s=INTERVAL_S,
                                   overrides={"limits.time_cap_s": CAP_S})
    return out, summary


def test_the_record_holds_the_run_every_interval(run_dir):
    out, summary = run_dir
    result = summary["result"]
    replay = Replay.load(out)
    t = result["t_s"]
    rows = frame_rows(t, INTERVAL_S)
    # Frames at 0, 10, ..., below the last time, and the last sample (the run stops at the cap).
    assert len(replay) == len(rows) == int(np.ceil((t[-1] - t[0]) / INTERVAL_S)) + 1
    np.testing.assert_allclose(replay.frames["t_s"][:-1], np.arange(len(rows) - 1) * INTERVAL_S, atol=1e-9)
    for name in ("miner_x_m", "buffer_z_m", "hose_force_vert_n", "track_command_left_m_s"):
        assert np.array_equal(replay.frames[name], result[name][rows]), name
    # Shapes are kept as float32: within its rounding of the recorded float64 points.
    np.testing.assert_allclose(replay.frames["pipe_m"], result["pipe_shape_m"][rows], rtol=2e-7, atol=1e-3)
    assert replay.frames["modules_m"].shape[1] > 0
    assert np.array_equal(replay.plots["t_s"], t)
    assert replay.scene["hose_band_n"]["vert_n"][0] < replay.scene["hose_band_n"]["vert_n"][1]
    assert replay.meta["frame_interval_s"] == INTERVAL_S


def test_frames_from_the_record_show_the_run(run_dir):
    replay = Replay.load(run_dir[0])
    first, last = frame(replay.render_data(0)), frame(replay.render_data(len(replay) - 1))
    assert first.shape == last.shape == (360, 640, 3)
    assert np.mean(np.any(first != last, axis=2)) > 0.01


def test_video_has_every_frame(run_dir, tmp_path):
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    replay = Replay.load(run_dir[0])
    video = write_video(replay, tmp_path / "run.mp4", fps=10)
    reader = imageio_ffmpeg.read_frames(str(video))
    meta = reader.__next__()
    assert tuple(meta["size"]) == (640, 360)
    decoded = [np.frombuffer(b, np.uint8).reshape(360, 640, 3) for b in reader]
    assert len(decoded) == len(replay)
    # H.264 is lossy: a decoded frame is near its picture, and nearer it than the other end's.
    k = len(replay) - 1
    truth = frame(replay.render_data(k)).astype(float)
    err_same = np.mean(np.abs(decoded[k] - truth))
    err_other = np.mean(np.abs(decoded[0] - truth))
    assert err_same < 6.0 and err_same < 0.5 * err_other


def test_evaluate_writes_video_and_page_where_asked(tmp_path):
    out = tmp_path / "run"
    s = deepsea_gym.evaluate("I", out=out, plot=False, html=True, video=tmp_path / "v.mp4",
                             overrides={"limits.time_cap_s": 30.0})
    assert set(s["views"]) == {"replay_record", "replay_page", "video"}
    assert (out / REPLAY_FILE).is_file() and (out / "replay.html").is_file() and (tmp_path / "v.mp4").stat().st_size > 0
    assert oct((out / REPLAY_FILE).stat().st_mode & 0o777) == oct(0o666 & ~_umask())


def _umask() -> int:
    u = os.umask(0)
    os.umask(u)
    return u


def test_bad_view_arguments_are_named(tmp_path, run_dir):
    with pytest.raises(ConfigError, match="video = .*x.avi.*must end in .mp4"):
        deepsea_gym.evaluate("I", out=tmp_path / "a", video=tmp_path / "x.avi")
    with pytest.raises(ConfigError, match="frame_interval_s = 0.0: must be"):
        deepsea_gym.evaluate("I", out=tmp_path / "a", frame_interval_s=0)
    with pytest.raises(ConfigError, match="html = True: .*give out"):
        deepsea_gym.evaluate("I", html=True)
    with pytest.raises(ConfigError, match="no replay.npz there"):
        Replay.load(tmp_path)
    corrupt = tmp_path / "corrupt"
    corrupt.mkdir()
    (corrupt / REPLAY_FILE).write_bytes(b"PK\x03\x04 not a zip")
    with pytest.raises(ConfigError, match="not a readable replay record"):
        Replay.load(corrupt)
    deepsea = Path(sys.executable).parent / "deepsea"
    r = subprocess.run([deepsea, "view", str(tmp_path / "missing")], capture_output=True, text=True)
    assert r.returncode == 2 and "no replay.npz there" in r.stderr
    # A video that fails part-way leaves no file (nor a half-written one) where it was asked for.
    replay = Replay.load(run_dir[0])
    replay.frames["pipe_m"] = replay.frames["pipe_m"][:1]
    with pytest.raises(IndexError):
        write_video(replay, tmp_path / "broken.mp4")
    assert not (tmp_path / "broken.mp4").exists() and not list(tmp_path.glob(".broken*"))


@pytest.mark.slow
def test_view_command_writes_the_page(run_dir, tmp_path):
    deepsea = Path(sys.executable).parent / "deepsea"
    page = tmp_path / "page.html"
    r = subprocess.run(
        [deepsea, "view", str(run_dir[0]), "--out", str(page)], capture_output=True, text=True, cwd=tmp_path
    )
    assert r.returncode == 0, r.stderr
    assert "replay page" in r.stdout and page.is_file()


def _chromium() -> str | None:
    return shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")


def _browser(*args: str) -> subprocess.CompletedProcess:
    exe = _chromium()
    if exe is None:
        if os.environ.get("DEEPSEA_REQUIRE_BROWSER", "") not in ("", "0"):
            pytest.fail("no chromium on PATH, and make test installs it (DEEPSEA_REQUIRE_BROWSER is set)")
        pytest.skip("no chromium on PATH (make test installs Debian's)")
    # Software WebGL (SwiftShader), for machines without a GPU: the page's 3D view needs WebGL.
    return subprocess.run([exe, "--headless", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader",
                           "--enable-unsafe-swiftshader", "--hide-scrollbars", "--window-size=1400,800",
                           "--virtual-time-budget=20000", *args], capture_output=True, text=True, timeout=180)


@pytest.mark.slow
def test_page_loads_offline_without_errors_and_moves_with_the_slider(run_dir, tmp_path):
    from PIL import Image

    replay = Replay.load(run_dir[0])
    page = write_page(replay, tmp_path / "replay.html")
    html = page.read_text(encoding="utf-8")
    assert "<script src=" not in html, "plotly.js must be inside the page (it opens offline)"
    last = len(replay) - 1
    for k in (0, last):
        dom = _browser("--dump-dom", f"{page.as_uri()}#frame={k}").stdout
        state = re.search(r'<div id="replay-state"[^>]*>([^<]*)<', dom)
        assert state is not None, dom[-2000:]
        # The page writes its state there, and every error or console.error it caught after it.
        assert state.group(1) == f"ready frame {k}", state.group(1)
    shots = []
    for k in (0, last):
        png = tmp_path / f"frame_{k}.png"
        _browser(f"--screenshot={png}", f"{page.as_uri()}#frame={k}")
        shots.append(np.asarray(Image.open(png).convert("RGB")).astype(int))
    a, b = shots
    assert a.shape == b.shape == (800, 1400, 3)
    changed = np.any(np.abs(a - b) > 30, axis=2)
    # The 3D view (left) moved, and so did the plots' cursors (right).
    width = a.shape[1]
    assert changed[:, : int(0.55 * width)].mean() > 0.002
    assert changed[:, int(0.62 * width):].mean() > 0.0005
    # Neither screenshot is blank (WebGL drew the system).
    assert (a[:, : int(0.55 * width)] < 200).any(axis=2).mean() > 0.01


@pytest.mark.slow
def test_a_trained_controller_run_keeps_the_same_record(tmp_path):
    pytest.importorskip("deepsea_training")
    out = tmp_path / "pretrained"
    summary = deepsea_gym.evaluate("I", controller="pretrained", out=out, plot=False, frame_interval_s=50.0)
    replay = Replay.load(out)
    # One row per 1 s env step from t = 1 s; a frame every 50 s from the first row, and the last.
    t = replay.frames["t_s"]
    np.testing.assert_allclose(np.diff(t[:-1]), 50.0, atol=1e-6)
    assert t[0] == replay.plots["t_s"][0] and t[-1] == replay.plots["t_s"][-1] == summary["time_s"]
    assert 0 < t[-1] - t[-2] <= 50.0
    assert replay.meta["controller"] == "pretrained"
    data = replay.render_data(len(replay) - 1)
    assert frame(data).shape == (360, 640, 3)
    assert np.array_equal(data["path_xy_m"].shape, (201, 2))


def test_the_page_keeps_its_parts_apart(run_dir, tmp_path):
    from deepsea_gym.replay import page_figure

    fig = page_figure(Replay.load(run_dir[0]))
    # The legend above the plots (below them it sat on the "t, s" axis title), few ticks on each 3D axis and
    # no axis squeezed flat (a narrow y span piled its tick labels), the state line off the screen.
    assert fig.layout.legend.y >= 1.0 and fig.layout.legend.yanchor == "bottom"
    scene = fig.layout.scene
    assert all(axis.nticks <= 6 for axis in (scene.xaxis, scene.yaxis, scene.zaxis))
    assert min(scene.aspectratio.x, scene.aspectratio.y) >= 0.25
    page = write_page(Replay.load(run_dir[0]), tmp_path / "replay.html").read_text(encoding="utf-8")
    assert 'id="replay-state" data-state="loading" aria-hidden="true" style="position:absolute;left:-10000px' in page


def test_the_page_embeds_names_as_text(run_dir, tmp_path):
    replay = Replay.load(run_dir[0])
    replay.meta["path"] = '</script><script>window.replayErrors.push("ran")</script><a href="x">link</a>'
    page = write_page(replay, tmp_path / "hostile.html").read_text(encoding="utf-8")
    assert "<script>window.replayErrors" not in page and '<a href="x">' not in page
    assert "&lt;a href=&quot;x&quot;&gt;" in page.replace("\\u0026", "&")
