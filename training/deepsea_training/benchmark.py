"""``deepsea benchmark``: the reference results of the task's variants. For every variant, algorithm and seed,
a ``deepsea train`` run from ``configs/train/benchmark/<variant>_<algorithm>.toml``; then learning curves as
mean and spread over the seeds, and each run's final model against the baseline controller on modes I, II
and 20 seeded random paths (success rate and the summary's figures).

The set resumes: a finished run is kept, an unfinished one continues (``deepsea train --resume``), and the
evaluations are redone from the runs. Runs go in separate processes (``--jobs`` at once), each a whole
``deepsea train``, so one that fails leaves the others' results."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any, Callable

import numpy as np

from deepsea_gym import ConfigError, default_config_dir, variants
from deepsea_gym.outputs import replacing, write_json

from .compare import METRICS, paths_for
from .config import ALGORITHMS, load as load_config
from .run_files import META, MODEL

# The summary's figures each run is judged on beside the success rate (compare's table, one value per run).
FIGURES = [key for key, *_ in METRICS]
RANDOM_PATHS = 20
CURVE_COLUMNS = ["variant", "algorithm", "timesteps", "seeds", "eval_success_rate_mean", "eval_success_rate_std",
                 "eval_success_rate_min", "eval_success_rate_max", "eval_return_mean", "eval_return_std",
                 "eval_return_min", "eval_return_max"]


def config_file(variant: str, algorithm: str, config_dir: Path | None = None) -> Path:
    return Path(config_dir or default_config_dir()) / "train" / "benchmark" / f"{variant}_{algorithm}.toml"


def benchmark_variants(config_dir: Path | None = None) -> list[str]:
    """The variants that have benchmark configs (for both algorithms), in variants.toml's order."""
    return [v for v in variants(config_dir) if all(config_file(v, a, config_dir).is_file() for a in ALGORITHMS)]


def run_folder(out: Path, variant: str, algorithm: str, seed: int) -> Path:
    return out / "runs" / variant / algorithm / f"seed_{seed}"


# A run's exit codes when SIGINT or SIGTERM stopped it (deepsea train saves a resumable state first), or when
# a signal killed it outright.
INTERRUPTED = {130, 143, -2, -9, -15}


