"""``deepsea train``: PPO or SAC on the native vector env, with VecNormalize, checkpoints, an evaluation on
fixed paths that keeps the best model, TensorBoard logs, SB3's progress bar, and ``--resume``."""

from __future__ import annotations

import json
import shutil
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from .config import TrainConfig
from .curve import write_curve
from .run_files import CHECKPOINT, META, MODEL, NORMALIZATION, REPLAY_BUFFER, whole_model, whole_statistics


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


# What a run folder holds: files written by `deepsea train`, the ones --overwrite may remove.
RUN_FILES = (MODEL, NORMALIZATION, META, REPLAY_BUFFER, "train_config.toml", "learning_curve.csv")
RUN_FOLDERS = ("best", "checkpoints", "eval", "tb")


def check_out(out: Path, resume: bool, overwrite: bool) -> None:
    """The rule for ``--out``: a folder holding a run is continued (``--resume``) or replaced
    (``--overwrite``: the run's own files and folders only), never written over by a new run."""
    from deepsea_gym import ConfigError

    from deepsea_gym.outputs import check_out_folder

    if resume and overwrite:
        raise ConfigError("--resume and --overwrite: give one (continue the run in --out, or replace it)")
    check_out_folder(out)
    held = [n for n in RUN_FILES + RUN_FOLDERS if (out / n).exists()]
    if held and not (resume or overwrite):
        raise ConfigError(f"--out {str(out)!r}: holds a run ({', '.join(held)}); --resume continues it, "
                          "--overwrite replaces it, or give another folder")
    if overwrite:
        for n in held:
            target = out / n
            shutil.rmtree(target) if target.is_dir() else target.unlink()


def resume_source(out: Path, algorithm: str) -> tuple[Path, Path, int]:
    """What ``--resume`` starts from: the run's model.zip and vecnormalize.pkl, or its newest checkpoint
    when that is further on (a run killed before it could save), with the step count each holds.
    (`replay_buffer_beside` names the replay buffer saved with it.)"""
    from deepsea_gym import ConfigError

    candidates = []
    meta = json.loads((out / META).read_text()) if (out / META).is_file() else {}
    if (out / MODEL).is_file() and (out / NORMALIZATION).is_file():
        candidates.append(
            (int(meta.get("model_timesteps", meta.get("timesteps", 0)) or 0), out / MODEL, out / NORMALIZATION)
        )
    for ckpt in (out / "checkpoints").glob(f"{algorithm}_*_steps.zip"):
        m = CHECKPOINT.fullmatch(ckpt.stem)
        norm = ckpt.parent / f"{algorithm}_vecnormalize_{m['steps']}_steps.pkl" if m else None
        if m and norm.is_file():
            candidates.append((int(m["steps"]), ckpt, norm))
    if not candidates:
        raise ConfigError(f"--resume: {str(out)!r} holds no {MODEL} with {NORMALIZATION}, nor a checkpoint with its "
                          "statistics, to resume from")
    # SB3 writes its checkpoints in place: one a killed run was writing can be cut short. The newest whole
    # one is taken.
    for steps, model, norm in sorted(candidates, key=lambda c: c[0], reverse=True):
        if not whole_model(model):
            print(f"deepsea train: --resume: {model} is not a whole model file (cut short?), skipped", file=sys.stderr)
        elif not whole_statistics(norm):
            print(f"deepsea train: --resume: {norm} (the statistics of {model.name}) does not load (cut short?), "
                  "skipped", file=sys.stderr)
        else:
            return model, norm, steps
    raise ConfigError(f"--resume: no whole model file in {str(out)!r} to resume from")


def replay_buffer_beside(model: Path) -> Path:
    """The replay buffer saved with a model file: replay_buffer.pkl beside model.zip, or a checkpoint's
    <algorithm>_replay_buffer_<steps>_steps.pkl (SB3's CheckpointCallback's name)."""
    m = CHECKPOINT.fullmatch(model.stem)
    if model.name == MODEL or not m:
        return model.parent / REPLAY_BUFFER
    return model.parent / f"{m['algo']}_replay_buffer_{m['steps']}_steps.pkl"


