"""The ``deepsea`` command: run scenarios and coupled evaluations to CSV/JSON/PNG, benchmark, validate, run the demo.

Other packages add commands through one registration point, the ``deepsea.commands`` entry-point group
(the training package declares ``train``, ``compare``, ``bundle`` and ``benchmark`` in training/pyproject.toml), so this
package imports none of them. An entry's name is the command; its object has

- ``help``: one line for ``deepsea --help``;
- ``add_arguments(parser)``: the command's own arguments;
- ``takes_config_dir``: whether the CLI adds its ``--config-dir`` option (None when not given);
- ``run(args) -> int``: the exit code; bad input raises ConfigError (exit 2), a run that fails
  SimulationError (exit 1), printed as one line as for the commands here;
- optionally ``demo(out, config_dir)``: a step ``deepsea demo`` runs after the scenarios and the
  baseline's modes (the training part, skipped with ``--no-training``).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from . import INSTALL_TRAINING, ConfigError, SimulationError, _core, default_config_dir, simulate_to
from .outputs import comparison_table, evaluation_line, summary_line

PROG = "deepsea"


class CliError(Exception):
    """An error worth one line on stderr: ``deepsea: error: <message>``, exit ``code``."""

    def __init__(self, message: str, code: int) -> None:
        super().__init__(message)
        self.code = code


def run_one(scenario: Path, out_dir: Path, *, plot: bool, config_dir: Path | None, quiet: bool = False) -> str:
    """Simulate ``scenario`` into ``out_dir`` (CSV written as the run goes, summary, optional PNGs from
    the thinned series); return the summary line. On a terminal a bar shows the simulated time done and
    the wall time left."""
    from .progress import TimeProgress

    progress = TimeProgress(scenario.stem, quiet=quiet)
    try:
        run = simulate_to(scenario, out_dir, config_dir=config_dir, progress=progress)
    finally:
        progress.close()
    if plot:
        from . import plots  # matplotlib is imported only when figures are asked for

        plots.write_all(run.thinned, out_dir, scenario.stem)
    return summary_line(scenario.stem, run, out_dir)


def cmd_evaluate(args: argparse.Namespace) -> int:
    from .outputs import RunLock

    with RunLock(args.out, "deepsea evaluate"):
        return _evaluate(args)


def _evaluate(args: argparse.Namespace) -> int:
    from . import evaluate
    from .progress import PathProgress

    progress = PathProgress(f"mode {args.mode}", quiet=args.quiet) if args.controller == "baseline" else None
    try:
        summary = evaluate(args.mode, controller=args.controller, seed=args.seed, system=args.system,
                           config_dir=args.config_dir, out=args.out, plot=not args.no_plot, progress=progress,
                           frame_interval_s=args.frame_interval, video=args.video, html=args.html)
    finally:
        if progress is not None:
            progress.close()
    print(evaluation_line(summary, args.out))
    print(comparison_table(summary))
    print(views_line(summary.get("views", {})))
    return 0


def views_line(views: dict[str, str]) -> str:
    names = {"replay_record": "replay record", "replay_page": "replay page", "video": "video"}
    return "views: " + ("; ".join(f"{names.get(k, k)} {v}" for k, v in views.items()) or "none")


def cmd_sweep(args: argparse.Namespace) -> int:
    from . import sweep

    # --threads is the core's to check (the pool's rule); --num-cpus is Ray's size, checked here.
    if args.num_cpus is not None and not 1 <= args.num_cpus <= 4096:
        raise ConfigError(f"--num-cpus = {args.num_cpus}: must be 1 to 4096")
    use_ray = sweep_engine_is_ray(args)
    from .outputs import RunLock

    try:
        with RunLock(args.out, "deepsea sweep"):
            outcome = sweep.run(args.sweep_file, args.out, use_ray=use_ray, ray_address=args.ray_address,
                                num_cpus=args.num_cpus, threads=args.threads, config_dir=args.config_dir,
                                quiet=args.quiet)
    except KeyboardInterrupt:
        raise CliError(
            f"sweep stopped; the finished episodes are in {args.out / 'results.csv'}: run the same command to resume",
            130,
        ) from None
    print(sweep.summary_line(outcome))
    return 0


def sweep_engine_is_ray(args: argparse.Namespace) -> bool:
    """The sweep's engine: Ray when it is asked for (--ray-address, --num-cpus) or installed, this process
    otherwise (--no-ray, --threads, or no Ray), said on stderr when the choice was not the user's."""
    ray_asked = args.ray_address is not None or args.num_cpus is not None
    if args.no_ray or args.threads is not None:
        if ray_asked:
            given = "--ray-address" if args.ray_address is not None else "--num-cpus"
            raise ConfigError(f"{given} with {'--no-ray' if args.no_ray else '--threads'}: {given} is Ray's, "
                              "--no-ray and --threads run in this process; give one engine")
        return False
    try:
        import ray  # noqa: F401
    except ImportError:
        if ray_asked:
            require_ray("deepsea sweep", "or add --no-ray to run in this process")
        print("deepsea sweep: Ray is not installed, so the episodes run in this process on the rayon pool "
              "(pip install 'deepsea-gym[ray]' for Ray; --no-ray says so and quiets this line)", file=sys.stderr)
        return False
    return True


