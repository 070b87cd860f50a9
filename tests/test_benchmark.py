"""``deepsea benchmark``: a smoke run of the default task with both algorithms (2,000 steps asked; PPO's smallest
run is one rollout of 16 envs x 256 steps, 4,096), their evaluation against the baseline, the tables and
curves, and a second call that keeps the finished runs. The reference results themselves are not part of the
tests."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

import deepsea_gym
from conftest import run_cli
from deepsea_gym import ConfigError

# What `deepsea benchmark` runs by default: the default task (`--variants all` runs every variant with configs).
VARIANTS = ["DeepSeaPathFollowingYawRate-v0"]


@pytest.mark.slow
def test_a_smoke_run_of_the_default_task_with_both_algorithms(tmp_path):
    out = tmp_path / "bench"
    proc = run_cli(
        "benchmark", "--seeds", "1", "--timesteps", "2000", "--random-paths", "0", "--jobs", "2", "--out", out
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    for v in VARIANTS:
        for algorithm in ("ppo", "sac"):
            run = out / "runs" / v / algorithm / "seed_0"
            meta = json.loads((run / "meta.json").read_text())
            assert meta["finished"] and meta["timesteps"] >= 2000 and meta["seed"] == 0 and meta["variant"] == v
            # The run's env is the variant's (the config adds nothing to [env]).
            assert meta["env"] == {**deepsea_gym.variants()[v]["kwargs"]}
            assert (run / "evaluation" / "comparison.json").is_file()
    with open(out / "benchmark_summary.csv") as f:
        rows = list(csv.DictReader(f))
    assert [(r["variant"], r["algorithm"]) for r in rows][0] == ("(any)", "baseline")
    assert {(r["variant"], r["algorithm"]) for r in rows[1:]} == {(v, a) for v in VARIANTS for a in ("ppo", "sac")}
    assert float(rows[0]["success_rate_mean"]) == 1.0  # the baseline completes modes I and II
    assert (out / "learning_curves.png").stat().st_size > 0 and (out / "benchmark_runs.csv").is_file()
    assert "| DeepSeaPathFollowingYawRate-v0 | ppo | 1 |" in proc.stdout
    # Again: every run is kept, only the tables are made anew.
    again = run_cli("benchmark", "--seeds", "1", "--random-paths", "0", "--algorithms", "ppo", "--variants",
                    "DeepSeaPathFollowingYawRate-v0", "--out", out)
    assert again.returncode == 0, again.stdout + again.stderr
    assert "trained" not in again.stdout and "evaluated" not in again.stdout


@pytest.mark.parametrize("args, named", [
    (["--variants", "Nope-v1"], ["--variants Nope-v1", "DeepSeaMining-v1"]),
    (["--algorithms", "dqn"], ["--algorithms dqn", "ppo, sac"]),
    (["--seeds", "0"], ["--seeds 0", ">= 1"]),
    (["--jobs", "0"], ["--jobs 0", ">= 1"]),
])
def test_bad_benchmark_arguments_are_named(tmp_path, args, named):
    proc = run_cli("benchmark", "--out", tmp_path / "b", *args)
    assert proc.returncode == 2
    for part in named:
        assert part in proc.stderr, (part, proc.stderr)


def test_a_training_config_takes_a_variants_kwargs_under_its_own_env_table(tmp_path):
    from deepsea_training import config

    base = tmp_path / "c.toml"
    base.write_text('algorithm = "ppo"\ntimesteps = 10\nseed = 0\ntorch_threads = 1\nnum_envs = 1\nenv_threads = 1\n'
                    'variant = "DeepSeaMiningResidual-v1"\n[env]\nreward = { progress = 2.0 }\n'
                    '[checkpoints]\nevery_steps = 10\n[evaluation]\nevery_steps = 10\n')
    cfg = config.load(base, seed=5)
    assert cfg.seed == 5 and cfg.variant == "DeepSeaMiningResidual-v1"
    assert cfg.env["action_mode"] == "residual" and cfg.env["reward"] == {"progress": 2.0}
    base.write_text(base.read_text().replace("DeepSeaMiningResidual-v1", "Nope-v3"))
    with pytest.raises(ConfigError, match="variant = 'Nope-v3': must be one of .*DeepSeaMining-v1"):
        config.load(base)


def test_env_threads_are_overridden_by_the_rule_of_the_key_and_shared_out_by_the_benchmark(tmp_path, monkeypatch):
    from deepsea_training import benchmark, config

    base = tmp_path / "c.toml"
    base.write_text('algorithm = "ppo"\ntimesteps = 10\nseed = 0\ntorch_threads = 1\nnum_envs = 1\nenv_threads = 1\n'
                    '[checkpoints]\nevery_steps = 10\n[evaluation]\nevery_steps = 10\n')
    assert config.load(base, env_threads=2).env_threads == 2
    with pytest.raises(ConfigError, match="--env-threads 0: must be an integer >= 1"):
        config.load(base, env_threads=0)
    rllib = tmp_path / "r.toml"
    rllib.write_text('algorithm = "rllib_ppo"\ntimesteps = 10\n')
    with pytest.raises(ConfigError, match="--env-threads 2: only for SB3 configs"):
        config.load(rllib, env_threads=2)
    monkeypatch.setattr(benchmark.os, "sched_getaffinity", lambda pid: set(range(8)), raising=False)
    assert [benchmark.env_threads_per_run(j, 16) for j in (1, 2, 3, 9)] == [8, 4, 2, 1]
    assert benchmark.env_threads_per_run(1, 4) == 4


def _processes_naming(text: str) -> list[str]:
    """The command lines of this machine's processes that contain ``text``."""
    found = []
    for cmdline in Path("/proc").glob("[0-9]*/cmdline"):
        try:
            line = cmdline.read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:  # gone meanwhile
            continue
        if text in line:
            found.append(line)
    return found


@pytest.mark.slow
@pytest.mark.parametrize("to", ["group", "set"])
def test_a_signal_stops_the_set_with_nothing_unfinished_evaluated(tmp_path, to):
    """Ctrl-C (SIGINT to the process group, as a terminal sends it) or a SIGTERM to the set's process alone
    (a scheduler's, `kill PID`), which it passes on: each stops the running training with its state saved."""
    import os
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "bench"
    cmd = [sys.executable, "-m", "deepsea_gym.cli", "benchmark", "--seeds", "2", "--algorithms", "ppo", "--timesteps",
           "200000", "--random-paths", "0", "--jobs", "1", "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    first = out / "runs" / VARIANTS[0] / "ppo" / "seed_0"
    deadline = time.monotonic() + 120
    while not (first / "meta.json").is_file() and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.2)
    time.sleep(2.0)  # into its learning loop, where a signal saves a resumable state
    if to == "group":
        os.killpg(proc.pid, signal.SIGINT)
    else:
        proc.send_signal(signal.SIGTERM)
    stdout, stderr = proc.communicate(timeout=180)
    assert proc.returncode == 130, stdout + stderr
    assert "benchmark: stopped" in stderr and "run the same command to resume" in stderr
    meta = json.loads((first / "meta.json").read_text())
    assert meta["finished"] is False and meta["interrupted"] == ("SIGINT" if to == "group" else "SIGTERM")
    # Nothing unfinished was evaluated, the second seed was never started, and no child outlived the set.
    assert not (first / "evaluation").exists() and not (out / "runs" / VARIANTS[0] / "ppo" / "seed_1").exists()
    assert not (out / "benchmark.json").exists()
    assert not _processes_naming(str(out)), "a child of the set outlived it"
