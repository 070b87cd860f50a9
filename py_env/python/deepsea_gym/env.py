"""``DeepSeaMining-v0``: the coupled mining system as a Gymnasium environment.

The action is ``Box(-1, 1, (4,), float32)``: left track speed, right track speed (times
``miner.drive.max_speed_m_s``), and the ship's velocity along and across the path at the miner's
projection (times ``ship.max_speed_m_s``; a combined speed beyond it is scaled down and flagged in
``info["command_limited"]``). With ``action_mode="residual"`` the action instead corrects the baseline
controller's command (by up to ``configs/env/mining.toml [residual]``), so a zero action is the baseline;
with ``action_mode="steer"`` the first component is the tracks' mean speed and the second a turn demand
(beyond +-1/3 the tracks switch to the baseline relay's firm turning pair); with ``action_mode="yaw_rate"``
the second is a yaw-rate demand (x 0.1 rad/s) that an inner loop holds every 0.1 s with that pair, and
the ship's two correct the baseline's ship law (residual's ship scales). Components outside the box are
clipped and counted in ``info["actions_clipped"]``; NaN or infinite actions raise ``ValueError``. The
observation is a float32 vector in the path frame (``OBSERVATION_NAMES``; docs/environment.md#observation
gives units and scales). The reward is a sum of named weighted terms, each in ``info["reward_terms"]``.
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
from . import ConfigError, _plain_if_dict, default_config_dir

# Every entry's name, the turn entries last: an env has the first ``observation_len`` of them (the base
# OBSERVATION_NAMES, or all with ``task={"turn_observation": True}``).
ALL_OBSERVATION_NAMES: tuple[str, ...] = tuple(_core.VecEnvCore.observation_names())
TURN_OBSERVATION_NAMES: tuple[str, ...] = ALL_OBSERVATION_NAMES[ALL_OBSERVATION_NAMES.index("next_turn_distance"):]
OBSERVATION_NAMES: tuple[str, ...] = ALL_OBSERVATION_NAMES[:len(ALL_OBSERVATION_NAMES) - len(TURN_OBSERVATION_NAMES)]
REWARD_TERMS: tuple[str, ...] = tuple(_core.VecEnvCore.reward_terms())
COST_TERMS: tuple[str, ...] = tuple(_core.VecEnvCore.cost_terms())
ENV_ID = "deepsea_gym/DeepSeaMining-v0"
# The default task (configs/env/variants.toml): the docs' first example, `deepsea train --config ppo` and
# `deepsea benchmark` make it. The path-following task with the speed and yaw-rate demand: PPO learnt it from
# scratch where the direct actions of DeepSeaPathFollowing-v0 did not (docs/benchmark.md).
DEFAULT_TASK = "DeepSeaPathFollowingYawRate-v0"

# Every keyword argument of the env and the vector envs, declared once in the core
# (deepsea_core::io::env::ENV_ARGUMENTS): name, python_type, default, fronts ("env", "vec_env",
# "vector_env"), core (the core takes it) and meaning. The fronts' signatures are checked against it
# (tests/test_env_arguments.py); the docstrings' argument lists and the docs' table are made from it.
ENV_ARGUMENTS: tuple[dict[str, Any], ...] = tuple(_core.VecEnvCore.env_arguments())
# The arguments that take a dict (randomize too): made plain Python data before they cross to the core.
_TABLES = tuple(a["name"] for a in ENV_ARGUMENTS if "Mapping" in a["python_type"])


def arguments_doc(front: str) -> str:
    """The keyword arguments ``front`` takes ("env", "vec_env", "vector_env"), one paragraph each, for its
    docstring."""
    return "\n".join(f"- ``{a['name']}`` (``{a['python_type']}``, default ``{a['default']!r}``): {a['meaning']}."
                     for a in ENV_ARGUMENTS if front in a["fronts"])


def check_argument_names(kwargs: Mapping[str, Any], front: str) -> None:
    """Refuses keywords that ``front`` does not take ("env", "vec_env", "vector_env"), every one at once and
    each with the closest declared name: what ``gym.make`` and ``gym.make_vec`` raise instead of a bare
    TypeError from the constructor."""
    import difflib

    known = [a["name"] for a in ENV_ARGUMENTS if front in a["fronts"]]
    unknown = [k for k in kwargs if k not in known]
    if not unknown:
        return
    parts = []
    for k in unknown:
        close = difflib.get_close_matches(k, known, n=1)
        parts.append(f"{k!r} is not an argument" + (f" (did you mean {close[0]!r}?)" if close else ""))
    raise ConfigError(f"<env kwargs>: {'; '.join(parts)}; the arguments are {', '.join(known)}")


def core_kwargs(**kwargs: Any) -> dict[str, Any]:
    """The env keyword arguments as the core takes them: dicts as plain Python data (numpy values and paths
    converted), ``config_dir`` found when not given. The bindings refuse a value of the wrong type and the
    core checks the rest, each naming the argument; here only what cannot cross is refused (a NaN, an
    object inside a dict)."""
    out = dict(kwargs)
    for name in _TABLES:
        if name in out:
            out[name] = _plain_if_dict(out[name], name)
    if isinstance(out.get("randomize"), np.bool_):
        out["randomize"] = bool(out["randomize"])
    config_dir = out.get("config_dir")
    out["config_dir"] = os.fspath(config_dir if config_dir is not None else default_config_dir())
    if out.get("env_config") is not None:
        out["env_config"] = os.fspath(out["env_config"])
    return out


OBSERVATION_BOUND: float = _core.VecEnvCore.observation_bound()


def observation_space(entries: int = len(OBSERVATION_NAMES)) -> spaces.Box:
    """The observation's box for an env of ``entries`` entries (its core's ``observation_len``)."""
    return spaces.Box(-OBSERVATION_BOUND, OBSERVATION_BOUND, (entries,), np.float32)


def action_space() -> spaces.Box:
    return spaces.Box(-1.0, 1.0, (4,), np.float32)


def check_render_mode(render_mode: Any, modes: list[str]) -> None:
    """The one render-mode rule of every front: None or one of the front's ``metadata["render_modes"]``."""
    if render_mode is not None and render_mode not in modes:
        raise ConfigError(f"render_mode = {render_mode!r}: must be None or one of {', '.join(map(repr, modes))}")


