"""Evaluating a controller on one path through the Gymnasium env: the baseline (a zero residual action, which
drives exactly as the baseline controller), a trained SB3 model with its saved VecNormalize statistics,
or the bundled policy. The summary is the Rust episode's (statistics over every 0.1 s pipeline step), the
same as ``deepsea evaluate --controller baseline`` writes."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from deepsea_gym import ConfigError, SimulationResult

from . import BUNDLED
from .run_files import CHECKPOINT, META, MODEL, NORMALIZATION, whole_model, whole_statistics

SERIES = ["t_s", "miner_x_m", "miner_y_m", "miner_z_m", "miner_yaw_deg", "ship_x_m", "ship_y_m", "ship_z_m",
          "buffer_x_m", "buffer_y_m", "buffer_z_m", "lift_deflection_deg", "hose_force_long_n", "hose_force_lat_n",
          "hose_force_vert_n", "cross_track_m", "path_s_m", "track_command_left_m_s", "track_command_right_m_s",
          "ship_command_vx_m_s", "ship_command_vy_m_s"]
# What stays fixed through a run, as the render data has it (deepsea_gym.replay's scene).
SCENE = ["path_xy_m", "path_length_m", "seafloor_z_m", "buffer_index", "lift_deflection_limit_deg", "miner_size_m",
         "miner_tracks_m", "hose_band_n"]


def locate_model(spec: str) -> tuple[Path, Path, Path | None]:
    """The model, its VecNormalize statistics and the run's meta.json (how it acts) for ``spec``: a run
    folder, its model.zip or best/best_model.zip (statistics beside, as vecnormalize.pkl), or one of its
    checkpoints/<algo>_<K>_steps.zip (statistics <algo>_vecnormalize_<K>_steps.pkl beside). The meta
    is beside the model or in the run folder above it."""
    p = BUNDLED[spec] / MODEL if spec in BUNDLED else Path(spec)
    if p.is_dir():
        p = p / MODEL
    if not p.is_file() or p.suffix != ".zip":
        raise ConfigError(
            f"controller = {spec!r}: must be baseline, {', '.join(BUNDLED)}, an SB3 model .zip or an RLlib run "
            "(or checkpoint) folder that exists"
        )
    norm = p.parent / NORMALIZATION
    checkpoint = CHECKPOINT.fullmatch(p.stem)
    if checkpoint and not norm.is_file():
        norm = p.parent / f"{checkpoint['algo']}_vecnormalize_{checkpoint['steps']}_steps.pkl"
    if not norm.is_file():
        raise ConfigError(f"controller {spec!r}: no {norm.name} beside {p} (save the normalisation with the model)")
    if not whole_model(p):
        raise ConfigError(f"controller {spec!r}: {p} is not a whole model file (cut short?)")
    if not whole_statistics(norm):
        raise ConfigError(f"controller {spec!r}: {norm} (the model's statistics) does not load (cut short?)")
    metas = [d / META for d in (p.parent, p.parent.parent) if (d / META).is_file()]
    return p, norm, metas[0] if metas else None


class Controller:
    """Maps observations to actions for one env; ``name`` says what it is."""

    def __init__(self, spec: str) -> None:
        self.spec = spec
        self.model = None
        self.rllib_module = None
        self.rllib_filter = None
        self.normalization = None
        self.meta: dict[str, Any] = {"env": {"action_mode": "residual"}}
        if spec == "baseline":
            self.name = "baseline"
            return
        import torch

        # A policy acts on one observation at a time. One thread makes its actions, and so the trajectory, the
        # same on every machine: torch's sums differ in the last bits with the thread count, and a turn in
        # this sediment can grow such a difference into another outcome.
        torch.set_num_threads(1)
        from . import rllib

        found = rllib.locate_checkpoint(spec) if spec not in BUNDLED else None
        if found is not None:
            checkpoint, meta_file = found
            if meta_file is None:
                from deepsea_gym import ConfigError

                raise ConfigError(f"--controller {spec}: an RLlib checkpoint without its run's meta.json (which says "
                                  "the env it acts in: action mode, observation); a run writes it at its start")
            self.meta = rllib.read_meta(meta_file)
            self.rllib_module = rllib.load_module(checkpoint)
            self.rllib_filter = rllib.load_filter(checkpoint)
            self.name = f"rllib:{Path(spec).name}"
            return
        model_file, norm, meta_file = locate_model(spec)
        self.name = spec if spec in BUNDLED else model_file.stem
        if meta_file is not None:
            self.meta = json.loads(meta_file.read_text())
        from stable_baselines3 import PPO, SAC

        algorithm = {"ppo": PPO, "sac": SAC}.get(self.meta.get("algorithm", "ppo"), PPO)
        self.model = algorithm.load(str(model_file), device="cpu")
        import pickle

        with open(norm, "rb") as f:
            self.normalization = pickle.load(f)
        self.normalization.training = False

    def env_kwargs(self) -> dict[str, Any]:
        """How the controller was trained to act and what it sees: the action mode, control step, residual
        scales and the task's additions (the turn observation; its penalty cap changes only the reward).
        The reward, endings and randomisation do not change what a controller does."""
        env = self.meta.get("env", {})
        kw = {"action_mode": env.get("action_mode", "residual"), "control_dt_s": env.get("control_dt_s")}
        for key in ("residual", "task"):
            if key in env:
                kw[key] = env[key]
        return kw

    def act(self, obs: np.ndarray) -> np.ndarray:
        if self.rllib_module is not None:
            from .rllib import deterministic_action

            return deterministic_action(self.rllib_module, obs, self.rllib_filter)
        if self.model is None:
            return np.zeros(4, np.float32)
        o = self.normalization.normalize_obs(obs[None, :].astype(np.float32))
        action, _ = self.model.predict(o, deterministic=True)
        return np.asarray(action, np.float32).reshape(4)


def run(controller: Controller, path: str, seed: int = 0, config_dir=None) -> tuple[dict[str, Any], SimulationResult]:
    """One episode of ``controller`` on ``path`` (mode_I, mode_II, random:N or a file); returns the summary
    and a time series (one row per env step)."""
    from deepsea_gym.env import DeepSeaMiningEnv

    env = DeepSeaMiningEnv(path=path, config_dir=config_dir, **controller.env_kwargs())
    obs, _ = env.reset(seed=seed)
    rows, shapes, modules = [], [], []
    costly_steps = 0
    while True:
        obs, _, terminated, truncated, info = env.step(controller.act(obs))
        costly_steps += info["cost"] > 0
        d = env.render_data()
        f = info["hose_force_body_n"]
        m, ship, b, c = d["miner_m"], d["ship_m"], d["buffer_m"], d["command_m_s"]
        rows.append(
            [
                d["time_s"],
                m[0],
                m[1],
                m[2],
                np.degrees(d["miner_yaw_rad"]),
                ship[0],
                ship[1],
                ship[2],
                b[0],
                b[1],
                b[2],
                d["lift_deflection_deg"],
                f[0],
                f[1],
                f[2],
                d["cross_track_m"],
                d["path_s_m"],
                c[0],
                c[1],
                c[2],
                c[3],
            ]
        )
        shapes.append(d["pipe_m"])
        modules.append(d["modules_m"])
        if terminated or truncated:
            break
    summary = env.episode_summary()
    summary.update({"controller": controller.name, "path_argument": path, "seed": seed,
                    "truncated_by_step_cap": bool(truncated and not terminated),
                    # The constraint cost's view (info["cost"], configs/env/mining.toml [cost]): the share of
                    # env steps that broke any of its constraints.
                    "cost_step_share": costly_steps / len(rows)})
    series = SimulationResult(
        SERIES,
        np.array(rows),
        {"controller": controller.name, "path": path},
        {"pipe_shape_m": np.array(shapes), "pipe_modules_m": np.array(modules).reshape(len(rows), -1, 3)},
    )
    series.scene = {k: d[k] for k in SCENE}
    series.scene["path_xy_m"] = np.asarray(d["path_xy_m"]).tolist()
    return summary, series


def evaluate_to(controller_spec: str, mode: str, out: Path | None, seed: int = 0, plot: bool = True,
                config_dir=None, frame_interval_s: float = 5.0, video=None, html: bool = False) -> dict[str, Any]:
    """``deepsea_gym.evaluate(controller=MODEL|pretrained)`` and ``deepsea evaluate --controller ...``: the
    same summary.json and figures as the baseline's, the time series at one row per env step. deepsea_gym
    finds this function as the ``deepsea.controllers`` entry point (training/pyproject.toml)."""
    # The env resolves every path name (deepsea_core::io::env); only evaluate's "random" (the generator's
    # pattern for this seed) needs saying in the env's terms.
    path = f"random:{seed}" if mode == "random" else mode
    summary, series = run(Controller(controller_spec), path, seed=seed, config_dir=config_dir)
    from deepsea_gym import write_evaluation

    write_evaluation(series, summary, out, plot=plot, frame_interval_s=frame_interval_s, video=video, html=html)
    return summary
