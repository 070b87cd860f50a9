"""RLlib PPO on the native vector env (``deepsea train --config configs/train/rllib_ppo.toml``), on a local
Ray or a cluster (``--ray-address``), and RLlib checkpoints as controllers (``deepsea evaluate --controller
RUN_OR_CHECKPOINT_DIR``).

Each env runner steps one Rust batch: RLlib's new API stack builds its envs with ``gym.make_vec(...,
vectorization_mode=config.gym_env_vectorize_mode)``, and with ``"vector_entry_point"`` the registered
creator below returns a :class:`~deepsea_gym.vector.DeepSeaMiningVectorEnv` with next-step autoreset, the
mode RLlib's runners assume. The run folder has the same shape as an SB3 run's where the two meet:
``train_config.toml``, ``meta.json`` (algorithm ``rllib_ppo``, the env's keywords, ``env_steps_per_s``
over the time in RLlib's training iterations) and
``learning_curve.csv`` (``curve.CURVE_COLUMNS``: deterministic episodes on the config's evaluation paths,
as SB3's EvalCallback gives), then ``checkpoint/`` (the last) and
``checkpoints/step_<N>/``. Ray (``pip install deepsea-gym[ray]``) is imported only here and in
``rllib_module`` (the policy module's class)."""

from __future__ import annotations

import csv
import json
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from deepsea_gym import ConfigError

from .curve import write_curve

ENV_NAME = "deepsea_mining"
ALGORITHM = "rllib_ppo"
# The [rllib] table: RLlib's own names (PPOConfig.env_runners / .training), so its documentation applies.
RLLIB_KEYS = {"num_env_runners", "num_envs_per_env_runner", "rollout_fragment_length", "sample_timeout_s",
              "train_batch_size_per_learner",
              "minibatch_size", "num_epochs", "lr", "gamma", "lambda_", "clip_param", "entropy_coeff", "vf_clip_param",
              "fcnet_hiddens", "vf_share_layers", "free_log_std", "use_kl_loss", "kl_coeff", "grad_clip",
              "vf_loss_coeff"}
# The [rllib] keys that go to the policy module's model_config (the rest to PPOConfig.env_runners/.training).
# RLlib's defaults share the encoder between policy and value (vf_share_layers) and output the log std
# from the network; SB3's MlpPolicy has separate networks and a free log std.
MODEL_KEYS = ("fcnet_hiddens", "vf_share_layers", "free_log_std")
# The [policy] table: what SB3's run has and RLlib's PPO does not. log_std_init: the Gaussian policy's
# initial log standard deviation (SB3's log_std_init; RLlib's starts near 0, a standard deviation of 1,
# which in the residual task drives the full correction at random); reward_scale: the training rewards'
# factor (SB3's VecNormalize divides them by the running spread of the returns; the learning curve's
# evaluation returns stay in the env's units); observation_filter: RLlib's MeanStdFilter connector on the
# runners' observations (SB3's VecNormalize of the observations, clipped at the same 10 spreads), with its
# merge of the remote runners' statistics mended (rllib_module.RunnerMergedMeanStdFilter).
# reward_normalization: the training rewards divided by the running spread of their discounted return
# (gymnasium's NormalizeReward on each runner's batch, at the config's gamma), which is VecNormalize's
# reward division, where reward_scale is a fixed factor; one of the two. orthogonal_init: the layers
# initialised as SB3's (orthogonal, the policy's output at a gain of 0.01; deepsea_training/rllib_module.py).
# reward_clip: the normalised rewards clipped at ± this (VecNormalize's clip_reward, 10 by default).
# adam_epsilon: Adam's eps (SB3's 1e-5; RLlib's torch default 1e-8). minibatch_advantage_normalization: the
# advantages standardised in each minibatch, as SB3 does, not once over the batch as RLlib does.
# shuffle_first_epoch: the train batch shuffled before the first epoch too, as SB3 shuffles every epoch (RLlib
# shuffles only between epochs, so its first epoch's minibatches are runs of a few envs' episodes).
# reward_normalization_return: whose running return the rewards are divided by the spread of: "gymnasium"
# (the default; its NormalizeReward restarts the return from the terminal reward at a termination, carries
# that into the next episode and runs on through a truncation) or "sb3" (VecNormalize's: the return restarts
# from zero after every episode's end).
POLICY_KEYS = {"log_std_init", "reward_scale", "observation_filter", "reward_normalization", "orthogonal_init",
               "reward_clip", "adam_epsilon", "minibatch_advantage_normalization", "shuffle_first_epoch",
               "reward_normalization_return"}
