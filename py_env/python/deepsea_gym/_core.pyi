"""Typed stubs of the pyo3 extension ``deepsea_gym._core`` (built from py_env/src by maturin)."""

from typing import TypedDict

import numpy as np
import numpy.typing as npt

class ConfigError(ValueError):
    """Bad configuration or scenario input; the message names the file, the dotted key, the value and
    what is allowed."""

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

def run_scenario(
    source: str,
    *,
    is_json: bool = False,
    base_dir: str | None = None,
    config_dir: str | None = None,
    record_elements: bool = False,
) -> _RunOutput: ...
def load_system(system: str, *, overrides_json: str | None = None, config_dir: str | None = None) -> str: ...
def bench_miner(
    *, sim_duration_s: float = 600.0, system: str = "paper", config_dir: str | None = None
) -> _BenchOutput: ...
def bench_pipe(*, sim_duration_s: float = 600.0, system: str = "paper", config_dir: str | None = None) -> str:
    """JSON text: target, components, sim_s_per_wall_s, threads, dt_s, jacobian_refresh_s,
    lift_pipe_elements, hose_elements, static_solve_s, sim_duration_s, wall_s, steps."""
    ...
def bench_system(
    *, sim_duration_s: float = 600.0, batch_duration_s: float = 60.0, system: str = "paper", config_dir: str | None = None
) -> str:
    """JSON text: target, components, path, sim_s_per_wall_s, threads, pipe_dt_s, miner_dt_s, warm_up_s,
    repeats, sim_duration_s, wall_s, batch (n, threads, system_s_per_wall_s, ratio_to_one_run_one_thread,
    sim_duration_s, wall_s), batch_64_on_2_threads_over_one_thread."""
    ...
def bench_static(*, draws: int = 1000, seed: int = 0, system: str = "paper", config_dir: str | None = None) -> str:
    """JSON text: target, draws, seed, ranges (surface_speed_m_s, bottom_speed_m_s, surface_direction_deg,
    turn_with_depth_deg, ship_to_miner_m, bearing_deg, yaw_deg), converged_count, converged_fraction,
    median_solve_s, p95_solve_s, max_solve_s, median_converged_solve_s, wall_s, failures (the first 10 draws
    that did not start, with what was drawn and the error)."""
    ...

def validate_closed_forms(*, quick: bool = False, config_dir: str | None = None) -> str:
    """JSON text: a list of cases (case, title, rows, curves, wall_s) of the closed-form validation (level 1
    of `deepsea validate`) on the paper system; each row has case, quantity, unit, reference, ours, error,
    error_kind ("relative" or "absolute"), tolerance, passed, reference_source, note; each curve title,
    x_label, y_label, log_x and series (label, x, y, points)."""
    ...

class _EvaluateOutput(_RunOutput):
    summary: str
    """JSON text of the evaluation's summary (see deepsea_gym.evaluate)."""

def evaluate(
    path: str,
    *,
    seed: int = 0,
    system: str = "paper",
    overrides_json: str | None = None,
    config_dir: str | None = None,
    sample_interval_s: float = 1.0,
) -> _EvaluateOutput: ...

class _Finished(TypedDict):
    index: int
    final_observation: npt.NDArray[np.float32]
    episode_return: float
    episode_length: int
    status: str
    limit_violations: list[str]
    failure: str | None
    terminated: bool
    truncated: bool
    is_success: bool

class VecEnvCore:
    """N environments of DeepSeaMining-v0 stepped together in Rust (the GIL released while they run)."""

    def __init__(
        self,
        *,
        num_envs: int,
        path: str,
        system: str = "paper",
        overrides_json: str | None = None,
        config_dir: str | None = None,
        env_config: str | None = None,
        reward_json: str | None = None,
        randomize: bool = False,
        randomize_json: str | None = None,
        control_dt_s: float | None = None,
        max_episode_steps: int | None = None,
        threads: int = 1,
        autoreset: bool = True,
        action_mode: str = "direct",
        residual_json: str | None = None,
        hose_band_json: str | None = None,
    ) -> None: ...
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
    @staticmethod
    def reward_terms() -> list[str]: ...
    def env_config_json(self) -> str: ...
    def reset(self, seeds: list[int] | None = None) -> npt.NDArray[np.float32]:
        """Shape (num_envs, observations)."""
    def reset_one(self, index: int, seed: int | None = None) -> npt.NDArray[np.float32]: ...
    def step(
        self, actions: npt.NDArray[np.float32]
    ) -> tuple[
        npt.NDArray[np.float32],
        npt.NDArray[np.float64],
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
        npt.NDArray[np.float64],
        npt.NDArray[np.uint32],
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
        list[_Finished],
    ]:
        """(obs, rewards, terminated, truncated, reward_terms (num_envs, terms), actions_clipped,
        ship_speed_limited, is_success, finished)."""
    def record(self, index: int) -> tuple[list[int], int, str, npt.NDArray[np.float32]]: ...
    def restore(self, index: int, seed: list[int], stream: int, word_pos: str, actions: npt.NDArray[np.float32]) -> None: ...
    def render_data(self, index: int) -> dict[str, object]: ...
    def progress(self, index: int) -> dict[str, object]: ...
    def episode_summary(self, index: int) -> str:
        """JSON text: env ``index``'s episode so far, the same keys as deepsea_gym.evaluate's summary."""

def find_configs(config_dir: str | None = None, start: str | None = None) -> "str | None":
    """The configs/ folder in the core's one lookup order (explicit, $DEEPSEA_CONFIG_DIR, from start up,
    from the working directory up, the checkout the extension was built from), or None."""