class StopRequests:
    """SIGINT and SIGTERM during training ask it to stop at the next step (so the model, the normaliser
    and the step count can be saved whole); a second SIGINT stops at once (KeyboardInterrupt)."""

    def __init__(self) -> None:
        self.signal_name: str | None = None

    def __enter__(self) -> StopRequests:
        import signal

        self._previous = {}
        for sig in (signal.SIGINT, signal.SIGTERM):
            try:
                self._previous[sig] = signal.signal(sig, self._handle)
            except ValueError:  # not the main thread: signals stay as they are
                pass
        return self

    def _handle(self, signum, frame) -> None:
        import signal

        if self.signal_name is not None and signum == signal.SIGINT:
            raise KeyboardInterrupt
        self.signal_name = signal.Signals(signum).name
        print(f"deepsea train: {self.signal_name}: stopping at the next step, saving a resumable state "
              "(again to stop at once)", file=sys.stderr, flush=True)

    def __exit__(self, *exc) -> None:
        import signal

        for sig, handler in self._previous.items():
            signal.signal(sig, handler)


def save_set(model, venv, model_file: Path, normalization: Path, replay_buffer: Path | None) -> None:
    """A model with its statistics (and an off-policy model's replay buffer): all written to temporary
    names, the model checked to load, then all renamed into place, or none."""
    from deepsea_gym.outputs import replacing_all

    targets = [normalization, model_file] + ([replay_buffer] if replay_buffer is not None else [])
    with replacing_all(targets) as tmp:
        venv.save(str(tmp[0]))
        model.save(str(tmp[1]))
        if replay_buffer is not None:
            model.save_replay_buffer(str(tmp[2]))
        if not whole_model(tmp[1]):
            raise OSError(f"{model_file}: the model written does not read back whole")


def _save_model(model, venv, out: Path) -> None:
    """model.zip, vecnormalize.pkl (and replay_buffer.pkl) as one set; on a failure, an OSError that names
    the newest whole checkpoint, which --resume takes."""
    try:
        save_set(model, venv, out / MODEL, out / NORMALIZATION,
                 out / REPLAY_BUFFER if hasattr(model, "replay_buffer") else None)
    except OSError as e:
        from deepsea_gym import ConfigError

        try:
            _, _, steps = resume_source(out, type(model).__name__.lower())
            kept = f"the newest whole checkpoint, at {steps} steps, is in {out / 'checkpoints'} (--resume continues it)"
        except ConfigError:  # resume_source's "nothing to resume from"
            kept = "no whole checkpoint is left"
        raise OSError(e.errno, f"deepsea train: cannot save the model into {out}: {e.strerror or e}; {kept}") from e


def init_model(cfg: TrainConfig, raw, spec: str, tensorboard_log: str):
    """``--init``: the model ``spec`` names (as ``--controller`` does) with its observation statistics over
    ``raw``, to train on with ``cfg``'s hyperparameters (its network stays the model's)."""
    from deepsea_gym import ConfigError
    from stable_baselines3.common.vec_env import VecNormalize

    from .evaluate import locate_model

    model_file, norm_file, meta_file = locate_model(spec)
    source = json.loads(meta_file.read_text()) if meta_file else {}
    problems = []
    if source.get("algorithm", cfg.algorithm) != cfg.algorithm:
        problems.append(f"it was trained by {source['algorithm']}, the config is {cfg.algorithm}")
    mode = cfg.env.get("action_mode")
    if source.get("env", {}).get("action_mode", mode) != mode:
        problems.append(f"its action_mode is {source['env']['action_mode']!r}, the config's {mode!r}")
    if problems:
        raise ConfigError(f"--init {spec}: " + "; ".join(problems))
    venv = VecNormalize.load(str(norm_file), raw)
    venv.training = True
    venv.norm_reward = cfg.normalize.get("rewards", True)
    # The config's hyperparameters replace the saved ones (SB3 rebuilds its schedules from them on load).
    hyper = {k: v for k, v in cfg.hyper.items() if k not in ("net_arch", "log_std_init")}
    model = algorithm_class(cfg.algorithm).load(str(model_file), env=venv, device="cpu", custom_objects=hyper,
                                                tensorboard_log=tensorboard_log, seed=cfg.seed)
    model.num_timesteps = 0
    return venv, model, str(model_file)


def train(cfg: TrainConfig, out: Path, resume: bool = False, progress_bar: bool = True,
          overwrite: bool = False, init: str | None = None) -> dict[str, Any]:
    """Trains per ``cfg`` into ``out``, holding the folder's lock (one writer per run folder): see
    :func:`_train`."""
    from deepsea_gym.outputs import RunLock

    with RunLock(out, "deepsea train"):
        return _train(cfg, out, resume, progress_bar, overwrite, init)