POLICY_FLAGS = ("observation_filter", "reward_normalization", "orthogonal_init", "minibatch_advantage_normalization",
                "shuffle_first_epoch")
# The [policy] keys that go to SB3LikePPOLearner's learner_config_dict.
LEARNER_KEYS = ("adam_epsilon", "minibatch_advantage_normalization", "shuffle_first_epoch")
# The numbers of [policy]: their allowed ranges.
POLICY_RANGES = {"log_std_init": (-5.0, 1.0), "adam_epsilon": (1e-12, 1e-2)}
OBSERVATION_CLIP = 10.0
# The filter's statistics as the policy last saw them, beside each checkpoint: plain JSON (mean, std,
# clip, count), so that evaluation applies the same standardisation without RLlib's runner state.
OBSERVATION_FILTER_FILE = "observation_filter.json"
# The [ray] table: a local Ray's size (ignored with --ray-address, where the cluster has its own).
RAY_KEYS = {"num_cpus", "object_store_memory_mb"}
TOP_KEYS = {
    "algorithm",
    "timesteps",
    "seed",
    "torch_threads",
    "variant",
    "env",
    "rllib",
    "policy",
    "ray",
    "checkpoints",
    "evaluation",
}
CHECKPOINT = "checkpoint"


def env_creator(context: Any):
    """RLlib's env creator: the single env, or with ``num_envs`` in the context (the vector entry point
    RLlib registers) one native batch on one thread, autoresetting in the next step."""
    from deepsea_gym.env import DeepSeaMiningEnv
    from deepsea_gym.vector import DeepSeaMiningVectorEnv

    kwargs = dict(context)
    num_envs = kwargs.pop("num_envs", None)
    scale = kwargs.pop("reward_scale", None)
    normalize_gamma = kwargs.pop("reward_normalization_gamma", None)
    return_rule = kwargs.pop("reward_normalization_return", DEFAULT_RETURN_RULE)
    reward_clip = kwargs.pop("reward_clip", None)
    run_seed = kwargs.pop("run_seed", None)
    if num_envs is None:
        env = DeepSeaMiningEnv(**kwargs)
        if scale is not None:
            from gymnasium.wrappers import TransformReward

            env = TransformReward(env, lambda r: scale * r)
        return env
    from gymnasium.wrappers.vector import TransformReward as TransformVectorReward

    # One runner is one Ray actor holding one CPU: its batch steps on one thread.
    env = _RunnerSeeds(DeepSeaMiningVectorEnv(num_envs=num_envs, threads=1, autoreset_mode="next_step", **kwargs),
                       run_seed)
    if normalize_gamma is not None:
        env = RETURN_RULES[return_rule](env, gamma=normalize_gamma)
        if reward_clip is not None:
            env = TransformVectorReward(env, lambda r: np.clip(r, -reward_clip, reward_clip))
    if scale is not None:
        env = TransformVectorReward(env, lambda r: scale * r)
    return env


class EpisodeReturnNormalizeReward(gym.vector.VectorWrapper):
    """The rewards divided by the running spread of each env's discounted return, which restarts from zero after
    every episode's end (terminated or truncated): SB3's VecNormalize reward rule (its epsilon 1e-8 too).
    Gymnasium's NormalizeReward instead restarts the return from the terminal reward and carries it into the
    next episode, which with short, penalised episodes and gamma near 1 widens the spread it divides by. For
    a next-step autoreset env: the step that resets an env is no step of an episode and updates nothing, as
    SB3 (resetting in the same step) has no such step."""

    def __init__(self, env, gamma: float, epsilon: float = 1e-8):
        from gymnasium.vector import AutoresetMode
        from gymnasium.wrappers.utils import RunningMeanStd

        super().__init__(env)
        if env.metadata.get("autoreset_mode") != AutoresetMode.NEXT_STEP:
            raise ValueError("EpisodeReturnNormalizeReward needs a next-step autoreset vector env")
        self.return_rms = RunningMeanStd(shape=())
        self.returns = np.zeros(self.num_envs)
        self.resetting = np.zeros(self.num_envs, bool)
        self.gamma, self.epsilon = gamma, epsilon

    def reset(self, *, seed=None, options=None):
        self.returns[:] = 0.0
        self.resetting[:] = False
        return self.env.reset(seed=seed, options=options)

    def step(self, actions):
        obs, reward, terminated, truncated, info = self.env.step(actions)
        stepping = ~self.resetting
        self.returns[stepping] = self.returns[stepping] * self.gamma + reward[stepping]
        if stepping.any():
            self.return_rms.update(self.returns[stepping])
        normalized = reward / np.sqrt(self.return_rms.var + self.epsilon)
        self.resetting = np.logical_or(terminated, truncated)
        self.returns[self.resetting] = 0.0
        return obs, normalized, terminated, truncated, info


