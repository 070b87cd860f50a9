"""RLlib on the native vector env and sweeps on Ray (item 3), on a local Ray started once
for this module (two CPUs, a small object store, no dashboard), so no other test waits for it."""

from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

ray = pytest.importorskip("ray", reason="the ray extra (pip install deepsea-gym[ray]); make test installs it")

from deepsea_gym.vector import DeepSeaMiningVectorEnv  # noqa: E402
from deepsea_gym import sweep  # noqa: E402
from deepsea_training import rllib  # noqa: E402

from conftest import CONFIGS, run_cli  # noqa: E402
from test_sweep import kill_after_rows, run_in_process, write_sweep  # noqa: E402

SMALL = {"num_env_runners": 2, "num_envs_per_env_runner": 2, "rollout_fragment_length": 32,
         "train_batch_size_per_learner": 128, "minibatch_size": 64, "num_epochs": 1, "fcnet_hiddens": [16, 16]}


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, object_store_memory=100 * 1024**2, log_to_driver=False)
    rllib.start_ray()  # registers the env creator with the running Ray
    yield
    ray.shutdown()


def _config(tmp_path: Path, **rl) -> rllib.RllibConfig:
    raw = {"algorithm": "rllib_ppo", "timesteps": 128, "seed": 0, "env": {"path": "mode_I", "max_episode_steps": 20},
           "rllib": {**SMALL, **rl}, "evaluation": {"every_steps": 10**6, "paths": ["mode_I"]}}
    source = tmp_path / "rllib.toml"
    source.write_text("# written by the test\n")
    return rllib.load(raw, str(source), None, dict(raw["env"]), [])


@pytest.mark.slow
def test_the_env_creator_gives_rllib_one_native_batch_with_next_step_autoreset():
    env = rllib.env_creator({"num_envs": 3, "path": "mode_I"})
    assert isinstance(env.unwrapped, DeepSeaMiningVectorEnv) and env.num_envs == 3
    assert env.metadata["autoreset_mode"].value == "NextStep"
    single = rllib.env_creator({"path": "mode_I"})
    assert single.observation_space == env.single_observation_space


@pytest.mark.slow
def test_no_two_env_runners_drive_the_same_paths():
    # RLlib resets runner k's env with the run's seed + k (ray/rllib/env/env_runner.py); with seed + i for
    # env i, runner 1's env 1 drove runner 2's env 0's paths, and runs of neighbouring seeds shared runners'
    # seeds. Here the two runners of runs seeded 0 and 1 (RLlib's seeds 1, 2 and 2, 3) start on 16
    # distinct paths, and their next ones differ too (each env draws them from its own stream).
    # The turn observation (the distance to the next turn, its angle) tells one random path from another.
    task = {"path": "random", "task": {"turn_observation": True}}
    runs = [(run_seed, run_seed + k) for run_seed in (0, 1) for k in (1, 2)]
    runners = [rllib.env_creator({"num_envs": 4, "run_seed": run_seed, **task}) for run_seed, _ in runs]
    first = np.concatenate([env.reset(seed=seed)[0] for env, (_, seed) in zip(runners, runs)])
    assert len({row.tobytes() for row in first}) == 16
    actions = np.zeros((4, 4), np.float32)
    for env in runners:
        for _ in range(3):
            env.step(actions)
    assert len({row.tobytes() for env in runners for row in env.reset()[0]}) == 16
    # A numpy integer seed is a seed as an int is.
    assert np.array_equal(runners[0].reset(seed=np.int64(1))[0], runners[0].reset(seed=1)[0])
    # Given seeds are kept: the list form seeds env i with the i-th.
    obs, _ = runners[0].reset(seed=[5, 6, 7, 8])
    plain = DeepSeaMiningVectorEnv(num_envs=4, **task)
    assert np.array_equal(obs, plain.reset(seed=5)[0])