def as_actions(actions: Any, num_envs: int) -> np.ndarray:
    """``actions`` as the float32 (num_envs, 4) array the core takes (one env's action may be given flat).
    The bindings check the shape and the core the values (NaN or infinite is refused, naming the entry);
    here, that they are real numbers at all: numpy would cast complex ones (dropping the imaginary part)
    and parse strings."""
    raw = np.asarray(actions)
    shown = lambda: np.array2string(raw.ravel()[:8], threshold=8, max_line_width=10**6)  # noqa: E731
    if raw.dtype.kind not in "fiub":
        raise ConfigError(f"action = {shown()} (dtype {raw.dtype}): must be real numbers (float, int or bool "
                          "arrays), shape (4,) per env")
    if raw.dtype.kind == "f" and raw.dtype.itemsize > 4:
        # Beyond float32's range a value would become infinite and be refused as if it were; clipped to
        # float32's largest, it is clipped again to the box by the core, and flagged in actions_clipped.
        big = np.finfo(np.float32).max
        raw = np.where(np.isfinite(raw), np.clip(raw, -big, big), raw)
    a = raw.astype(np.float32, copy=False)
    a = a.reshape(1, -1) if num_envs == 1 and a.ndim <= 1 else a
    if a.ndim != 2:
        # Only the rank is checked here: an array of another rank cannot cross into the bindings, which
        # check the shape of every 2-D one.
        raise ConfigError(
            f"action: shape {tuple(np.shape(raw))}: must be ({num_envs}, 4)"
            + (" or (4,)" if num_envs == 1 else "")
            + " (left track, right track, ship along, ship across)"
        )
    return a


# -- the info of a step, for every front ----------------------------------------------------------------
# One table of columns built from the core's step record: each key's values over the envs and the mask of
# the envs that have it. `env_infos` gives each env's dict of it (the single env, SB3's VecEnv);
# `vector_info` the same keys as arrays with "_key" masks (Gymnasium's VectorEnv).

_PROGRESS_KEYS = ("time_s", "path_s_m", "path_length_m", "path", "cross_track_m", "lift_deflection_deg", "status",
                  "hose_force_body_n", "path_seed", "reset_redraws", "reset_redraw_reason")


