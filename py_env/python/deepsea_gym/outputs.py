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


class replacing_all:
    """``with replacing_all([a, b]) as (tmp_a, tmp_b):`` as :class:`replacing` for a set of files that belong
    together (a model and its statistics): none of the targets changes unless every one was written."""

    def __init__(self, targets) -> None:
        self.parts = [replacing(t) for t in targets]

    def __enter__(self) -> list[Path]:
        return [part.__enter__() for part in self.parts]

    def __exit__(self, exc_type, exc, tb) -> None:
        for part in self.parts:
            part.__exit__(exc_type, exc, tb)


class RunLock:
    """``with RunLock(folder, "deepsea train"):`` one writer per output folder: an exclusive lock on
    ``folder/.deepsea.lock`` (which holds the owner's pid, host, command and start) for the block. A second
    writer is refused naming the holder. The operating system frees the lock of a process that died, so a
    stale file is taken over, with a line naming the pid it had. A folder it cannot make or write into is
    refused before the work starts."""

    NAME = ".deepsea.lock"

    def __init__(self, folder, command: str, name: str = "--out") -> None:
        self.folder, self.command, self.name = Path(folder), command, name
        self.fd: int | None = None

    def __enter__(self) -> RunLock:
        import fcntl
        import socket
        import sys
        import time

        from . import ConfigError

        check_out_folder(self.folder, self.name)
        path = self.folder / self.NAME
        self.created = not self.folder.exists()
        try:
            # Made before any work: a folder that cannot be written is refused up front, not after the run.
            self.folder.mkdir(parents=True, exist_ok=True)
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as e:
            raise ConfigError(f"{self.name} {str(self.folder)!r}: cannot write there ({e.strerror or e})") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _lock_holder(path)
            os.close(fd)
            raise ConfigError(f"{self.name} {str(self.folder)!r}: another run writes there ({holder}); wait for it "
                              "to end, or give another folder") from None
        previous = _lock_holder(path, default="")
        if previous:
            print(f"{self.command}: {self.name} {self.folder}: took over the lock of a run that ended without "
                  f"releasing it ({previous})", file=sys.stderr)
        os.ftruncate(fd, 0)
        os.write(fd, json.dumps({"pid": os.getpid(), "host": socket.gethostname(), "command": self.command,
                                 "since": time.strftime("%Y-%m-%dT%H:%M:%S%z")}).encode())
        self.fd = fd
        return self

    def __exit__(self, *exc) -> None:
        import fcntl

        if self.fd is not None:
            # A folder the lock made for a command that wrote nothing (refused before its work) is removed,
            # still locked. Otherwise the file stays (empty: a free folder): removing it once unlocked could
            # let two writers lock two files.
            if self.created and [p.name for p in self.folder.iterdir()] == [self.NAME]:
                (self.folder / self.NAME).unlink()
                self.folder.rmdir()
            else:
                os.ftruncate(self.fd, 0)
            fcntl.flock(self.fd, fcntl.LOCK_UN)
            os.close(self.fd)
            self.fd = None


def _lock_holder(path: Path, default: str = "a process whose lock file says nothing") -> str:
    try:
        h = json.loads(path.read_text() or "null")
        return f"{h['command']}, pid {h['pid']} on {h['host']} since {h['since']}" if h else default
    except (OSError, ValueError, KeyError, TypeError):
        return default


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


def write_timeseries_csv(res: SimulationResult, path: Path) -> None:
    """Header of column names, then one row per sample; floats by repr (shortest exact round trip)."""
    with replacing(path) as tmp, open(tmp, "w", encoding="utf-8", newline="\n") as f:
        f.write(",".join(res.columns) + "\n")
        _write_rows(f, res.table())


def _write_rows(f, table: np.ndarray) -> None:
    for row in table.tolist():
        f.write(",".join(map(repr, row)) + "\n")


# The most samples a streamed run keeps for its figures: a figure is some 1,000 pixels wide, and the shapes
# of a pipeline run at this count take 60 MB.
PLOT_ROWS = 20_000
# What a sample's value takes in timeseries.csv, about: repr of a double is up to 24 characters, most are
# 17-20 (with the comma).
CSV_BYTES_PER_VALUE = 20


class StreamedRun:
    """What a streamed scenario run (:func:`deepsea_gym.simulate_to`) leaves in memory: ``samples``,
    ``stats`` (column -> min, mean, max, None where not finite), ``last`` (column -> the last sample),
    ``path_length_m`` (the miner's, over every sample; None without a miner), ``config`` (the resolved
    configuration) and ``thinned``, a :class:`SimulationResult` of every ``stride``-th sample and the last."""

    def __init__(self, samples: int, stats: dict, last: dict, path_length_m: float | None, config: dict,
                 thinned: SimulationResult, stride: int) -> None:
        self.samples, self.stats, self.last = samples, stats, last
        self.path_length_m, self.config, self.thinned, self.stride = path_length_m, config, thinned, stride