@pytest.mark.slow
def test_deepsea_train_runs_rllib_and_evaluate_takes_its_checkpoint(tmp_path):
    # The CLI in its own process, before this module's Ray is up: it starts (and ends) its own.
    config = tmp_path / "tiny.toml"
    text = (CONFIGS / "train" / "rllib_ppo.toml").read_text()
    for key, value in {
        "num_envs_per_env_runner": "2",
        "rollout_fragment_length": "32",
        "train_batch_size_per_learner": "128",
        "minibatch_size": "64",
        "num_epochs": "1",
    }.items():
        text = "\n".join(
            f"{key} = {value}" if line.split("=")[0].strip() == key else line for line in text.splitlines()
        )
    text = text.replace('paths = ["mode_I", "mode_II"]', 'paths = ["mode_I"]')
    config.write_text(text)
    out = tmp_path / "run"
    proc = run_cli("train", "--config", config, "--timesteps", "256", "--out", out, "--no-progress-bar")
    assert proc.returncode == 0, proc.stderr[-2000:]
    meta = json.loads((out / "meta.json").read_text())
    assert meta["algorithm"] == "rllib_ppo" and meta["timesteps"] >= 256 and meta["env_steps_per_s"] > 0
    with open(out / "learning_curve.csv") as f:
        rows = list(csv.DictReader(f))
    assert (
        list(rows[0]) == ["timesteps", "eval_return_mean", "eval_length_mean", "eval_success_rate"]
        and int(rows[-1]["timesteps"]) >= 256
    )
    with open(out / rllib.TRAINING_LOG) as f:
        log = list(csv.DictReader(f))
    # One row an iteration (128 steps each), the learner's terms filled in.
    assert list(log[0]) == rllib.TRAINING_LOG_COLUMNS and len(log) >= 2
    # The learner's terms every iteration (the runners' episode columns fill once an episode has ended).
    assert all(row[k] != "" for row in log for k in ("entropy", "policy_loss", "vf_loss", "vf_explained_var"))
    assert (out / "checkpoint" / "rllib_checkpoint.json").is_file()
    # The config standardises observations: the filter's statistics, of every step sampled, beside the checkpoint.
    saved = json.loads((out / "checkpoint" / rllib.OBSERVATION_FILTER_FILE).read_text())
    assert saved["count"] >= 256 and len(saved["mean"]) == len(saved["std"]) == 36 and saved["clip"] == 10.0
    # Again into the same folder: refused without --overwrite, nothing of the run touched.
    again = run_cli("train", "--config", config, "--timesteps", "256", "--out", out)
    assert again.returncode == 2 and "--overwrite" in again.stderr
    # A relative path, as a user types it from the run's parent folder.
    evaluated = run_cli(
        "evaluate", "--mode", "I", "--controller", "run", "--out", tmp_path / "eval", "--no-plot", cwd=tmp_path
    )
    assert evaluated.returncode == 0, evaluated.stderr[-2000:]
    summary = json.loads((tmp_path / "eval" / "summary.json").read_text())
    assert summary["controller"] == "rllib:run" and summary["time_s"] > 0
    # Without the run's meta.json the checkpoint's env is unknown: said, not a traceback.
    (out / "meta.json").unlink()
    blind = run_cli("evaluate", "--mode", "I", "--controller", out, "--out", tmp_path / "eval2", "--no-plot")
    assert blind.returncode == 2 and "meta.json" in blind.stderr and "Traceback" not in blind.stderr
    shutil.rmtree(out)


@pytest.mark.slow
def test_a_sweep_killed_on_ray_resumes_with_no_row_lost_or_duplicated(tmp_path):
    # The CLI before this module's Ray is up: it starts its own, which the kill takes down with it.
    file = write_sweep(tmp_path)
    out = tmp_path / "out"
    kill_after_rows(["--num-cpus", "2"], file, out)
    done_before = len(sweep.read_results(out))
    assert 3 <= done_before < 8
    again = run_cli("sweep", file, "--out", out, "--num-cpus", "2", "--config-dir", CONFIGS)
    assert again.returncode == 0, again.stderr[-2000:]
    assert f"{done_before} of 8 episodes already" in again.stdout and "Ray, 2 CPUs" in again.stdout
    reference = tmp_path / "in_process"
    run_in_process(file, reference)
    assert sweep.read_results(out) == sweep.read_results(reference)