# [policy] reward_normalization_return's values (load() checks them) and the wrappers they name.
RETURN_RULES = {"gymnasium": gym.wrappers.vector.NormalizeReward, "sb3": EpisodeReturnNormalizeReward}
DEFAULT_RETURN_RULE = "gymnasium"


class _RunnerSeeds(gym.vector.VectorWrapper):
    """RLlib resets runner k's env with the run's seed + k, and the vector env seeds its env i with
    seed + i, so runner 1's env i + 1 would draw runner 2's env i's paths, and runs of neighbouring seeds
    would share runners' seeds. With the run's seed known (``run_seed`` in the env config), a reset with
    RLlib's seed s seeds the envs from numpy's SeedSequence([run_seed, s - run_seed]), the run and the
    runner's index (63-bit seeds): no two runners of any two runs share a path stream. Without it,
    SeedSequence(s). A list of seeds is passed on as given."""

    def __init__(self, env, run_seed: int | None = None):
        super().__init__(env)
        self.run_seed = run_seed

    def reset(self, *, seed=None, options=None):
        if seed is not None and not isinstance(seed, (list, tuple, np.ndarray)):
            entropy = int(seed) if self.run_seed is None else [self.run_seed, int(seed) - self.run_seed]
            state = np.random.SeedSequence(entropy).generate_state(self.num_envs, np.uint64)
            seed = [int(x >> np.uint64(1)) for x in state]
        return self.env.reset(seed=seed, options=options)


@dataclass
class RllibConfig:
    source: str
    timesteps: int
    seed: int
    torch_threads: int
    env: dict[str, Any]
    rllib: dict[str, Any]
    ray: dict[str, Any]
    policy: dict[str, Any]
    checkpoint_every: int
    eval_every: int
    eval_paths: list[str] = field(default_factory=list)
    algorithm: str = ALGORITHM