class ScenarioWriter:
    """The core's sample sink for a streamed scenario run (``_core.stream_scenario``): ``begin`` checks the
    disk and opens ``timeseries.csv`` under a temporary name, each ``chunk`` is written and folded into
    the column statistics and the thinned copy. ``with ScenarioWriter(out) as w:`` renames the file into
    place only when the block ends without an exception."""

    def __init__(self, out_dir: Path, plot_rows: int = PLOT_ROWS) -> None:
        if isinstance(plot_rows, bool) or not isinstance(plot_rows, int) or plot_rows < 2:
            from . import ConfigError

            raise ConfigError(f"plot_rows = {plot_rows!r}: must be a whole number >= 2")
        self.out_dir, self.plot_rows = Path(out_dir), plot_rows
        self._target = self._file = None
        self.samples, self.stride = 0, 1
        self._kept: list[np.ndarray] = []
        self._kept_shape: list[np.ndarray] = []
        self._kept_rows = 0
        self._path_m = 0.0
        self._tail = None  # the last row and shape seen

    # -- the sink ---------------------------------------------------------------------------------------
    def begin(self, plan: dict) -> None:
        import shutil

        self.columns = list(plan["columns"])
        estimate = plan["samples"] * len(self.columns) * CSV_BYTES_PER_VALUE
        existing = next(p for p in (self.out_dir, *self.out_dir.resolve().parents) if p.exists())
        free = shutil.disk_usage(existing).free
        if estimate > free:
            from . import ConfigError

            raise ConfigError(
                f"{plan['source']}: duration_s = {plan['duration_s']!r} with sample_interval_s = "
                f"{plan['sample_interval_s']!r} s is {plan['samples']:.3e} samples of {len(self.columns)} columns, "
                f"about {estimate / 1e9:.3g} GB of timeseries.csv, and {existing} has {free / 1e9:.3g} GB free; "
                "shorten duration_s or lengthen sample_interval_s")
        n = len(self.columns)
        self._min = np.full(n, np.inf)
        self._max = np.full(n, -np.inf)
        self._sums: list[np.ndarray] = []
        self._xy = [self.columns.index(c) for c in ("miner_x_m", "miner_y_m")] if "miner_x_m" in self.columns else None
        self.out_dir.mkdir(parents=True, exist_ok=True)
        self._target = replacing(self.out_dir / "timeseries.csv")
        tmp = self._target.__enter__()
        self._file = open(tmp, "w", encoding="utf-8", newline="\n")
        self._file.write(",".join(self.columns) + "\n")

    def chunk(self, data: np.ndarray, shape_m: np.ndarray | None) -> None:
        _write_rows(self._file, data)
        # np.minimum and np.maximum carry a NaN through, so a column that went non-finite reports None.
        self._min = np.minimum(self._min, data.min(axis=0))
        self._max = np.maximum(self._max, data.max(axis=0))
        # Each column's chunk summed exactly (fsum), so the mean does not depend on the chunk length.
        self._sums.append(np.array([math.fsum(column) for column in data.T]))
        if self._xy is not None:
            xy = data[:, self._xy]
            if self._tail is not None:
                xy = np.vstack([self._tail[0][self._xy], xy])
            self._path_m += float(np.sum(np.hypot(np.diff(xy[:, 0]), np.diff(xy[:, 1]))))
        first = self.samples
        self.samples += len(data)
        self._tail = (data[-1].copy(), None if shape_m is None else shape_m[-1].copy())
        keep = (np.arange(first, self.samples) % self.stride) == 0
        self._kept.append(data[keep])
        if shape_m is not None:
            self._kept_shape.append(shape_m[keep])
        self._kept_rows += int(keep.sum())
        while self._kept_rows > self.plot_rows:
            # Every other kept sample (kept ones are the multiples of the stride) is the next stride's.
            self._kept = [np.concatenate(self._kept)[::2]]
            if self._kept_shape:
                self._kept_shape = [np.concatenate(self._kept_shape)[::2]]
            self.stride *= 2
            self._kept_rows = len(self._kept[0])

    # -- the file ---------------------------------------------------------------------------------------
    def __enter__(self) -> "ScenarioWriter":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if self._file is not None:
            self._file.close()
            self._target.__exit__(exc_type, exc, tb)

    def result(self, config: dict) -> StreamedRun:
        """The run's account, once the core has handed on every sample."""
        from . import SimulationResult

        n = len(self.columns)
        total = np.array([math.fsum(s[i] for s in self._sums) for i in range(n)]) if self._sums else np.zeros(n)
        stats = {}
        for i, name in enumerate(self.columns):
            if self.samples == 0:
                stats[name] = {"min": None, "mean": None, "max": None}
                continue
            lo, hi = float(self._min[i]), float(self._max[i])
            mean = min(max(float(total[i]) / self.samples, lo), hi)  # rounding must not put the mean outside [min, max]
            stats[name] = {"min": _finite_or_none(lo), "mean": _finite_or_none(mean), "max": _finite_or_none(hi)}
        kept = list(self._kept)
        kept_shape = list(self._kept_shape)
        if self.samples and (self.samples - 1) % self.stride != 0:
            kept.append(self._tail[0][None, :])
            if self._tail[1] is not None:
                kept_shape.append(self._tail[1][None])
        table = np.concatenate(kept) if kept else np.zeros((0, n))
        elements = {"pipe_shape_m": np.concatenate(kept_shape)} if kept_shape else None
        last = {} if self._tail is None else dict(zip(self.columns, map(float, self._tail[0])))
        return StreamedRun(self.samples, stats, last, self._path_m if self._xy is not None else None, config,
                           SimulationResult(self.columns, table, config, elements), self.stride)