@pytest.mark.slow
def test_a_sweep_on_ray_gives_the_rows_of_the_in_process_batch(local_ray, tmp_path):
    file = write_sweep(tmp_path)
    on_ray = sweep.run(file, tmp_path / "ray", config_dir=CONFIGS, quiet=True, log=lambda _: None)
    assert on_ray.engine.startswith("Ray, 2 CPUs, 4 tasks of up to 2") and on_ray.ran == 8
    run_in_process(file, tmp_path / "in_process")
    assert sweep.read_results(tmp_path / "ray") == sweep.read_results(tmp_path / "in_process")
    assert ray.is_initialized(), "the sweep leaves a Ray it did not start running"


@pytest.mark.slow
def test_a_trained_controller_s_sweep_rows_on_ray_are_the_in_process_rows(local_ray, tmp_path):
    folder = tmp_path / "sweep"
    file = write_sweep(folder, seeds=1)
    file.write_text(file.read_text().replace("seeds = 1\n", 'seeds = 1\ncontrollers = ["pretrained"]\n'))
    on_ray = sweep.run(file, tmp_path / "ray", config_dir=CONFIGS, quiet=True, log=lambda _: None)
    assert on_ray.ran == 4 and on_ray.failed == 0
    run_in_process(file, tmp_path / "in_process")
    rows = sweep.read_results(tmp_path / "ray")
    assert rows == sweep.read_results(tmp_path / "in_process")
    assert {r["controller"] for r in rows} == {"pretrained"} and all(r["path_completed"] == "true" for r in rows)


@pytest.mark.slow
def test_a_two_runner_ppo_iteration_samples_the_native_vector_env(local_ray, tmp_path):
    algo = rllib._ppo_config(_config(tmp_path)).build_algo()
    try:
        result = algo.train()
        # Two runners x two envs x 32 steps: one batch of 128 env steps, from both runners.
        assert result["env_runners"]["num_env_steps_sampled_lifetime"] >= 128
        kinds = algo.env_runner_group.foreach_env_runner(lambda runner: type(runner.env.unwrapped).__name__,
                                                         local_env_runner=False)
        assert kinds == ["DeepSeaMiningVectorEnv", "DeepSeaMiningVectorEnv"]
        action = rllib.deterministic_action(
            algo.get_module(), np.zeros(algo.get_module().observation_space.shape, np.float32)
        )
        assert action.shape == (4,) and np.all(np.abs(action) <= 1)
    finally:
        algo.stop()


@pytest.mark.slow
def test_every_runner_acts_behind_the_filter_and_weights_the_evaluation_applies(local_ray, tmp_path):
    """After each training iteration the two remote runners' observation filters hold the local runner's
    statistics, which observation_filter() reads for the evaluation and the checkpoints, and every runner's
    policy weights (the inference-only module: no critic) are the learner's, free log std included: the
    policy is evaluated as it was trained and sampled."""
    from ray.rllib.core import COMPONENT_ENV_TO_MODULE_CONNECTOR

    cfg = _config(tmp_path, vf_share_layers=False, free_log_std=True)  # SB3's network, as the configs run it
    cfg.policy["observation_filter"] = True
    algo = rllib._ppo_config(cfg).build_algo()
    try:
        for _ in range(2):
            steps = algo.train()["env_runners"]["num_env_steps_sampled_lifetime"]
            frozen = rllib.observation_filter(algo)
            assert frozen.count >= steps
            remote = algo.env_runner_group.foreach_env_runner(
                lambda runner: runner.get_state(components=COMPONENT_ENV_TO_MODULE_CONNECTOR), local_env_runner=False)
            assert len(remote) == 2
            for state in remote:
                theirs = rllib.runner_filter(state)
                assert theirs.count == frozen.count
                np.testing.assert_array_equal(theirs.mean, frozen.mean)
                np.testing.assert_array_equal(theirs.std, frozen.std)
            learner = {k: v.detach().numpy() for k, v in algo.learner_group._learner.module["default_policy"]
                       .state_dict().items()}
            runners = [{k: v.detach().numpy() for k, v in algo.get_module().state_dict().items()}]
            # A remote runner holds the single-agent module itself.
            runners += algo.env_runner_group.foreach_env_runner(
                lambda runner: {k: v.detach().numpy().copy() for k, v in runner.module.state_dict().items()},
                local_env_runner=False)
            for weights in runners:
                assert "pi.log_std" in weights and weights.keys() <= learner.keys()
                for key, value in weights.items():
                    np.testing.assert_array_equal(value, learner[key], err_msg=key)
    finally:
        algo.stop()


