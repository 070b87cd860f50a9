"""``deepsea sweep SWEEP.toml --out DIR``: a grid (or seeded sample) of operation settings times controllers,
each episode run to its end, one row per episode in ``DIR/results.csv``.

The core plans the sweep (``_core.plan_sweep``: every episode resolved, so a worker needs no configs/
folder) and runs the baseline's episodes (``_core.run_sweep_episodes``: one Rust batch on a worker pool);
a trained controller's episodes run through the env core (``VecEnvCore.set_sweep_episodes``), the policy
loaded by the training package (the ``deepsea.policies`` entry point). This module
schedules them: in-process on the rayon pool (``use_ray=False``), or as Ray tasks of
``episodes_per_task`` episodes each on a local Ray or a cluster. Rows are appended as episodes finish
(in finishing order; ``read_results`` sorts them), each flushed to disk, so a killed sweep loses only the
work in flight (in-process, the episodes running; on Ray, the tasks not yet returned, whose rows come back
together), and the same command resumes it: finished episodes are not run again.
"""

from __future__ import annotations

import csv
import fcntl
import hashlib
import json
import math
import os
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from . import INSTALL_TRAINING, ConfigError, SimulationError, _core
from .outputs import check_out_folder, write_json

RESULTS = "results.csv"
PLAN = "sweep.json"
LOCK = ".sweep.lock"
FIGURE = "tradeoff.png"


