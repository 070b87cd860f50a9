"""Two thin front-ends on one batched Rust core (``_core.VecEnvCore``): the SB3 ``VecEnv``
:class:`DeepSeaMiningVecEnv` and the Gymnasium ``VectorEnv`` :class:`DeepSeaMiningVectorEnv` (what
``gymnasium.make_vec("deepsea_gym/DeepSeaMining-v0", vectorization_mode="vector_entry_point")`` builds).

One call steps every env in Rust with the GIL released. The SB3 one autoresets in the same step, SB3's
convention; the Gymnasium one in the same step or the next (``autoreset_mode``). Both give the
single env's info keys (``deepsea_gym.env.env_infos`` / ``vector_info``, from one table): SB3's as a dict
per env, Gymnasium's as arrays with ``_key`` masks.
"""

from __future__ import annotations

import operator
import os
import warnings
from collections.abc import Iterable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import ConfigError, _core
from .env import (REWARD_TERMS, action_space, arguments_doc, as_actions, check_argument_names, check_render_mode,
                  core_kwargs, env_infos, observation_space, progress_info, vector_info, vector_progress_info)

try:
    from stable_baselines3.common.vec_env.base_vec_env import VecEnv as _SB3VecEnv
except ImportError:  # the base install: no SB3 (the sb3 extra); the Gymnasium front works without it

    class _SB3VecEnv:  # type: ignore[no-redef]
        def __init__(self, *args: Any, **kwargs: Any) -> None:
            raise ImportError("DeepSeaMiningVecEnv is SB3's VecEnv and needs stable-baselines3, which is not "
                              "installed: pip install 'deepsea-gym[sb3]' (DeepSeaMiningVectorEnv, Gymnasium's, "
                              "needs nothing more)")


class _Batched:
    """What both front-ends share: the core, its arguments, pickling by replay, frames."""

    @property
    def control_dt_s(self) -> float:
        """Seconds of simulated time per step (the argument, else ``configs/env/mining.toml``'s)."""
        return self._core.control_dt_s

    def _make_core(self, num_envs: Any, threads: int | None, env_kwargs: dict[str, Any], seed: Any = None,
                   autoreset_mode: str = "same_step") -> int:
        """Builds the core (which checks every argument) and returns its number of envs; with ``seed`` its
        first reset already draws from seed + i, as the reset that follows will."""
        self._env_kwargs = dict(env_kwargs)
        self._core = _core.VecEnvCore(num_envs=num_envs, threads=threads, autoreset_mode=autoreset_mode,
                                      seed=seed, **core_kwargs(**env_kwargs))
        # The count in force (None took the core's default), so that a pickled env is rebuilt with it.
        self._threads = self._core.threads
        self._closed = False
        cores = os.cpu_count() or 1
        if self._threads > cores:
            warnings.warn(f"threads = {self._threads}: more than this machine's {cores} cores; every step waits for "
                          "threads that share them (many times slower); threads=None takes the cores", stacklevel=3)
        return self._core.num_envs

    def baseline_actions(self) -> np.ndarray:
        """(num_envs, 4) float32: each env's action that drives now as the baseline controller would, for
        the action modes that have one (direct, residual: zeros, heading); a ConfigError naming the others.
        The target of an imitation of the baseline (a training config's ``[imitation]``)."""
        self._check_open()
        return self._core.baseline_actions()

    def _check_open(self) -> None:
        if self._closed:
            raise RuntimeError(f"{type(self).__name__} is closed: make a new one")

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

    ``DeepSeaMiningVecEnv(num_envs=1, seed=None, threads=None, render_mode=None, **env_kwargs)``: the env
    keyword arguments are those of :class:`deepsea_gym.env.DeepSeaMiningEnv` (listed below). Same-step
    autoreset: ``infos[i]["terminal_observation"]`` holds the last observation of an episode that ended,
    ``infos[i]["TimeLimit.truncated"]`` says whether it was cut by the step cap, and ``infos[i]["episode"]``
    its return and length.
    """

    def __init__(self, num_envs: int = 1, seed: int | None = None, threads: int | None = None,
                 render_mode: str | None = None, **env_kwargs: Any) -> None:
        check_render_mode(render_mode, ["rgb_array", "human"])
        n = self._make_core(num_envs, threads, env_kwargs, seed)
        self.render_mode = render_mode
        self._env_attrs: list[dict[str, Any]] = [{} for _ in range(n)]
        self._actions: np.ndarray | None = None
        super().__init__(n, observation_space(self._core.observation_len), action_space())
        self.last_reward_terms = np.zeros((n, len(REWARD_TERMS)))
        if seed is not None:
            self.seed(seed)

    # -- the VecEnv contract --------------------------------------------------------------------------
    def seed(self, seed: int | None = None) -> Sequence[int | None]:
        """SB3's rule (env i takes seed + i at the next reset), the seeds checked now as the reset would."""
        self._check_open()
        if seed is not None:
            self._core.check_seeds([operator.index(seed) + i if _is_integer(seed) else seed
                                    for i in range(self.num_envs)])
        return super().seed(None if seed is None else int(seed))

    def _get_indices(self, indices) -> list[int]:
        """SB3's indices (None: every env, an int, or an iterable of them), each checked, negative ones
        counted from the end as DummyVecEnv's list does."""
        self._check_open()
        n = self.num_envs
        try:
            given = range(n) if indices is None else [indices] if _is_integer(indices) else list(indices)
        except TypeError:  # neither an index nor an iterable of them (a float, say)
            given = [indices]
        bad = [i for i in given if not _is_integer(i) or not -n <= i < n]
        if bad:
            raise IndexError(f"indices = {indices!r}: {bad[0]!r} is not an env index; there are {n} envs, "
                             f"0 to {n - 1} (or -{n} to -1 from the end)")
        return [operator.index(i) % n for i in given]

    def reset(self):
        self._check_open()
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
        self._check_open()
        a = as_actions(actions, self.num_envs)
        self._core.check_actions(a)
        self._actions = a

    def step_wait(self):
        self._check_open()
        if self._actions is None:
            raise RuntimeError("step_wait() without step_async(): call step(actions)")
        rec = self._core.step(self._actions)
        self._actions = None
        self.last_reward_terms = rec["reward_terms"]
        dones = rec["terminated"] | rec["truncated"]
        return rec["obs"], rec["rewards"].astype(np.float32), dones, env_infos(rec)

    def close(self) -> None:
        self._closed = True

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
        self._check_open()
        return [self._frame(i) for i in range(self.num_envs)]

    def __getstate__(self) -> dict[str, Any]:
        return {"num_envs": self.num_envs, "threads": self._threads, "render_mode": self.render_mode,
                "env_kwargs": self._env_kwargs, "records": self._records(), "env_attrs": self._env_attrs}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__init__(state["num_envs"], threads=state["threads"], render_mode=state["render_mode"],
                      **state["env_kwargs"])
        self._restore(state["records"])
        self._env_attrs = state["env_attrs"]