@pytest.mark.slow
def test_the_policy_table_is_checked_and_starts_the_policy_s_spread(tmp_path):
    from deepsea_gym import ConfigError

    base = {"algorithm": "rllib_ppo", "timesteps": 128, "env": {"path": "mode_I"}, "rllib": SMALL}
    for bad, message in [({"log_std_init": 5}, "policy.log_std_init = 5: must be a number from -5 to 1"),
                         ({"reward_scale": 0}, "policy.reward_scale = 0"), ({"lr": 1}, "policy.lr: not a key here"),
                         ({"observation_filter": 1}, "policy.observation_filter = 1: must be true or false")]:
        with pytest.raises(ConfigError, match=message.replace(".", r"\.")):
            rllib.load({**base, "policy": bad}, "t.toml", None, dict(base["env"]), [])
    cfg = rllib.load(
        {**base, "policy": {"log_std_init": -1.5, "reward_scale": 0.5}}, "t.toml", None, dict(base["env"]), []
    )
    spec = rllib._ppo_config(cfg).get_rl_module_spec()
    single = rllib.env_creator({"path": "mode_I"})
    spec.observation_space, spec.action_space = single.observation_space, single.action_space
    module = spec.build()
    import torch

    inputs = module.forward_inference({"obs": torch.zeros((1, *module.observation_space.shape))})["action_dist_inputs"][
        0
    ]
    assert torch.allclose(inputs[4:], torch.full((4,), -1.5), atol=0.2), inputs
    # The scale is the training env's only: rewards times 0.5, the observations untouched.
    env = rllib.env_creator({"num_envs": 2, "path": "mode_I", "reward_scale": 0.5})
    plain = rllib.env_creator({"num_envs": 2, "path": "mode_I"})
    (o1, _), (o2, _) = env.reset(seed=3), plain.reset(seed=3)
    action = np.zeros((2, 4), np.float32)
    (o1, r1, *_), (o2, r2, *_) = env.step(action), plain.step(action)
    np.testing.assert_array_equal(o1, o2)
    np.testing.assert_allclose(r1, 0.5 * r2, rtol=1e-6)


