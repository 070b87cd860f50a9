"""``DeepSeaMining-v0``: the coupled mining system as a Gymnasium environment.

The action is ``Box(-1, 1, (4,), float32)``: left track speed, right track speed (times
``miner.drive.max_speed_m_s``), and the ship's velocity along and across the path at the miner's
projection (times ``ship.max_speed_m_s``; a combined speed beyond it is scaled down and flagged in
``info["command_limited"]``). With ``action_mode="residual"`` the action instead corrects the baseline
controller's command (by up to ``configs/env/mining.toml [residual]``), so a zero action is the baseline. Components outside the box are clipped and counted in
``info["actions_clipped"]``; NaN or infinite actions raise ``ValueError``. The observation is a float32
vector in the path frame (``OBSERVATION_NAMES``; the README's table gives units and scales). The reward is a
sum of named weighted terms, each in ``info["reward_terms"]``.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from . import _core
from . import ConfigError, _to_json, default_config_dir

OBSERVATION_NAMES: tuple[str, ...] = tuple(_core.VecEnvCore.observation_names())
REWARD_TERMS: tuple[str, ...] = tuple(_core.VecEnvCore.reward_terms())
ENV_ID = "deepsea_gym/DeepSeaMining-v0"
DEFAULT_MAX_EPISODE_STEPS = 4000

_PATHS = ("mode_I", "mode_II", "I", "II", "random")


def core_kwargs(path: str = "mode_I", system: str = "paper", overrides: Mapping[str, Any] | None = None,
                control_dt_s: float = 1.0, randomize: bool | Mapping[str, Any] = False,
                reward: Mapping[str, float] | None = None, config_dir: str | os.PathLike | None = None,
                max_episode_steps: int | None = None, action_mode: str = "direct",
                residual: Mapping[str, float] | None = None,
                hose_band: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Checks the env keyword arguments and turns them into the core's."""
    for name, value in (("residual", residual), ("hose_band", hose_band)):
        if value is not None and not isinstance(value, Mapping):
            raise ConfigError(f"{name} = {value!r}: must be a dict by name (configs/env/mining.toml [{name}])")
    if action_mode not in ("direct", "residual"):
        raise ConfigError(f"action_mode = {action_mode!r}: must be 'direct' or 'residual'")
    if not isinstance(path, (str, os.PathLike)):
        raise ConfigError(f"path = {path!r}: must be one of {', '.join(_PATHS)} or a path file")
    path = os.fspath(path)
    fixed_random = path.startswith("random:") and path[len("random:"):].isdigit()
    if path not in _PATHS and not fixed_random and not os.path.isfile(path):
        raise ConfigError(f"path = {path!r}: must be one of {', '.join(_PATHS)}, random:N (the lane generator's "
                          "pattern for seed N, every episode) or a path file that exists")
    if not isinstance(system, (str, os.PathLike)):
        raise ConfigError(f"system = {system!r}: must be a config name or a file")
    if isinstance(control_dt_s, bool) or not isinstance(control_dt_s, (int, float)) or not (0 < control_dt_s <= 60):
        raise ConfigError(f"control_dt_s = {control_dt_s!r}: must be a number of seconds in (0, 60]")
    if isinstance(randomize, Mapping):
        randomize_json, randomize_on = _to_json(randomize, "randomize"), True
    elif isinstance(randomize, bool):
        randomize_json, randomize_on = None, randomize
    else:
        raise ConfigError(f"randomize = {randomize!r}: must be True, False or a dict of ranges by name")
    if reward is not None and not isinstance(reward, Mapping):
        raise ConfigError(f"reward = {reward!r}: must be a dict of weights by term name ({', '.join(REWARD_TERMS)})")
    if max_episode_steps is not None and (isinstance(max_episode_steps, bool) or not isinstance(max_episode_steps, int)
                                          or max_episode_steps < 1):
        raise ConfigError(f"max_episode_steps = {max_episode_steps!r}: must be an integer >= 1")
    return dict(
        path=path, system=os.fspath(system),
        overrides_json=None if overrides is None else _to_json(overrides, "overrides"),
        config_dir=os.fspath(config_dir if config_dir is not None else default_config_dir()),
        reward_json=None if reward is None else _to_json(reward, "reward"),
        randomize=randomize_on, randomize_json=randomize_json, control_dt_s=float(control_dt_s),
        max_episode_steps=max_episode_steps, action_mode=action_mode,
        residual_json=None if residual is None else _to_json(residual, "residual"),
        hose_band_json=None if hose_band is None else _to_json(hose_band, "hose_band"),
    )


OBSERVATION_BOUND = 100.0


def observation_space() -> spaces.Box:
    return spaces.Box(-OBSERVATION_BOUND, OBSERVATION_BOUND, (len(OBSERVATION_NAMES),), np.float32)


def action_space() -> spaces.Box:
    return spaces.Box(-1.0, 1.0, (4,), np.float32)


def check_actions(actions: Any, shape: tuple[int, ...]) -> np.ndarray:
    """``actions`` as a float32 array of ``shape``; NaN/inf and wrong shapes raise ``ValueError``."""
    a = np.asarray(actions, dtype=np.float32)
    if a.shape != shape:
        raise ValueError(f"action: shape {a.shape}, but must be {shape} (left track, right track, ship along, "
                         "ship across, each in [-1, 1])")
    if not np.all(np.isfinite(a)):
        bad = np.argwhere(~np.isfinite(a))[0]
        raise ValueError(f"action{list(map(int, bad))} = {a[tuple(bad)]}: must be a finite number (the box is [-1, 1])")
    return a


