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