@pytest.mark.slow
def test_sb3_s_reward_clip_adam_epsilon_and_minibatch_advantages(monkeypatch):
    """The last three of SB3's PPO's ways: the normalised rewards clipped (only with the normalisation), Adam's
    epsilon, and each minibatch's advantages standardised over its unmasked steps."""
    import torch
    from deepsea_gym import ConfigError
    from deepsea_training.rllib_module import SB3LikePPOLearner
    from ray.rllib.core.columns import Columns
    from ray.rllib.evaluation.postprocessing import Postprocessing

    base = {"algorithm": "rllib_ppo", "timesteps": 128, "env": {"path": "mode_I"}, "rllib": SMALL}
    for bad, message in [({"reward_clip": 10.0}, "policy.reward_clip needs policy.reward_normalization = true"),
                         ({"adam_epsilon": 1.0}, "policy.adam_epsilon = 1.0: must be a number from 1e-12 to 0.01"),
                         ({"minibatch_advantage_normalization": 1},
                          "policy.minibatch_advantage_normalization = 1: must be true or false")]:
        with pytest.raises(ConfigError, match=message.replace(".", r"\.")):
            rllib.load({**base, "policy": bad}, "t.toml", None, dict(base["env"]), [])
    policy = {"reward_normalization": True, "reward_clip": 0.01, "adam_epsilon": 1e-5,
              "minibatch_advantage_normalization": True}
    config = rllib._ppo_config(rllib.load({**base, "policy": policy}, "t.toml", None, dict(base["env"]), []))
    assert config.learner_class is SB3LikePPOLearner
    assert config.learner_config_dict == {"adam_epsilon": 1e-5, "minibatch_advantage_normalization": True}
    assert config.env_config["reward_clip"] == 0.01
    learner = config.build_learner(env=rllib.env_creator({"path": "mode_I"}))
    assert learner.get_optimizer().param_groups[0]["eps"] == 1e-5
    # The clip holds every training reward within it (the env's first rewards are far larger than 0.01).
    env = rllib.env_creator({"num_envs": 2, "path": "mode_I", "reward_normalization_gamma": 0.999, "reward_clip": 0.01})
    env.reset(seed=3)
    rewards = np.concatenate([env.step(np.ones((2, 4), np.float32))[1] for _ in range(30)])
    assert np.abs(rewards).max() <= 0.01 and np.abs(rewards).max() == pytest.approx(0.01)
    # The per-minibatch standardisation, seen by the parent's loss: mean 0 and spread 1 over the unmasked steps.
    seen = {}

    def parent_loss(self, *, module_id, config, batch, fwd_out):
        seen["advantages"] = batch[Postprocessing.ADVANTAGES]
        return torch.zeros(())

    from ray.rllib.algorithms.ppo.torch.ppo_torch_learner import PPOTorchLearner

    advantages = torch.tensor([3.0, 5.0, 7.0, 100.0])
    batch = {Postprocessing.ADVANTAGES: advantages, Columns.LOSS_MASK: torch.tensor([True, True, True, False])}
    monkeypatch.setattr(PPOTorchLearner, "compute_loss_for_module", parent_loss)
    learner.compute_loss_for_module(module_id="default_policy", config=config, batch=batch, fwd_out={})
    valid = seen["advantages"][:3]
    assert float(valid.mean()) == pytest.approx(0.0, abs=1e-6) and float(valid.std()) == pytest.approx(1.0, rel=1e-5)
    assert batch[Postprocessing.ADVANTAGES] is advantages, "the caller's batch is left as it was"


@pytest.mark.slow
def test_sb3_s_return_rule_gives_vecnormalize_s_rewards():
    """reward_normalization_return = "sb3" divides the rewards as SB3's VecNormalize does (its returns restart
    from zero after each episode): the same env, seed and actions, SB3's VecNormalize over the same-step SB3
    env against the wrapper over the next-step Gymnasium one (its reset steps left out), through several
    stall endings. Gymnasium's NormalizeReward, which carries the terminal reward into the next episode,
    divides by a different spread. One env: with more, a next-step env's reset steps shift each env's updates
    against SB3's same-step ones, and the running statistics agree only in distribution."""
    from deepsea_gym.vector import DeepSeaMiningVecEnv
    from stable_baselines3.common.vec_env import VecNormalize

    from deepsea_training import config as training_config

    # The default task's endings (a stall ends an episode within a minute of random driving).
    kwargs = dict(training_config.load(CONFIGS / "train" / "ppo.toml", timesteps=None).env, path="mode_I")
    rng = np.random.default_rng(0)
    actions = np.clip(rng.normal(0.0, 0.6, (700, 1, 4)), -1, 1).astype(np.float32)
    sb3 = VecNormalize(DeepSeaMiningVecEnv(1, seed=5, threads=1, **kwargs), norm_obs=False, norm_reward=True,
                       gamma=0.999, clip_reward=1e9)
    sb3.reset()
    expected, ends = [], 0
    for a in actions:
        _, reward, done, _ = sb3.step(a)
        expected.append(float(reward[0]))
        ends += int(done[0])
    assert ends >= 3, "the test needs several episode ends"
    got = {}
    for rule in ("sb3", "gymnasium"):
        env = rllib.env_creator({"num_envs": 1, "reward_normalization_gamma": 0.999,
                                 "reward_normalization_return": rule, **kwargs})
        env.reset(seed=[5])
        rewards, resetting = [], False
        step = 0
        while step < len(actions):
            _, reward, terminated, truncated, _ = env.step(actions[step] if not resetting else actions[step] * 0)
            if not resetting:
                rewards.append(float(reward[0]))
                step += 1
            resetting = bool(terminated[0] or truncated[0])
        got[rule] = np.array(rewards)
    np.testing.assert_allclose(got["sb3"], expected, rtol=1e-6, atol=1e-9)
    assert not np.allclose(got["gymnasium"], expected, rtol=1e-3)