def load(raw: dict[str, Any], source: str, timesteps: int | None, env: dict[str, Any],
         problems: list[str]) -> RllibConfig:
    """The checked ``rllib_ppo`` config (``config.load`` hands it the table, the env's keywords it resolved
    from ``variant`` and ``[env]``, and the problems it found there); every problem named."""

    def unknown(table: dict, allowed: set[str], where: str) -> None:
        problems.extend(
            f"{where}{k}: not a key here; known: {', '.join(sorted(allowed))}" for k in table if k not in allowed
        )

    def whole(table: dict, key: str, where: str, lo: int, default: int) -> int:
        v = table.get(key, default)
        if isinstance(v, bool) or not isinstance(v, int) or v < lo:
            problems.append(f"{where}{key} = {v!r}: must be an integer >= {lo}")
            return default
        return v

    unknown(raw, TOP_KEYS, "")
    rl = dict(raw.get("rllib", {}))
    unknown(rl, RLLIB_KEYS, "rllib.")
    for key, value in rl.items():
        if key == "fcnet_hiddens":
            if not (
                isinstance(value, list)
                and value
                and all(isinstance(x, int) and not isinstance(x, bool) and x > 0 for x in value)
            ):
                problems.append(f"rllib.fcnet_hiddens = {value!r}: must be a list of layer sizes > 0")
        elif key in {"use_kl_loss", "vf_share_layers", "free_log_std"}:
            if not isinstance(value, bool):
                problems.append(f"rllib.{key} = {value!r}: must be true or false")
        elif key in {"num_env_runners", "num_envs_per_env_runner", "rollout_fragment_length",
                     "train_batch_size_per_learner", "minibatch_size", "num_epochs"}:
            whole(rl, key, "rllib.", 0 if key == "num_env_runners" else 1, 1)
        elif isinstance(value, bool) or not isinstance(value, (int, float)) or not value >= 0:
            problems.append(f"rllib.{key} = {value!r}: must be a number >= 0")
    policy = dict(raw.get("policy", {}))
    unknown(policy, POLICY_KEYS, "policy.")
    for key, value in policy.items():
        if key == "reward_normalization_return":
            if value not in RETURN_RULES:
                problems.append(f"policy.reward_normalization_return = {value!r}: must be one of "
                                f"{', '.join(repr(r) for r in RETURN_RULES)}")
            continue
        if key in POLICY_FLAGS:
            if not isinstance(value, bool):
                problems.append(f"policy.{key} = {value!r}: must be true or false")
            continue
        low, high = POLICY_RANGES.get(key, (1e-6, 1e3))
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not low <= value <= high:
            problems.append(f"policy.{key} = {value!r}: must be a number from {low:g} to {high:g}")
    if policy.get("reward_normalization") and "reward_scale" in policy:
        problems.append("policy.reward_normalization = true and policy.reward_scale: give one (a running or a fixed "
                        "division of the rewards)")
    if "reward_normalization_return" in policy and not policy.get("reward_normalization"):
        problems.append("policy.reward_normalization_return needs policy.reward_normalization = true (it says which "
                        "running return the rewards are normalised by)")
    if "reward_clip" in policy and not policy.get("reward_normalization"):
        problems.append("policy.reward_clip needs policy.reward_normalization = true (it clips the normalised "
                        "rewards, as VecNormalize's clip_reward does)")
    ray_table = dict(raw.get("ray", {}))
    unknown(ray_table, RAY_KEYS, "ray.")
    for key in ray_table:
        whole(ray_table, key, "ray.", 1, 1)
    checkpoints = dict(raw.get("checkpoints", {}))
    unknown(checkpoints, {"every_steps"}, "checkpoints.")
    evaluation = dict(raw.get("evaluation", {}))
    unknown(evaluation, {"every_steps", "paths"}, "evaluation.")
    paths = evaluation.get("paths", ["mode_I", "mode_II"])
    if not (isinstance(paths, list) and all(isinstance(p, str) for p in paths)):
        problems.append(f"evaluation.paths = {paths!r}: must be a list of path names")
        paths = []
    cfg = RllibConfig(
        source=source,
        timesteps=timesteps if timesteps is not None else whole(raw, "timesteps", "", 1, 1),
        seed=whole(raw, "seed", "", 0, 0),
        torch_threads=whole(raw, "torch_threads", "", 1, 1),
        env=env, rllib=rl, ray=ray_table, policy=policy,
        checkpoint_every=whole(checkpoints, "every_steps", "checkpoints.", 1, 100_000),
        eval_every=whole(evaluation, "every_steps", "evaluation.", 1, 50_000),
        eval_paths=paths,
    )
    if timesteps is not None and (isinstance(timesteps, bool) or timesteps < 1):
        problems.append(f"--timesteps {timesteps}: must be >= 1")
    if problems:
        raise ConfigError(f"{source}: " + "; ".join(problems))
    return cfg


