"""The ``deepsea`` command: run scenarios and coupled evaluations to CSV/JSON/PNG, benchmark, validate, run the demo."""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from . import ConfigError, SimulationError, SimulationResult, _core, default_config_dir, simulate

PROG = "deepsea"


class CliError(Exception):
    """An error worth one line on stderr: ``deepsea: error: <message>``, exit ``code``."""

    def __init__(self, message: str, code: int) -> None:
        super().__init__(message)
        self.code = code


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
    with open(path, "w", encoding="utf-8", newline="\n") as f:
        f.write(",".join(res.columns) + "\n")
        for row in res.table().tolist():
            f.write(",".join(map(repr, row)) + "\n")


def write_summary_json(res: SimulationResult, scenario: Path, path: Path) -> None:
    summary = {
        "scenario": str(scenario),
        "samples": res.samples,
        "columns": {name: column_stats(res[name]) for name in res.columns},
        "config": res.config,
    }
    with open(path, "w", encoding="utf-8") as f:
        json.dump(summary, f, indent=2, allow_nan=False)
        f.write("\n")


def summary_line(name: str, res: SimulationResult, out_dir: Path) -> str:
    if res.samples == 0:
        return f"{name}: no samples -> {out_dir}"
    if "miner_x" not in res:
        return (f"{name}: {res['t'][-1]:.1f} s, {res.samples} samples, buffer ends at "
                f"({res['buffer_x'][-1]:.2f}, {res['buffer_y'][-1]:.2f}, {res['buffer_z'][-1]:.2f}) m, "
                f"deflection max {float(np.max(res['lift_deflection_deg'])):.2f} deg, top tension "
                f"{1e-3 * float(np.min(res['lift_top_tension'])):.0f}-{1e-3 * float(np.max(res['lift_top_tension'])):.0f} kN"
                + (f", hose end force vertical {1e-3 * float(np.mean(res['hose_force_vert'])):.1f} kN mean"
                   if "hose_force_vert" in res else "")
                + f" -> {out_dir}")
    x, y, t = res["miner_x"], res["miner_y"], res["t"]
    path_m = float(np.sum(np.hypot(np.diff(x), np.diff(y))))
    return (f"{name}: {t[-1]:.1f} s, {res.samples} samples, path {path_m:.1f} m, "
            f"end x {x[-1]:.2f} m y {y[-1]:.2f} m yaw {res['miner_yaw_deg'][-1]:.1f} deg, "
            f"max sinkage {1e3 * float(np.max(res['miner_sinkage'])):.1f} mm -> {out_dir}")


