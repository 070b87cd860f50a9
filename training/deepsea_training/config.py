"""Training configuration (``configs/train/*.toml``): read, checked, every problem named by its key."""

from __future__ import annotations

import inspect
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from deepsea_gym import ConfigError, _core, load_toml
from deepsea_gym.env import DeepSeaMiningEnv

ALGORITHMS = ("ppo", "sac")
# RLlib's PPO on a local Ray or a cluster (deepsea_training.rllib; its config's own keys).
RLLIB_ALGORITHM = "rllib_ppo"
_TOP = {"algorithm", "timesteps", "seed", "torch_threads", "num_envs", "env_threads", "variant", "env", "normalize",
        "ppo", "sac", "checkpoints", "evaluation", "imitation"}
# The [env] keys are the env's own keyword arguments (one owner: its signature), less the two a training run
# sets itself.
_ENV = set(inspect.signature(DeepSeaMiningEnv.__init__).parameters) - {"self", "render_mode", "config_dir"}
_NORMALIZE = {"observations", "rewards", "clip_observations"}
_PPO = {"learning_rate", "n_steps", "batch_size", "n_epochs", "gamma", "gae_lambda", "clip_range", "ent_coef",
        "log_std_init", "net_arch", "use_sde", "sde_sample_freq"}
# Keys that take true or false (gSDE: exploration noise that is a function of the state, held for
# sde_sample_freq steps, so that it is correlated in time).
_BOOLEAN = {"use_sde"}
_SAC = {"learning_rate", "buffer_size", "batch_size", "learning_starts", "gamma", "tau", "net_arch", "train_freq",
        "gradient_steps", "ent_coef", "target_entropy", "use_sde", "sde_sample_freq", "log_std_init"}


@dataclass
class TrainConfig:
    source: str
    algorithm: str
    timesteps: int
    seed: int
    torch_threads: int
    num_envs: int
    env_threads: int
    env: dict[str, Any]
    """The env's keyword arguments: the variant's, with the config's [env] over them."""
    normalize: dict[str, Any]
    hyper: dict[str, Any]
    checkpoint_every: int
    eval_every: int
    eval_paths: list[str] = field(default_factory=list)
    variant: str | None = None
    """A registered variant's id (configs/env/variants.toml, without the deepsea_gym/ namespace), or None."""
    imitation: dict[str, Any] | None = None
    """``[imitation]``: a warm start from the baseline before PPO (deepsea_training.imitate), or None."""


def _unknown(problems: list[str], table: dict, allowed: set[str], where: str) -> None:
    for key in table:
        if key not in allowed:
            problems.append(f"{where}{key}: not a key here; known: {', '.join(sorted(allowed))}")


def _is_whole_from(v: Any, lo: int) -> bool:
    """The rule of every whole-number setting: an int (not a bool) of at least ``lo``."""
    return not isinstance(v, bool) and isinstance(v, int) and v >= lo


def _int(problems: list[str], table: dict, key: str, where: str, lo: int) -> int:
    v = table.get(key)
    if not _is_whole_from(v, lo):
        problems.append(f"{where}{key} = {v!r}: must be an integer >= {lo}")
        return lo
    return v


def locate(spec: str | Path, config_dir: str | Path | None = None) -> Path:
    """A training config by name (``ppo``: ``train/ppo.toml`` where the configs are, an installed package's
    own by default, as for systems and paths) or by file."""
    source = Path(spec)
    if source.suffix != ".toml" and len(source.parts) == 1:
        from deepsea_gym import default_config_dir

        return Path(config_dir if config_dir is not None else default_config_dir()) / "train" / f"{source}.toml"
    return source.expanduser().absolute()


