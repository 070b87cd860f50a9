"""``deepsea train``, trained controllers in ``deepsea evaluate``, the bundled policy and ``deepsea compare``."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

import deepsea_gym
from conftest import run_cli

ROOT = Path(__file__).resolve().parents[1]
DEMO = ROOT / "configs" / "train" / "demo.toml"


@pytest.mark.slow
def test_a_short_training_run_saves_a_model_that_loads_and_evaluates(tmp_path):
    run = tmp_path / "run"
    config = tmp_path / "demo.toml"
    # A checkpoint inside the short run, to evaluate it as it stands.
    config.write_text(DEMO.read_text().replace("every_steps = 25000", "every_steps = 256")
                      .replace("ship_along_m_s = 0.15", "ship_along_m_s = 0.25"))
    proc = run_cli("train", "--config", config, "--timesteps", "512", "--out", run, "--no-progress-bar")
    assert proc.returncode == 0, proc.stderr
    assert "trained ppo" in proc.stdout
    for name in ("model.zip", "vecnormalize.pkl", "meta.json", "train_config.toml"):
        assert (run / name).is_file(), name
    assert list((run / "tb").rglob("events.out.tfevents.*")), "TensorBoard logs"
    meta = json.loads((run / "meta.json").read_text())
    assert meta["timesteps"] >= 512 and meta["algorithm"] == "ppo"
    proc = run_cli("train", "--config", config, "--timesteps", "512", "--out", run, "--resume", "--no-progress-bar")
    assert proc.returncode == 0, proc.stderr
    assert json.loads((run / "meta.json").read_text())["timesteps"] >= 1024
    out = tmp_path / "eval"
    proc = run_cli("evaluate", "--mode", "I", "--controller", run / "model.zip", "--out", out, "--no-plot")
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["controller"] == "model" and "cross_track_rms_m" in summary
    checkpoint = run / "checkpoints" / "ppo_256_steps.zip"
    assert checkpoint.is_file() and (run / "checkpoints" / "ppo_vecnormalize_256_steps.pkl").is_file()
    proc = run_cli("evaluate", "--mode", "I", "--controller", checkpoint, "--out", tmp_path / "ckpt", "--no-plot")
    assert proc.returncode == 0, proc.stderr
    assert json.loads((tmp_path / "ckpt" / "summary.json").read_text())["controller"] == "ppo_256_steps"
    from deepsea_training.evaluate import Controller

    # A checkpoint acts with its run's scales (meta.json in the run folder, written when training starts).
    assert Controller(str(checkpoint)).env_kwargs()["residual"]["ship_along_m_s"] == 0.25
    bundled = tmp_path / "bundled"
    proc = run_cli("bundle", checkpoint, "--why", "a test", "--into", bundled)
    assert proc.returncode == 0, proc.stderr
    meta = json.loads((bundled / "meta.json").read_text())
    assert meta["bundled_model_timesteps"] == 256 and meta["selected"] == "a test"
    assert Controller(str(bundled)).env_kwargs()["residual"]["ship_along_m_s"] == 0.25


@pytest.mark.slow
def test_bad_training_configs_name_the_key(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(DEMO.read_text().replace('algorithm = "ppo"', 'algorithm = "dqn"') + "\nlearning_rat = 1\n")
    proc = run_cli("train", "--config", bad, "--out", tmp_path / "x")
    assert proc.returncode == 2
    assert "algorithm = 'dqn'" in proc.stderr and "learning_rat" in proc.stderr
    proc = run_cli("train", "--config", tmp_path / "none.toml", "--out", tmp_path / "x")
    assert proc.returncode == 2 and "no such training config" in proc.stderr


def test_gsde_keys_are_taken_and_checked(tmp_path):
    from deepsea_training import config

    good = tmp_path / "sde.toml"
    good.write_text(DEMO.read_text().replace("[ppo]", "[ppo]\nuse_sde = true\nsde_sample_freq = 16"))
    assert config.load(good).hyper["use_sde"] is True
    bad = tmp_path / "bad_sde.toml"
    bad.write_text(DEMO.read_text().replace("[ppo]", "[ppo]\nuse_sde = 1"))
    with pytest.raises(deepsea_gym.ConfigError, match=r"ppo.use_sde = 1: must be true or false"):
        config.load(bad)


def test_sac_keys_are_taken_and_checked(tmp_path):
    from deepsea_training import config

    good = tmp_path / "sac.toml"
    sac = 'algorithm = "sac"'
    good.write_text(DEMO.read_text().replace('algorithm = "ppo"', sac)
                    .replace("[sac]", '[sac]\nent_coef = "auto_0.1"\nuse_sde = true\nlog_std_init = -2.0\n'
                                      'gradient_steps = 2'))
    hyper = config.load(good).hyper
    assert hyper["ent_coef"] == "auto_0.1" and hyper["use_sde"] is True and hyper["gradient_steps"] == 2
    bad = tmp_path / "bad.toml"
    bad.write_text(DEMO.read_text().replace('algorithm = "ppo"', sac).replace("[sac]", '[sac]\nent_coef = "auto0.1"'))
    with pytest.raises(deepsea_gym.ConfigError, match=r"sac.ent_coef = 'auto0.1': must be a number, \"auto\""):
        config.load(bad)
    # A learnt temperature is SAC's; PPO's entropy coefficient is a number.
    bad.write_text(DEMO.read_text().replace("ent_coef = 0.0", 'ent_coef = "auto"'))
    with pytest.raises(deepsea_gym.ConfigError, match=r"ppo.ent_coef = 'auto': must be a number$"):
        config.load(bad)


@pytest.mark.slow
def test_sac_resumes_with_its_replay_buffer(tmp_path):
    config = tmp_path / "sac.toml"
    config.write_text(DEMO.read_text().replace('algorithm = "ppo"', 'algorithm = "sac"')
                      .replace("learning_starts = 2000", "learning_starts = 64").replace("num_envs = 8", "num_envs = 2")
                      .replace("every_steps = 25000", "every_steps = 128")
                      .replace("every_steps = 10000", "every_steps = 100000"))
    run = tmp_path / "run"
    proc = run_cli("train", "--config", config, "--timesteps", "400", "--out", run, "--no-progress-bar")
    assert proc.returncode == 0, proc.stderr
    assert (run / "replay_buffer.pkl").is_file()
    # The checkpoints keep the newest replay buffer only (each is as big as the buffer is full).
    assert [p.name for p in (run / "checkpoints").glob("sac_replay_buffer_*")] == ["sac_replay_buffer_384_steps.pkl"]
    proc = run_cli("train", "--config", config, "--timesteps", "128", "--out", run, "--resume", "--no-progress-bar")
    assert proc.returncode == 0, proc.stderr
    assert "empty one" not in proc.stderr
    import pickle

    with open(run / "replay_buffer.pkl", "rb") as f:
        assert pickle.load(f).size() * 2 >= 528  # transitions of both parts (size() counts per env)


@pytest.mark.slow
def test_init_fine_tunes_a_trained_model_with_the_config_s_hyperparameters(tmp_path):
    from stable_baselines3 import PPO

    run = tmp_path / "run"
    config = tmp_path / "finetune.toml"
    # The bundled direct policy acts on the heading task (its model was trained at a learning rate of 5e-5).
    config.write_text((ROOT / "configs" / "train" / "ppo_finetune_heading.toml").read_text())
    proc = run_cli("train", "--config", config, "--init", "pretrained-direct", "--timesteps", "4096",
                   "--out", run, "--no-progress-bar")
    assert proc.returncode == 0, proc.stderr
    meta = json.loads((run / "meta.json").read_text())
    assert meta["initialised_from"].endswith("pretrained_direct/model.zip") and meta["timesteps"] == 4096
    assert PPO.load(run / "model.zip", device="cpu").learning_rate == 1e-4  # the config's, not the model's 5e-5
    # A model that acts otherwise is refused, naming why.
    proc = run_cli("train", "--config", "ppo_finetune_direct", "--init", "pretrained-direct", "--out", tmp_path / "r2")
    assert proc.returncode == 2 and "action_mode is 'heading', the config's 'yaw_rate'" in proc.stderr


@pytest.mark.slow
def test_imitation_fits_the_baseline_before_ppo_and_keeps_the_warm_start_as_a_checkpoint(tmp_path):
    from stable_baselines3 import PPO

    run = tmp_path / "run"
    config = tmp_path / "imitation.toml"
    config.write_text((ROOT / "configs" / "train" / "ppo_heading_imitation.toml").read_text()
                      .replace("steps = 65536", "steps = 4096").replace("rounds = 2", "rounds = 1"))
    proc = run_cli("train", "--config", config, "--timesteps", "2048", "--out", run, "--no-progress-bar")
    assert proc.returncode == 0, proc.stderr
    meta = json.loads((run / "meta.json").read_text())
    # The baseline's collection, then one the fitted policy drives (DAgger), each labelled by the baseline.
    assert meta["imitation"]["transitions"] == 2 * 4096 and meta["imitation"]["noise"] == 0.1
    assert [r["driver"] for r in meta["imitation"]["rounds_driven"]] == ["baseline", "policy"]
    # The fitted mean is the baseline's action to a few hundredths of the box; the spread is the config's.
    assert meta["imitation"]["action_mse"] < 1e-3
    warm = PPO.load(run / "checkpoints" / "ppo_0_steps.zip", device="cpu")
    assert float(warm.policy.log_std.mean()) == pytest.approx(-2.0)
    assert (run / "checkpoints" / "ppo_vecnormalize_0_steps.pkl").is_file()
    # A warm start is one of PPO's and needs an action mode that has the baseline's action.
    bad = tmp_path / "bad.toml"
    bad.write_text(config.read_text().replace('variant = "DeepSeaPathFollowingHeading-v0"',
                                              'variant = "DeepSeaPathFollowingYawRate-v0"')
                   .replace("noise = 0.1", "noise = 3"))
    proc = run_cli("train", "--config", bad, "--out", tmp_path / "r2")
    assert proc.returncode == 2
    assert "imitation.noise = 3: must be in [0, 1]" in proc.stderr and "action_mode 'yaw_rate'" in proc.stderr


@pytest.mark.slow
def test_the_bundled_policy_completes_mode_i():
    summary = deepsea_gym.evaluate("I", controller="pretrained")
    assert summary["path_completed"] is True
    assert summary["limit_violations"] == []
    assert summary["lift_deflection_max_deg"] < 8.0


@pytest.mark.slow
def test_the_bundled_direct_policy_steers_an_unseen_random_path_to_its_end():
    # random:31: a pattern no training run drew (they draw 63-bit seeds) and neither the choice of the bundled
    # model (random:100-119) nor the reported comparison (random:0-19) used.
    summary = deepsea_gym.evaluate("random", seed=31, controller="pretrained-direct")
    assert summary["path_completed"] is True and summary["limit_violations"] == []
    assert summary["cost_step_share"] == 0.0


@pytest.mark.slow
def test_compare_puts_controllers_side_by_side(tmp_path):
    proc = run_cli("compare", "--controllers", "baseline", "pretrained", "--random", "1", "--out", tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "completed / paths" in proc.stdout and "deflection max" in proc.stdout
    with open(tmp_path / "comparison.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [r["controller"] for r in rows] == ["baseline", "pretrained"]
    assert all(r["paths"] == "3" for r in rows)
    result = json.loads((tmp_path / "comparison.json").read_text())
    assert result["paths"] == ["mode_I", "mode_II", "random:0"]
    assert (tmp_path / "comparison.png").read_bytes().startswith(b"\x89PNG")


def test_compare_can_take_its_random_seeds_elsewhere(tmp_path):
    """Checkpoints chosen on random:100.. and reported on random:0.. are not chosen on the report's paths."""
    from deepsea_training.compare import paths_for

    assert paths_for(2, first_random=100) == ["mode_I", "mode_II", "random:100", "random:101"]
    proc = run_cli("compare", "--controllers", "baseline", "--random", "1", "--first-random", "-1", "--out", tmp_path)
    assert proc.returncode == 2 and "--first-random -1" in proc.stderr


@pytest.mark.parametrize("controller", ["nothing.zip", "ppo"])
def test_evaluate_refuses_an_unknown_controller(tmp_path, controller):
    proc = run_cli("evaluate", "--mode", "I", "--controller", controller, "--out", tmp_path)
    assert proc.returncode == 2
    assert controller in proc.stderr and "pretrained" in proc.stderr


def test_a_trained_controller_acts_on_one_torch_thread():
    # Its actions, and so an evaluation's trajectory, are then the same on every machine whatever its cores.
    import torch

    from deepsea_training.evaluate import Controller

    torch.set_num_threads(2)
    Controller("pretrained-direct")
    assert torch.get_num_threads() == 1