def _train(cfg: TrainConfig, out: Path, resume: bool, progress_bar: bool, overwrite: bool,
           init: str | None) -> dict[str, Any]:
    """Trains per ``cfg`` into ``out`` (model.zip, vecnormalize.pkl, best/, checkpoints/, tb/, meta.json,
    learning_curve.csv); returns the meta data (``interrupted``: the signal that stopped it, or None).

    ``resume`` continues the run in ``out``: an unfinished one (stopped by a signal, or killed: then from
    its newest checkpoint) up to the step count it was started for, a finished one for ``cfg.timesteps``
    more."""
    # The folder's rule first: a refusal answers in a second, before torch and SB3 are imported.
    check_out(out, resume, overwrite)
    if init is not None and resume:
        from deepsea_gym import ConfigError

        raise ConfigError("--init and --resume: give one (a resumed run continues its own model)")
    import torch
    from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback, EvalCallback
    from stable_baselines3.common.vec_env import VecNormalize

    from deepsea_gym.outputs import replacing, write_json
    from deepsea_gym.vector import DeepSeaMiningVecEnv

    torch.set_num_threads(cfg.torch_threads)
    raw = DeepSeaMiningVecEnv(cfg.num_envs, seed=cfg.seed, threads=cfg.env_threads, **env_kwargs(cfg))
    algorithm = algorithm_class(cfg.algorithm)
    previous = json.loads((out / META).read_text()) if resume and (out / META).is_file() else {}
    if resume:
        model_file, norm_file, _ = resume_source(out, cfg.algorithm)
        venv = VecNormalize.load(str(norm_file), raw)
        venv.training = True
        model = algorithm.load(str(model_file), env=venv, device="cpu", tensorboard_log=str(out / "tb"))
        if hasattr(model, "replay_buffer"):
            buffer = replay_buffer_beside(model_file)
            if buffer.is_file():
                model.load_replay_buffer(str(buffer))
            else:
                print(f"deepsea train: --resume: no replay buffer beside {model_file} ({buffer.name}): {cfg.algorithm} "
                      "continues with an empty one, so the run is not the one it would have been", file=sys.stderr)
    elif init is not None:
        venv, model, initialised_from = init_model(cfg, raw, init, tensorboard_log=str(out / "tb"))
    else:
        venv, model = new_model(cfg, raw, tensorboard_log=str(out / "tb"))
    imitation = None
    if cfg.imitation is not None and init is not None:
        print(f"deepsea train: --init {init}: the config's [imitation] is skipped (the model given is the start)",
              file=sys.stderr)
    if cfg.imitation is not None and not resume and init is None:
        from .imitate import imitate

        imitation = imitate(model, venv, cfg.imitation, seed=cfg.seed, log=lambda line: print(line, flush=True))
        # The warm start before any reinforcement learning, as a checkpoint at step 0: evaluable as a controller.
        (out / "checkpoints").mkdir(parents=True, exist_ok=True)
        save_set(model, venv, out / "checkpoints" / f"{cfg.algorithm}_0_steps.zip",
                 out / "checkpoints" / f"{cfg.algorithm}_vecnormalize_0_steps.pkl", None)
    start_steps = int(model.num_timesteps)
    if resume and previous.get("finished") is False and previous.get("target_timesteps"):
        target = int(previous["target_timesteps"])
    else:
        target = start_steps + cfg.timesteps

    class SaveNormalization(BaseCallback):
        """Saves the training env's VecNormalize statistics beside each new best model."""

        def _on_step(self) -> bool:
            with replacing(out / "best" / NORMALIZATION) as tmp:
                venv.save(str(tmp))
            return True

    class VerifiedCheckpoints(CheckpointCallback):
        """SB3's checkpoints written as a set that counts only once the model reads back whole (statistics
        and replay buffer first, the model last), an off-policy run's replay buffer kept at the newest one
        only (a full buffer is up to 200 MB). A checkpoint it cannot write stops the run, which says why."""

        failure: OSError | None = None

        def _on_step(self) -> bool:
            if self.n_calls % self.save_freq:
                return True
            off_policy = hasattr(self.model, "replay_buffer")
            replay = Path(self._checkpoint_path("replay_buffer_", extension="pkl")) if off_policy else None
            try:
                save_set(self.model, venv, Path(self._checkpoint_path(extension="zip")),
                         Path(self._checkpoint_path("vecnormalize_", extension="pkl")), replay)
            except OSError as e:
                self.failure = e
                return False
            for old in Path(self.save_path).glob(f"{self.name_prefix}_replay_buffer_*_steps.pkl"):
                if old != replay:
                    old.unlink()
            return True

    stop = StopRequests()

    class StopOnSignal(BaseCallback):
        def _on_step(self) -> bool:
            return stop.signal_name is None

    eval_env = _eval_env(cfg)
    per_env = lambda steps: max(steps // cfg.num_envs, 1)  # noqa: E731 - SB3 counts calls, not env steps
    evaluation = EvalCallback(eval_env, n_eval_episodes=len(cfg.eval_paths), eval_freq=per_env(cfg.eval_every),
                              best_model_save_path=str(out / "best"), log_path=str(out / "eval"), deterministic=True,
                              callback_on_new_best=SaveNormalization(), verbose=0)
    checkpoints = VerifiedCheckpoints(save_freq=per_env(cfg.checkpoint_every), save_path=str(out / "checkpoints"),
                                      name_prefix=cfg.algorithm)
    callbacks = [StopOnSignal(), checkpoints, evaluation]
    if resume:
        _continue_evaluations(
            evaluation, out / "eval" / "evaluations.npz", start_steps, (out / "best" / "best_model.zip").is_file()
        )
        # SB3's callbacks count their calls from this learn() call: started at the run's count, the
        # evaluations and checkpoints fall on the whole run's grid (every 100k steps, not 100k after the resume).
        for callback in callbacks:
            callback.n_calls = start_steps // cfg.num_envs
    # How the policy acts (env kwargs, algorithm) is known now: written first so that checkpoints and best
    # models of a run still going, or stopped, can be evaluated.
    with replacing(out / "train_config.toml") as tmp:
        shutil.copyfile(cfg.source, tmp)
    meta: dict[str, Any] = {
        "algorithm": cfg.algorithm,
        "timesteps": start_steps,
        "target_timesteps": target,
        "wall_s": None,
        "command": " ".join(["deepsea", "train", *sys.argv[2:]]) if len(sys.argv) > 1 else "",
        "config": cfg.source,
        "variant": cfg.variant,
        "env": env_kwargs(cfg),
        "num_envs": cfg.num_envs,
        "seed": cfg.seed,
        "torch_threads": cfg.torch_threads,
        "env_threads": cfg.env_threads,
        "learning_curve_end": [],
        "resumed": resume,
        "initialised_from": initialised_from if init is not None else previous.get("initialised_from"),
        "imitation": imitation if imitation is not None else previous.get("imitation"),
        "model_timesteps": previous.get("model_timesteps"),
        "finished": False,
        "interrupted": None,
    }
    write_json(meta, out / META)
    start = time.perf_counter()
    with stop:
        model.learn(total_timesteps=max(target - start_steps, 0), callback=callbacks, progress_bar=progress_bar,
                    reset_num_timesteps=not resume, tb_log_name=cfg.algorithm)
    # A resumed run's wall time is the whole run's: the part before each stop is kept (meta "wall_s_parts").
    parts = [*previous.get("wall_s_parts", [previous["wall_s"]] if previous.get("wall_s") else []),
             time.perf_counter() - start]
    wall_s = float(sum(parts))
    if checkpoints.failure is not None:
        # The run stopped at a checkpoint it could not write: the model in memory is saved if it can be.
        e = checkpoints.failure
        try:
            _save_model(model, venv, out)
            saved = f"the model at {model.num_timesteps} steps is saved in {out}"
        except OSError as again:
            saved = (again.strerror or str(again)).removeprefix("deepsea train: ")
        raise OSError(e.errno, f"deepsea train: stopped at {model.num_timesteps} steps: cannot write a checkpoint "
                               f"({e.strerror or e}); {saved}")
    _save_model(model, venv, out)
    curve = _learning_curve(out)
    meta.update(
        {
            "timesteps": int(model.num_timesteps),
            "model_timesteps": int(model.num_timesteps),
            "wall_s": wall_s,
            "wall_s_parts": parts,
            "learning_curve_end": curve[-3:] if curve else [],
            "finished": stop.signal_name is None,
            "interrupted": stop.signal_name,
        }
    )
    write_json(meta, out / META)
    if (out / "best" / "best_model.zip").is_file():
        write_json(meta, out / "best" / META)
    return meta


def _continue_evaluations(evaluation, history: Path, start_steps: int, has_best: bool) -> None:
    """A resumed run's EvalCallback continues its evaluations.npz (the evaluations up to the resumed step;
    SB3's callback would start it afresh) and its best model (replaced only by a better one)."""
    if not history.is_file():
        return
    data = np.load(history)
    keep = [k for k, t in enumerate(data["timesteps"]) if t <= start_steps]
    evaluation.evaluations_timesteps = [int(data["timesteps"][k]) for k in keep]
    evaluation.evaluations_results = [list(data["results"][k]) for k in keep]
    evaluation.evaluations_length = [list(data["ep_lengths"][k]) for k in keep]
    if "successes" in data.files and len(data["successes"]):
        evaluation.evaluations_successes = [list(data["successes"][k]) for k in keep]
    if has_best and keep:
        evaluation.best_mean_reward = float(max(np.mean(r) for r in evaluation.evaluations_results))


def evaluate_checkpoints(cfg: TrainConfig, out: Path, log=print) -> list[int]:
    """Evaluates the run's checkpoints at steps its eval/evaluations.npz lacks, as its EvalCallback
    evaluates (deterministic episodes on the config's paths, the observations standardised by the
    checkpoint's statistics), merges them in step order and rewrites learning_curve.csv; returns the
    steps evaluated. For a run whose evaluations were lost or never made."""
    import torch
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.vec_env import VecNormalize

    # The run's threads, as its EvalCallback evaluated with: the policy's actions depend on them in the last bits.
    torch.set_num_threads(cfg.torch_threads)
    history = out / "eval" / "evaluations.npz"
    rows: dict[int, tuple] = {}
    if history.is_file():
        data = np.load(history)
        has_successes = "successes" in data.files and len(data["successes"])
        for k, t in enumerate(data["timesteps"]):
            rows[int(t)] = (list(data["results"][k]), list(data["ep_lengths"][k]),
                            list(data["successes"][k]) if has_successes else None)
    prefix = f"{cfg.algorithm}_"
    found = {int(p.stem[len(prefix):-len("_steps")]): p for p in (out / "checkpoints").glob(f"{prefix}*_steps.zip")
             if p.stem[len(prefix):-len("_steps")].isdigit()}
    missing = sorted(t for t in found if t not in rows
                     and (out / "checkpoints" / f"{cfg.algorithm}_vecnormalize_{t}_steps.pkl").is_file())
    for t in missing:
        eval_env = _eval_env(cfg)
        stats = VecNormalize.load(
            str(out / "checkpoints" / f"{cfg.algorithm}_vecnormalize_{t}_steps.pkl"), eval_env.venv
        )
        eval_env.obs_rms = stats.obs_rms
        model = algorithm_class(cfg.algorithm).load(str(found[t]), device="cpu")
        successes: list[bool] = []

        def record(local: dict, _globals: dict, successes: list[bool] = successes) -> None:
            # What EvalCallback's success buffer records: info["is_success"] at each episode's end.
            if local["done"] and local["info"].get("is_success") is not None:
                successes.append(bool(local["info"]["is_success"]))

        returns, lengths = evaluate_policy(model, eval_env, n_eval_episodes=len(cfg.eval_paths), deterministic=True,
                                           return_episode_rewards=True, warn=False, callback=record)
        rows[t] = (list(returns), list(lengths), successes or None)
        log(f"checkpoint at {t} steps: return {np.mean(returns):.1f}"
            + (f", success {np.mean(successes):.0%}" if successes else ""))
    if missing:
        steps = sorted(rows)
        extra = {"successes": [rows[t][2] for t in steps]} if all(rows[t][2] is not None for t in steps) else {}
        from deepsea_gym.outputs import replacing

        history.parent.mkdir(parents=True, exist_ok=True)
        with replacing(history) as tmp:
            with open(tmp, "wb") as f:
                np.savez(f, timesteps=steps, results=[rows[t][0] for t in steps],
                         ep_lengths=[rows[t][1] for t in steps], **extra)
        _learning_curve(out)
    return missing


def _learning_curve(out: Path) -> list[dict[str, float]]:
    """The evaluation callback's results as rows, also written to learning_curve.csv."""
    path = out / "eval" / "evaluations.npz"
    if not path.is_file():
        return []
    data = np.load(path)
    successes = (
        data["successes"] if "successes" in data.files and data["successes"].size else [None] * len(data["timesteps"])
    )
    rows = [{"timesteps": int(t), "eval_return_mean": float(np.mean(r)), "eval_length_mean": float(np.mean(le)),
             "eval_success_rate": None if ok is None else float(np.mean(ok))}
            for t, r, le, ok in zip(data["timesteps"], data["results"], data["ep_lengths"], successes)]
    write_curve(out, rows)
    return rows