def require_ray(command: str, alternative: str = "") -> None:
    """A clear line instead of an ImportError when the ray extra is not installed."""
    try:
        import ray  # noqa: F401
    except ImportError:
        raise CliError(f"{command} runs on Ray, which is not installed: pip install 'deepsea-gym[ray]'"
                       f"{', ' + alternative if alternative else ''}", 2) from None


def cmd_view(args: argparse.Namespace) -> int:
    from .replay import PAGE_FILE, Replay, write_page, write_video

    replay = Replay.load(args.run_dir)
    views = {}
    if not args.no_page:
        views["replay_page"] = str(write_page(replay, args.out if args.out is not None else args.run_dir / PAGE_FILE))
    if args.video is not None:
        views["video"] = str(write_video(replay, args.video))
    print(f"{args.run_dir}: {len(replay)} frames, a frame every {replay.meta.get('frame_interval_s', 0):g} s; "
          + views_line(views))
    return 0


def cmd_simulate(args: argparse.Namespace) -> int:
    print(run_one(args.scenario, args.out, plot=args.plot, config_dir=args.config_dir, quiet=args.quiet))
    return 0


def discover_benchmark(name: str) -> Any:
    """The ``deepsea.benchmarks`` entry ``name`` (another package's benchmark, e.g. the training package's
    ``train``): an object with ``run(**arguments) -> dict`` and ``line(result) -> str``."""
    from importlib.metadata import entry_points

    found = [e for e in entry_points(group=BENCHMARKS_GROUP) if e.name == name]
    if not found:
        raise CliError(f"bench {name}: no package provides it (the training package does: {INSTALL_TRAINING})", 2)
    return found[0].load()


