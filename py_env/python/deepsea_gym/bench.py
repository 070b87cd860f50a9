"""Benchmarks measured in Python: the RL env fronts. The core's own targets (miner, pipe, system, static)
are ``_core.bench_*``; ``deepsea bench`` prints both."""

from __future__ import annotations

import os
import time
from typing import Any

import numpy as np

from . import ConfigError


def bench_env(steps: int = 100, config_dir: str | os.PathLike | None = None) -> dict[str, Any]:
    """Env-steps per second of the native vector env at 1, 16 and 64 envs, and of SB3's DummyVecEnv over
    the single env at 16, in this one call, on mode I with the tracks and the ship at half speed ahead
    (a straight tow: no episode ends, so no reset is timed); each the fastest of 3 repeats."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    from .env import DeepSeaMiningEnv
    from .vector import DeepSeaMiningVecEnv, default_threads

    if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 1:
        raise ConfigError(f"steps = {steps!r}: must be an integer >= 1")
    kwargs = {"path": "mode_I", "config_dir": config_dir}

    def timed(venv, n: int) -> float:
        # The fastest of 3 repeats from the same reset, as `bench system`: this machine's wall times vary.
        action = np.tile(np.array([0.5, 0.5, 0.5, 0.0], np.float32), (n, 1))
        best = 0.0
        for _ in range(3):
            venv.seed(0)
            venv.reset()
            start = time.perf_counter()
            for _ in range(steps):
                venv.step(action)
            best = max(best, n * steps / (time.perf_counter() - start))
        return best

    native, control_dt_s = [], None
    for n in (1, 16, 64):
        venv = DeepSeaMiningVecEnv(n, seed=0, **kwargs)
        control_dt_s = venv.control_dt_s
        native.append({"num_envs": n, "steps_per_s": timed(venv, n)})
    dummy = timed(DummyVecEnv([lambda: DeepSeaMiningEnv(**kwargs) for _ in range(16)]), 16)
    n16 = next(r["steps_per_s"] for r in native if r["num_envs"] == 16)
    return {"target": "env", "native": native, "dummy_vec_env_16_steps_per_s": dummy, "ratio_16": n16 / dummy,
            "threads": default_threads(None), "control_dt_s": control_dt_s, "steps": steps,
            "render_ms_per_frame": _render_ms(kwargs)}


def _render_ms(kwargs: dict[str, Any]) -> float:
    """Milliseconds per ``render()`` frame (640 x 360) of the single env 60 s into mode I; the fastest
    mean of 3 runs of 30 frames."""
    from .env import DeepSeaMiningEnv

    env = DeepSeaMiningEnv(render_mode="rgb_array", **kwargs)
    env.reset(seed=0)
    for _ in range(60):
        env.step(np.array([0.5, 0.5, 0.5, 0.0], np.float32))
    best = float("inf")
    for _ in range(3):
        start = time.perf_counter()
        for _ in range(30):
            env.render()
        best = min(best, (time.perf_counter() - start) / 30 * 1e3)
    return best