class _Children:
    """The set's running ``train`` and ``compare`` processes. A SIGTERM sent to ``deepsea benchmark`` alone
    (a job scheduler's, ``kill PID``) is passed on to them, as a terminal's Ctrl-C reaches its whole process
    group, so every run saves its resumable state and the set stops instead of leaving orphans training."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._running: set[subprocess.Popen] = set()
        self.signalled = False

    def run(self, cmd: list[str], logfile) -> int:
        with self._lock:
            if self.signalled:
                return -signal.SIGTERM
            proc = subprocess.Popen(cmd, stdout=logfile, stderr=subprocess.STDOUT)
            self._running.add(proc)
        try:
            return proc.wait()
        finally:
            with self._lock:
                self._running.discard(proc)

    def forward(self, signum: int, _frame: Any) -> None:
        with self._lock:
            self.signalled = True
            for proc in self._running:
                proc.send_signal(signum)



def _finished(run: Path) -> bool:
    meta = run / META
    return meta.is_file() and json.loads(meta.read_text()).get("finished") is True and (run / MODEL).is_file()


def env_threads_per_run(jobs: int, num_envs: int) -> int:
    """The env threads of each of ``jobs`` runs at once: the cores this process may use, shared out, so that
    runs side by side do not oversubscribe them (a config's own env_threads is what one run alone uses), and
    no more than the run's envs."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    return max(1, min(num_envs, cores // jobs))


def _train(variant: str, algorithm: str, seed: int, out: Path, timesteps: int | None, config_dir: Path | None,
           log: Callable[[str], None], children: _Children, jobs: int) -> dict[str, Any]:
    """One run as its own ``deepsea train`` process (resumed when the folder holds an unfinished one)."""
    run = run_folder(out, variant, algorithm, seed)
    if _finished(run):
        return {"run": str(run), "status": "kept"}
    config = config_file(variant, algorithm, config_dir)
    env_threads = env_threads_per_run(jobs, load_config(config).num_envs)
    cmd = [sys.executable, "-m", "deepsea_gym", "train", "--config", str(config),
           "--out", str(run), "--seed", str(seed), "--env-threads", str(env_threads), "--no-progress-bar"]
    if (run / META).is_file():
        cmd.append("--resume")
    elif timesteps is not None:
        cmd += ["--timesteps", str(timesteps)]
    run.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    with open(run / "train.log", "a") as logfile:
        code = children.run(cmd, logfile)
    wall = time.perf_counter() - start
    if code in INTERRUPTED:
        log(f"  {variant} {algorithm} seed {seed}: stopped by a signal after {wall:.0f} s, its state saved")
        return {"run": str(run), "status": "interrupted"}
    status = "trained" if code == 0 else f"failed (exit {code}, see {run / 'train.log'})"
    log(f"  {variant} {algorithm} seed {seed}: {status} in {wall:.0f} s")
    return {"run": str(run), "status": status}


def learning_curves(out: Path, variant: str, algorithm: str, seeds: list[int]) -> list[dict[str, Any]]:
    """Mean and spread over the seeds of the evaluation's success rate (paths completed with no limit broken,
    over the config's evaluation paths) and return (mean over those paths) at each evaluation step that every
    seed was evaluated at."""
    per_seed = []
    for seed in seeds:
        f = run_folder(out, variant, algorithm, seed) / "eval" / "evaluations.npz"
        if f.is_file():
            d = np.load(f)
            success = d["successes"].mean(axis=1) if "successes" in d.files and d["successes"].size else None
            per_seed.append((d["timesteps"], d["results"].mean(axis=1), success))
    if not per_seed:
        return []
    # The steps every seed was evaluated at (an evaluation off the grid, or past a seed's end, is left out).
    common = sorted(set.intersection(*(set(int(x) for x in t) for t, _, _ in per_seed)))
    rows = []
    for step in common:
        at = [list(t).index(step) for t, _, _ in per_seed]
        returns = np.array([r[k] for (_, r, _), k in zip(per_seed, at)])
        successes = np.array([s[k] for (_, _, s), k in zip(per_seed, at) if s is not None])
        spread = {f"eval_success_rate_{name}": (float(f(successes)) if successes.size else None)
                  for name, f in (("mean", np.mean), ("std", np.std), ("min", np.min), ("max", np.max))}
        rows.append({"variant": variant, "algorithm": algorithm, "timesteps": step, "seeds": len(per_seed),
                     **spread, "eval_return_mean": float(returns.mean()), "eval_return_std": float(returns.std()),
                     "eval_return_min": float(returns.min()), "eval_return_max": float(returns.max())})
    return rows


def baseline_returns(variant: str, config_dir: Path | None, eval_paths: list[str]) -> float:
    """The baseline controller's mean return on the evaluation paths under the variant's reward (a zero
    residual, with the variant's weights and bands): the line a learning curve is read against."""
    from deepsea_gym.env import DeepSeaMiningEnv

    kwargs = {k: v for k, v in variants(config_dir)[variant]["kwargs"].items()
              if k not in ("path", "randomize", "action_mode", "residual")}
    total = []
    for p in eval_paths:
        env = DeepSeaMiningEnv(path=p, action_mode="residual", config_dir=config_dir, **kwargs)
        env.reset(seed=0)
        ret, done = 0.0, False
        while not done:
            _, r, terminated, truncated, _ = env.step(np.zeros(4, np.float32))
            ret += r
            done = terminated or truncated
        total.append(ret)
    return float(np.mean(total))


def _success_rate(per_path: list[dict[str, Any]]) -> float:
    """Paths completed with no limit broken, over the paths (the variants' success criterion)."""
    return float(np.mean([bool(r["path_completed"]) and not r["limit_violations"] for r in per_path]))


def _evaluate(controller: str, folder: Path, random_paths: int, config_dir: Path | None,
              log: Callable[[str], None], children: _Children) -> dict[str, Any] | None:
    """``controller`` (baseline, or a run's model.zip) on modes I, II and the random paths, by ``deepsea
    compare`` in its own process (so evaluations run beside each other and beside training): compare's
    table entry with the success rate. Kept in ``folder`` and reused while newer than the model."""
    result_file = folder / "comparison.json"
    source = Path(controller)
    if result_file.is_file() and (not source.is_file() or result_file.stat().st_mtime >= source.stat().st_mtime):
        result = json.loads(result_file.read_text())
    else:
        if controller != "baseline" and not source.is_file():
            return None
        cmd = [
            sys.executable,
            "-m",
            "deepsea_gym",
            "compare",
            "--controllers",
            controller,
            "--random",
            str(random_paths),
            "--out",
            str(folder),
            "--quiet",
        ]
        if config_dir is not None:
            cmd[4:4] = ["--config-dir", str(config_dir)]
        folder.mkdir(parents=True, exist_ok=True)
        start = time.perf_counter()
        with open(folder / "compare.log", "w") as logfile:
            code = children.run(cmd, logfile)
        if code != 0:
            log(f"  evaluation of {controller} failed (exit {code}, see {folder / 'compare.log'})")
            return None
        result = json.loads(result_file.read_text())
        log(f"  evaluated {controller} in {time.perf_counter() - start:.0f} s")
    (entry,) = result["table"].values()
    (rows,) = result["per_path"].values()
    return {**entry, "success_rate": _success_rate(rows)}


def run_benchmark(out: Path, variants_: list[str] | None = None, algorithms: list[str] | None = None, seeds: int = 3,
                  timesteps: dict[str, int] | None = None, jobs: int = 1, config_dir: Path | None = None,
                  train: bool = True, random_paths: int = RANDOM_PATHS,
                  log: Callable[[str], None] = print) -> dict[str, Any]:
    known = benchmark_variants(config_dir)
    if not known:
        raise ConfigError(f"no variant has benchmark configs (train/benchmark/<variant>_ppo.toml and _sac.toml) in "
                          f"{config_dir or default_config_dir()}")
    from deepsea_gym.env import DEFAULT_TASK

    chosen = known if variants_ == ["all"] else variants_ or [DEFAULT_TASK]
    for v in chosen:
        if v not in known:
            raise ConfigError(f"--variants {v}: must be one of {', '.join(known)} (the variants with configs in "
                              "configs/train/benchmark/)")
    algorithms = algorithms or list(ALGORITHMS)
    for a in algorithms:
        if a not in ALGORITHMS:
            raise ConfigError(f"--algorithms {a}: must be one of {', '.join(ALGORITHMS)}")
    if seeds < 1:
        raise ConfigError(f"--seeds {seeds}: must be >= 1")
    if jobs < 1:
        raise ConfigError(f"--jobs {jobs}: must be >= 1")
    if random_paths < 0:
        raise ConfigError(f"--random-paths {random_paths}: must be >= 0")
    out.mkdir(parents=True, exist_ok=True)
    seed_list = list(range(seeds))
    tasks = [(v, a, s) for v in chosen for a in algorithms for s in seed_list]
    start = time.perf_counter()
    evaluations: dict[tuple[str, str, int], dict[str, Any] | None] = {}

    stopping = threading.Event()
    children = _Children()

    def job(task: tuple[str, str, int]) -> dict[str, Any]:
        """Train (unless --evaluate-only) and evaluate one run: the final model, not the best one, since the
        best is chosen on modes I and II, which the evaluation reports on. Once a run is stopped by a signal
        (Ctrl-C reaches every run), the set stops: no run is started or evaluated unfinished."""
        if stopping.is_set():
            return {"status": "interrupted"}
        outcome = (_train(*task, out, (timesteps or {}).get(task[1]), config_dir, log, children,
                          min(jobs, len(tasks))) if train
                   else {"status": "kept"})
        if outcome["status"] == "interrupted":
            stopping.set()
            return outcome
        run = run_folder(out, *task)
        evaluations[task] = _evaluate(str(run / MODEL), run / "evaluation", random_paths, config_dir, log, children)
        return outcome

    log(f"{'training and evaluating' if train else 'evaluating'} {len(tasks)} runs ({jobs} at once) -> {out / 'runs'}; "
        f"each final model and the baseline on modes I, II and {random_paths} seeded random paths")
    main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, children.forward) if main else None
    try:
        with ThreadPoolExecutor(max_workers=jobs) as pool:
            baseline_future = pool.submit(_evaluate, "baseline", out / "baseline", random_paths, config_dir, log,
                                          children)
            outcomes = list(pool.map(job, tasks))
            base_entry = baseline_future.result()
    finally:
        if main:
            signal.signal(signal.SIGTERM, previous)
    if stopping.is_set() or children.signalled:
        raise KeyboardInterrupt
    if base_entry is None:
        raise ConfigError(f"the baseline's evaluation failed: see {out / 'baseline' / 'compare.log'}")
    failed = [o for o in outcomes if o["status"].startswith("failed")]
    runs, curves, baselines = [], [], {}
    for v in chosen:
        # The learning curves' paths (the configs' [evaluation]; the same for both algorithms here).
        eval_paths = load_config(config_file(v, algorithms[0], config_dir)).eval_paths
        baselines[v] = baseline_returns(v, config_dir, eval_paths)
        for a in algorithms:
            curves += learning_curves(out, v, a, seed_list)
            for s in seed_list:
                run = run_folder(out, v, a, s)
                entry = evaluations.get((v, a, s))
                meta = json.loads((run / META).read_text()) if (run / META).is_file() else {}
                curve = meta.get("learning_curve_end") or [{}]
                runs.append({"variant": v, "algorithm": a, "seed": s, "timesteps": meta.get("timesteps"),
                             "wall_s": meta.get("wall_s"), "finished": meta.get("finished"),
                             "final_eval_return": curve[-1].get("eval_return_mean"),
                             **({"success_rate": entry["success_rate"], "completed": entry["completed"],
                                 "paths": entry["paths"], "limit_violations": entry["limit_violations"],
                                 **{k: entry[k] for k in FIGURES}} if entry else {})})
    summary = summarize(runs, base_entry)
    result = {"variants": chosen, "algorithms": algorithms, "seeds": seed_list, "paths": paths_for(random_paths),
              "baseline": base_entry, "baseline_eval_return": baselines, "runs": runs, "summary": summary,
              "failed_runs": failed, "wall_s": time.perf_counter() - start}
    write_json(result, out / "benchmark.json")
    _write_csv(out / "benchmark_runs.csv", runs)
    _write_csv(out / "benchmark_summary.csv", summary)
    _write_csv(out / "learning_curves.csv", curves, CURVE_COLUMNS)
    result["figure"] = str(figure(curves, baselines, out / "learning_curves.png"))
    if failed:
        log(f"{len(failed)} runs failed: " + "; ".join(o["status"] for o in failed))
    return result