def cmd_bench(args: argparse.Namespace) -> int:
    config_dir = args.config_dir if args.config_dir is not None else default_config_dir()
    if args.component == "train":
        bench = discover_benchmark("train")
        result = bench.run(timesteps=args.timesteps, repeats=args.repeats, config_dir=config_dir,
                           config_spec=args.train_config)
        print(json.dumps(result) if args.json else bench.line(result))
        return 0
    if args.component == "soak":
        from .bench import bench_soak

        result = bench_soak(steps=args.steps if args.steps is not None else 1_000_000, config_dir=config_dir)
        if args.json:
            print(json.dumps(result))
        else:
            print(f"soak: {result['steps']} env steps of {result['num_envs']} randomised envs on random lanes in "
                  f"{result['wall_s']:.0f} s: {result['steps_per_s']:.0f} env-steps/s; resident memory "
                  f"{result['rss_mb_start']:.0f} -> {result['rss_mb_end']:.0f} MB, slope "
                  f"{result['rss_mb_per_100k_steps']:+.2f} MB per 100k steps; threads {result['threads_start']} -> "
                  f"{result['threads_end']}; {result['episodes_ended']} episodes ended, "
                  f"{result['simulations_failed']} simulations failed")
        return 0
    if args.component == "sweep":
        from .bench import bench_sweep

        require_ray("deepsea bench sweep")
        file = args.sweep_file if args.sweep_file is not None else config_dir / "sweeps" / "operation_modes.toml"
        result = bench_sweep(file, episodes=args.episodes, repeats=args.repeats, config_dir=config_dir)
        if args.json:
            print(json.dumps(result))
        else:
            print(
                f"sweep: {result['episodes']} episodes of {file.name}: in this process on {result['threads']} threads "
                f"{result['in_process_episodes_per_s']:.3f} episodes/s; on a local Ray of {result['ray_cpus']} CPUs "
                f"{result['ray_episodes_per_s']:.3f} episodes/s ({result['ray_engine']}); Ray / in-process "
                f"{result['ratio_ray_to_in_process']:.3f}; Ray's start {result['ray_start_s']:.1f} s, not counted; "
                f"tables identical: {result['tables_identical']} (fastest of {result['repeats']})"
            )
        return 0
    if args.component == "env":
        from .bench import bench_env

        result = bench_env(steps=args.steps if args.steps is not None else 100, config_dir=config_dir,
                           system=args.system)
        if args.json:
            print(json.dumps(result))
        else:
            for row in result["native"]:
                print(f"env: native vector env, {row['num_envs']:>2} envs on {result['threads']} threads: "
                      f"{row['steps_per_s']:7.0f} env-steps/s")
            print(f"env: native vector env, 16 envs on {result['threads']} threads, uniform random actions: "
                  f"{result['native_16_random_actions_steps_per_s']:7.0f} env-steps/s (the miner turning throughout), "
                  f"{result['random_over_straight_16']:.2f}x the straight tow's (system {result['system']}, miner "
                  f"integrator {result['miner_integrator']})")
            print(f"env: SB3 DummyVecEnv over the single env, 16 envs: {result['dummy_vec_env_16_steps_per_s']:7.0f} "
                  f"env-steps/s; native / dummy at 16: {result['ratio_16']:.1f}x "
                  f"(control step {result['control_dt_s']:g} s, {result['steps']} steps)")
            print(f"env: render() {result['render_ms_per_frame']:.1f} ms a frame (640 x 360)")
        return 0
    if args.component == "static":
        result = _core.bench_static(draws=args.draws, seed=args.seed, system=args.system,
                                    config_dir=str(config_dir))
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
        result = _core.bench_system(sim_duration_s=args.duration, batch_duration_s=args.batch_duration,
                                    system=args.system, config_dir=str(config_dir))
        if args.json:
            print(json.dumps(result))
        else:
            miner_steps = (f"dt {result['miner_dt_s']:g} s" if result["miner_step_tolerance_m_s"] == 0 else
                           f"steps {result['miner_min_dt_s']:g}-{result['miner_cruise_dt_s']:g} s at "
                           f"{result['miner_step_tolerance_m_s']:g} m/s")
            print(
                f"system: {result['sim_s_per_wall_s']:.0f} sim-s per wall-s ({result['components']}, "
                f"path {result['path']} from t = {result['warm_up_s']:.0f} s for {result['sim_duration_s']:.0f} s, "
                f"pipe dt {result['pipe_dt_s']:g} s, miner {miner_steps}, {result['miner_integrator']} "
                f"({result['miner_cruise_dt_s']:g} s cruising, {100 * result['miner_cruising_share']:.0f} % of "
                "steps), 1 thread)"
            )
            for row in result["batch"]:
                print(
                    f"  batch of {row['n']:>2} on {row['threads']} thread{'s' if row['threads'] != 1 else ' '}: "
                    f"{row['system_s_per_wall_s']:7.0f} system-s per wall-s "
                    f"({row['ratio_to_one_run_one_thread']:.2f}x one run on 1 thread, "
                    f"{row['ratio_to_same_batch_one_thread']:.2f}x this batch on 1 thread, "
                    f"{row['sim_duration_s']:.0f} s each)"
                )
            by_round = ", ".join(
                f"{r:.2f}x" for r in result["batch_64_on_2_threads_over_batch_64_on_1_thread_by_round"]
            )
            print(f"  batch of 64, 2 threads over 1, within each round of repeats: {by_round}")
        return 0
    if args.component == "pipe":
        result = _core.bench_pipe(sim_duration_s=args.duration, system=args.system,
                                  config_dir=str(config_dir))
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
        # Mode II, the longer of the two, also as a video and a replay page.
        views = {"video": out_dir / f"mode_{mode}.mp4", "html": True} if mode == "II" else {}
        summary = evaluate(mode, config_dir=config_dir, out=out_dir, **views)
        print(evaluation_line(summary, out_dir), flush=True)
        print(comparison_table(summary), flush=True)
        if views:
            print(views_line(summary["views"]), flush=True)
    if args.no_training:
        return 0
    steps = [command.demo for command in args.plugins.values() if hasattr(command, "demo")]
    if not steps:
        raise CliError(f"the demo's training part needs the training package: {INSTALL_TRAINING} "
                       "(or --no-training)", 2)
    for step in steps:
        step(args.out, config_dir)
    return 0