def _progress_columns(rec: Mapping[str, Any]) -> dict[str, Any]:
    return {key: rec[key] for key in _PROGRESS_KEYS}


def _info_columns(rec: Mapping[str, Any]) -> dict[str, tuple[Any, np.ndarray]]:
    """Every info key: (its values over the envs: an array, a list, or a dict of arrays; the envs that
    have it). Ordinary keys are every step's; the episode keys only where an episode ended."""
    n = len(rec["rewards"])
    every = np.ones(n, dtype=bool)
    # A next-step autoreset's reset has a reset's info (the progress keys), not a step's.
    stepped = ~rec["reset_step"]
    ended = rec["ended"]
    terms = rec["reward_terms"]
    columns: dict[str, tuple[Any, np.ndarray]] = {
        "reward_terms": ({name: terms[:, k] for k, name in enumerate(REWARD_TERMS)}, stepped),
        "cost": (rec["cost"], stepped),
        "cost_terms": ({name: rec["cost_terms"][:, k] for k, name in enumerate(COST_TERMS)}, stepped),
        "actions_clipped": (rec["actions_clipped"].astype(np.int64), stepped),
        "command_limited": (rec["command_limited"], stepped),
        "is_success": (rec["is_success"], stepped),
    }
    columns.update((key, (value, every)) for key, value in _progress_columns(rec).items())
    if ended.any():
        columns.update({
            "episode": ({"r": rec["episode_return"], "l": rec["episode_length"].astype(np.int64)}, ended),
            "limit_violations": (rec["limit_violations"], ended),
            "simulation_failed": (rec["simulation_failed"], ended),
            "terminal_observation": (rec["final_observation"], ended),
            "TimeLimit.truncated": (rec["truncated"] & ~rec["terminated"], ended),
        })
    return columns


def _per_env(values: Any) -> Any:
    """``values`` as something indexed by env that gives plain Python values (rows stay arrays)."""
    if isinstance(values, dict):
        parts = {k: _per_env(v) for k, v in values.items()}
        return [dict(zip(parts, row)) for row in zip(*parts.values())]
    if isinstance(values, np.ndarray) and values.ndim == 1:
        return values.tolist()
    return values


def env_infos(rec: Mapping[str, Any]) -> list[dict[str, Any]]:
    """The info dict of every env from one core step record."""
    columns = [(key, _per_env(values), mask) for key, (values, mask) in _info_columns(rec).items()]
    infos: list[dict[str, Any]] = []
    for i in range(len(rec["rewards"])):
        info = {}
        for key, values, mask in columns:
            if mask[i]:
                v = values[i]
                info[key] = v.copy() if isinstance(v, np.ndarray) else v
        infos.append(info)
    return infos


def _masked_array(values: Any, mask: np.ndarray) -> Any:
    if isinstance(values, dict):
        out: dict[str, Any] = {}
        for k, v in values.items():
            out[k], out[f"_{k}"] = _masked_array(v, mask), mask.copy()
        return out
    if isinstance(values, np.ndarray) and values.dtype != object:
        return np.where(mask.reshape(-1, *([1] * (values.ndim - 1))), values, np.zeros_like(values))
    present = np.flatnonzero(mask)
    first = values[present[0]] if present.size else None
    if type(first) in (int, float, bool):
        # Gymnasium's vector envs give a key the dtype of its first env's value: an int (a drawn path's
        # seed) makes an int64 array, None (a fixed path) an object one.
        out = np.zeros(len(mask), dtype=type(first))
        for i in present:
            out[i] = values[i]
        return out
    out_obj = np.full(len(mask), None, dtype=object)
    for i in np.flatnonzero(mask):
        out_obj[i] = values[i]
    return out_obj


def vector_info(rec: Mapping[str, Any], envs: np.ndarray | None = None) -> dict[str, Any]:
    """The same keys as :func:`env_infos`, Gymnasium's vector style: each key an array over the envs (a
    dict of them for dict values) beside its mask ``_key`` of the envs that have it; only the envs in the
    mask ``envs`` (all by default), and as Gymnasium's vector envs do, no key that no env has."""
    infos: dict[str, Any] = {}
    for key, (values, mask) in _info_columns(rec).items():
        if envs is not None:
            mask = mask & envs
        if mask.any():
            infos[key], infos[f"_{key}"] = _masked_array(values, mask), mask.copy()
    return infos