def load(path: str | Path, timesteps: int | None = None, seed: int | None = None, env_threads: int | None = None):
    path = Path(path)
    raw = load_toml(path, "training config")
    if seed is not None:
        # --seed: the config's seed replaced, checked by the same rule.
        raw["seed"] = seed
    problems: list[str] = []
    if env_threads is not None:
        # --env-threads (how `deepsea benchmark` shares the cores among its runs): the key's rule, the flag named.
        if raw.get("algorithm") == RLLIB_ALGORITHM:
            problems.append(f"--env-threads {env_threads}: only for SB3 configs (this is rllib_ppo's, whose "
                            "runners step their envs on one thread each)")
        elif not _is_whole_from(env_threads, 1):
            problems.append(f"--env-threads {env_threads}: must be an integer >= 1")
        else:
            raw["env_threads"] = env_threads
    env = dict(raw.get("env", {}))
    _unknown(problems, env, _ENV, "env.")
    variant = raw.get("variant")
    if variant is not None:
        from deepsea_gym import variants

        known = variants()
        if variant not in known:
            problems.append(
                f"variant = {variant!r}: must be one of {', '.join(known) or '(no configs/env/variants.toml found)'}"
            )
        else:
            # The config's [env] keys replace the variant's (a table as a whole); the variant's step cap is the
            # env's own in training (no TimeLimit wraps the native vector env).
            cap = known[variant].get("max_episode_steps")
            env = {**known[variant]["kwargs"], **({"max_episode_steps": cap} if cap else {}), **env}
    if raw.get("algorithm") == RLLIB_ALGORITHM:
        # RLlib's own table of keys and checks (deepsea_training.rllib), Ray imported only to run it.
        from . import rllib

        return rllib.load(raw, str(path), timesteps, env, problems)
    _unknown(problems, raw, _TOP, "")
    algorithm = raw.get("algorithm")
    if algorithm not in ALGORITHMS:
        problems.append(f"algorithm = {algorithm!r}: must be one of {', '.join(ALGORITHMS + (RLLIB_ALGORITHM,))}")
        algorithm = "ppo"
    normalize = dict(raw.get("normalize", {}))
    _unknown(problems, normalize, _NORMALIZE, "normalize.")
    hyper = dict(raw.get(algorithm, {}))
    _unknown(problems, hyper, _PPO if algorithm == "ppo" else _SAC, f"{algorithm}.")
    for name in ("ppo", "sac"):
        if name in raw:
            _unknown(problems, raw[name], _PPO if name == "ppo" else _SAC, f"{name}.")
    for key, value in hyper.items():
        if key in _BOOLEAN:
            if not isinstance(value, bool):
                problems.append(f"{algorithm}.{key} = {value!r}: must be true or false")
        elif key == "ent_coef" and isinstance(value, str):
            # SAC's temperature: a number, "auto" (learnt, from 1) or "auto_<start>" (learnt, from start).
            if not re.fullmatch(r"auto(_[0-9]*\.?[0-9]+([eE]-?[0-9]+)?)?", value) or algorithm != "sac":
                problems.append(f"{algorithm}.ent_coef = {value!r}: must be a number"
                                + (', "auto" or "auto_<start>" (such as "auto_0.1")' if algorithm == "sac" else ""))
        elif key == "net_arch":
            if not (isinstance(value, list) and value and all(isinstance(x, int) and x > 0 for x in value)):
                problems.append(f"{algorithm}.net_arch = {value!r}: must be a list of layer sizes > 0")
        elif isinstance(value, bool) or not isinstance(value, (int, float)):
            problems.append(f"{algorithm}.{key} = {value!r}: must be a number")
        elif key in ("learning_rate", "gamma", "gae_lambda", "clip_range", "tau") and not 0 < value <= 1:
            problems.append(f"{algorithm}.{key} = {value!r}: must be in (0, 1]")
    steps = timesteps if timesteps is not None else raw.get("timesteps")
    if isinstance(steps, bool) or not isinstance(steps, int) or steps < 1:
        problems.append(f"timesteps = {steps!r}: must be an integer >= 1")
        steps = 1
    checkpoints = raw.get("checkpoints", {})
    evaluation = raw.get("evaluation", {})
    _unknown(problems, checkpoints, {"every_steps"}, "checkpoints.")
    _unknown(problems, evaluation, {"every_steps", "paths"}, "evaluation.")
    eval_paths = evaluation.get("paths", ["mode_I", "mode_II"])
    if not (isinstance(eval_paths, list) and eval_paths and all(isinstance(p, str) for p in eval_paths)):
        problems.append(f"evaluation.paths = {eval_paths!r}: must be a list of path names")
        eval_paths = ["mode_I"]
    imitation = None
    if "imitation" in raw:
        from . import imitate

        table = raw["imitation"]
        if not isinstance(table, dict):
            problems.append(f"imitation = {table!r}: must be a table")
            table = {}
        imitation = imitate.check(table, problems)
        if algorithm != "ppo":
            problems.append(f"imitation: only for ppo configs (this is {algorithm}): it fits PPO's policy and value")
        # The env's own default when neither the variant nor [env] sets it (one owner: its signature).
        mode = env.get("action_mode", inspect.signature(DeepSeaMiningEnv.__init__).parameters["action_mode"].default)
        with_one = _core.VecEnvCore.baseline_action_modes()
        if mode not in with_one:
            problems.append(f"imitation: env action_mode {mode!r} has no action equal to the baseline's; must be "
                            f"{', '.join(with_one)}")
        if "log_std_init" in raw.get("ppo", {}):
            problems.append("imitation.log_std and ppo.log_std_init: give one (the warm start sets the spread)")
    config = TrainConfig(
        source=str(path), algorithm=algorithm, timesteps=steps,
        seed=_int(problems, raw, "seed", "", 0), torch_threads=_int(problems, raw, "torch_threads", "", 1),
        num_envs=_int(problems, raw, "num_envs", "", 1), env_threads=_int(problems, raw, "env_threads", "", 1),
        env=env, normalize=normalize, hyper=hyper,
        checkpoint_every=_int(problems, checkpoints, "every_steps", "checkpoints.", 1),
        eval_every=_int(problems, evaluation, "every_steps", "evaluation.", 1), eval_paths=eval_paths,
        variant=variant, imitation=imitation,
    )
    if problems:
        raise ConfigError(f"{path}: " + "; ".join(problems))
    return config