def summarize(runs: list[dict[str, Any]], baseline: dict[str, Any]) -> list[dict[str, Any]]:
    """Per variant and algorithm: mean and standard deviation over the seeds of the success rate, the
    last evaluation return and every figure; the baseline's row first."""
    rows = [{"variant": "(any)", "algorithm": "baseline", "seeds": 1, "wall_s_mean": None,
             "success_rate_mean": baseline["success_rate"], "success_rate_std": 0.0,
             "final_eval_return_mean": None, "final_eval_return_std": None,
             **{f"{k}_mean": baseline[k] for k in FIGURES}, **{f"{k}_std": 0.0 for k in FIGURES}}]
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in runs:
        if r.get("success_rate") is not None:
            groups.setdefault((r["variant"], r["algorithm"]), []).append(r)
    for (v, a), rs in groups.items():
        row: dict[str, Any] = {"variant": v, "algorithm": a, "seeds": len(rs),
                               "wall_s_mean": float(np.mean([r["wall_s"] or 0.0 for r in rs]))}
        for key in ["success_rate", "final_eval_return"] + FIGURES:
            values = np.array([r[key] for r in rs if r.get(key) is not None], dtype=float)
            row[f"{key}_mean"] = float(values.mean()) if values.size else None
            row[f"{key}_std"] = float(values.std()) if values.size else None
        rows.append(row)
    return rows