def cmd_validate(args: argparse.Namespace) -> int:
    from . import validation
    from .validation.report import summary_table

    from .outputs import check_out_folder
    from .progress import counted_lines

    check_out_folder(args.out)
    # Asked before any work: a report without its peer-code level must not pass for a whole one.
    if not args.skip_l2 and not validation.moordyn_available():
        raise ConfigError("deepsea validate: MoorDyn, the peer code of level L2, is not installed: "
                          "pip install 'moordyn>=2.7,<3' (the test extra has it), or --skip-l2 for L1 and L3 alone")

    # validation.run logs one line per level.
    with counted_lines(len(validation.LEVELS), description="validate", unit="level", quiet=args.quiet,
                       plain=lambda line: print(line, flush=True)) as log:
        report = validation.run(args.out, quick=args.quick, config_dir=args.config_dir, log=log, skip_l2=args.skip_l2)
    print(summary_table(report))
    print(f"-> {args.out / 'VALIDATION.md'}, validation.json ({report['wall_s']:.0f} s)")
    if report["failed"]:
        for r in report["failed"]:
            print(f"FAILED {r['level']} {r['case']}: {r['quantity']}: ours {r['ours']:.6g} vs {r['reference']:.6g} "
                  f"{r['unit']} ({r['error_kind']} error {r['error']:+.3g}, tolerance {r['tolerance']:.3g})",
                  file=sys.stderr)
        return 1
    return 0


COMMANDS_GROUP = "deepsea.commands"
BENCHMARKS_GROUP = "deepsea.benchmarks"
# Named only to say where they come from when they are missing (the one line `deepsea train` prints
# without the training package); the commands themselves are found in COMMANDS_GROUP.
TRAINING_COMMANDS = ("train", "compare", "bundle", "benchmark")


def discover_commands() -> dict[str, Any]:
    """The commands other packages declare in the ``deepsea.commands`` entry-point group, by name (sorted,
    so that ``deepsea --help`` lists them in one order)."""
    from importlib.metadata import entry_points

    found = {}
    for e in sorted(entry_points(group=COMMANDS_GROUP), key=lambda e: e.name):
        try:
            found[e.name] = e.load()
        except Exception as error:  # noqa: BLE001 - another package's import error must not stop this CLI
            # A package whose metadata is installed but whose code cannot be imported (a half-removed
            # install, a missing dependency): its commands are left out, with one line saying why.
            print(f"{PROG}: warning: command {e.name!r} from {e.value} is left out: "
                  f"{type(error).__name__}: {error}", file=sys.stderr)
    return found


