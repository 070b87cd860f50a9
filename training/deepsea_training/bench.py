"""``deepsea bench train``: PPO end to end on the native vector env beside the same PPO on a trivial numpy
VecEnv with the same spaces, in one command. The trivial env costs next to nothing, so its rate is what
the learner alone allows; the ratio of the two is the share of that rate the simulator leaves, and one
minus it the share of training time the environment still costs.

Both runs use one training config (by default configs/train/ppo.toml, the default task's, whose untrained
policy turns the miner on most steps; ``ppo_residual`` is the residual task's, which drives as the baseline
does): its env, VecNormalize and PPO settings, torch on the config's threads, and the fastest of
``repeats`` runs. Reached through the
``deepsea.benchmarks`` entry point (training/pyproject.toml), like the package's commands."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from .config import TrainConfig

# The trivial env's episode length: resets are free there, so it only sets how often SB3 sees a done.
TRIVIAL_EPISODE_STEPS = 1000


def _trivial_vec_env(num_envs: int, observation_space, action_space, episode_steps: int):
    """An SB3 VecEnv that returns zeros and ends every episode after ``episode_steps`` steps."""
    from stable_baselines3.common.vec_env import VecEnv

    class TrivialVecEnv(VecEnv):
        render_mode = None

        def __init__(self) -> None:
            super().__init__(num_envs, observation_space, action_space)
            self._obs = np.zeros((num_envs, *observation_space.shape), dtype=observation_space.dtype)
            self._steps = np.zeros(num_envs, dtype=np.int64)

        def reset(self):
            self._steps[:] = 0
            return self._obs.copy()

        def step_async(self, actions) -> None:
            self._actions = actions

        def step_wait(self):
            self._steps += 1
            dones = self._steps >= episode_steps
            infos = [{"terminal_observation": self._obs[i].copy(), "TimeLimit.truncated": True} if d else {}
                     for i, d in enumerate(dones)]
            self._steps[dones] = 0
            return self._obs.copy(), np.zeros(num_envs, dtype=np.float32), dones, infos

        def close(self) -> None:
            pass

        def get_attr(self, attr_name, indices=None):
            return [getattr(self, attr_name)] * len(self._indices(indices))

        def set_attr(self, attr_name, value, indices=None) -> None:
            setattr(self, attr_name, value)

        def env_method(self, method_name, *args, indices=None, **kwargs):
            return [None] * len(self._indices(indices))

        def env_is_wrapped(self, wrapper_class, indices=None):
            return [False] * len(self._indices(indices))

        def _indices(self, indices):
            if indices is None:
                return range(num_envs)
            return [indices] if isinstance(indices, int) else indices

    return TrivialVecEnv()


def _ppo_rate(cfg: TrainConfig, venv_raw, timesteps: int) -> float:
    from .train import new_model

    _, model = new_model(cfg, venv_raw)
    start = time.perf_counter()
    model.learn(total_timesteps=timesteps)
    return model.num_timesteps / (time.perf_counter() - start)


DEFAULT_CONFIG = "ppo"


def run(*, timesteps: int, repeats: int, config_dir: Path, config_spec: str | Path = DEFAULT_CONFIG) -> dict[str, Any]:
    """Both rates, fastest of ``repeats`` each (alternating, so drift in the machine's speed hits both)."""
    import torch

    from deepsea_gym import ConfigError
    from deepsea_gym.vector import DeepSeaMiningVecEnv

    from . import config

    if timesteps < 1:
        raise ConfigError(f"--timesteps = {timesteps}: must be at least 1")
    if repeats < 1:
        raise ConfigError(f"--repeats = {repeats}: must be at least 1")
    source = config.locate(config_spec, config_dir)
    cfg = config.load(source)
    if cfg.algorithm != "ppo":
        raise ConfigError(f"{source}: algorithm = {cfg.algorithm!r}; the training benchmark runs PPO")
    torch.set_num_threads(cfg.torch_threads)
    native_rates, trivial_rates = [], []
    for _ in range(repeats):
        native = DeepSeaMiningVecEnv(cfg.num_envs, seed=cfg.seed, threads=cfg.env_threads, **cfg.env)
        native_rates.append(_ppo_rate(cfg, native, timesteps))
        native.close()
        trivial = _trivial_vec_env(cfg.num_envs, native.observation_space, native.action_space, TRIVIAL_EPISODE_STEPS)
        trivial_rates.append(_ppo_rate(cfg, trivial, timesteps))
    native_best, trivial_best = max(native_rates), max(trivial_rates)
    ratio = native_best / trivial_best
    return {
        "target": "train",
        "algorithm": "ppo",
        "config": str(source),
        "variant": cfg.variant or "the config's [env]",
        "num_envs": cfg.num_envs,
        "env_threads": cfg.env_threads,
        "torch_threads": cfg.torch_threads,
        "timesteps": timesteps,
        "repeats": repeats,
        "native_steps_per_s": native_best,
        "trivial_steps_per_s": trivial_best,
        "native_over_trivial": ratio,
        "env_share_of_training_time": 1.0 - ratio,
        "native_steps_per_s_runs": native_rates,
        "trivial_steps_per_s_runs": trivial_rates,
    }


def line(result: dict[str, Any]) -> str:
    return (f"train: PPO end to end ({Path(result['config']).name}, {result['variant']}), {result['num_envs']} native "
            f"envs on {result['env_threads']} threads: "
            f"{result['native_steps_per_s']:.0f} steps/s; the same PPO on a trivial numpy VecEnv: "
            f"{result['trivial_steps_per_s']:.0f} steps/s; native / trivial = {result['native_over_trivial']:.2f} "
            f"(the env costs {100 * result['env_share_of_training_time']:.0f} % of training time; "
            f"{result['timesteps']} steps, torch on {result['torch_threads']} thread, fastest of {result['repeats']})")


class TrainBenchmark:
    """The ``deepsea.benchmarks`` entry ``train``: ``run(...) -> dict`` and ``line(result) -> str``."""

    help = "PPO end to end: the native vector env against a trivial numpy VecEnv with the same spaces"
    run = staticmethod(run)
    line = staticmethod(line)


train = TrainBenchmark()