def _write_csv(path: Path, rows: list[dict[str, Any]], columns: list[str] | None = None) -> None:
    columns = columns or list(dict.fromkeys(k for r in rows for k in r))
    with replacing(path) as tmp, open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=columns, restval="")
        w.writeheader()
        w.writerows(rows)


def figure(curves: list[dict[str, Any]], baselines: dict[str, float], path: Path) -> Path:
    """One column per variant: above, each algorithm's success rate on the configs' evaluation paths (mean over
    the seeds, min-max band); below, its evaluation return, with the baseline controller's return under the
    variant's reward (dashed)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    names = list(baselines)
    fig = Figure(figsize=(4.2 * max(len(names), 1), 6.4), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(2, max(len(names), 1), squeeze=False, sharex="col")
    for col, v in enumerate(names):
        top, bottom = axes[0][col], axes[1][col]
        for k, a in enumerate(ALGORITHMS):
            rows = [r for r in curves if r["variant"] == v and r["algorithm"] == a]
            if not rows:
                continue
            t = np.array([r["timesteps"] for r in rows]) / 1e3
            label = f"{a.upper()} (mean of {rows[0]['seeds']} seeds, min-max)"
            if rows[0]["eval_success_rate_mean"] is not None:
                top.plot(t, [100 * r["eval_success_rate_mean"] for r in rows], color=f"C{k}", label=label)
                top.fill_between(t, [100 * r["eval_success_rate_min"] for r in rows],
                                 [100 * r["eval_success_rate_max"] for r in rows], color=f"C{k}", alpha=0.2, lw=0)
            bottom.plot(t, [r["eval_return_mean"] for r in rows], color=f"C{k}", label=label)
            bottom.fill_between(t, [r["eval_return_min"] for r in rows], [r["eval_return_max"] for r in rows],
                                color=f"C{k}", alpha=0.2, lw=0)
        bottom.axhline(baselines[v], color="k", ls="--", lw=1, label="baseline controller")
        top.set_title(v, fontsize="medium")
        top.set_ylim(-3, 103)
        bottom.set_xlabel("env steps [thousands]")
        for ax in (top, bottom):
            ax.grid(True, alpha=0.3)
    axes[0][0].set_ylabel("success on the evaluation paths [%]")
    axes[1][0].set_ylabel("evaluation return (deterministic)")
    axes[0][0].legend(fontsize="small")
    axes[1][0].legend(fontsize="small")
    fig.savefig(path, dpi=110)
    return path


def format_table(result: dict[str, Any]) -> str:
    """The printed (and docs/benchmark.md) table: per variant and algorithm, mean ± std over the seeds."""
    lines = [
        f"| variant | algorithm | seeds | success ({len(result['paths'])} paths) | cross-track rms [m] | deflection "
        "max [deg] | "
        "hose long min [kN] | hose lat abs max [kN] | time mean [s] | training wall time per run [s] |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]

    def pm(row: dict[str, Any], key: str, scale: float = 1.0, digits: int = 2) -> str:
        m, s = row.get(f"{key}_mean"), row.get(f"{key}_std")
        if m is None:
            return "-"
        return f"{m * scale:.{digits}f} ± {s * scale:.{digits}f}" if s else f"{m * scale:.{digits}f}"

    for row in result["summary"]:
        wall = row.get("wall_s_mean")
        lines.append(
            f"| {row['variant']} | {row['algorithm']} | {row['seeds']} | {pm(row, 'success_rate', 100, 0)} % | "
            f"{pm(row, 'cross_track_rms_m')} | {pm(row, 'lift_deflection_max_deg')} | "
            f"{pm(row, 'hose_force_long_min_n', 1e-3)} | {pm(row, 'hose_force_lat_absmax_n', 1e-3)} | "
            f"{pm(row, 'time_s', 1, 0)} | {'-' if wall is None else f'{wall:.0f}'} |"
        )
    return "\n".join(lines)
