"""Typed stubs of the pyo3 extension ``deepsea_gym._core`` (built from py_env/src by maturin)."""

import os
from collections.abc import Callable, Sequence
from typing import Any, Protocol, TypedDict

import numpy as np
import numpy.typing as npt

class ConfigProblem(TypedDict):
    """One problem of a ConfigError: the dotted key (e.g. ``sediment.n``), the value as written ("" when
    the key itself is the problem), what is allowed, the file (or ``<scenario>``), and the one-line text.
    Errors raised by the Python layer carry one record with only ``message`` set (the rest None)."""

    key: str | None
    value: str | None
    allowed: str | None
    source: str | None
    message: str

class ConfigError(ValueError):
    """Bad configuration or scenario input; the message names the file, the dotted key, the value and
    what is allowed, and ``errors()`` gives the same as records (as pydantic-core's
    ``ValidationError.errors()``)."""

    problems: list[ConfigProblem]
    def errors(self) -> list[ConfigProblem]: ...

class SimulationError(RuntimeError):
    """A run that blew up (non-finite state, diverging step)."""

class _RunOutput(TypedDict):
    columns: list[str]
    data: npt.NDArray[np.float64]
    """Shape (rows, len(columns))."""
    resolved: str
    """JSON text: {"scenario": {...}, "scenario_source": str, "system_file": str, "system": {...}, "dt_s": float}."""
    elements: dict[str, npt.NDArray[np.float64]]
    """Miner runs: empty unless record_elements; each of shape (rows, 2, elements per track), axis 1 =
    [left, right]. Pipeline runs: "pipe_shape_m" of shape (rows, bodies + 1, 3), the joint points from the
    hang-off down."""

class _BenchOutput(TypedDict):
    target: str
    sim_s_per_wall_s: float
    threads: int
    dt_s: float
    elements_per_track: int
    sim_duration_s: float
    wall_s: float
    steps: int

class _PipeBenchOutput(TypedDict):
    target: str
    explicit_baseline_sim_s_per_wall_s: float
    ratio_to_explicit_baseline: float
    components: str
    sim_s_per_wall_s: float
    threads: int
    dt_s: float
    jacobian_refresh_s: float
    lift_pipe_elements: int
    hose_elements: int
    static_solve_s: float
    sim_duration_s: float
    wall_s: float
    steps: int

class _BatchBench(TypedDict):
    n: int
    threads: int
    system_s_per_wall_s: float
    ratio_to_one_run_one_thread: float
    ratio_to_same_batch_one_thread: float
    sim_duration_s: float
    wall_s: float

class _SystemBenchOutput(TypedDict):
    target: str
    components: str
    path: str
    sim_s_per_wall_s: float
    threads: int
    pipe_dt_s: float
    miner_dt_s: float
    miner_cruise_dt_s: float
    miner_step_tolerance_m_s: float
    miner_min_dt_s: float
    miner_integrator: str
    miner_cruising_share: float
    warm_up_s: float
    repeats: int
    sim_duration_s: float
    wall_s: float
    batch: list[_BatchBench]
    batch_64_on_2_threads_over_one_thread: float
    batch_64_on_2_threads_over_batch_64_on_1_thread: float
    batch_64_on_2_threads_over_batch_64_on_1_thread_by_round: list[float]

class _StaticDrawRanges(TypedDict):
    """[min, max] of each draw."""
    surface_speed_m_s: list[float]
    bottom_speed_m_s: list[float]
    surface_direction_deg: list[float]
    turn_with_depth_deg: list[float]
    ship_to_miner_m: list[float]
    bearing_deg: list[float]
    yaw_deg: list[float]

class _StaticFailure(TypedDict):
    draw: int
    surface_speed_m_s: float
    bottom_speed_m_s: float
    surface_direction_deg: float
    turn_with_depth_deg: float
    ship_to_miner_m: float
    bearing_deg: float
    yaw_deg: float
    error: str

class _StaticBenchOutput(TypedDict):
    target: str
    draws: int
    seed: int
    ranges: _StaticDrawRanges
    converged_count: int
    converged_fraction: float
    median_solve_s: float
    p95_solve_s: float
    max_solve_s: float
    median_converged_solve_s: float
    wall_s: float
    failures: list[_StaticFailure]
    """The first 10 draws that did not start."""