@pytest.mark.slow
def test_shuffle_first_epoch_draws_the_first_minibatches_at_random(monkeypatch):
    """RLlib's minibatch iterator runs its first epoch over the batch in the order given (whole episodes, as
    sampled) and shuffles only when it wraps round; with shuffle_first_epoch the first minibatch is a random
    draw of the whole batch, as each of SB3's are, and every row is still used once an epoch."""
    from deepsea_gym import ConfigError
    from ray.rllib.algorithms.ppo.torch.ppo_torch_learner import PPOTorchLearner
    from ray.rllib.core.columns import Columns
    from ray.rllib.policy.sample_batch import MultiAgentBatch, SampleBatch
    from ray.rllib.utils.metrics import NUM_ENV_STEPS_SAMPLED_LIFETIME

    seen: list[np.ndarray] = []

    def recording_loss(self, *, module_id, config, batch, fwd_out):
        names = batch[Columns.OBS][:, 0].numpy().astype(int)
        # The loss mask travels with its row (every third row masked below).
        assert (batch[Columns.LOSS_MASK].numpy() == (names % 3 != 0)).all()
        seen.append(names.copy())
        return fwd_out[Columns.ACTION_DIST_INPUTS].sum() * 0.0

    monkeypatch.setattr(PPOTorchLearner, "compute_loss_for_module", recording_loss)
    env = rllib.env_creator({"path": "mode_I"})
    rows, minibatch = 256, 64
    obs = np.zeros((rows, env.observation_space.shape[0]), np.float32)
    obs[:, 0] = np.arange(rows)  # each row names itself

    def first_epoch(policy):
        base = {"algorithm": "rllib_ppo", "timesteps": 128, "env": {"path": "mode_I"}, "rllib": SMALL,
                "policy": policy}
        config = rllib._ppo_config(rllib.load(base, "t.toml", None, dict(base["env"]), []))
        learner = config.build_learner(env=env)
        batch = SampleBatch({Columns.OBS: obs, Columns.ACTIONS: np.zeros((rows, 4), np.float32),
                             Columns.ACTION_LOGP: np.zeros(rows, np.float32),
                             Columns.ACTION_DIST_INPUTS: np.zeros((rows, 8), np.float32),
                             Columns.LOSS_MASK: np.arange(rows) % 3 != 0,
                             "advantages": np.ones(rows, np.float32), "value_targets": np.ones(rows, np.float32)})
        seen.clear()
        # Two epochs, as PPO runs more than one (RLlib shuffles only then); the first epoch's minibatches are read.
        learner.update(batch=MultiAgentBatch({"default_policy": batch}, env_steps=rows),
                       timesteps={NUM_ENV_STEPS_SAMPLED_LIFETIME: 0}, num_epochs=2, minibatch_size=minibatch,
                       shuffle_batch_per_epoch=True)
        assert len(seen) == 2 * rows // minibatch
        return seen[: rows // minibatch]

    plain = first_epoch({"adam_epsilon": 1e-5})
    assert [m.tolist() for m in plain] == [list(range(i, i + minibatch)) for i in range(0, rows, minibatch)], (
        "RLlib now shuffles its first epoch itself: shuffle_first_epoch may be dropped")
    shuffled = first_epoch({"adam_epsilon": 1e-5, "shuffle_first_epoch": True})
    assert sorted(np.concatenate(shuffled).tolist()) == list(range(rows))
    assert shuffled[0].tolist() != list(range(minibatch))
    # A random draw of the batch: its rows spread over the whole of it, not one run of it.
    assert shuffled[0].max() - shuffled[0].min() > rows // 2
    with pytest.raises(ConfigError, match=r"policy\.shuffle_first_epoch = 1: must be true or false"):
        rllib.load({"algorithm": "rllib_ppo", "policy": {"shuffle_first_epoch": 1}}, "t.toml", None, {}, [])


@pytest.mark.slow
def test_sb3_s_policy_network_separate_encoders_and_a_free_log_std(tmp_path):
    from deepsea_gym import ConfigError

    base = {"algorithm": "rllib_ppo", "timesteps": 128, "env": {"path": "mode_I"}}
    with pytest.raises(ConfigError, match=r"rllib\.vf_share_layers = 0: must be true or false"):
        rllib.load({**base, "rllib": {**SMALL, "vf_share_layers": 0}}, "t.toml", None, dict(base["env"]), [])
    cfg = rllib.load({**base, "rllib": {**SMALL, "vf_share_layers": False, "free_log_std": True},
                      "policy": {"log_std_init": -0.5}}, "t.toml", None, dict(base["env"]), [])
    spec = rllib._ppo_config(cfg).get_rl_module_spec()
    single = rllib.env_creator({"path": "mode_I"})
    spec.observation_space, spec.action_space = single.observation_space, single.action_space
    module = spec.build()
    names = [n for n, _ in module.named_parameters()]
    assert any(n.startswith("encoder.actor_encoder") for n in names)
    assert any(n.startswith("encoder.critic_encoder") for n in names)
    assert module.pi.log_std.tolist() == [-0.5] * 4


@pytest.mark.slow
def test_orthogonal_init_starts_every_observation_near_a_zero_mean_action():
    import torch

    from deepsea_gym import ConfigError

    base = {"algorithm": "rllib_ppo", "timesteps": 128, "env": {"path": "mode_I"}, "rllib": SMALL}
    with pytest.raises(ConfigError, match=r"policy\.orthogonal_init = 1: must be true or false"):
        rllib.load({**base, "policy": {"orthogonal_init": 1}}, "t.toml", None, dict(base["env"]), [])
    single = rllib.env_creator({"path": "mode_I"})
    obs = torch.as_tensor(np.random.default_rng(0).normal(size=(64, *single.observation_space.shape)),
                          dtype=torch.float32)
    means = {}
    for orthogonal in (False, True):
        torch.manual_seed(0)
        cfg = rllib.load({**base, "policy": {"log_std_init": -0.5, "orthogonal_init": orthogonal}}, "t.toml", None,
                         dict(base["env"]), [])
        spec = rllib._ppo_config(cfg).get_rl_module_spec()
        spec.observation_space, spec.action_space = single.observation_space, single.action_space
        module = spec.build()
        inputs = module.forward_inference({"obs": obs})["action_dist_inputs"]
        means[orthogonal] = inputs[:, :4].abs().max().item()
        if orthogonal:
            assert torch.allclose(inputs[:, 4:], torch.full_like(inputs[:, 4:], -0.5), atol=0.05)
            first = [m for m in module.encoder.modules() if isinstance(m, torch.nn.Linear)][0].weight
            rows = first @ first.T  # 64 rows of a wider matrix: orthogonal rows of norm sqrt(2)
            assert torch.allclose(rows, 2.0 * torch.eye(rows.shape[0]), atol=1e-4)
    # SB3's gain of 0.01 at the policy's output against torch's default uniform.
    assert means[True] < 0.1 and means[False] > 3 * means[True], means


@pytest.mark.slow
def test_reward_normalization_divides_the_training_rewards_by_their_running_spread():
    from gymnasium.wrappers.vector import NormalizeReward

    from deepsea_gym import ConfigError

    base = {"algorithm": "rllib_ppo", "timesteps": 128, "env": {"path": "mode_I"}, "rllib": {**SMALL, "gamma": 0.99}}
    with pytest.raises(ConfigError, match="give one"):
        rllib.load({**base, "policy": {"reward_normalization": True, "reward_scale": 0.1}}, "t.toml", None,
                   dict(base["env"]), [])
    cfg = rllib.load({**base, "policy": {"reward_normalization": True}}, "t.toml", None, dict(base["env"]), [])
    env_config = rllib._ppo_config(cfg).env_config
    assert env_config["reward_normalization_gamma"] == 0.99
    env = rllib.env_creator({**env_config, "num_envs": 2})
    assert isinstance(env, NormalizeReward) and env.gamma == 0.99


@pytest.mark.slow
def test_the_saved_observation_filter_standardises_as_rllib_s_own():
    from ray.rllib.utils.filter import MeanStdFilter, RunningStat

    rng = np.random.default_rng(0)
    own = MeanStdFilter((3,), clip=10.0)
    for x in rng.normal([1.0, -2.0, 0.0], [0.5, 3.0, 1e-3], size=(200, 3)):
        own(x)
    stats = RunningStat.from_state(own.running_stats.to_state())
    frozen = rllib.ObservationFilter(stats.mean, stats.std, 10.0, stats.num_pushes)
    obs = np.array([[1.2, 4.0, 0.5], [0.0, -2.0, -0.001]])
    for o in obs:
        assert np.allclose(frozen(o), own(o, update=False), rtol=1e-6, atol=1e-6)
    assert frozen(obs[0])[2] == 10.0  # 500 spreads out: clipped, as RLlib clips


def _sync_cycles(filter_class, rng, iterations=6, pushes=400):
    """Two runners' filters and the local one through RLlib's sync: each runner pushes its new observations,
    the local filter merges the runners' states, and the merged state goes back to every filter."""
    import gymnasium as gym

    space = gym.spaces.Box(-np.inf, np.inf, (3,), np.float32)
    local, *runners = (filter_class(clip_by_value=10.0) for _ in range(3))
    for f in (local, *runners):
        f.input_observation_space = space  # as the runner's pipeline sets it (given at construction it fails)
    seen = []
    for _ in range(iterations):
        for runner in runners:
            runner.get_state()  # builds its filters
            for x in rng.normal([0.99, 3.6, -2.0], [0.02, 2.0, 0.5], size=(pushes, 3)):
                runner._filters[None](x)
                seen.append(x)
        merged = local.merge_states([runner.get_state() for runner in runners])
        for f in (local, *runners):
            f.set_state(merged)
    from ray.rllib.core import COMPONENT_ENV_TO_MODULE_CONNECTOR

    stats = rllib.runner_filter({COMPONENT_ENV_TO_MODULE_CONNECTOR: {type(local).__name__: local.get_state()}})
    return stats, np.array(seen)


@pytest.mark.slow
def test_the_merged_observation_filter_is_the_statistics_of_every_runner_s_observations():
    """The filter merged from two runners over six syncs has the mean and spread (n - 1) of all the
    observations they pushed, to rounding; RLlib's own merge pulls the mean towards zero (the canary says when
    RLlib mends it, and the subclass can go)."""
    from ray.rllib.connectors.env_to_module import MeanStdFilter

    from deepsea_training.rllib_module import RunnerMergedMeanStdFilter

    mended, seen = _sync_cycles(RunnerMergedMeanStdFilter, np.random.default_rng(0))
    assert mended.count == len(seen)
    np.testing.assert_allclose(mended.mean, seen.mean(axis=0), rtol=1e-10)
    np.testing.assert_allclose(mended.std, seen.std(axis=0, ddof=1), rtol=1e-6)  # RLlib's std is float32
    theirs, _ = _sync_cycles(MeanStdFilter, np.random.default_rng(0))
    assert theirs.count == len(seen)
    assert abs(theirs.mean[0] - 0.99) > 0.3, (
        f"RLlib's MeanStdFilter now merges its runners' means right ({theirs.mean[0]:.4f} for 0.99): "
        "RunnerMergedMeanStdFilter can go")
