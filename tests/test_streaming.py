"""Streamed scenario runs: ``deepsea simulate`` and ``deepsea_gym.simulate_to`` write
``timeseries.csv`` as the run goes, in bounded memory, with the same bytes as a held run."""

from __future__ import annotations

import math
import shutil
import tracemalloc
from collections import namedtuple

import numpy as np
import pytest

import deepsea_gym
from conftest import CONTROLS, SCENARIO_HEAD, SCENARIOS
from conftest import tomllib
from deepsea_gym.outputs import write_timeseries_csv



@pytest.mark.parametrize("name", ["turn_left", "pipe_hose_lazy_wave"])
def test_a_streamed_run_writes_the_held_runs_bytes_and_statistics(tmp_path, name):
    scenario = SCENARIOS / f"{name}.toml"
    held = deepsea_gym.simulate(scenario)
    write_timeseries_csv(held, tmp_path / "held.csv")
    run = deepsea_gym.simulate_to(scenario, tmp_path / "out")
    assert (tmp_path / "out" / "timeseries.csv").read_bytes() == (tmp_path / "held.csv").read_bytes()
    assert run.samples == held.samples and run.stride == 1
    for column in held.columns:
        values = held[column]
        stats = run.stats[column]
        assert stats["min"] == float(values.min()) and stats["max"] == float(values.max()), column
        assert stats["mean"] == min(max(math.fsum(values) / len(values), stats["min"]), stats["max"]), column
        assert run.last[column] == float(values[-1])
    if "miner_x_m" in held:
        expected = float(np.sum(np.hypot(np.diff(held["miner_x_m"]), np.diff(held["miner_y_m"]))))
        assert run.path_length_m == pytest.approx(expected, rel=1e-12)
    else:
        assert run.path_length_m is None
        np.testing.assert_array_equal(run.thinned["pipe_shape_m"], held["pipe_shape_m"])
    summary = deepsea_gym.outputs.json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["samples"] == held.samples and summary["columns"] == run.stats


def test_the_thinned_copy_is_every_power_of_two_th_sample_and_the_last(tmp_path):
    scenario = SCENARIOS / "pipe_tow_in_current.toml"
    held = deepsea_gym.simulate(scenario)
    run = deepsea_gym.simulate_to(scenario, tmp_path, plot_rows=16)
    n = held.samples
    stride = next(2**k for k in range(30) if math.ceil(n / 2**k) <= 16)
    assert run.stride == stride
    rows = list(range(0, n, stride)) + ([n - 1] if (n - 1) % stride else [])
    np.testing.assert_array_equal(run.thinned.table(), held.table()[rows])
    np.testing.assert_array_equal(run.thinned["pipe_shape_m"], held["pipe_shape_m"][rows])


def _traced_peak_mb(scenario: dict, out) -> float:
    tracemalloc.start()
    try:
        deepsea_gym.simulate_to(scenario, out, plot_rows=200)
        return tracemalloc.get_traced_memory()[1] / 1e6
    finally:
        tracemalloc.stop()


@pytest.mark.slow
def test_a_streamed_runs_memory_does_not_grow_with_its_length(tmp_path):
    scenario = tomllib.loads((SCENARIOS / "pipe_tow_in_current.toml").read_text())
    scenario["sample_interval_s"] = 0.1
    short, long = dict(scenario, duration_s=500.0), dict(scenario, duration_s=4000.0)
    # Held, the long run's rows and shapes (121 points) would take 40,001 x (14 + 363) x 8 B = 121 MB.
    held_mb = 40_001 * (14 + 121 * 3) * 8 / 1e6
    short_mb = _traced_peak_mb(short, tmp_path / "short")
    long_mb = _traced_peak_mb(long, tmp_path / "long")
    # Both peaks are a chunk (4,096 rows, 12 MB) and the thinned copy; 8x the length adds nothing.
    assert long_mb < 1.25 * short_mb + 2.0, (short_mb, long_mb)
    assert long_mb < held_mb / 4, (long_mb, held_mb)


def _long_miner_scenario(tmp_path):
    text = SCENARIO_HEAD.replace("duration_s = 20.0", "duration_s = 1e6").replace(
        "sample_interval_s = 0.5", "sample_interval_s = 0.01") + CONTROLS
    path = tmp_path / "long.toml"
    path.write_text(text)
    return path


Usage = namedtuple("Usage", "total used free")


def test_a_run_the_disk_cannot_take_is_refused_before_it_starts(tmp_path, monkeypatch):
    monkeypatch.setattr(shutil, "disk_usage", lambda path: Usage(10**12, 10**12 - 10**9, 10**9))
    out = tmp_path / "out"
    with pytest.raises(deepsea_gym.ConfigError) as info:
        deepsea_gym.simulate_to(_long_miner_scenario(tmp_path), out)
    message = str(info.value)
    for part in ("duration_s = 1000000.0", "sample_interval_s = 0.01", "GB of timeseries.csv", "1 GB free"):
        assert part in message, (part, message)
    assert not out.exists()


def test_a_run_too_long_to_hold_streams_and_an_interrupt_leaves_no_half_file(tmp_path, monkeypatch):
    scenario = _long_miner_scenario(tmp_path)
    # 1e8 samples of 29 values: 23 GB held, refused in memory; streamed it starts.
    with pytest.raises(deepsea_gym.ConfigError, match="in memory"):
        deepsea_gym.simulate(scenario)
    monkeypatch.setattr(shutil, "disk_usage", lambda path: Usage(10**15, 0, 10**15))
    told = []

    def progress(t_s, duration_s):
        told.append(t_s)
        if len(told) == 10_000:
            raise KeyboardInterrupt

    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        deepsea_gym.simulate_to(scenario, out, progress=progress)
    assert len(told) == 10_000 and told[-1] == pytest.approx(99.99)
    # Two chunks were written under a temporary name, which the interrupt removed.
    assert list(out.iterdir()) == []