def run_scenario(
    source: str,
    *,
    is_json: bool = False,
    base_dir: str | None = None,
    config_dir: str | None = None,
    record_elements: bool = False,
    progress: Callable[[float, float], object] | None = None,
) -> _RunOutput: ...

class _StreamPlan(TypedDict):
    source: str
    columns: list[str]
    samples: int
    shape_points: int
    duration_s: float
    sample_interval_s: float

class _SampleSink(Protocol):
    def begin(self, plan: _StreamPlan) -> object: ...
    def chunk(self, data: npt.NDArray[np.float64], shape_m: npt.NDArray[np.float64] | None) -> object: ...

class _StreamedRun(TypedDict):
    columns: list[str]
    rows: int
    shape_points: int
    resolved: str

def stream_scenario(
    source: str,
    sink: _SampleSink,
    *,
    is_json: bool = False,
    base_dir: str | None = None,
    config_dir: str | None = None,
    chunk_rows: int = 4096,
    progress: Callable[[float, float], object] | None = None,
) -> _StreamedRun:
    """run_scenario's run handed to ``sink`` ``chunk_rows`` samples at a time (``data`` rows x columns,
    ``shape_m`` rows x points x 3 or None); ``begin`` is told the plan before the first step. An exception
    either raises stops the run and is raised in its place."""

def load_system(
    system: str, *, overrides: dict[str, Any] | None = None, config_dir: str | None = None
) -> dict[str, Any]: ...
def ship_heave(
    times_s: Sequence[float], *, system: str = "paper", overrides: dict[str, Any] | None = None,
    config_dir: str | None = None
) -> tuple[list[float], list[float]]:
    """The ship's heave (m) and its rate (m/s) at ``times_s`` in the system's sea, as the coupled runs
    prescribe it (the regular (16) or the irregular sea of ``ship.sea``)."""
    ...
def bench_miner(
    *, sim_duration_s: float = 600.0, system: str = "paper", config_dir: str | None = None
) -> _BenchOutput: ...
def bench_pipe(
    *, sim_duration_s: float = 600.0, system: str = "paper", config_dir: str | None = None
) -> _PipeBenchOutput: ...
def bench_system(
    *,
    sim_duration_s: float = 600.0,
    batch_duration_s: float = 60.0,
    system: str = "paper",
    config_dir: str | None = None,
) -> _SystemBenchOutput: ...
def bench_static(
    *, draws: int = 1000, seed: int = 0, system: str = "paper", config_dir: str | None = None
) -> _StaticBenchOutput: ...

def validate_closed_forms(*, quick: bool = False, config_dir: str | None = None) -> str:
    """JSON text: a list of cases (case, title, rows, curves, wall_s) of the closed-form validation (level 1
    of `deepsea validate`) on the paper system; each row has case, quantity, unit, reference, ours, error,
    error_kind ("relative" or "absolute"), tolerance, passed, reference_source, note; each curve title,
    x_label, y_label, log_x and series (label, x, y, points)."""
    ...

class _EvaluateOutput(_RunOutput):
    summary: dict[str, Any]
    """The evaluation's summary (see deepsea_gym.evaluate)."""
    scene: dict[str, Any]
    """What stays fixed through the run, for frames and replays: ``path_xy_m`` (the path
    sampled), ``path_length_m``, ``seafloor_z_m``, ``buffer_index``, ``lift_deflection_limit_deg``,
    ``miner_size_m`` (length, width), ``miner_tracks_m`` (track width, spacing)."""

def evaluate(
    path: str,
    *,
    seed: int = 0,
    system: str | None = None,
    overrides: dict[str, Any] | None = None,
    config_dir: str | None = None,
    sample_interval_s: float = 1.0,
    progress: Callable[[float, float, float], object] | None = None,
) -> _EvaluateOutput: ...

