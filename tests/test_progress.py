"""Progress bars: on a terminal `deepsea evaluate` draws one (tqdm, on stderr); piped, or with --quiet,
it draws none, so logs and CI output stay clean."""

from __future__ import annotations

import fcntl
import os
import pty
import struct
import subprocess
import sys
import termios
import threading
from pathlib import Path

import pytest

from conftest import run_cli


def run_in_terminal(tmp_path, *args: str) -> tuple[int, str]:
    """Runs the CLI with stdout and stderr on a pseudo-terminal; returns its exit code and all it wrote."""
    master, slave = pty.openpty()
    # A terminal of 100 x 30 characters (a new pseudo-terminal is 0 x 0, where a bar has no room).
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 30, 100, 0, 0))
    chunks: list[bytes] = []

    def read() -> None:
        while True:
            try:
                data = os.read(master, 65536)
            except OSError:  # the terminal closed
                return
            if not data:
                return
            chunks.append(data)

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    proc = subprocess.run([sys.executable, "-m", "deepsea_gym", *args], stdin=slave, stdout=slave, stderr=slave,
                          cwd=tmp_path, timeout=300)
    os.close(slave)
    reader.join(timeout=10)
    os.close(master)
    return proc.returncode, b"".join(chunks).decode(errors="replace")


@pytest.mark.slow
def test_evaluate_draws_a_bar_on_a_terminal_only(tmp_path):
    code, text = run_in_terminal(tmp_path, "evaluate", "--mode", "I", "--out", "on_terminal", "--no-plot")
    assert code == 0, text
    assert "mode I:" in text and "%|" in text and "m/s, t = " in text, text[-2000:]
    code, text = run_in_terminal(tmp_path, "evaluate", "--mode", "I", "--out", "quiet", "--no-plot", "--quiet")
    assert code == 0 and "%|" not in text, text[-2000:]
    proc = run_cli("evaluate", "--mode", "I", "--out", str(tmp_path / "piped"), "--no-plot")
    assert proc.returncode == 0 and "%|" not in proc.stderr and "%|" not in proc.stdout, proc.stderr


def test_progress_callable_sees_the_path_and_can_stop_the_run():
    import pytest

    import deepsea_gym

    seen = []

    def progress(time_s, path_s_m, path_length_m):
        seen.append((time_s, path_s_m, path_length_m))
        if time_s >= 20.0:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        deepsea_gym.evaluate("I", plot=False, progress=progress)
    assert seen[0][0] == 0.0 and seen[-1][0] == 20.0 and seen[-1][2] > 500.0
    assert all(b[1] >= a[1] for a, b in zip(seen, seen[1:]))


@pytest.mark.slow
def test_simulate_shows_simulated_time_and_the_time_left_on_a_terminal_only(tmp_path):
    scenario = str(Path(__file__).resolve().parents[1] / "configs" / "scenarios" / "pipe_tow_in_current.toml")
    code, text = run_in_terminal(tmp_path, "simulate", scenario, "--out", "on_terminal")
    assert code == 0, text
    # tqdm's bar: the simulated seconds done of the duration, and the wall time elapsed<left.
    assert "pipe_tow_in_current:" in text and "sim-s" in text and "<" in text, text[-2000:]
    code, text = run_in_terminal(tmp_path, "simulate", scenario, "--out", "quiet", "--quiet")
    assert code == 0 and "sim-s" not in text, text[-2000:]


def test_simulate_progress_callable_can_stop_the_run():
    import pytest

    import deepsea_gym

    seen = []

    def progress(time_s, duration_s):
        seen.append((time_s, duration_s))
        if time_s >= 2.0:
            raise KeyboardInterrupt

    scenario = Path(__file__).resolve().parents[1] / "configs" / "scenarios" / "straight.toml"
    with pytest.raises(KeyboardInterrupt):
        deepsea_gym.simulate(scenario, progress=progress)
    assert seen[0][0] == 0.0 and seen[-1][0] >= 2.0 and all(d == seen[0][1] for _, d in seen)
