"""``deepsea train``: PPO or SAC on the native vector env, with VecNormalize, checkpoints, an evaluation on
fixed paths that keeps the best model, TensorBoard logs, SB3's progress bar, and ``--resume``."""

from __future__ import annotations

import csv
import json
import shutil
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from .config import TrainConfig

MODEL = "model.zip"
NORMALIZATION = "vecnormalize.pkl"
META = "meta.json"


def env_kwargs(cfg: TrainConfig) -> dict[str, Any]:
    kw = dict(cfg.env)
    return kw


def _eval_env(cfg: TrainConfig):
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from deepsea_gym.env import DeepSeaMiningEnv

    base = {k: v for k, v in env_kwargs(cfg).items() if k not in ("path", "randomize")}
    envs = [lambda p=p: Monitor(DeepSeaMiningEnv(path=p, **base)) for p in cfg.eval_paths]
    venv = DummyVecEnv(envs)
    return VecNormalize(venv, training=False, norm_obs=cfg.normalize.get("observations", True), norm_reward=False,
                        clip_obs=cfg.normalize.get("clip_observations", 10.0))


def algorithm_class(name: str):
    """The SB3 class of a config's ``algorithm`` (the config loader has checked the name)."""
    from stable_baselines3 import PPO, SAC

    return {"ppo": PPO, "sac": SAC}[name]


def new_model(cfg: TrainConfig, raw, tensorboard_log: str | None = None):
    """The config's VecNormalize over the vector env ``raw`` and a fresh model of its algorithm on it, as
    training starts them (and `deepsea bench train` times them)."""
    from stable_baselines3.common.vec_env import VecNormalize

    venv = VecNormalize(raw, norm_obs=cfg.normalize.get("observations", True),
                        norm_reward=cfg.normalize.get("rewards", True),
                        clip_obs=cfg.normalize.get("clip_observations", 10.0), gamma=cfg.hyper.get("gamma", 0.99))
    hyper = dict(cfg.hyper)
    policy_kwargs: dict[str, Any] = {"net_arch": hyper.pop("net_arch", [64, 64])}
    if "log_std_init" in hyper:
        policy_kwargs["log_std_init"] = hyper.pop("log_std_init")
    model = algorithm_class(cfg.algorithm)("MlpPolicy", venv, policy_kwargs=policy_kwargs,
                                           tensorboard_log=tensorboard_log, seed=cfg.seed, device="cpu", verbose=0,
                                           **hyper)
    return venv, model


def train(cfg: TrainConfig, out: Path, resume: bool = False, progress_bar: bool = True) -> dict[str, Any]:
    """Trains per ``cfg`` into ``out`` (model.zip, vecnormalize.pkl, best/, checkpoints/, tb/, meta.json,
    learning_curve.csv); returns the meta data."""
    import torch
    from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback, EvalCallback
    from stable_baselines3.common.vec_env import VecNormalize

    from deepsea_gym import ConfigError
    from deepsea_gym.vector import DeepSeaMiningVecEnv

    torch.set_num_threads(cfg.torch_threads)
    out.mkdir(parents=True, exist_ok=True)
    raw = DeepSeaMiningVecEnv(cfg.num_envs, seed=cfg.seed, threads=cfg.env_threads, **env_kwargs(cfg))
    algorithm = algorithm_class(cfg.algorithm)
    if resume:
        if not (out / MODEL).is_file() or not (out / NORMALIZATION).is_file():
            raise ConfigError(f"--resume: {out} holds no {MODEL} and {NORMALIZATION} to resume from")
        venv = VecNormalize.load(str(out / NORMALIZATION), raw)
        venv.training = True
        model = algorithm.load(str(out / MODEL), env=venv, device="cpu", tensorboard_log=str(out / "tb"))
    else:
        venv, model = new_model(cfg, raw, tensorboard_log=str(out / "tb"))

    class SaveNormalization(BaseCallback):
        """Saves the training env's VecNormalize statistics beside each new best model."""

        def _on_step(self) -> bool:
            venv.save(str(out / "best" / NORMALIZATION))
            return True

    eval_env = _eval_env(cfg)
    per_env = lambda steps: max(steps // cfg.num_envs, 1)  # noqa: E731 - SB3 counts calls, not env steps
    callbacks = [
        CheckpointCallback(save_freq=per_env(cfg.checkpoint_every), save_path=str(out / "checkpoints"),
                           name_prefix=cfg.algorithm, save_vecnormalize=True),
        EvalCallback(eval_env, n_eval_episodes=len(cfg.eval_paths), eval_freq=per_env(cfg.eval_every),
                     best_model_save_path=str(out / "best"), log_path=str(out / "eval"), deterministic=True,
                     callback_on_new_best=SaveNormalization(), verbose=0),
    ]
    # How the policy acts (env kwargs, algorithm) is known now: written first so that checkpoints and best
    # models of a run still going, or stopped, can be evaluated.
    shutil.copyfile(cfg.source, out / "train_config.toml")
    meta: dict[str, Any] = {
        "algorithm": cfg.algorithm, "timesteps": int(model.num_timesteps), "wall_s": None,
        "command": " ".join(["deepsea", "train", *sys.argv[2:]]) if len(sys.argv) > 1 else "",
        "config": cfg.source, "env": env_kwargs(cfg), "num_envs": cfg.num_envs, "seed": cfg.seed,
        "torch_threads": cfg.torch_threads, "learning_curve_end": [], "resumed": resume, "finished": False,
    }
    with open(out / META, "w") as f:
        json.dump(meta, f, indent=2)
    start = time.perf_counter()
    model.learn(total_timesteps=cfg.timesteps, callback=callbacks, progress_bar=progress_bar,
                reset_num_timesteps=not resume, tb_log_name=cfg.algorithm)
    wall_s = time.perf_counter() - start
    model.save(str(out / MODEL))
    venv.save(str(out / NORMALIZATION))
    curve = _learning_curve(out)
    meta.update({"timesteps": int(model.num_timesteps), "wall_s": wall_s,
                 "learning_curve_end": curve[-3:] if curve else [], "finished": True})
    with open(out / META, "w") as f:
        json.dump(meta, f, indent=2)
    if (out / "best" / "best_model.zip").is_file():
        with open(out / "best" / META, "w") as f:
            json.dump(meta, f, indent=2)
    return meta


def _learning_curve(out: Path) -> list[dict[str, float]]:
    """The evaluation callback's results as rows (timesteps, mean return over the eval paths), also
    written to learning_curve.csv."""
    path = out / "eval" / "evaluations.npz"
    if not path.is_file():
        return []
    data = np.load(path)
    rows = [{"timesteps": int(t), "eval_return_mean": float(np.mean(r)), "eval_length_mean": float(np.mean(le))}
            for t, r, le in zip(data["timesteps"], data["results"], data["ep_lengths"])]
    with open(out / "learning_curve.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["timesteps", "eval_return_mean", "eval_length_mean"])
        w.writeheader()
        w.writerows(rows)
    return rows