def build_parser(plugins: dict[str, Any] | None = None) -> argparse.ArgumentParser:
    """The argument parser: this package's commands and ``plugins`` (by default those discovered)."""
    plugins = discover_commands() if plugins is None else plugins
    parser = argparse.ArgumentParser(
        prog=PROG, description="Deep-ocean mining system simulator and RL environment (deepsea-gym)."
    )
    parser.set_defaults(plugins=plugins)
    from . import __version__

    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    parser.add_argument("--verbose", action="store_true",
                        help="on an error with several problems, also list them one per line")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    config_help = ("the configs/ folder holding system/<name>.toml (default: $DEEPSEA_CONFIG_DIR, else found upward "
                   "from the scenario or the working directory, else the defaults packaged with deepsea-gym)")

    p = sub.add_parser("simulate", help="run one scenario file, write timeseries.csv and summary.json")
    p.add_argument("scenario", type=Path, metavar="SCENARIO.toml")
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="output folder (created)")
    p.add_argument("--plot", action="store_true", help="also write trajectory.png, speeds_slip.png, forces.png")
    p.add_argument("--quiet", action="store_true", help="no progress bar (there is none unless stderr is a terminal)")
    p.add_argument("--config-dir", type=Path, default=None, metavar="D", help=config_help)
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("bench", help="measure simulated seconds per wall-clock second")
    p.add_argument(
        "component",
        choices=["miner", "pipe", "system", "env", "static", "train", "soak", "sweep"],
        help="miner: the miner alone; pipe: ship + lift pipe + buffer + hose; system: all coupled, "
        "alone and in batches of 1, 8, 64 on 1 and 2 threads; env: the RL vector env against "
        "SB3's DummyVecEnv; static: the static start's convergence rate and time over random currents, "
        "miner positions and yaws; train: PPO end to end on a training config's native envs (--train-config) "
        "against a trivial numpy VecEnv (needs the training package); soak: a randomised 16-env vector env for "
        "--steps env steps (default 1e6): rate, memory slope, threads; sweep: --episodes of --sweep-file in this "
        "process and on a local Ray, episodes/s of each and their ratio",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a line")
    p.add_argument("--duration", type=float, default=600.0, metavar="S", help="simulated seconds (default 600)")
    p.add_argument("--steps", type=int, default=None, metavar="N",
                   help="env: steps per measurement (default 100); soak: env steps in all (default 1000000)")
    p.add_argument("--batch-duration", type=float, default=60.0, metavar="S",
                   help="system: simulated seconds of each batch run (default 60)")
    p.add_argument("--timesteps", type=int, default=20480, metavar="N",
                   help="train: PPO steps per run (default 20480: five rollouts of 16 x 256)")
    p.add_argument("--train-config", default="ppo", metavar="NAME|FILE",
                   help="train: the training config whose env and PPO are timed (default ppo, the default task's; "
                   "ppo_residual is the residual task's)")
    p.add_argument(
        "--repeats", type=int, default=3, metavar="N", help="train, sweep: runs of each, the fastest kept (default 3)"
    )
    p.add_argument("--draws", type=int, default=1000, metavar="N", help="static: random starts (default 1000)")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="static: seed of the draws (default 0)")
    p.add_argument("--sweep-file", type=Path, default=None, metavar="SWEEP.toml",
                   help="sweep: the sweep (default configs/sweeps/operation_modes.toml)")
    p.add_argument(
        "--episodes", type=int, default=48, metavar="N", help="sweep: episodes run by each engine (default 48)"
    )
    p.add_argument("--system", default="paper",
                   help="miner, pipe, system, env, static: the system config, a name or a file (default paper)")
    p.add_argument("--config-dir", type=Path, default=None, metavar="D", help=config_help)
    p.set_defaults(func=cmd_bench)

    p = sub.add_parser(
        "evaluate", help="drive the coupled system along a path; write timeseries.csv, summary.json, figures"
    )
    p.add_argument("--mode", required=True, metavar="I|II|random|PATH.toml",
                   help="mode I, mode II, the random lane generator's path for --seed, or a path file")
    p.add_argument(
        "--controller",
        default="baseline",
        metavar="baseline|pretrained|pretrained-direct|MODEL.zip",
        help="who drives: the baseline controller (default), a bundled policy (pretrained: the residual "
        "one; pretrained-direct: the path-following task's, which steers itself), or a trained SB3 model",
    )
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="output folder (created)")
    p.add_argument("--seed", type=int, default=0, metavar="N", help="seed of the random path (default 0)")
    p.add_argument("--system", default="paper", help="system config name or file (default paper)")
    p.add_argument("--no-plot", action="store_true", help="skip the PNG figures")
    p.add_argument("--quiet", action="store_true", help="no progress bar (there is none unless stderr is a terminal)")
    p.add_argument("--video", type=Path, default=None, metavar="FILE.mp4",
                   help="also record the run as a video, a frame every --frame-interval (needs the views extra)")
    p.add_argument("--html", action="store_true",
                   help="also write OUT/replay.html, the run in 3D with its plots, one file that opens offline")
    p.add_argument("--frame-interval", type=float, default=5.0, metavar="S",
                   help="simulated seconds between the frames of replay.npz, the video and the page (default 5)")
    p.add_argument("--config-dir", type=Path, default=None, metavar="D", help=config_help)
    p.set_defaults(func=cmd_evaluate)

    p = sub.add_parser(
        "sweep",
        help="a grid or sample of operation settings (paths, tow strategies, sediments, currents, "
        "seeds), every episode to its end; one row each in OUT/results.csv; resumable",
    )
    p.add_argument(
        "sweep_file",
        type=Path,
        metavar="SWEEP.toml",
        help="the sweep (configs/sweeps/operation_modes.toml shows the format)",
    )
    p.add_argument("--out", type=Path, required=True, metavar="DIR",
                   help="output folder (created); run the same command again to resume a sweep that was stopped")
    engine = p.add_mutually_exclusive_group()
    engine.add_argument(
        "--ray-address",
        default=None,
        metavar="ADDR",
        help="the Ray cluster to run on (ray://host:10001, or auto); default: a local Ray of --num-cpus",
    )
    engine.add_argument("--no-ray", action="store_true",
                        help="run in this process on the rayon pool (--threads), without Ray (the engine also "
                             "when --threads is given or Ray is not installed)")
    p.add_argument(
        "--num-cpus", type=int, default=None, metavar="N", help="the local Ray's CPUs (default: the machine's)"
    )
    p.add_argument(
        "--threads", type=int, default=None, metavar="N", help="--no-ray: worker threads (default: the machine's cores)"
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar (there is none unless stderr is a terminal)")
    p.add_argument("--config-dir", type=Path, default=None, metavar="D", help=config_help)
    p.set_defaults(func=cmd_sweep)

    p = sub.add_parser("view", help="the replay page (and a video) of a run deepsea evaluate wrote")
    p.add_argument(
        "run_dir", type=Path, metavar="RUN_DIR", help="a folder deepsea evaluate --out wrote (its replay.npz)"
    )
    p.add_argument("--out", type=Path, default=None, metavar="FILE.html", help="the page (default RUN_DIR/replay.html)")
    p.add_argument("--video", type=Path, default=None, metavar="FILE.mp4", help="also the video of the run's frames")
    p.add_argument("--no-page", action="store_true", help="only the video")
    p.set_defaults(func=cmd_view)

    for name, command in plugins.items():
        p = sub.add_parser(name, help=command.help)
        command.add_arguments(p)
        if command.takes_config_dir:
            p.add_argument("--config-dir", type=Path, default=None, metavar="D", help=config_help)
        p.set_defaults(func=command.run)

    p = sub.add_parser("validate", help="the validation report: closed forms (L1), MoorDyn (L2), the paper (L3); "
                                        "exit 1 if any row leaves its tolerance")
    p.add_argument("--out", type=Path, default=Path("out/validation"), metavar="DIR",
                   help="output folder for VALIDATION.md, validation.json and the PNGs (default out/validation)")
    p.add_argument("--quick", action="store_true", help="the quick subset (under a minute; what `make test` runs)")
    p.add_argument("--skip-l2", action="store_true",
                   help="leave out level L2 (MoorDyn); without it a missing MoorDyn is refused before the run")
    p.add_argument("--quiet", action="store_true", help="no progress bar (there is none unless stderr is a terminal)")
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


def resolve_paths(args: argparse.Namespace, argv: Sequence[str]) -> None:
    """Every path argument (a ``Path``-typed option) made absolute against the folder the command was run
    from, before anything else sees it (a Ray worker or a library that changes folder reads the same file);
    an empty one refused, as argparse would take it for the current folder."""
    def is_path(option: str) -> bool:
        value = getattr(args, option.lstrip("-").replace("-", "_"), None)
        return isinstance(value, Path) or (isinstance(value, list) and any(isinstance(v, Path) for v in value))

    for i, word in enumerate(argv):
        option, eq, value = word.partition("=")
        given = option if eq else argv[i - 1] if i else ""
        if given.startswith("--") and not (value if eq else word) and (eq or word == "") and is_path(given):
            raise ConfigError(f"{given} '': an empty path; give a folder or file ('.' for the current folder)")

    def absolute(value):
        return value.expanduser().absolute() if isinstance(value, Path) else value

    for name, value in vars(args).items():
        if isinstance(value, list):
            setattr(args, name, [absolute(v) for v in value])
        else:
            setattr(args, name, absolute(value))


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    plugins = discover_commands()
    if argv and argv[0] in TRAINING_COMMANDS and argv[0] not in plugins:
        print(f"{PROG}: error: {argv[0]!r} comes with the training package: {INSTALL_TRAINING}",
              file=sys.stderr)
        return 2
    args = build_parser(plugins).parse_args(argv)
    try:
        resolve_paths(args, argv)
        return args.func(args)
    except ConfigError as e:
        code, message = 2, str(e)
        if args.verbose and len(e.errors()) > 1:
            # The one line, then each problem on its own.
            message += "".join(f"\n  {r['message']}" for r in e.errors())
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
