"""Shared helpers: the tests run against the installed package (``make build``), from any folder."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10, as the package does (deepsea_gym.load_toml)
    import tomli as tomllib  # noqa: F401 - the tests' TOML reader

REPO = Path(__file__).resolve().parents[1]
CONFIGS = REPO / "configs"
SCENARIOS = CONFIGS / "scenarios"

REQUIRED_COLUMNS = [
    "t_s", "miner_x_m", "miner_y_m", "miner_z_m", "miner_roll_deg", "miner_pitch_deg", "miner_yaw_deg",
    "miner_u_m_s", "miner_v_m_s", "miner_yaw_rate_deg_s", "miner_sinkage_m", "slip_left", "slip_right",
    "track_speed_left_m_s", "track_speed_right_m_s", "thrust_left_n", "thrust_right_n", "resistance_total_n",
]

SCENARIO_HEAD = """\
system = "paper"
components = ["miner"]
duration_s = 20.0
sample_interval_s = 0.5
"""

CONTROLS = """
[[controls]]
t_s = 0.0
left_track_m_s = 0.5
right_track_m_s = 0.5
"""


def run_cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    """``deepsea ARGS`` in a subprocess of this interpreter, output captured as text."""
    return subprocess.run([sys.executable, "-m", "deepsea_gym.cli", *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, timeout=600)


@pytest.fixture
def write_scenario(tmp_path):
    """Write a scenario TOML (by default a short valid straight run) into tmp_path; returns its path."""

    def write(body: str | None = None, *, name: str = "case.toml") -> Path:
        path = tmp_path / name
        path.write_text(SCENARIO_HEAD + CONTROLS if body is None else body, encoding="utf-8")
        return path

    return write