def _is_integer(value: Any) -> bool:
    """An int or a numpy integer, not a bool (which Python counts as an int)."""
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


_AUTORESET_NAMES = {AutoresetMode.SAME_STEP: "same_step", AutoresetMode.NEXT_STEP: "next_step"}


class DeepSeaMiningVectorEnv(_Batched, VectorEnv):
    """A Gymnasium ``VectorEnv`` of DeepSeaMining-v0 backed by the Rust batch.

    ``autoreset_mode`` (``"same_step"``, the default, or ``"next_step"``, Gymnasium's default and what
    RLlib's env runners assume; an ``AutoresetMode`` too), declared in ``metadata["autoreset_mode"]``:

    - same step: the step that ends an episode returns the next episode's first observation, the last one
      in ``infos["final_obs"]`` (mask ``infos["_final_obs"]``) and the step's info in ``infos["final_info"]``;
    - next step: the step that ends an episode returns its last observation; the env's next step ignores
      its action and returns the next episode's first observation with reward 0, neither flag set and a
      reset's info (the progress keys only).

    Gymnasium's ``DISABLED`` (the caller resets ended envs with a mask) is not offered."""

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, num_envs: int = 1, threads: int | None = None, render_mode: str | None = None,
                 max_episode_steps: int | None = None, autoreset_mode: str | AutoresetMode = "same_step",
                 **env_kwargs: Any) -> None:
        check_render_mode(render_mode, self.metadata["render_modes"])
        if isinstance(autoreset_mode, str) and autoreset_mode in {m.value for m in AutoresetMode}:
            autoreset_mode = AutoresetMode(autoreset_mode)  # Gymnasium's own spelling, "NextStep"
        if autoreset_mode == AutoresetMode.DISABLED or autoreset_mode == "disabled":
            raise ConfigError(f"autoreset_mode = {autoreset_mode!r}: must be \"same_step\" or \"next_step\" "
                              "(a disabled autoreset needs reset masks, which this env does not take)")
        name = (
            _AUTORESET_NAMES.get(autoreset_mode, autoreset_mode)
            if isinstance(autoreset_mode, AutoresetMode)
            else autoreset_mode
        )
        n = self._make_core(num_envs, threads, dict(env_kwargs, max_episode_steps=max_episode_steps),
                            autoreset_mode=name)
        self.autoreset_mode = AutoresetMode.NEXT_STEP if name == "next_step" else AutoresetMode.SAME_STEP
        self.metadata = {**type(self).metadata, "autoreset_mode": self.autoreset_mode}
        self.num_envs = n
        self.render_mode = render_mode
        self.single_observation_space = observation_space(self._core.observation_len)
        self.single_action_space = action_space()
        self.observation_space = batch_space(self.single_observation_space, n)
        self.action_space = batch_space(self.single_action_space, n)

    def reset(self, *, seed: int | Iterable[int] | None = None, options: dict[str, Any] | None = None):
        self._check_open()
        if isinstance(seed, Iterable) and not isinstance(seed, (str, bytes)):
            seeds = [int(s) if _is_integer(s) else s for s in seed]
        else:
            first = int(seed) if _is_integer(seed) else seed
            seeds = None if seed is None else [first + i for i in range(self.num_envs)]
        # The core checks the seeds (their count, each >= 0) before Gymnasium's generator takes the first
        # (numpy integers as Python ones: Gymnasium refuses them, after the core would have reset).
        obs = self._core.reset(seeds)
        super().reset(seed=seeds[0] if seeds else None)
        return obs, vector_progress_info(self._core, self.num_envs)

    def step(self, actions):
        self._check_open()
        a = as_actions(actions, self.num_envs)
        rec = self._core.step(a)
        ended = rec["ended"]
        if not (ended.any() and self.autoreset_mode == AutoresetMode.SAME_STEP):
            return rec["obs"], rec["rewards"], rec["terminated"], rec["truncated"], vector_info(rec)
        # Same-step autoreset, as Gymnasium's own vector envs put it: the ended envs' last observation and
        # step info under "final_obs" / "final_info", their new episode's reset info at the top level.
        infos = vector_info(rec, envs=~ended)
        step_infos = env_infos(rec)
        for i in np.flatnonzero(ended):
            infos = self._add_info(
                infos, {"final_obs": rec["final_observation"][i].copy(), "final_info": step_infos[i]}, i
            )
            infos = self._add_info(infos, progress_info(self._core, i), i)
        return rec["obs"], rec["rewards"], rec["terminated"], rec["truncated"], infos

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        return tuple(self._frame(i) for i in range(self.num_envs))

    # Pickled as the SB3 front is: its arguments, then every env's stream and actions replayed (an env
    # whose episode ended under next-step autoreset still has its reset to come).
    def __getstate__(self) -> dict[str, Any]:
        return {"num_envs": self.num_envs, "threads": self._threads, "render_mode": self.render_mode,
                "autoreset_mode": _AUTORESET_NAMES[self.autoreset_mode], "env_kwargs": self._env_kwargs,
                "records": self._records()}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__init__(state["num_envs"], threads=state["threads"], render_mode=state["render_mode"],
                      autoreset_mode=state["autoreset_mode"], **state["env_kwargs"])
        self._restore(state["records"])

    def close_extras(self, **kwargs: Any) -> None:
        self._closed = True


def make_gymnasium_vector_env(num_envs: int = 1, max_episode_steps: int | None = None, **kwargs: Any) -> VectorEnv:
    """The registration's ``vector_entry_point``: ``gym.make_vec(..., vectorization_mode="vector_entry_point",
    autoreset_mode="next_step")`` passes its keywords here."""
    check_argument_names({"num_envs": num_envs, "max_episode_steps": max_episode_steps, **kwargs}, "vector_env")
    return DeepSeaMiningVectorEnv(num_envs=num_envs, max_episode_steps=max_episode_steps, **kwargs)


# The argument lists, made from the core's declaration (deepsea_gym.env.ENV_ARGUMENTS).
for _front, _cls in (("vec_env", DeepSeaMiningVecEnv), ("vector_env", DeepSeaMiningVectorEnv)):
    _cls.__doc__ = _cls.__doc__.rstrip() + "\n\n    Keyword arguments:\n\n" + "\n".join(
        "    " + line for line in arguments_doc(_front).splitlines()) + "\n"