def _ppo_config(cfg: RllibConfig):
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.core.rl_module.rl_module import RLModuleSpec

    from .rllib_module import ResidualPPOModule, SB3LikePPOLearner

    rl = cfg.rllib
    model_config = {"fcnet_hiddens": [64, 64], **{k: rl[k] for k in MODEL_KEYS if k in rl}}
    for key in ("log_std_init", "orthogonal_init"):
        if key in cfg.policy:
            model_config[key] = cfg.policy[key]
    env_config = dict(cfg.env, run_seed=cfg.seed)  # env_creator seeds each runner's envs from it
    if "reward_scale" in cfg.policy:
        env_config["reward_scale"] = cfg.policy["reward_scale"]  # env_creator applies it to the training envs
    if cfg.policy.get("reward_normalization"):
        env_config["reward_normalization_gamma"] = rl.get("gamma", PPOConfig().gamma)
        env_config["reward_normalization_return"] = cfg.policy.get("reward_normalization_return", DEFAULT_RETURN_RULE)
        if "reward_clip" in cfg.policy:
            env_config["reward_clip"] = cfg.policy["reward_clip"]
    learner_config = {k: cfg.policy[k] for k in LEARNER_KEYS if k in cfg.policy}
    runner_keys = ("num_env_runners", "num_envs_per_env_runner", "rollout_fragment_length", "sample_timeout_s")
    connectors = {}
    if cfg.policy.get("observation_filter"):
        from .rllib_module import RunnerMergedMeanStdFilter

        connectors["env_to_module_connector"] = lambda env, spaces=None, device=None: RunnerMergedMeanStdFilter(
            clip_by_value=OBSERVATION_CLIP)
    # RLlib's PPO loss beside SB3's: its KL penalty (use_kl_loss, kl_coeff 0.2 by default; SB3 has none),
    # the gradient's clip (grad_clip; SB3 clips its norm at 0.5) and the value loss's weight (vf_loss_coeff,
    # 1 against SB3's 0.5): each settable, to measure which makes RLlib's run differ from SB3's.
    training_keys = ("train_batch_size_per_learner", "minibatch_size", "num_epochs", "lr", "gamma", "lambda_",
                     "clip_param", "entropy_coeff", "vf_clip_param", "use_kl_loss", "kl_coeff", "grad_clip",
                     "vf_loss_coeff")
    return (
        PPOConfig()
        .environment(ENV_NAME, env_config=env_config)
        .env_runners(gym_env_vectorize_mode="vector_entry_point", num_cpus_per_env_runner=1, **connectors,
                     **{k: rl[k] for k in runner_keys if k in rl})
        .training(**{k: rl[k] for k in training_keys if k in rl})
        .learners(num_learners=0,
                  **({"learner_class": SB3LikePPOLearner, "learner_config_dict": learner_config} if learner_config
                     else {}))
        .rl_module(rl_module_spec=RLModuleSpec(module_class=ResidualPPOModule, model_config=model_config))
        .debugging(seed=cfg.seed)
    )


def start_ray(cfg: RllibConfig | None = None, address: str | None = None) -> bool:
    """A local Ray of the config's size (no dashboard, a small object store), or the cluster at
    ``address``; the env creator is registered with it. True when this call started Ray."""
    from ray.tune.registry import register_env

    from deepsea_gym.sweep import start_ray as start

    size = cfg.ray if cfg is not None else {}
    started = start(address, size.get("num_cpus"), size.get("object_store_memory_mb", 200))
    register_env(ENV_NAME, env_creator)
    return started


@dataclass
class ObservationFilter:
    """A MeanStdFilter's statistics, frozen: the standardisation the policy was trained behind."""

    mean: np.ndarray
    std: np.ndarray
    clip: float
    count: int

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        # RLlib's MeanStdFilter without its update: (x - mean) / (std + 1e-6), clipped.
        return np.clip((obs - self.mean) / (self.std + 1e-6), -self.clip, self.clip).astype(np.float32)

    def save(self, folder: Path) -> None:
        from deepsea_gym.outputs import write_json

        write_json({"mean": self.mean.tolist(), "std": self.std.tolist(), "clip": self.clip, "count": self.count},
                   folder / OBSERVATION_FILTER_FILE)


def observation_filter(algo) -> ObservationFilter | None:
    """The algorithm's observation filter as its runners last merged it, or None without one."""
    from ray.rllib.core import COMPONENT_ENV_TO_MODULE_CONNECTOR

    runner = algo.env_runner
    if runner is None:
        return None
    return runner_filter(runner.get_state(components=COMPONENT_ENV_TO_MODULE_CONNECTOR))


def runner_filter(runner_state: dict[str, Any]) -> ObservationFilter | None:
    """The observation filter in an env runner's state (its env-to-module connector's), or None without one."""
    from ray.rllib.core import COMPONENT_ENV_TO_MODULE_CONNECTOR
    from ray.rllib.utils.filter import RunningStat

    state = runner_state.get(COMPONENT_ENV_TO_MODULE_CONNECTOR, {})
    from .rllib_module import RunnerMergedMeanStdFilter

    # A pipeline keys each connector's state by its class's name (RLlib's own in runs from before the mend).
    name = next((n for n in (RunnerMergedMeanStdFilter.__name__, "MeanStdFilter") if n in state), None)
    if name is None:
        return None
    agent = state[name][None]
    stats = RunningStat.from_state(agent["running_stats"][0])
    return ObservationFilter(np.asarray(stats.mean, np.float64), np.asarray(stats.std, np.float64),
                             float(agent["clip_by_value"]), int(stats.num_pushes))


def load_filter(checkpoint: Path) -> ObservationFilter | None:
    """The observation filter saved beside an RLlib checkpoint, or None (a run without one)."""
    f = checkpoint / OBSERVATION_FILTER_FILE
    if not f.is_file():
        return None
    d = json.loads(f.read_text())
    return ObservationFilter(np.asarray(d["mean"], np.float64), np.asarray(d["std"], np.float64), float(d["clip"]),
                             int(d["count"]))