class _Progress(TypedDict):
    """Where episodes stand, one entry per env (`VecEnvCore.progress`: one env)."""
    time_s: npt.NDArray[np.float64]
    path_s_m: npt.NDArray[np.float64]
    path_length_m: npt.NDArray[np.float64]
    path: list[str]
    """The path's name."""
    cross_track_m: npt.NDArray[np.float64]
    lift_deflection_deg: npt.NDArray[np.float64]
    status: list[str]
    hose_force_body_n: npt.NDArray[np.float64]
    """Shape (envs, 3): the hose force on the miner in its body frame (long, lat, vert)."""
    path_seed: list[int | None]
    """The seed of a drawn path; None for a fixed one."""
    reset_redraws: npt.NDArray[np.int64]
    """Randomised starts drawn again at this episode's reset (their static shape was not found)."""
    reset_redraw_reason: list[str]
    """The last failed draw's reason ("" when none failed; after 8 the episode starts unrandomised)."""

class _StepRecord(_Progress):
    """One step of every env, as arrays over the envs (the progress keys describe each episode at the end
    of the step, before any autoreset)."""
    obs: npt.NDArray[np.float32]
    """Shape (num_envs, observations): after a same-step autoreset, the next episode's first."""
    reset_step: npt.NDArray[np.bool_]
    """Next-step autoreset: the envs this step reset instead of stepping (their action unused, reward 0)."""
    rewards: npt.NDArray[np.float64]
    terminated: npt.NDArray[np.bool_]
    truncated: npt.NDArray[np.bool_]
    is_success: npt.NDArray[np.bool_]
    reward_terms: npt.NDArray[np.float64]
    """Shape (num_envs, len(reward_terms())): every weighted term."""
    cost: npt.NDArray[np.float64]
    """The constraint cost: how many constraints the step's end state breaks (0 when all hold)."""
    cost_terms: npt.NDArray[np.float64]
    """Shape (num_envs, len(cost_terms())): each constraint's indicator, 1 broken or 0."""
    actions_clipped: npt.NDArray[np.uint32]
    command_limited: npt.NDArray[np.bool_]
    """The ship's speed or (residual actions) a track's was held to its limit."""
    ended: npt.NDArray[np.bool_]
    """The envs whose episode ended this step; the entries below are theirs (zeros elsewhere)."""
    final_observation: npt.NDArray[np.float32]
    episode_return: npt.NDArray[np.float64]
    episode_length: npt.NDArray[np.uint32]
    limit_violations: list[list[str]]
    simulation_failed: list[str | None]

class _RenderData(TypedDict):
    path_xy_m: npt.NDArray[np.float64]
    """Shape (201, 2): the path, sampled."""
    miner_m: list[float]
    miner_yaw_rad: float
    buffer_m: list[float]
    ship_m: list[float]
    pipe_m: npt.NDArray[np.float64]
    """Shape (bodies + 1, 3): the pipe's joint points from the hang-off down."""
    seafloor_z_m: float
    time_s: float
    path_s_m: float
    cross_track_m: float
    lift_deflection_deg: float
    path_length_m: float
    buffer_index: int
    """Row of ``pipe_m`` where the buffer's top is (the lift pipe above, the hose below its bottom)."""
    modules_m: list[list[float]]
    """The buoyancy modules' positions, m."""
    hose_force_body_n: list[float]
    """The hose's pull on the miner in its body frame (longitudinal, lateral, vertical), N."""
    hose_band_n: dict[str, list[float]]
    """The reward's band of each component (``long_n``, ``lat_n``, ``vert_n``), N."""
    lift_deflection_limit_deg: float
    command_m_s: list[float]
    """The last step's command: left and right track, m/s; ship vx, vy, m/s."""
    miner_size_m: list[float]
    """Length and width of the miner's body, m."""
    miner_tracks_m: list[float]
    """Track width and track centre-line spacing, m."""

class _EnvArgument(TypedDict):
    name: str
    python_type: str
    """The annotation the Python fronts' signatures write."""
    default: str | bool | int | None
    fronts: list[str]
    """"env", "vec_env", "vector_env": the fronts that take it."""
    core: bool
    """The core takes it (render_mode is the Python fronts' own)."""
    meaning: str