def run_one(scenario: Path, out_dir: Path, *, plot: bool, config_dir: Path | None) -> str:
    """Simulate ``scenario`` into ``out_dir`` (CSV, summary, optional PNGs); return the summary line."""
    res = simulate(scenario, config_dir=config_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    write_timeseries_csv(res, out_dir / "timeseries.csv")
    write_summary_json(res, scenario, out_dir / "summary.json")
    if plot:
        from . import plots  # matplotlib is imported only when figures are asked for

        plots.write_all(res, out_dir, scenario.stem)
    return summary_line(scenario.stem, res, out_dir)


def write_outputs(res: SimulationResult, summary: dict, out_dir: Path) -> None:
    """An evaluation's ``timeseries.csv`` and ``summary.json`` (the summary without its time series)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    write_timeseries_csv(res, out_dir / "timeseries.csv")
    plain = {k: v for k, v in summary.items() if k != "result"}
    with open(out_dir / "summary.json", "w", encoding="utf-8") as f:
        json.dump(plain, f, indent=2, allow_nan=False)
        f.write("\n")


def comparison_table(summary: dict) -> str:
    """The paper's reported values beside this run's, one line each."""
    lines = [f"{'quantity':<52} {'paper':>10} {'ours':>10} {'difference':>11}"]
    for row in summary["paper_comparison"]:
        scale, unit = (1e-3, "kN") if row["unit"] == "N" else (1.0, row["unit"])
        lines.append(f"{row['quantity']:<52} {scale * row['paper']:>7.1f} {unit:<2} {scale * row['ours']:>7.2f} {unit:<2} "
                     f"{scale * row['difference']:>+8.2f} {unit}")
    return "\n".join(lines)


def evaluation_line(summary: dict, out_dir: Path | None) -> str:
    v = summary["limit_violations"]
    broken = ", ".join(f"{x['limit']} at {x['time_s']:.0f} s" for x in v) or "none"
    return (f"{summary['path']} ({summary['controller']}): {summary['status']} in {summary['time_s']:.0f} s, "
            f"{summary['path_s_reached_m']:.0f} of {summary['path_length_m']:.0f} m; cross-track rms "
            f"{summary['cross_track_rms_m']:.2f} m max {summary['cross_track_max_m']:.2f} m; deflection max "
            f"{summary['lift_deflection_max_deg']:.2f} deg; hose force long {1e-3 * summary['hose_force_long_min_N']:.1f} to "
            f"{1e-3 * summary['hose_force_long_max_N']:.1f} kN, lat |max| {1e-3 * summary['hose_force_lat_absmax_N']:.1f} kN, "
            f"vert mean {1e-3 * summary['hose_force_vert_mean_N']:.1f} kN; limits broken: {broken}"
            + (f" -> {out_dir}" if out_dir is not None else ""))


def cmd_evaluate(args: argparse.Namespace) -> int:
    from . import evaluate

    if args.seed < 0:
        raise CliError(f"--seed {args.seed}: must be an integer >= 0", 2)
    config_dir = args.config_dir if args.config_dir is not None else default_config_dir()
    if args.controller == "baseline":
        summary = evaluate(args.mode, controller=args.controller, seed=args.seed, system=args.system,
                           config_dir=config_dir, out=args.out, plot=not args.no_plot)
    else:
        _training()
        from deepsea_training.evaluate import evaluate_to

        if args.system != "paper":
            raise CliError("--system: a trained controller is evaluated on the system it was trained on (paper)", 2)
        summary = evaluate_to(args.controller, args.mode, args.out, seed=args.seed, plot=not args.no_plot,
                              config_dir=config_dir)
    print(evaluation_line(summary, args.out))
    print(comparison_table(summary))
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    _training()
    from deepsea_training.compare import compare, format_table

    if args.random < 0:
        raise CliError(f"--random {args.random}: must be >= 0", 2)
    if args.first_random < 0:
        raise CliError(f"--first-random {args.first_random}: must be >= 0", 2)
    config_dir = args.config_dir if args.config_dir is not None else default_config_dir()
    result = compare(args.controllers, random_paths=args.random, out=args.out, config_dir=config_dir,
                     log=lambda line: print(line, flush=True), first_random=args.first_random)
    print(format_table(result))
    print(f"-> {args.out}/comparison.csv, comparison.json, comparison.png")
    return 0


def cmd_bundle(args: argparse.Namespace) -> int:
    _training()
    from deepsea_training.bundle import bundle

    kwargs = {} if args.into is None else {"into": args.into}
    meta = bundle(str(args.model), args.why, **kwargs)
    print(f"bundled {meta['bundled_from']} ({meta['bundled_model_timesteps']} steps)"
          + ("" if args.into is None else f" into {args.into}"))
    return 0


def _training():
    try:
        import deepsea_training
    except ImportError:
        raise CliError("the training package is not installed: run `make build` (it installs training/ too)", 2) from None
    return deepsea_training


def cmd_train(args: argparse.Namespace) -> int:
    _training()
    from deepsea_training import config, train

    cfg = config.load(args.config, timesteps=args.timesteps)
    out = args.out if args.out is not None else Path("runs") / Path(args.config).stem
    meta = train.train(cfg, out, resume=args.resume, progress_bar=not args.no_progress_bar)
    end = meta["learning_curve_end"][-1] if meta["learning_curve_end"] else None
    print(f"trained {meta['algorithm']} for {meta['timesteps']} steps in {meta['wall_s']:.0f} s -> {out}"
          + (f"; last evaluation at {end['timesteps']} steps: return {end['eval_return_mean']:.1f}" if end else ""))
    return 0


def cmd_simulate(args: argparse.Namespace) -> int:
    print(run_one(args.scenario, args.out, plot=args.plot, config_dir=args.config_dir))
    return 0


def bench_env(steps: int = 100, config_dir: Path | None = None) -> dict:
    """Env-steps per second of the native vector env at 1, 16 and 64 envs, and of SB3's DummyVecEnv over
    the single env at 16, in this one call, on mode I with the tracks and the ship at half speed ahead
    (a straight tow: no episode ends, so no reset is timed); each the fastest of 3 repeats."""
    import time

    from stable_baselines3.common.vec_env import DummyVecEnv

    from .env import DeepSeaMiningEnv
    from .vector import DeepSeaMiningVecEnv, _threads

    if steps < 1:
        raise CliError(f"--steps {steps}: must be >= 1", 2)
    kwargs = {"path": "mode_I", "config_dir": config_dir}

    def timed(venv, n: int) -> float:
        # The fastest of 3 repeats from the same reset, as `bench system`: this machine's wall times vary.
        action = np.tile(np.array([0.5, 0.5, 0.5, 0.0], np.float32), (n, 1))
        best = 0.0
        for _ in range(3):
            venv.seed(0)
            venv.reset()
            start = time.perf_counter()
            for _ in range(steps):
                venv.step(action)
            best = max(best, n * steps / (time.perf_counter() - start))
        return best

    native = []
    for n in (1, 16, 64):
        native.append({"num_envs": n, "steps_per_s": timed(DeepSeaMiningVecEnv(n, seed=0, **kwargs), n)})
    dummy = timed(DummyVecEnv([lambda: DeepSeaMiningEnv(**kwargs) for _ in range(16)]), 16)
    n16 = next(r["steps_per_s"] for r in native if r["num_envs"] == 16)
    return {"target": "env", "native": native, "dummy_vec_env_16_steps_per_s": dummy, "ratio_16": n16 / dummy,
            "threads": _threads(None), "control_dt_s": 1.0, "steps": steps}


def cmd_bench(args: argparse.Namespace) -> int:
    if not (math.isfinite(args.duration) and args.duration > 0):
        raise CliError(f"--duration {args.duration}: must be a positive number of seconds", 2)
    config_dir = args.config_dir if args.config_dir is not None else default_config_dir()
    if args.component == "env":
        result = bench_env(steps=int(args.steps), config_dir=config_dir)
        if args.json:
            print(json.dumps(result))
        else:
            for row in result["native"]:
                print(f"env: native vector env, {row['num_envs']:>2} envs on {result['threads']} threads: "
                      f"{row['steps_per_s']:7.0f} env-steps/s")
            print(f"env: SB3 DummyVecEnv over the single env, 16 envs: {result['dummy_vec_env_16_steps_per_s']:7.0f} "
                  f"env-steps/s; native / dummy at 16: {result['ratio_16']:.1f}x "
                  f"(control step {result['control_dt_s']:g} s, {result['steps']} steps)")
        return 0
    if args.component == "static":
        if args.draws < 1:
            raise CliError(f"--draws {args.draws}: must be >= 1", 2)
        if args.seed < 0:
            raise CliError(f"--seed {args.seed}: must be >= 0", 2)
        result = json.loads(_core.bench_static(draws=args.draws, seed=args.seed, system=args.system,
                                               config_dir=str(config_dir)))
        if args.json:
            print(json.dumps(result))
        else:
            r = result["ranges"]
            print(f"static: {result['converged_count']} of {result['draws']} starts converged "
                  f"({100 * result['converged_fraction']:.1f} %), median {1e3 * result['median_solve_s']:.0f} ms, "
                  f"95th percentile {1e3 * result['p95_solve_s']:.0f} ms, max {1e3 * result['max_solve_s']:.0f} ms "
                  f"(seed {result['seed']}; current {r['surface_speed_m_s'][1]:g} m/s at the surface, "
                  f"{r['bottom_speed_m_s'][1]:g} m/s at the seafloor, any direction, turning up to "
                  f"{r['turn_with_depth_deg'][1]:g} deg with depth; miner {r['ship_to_miner_m'][0]:g}-"
                  f"{r['ship_to_miner_m'][1]:g} m from the ship, any bearing and yaw; 1 thread)")
            for f in result["failures"][:3]:
                print(f"  draw {f['draw']}: {f['error']}")
        return 0
    if args.component == "system":
        if not (math.isfinite(args.batch_duration) and args.batch_duration > 0):
            raise CliError(f"--batch-duration {args.batch_duration}: must be a positive number of seconds", 2)
        result = json.loads(_core.bench_system(sim_duration_s=args.duration, batch_duration_s=args.batch_duration,
                                               system=args.system, config_dir=str(config_dir)))
        if args.json:
            print(json.dumps(result))
        else:
            print(f"system: {result['sim_s_per_wall_s']:.0f} sim-s per wall-s ({result['components']}, "
                  f"path {result['path']} from t = {result['warm_up_s']:.0f} s for {result['sim_duration_s']:.0f} s, "
                  f"pipe dt {result['pipe_dt_s']:g} s, miner dt {result['miner_dt_s']:g} s, 1 thread)")
            for row in result["batch"]:
                print(f"  batch of {row['n']:>2} on {row['threads']} thread{'s' if row['threads'] != 1 else ' '}: "
                      f"{row['system_s_per_wall_s']:7.0f} system-s per wall-s "
                      f"({row['ratio_to_one_run_one_thread']:.2f}x one run on 1 thread, {row['sim_duration_s']:.0f} s each)")
        return 0
    if args.component == "pipe":
        result = json.loads(_core.bench_pipe(sim_duration_s=args.duration, system=args.system,
                                             config_dir=str(config_dir)))
        detail = (f"{result['components']}, {result['lift_pipe_elements']} lift-pipe and "
                  f"{result['hose_elements']} hose elements, "
                  f"dt {result['dt_s']:g} s, static solve {1e3 * result['static_solve_s']:.1f} ms; "
                  f"{result['ratio_to_explicit_baseline']:.0f}x the explicit 0.25 ms baseline at "
                  f"{result['explicit_baseline_sim_s_per_wall_s']:.1f} sim-s per wall-s")
    else:
        result = _core.bench_miner(sim_duration_s=args.duration, system=args.system, config_dir=str(config_dir))
        detail = f"dt {result['dt_s']:g} s, {result['elements_per_track']} elements/track"
    if args.json:
        print(json.dumps(result))
    else:
        threads = result["threads"]
        print(f"{args.component}: {result['sim_s_per_wall_s']:.0f} sim-s per wall-s "
              f"({detail}, {threads} thread{'s' if threads != 1 else ''})")
    return 0


def cmd_demo(args: argparse.Namespace) -> int:
    config_dir = args.config_dir if args.config_dir is not None else default_config_dir()
    scenarios = sorted((config_dir / "scenarios").glob("*.toml"))
    if not scenarios:
        raise CliError(f"no scenarios in {str(config_dir / 'scenarios')!r}", 2)
    for scenario in scenarios:
        print(run_one(scenario, args.out / scenario.stem, plot=True, config_dir=args.config_dir), flush=True)
    from . import evaluate

    for mode in ("I", "II"):
        out_dir = args.out / f"mode_{mode}_baseline"
        summary = evaluate(mode, config_dir=config_dir, out=out_dir)
        print(evaluation_line(summary, out_dir), flush=True)
        print(comparison_table(summary), flush=True)
    if args.no_training:
        return 0
    _training()
    from deepsea_training import config as train_config
    from deepsea_training import train
    from deepsea_training.compare import compare, format_table
    from deepsea_training.evaluate import evaluate_to

    for mode in ("I", "II"):
        out_dir = args.out / f"mode_{mode}_pretrained"
        summary = evaluate_to("pretrained", mode, out_dir, config_dir=config_dir)
        print(evaluation_line(summary, out_dir), flush=True)
    demo_config = config_dir / "train" / "demo.toml"
    print(f"short training run ({demo_config}) -> {args.out / 'train_demo'}", flush=True)
    meta = train.train(train_config.load(demo_config), args.out / "train_demo")
    print(f"trained {meta['algorithm']} for {meta['timesteps']} steps in {meta['wall_s']:.0f} s", flush=True)
    print("comparing baseline and pretrained on modes I, II and 20 seeded random paths:", flush=True)
    result = compare(["baseline", "pretrained"], random_paths=20, out=args.out / "comparison",
                     config_dir=config_dir, log=lambda line: print(line, flush=True))
    print(format_table(result), flush=True)
    print(f"-> {args.out / 'comparison'}", flush=True)
    return 0


def cmd_validate(args: argparse.Namespace) -> int:
    from . import validation
    from .validation.report import summary_table

    if args.out.exists() and not args.out.is_dir():
        raise CliError(f"--out {str(args.out)!r}: is a file, must be a folder (created if missing)", 2)
    config_dir = args.config_dir if args.config_dir is not None else default_config_dir()
    report = validation.run(args.out, quick=args.quick, config_dir=config_dir,
                            log=lambda line: print(line, flush=True))
    print(summary_table(report))
    print(f"-> {args.out / 'VALIDATION.md'}, validation.json ({report['wall_s']:.0f} s)")
    if report["failed"]:
        for r in report["failed"]:
            print(f"FAILED {r['level']} {r['case']}: {r['quantity']}: ours {r['ours']:.6g} vs {r['reference']:.6g} "
                  f"{r['unit']} ({r['error_kind']} error {r['error']:+.3g}, tolerance {r['tolerance']:.3g})",
                  file=sys.stderr)
        return 1
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog=PROG, description="Seafloor tracked-miner simulator (deepsea-gym).")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    config_help = "the configs/ folder holding system/<name>.toml (default: found from the scenario or repo)"

    p = sub.add_parser("simulate", help="run one scenario file, write timeseries.csv and summary.json")
    p.add_argument("scenario", type=Path, metavar="SCENARIO.toml")
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="output folder (created)")
    p.add_argument("--plot", action="store_true", help="also write trajectory.png, speeds_slip.png, forces.png")
    p.add_argument("--config-dir", type=Path, default=None, metavar="D", help=config_help)
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("bench", help="measure simulated seconds per wall-clock second")
    p.add_argument("component", choices=["miner", "pipe", "system", "env", "static"],
                   help="miner: the miner alone; pipe: ship + lift pipe + buffer + hose; system: all coupled, "
                        "alone and in batches of 1, 8, 64 on 1 and 2 threads; env: the RL vector env against "
                        "SB3's DummyVecEnv; static: the static start's convergence rate and time over random currents, "
                        "miner positions and yaws")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a line")
    p.add_argument("--duration", type=float, default=600.0, metavar="S", help="simulated seconds (default 600)")
    p.add_argument("--steps", type=int, default=100, metavar="N", help="env: steps per measurement (default 100)")
    p.add_argument("--batch-duration", type=float, default=60.0, metavar="S",
                   help="system: simulated seconds of each batch run (default 60)")
    p.add_argument("--draws", type=int, default=1000, metavar="N", help="static: random starts (default 1000)")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="static: seed of the draws (default 0)")
    p.add_argument("--system", default="paper", help="system config name (default paper)")
    p.add_argument("--config-dir", type=Path, default=None, metavar="D", help=config_help)
    p.set_defaults(func=cmd_bench)

    p = sub.add_parser("evaluate", help="drive the coupled system along a path; write timeseries.csv, summary.json, figures")
    p.add_argument("--mode", required=True, metavar="I|II|random|PATH.toml",
                   help="mode I, mode II, the random lane generator's path for --seed, or a path file")
    p.add_argument("--controller", default="baseline", metavar="baseline|pretrained|MODEL.zip",
                   help="who drives: the baseline controller (default), the bundled policy, or a trained SB3 model")
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="output folder (created)")
    p.add_argument("--seed", type=int, default=0, metavar="N", help="seed of the random path (default 0)")
    p.add_argument("--system", default="paper", help="system config name or file (default paper)")
    p.add_argument("--no-plot", action="store_true", help="skip the PNG figures")
    p.add_argument("--config-dir", type=Path, default=None, metavar="D", help=config_help)
    p.set_defaults(func=cmd_evaluate)

    p = sub.add_parser("compare", help="controllers side by side on modes I, II and seeded random paths")
    p.add_argument("--controllers", nargs="+", default=["baseline", "pretrained"], metavar="C",
                   help="baseline, pretrained or MODEL.zip (default: baseline pretrained)")
    p.add_argument("--random", type=int, default=20, metavar="N", help="seeded random paths 0..N-1 (default 20)")
    p.add_argument("--first-random", type=int, default=0, metavar="K",
                   help="start the random seeds at K: K..K+N-1 (default 0; e.g. 100 to choose among checkpoints "
                        "on paths other than the reported ones)")
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="output folder (created)")
    p.add_argument("--config-dir", type=Path, default=None, metavar="D", help=config_help)
    p.set_defaults(func=cmd_compare)

    p = sub.add_parser("bundle", help="make a trained model the bundled policy (--controller pretrained)")
    p.add_argument("model", type=Path, metavar="MODEL.zip", help="a run's model.zip, best/best_model.zip or a checkpoint")
    p.add_argument("--why", required=True, metavar="TEXT", help="how it was chosen (kept in its meta.json)")
    p.add_argument("--into", type=Path, default=None, metavar="DIR",
                   help="folder to write (default: training/policies/pretrained)")
    p.set_defaults(func=cmd_bundle)

    p = sub.add_parser("train", help="train PPO or SAC on the native vector env (code in training/)")
    p.add_argument("--config", type=Path, required=True, metavar="TRAIN.toml", help="e.g. configs/train/ppo.toml")
    p.add_argument("--timesteps", type=int, default=None, metavar="N", help="override the config's timesteps")
    p.add_argument("--out", type=Path, default=None, metavar="DIR", help="run folder (default runs/<config name>)")
    p.add_argument("--resume", action="store_true", help="continue the run in --out from its model.zip")
    p.add_argument("--no-progress-bar", action="store_true", help="no progress bar (logs only)")
    p.set_defaults(func=cmd_train)

    p = sub.add_parser("validate", help="the validation report: closed forms (L1), MoorDyn (L2), the paper (L3); "
                                        "exit 1 if any row leaves its tolerance")
    p.add_argument("--out", type=Path, default=Path("out/validation"), metavar="DIR",
                   help="output folder for VALIDATION.md, validation.json and the PNGs (default out/validation)")
    p.add_argument("--quick", action="store_true", help="the quick subset (under a minute; what `make test` runs)")
    p.add_argument("--config-dir", type=Path, default=None, metavar="D", help=config_help)
    p.set_defaults(func=cmd_validate)

    p = sub.add_parser("demo", help="every scenario, modes I and II with the baseline and the bundled policy, a "
                                    "short training run and the comparison table, into OUT/")
    p.add_argument("--out", type=Path, default=Path("out"), metavar="DIR", help="output folder (default out)")
    p.add_argument("--no-training", action="store_true",
                   help="only the scenarios and the baseline's modes (no policy, training or comparison)")
    p.add_argument("--config-dir", type=Path, default=None, metavar="D", help=config_help)
    p.set_defaults(func=cmd_demo)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except ConfigError as e:
        code, message = 2, str(e)
    except SimulationError as e:
        code, message = 1, str(e)
    except CliError as e:
        code, message = e.code, str(e)
    except OSError as e:
        code, message = 1, str(e)
    print(f"{PROG}: error: {message}", file=sys.stderr)
    return code


if __name__ == "__main__":
    sys.exit(main())