@dataclass
class Plan:
    """A sweep file expanded by the core."""

    name: str
    source: Path
    controllers: list[str]
    episodes_per_task: int
    axes: list[str]
    value_keys: list[str]
    columns: list[str]
    summary_columns: list[str]
    episodes: list[dict[str, Any]]
    figure: dict[str, Any] | None

    @property
    def digest(self) -> str:
        """What the sweep will run (every resolved episode), as a hash: a resumed sweep must be the same."""
        text = json.dumps(self.episodes, sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()


def resolve_sweep_file(file: str | os.PathLike, config_dir: str | os.PathLike | None = None) -> Path:
    """A sweep file, or the name of one in the configs' ``sweeps/`` folder (``operation_modes``: the
    checkout's, or the one packaged with an installed wheel)."""
    from . import default_config_dir

    path = Path(file)
    if path.is_file():
        return path
    named = Path(config_dir if config_dir is not None else default_config_dir()) / "sweeps" / f"{path.name}.toml"
    if path.suffix == "" and path.parent == Path(".") and named.is_file():
        return named
    known = sorted(p.stem for p in named.parent.glob("*.toml"))
    raise ConfigError(f"sweep file {str(file)!r}: no such file; give a sweep file or the name of one in {named.parent}"
                      f" ({', '.join(known) or 'none there'})")


def plan(file: str | os.PathLike, config_dir: str | os.PathLike | None = None) -> Plan:
    """The sweep in ``file``, expanded and checked (a ``ConfigError`` names the key, the value and what is
    allowed, and the episode when one episode's settings are wrong)."""
    file = resolve_sweep_file(file, config_dir)
    raw = json.loads(_core.plan_sweep(file, config_dir=config_dir))
    figure = raw.get("figure")
    p = Plan(
        raw["name"],
        file,
        raw["controllers"],
        raw["episodes_per_task"],
        raw["axes"],
        raw["value_keys"],
        raw["columns"],
        raw["summary_columns"],
        raw["episodes"],
        figure,
    )
    numeric = set(p.value_keys) | set(p.summary_columns) - {"status", "path_completed", "limit_violated", "failure"}
    if figure is not None:
        extra = set(figure) - {"x", "y", "color", "marker", "title", "x_log"}
        if (
            extra
            or "x" not in figure
            or not isinstance(figure.get("y"), list)
            or not isinstance(figure.get("x_log", False), bool)
        ):
            raise ConfigError(
                f"{file}: [figure] must have x and y (a list of columns) and may have color, marker, title and "
                f"x_log (true or false); got {sorted(figure)}"
            )
        for key in ("color", "marker"):
            if key in figure and figure[key] not in p.columns:
                raise ConfigError(
                    f"{file}: figure.{key} = {figure[key]!r}: must be a column of the results: {', '.join(p.columns)}"
                )
        for key, name in [("x", figure["x"])] + [("y", y) for y in figure["y"]]:
            if name not in numeric:
                raise ConfigError(f"{file}: figure.{key} = {name!r}: must be a numeric column of the results: "
                                  f"{', '.join(c for c in p.columns if c in numeric)}")
    return p


@dataclass
class SweepOutcome:
    """What a call of :func:`run` did."""

    out: Path
    episodes: int
    already_done: int
    ran: int
    failed: int
    wall_s: float
    episodes_per_s: float
    engine: str


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        # repr is the shortest text that reads back as the same float: the table holds the exact bits.
        return repr(value) if math.isfinite(value) else ""
    return str(value)


class _Table:
    """``results.csv``, opened for appending: a torn last line (a kill mid-write) is cut off first, the
    finished episodes' ids are read, and every row written is flushed and synced."""

    def __init__(self, path: Path, columns: list[str]) -> None:
        self.path, self.columns = path, columns
        self.done: set[int] = set()
        if path.exists():
            with open(path, "rb+") as f:
                data = f.read()
                end = data.rfind(b"\n") + 1
                if end < len(data):
                    f.truncate(end)
            with open(path, newline="", encoding="utf-8") as f:
                reader = csv.reader(f)
                header = next(reader, None)
                if header is not None and header != columns:
                    raise ConfigError(
                        f"{path}: its columns differ from this sweep's; give another --out or remove the folder"
                    )
                for row in reader:
                    if len(row) == len(columns):
                        self.done.add(int(row[0]))
        new = not path.exists() or path.stat().st_size == 0
        self.file = open(path, "a", newline="", encoding="utf-8")
        self.writer = csv.writer(self.file)
        if new:
            self.writer.writerow(columns)
            self._sync()

    def _sync(self) -> None:
        self.file.flush()
        os.fsync(self.file.fileno())

    def write(self, rows: list[dict[str, Any]]) -> None:
        for row in rows:
            self.writer.writerow([_cell(row.get(c)) for c in self.columns])
            self.done.add(int(row["episode_id"]))
        self._sync()

    def close(self) -> None:
        self.file.close()


def read_results(out: str | os.PathLike) -> list[dict[str, str]]:
    """The rows of ``out/results.csv``, in episode order (as text, the CSV's own)."""
    with open(Path(out) / RESULTS, newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    return sorted(rows, key=lambda r: int(r["episode_id"]))


def start_ray(address: str | None = None, num_cpus: int | None = None, object_store_memory_mb: int = 200) -> bool:
    """Ray at ``address``, or a local one of ``num_cpus`` CPUs (the machine's by default) with no
    dashboard and a small object store; True when this call started it (and should shut it down)."""
    import ray

    if ray.is_initialized():
        return False
    if address is not None:
        ray.init(address=address, log_to_driver=False)
    else:
        ray.init(num_cpus=num_cpus or os.cpu_count() or 1, include_dashboard=False,
                 object_store_memory=object_store_memory_mb * 1024**2, log_to_driver=False)
    return True


POLICIES_GROUP = "deepsea.policies"
_LOADED: dict[str, Any] = {}


def load_policy(spec: str) -> Any:
    """A trained controller (``pretrained``, a run folder, a model or checkpoint): an object with
    ``act(obs) -> action`` and ``env_kwargs()`` (how it was trained to act), made by the ``deepsea.policies``
    entry point the training package declares, so this package imports no training code. Loaded once per
    process (a Ray worker runs many tasks, and loading is seconds of torch)."""
    from importlib.metadata import entry_points

    if spec not in _LOADED:
        found = sorted(entry_points(group=POLICIES_GROUP), key=lambda e: e.name)
        if not found:
            raise ConfigError(
                f"sweep.controllers has {spec!r}: trained controllers need the training package: {INSTALL_TRAINING}"
            )
        _LOADED[spec] = found[0].load()(spec)
    return _LOADED[spec]


def run_task(episode_texts: list[str], controller: str = "baseline", threads: int = 1) -> list[str]:
    """One task: these episodes (one controller's) as one Rust batch on ``threads`` threads; their rows
    as JSON text."""
    if controller != "baseline":
        return run_policy_task(controller, episode_texts, threads)
    rows: list[str] = []
    _core.run_sweep_episodes(episode_texts, threads=threads, on_row=rows.append)
    return rows


def run_policy_task(controller: str, episode_texts: list[str], threads: int = 1) -> list[str]:
    """A trained controller's episodes: one env batch (next-step autoreset, so an ended episode's figures
    are read before its env starts again), each env started on its planned episode and stepped until its
    episode ends by the same rules as the baseline's (path done, a limit, ``limits.time_cap_s``). The policy
    acts on one observation at a time, so a row does not depend on which episodes shared its batch."""
    import numpy as np
    import torch

    from .env import core_kwargs

    torch.set_num_threads(1)
    policy = load_policy(controller)
    kwargs = {k: v for k, v in policy.env_kwargs().items() if v is not None}
    core = _core.VecEnvCore(num_envs=len(episode_texts), threads=threads, autoreset_mode="next_step",
                            **core_kwargs(path="mode_I", **kwargs))
    # The env's step cap no shorter than the episodes' own time cap, which ends them as it ends the baseline's.
    cap_s = max(json.loads(t)["system"]["limits"]["time_cap_s"] for t in episode_texts)
    core.max_episode_steps = int(math.ceil(cap_s / core.control_dt_s)) + 1
    obs = core.set_sweep_episodes(episode_texts)
    rows: list[str | None] = [None] * len(episode_texts)
    while any(r is None for r in rows):
        actions = np.stack([policy.act(o) for o in obs]).astype(np.float32)
        record = core.step(actions)
        obs = record["obs"]
        for i in np.flatnonzero(record["terminated"] | record["truncated"]):
            if rows[i] is None:
                rows[i] = core.sweep_row(int(i), episode_texts[i])
    return rows  # type: ignore[return-value]


def run(file: str | os.PathLike, out: str | os.PathLike, *, use_ray: bool = True, ray_address: str | None = None,
        num_cpus: int | None = None, threads: int | None = None, config_dir: str | os.PathLike | None = None,
        quiet: bool = False, log: Callable[[str], None] = print, limit: int | None = None) -> SweepOutcome:
    """Runs (or resumes) the sweep in ``file`` into the folder ``out``. ``use_ray=False`` runs in this
    process on ``threads`` threads (the machine's cores by default); otherwise on Ray at ``ray_address``
    or a local Ray of ``num_cpus``. ``limit`` stops after that many episodes of this call (for tests)."""
    p = plan(file, config_dir)
    out = check_out_folder(out)
    out.mkdir(parents=True, exist_ok=True)
    lock = open(out / LOCK, "w")
    try:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        raise ConfigError(f"--out = {str(out)!r}: another sweep is writing there now") from None
    try:
        return _run_locked(p, out, use_ray=use_ray, ray_address=ray_address, num_cpus=num_cpus, threads=threads,
                           quiet=quiet, log=log, limit=limit)
    finally:
        lock.close()


def _run_locked(p: Plan, out: Path, *, use_ray, ray_address, num_cpus, threads, quiet, log, limit) -> SweepOutcome:
    meta = {
        "name": p.name,
        "sweep_file": str(p.source.resolve()),
        "episodes": len(p.episodes),
        "digest_sha256": p.digest,
        "axes": p.axes,
        "value_keys": p.value_keys,
        "columns": p.columns,
    }
    previous = out / PLAN
    if previous.exists():
        try:
            old = json.loads(previous.read_text())
        except ValueError as e:
            raise ConfigError(f"{previous}: is not a sweep's record ({e}); give another --out or remove it") from None
        if old.get("digest_sha256") != p.digest:
            raise ConfigError(
                f"--out = {str(out)!r}: holds the results of a different sweep ({old.get('name')!r}, "
                f"{old.get('episodes')} episodes; this one is {p.name!r}, {len(p.episodes)}); give another --out, "
                "or remove the folder to start again"
            )
    else:
        write_json(meta, previous)
    for controller in p.controllers:
        if controller != "baseline":
            load_policy(controller)  # a missing or unreadable model is refused before any episode runs
    table = _Table(out / RESULTS, p.columns)
    already = len(table.done)
    # Longest first, so the last tasks are short and the workers finish together.
    todo = sorted(
        (e for e in p.episodes if e["episode_id"] not in table.done),
        key=lambda e: (-e["path_length_m"], e["episode_id"]),
    )
    if limit is not None:
        todo = todo[:limit]
    failed = 0

    from .progress import bar

    counter = bar(len(p.episodes), description=f"sweep {p.name}", unit="episode", quiet=quiet)
    if counter is not None:
        counter.update(already)
    if already:
        log(
            f"sweep {p.name}: {already} of {len(p.episodes)} episodes already in {out / RESULTS}; running the other "
            f"{len(todo)}"
        )

    # In-process, rows arrive from the pool's threads (each holding the GIL only while it calls here; the
    # file's sync lets it go), so one at a time.
    lock = threading.Lock()

    def record(rows: list[dict[str, Any]]) -> None:
        nonlocal failed
        with lock:
            table.write(rows)
            failed += sum(r.get("status") == "failed" for r in rows)
            if counter is not None:
                counter.update(len(rows))

    engine = "in-process"
    start = time.perf_counter()
    try:
        if todo and not use_ray:
            # None means the cores; anything else (0 too) goes to the core, which checks it.
            n = threads if threads is not None else os.cpu_count() or 1
            engine = f"in-process, {n} threads"
            baseline = [e for e in todo if e["controller"] == "baseline"]
            if baseline:
                _core.run_sweep_episodes(
                    [json.dumps(e) for e in baseline], threads=n, on_row=lambda text: record([json.loads(text)])
                )
            for controller, texts in _tasks(p, [e for e in todo if e["controller"] != "baseline"], p.episodes_per_task):
                record([json.loads(t) for t in run_policy_task(controller, texts, threads=n)])
        elif todo:
            engine = _run_on_ray(p, todo, record, ray_address, num_cpus)
    finally:
        wall = time.perf_counter() - start
        table.close()
        if counter is not None:
            counter.close()
    ran = len(todo)
    rate = ran / wall if wall > 0 else float("nan")
    outcome = SweepOutcome(out, len(p.episodes), already, ran, failed, wall, rate, engine)
    if len(table.done) == len(p.episodes) and p.figure is not None:
        try:
            plot_tradeoff(p, out)
        except (ValueError, OSError) as e:
            # The table is the result; a figure that cannot be drawn does not fail the sweep.
            log(f"sweep {p.name}: {FIGURE} not drawn: {e}")
    return outcome


def _run_on_ray(p: Plan, todo: list[dict[str, Any]], record, address: str | None, num_cpus: int | None) -> str:
    import ray

    started = start_ray(address, num_cpus)
    try:
        task = ray.remote(num_cpus=1, max_retries=2)(run_task)
        cpus = max(1, int(ray.cluster_resources().get("CPU", 1)))
        # episodes_per_task is the most a task carries: fewer when there are too few episodes left for two
        # tasks per CPU, so a short (or nearly finished) sweep still keeps every CPU busy.
        per_task = max(1, min(p.episodes_per_task, math.ceil(len(todo) / (2 * cpus))))
        # Two tasks per CPU in flight: every worker has its next task at hand, and a killed driver loses
        # little beyond them.
        chunks = _tasks(p, todo, per_task)
        waiting = list(reversed(chunks))
        running = []
        failures: list[str] = []
        while waiting or running:
            while waiting and len(running) < 2 * cpus:
                controller, texts = waiting.pop()
                running.append(task.remote(texts, controller))
            done, running = ray.wait(running, num_returns=1)
            try:
                rows = ray.get(done[0])
            except Exception as e:  # a task that failed after Ray's retries (a lost node, say): the others go on
                failures.append(f"{type(e).__name__}: {str(e).strip().splitlines()[-1] if str(e).strip() else ''}")
                continue
            record([json.loads(text) for text in rows])
        engine = f"Ray, {cpus} CPUs, {len(chunks)} tasks of up to {per_task} episode{'' if per_task == 1 else 's'}" + (
            f" (fewer than episodes_per_task = {p.episodes_per_task}, so that every CPU has two tasks)"
            if per_task < p.episodes_per_task else "")
        if failures:
            raise SimulationError(
                f"sweep {p.name}: {len(failures)} of {len(chunks)} Ray tasks failed ({failures[0]}); "
                "the other tasks' rows are in the table: run the same command again to retry the rest"
            )
        return engine
    finally:
        if started:
            ray.shutdown()


def _tasks(p: Plan, episodes: list[dict[str, Any]], per_task: int) -> list[tuple[str, list[str]]]:
    """``episodes`` as tasks of at most ``per_task`` of one controller's each, in their order: (controller,
    the episodes' JSON text)."""
    tasks = []
    for controller in p.controllers:
        mine = [json.dumps(e) for e in episodes if e["controller"] == controller]
        tasks += [(controller, mine[i:i + per_task]) for i in range(0, len(mine), per_task)]
    return tasks


def summary_line(o: SweepOutcome) -> str:
    total = o.already_done + o.ran
    if o.ran == 0:
        return f"sweep: nothing left to run; {total} of {o.episodes} in {o.out / RESULTS}"
    failed = f", {o.failed} failed" if o.failed else ""
    return (f"sweep: {o.ran} episodes in {o.wall_s:.1f} s ({o.episodes_per_s:.2f} episodes/s, {o.engine}){failed}; "
            f"{total} of {o.episodes} in {o.out / RESULTS}")


def plot_tradeoff(p: Plan, out: Path) -> Path | None:
    """The sweep's ``[figure]``: each y column against x (on a log scale with ``x_log``), one point per
    completed episode, coloured by one column and marked by another."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    fig_spec = p.figure or {}
    columns = [fig_spec["x"], *fig_spec["y"]]
    # Completed runs whose figures are all there (a non-finite value is a blank cell).
    rows = [r for r in read_results(out) if r.get("path_completed") == "true" and all(r.get(c) for c in columns)]
    ys = list(fig_spec["y"])
    fig, axes = plt.subplots(1, len(ys), figsize=(4.8 * len(ys), 4.3), squeeze=False)
    color_key, marker_key = fig_spec.get("color"), fig_spec.get("marker")
    colors = sorted({r[color_key] for r in rows}) if color_key else [None]
    markers = sorted({r[marker_key] for r in rows}) if marker_key else [None]
    shapes = "osD^v<>"
    for ax, y in zip(axes[0], ys):
        for ci, c in enumerate(colors):
            for mi, m in enumerate(markers):
                sel = [r for r in rows if (c is None or r[color_key] == c) and (m is None or r[marker_key] == m)]
                if not sel:
                    continue
                label = ", ".join(str(v) for v in (c, m) if v is not None)
                ax.scatter([float(r[fig_spec["x"]]) for r in sel], [float(r[y]) for r in sel], s=14, alpha=0.7,
                           color=f"C{ci}", marker=shapes[mi % len(shapes)], label=label or None)
        if fig_spec.get("x_log"):
            ax.set_xscale("log")
        ax.set_xlabel(fig_spec["x"])
        ax.set_ylabel(y)
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=8)
    fig.suptitle(fig_spec.get("title", f"sweep {p.name}: {len(rows)} completed episodes"))
    fig.tight_layout()
    target = out / FIGURE
    fig.savefig(target, dpi=120)
    plt.close(fig)
    return target
