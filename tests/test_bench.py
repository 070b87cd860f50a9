"""``deepsea bench miner``: one JSON object with --json, one human line without (no timing assertions)."""

from __future__ import annotations

import json

import pytest

import deepsea_gym

from conftest import run_cli


def test_bench_json():
    proc = run_cli("bench", "miner", "--json", "--duration", "20")
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout)  # the whole output is exactly one JSON object
    assert isinstance(result, dict)
    assert result["sim_s_per_wall_s"] > 0
    assert result["threads"] == 1
    assert result["dt_s"] > 0
    assert result["sim_duration_s"] == 20.0
    assert result["elements_per_track"] >= 1
    assert result["steps"] >= 1 and result["wall_s"] > 0


def test_bench_line():
    proc = run_cli("bench", "miner", "--duration", "5")
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("miner: ") and "sim-s per wall-s" in lines[0] and "1 thread)" in lines[0]


def test_bench_rejects_bad_duration():
    # The core owns the rule (run::bench) and names its argument.
    proc = run_cli("bench", "miner", "--duration", "-1")
    assert proc.returncode == 2 and proc.stderr.startswith("deepsea: error:")
    assert "sim_duration_s = -1" in proc.stderr


def test_bench_pipe_json():
    proc = run_cli("bench", "pipe", "--json", "--duration", "20")
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout)
    assert result["target"] == "pipe"
    assert result["threads"] == 1 and result["dt_s"] > 0
    assert result["lift_pipe_elements"] == 80 and result["hose_elements"] == 40  # 800 m and 400 m in 10 m
    assert result["sim_s_per_wall_s"] > 0 and result["explicit_baseline_sim_s_per_wall_s"] > 0
    assert result["static_solve_s"] > 0


def test_bench_static_json():
    proc = run_cli("bench", "static", "--json", "--draws", "3", "--seed", "1")
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout)
    assert result["target"] == "static" and result["draws"] == 3 and result["seed"] == 1
    # These three draws (seed 1) are inside the ranges where 999 of 1,000 starts converge: all three must.
    assert result["converged_count"] == 3
    assert result["converged_fraction"] == result["converged_count"] / 3
    assert result["median_solve_s"] > 0 and result["max_solve_s"] >= result["median_solve_s"]
    assert len(result["failures"]) == 3 - result["converged_count"]
    assert result["ranges"]["surface_speed_m_s"] == [0.0, 0.5] and result["ranges"]["turn_with_depth_deg"] == [
        -90.0,
        90.0,
    ]


def test_bench_static_rejects_bad_draws():
    proc = run_cli("bench", "static", "--draws", "0")
    assert proc.returncode == 2 and "draws = 0" in proc.stderr


@pytest.mark.slow
def test_bench_train_json():
    # The training package's benchmark, found through the deepsea.benchmarks entry point: both rates and
    # their ratio in one object (a short run; no timing assertions).
    proc = run_cli("bench", "train", "--json", "--timesteps", "512", "--repeats", "1")
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout)
    assert result["target"] == "train" and result["num_envs"] == 16 and result["torch_threads"] == 1
    assert result["native_steps_per_s"] > 0 and result["trivial_steps_per_s"] > 0
    assert abs(result["native_over_trivial"] - result["native_steps_per_s"] / result["trivial_steps_per_s"]) < 1e-12
    assert abs(result["env_share_of_training_time"] - (1 - result["native_over_trivial"])) < 1e-12
    # By default the default task's config, whose untrained policy turns the miner on most steps.
    assert result["config"].endswith("ppo.toml") and result["variant"] == "DeepSeaPathFollowingYawRate-v0"


@pytest.mark.slow
def test_bench_train_takes_another_config_and_names_a_missing_one():
    proc = run_cli("bench", "train", "--json", "--timesteps", "256", "--repeats", "1", "--train-config", "ppo_residual")
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["config"].endswith("ppo_residual.toml")
    proc = run_cli("bench", "train", "--train-config", "no_such_config")
    assert proc.returncode == 2 and "no_such_config.toml" in proc.stderr


@pytest.mark.slow
def test_bench_train_rejects_bad_repeats():
    proc = run_cli("bench", "train", "--repeats", "0")
    assert proc.returncode == 2 and "--repeats = 0" in proc.stderr


@pytest.mark.slow
def test_soak_reports_rate_memory_and_threads():
    from deepsea_gym.bench import bench_soak

    r = bench_soak(steps=640, num_envs=4)
    assert r["steps"] == 640 and r["steps_per_s"] > 0
    assert r["rss_mb_end"] > 0 and isinstance(r["rss_mb_per_100k_steps"], float)
    assert r["threads_end"] == r["threads_start"]
    with pytest.raises(deepsea_gym.ConfigError, match="steps = 0"):
        bench_soak(steps=0)