def step_info(core_out: tuple, i: int, core: Any) -> dict[str, Any]:
    """The info dict of env ``i`` from one core step."""
    _, _, _, _, terms, clipped, limited, success, finished = core_out
    info: dict[str, Any] = {
        "reward_terms": {name: float(terms[i, k]) for k, name in enumerate(REWARD_TERMS)},
        "actions_clipped": int(clipped[i]),
        "command_limited": bool(limited[i]),
        "is_success": bool(success[i]),
    }
    info.update(core.progress(i))
    for f in finished:
        if f["index"] == i:
            info["limit_violations"] = f["limit_violations"]
            if f["failure"] is not None:
                info["simulation_failed"] = f["failure"]
            info["episode"] = {"r": f["episode_return"], "l": f["episode_length"]}
    return info


class DeepSeaMiningEnv(gym.Env):
    """The coupled mining system on a path; see the module's docstring and the README's tables.

    Keyword arguments: ``path`` ("mode_I", "mode_II", "random" or a path file), ``system`` (config name or
    file), ``overrides`` (dotted system keys), ``control_dt_s`` (default 1.0), ``randomize`` (True for the
    ranges of ``configs/env/mining.toml``, or a dict of ranges by name), ``reward`` (weights by term name),
    ``render_mode`` ("rgb_array" or "human"), ``config_dir``, ``max_episode_steps``, ``action_mode``
    ("direct", or "residual": corrections to the baseline controller's command), ``residual`` (its scales
    by name) and ``hose_band`` (the hose force's cost-free band by name).
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 10}

    def __init__(self, path: str = "mode_I", system: str = "paper", overrides: Mapping[str, Any] | None = None,
                 control_dt_s: float = 1.0, randomize: bool | Mapping[str, Any] = False,
                 reward: Mapping[str, float] | None = None, render_mode: str | None = None,
                 config_dir: str | os.PathLike | None = None, max_episode_steps: int | None = None,
                 action_mode: str = "direct", residual: Mapping[str, float] | None = None,
                 hose_band: Mapping[str, Any] | None = None) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ConfigError(f"render_mode = {render_mode!r}: must be None, 'rgb_array' or 'human'")
        self._kwargs = dict(path=path, system=system, overrides=overrides, control_dt_s=control_dt_s,
                            randomize=randomize, reward=reward, config_dir=config_dir,
                            max_episode_steps=max_episode_steps, action_mode=action_mode, residual=residual,
                            hose_band=hose_band)
        self._core = _core.VecEnvCore(num_envs=1, threads=1, autoreset=False,
                                      **core_kwargs(**self._kwargs))
        self.render_mode = render_mode
        self.observation_space = observation_space()
        self.action_space = action_space()
        self.reward_weights: dict[str, float] = json.loads(self._core.env_config_json())["reward"]
        self._needs_reset = True
        self._window = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        if seed is not None:
            if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
                raise ValueError(f"seed = {seed!r}: must be an integer >= 0")
            obs = self._core.reset([int(seed)])[0]
        else:
            obs = self._core.reset_one(0)
        self._needs_reset = False
        info = self._core.progress(0)
        return np.array(obs, dtype=np.float32), info

    def step(self, action):
        if self._needs_reset:
            raise RuntimeError("step() called before reset() or after the episode ended; call reset() first")
        a = check_actions(action, (4,))
        out = self._core.step(a.reshape(1, 4))
        obs, rewards, terminated, truncated = out[0], out[1], out[2], out[3]
        info = step_info(out, 0, self._core)
        done_terminated, done_truncated = bool(terminated[0]), bool(truncated[0])
        if done_terminated or done_truncated:
            self._needs_reset = True
        if self.render_mode == "human":
            self.render()
        return np.array(obs[0], dtype=np.float32), float(rewards[0]), done_terminated, done_truncated, info

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() without a render_mode: pass render_mode='rgb_array' or 'human'")
            return None
        from .render import frame

        image = frame(self._core.render_data(0))
        if self.render_mode == "rgb_array":
            return image
        self._show(image)
        return None

    def _show(self, image: np.ndarray) -> None:
        import matplotlib.pyplot as plt

        if self._window is None:
            plt.ion()
            fig, ax = plt.subplots(figsize=(image.shape[1] / 100, image.shape[0] / 100))
            ax.set_axis_off()
            self._window = (fig, ax.imshow(image))
        else:
            self._window[1].set_data(image)
        self._window[0].canvas.draw_idle()
        plt.pause(0.001)

    def close(self) -> None:
        if self._window is not None:
            import matplotlib.pyplot as plt

            plt.close(self._window[0])
            self._window = None

    # Pickling rebuilds the env from its arguments, then its stream and the episode's actions: the copy
    # steps on exactly as the original would.
    def __getstate__(self) -> dict[str, Any]:
        seed, stream, word, actions = self._core.record(0)
        return {"kwargs": self._kwargs, "render_mode": self.render_mode, "record": (seed, stream, word, np.array(actions)),
                "needs_reset": self._needs_reset, "np_random": self._np_random}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__init__(render_mode=state["render_mode"], **state["kwargs"])
        seed, stream, word, actions = state["record"]
        self._core.restore(0, seed, stream, word, np.ascontiguousarray(actions, dtype=np.float32).reshape(-1, 4))
        self._needs_reset = state["needs_reset"]
        self._np_random = state["np_random"]
