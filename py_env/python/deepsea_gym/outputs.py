"""The files and lines a run leaves: ``timeseries.csv``, ``summary.json`` and the one-line summaries the
``deepsea`` command prints. Library code (``deepsea_gym.evaluate``, the training package) writes through
these; the CLI only prints what they return."""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np

from . import SimulationResult
from .names import RENAMED, RenamedKeys, renamed


class replacing:
    """``with replacing(target) as tmp:`` gives a temporary path beside ``target`` (same suffix) that
    becomes ``target`` only when the block finishes: a killed run leaves the old file (or none), never a
    truncated one. Every file a run writes goes through it."""

    def __init__(self, target: Path) -> None:
        self.target = Path(target)

    def __enter__(self) -> Path:
        fd, name = tempfile.mkstemp(prefix=f".{self.target.name}.", suffix=self.target.suffix, dir=self.target.parent)
        os.close(fd)
        self.tmp = Path(name)
        return self.tmp

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            # mkstemp makes its file private (0600); the finished file gets the mode any new file would.
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(self.tmp, 0o666 & ~umask)
            os.replace(self.tmp, self.target)
        else:
            self.tmp.unlink(missing_ok=True)



def check_out_folder(path, name: str = "--out") -> Path:
    """The one rule for an output folder: a folder or nothing yet (created when written); an existing
    file there is refused before the run, naming the argument, rather than failing after it."""
    from . import ConfigError

    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ConfigError(f"{name} = {str(path)!r}: is a file, must be a folder (created if missing)")
    return path


def write_json(value, path: Path) -> None:
    """``value`` as indented JSON (no NaN), written whole or not at all."""
    with replacing(path) as tmp:
        with open(tmp, "w", encoding="utf-8") as f:
            json.dump(value, f, indent=2, allow_nan=False)
            f.write("\n")


def _finite_or_none(value: float) -> float | None:
    return value if math.isfinite(value) else None


def column_stats(values: np.ndarray) -> dict[str, float | None]:
    """min, mean and max of a column (None where empty or not finite, so the JSON stays valid)."""
    if values.size == 0:
        return {"min": None, "mean": None, "max": None}
    lo, hi = float(np.min(values)), float(np.max(values))
    mean = min(max(float(np.mean(values)), lo), hi)  # rounding must not put the mean outside [min, max]
    return {"min": _finite_or_none(lo), "mean": _finite_or_none(mean), "max": _finite_or_none(hi)}


def write_timeseries_csv(res: SimulationResult, path: Path) -> None:
    """Header of column names, then one row per sample; floats by repr (shortest exact round trip)."""
    with replacing(path) as tmp, open(tmp, "w", encoding="utf-8", newline="\n") as f:
        f.write(",".join(res.columns) + "\n")
        for row in res.table().tolist():
            f.write(",".join(map(repr, row)) + "\n")


def write_summary_json(res: SimulationResult, scenario: Path, path: Path) -> None:
    """A scenario run's ``summary.json``: min, mean and max of every column, and the resolved config."""
    summary = {
        "scenario": str(scenario),
        "samples": res.samples,
        "columns": {name: column_stats(res[name]) for name in res.columns},
        "config": res.config,
    }
    write_json(summary, path)


def read_run(out_dir: Path) -> tuple[SimulationResult, dict]:
    """The time series and summary a run wrote into ``out_dir`` (``timeseries.csv``, ``summary.json``), in
    today's names also when the files are from before the renames (``deepsea_gym.names.RENAMED``)."""
    out_dir = Path(out_dir)
    with open(out_dir / "timeseries.csv", encoding="utf-8") as f:
        columns = [RENAMED.get(c, c) for c in f.readline().strip().split(",")]
    data = np.loadtxt(out_dir / "timeseries.csv", delimiter=",", skiprows=1, ndmin=2)
    summary = json.loads((out_dir / "summary.json").read_text(encoding="utf-8"))
    if isinstance(summary.get("columns"), dict):
        summary["columns"] = renamed(summary["columns"])
    return SimulationResult(columns, data, summary.get("config", {})), RenamedKeys(renamed(summary))