def deterministic_action(module, obs: np.ndarray, obs_filter: ObservationFilter | None = None) -> np.ndarray:
    """The policy's mean action (its Gaussian's first half), clipped to the action box; the observation
    standardised first when the policy was trained behind a filter."""
    import torch

    if obs_filter is not None:
        obs = obs_filter(np.asarray(obs, np.float64))
    with torch.no_grad():
        out = module.forward_inference({"obs": torch.as_tensor(np.asarray(obs, np.float32)[None])})
    inputs = out["action_dist_inputs"][0].numpy()
    return np.clip(inputs[: len(inputs) // 2], -1.0, 1.0).astype(np.float32)


def evaluate_module(module, env_kwargs: dict[str, Any], paths: list[str], config_dir=None,
                    obs_filter: ObservationFilter | None = None) -> tuple[float, float, float]:
    """Mean return, length and success rate of one deterministic episode on each path (SB3's
    EvalCallback's figures)."""
    from deepsea_gym.env import DeepSeaMiningEnv

    returns, lengths, successes = [], [], []
    kwargs = {k: v for k, v in env_kwargs.items() if k != "path"}
    for path in paths:
        env = DeepSeaMiningEnv(path=path, config_dir=config_dir, **kwargs)
        obs, _ = env.reset(seed=0)
        total, steps, done = 0.0, 0, False
        while not done:
            obs, reward, terminated, truncated, info = env.step(deterministic_action(module, obs, obs_filter))
            total, steps, done = total + reward, steps + 1, terminated or truncated
        returns.append(total)
        lengths.append(steps)
        successes.append(bool(info.get("is_success")))
    return float(np.mean(returns)), float(np.mean(lengths)), float(np.mean(successes))


# One row per training iteration, RLlib's own metric names: the runners' episodes (their returns in the
# training rewards' units, after reward_scale or reward_normalization) and the learner's loss terms, to
# watch a run and to set its dynamics beside SB3's TensorBoard scalars.
TRAINING_LOG = "training_log.csv"
RUNNER_LOG_KEYS = ("episode_return_mean", "episode_len_mean", "num_episodes")
LEARNER_LOG_KEYS = ("entropy", "mean_kl_loss", "curr_kl_coeff", "policy_loss", "vf_loss", "vf_explained_var")
TRAINING_LOG_COLUMNS = ["timesteps", *RUNNER_LOG_KEYS, *LEARNER_LOG_KEYS]
RUN_FILES = ("meta.json", "train_config.toml", "learning_curve.csv", TRAINING_LOG, CHECKPOINT, "checkpoints")


def _log_row(result: dict[str, Any], steps: int) -> dict[str, Any]:
    runners = result.get("env_runners", {})
    learner = result.get("learners", {}).get("default_policy", {})
    row: dict[str, Any] = {"timesteps": steps, **{k: runners.get(k) for k in RUNNER_LOG_KEYS},
                           **{k: learner.get(k) for k in LEARNER_LOG_KEYS}}
    counts = ("timesteps", "num_episodes")
    return {k: None if not isinstance(v, (int, float, np.floating, np.integer)) else int(v) if k in counts else float(v)
            for k, v in row.items()}


def train(cfg: RllibConfig, out: Path, ray_address: str | None = None, overwrite: bool = False,
          log=print) -> dict[str, Any]:
    """Trains to ``cfg.timesteps`` env steps (whole iterations: it may pass them by less than one batch);
    returns the meta data, also written to ``out/meta.json``."""
    import torch

    from deepsea_gym.outputs import check_out_folder

    check_out_folder(out)
    existing = [name for name in RUN_FILES if (out / name).exists()]
    if existing and not overwrite:
        raise ConfigError(f"--out {out}: holds a run ({', '.join(existing)}); pass --overwrite to replace it")
    for name in existing:
        target = out / name
        shutil.rmtree(target) if target.is_dir() else target.unlink()
    out.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(cfg.source, out / "train_config.toml")
    torch.set_num_threads(cfg.torch_threads)
    started_here = start_ray(cfg, ray_address)
    try:
        return _train(cfg, out, ray_address, log)
    finally:
        # A local Ray started for this run ends with it, also when the run fails (on SIGTERM Ray's own
        # handler, installed by ray.init, takes its processes down).
        if started_here:
            import ray

            ray.shutdown()


def _train(cfg: RllibConfig, out: Path, ray_address: str | None, log) -> dict[str, Any]:
    from deepsea_gym.outputs import write_json

    algo = _ppo_config(cfg).build_algo()
    meta: dict[str, Any] = {"algorithm": ALGORITHM, "env": cfg.env, "seed": cfg.seed, "target_timesteps": cfg.timesteps,
                            "ray_address": ray_address, "rllib": cfg.rllib}
    curve: list[dict[str, float]] = []
    steps, next_eval, next_checkpoint = 0, cfg.eval_every, cfg.checkpoint_every
    # Written now and at each checkpoint too, so that a run killed midway still says which env its
    # checkpoints act in (deepsea evaluate reads it).
    write_json({**meta, "timesteps": 0, "interrupted": "not finished: written at the start"}, out / "meta.json")
    started = time.perf_counter()
    training_s = 0.0  # in algo.train() only: sampling and learning, not the evaluations or checkpoints
    log_file = None
    try:
        log_file = open(out / TRAINING_LOG, "w", newline="")
        log_rows = csv.DictWriter(log_file, fieldnames=TRAINING_LOG_COLUMNS)
        log_rows.writeheader()
        while steps < cfg.timesteps:
            t = time.perf_counter()
            result = algo.train()
            training_s += time.perf_counter() - t
            steps = int(result["env_runners"]["num_env_steps_sampled_lifetime"])
            log_rows.writerow(_log_row(result, steps))
            log_file.flush()
            if steps >= next_eval or steps >= cfg.timesteps:
                ret, length, success = evaluate_module(algo.get_module(), cfg.env, cfg.eval_paths,
                                                       obs_filter=observation_filter(algo))
                curve.append({"timesteps": steps, "eval_return_mean": ret, "eval_length_mean": length,
                              "eval_success_rate": success})
                write_curve(out, curve)
                log(
                    f"{steps} steps in {time.perf_counter() - started:.0f} s: eval return {ret:.1f}, length "
                    f"{length:.0f}, "
                    f"success {success:.0%}"
                )
                next_eval += cfg.eval_every
            if steps >= next_checkpoint:
                _save(algo, out / "checkpoints" / f"step_{steps}")
                write_json({**meta, "timesteps": steps, "learning_curve_end": curve[-3:],
                            "interrupted": f"not finished: written at the checkpoint of step {steps}"},
                           out / "meta.json")
                next_checkpoint += cfg.checkpoint_every
        _save(algo, out / CHECKPOINT)
    finally:
        wall_s = time.perf_counter() - started
        if log_file is not None:
            log_file.close()
        algo.stop()
    meta.update({"timesteps": steps, "wall_s": wall_s, "training_s": training_s,
                 "env_steps_per_s": steps / max(training_s, 1e-9),
                 "learning_curve_end": curve[-3:], "interrupted": None})
    write_json(meta, out / "meta.json")
    return meta


def _save(algo, folder: Path) -> None:
    algo.save_to_path(str(folder.resolve()))
    obs_filter = observation_filter(algo)
    if obs_filter is not None:
        obs_filter.save(folder)


def locate_checkpoint(spec: str | Path) -> tuple[Path, Path | None] | None:
    """The RLlib checkpoint and the run's meta.json for ``spec`` (a run folder, its ``checkpoint/`` or one
    of its ``checkpoints/step_<N>/``); None if ``spec`` is no RLlib checkpoint."""
    # Resolved where the user stands: RLlib reads a relative path as a URI with no scheme.
    p = Path(spec).expanduser().resolve()
    if (p / CHECKPOINT / "rllib_checkpoint.json").is_file():
        p = p / CHECKPOINT
    if not (p / "rllib_checkpoint.json").is_file():
        return None
    meta = next((q / "meta.json" for q in (p, p.parent, p.parent.parent) if (q / "meta.json").is_file()), None)
    return p, meta


def load_module(checkpoint: Path):
    """The policy of an RLlib checkpoint (its pickled objects run when loaded: trusted files only)."""
    from ray.rllib.core.rl_module.rl_module import RLModule

    return RLModule.from_checkpoint(checkpoint / "learner_group" / "learner" / "rl_module" / "default_policy")


def read_meta(meta_file: Path) -> dict[str, Any]:
    return json.loads(meta_file.read_text())