def write_summary_json(run: StreamedRun, scenario, path: Path) -> None:
    """A scenario run's ``summary.json``: min, mean and max of every column, and the resolved config."""
    summary = {
        "scenario": str(scenario),
        "samples": run.samples,
        "columns": run.stats,
        "config": run.config,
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


def summary_line(name: str, run: StreamedRun, out_dir: Path) -> str:
    """One line on a scenario run (``deepsea simulate``): the miner's path and sinkage, or the pipeline's
    buffer, deflection and tensions when there is no miner."""
    if run.samples == 0:
        return f"{name}: no samples -> {out_dir}"
    last, stats = run.last, run.stats

    def stat(column: str, which: str) -> float:
        value = stats[column][which]
        return math.nan if value is None else value

    if run.path_length_m is None:
        return (f"{name}: {last['t_s']:.1f} s, {run.samples} samples, buffer ends at "
                f"({last['buffer_x_m']:.2f}, {last['buffer_y_m']:.2f}, {last['buffer_z_m']:.2f}) m, "
                f"deflection max {stat('lift_deflection_deg', 'max'):.2f} deg, top tension "
                f"{1e-3 * stat('lift_top_tension_n', 'min'):.0f}-{1e-3 * stat('lift_top_tension_n', 'max'):.0f} kN"
                + (f", hose end force vertical {1e-3 * stat('hose_force_vert_n', 'mean'):.1f} kN mean"
                   if "hose_force_vert_n" in stats else "")
                + f" -> {out_dir}")
    return (f"{name}: {last['t_s']:.1f} s, {run.samples} samples, path {run.path_length_m:.1f} m, "
            f"end x {last['miner_x_m']:.2f} m y {last['miner_y_m']:.2f} m yaw {last['miner_yaw_deg']:.1f} deg, "
            f"max sinkage {1e3 * stat('miner_sinkage_m', 'max'):.1f} mm -> {out_dir}")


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
        lines.append(
            f"{row['quantity']:<52} {scale * row['paper']:>7.1f} {unit:<2} {scale * row['ours']:>7.2f} {unit:<2} "
            f"{scale * row['difference']:>+8.2f} {unit}"
        )
    return "\n".join(lines)


def evaluation_line(summary: dict, out_dir: Path | None) -> str:
    """One line on an evaluation's summary (``deepsea evaluate``, ``deepsea demo``)."""
    v = summary["limit_violations"]
    broken = ", ".join(f"{x['limit']} at {x['time_s']:.0f} s" for x in v) or "none"
    return (
        f"{summary['path']} ({summary['controller']}): {summary['status']} in {summary['time_s']:.0f} s, "
        f"{summary['path_s_reached_m']:.0f} of {summary['path_length_m']:.0f} m; cross-track rms "
        f"{summary['cross_track_rms_m']:.2f} m max {summary['cross_track_max_m']:.2f} m; deflection max "
        f"{summary['lift_deflection_max_deg']:.2f} deg; hose force long {1e-3 * summary['hose_force_long_min_n']:.1f} "
        "to "
        f"{1e-3 * summary['hose_force_long_max_n']:.1f} kN, lat |max| {1e-3 * summary['hose_force_lat_absmax_n']:.1f} "
        "kN, "
        f"vert mean {1e-3 * summary['hose_force_vert_mean_n']:.1f} kN; limits broken: {broken}"
        + (f" -> {out_dir}" if out_dir is not None else "")
    )