def summary_line(name: str, res: SimulationResult, out_dir: Path) -> str:
    """One line on a scenario run (``deepsea simulate``): the miner's path and sinkage, or the pipeline's
    buffer, deflection and tensions when there is no miner."""
    if res.samples == 0:
        return f"{name}: no samples -> {out_dir}"
    if "miner_x_m" not in res:
        return (f"{name}: {res['t_s'][-1]:.1f} s, {res.samples} samples, buffer ends at "
                f"({res['buffer_x_m'][-1]:.2f}, {res['buffer_y_m'][-1]:.2f}, {res['buffer_z_m'][-1]:.2f}) m, "
                f"deflection max {float(np.max(res['lift_deflection_deg'])):.2f} deg, top tension "
                f"{1e-3 * float(np.min(res['lift_top_tension_n'])):.0f}-{1e-3 * float(np.max(res['lift_top_tension_n'])):.0f} kN"
                + (f", hose end force vertical {1e-3 * float(np.mean(res['hose_force_vert_n'])):.1f} kN mean"
                   if "hose_force_vert_n" in res else "")
                + f" -> {out_dir}")
    x, y, t = res["miner_x_m"], res["miner_y_m"], res["t_s"]
    path_m = float(np.sum(np.hypot(np.diff(x), np.diff(y))))
    return (f"{name}: {t[-1]:.1f} s, {res.samples} samples, path {path_m:.1f} m, "
            f"end x {x[-1]:.2f} m y {y[-1]:.2f} m yaw {res['miner_yaw_deg'][-1]:.1f} deg, "
            f"max sinkage {1e3 * float(np.max(res['miner_sinkage_m'])):.1f} mm -> {out_dir}")


def write_outputs(res: SimulationResult, summary: dict, out_dir: Path) -> None:
    """An evaluation's ``timeseries.csv`` and ``summary.json`` (the summary without its time series)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    write_timeseries_csv(res, out_dir / "timeseries.csv")
    write_json({k: v for k, v in summary.items() if k != "result"}, out_dir / "summary.json")


def comparison_table(summary: dict) -> str:
    """The paper's reported values beside this run's, one line each."""
    lines = [f"{'quantity':<52} {'paper':>10} {'ours':>10} {'difference':>11}"]
    for row in summary["paper_comparison"]:
        scale, unit = (1e-3, "kN") if row["unit"] == "N" else (1.0, row["unit"])
        lines.append(f"{row['quantity']:<52} {scale * row['paper']:>7.1f} {unit:<2} {scale * row['ours']:>7.2f} {unit:<2} "
                     f"{scale * row['difference']:>+8.2f} {unit}")
    return "\n".join(lines)


def evaluation_line(summary: dict, out_dir: Path | None) -> str:
    """One line on an evaluation's summary (``deepsea evaluate``, ``deepsea demo``)."""
    v = summary["limit_violations"]
    broken = ", ".join(f"{x['limit']} at {x['time_s']:.0f} s" for x in v) or "none"
    return (f"{summary['path']} ({summary['controller']}): {summary['status']} in {summary['time_s']:.0f} s, "
            f"{summary['path_s_reached_m']:.0f} of {summary['path_length_m']:.0f} m; cross-track rms "
            f"{summary['cross_track_rms_m']:.2f} m max {summary['cross_track_max_m']:.2f} m; deflection max "
            f"{summary['lift_deflection_max_deg']:.2f} deg; hose force long {1e-3 * summary['hose_force_long_min_n']:.1f} to "
            f"{1e-3 * summary['hose_force_long_max_n']:.1f} kN, lat |max| {1e-3 * summary['hose_force_lat_absmax_n']:.1f} kN, "
            f"vert mean {1e-3 * summary['hose_force_vert_mean_n']:.1f} kN; limits broken: {broken}"
            + (f" -> {out_dir}" if out_dir is not None else ""))