class VecEnvCore:
    """N environments of DeepSeaMining-v0 stepped together in Rust (the GIL released while they run).
    Every argument is checked by the core (deepsea_core::io::env); a bad one raises ConfigError naming it."""

    def __init__(
        self,
        *,
        num_envs: int | None = None,
        path: str | os.PathLike[str] | None = None,
        system: str | os.PathLike[str] | None = None,
        overrides: dict[str, Any] | None = None,
        config_dir: str | None = None,
        env_config: str | None = None,
        reward: dict[str, Any] | None = None,
        randomize: bool | dict[str, Any] | None = None,
        control_dt_s: float | None = None,
        max_episode_steps: int | None = None,
        threads: int | None = None,
        autoreset_mode: str | None = None,
        action_mode: str | None = None,
        residual: dict[str, Any] | None = None,
        hose_band: dict[str, Any] | None = None,
        cost: dict[str, Any] | None = None,
        termination: dict[str, Any] | None = None,
        task: dict[str, Any] | None = None,
        seed: int | None = None,
    ) -> None:
        """Every argument not given (or None) takes the default ENV_ARGUMENTS declares."""
    @staticmethod
    def env_arguments() -> list[_EnvArgument]:
        """Every keyword argument of the env and the vector envs, declared once in the core."""
    @property
    def threads(self) -> int: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def control_dt_s(self) -> float: ...
    @property
    def max_episode_steps(self) -> int: ...
    @property
    def action_scale(self) -> tuple[float, float]: ...
    @staticmethod
    def observation_names() -> list[str]: ...
    @property
    def observation_len(self) -> int: ...
    @staticmethod
    def observation_bound() -> float: ...
    @staticmethod
    def reward_terms() -> list[str]: ...
    @staticmethod
    def penalty_terms() -> list[str]: ...
    @staticmethod
    def cost_terms() -> list[str]: ...
    def env_config(self) -> dict[str, Any]:
        """The resolved env config (control_dt_s, max_episode_steps, reward, hose_band, randomize,
        residual, cost, termination, task), the keys of configs/env/mining.toml."""
    def system_config(self) -> dict[str, Any]:
        """The resolved system config the envs run (the sections of configs/system/paper.toml), overrides
        applied."""
    def reset(self, seeds: list[int] | None = None) -> npt.NDArray[np.float32]:
        """Shape (num_envs, observations)."""
    def reset_one(self, index: int, seed: int | None = None) -> npt.NDArray[np.float32]: ...
    def step(self, actions: npt.NDArray[np.float32]) -> _StepRecord:
        """``actions`` of shape (num_envs, 4)."""
    @staticmethod
    def baseline_action_modes() -> list[str]:
        """The action modes ``baseline_actions`` serves."""
    def baseline_actions(self) -> npt.NDArray[np.float32]:
        """(num_envs, 4): each env's action that drives now as the baseline would (direct, residual and
        heading action modes; ConfigError for the others)."""
    def check_actions(self, actions: npt.NDArray[np.float32]) -> None:
        """``step``'s shape rule without stepping (ValueError)."""
    def check_seeds(self, seeds: list[int]) -> None:
        """``reset``'s seed rule without resetting (ConfigError)."""
    def record(self, index: int) -> tuple[list[int], int, str, npt.NDArray[np.float32]]: ...
    def restore(
        self, index: int, seed: list[int], stream: int, word_pos: str, actions: npt.NDArray[np.float32]
    ) -> None: ...
    def render_data(self, index: int) -> _RenderData: ...
    def progress(self, index: int) -> _Progress:
        """Env ``index`` alone (each entry over one env)."""
    def episode_summary(self, index: int) -> str:
        """JSON text: env ``index``'s episode so far, the same keys as deepsea_gym.evaluate's summary."""

def find_configs(config_dir: str | None = None, start: str | None = None) -> "str | None":
    """The configs/ folder in the core's one lookup order (explicit, $DEEPSEA_CONFIG_DIR, from start up,
    from the working directory up, the defaults packaged in the extension), or None."""

def env_step_cap(config_dir: str | None = None) -> int | None:
    """The step cap of ``env/mining.toml`` in the configs found (the core's lookup order), or None."""
    ...
def env_variants(config_dir: str | None = None) -> str | None:
    """JSON text: ``[[id, {difficulty, description, success, max_episode_steps, kwargs}], ...]`` from
    ``env/variants.toml`` in the configs found (the core's lookup order), or None when there is none."""
    ...
