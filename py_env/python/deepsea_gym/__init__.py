"""deepsea-gym: a simulator of a deep-ocean nodule-mining system (ship, lift pipe, buffer, hose, tracked miner) and
its Gymnasium environment; the Python front of the Rust core ``deepsea_core``.

``simulate`` runs a scenario (a TOML file or a dict of the same table) and returns its sampled time series,
``simulate_to`` writes it to a folder as it runs;
``evaluate`` drives the coupled system along a mining path and returns its summary (and time series);
``load_system`` returns a resolved, validated system configuration. Bad input raises ``ConfigError`` (a
``ValueError``); a run that blows up raises ``SimulationError`` (a ``RuntimeError``).
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any, Union

import numpy as np

from . import _core
from ._core import ConfigError, SimulationError
from .names import RenamedKeys


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("deepsea-gym")
    except PackageNotFoundError:  # imported from a source tree that was never installed
        return "0+unknown"


__version__ = _version()


def _config_error_records(self: ConfigError) -> list[dict[str, Any]]:
    """Every problem as a record: ``key``, ``value``, ``allowed``, ``source``, ``message`` (the core's
    errors carry one per problem; one raised by the Python layer carries one with only ``message``)."""
    problems = getattr(self, "problems", None)
    if problems is None:
        return [{"key": None, "value": None, "allowed": None, "source": None, "message": str(self)}]
    return [dict(p) for p in problems]


# The exception type is the core's (create_exception, so `except ConfigError` catches every source);
# its reader of the records lives here, in Python, beside the package's other helpers.
ConfigError.errors = _config_error_records

__all__ = [
    "ConfigError",
    "DeepSeaMiningEnv",
    "DeepSeaMiningVecEnv",
    "DeepSeaMiningVectorEnv",
    "SimulationError",
    "SimulationResult",
    "default_config_dir",
    "evaluate",
    "load_system",
    "load_toml",
    "simulate",
    "simulate_to",
    "trained_controller_evaluator",
    "variants",
]

PathLike = Union[str, os.PathLike]


def default_config_dir(scenario: PathLike | None = None) -> Path:
    """The ``configs/`` folder used where none is given, as the core looks it up (one order everywhere):
    ``$DEEPSEA_CONFIG_DIR``; else from the ``scenario`` file's folder upward, then from the working
    directory upward, an ancestor named ``configs`` or a ``configs/`` beside an ancestor, holding
    ``system/`` (a checkout's own); else the defaults packaged in the extension (written out once to
    ``~/.cache/deepsea-gym/``). ``./configs`` when even those cannot be written (the errors then name it)."""
    start = None if scenario is None else Path(os.fspath(scenario)).resolve().parent
    found = _core.find_configs(None, None if start is None else os.fspath(start))
    return Path(found) if found is not None else Path.cwd() / "configs"


def load_toml(path: PathLike, what: str) -> dict[str, Any]:
    """The table in the TOML file ``path`` (a ``what``, e.g. "training config", named in the errors): the
    one Python reader of TOML files; a missing file or bad TOML raises ConfigError naming the file."""
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10: tomli, the same reader (tomllib is tomli, taken into 3.11)
        import tomli as tomllib

    path = Path(os.fspath(path))
    try:
        return tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such {what}") from None
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{path}: not valid TOML: {e}") from None


class SimulationResult(RenamedKeys):
    """Column name -> 1-D array of samples, in ``columns`` order; with ``record_elements`` also
    ``element_<key>`` -> array of shape (samples, 2 tracks [left, right], elements per track).

    ``config`` is the resolved configuration ({"scenario": ..., "system": ..., "dt_s": ...}); ``columns``
    the ordered names of the time-series columns.
    """

    config: dict[str, Any]
    columns: list[str]
    # An evaluation's fixed scenery for frames and replays (the core's run::evaluate::scene); None otherwise.
    scene: dict[str, Any] | None

    def __init__(self, columns: Sequence[str], data: np.ndarray, config: dict[str, Any],
                 elements: Mapping[str, np.ndarray] | None = None) -> None:
        super().__init__()
        data = np.asarray(data, dtype=np.float64).reshape(-1, len(columns))
        self.columns = list(columns)
        self.config = config
        self.scene = None
        for i, name in enumerate(self.columns):
            self[name] = np.ascontiguousarray(data[:, i])
        for key, values in (elements or {}).items():
            # Miner element loads come as element_<key>; the pipeline's shape keeps its own name.
            name = key if key.startswith("pipe_") else f"element_{key}"
            self[name] = np.asarray(values, dtype=np.float64)

    @property
    def samples(self) -> int:
        """Number of samples (rows)."""
        return len(self[self.columns[0]]) if self.columns else 0

    def table(self) -> np.ndarray:
        """The time series as one (samples, columns) array."""
        return np.column_stack([self[name] for name in self.columns])


def _plain(value: Any, key: str, what: str) -> Any:
    """``value`` as plain JSON data, refusing what JSON cannot carry (NaN, inf, other objects) with a
    ConfigError that names the dotted ``key``."""
    if isinstance(value, Mapping):
        out = {}
        for k, v in value.items():
            if not isinstance(k, str):
                raise ConfigError(f"{what}: key {k!r} under '{key or '<top>'}' is not a string")
            out[k] = _plain(v, f"{key}.{k}" if key else k, what)
        return out
    if isinstance(value, (str, bool)) or value is None:
        return value
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        return [_plain(v, f"{key}[{i}]", what) for i, v in enumerate(value)]
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, int):
        return value
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ConfigError(f"{what}: '{key}' = {value!r}: must be a finite number")
        return value
    raise ConfigError(f"{what}: '{key}' = {value!r}: a {type(value).__name__} is not allowed "
                      "(use numbers, strings, booleans, lists and tables)")


def _plain_if_dict(value: Any, what: str) -> Any:
    """A dict argument as plain Python data (numpy values and paths converted, what cannot cross refused
    naming its key); anything else goes to the bindings as it is, which refuse it by name."""
    return _plain(value, "", what) if isinstance(value, Mapping) else value


def to_json(table: Mapping[str, Any], what: str) -> str:
    return json.dumps(_plain(table, "", what), allow_nan=False)


def _scenario_source(scenario: PathLike | Mapping[str, Any], config_dir: PathLike | None) -> tuple[str, dict[str, Any]]:
    """The core's arguments for a scenario: a TOML file path, or a dict sent as JSON (its relative paths
    resolving from the working directory)."""
    if isinstance(scenario, Mapping):
        return to_json(scenario, "scenario"), {
            "is_json": True, "base_dir": os.getcwd(),
            "config_dir": os.fspath(config_dir if config_dir is not None else default_config_dir())}
    path = Path(os.fspath(scenario))
    if not path.is_file():
        raise ConfigError(f"scenario file '{path}' does not exist")
    return os.fspath(path), {
        "config_dir": os.fspath(config_dir if config_dir is not None else default_config_dir(path))
    }


def simulate(scenario: PathLike | Mapping[str, Any], *, config_dir: PathLike | None = None,
             record_elements: bool = False,
             progress: Callable[[float, float], Any] | None = None) -> SimulationResult:
    """Run a scenario: a TOML file path, or a dict of the same table (relative paths in it resolve from
    the working directory). ``config_dir`` is the ``configs/`` folder holding ``system/<name>.toml``; by
    default ``default_config_dir(scenario)``. ``progress`` is called at every sample with (time_s,
    duration_s); an exception it raises (a KeyboardInterrupt) stops the run. Every sample is held in
    memory (at most 2 GiB of them, else a ConfigError naming ``duration_s`` and ``sample_interval_s``);
    :func:`simulate_to` writes a run of any length to disk instead."""
    source, arguments = _scenario_source(scenario, config_dir)
    raw = _core.run_scenario(source, record_elements=record_elements, progress=progress, **arguments)
    return SimulationResult(raw["columns"], raw["data"], json.loads(raw["resolved"]), raw["elements"])


def simulate_to(scenario: PathLike | Mapping[str, Any], out: PathLike, *, config_dir: PathLike | None = None,
                progress: Callable[[float, float], Any] | None = None, plot_rows: int | None = None):
    """Run a scenario (as :func:`simulate`) straight into the folder ``out``: ``timeseries.csv`` is
    written as the samples come, in chunks, and ``summary.json`` (min, mean and max of every column) at
    the end, so a run of any length takes bounded memory; before it starts, its estimated CSV size is
    checked against the disk's free space (a ConfigError naming ``duration_s`` and
    ``sample_interval_s``). Both files appear whole when the run ends, or not at all. Returns a
    :class:`deepsea_gym.outputs.StreamedRun`: the column statistics, the last sample and a thinned copy of the time
    series (every 2**k-th sample and the last, at most ``plot_rows``) for figures."""
    from .outputs import PLOT_ROWS, ScenarioWriter, check_out_folder, write_summary_json

    out = check_out_folder(out)
    source, arguments = _scenario_source(scenario, config_dir)
    with ScenarioWriter(out, PLOT_ROWS if plot_rows is None else plot_rows) as writer:
        raw = _core.stream_scenario(source, writer, progress=progress, **arguments)
    run = writer.result(json.loads(raw["resolved"]))
    write_summary_json(run, scenario if not isinstance(scenario, Mapping) else "<scenario>", out / "summary.json")
    return run


def load_system(system: str = "paper", *, overrides: Mapping[str, Any] | None = None,
                config_dir: PathLike | None = None) -> dict[str, Any]:
    """The resolved, validated system configuration ``system`` (looked up as
    ``<config_dir>/system/<system>.toml``), with ``overrides`` of dotted keys applied."""
    return _core.load_system(system, overrides=_plain_if_dict(overrides, "overrides"),
                             config_dir=os.fspath(config_dir if config_dir is not None else default_config_dir()))


CONTROLLERS_GROUP = "deepsea.controllers"
# How every message says to get the training package (its commands, trained controllers).
INSTALL_TRAINING = "pip install deepsea-training (from the source: pip install ./training)"


def trained_controller_evaluator(controller: str) -> Callable[..., dict[str, Any]]:
    """The function that evaluates a controller other than the baseline (``pretrained``, an SB3 model):
    the one entry point of the ``deepsea.controllers`` group, declared by the training package
    (training/pyproject.toml). Found by its group, so this package depends on no training code and runs
    without it; the training package depends on this one, never the reverse. It is called as
    ``f(controller, mode, out, *, seed, plot, config_dir)`` and returns the summary."""
    from importlib.metadata import entry_points

    found = sorted(entry_points(group=CONTROLLERS_GROUP), key=lambda e: e.name)
    if not found:
        raise ConfigError(f"controller = {controller!r}: trained controllers need the training package: "
                          f"{INSTALL_TRAINING}")
    if len(found) > 1:
        raise ConfigError(f"controller = {controller!r}: several packages evaluate trained controllers "
                          f"({', '.join(f'{e.name} = {e.value}' for e in found)}); install one")
    return found[0].load()


def evaluate(mode: str = "I", *, controller: str = "baseline", seed: int = 0, system: str = "paper",
             overrides: Mapping[str, Any] | None = None, config_dir: PathLike | None = None,
             sample_interval_s: float = 1.0, out: PathLike | None = None, plot: bool = True,
             progress: Callable[[float, float, float], Any] | None = None, frame_interval_s: float = 5.0,
             video: PathLike | None = None, html: bool = False) -> dict[str, Any]:
    """Drive the coupled system along a path until it is done, a limit is broken or the time cap passes.

    ``mode`` is ``"I"``, ``"II"``, ``"random"`` (the lane generator's pattern for ``seed``) or a path file;
    ``controller`` the baseline, or ``"pretrained"`` / ``"pretrained-direct"`` / an SB3 model, evaluated by the
    training package
    (see :func:`trained_controller_evaluator`), whose time series has one row per env step.
    Returns the summary dict (``path_completed``, ``cross_track_rms_m``, ``lift_deflection_max_deg``,
    hose-force extremes, ``limit_violations``, ``paper_comparison``, ...) with the time series under
    ``"result"`` (a :class:`SimulationResult`). With ``out``, writes ``timeseries.csv``, ``summary.json``
    and (``plot``) the figures there, and ``replay.npz``: the system every ``frame_interval_s`` for
    ``deepsea view`` (:mod:`deepsea_gym.replay`). ``video`` (a .mp4 file) records those frames; ``html``
    writes ``replay.html`` into ``out``, the 3D replay page. ``progress`` (baseline only) is called at
    every sample with (time_s, path_s_m, path_length_m); an exception it raises (a KeyboardInterrupt)
    stops the run.
    """
    from .replay import check_frame_interval, check_video_file, check_views_installed

    # Arguments checked before a run that may take minutes.
    from .outputs import check_out_folder

    if out is not None:
        check_out_folder(out, "out")
    check_frame_interval(frame_interval_s)
    if video is not None:
        check_video_file(Path(os.fspath(video)), "video")
    if html and out is None:
        raise ConfigError("html = True: the page is written into out; give out")
    check_views_installed(video is not None, html)
    if controller != "baseline":
        # A trained controller acts on the system it was trained on; nothing given here is ignored silently.
        if system != "paper":
            raise ConfigError(f"system = {system!r}: a trained controller is evaluated on the system it was "
                              "trained on (paper)")
        if overrides is not None:
            raise ConfigError("overrides: a trained controller is evaluated on the system it was trained on, "
                              "without overrides")
        return trained_controller_evaluator(controller)(controller, os.fspath(mode), out, seed=seed, plot=plot,
                                                        config_dir=config_dir, frame_interval_s=frame_interval_s,
                                                        video=video, html=html)
    raw = _core.evaluate(os.fspath(mode), seed=seed, system=system,
                         overrides=_plain_if_dict(overrides, "overrides"),
                         config_dir=os.fspath(config_dir if config_dir is not None else default_config_dir()),
                         sample_interval_s=float(sample_interval_s), progress=progress)
    result = SimulationResult(raw["columns"], raw["data"], json.loads(raw["resolved"]), raw["elements"])
    result.scene = raw["scene"]
    summary = RenamedKeys(raw["summary"])
    write_evaluation(result, summary, out, plot=plot, frame_interval_s=frame_interval_s, video=video, html=html)
    summary["result"] = result
    return summary


def write_evaluation(result: SimulationResult, summary: dict[str, Any], out: PathLike | None, *, plot: bool,
                     frame_interval_s: float, video: PathLike | None, html: bool) -> None:
    """What an evaluation leaves (the baseline's here, a trained controller's in the training package):
    with ``out``, timeseries.csv, summary.json, replay.npz, the figures (``plot``) and the replay page
    (``html``); the video wherever ``video`` says. Paths written are listed in ``summary["views"]``."""
    from .replay import Replay, write_page, write_video

    replay = None
    if out is not None or video is not None:
        replay = Replay.from_result(result, summary, result.scene, frame_interval_s)
    views: dict[str, str] = {}
    if out is not None:
        from .outputs import write_outputs

        out_dir = Path(os.fspath(out))
        write_outputs(result, summary, out_dir)
        views["replay_record"] = str(replay.save(out_dir))
        if plot:
            from .plots import evaluation_figures

            summary["figures"] = [str(p) for p in evaluation_figures(result, summary, out_dir)]
        if html:
            views["replay_page"] = str(write_page(replay, out_dir))
    if video is not None:
        views["video"] = str(write_video(replay, Path(os.fspath(video))))
    if views:
        summary["views"] = views


def variants(config_dir: PathLike | None = None) -> dict[str, dict[str, Any]]:
    """The task's registered variants (``configs/env/variants.toml``), by id without the ``deepsea_gym/``
    namespace: each a dict of ``difficulty``, ``description``, ``success``, ``max_episode_steps`` (None:
    ``configs/env/mining.toml``'s) and ``kwargs`` (DeepSeaMiningEnv's keyword arguments). Bad entries
    raise ConfigError naming the id and key."""
    text = _core.env_variants(None if config_dir is None else os.fspath(config_dir))
    return {} if text is None else {name: entry for name, entry in json.loads(text)}


def _register() -> None:
    """Registers every variant of ``configs/env/variants.toml`` as ``deepsea_gym/<id>`` with Gymnasium
    (import-time; string entry points, so nothing heavy is imported until an env is made)."""
    import gymnasium

    config_dir = os.fspath(default_config_dir())
    try:
        cap = _core.env_step_cap(config_dir)
    except Exception:  # noqa: BLE001 - a broken env config is reported when an env is made, not at import
        cap = None
    try:
        found = variants(config_dir)
    except ConfigError as e:
        # Importing must not fail on it, but an id that is missing for this reason should say why.
        import warnings

        warnings.warn(f"deepsea_gym: {e}; only deepsea_gym/DeepSeaMining-v0 is registered", stacklevel=2)
        found = {}
    # Without a variants file (an old configs/ folder of the user's), the original registration alone.
    found = found or {"DeepSeaMining-v0": {"kwargs": {}, "max_episode_steps": None}}
    for name, variant in found.items():
        env_id = f"deepsea_gym/{name}"
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(
            id=env_id,
            # The one step cap under gym.make is Gymnasium's TimeLimit: its number is the variant's, else
            # configs/env/mining.toml's (read here, no second copy); gym.make(max_episode_steps=N) replaces
            # it, and the registered entry point lifts the env's own cap (deepsea_gym.env.registered_env).
            # make_vec hands the same number to the native vector env, which truncates itself.
            entry_point="deepsea_gym.env:registered_env",
            vector_entry_point="deepsea_gym.vector:make_gymnasium_vector_env",
            max_episode_steps=variant.get("max_episode_steps") or cap,
            kwargs=dict(variant["kwargs"]),
        )


_register()


def __getattr__(name: str) -> Any:
    # The env classes import gymnasium and SB3; load them on first use.
    if name == "DeepSeaMiningEnv":
        from .env import DeepSeaMiningEnv

        return DeepSeaMiningEnv
    if name in ("DeepSeaMiningVecEnv", "DeepSeaMiningVectorEnv"):
        from . import vector

        return getattr(vector, name)
    raise AttributeError(f"module 'deepsea_gym' has no attribute {name!r}")