def progress_info(core: Any, i: int) -> dict[str, Any]:
    """Env ``i``'s progress keys now (the info of a reset)."""
    record = core.progress(i)
    return {key: (v[0].copy() if isinstance(v, np.ndarray) and v.ndim > 1 else _per_env(v)[0])
            for key, v in _progress_columns(record).items()}


def vector_progress_info(core: Any, num_envs: int) -> dict[str, Any]:
    """The progress keys of every env now, Gymnasium's vector style (the info of a vector reset), so a
    reset gives the vector env the keys the single env's reset gives."""
    records = [_progress_columns(core.progress(i)) for i in range(num_envs)]
    mask = np.ones(num_envs, dtype=bool)
    infos: dict[str, Any] = {}
    for key in _PROGRESS_KEYS:
        parts = [r[key] for r in records]
        values = np.concatenate(parts) if isinstance(parts[0], np.ndarray) else [x for p in parts for x in p]
        infos[key], infos[f"_{key}"] = _masked_array(values, mask), mask.copy()
    return infos


class DeepSeaMiningEnv(gym.Env):
    """The coupled mining system on a path; see the module's docstring and docs/environment.md.

    The env's own observation entries are ``env.observation_names``. Every step's ``info["cost"]``
    (Safety-Gymnasium's convention: 0 when every constraint holds) counts the constraints broken,
    ``info["cost_terms"]`` names them.

    Keyword arguments (declared in the core, ``ENV_ARGUMENTS``):

    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 10}

    def __init__(self, path: str | os.PathLike = "mode_I", system: str | os.PathLike = "paper",
                 overrides: Mapping[str, Any] | None = None, control_dt_s: float | None = None,
                 randomize: bool | Mapping[str, Any] = False, reward: Mapping[str, float] | None = None,
                 render_mode: str | None = None, config_dir: str | os.PathLike | None = None,
                 max_episode_steps: int | None = None, action_mode: str = "direct",
                 residual: Mapping[str, float] | None = None, hose_band: Mapping[str, Any] | None = None,
                 cost: Mapping[str, Any] | None = None, termination: Mapping[str, float] | None = None,
                 task: Mapping[str, Any] | None = None, env_config: str | os.PathLike | None = None) -> None:
        check_render_mode(render_mode, self.metadata["render_modes"])
        self._kwargs = dict(path=path, system=system, overrides=overrides, control_dt_s=control_dt_s,
                            randomize=randomize, reward=reward, config_dir=config_dir,
                            max_episode_steps=max_episode_steps, action_mode=action_mode, residual=residual,
                            hose_band=hose_band, cost=cost, termination=termination, task=task,
                            env_config=env_config)
        self._core = _core.VecEnvCore(num_envs=1, threads=1, autoreset_mode="disabled",
                                      **core_kwargs(**self._kwargs))
        self.render_mode = render_mode
        self.observation_names: tuple[str, ...] = ALL_OBSERVATION_NAMES[:self._core.observation_len]
        self.observation_space = observation_space(self._core.observation_len)
        self.action_space = action_space()
        self.reward_weights: dict[str, float] = self._core.env_config()["reward"]
        self._needs_reset = True
        self._window = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        if isinstance(seed, np.integer) and not isinstance(seed, np.bool_):
            seed = int(seed)  # Gymnasium refuses numpy integers, after the core would have reset
        # The core checks the seed first, so a bad one is named by it.
        obs = self._core.reset([seed])[0] if seed is not None else self._core.reset_one(0)
        super().reset(seed=seed)
        self._needs_reset = False
        return np.array(obs, dtype=np.float32), progress_info(self._core, 0)

    def step(self, action):
        if self._needs_reset:
            raise RuntimeError("step() called before reset() or after the episode ended; call reset() first")
        a = as_actions(action, 1)
        rec = self._core.step(a)
        info = env_infos(rec)[0]
        done_terminated, done_truncated = bool(rec["terminated"][0]), bool(rec["truncated"][0])
        if done_terminated or done_truncated:
            self._needs_reset = True
        if self.render_mode == "human":
            self.render()
        return (
            np.array(rec["obs"][0], dtype=np.float32),
            float(rec["rewards"][0]),
            done_terminated,
            done_truncated,
            info,
        )

    @property
    def control_dt_s(self) -> float:
        """Seconds of simulated time per step (the argument, else ``configs/env/mining.toml``'s)."""
        return self._core.control_dt_s

    @property
    def max_episode_steps(self) -> int:
        """The step cap at which the env truncates an episode (the argument, else
        ``configs/env/mining.toml``'s); settable, checked by the core (1 to 2**32 - 1). ``gym.make``'s own
        ``max_episode_steps`` is Gymnasium's TimeLimit wrapper around the env, a second cap: to raise the
        env's, set this on ``env.unwrapped``."""
        return self._core.max_episode_steps

    @max_episode_steps.setter
    def max_episode_steps(self, steps: int) -> None:
        self._core.max_episode_steps = steps
        self._kwargs["max_episode_steps"] = self._core.max_episode_steps

    def baseline_action(self) -> np.ndarray:
        """(4,) float32: the action that drives now as the baseline controller would (direct, residual and
        heading action modes; a ConfigError for the others)."""
        return self._core.baseline_actions()[0]

    def render_data(self) -> dict[str, Any]:
        """The state a frame is drawn from (``_core._RenderData``: miner, buffer, ship, pipe shape, time, path
        progress, deflection), also what an evaluation records per step."""
        return self._core.render_data(0)

    def episode_summary(self) -> dict[str, Any]:
        """The episode so far with the keys of ``deepsea evaluate``'s summary.json."""
        return json.loads(self._core.episode_summary(0))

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

    # Closing frees the window only: a single env resets and steps after close() as Gymnasium's own envs
    # do (wrappers close and reuse them); the vector envs, which SB3 and Gymnasium never reuse, refuse.
    def close(self) -> None:
        if self._window is not None:
            import matplotlib.pyplot as plt

            plt.close(self._window[0])
            self._window = None

    # Pickling rebuilds the env from its arguments, then its stream and the episode's actions: the copy
    # steps on exactly as the original would.
    def __getstate__(self) -> dict[str, Any]:
        seed, stream, word, actions = self._core.record(0)
        return {
            "kwargs": self._kwargs,
            "render_mode": self.render_mode,
            "record": (seed, stream, word, np.array(actions)),
            "needs_reset": self._needs_reset,
            "np_random": self._np_random,
        }

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__init__(render_mode=state["render_mode"], **state["kwargs"])
        seed, stream, word, actions = state["record"]
        self._core.restore(0, seed, stream, word, np.ascontiguousarray(actions, dtype=np.float32).reshape(-1, 4))
        self._needs_reset = state["needs_reset"]
        self._np_random = state["np_random"]



# The most steps the core counts: the env's own cap set this high is no cap.
NO_STEP_CAP = 2**32 - 1


def registered_env(**kwargs: Any) -> DeepSeaMiningEnv:
    """The env as ``gym.make("deepsea_gym/DeepSeaMining-v0", ...)`` makes it (the registration's entry
    point): Gymnasium's TimeLimit is then the one step cap, the registration's (``configs/env/mining.toml``'s
    ``max_episode_steps``) or the one ``gym.make(..., max_episode_steps=N)`` gives, so the env's own cap is
    lifted; with ``max_episode_steps=-1`` (Gymnasium's "no TimeLimit") there is none. A
    ``DeepSeaMiningEnv(...)`` made directly keeps its own cap."""
    check_argument_names(kwargs, "env")
    env = DeepSeaMiningEnv(**kwargs)
    env.max_episode_steps = NO_STEP_CAP
    return env


# Read by gym.make for its render-mode check, as it reads a class's.
registered_env.metadata = DeepSeaMiningEnv.metadata  # type: ignore[attr-defined]


# The argument list, made from the core's declaration rather than written a second time.
DeepSeaMiningEnv.__doc__ = DeepSeaMiningEnv.__doc__.rstrip() + "\n" + "\n".join(
    "    " + line for line in arguments_doc("env").splitlines()) + "\n"
