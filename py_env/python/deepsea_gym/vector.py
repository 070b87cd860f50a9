"""Two thin front-ends on one batched Rust core (``_core.VecEnvCore``): the SB3 ``VecEnv``
:class:`DeepSeaMiningVecEnv` and the Gymnasium ``VectorEnv`` :class:`DeepSeaMiningVectorEnv` (what
``gymnasium.make_vec("deepsea_gym/DeepSeaMining-v0", vectorization_mode="vector_entry_point")`` builds).

One call steps every env in Rust with the GIL released; both autoreset in the same step. Both give the
single env's info keys (``deepsea_gym.env.env_infos`` / ``vector_info``, from one table): SB3's as a dict
per env, Gymnasium's as arrays with ``_key`` masks.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import _core
from .env import (REWARD_TERMS, action_space, as_actions, check_render_mode, core_kwargs, env_infos, observation_space,
                  progress_info, vector_info, vector_progress_info)

try:
    from stable_baselines3.common.vec_env.base_vec_env import VecEnv as _SB3VecEnv
except ImportError:  # pragma: no cover - SB3 is a dependency; this keeps the Gymnasium front importable
    _SB3VecEnv = object  # type: ignore[assignment,misc]


def default_threads(threads: int | None) -> Any:
    """The default thread count (the machine's cores, at most 2); a given one is the core's to check."""
    return max(1, min(2, os.cpu_count() or 1)) if threads is None else threads


class _Batched:
    """What both front-ends share: the core, its arguments, pickling by replay, frames."""

    @property
    def control_dt_s(self) -> float:
        """Seconds of simulated time per step (the argument, else ``configs/env/mining.toml``'s)."""
        return self._core.control_dt_s

    def _make_core(self, num_envs: Any, threads: int | None, env_kwargs: dict[str, Any], seed: Any = None) -> int:
        """Builds the core (which checks every argument) and returns its number of envs; with ``seed`` its
        first reset already draws from seed + i, as the reset that follows will."""
        self._env_kwargs = dict(env_kwargs)
        self._threads = default_threads(threads)
        self._core = _core.VecEnvCore(num_envs=num_envs, threads=self._threads, autoreset=True, seed=seed,
                                      **core_kwargs(**env_kwargs))
        return self._core.num_envs

    def _frame(self, i: int) -> np.ndarray:
        from .render import frame

        return frame(self._core.render_data(i))

    def _records(self) -> list:
        return [self._core.record(i) for i in range(self._core.num_envs)]

    def _restore(self, records: list) -> None:
        for i, (seed, stream, word, actions) in enumerate(records):
            self._core.restore(i, seed, stream, word, np.ascontiguousarray(actions, dtype=np.float32).reshape(-1, 4))


class DeepSeaMiningVecEnv(_Batched, _SB3VecEnv):
    """An SB3 ``VecEnv`` of ``num_envs`` DeepSeaMining-v0 envs backed by the Rust batch.

    ``DeepSeaMiningVecEnv(num_envs, seed=None, threads=None, render_mode=None, **env_kwargs)``: the env
    keyword arguments are those of :class:`deepsea_gym.env.DeepSeaMiningEnv`; ``threads`` defaults to the
    machine's cores (at most 2). Same-step autoreset: ``infos[i]["terminal_observation"]`` holds the last
    observation of an episode that ended, ``infos[i]["TimeLimit.truncated"]`` says whether it was cut by the
    step cap, and ``infos[i]["episode"]`` its return and length.
    """

    def __init__(self, num_envs: int, seed: int | None = None, threads: int | None = None,
                 render_mode: str | None = None, **env_kwargs: Any) -> None:
        check_render_mode(render_mode, ["rgb_array", "human"])
        n = self._make_core(num_envs, threads, env_kwargs, seed)
        self.render_mode = render_mode
        self._env_attrs: list[dict[str, Any]] = [{} for _ in range(n)]
        self._actions: np.ndarray | None = None
        super().__init__(n, observation_space(), action_space())
        self.last_reward_terms = np.zeros((n, len(REWARD_TERMS)))
        if seed is not None:
            self.seed(seed)

    # -- the VecEnv contract --------------------------------------------------------------------------
    def reset(self):
        seeds = self._seeds
        if all(s is not None for s in seeds):
            obs = self._core.reset(list(seeds))
        else:
            obs = self._core.reset(None)
            for i, s in enumerate(seeds):
                if s is not None:
                    obs[i] = self._core.reset_one(i, s)
        self._reset_seeds()
        self._reset_options()
        # SB3's VecEnv keeps the reset infos beside the observations; the same keys as the single env's.
        self.reset_infos = [progress_info(self._core, i) for i in range(self.num_envs)]
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = as_actions(actions, self.num_envs)

    def step_wait(self):
        if self._actions is None:
            raise RuntimeError("step_wait() without step_async(): call step(actions)")
        rec = self._core.step(self._actions)
        self._actions = None
        self.last_reward_terms = rec["reward_terms"]
        dones = rec["terminated"] | rec["truncated"]
        return rec["obs"], rec["rewards"].astype(np.float32), dones, env_infos(rec)

    def close(self) -> None:
        pass

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        out = []
        for i in self._get_indices(indices):
            if attr_name in self._env_attrs[i]:
                out.append(self._env_attrs[i][attr_name])
            elif attr_name == "render_mode":
                out.append(self.render_mode)
            elif attr_name in ("observation_space", "action_space"):
                out.append(getattr(self, attr_name))
            elif attr_name == "env_kwargs":
                out.append(dict(self._env_kwargs))
            else:
                raise AttributeError(f"get_attr({attr_name!r}): the envs have the attributes render_mode, "
                                     "observation_space, action_space, env_kwargs and those set by set_attr")
        return out

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        for i in self._get_indices(indices):
            self._env_attrs[i][attr_name] = value

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        calls = {
            "progress": lambda i: progress_info(self._core, i),
            "render": lambda i: self._frame(i),
            "reset": lambda i: self._core.reset_one(i, *method_args, **method_kwargs),
        }
        if method_name not in calls:
            raise AttributeError(f"env_method({method_name!r}): available are {', '.join(sorted(calls))}")
        return [calls[method_name](i) for i in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices=None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [self._frame(i) for i in range(self.num_envs)]

    def __getstate__(self) -> dict[str, Any]:
        return {"num_envs": self.num_envs, "threads": self._threads, "render_mode": self.render_mode,
                "env_kwargs": self._env_kwargs, "records": self._records(), "env_attrs": self._env_attrs}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__init__(state["num_envs"], threads=state["threads"], render_mode=state["render_mode"],
                      **state["env_kwargs"])
        self._restore(state["records"])
        self._env_attrs = state["env_attrs"]


class DeepSeaMiningVectorEnv(_Batched, VectorEnv):
    """A Gymnasium ``VectorEnv`` of DeepSeaMining-v0 backed by the Rust batch, autoresetting in the same step
    (``metadata["autoreset_mode"] = AutoresetMode.SAME_STEP``): the last observation of an episode that
    ended is in ``infos["final_obs"]`` (mask ``infos["_final_obs"]``) and its info in ``infos["final_info"]``;
    the returned observation is already the next episode's first."""

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, num_envs: int = 1, threads: int | None = None, render_mode: str | None = None,
                 max_episode_steps: int | None = None, **env_kwargs: Any) -> None:
        check_render_mode(render_mode, self.metadata["render_modes"])
        n = self._make_core(num_envs, threads, dict(env_kwargs, max_episode_steps=max_episode_steps))
        self.num_envs = n
        self.render_mode = render_mode
        self.single_observation_space = observation_space()
        self.single_action_space = action_space()
        self.observation_space = batch_space(self.single_observation_space, n)
        self.action_space = batch_space(self.single_action_space, n)

    def reset(self, *, seed: int | Iterable[int] | None = None, options: dict[str, Any] | None = None):
        if isinstance(seed, Iterable) and not isinstance(seed, (str, bytes)):
            seeds = list(seed)
        else:
            seeds = None if seed is None else [seed + i for i in range(self.num_envs)]
        # The core checks the seeds (their count, each >= 0) before Gymnasium's generator takes the first.
        obs = self._core.reset(seeds)
        super().reset(seed=seeds[0] if seeds else None)
        return obs, vector_progress_info(self._core, self.num_envs)

    def step(self, actions):
        a = as_actions(actions, self.num_envs)
        rec = self._core.step(a)
        infos = vector_info(rec)
        ended = rec["ended"]
        if ended.any():
            # Same-step autoreset: the episode that ended, Gymnasium's way (the step's keys above already
            # describe it for the envs in "_episode").
            final_obs = np.full(self.num_envs, None, dtype=object)
            for i in np.flatnonzero(ended):
                final_obs[i] = rec["final_observation"][i].copy()
            infos["final_obs"], infos["_final_obs"] = final_obs, ended.copy()
            infos["final_info"] = {key: value for key, value in infos.items() if not key.startswith(("final_", "_final_"))}
            infos["_final_info"] = ended.copy()
        return rec["obs"], rec["rewards"], rec["terminated"], rec["truncated"], infos

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        return tuple(self._frame(i) for i in range(self.num_envs))

    def close_extras(self, **kwargs: Any) -> None:
        pass


def make_gymnasium_vector_env(num_envs: int = 1, max_episode_steps: int | None = None, **kwargs: Any) -> VectorEnv:
    """The registration's ``vector_entry_point``."""
    return DeepSeaMiningVectorEnv(num_envs=num_envs, max_episode_steps=max_episode_steps, **kwargs)
