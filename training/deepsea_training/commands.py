"""The ``deepsea`` subcommands of this package (``train``, ``compare``, ``bundle``) and its part of
``deepsea demo``. They reach the ``deepsea`` command through the ``deepsea.commands`` entry-point group
(training/pyproject.toml), the one registration point the CLI discovers (deepsea_gym/cli.py says the
protocol): deepsea_gym never imports this package.

Bad arguments raise ConfigError, which the CLI prints as one line and exits 2, as its own commands do."""

from __future__ import annotations

import argparse
from pathlib import Path

from deepsea_gym import ConfigError
from deepsea_gym.outputs import evaluation_line


def _log(line: str) -> None:
    print(line, flush=True)


def bundled_controllers() -> list[str]:
    """The baseline and every bundled policy that holds a model: what compare and the demo set side by side."""
    from . import BUNDLED
    from .run_files import MODEL

    return ["baseline"] + [name for name, folder in BUNDLED.items() if (folder / MODEL).is_file()]


class Train:
    help = "train PPO or SAC (SB3), or RLlib's PPO on Ray, on the native vector env (code in training/)"
    takes_config_dir = False

    def add_arguments(self, p: argparse.ArgumentParser) -> None:
        # A str, not a Path: a name is looked up below, a file made absolute here (the CLI makes Path arguments
        # absolute, which would turn a name into a path).
        p.add_argument("--config", required=True, metavar="TRAIN.toml|NAME",
                       help="a training config file, or the name of one in the configs' train/ folder (ppo, sac, demo)")
        p.add_argument("--timesteps", type=int, default=None, metavar="N", help="override the config's timesteps")
        p.add_argument("--seed", type=int, default=None, metavar="N", help="override the config's seed")
        p.add_argument("--env-threads", type=int, default=None, metavar="N",
                       help="override the config's env_threads (SB3 configs; the trajectories are the same bits on "
                            "any count)")
        p.add_argument("--out", type=Path, default=None, metavar="DIR", help="run folder (default runs/<config name>)")
        p.add_argument("--resume", action="store_true",
                       help="continue the run in --out: an unfinished one to its planned steps (from its model.zip, "
                            "or its newest checkpoint if further on), a finished one for --timesteps more")
        p.add_argument(
            "--overwrite",
            action="store_true",
            help="replace the run in --out (its model, statistics, meta, curve, best/, checkpoints/, eval/, tb/)",
        )
        p.add_argument("--init", default=None, metavar="MODEL",
                       help="start from a trained model's weights and observation statistics (a run folder, its "
                            "model.zip, a best model or checkpoint, or a bundled policy's name) instead of a fresh "
                            "network: fine-tuning, with this config's env, reward and hyperparameters but net_arch")
        p.add_argument("--no-progress-bar", action="store_true", help="no progress bar (logs only)")
        p.add_argument("--evaluate-checkpoints", action="store_true",
                       help="no training: evaluate the checkpoints of the run in --out at steps its evaluations "
                            "lack (as its evaluation callback does) and write them into its learning curve")
        p.add_argument(
            "--ray-address",
            default=None,
            metavar="ADDR",
            help="rllib_ppo configs: the Ray cluster to run on (default: a local Ray of the config's [ray] size)",
        )

    def run(self, args: argparse.Namespace) -> int:
        from . import config, train

        source = config.locate(args.config)
        cfg = config.load(source, timesteps=args.timesteps, seed=args.seed, env_threads=args.env_threads)
        out = args.out if args.out is not None else Path("runs") / Path(args.config).stem
        if cfg.algorithm == config.RLLIB_ALGORITHM:
            from . import rllib

            if args.resume:
                raise ConfigError("--resume: not offered for rllib_ppo runs yet (start again with --overwrite)")
            meta = rllib.train(cfg, out, ray_address=args.ray_address, overwrite=args.overwrite, log=_log)
            print(f"trained {meta['algorithm']} for {meta['timesteps']} steps in {meta['wall_s']:.0f} s "
                  f"({meta['env_steps_per_s']:.0f} env-steps/s) -> {out}")
            return 0
        if args.ray_address is not None:
            raise ConfigError(f"--ray-address {args.ray_address}: only for rllib_ppo configs (this is {cfg.algorithm})")
        if args.evaluate_checkpoints:
            if not (out / "checkpoints").is_dir():
                raise ConfigError(f"--evaluate-checkpoints: {str(out)!r} holds no checkpoints/ folder")
            done = train.evaluate_checkpoints(cfg, out, log=_log)
            print(
                f"evaluated {len(done)} checkpoints -> {out / 'eval' / 'evaluations.npz'}, {out / 'learning_curve.csv'}"
            )
            return 0
        meta = train.train(cfg, out, resume=args.resume, overwrite=args.overwrite,
                           progress_bar=not args.no_progress_bar, init=args.init)
        end = meta["learning_curve_end"][-1] if meta["learning_curve_end"] else None
        if meta["interrupted"]:
            print(f"stopped by {meta['interrupted']} at {meta['timesteps']} of {meta['target_timesteps']} steps; "
                  f"saved -> {out} (deepsea train --config {args.config} --out {out} --resume continues it)")
            # The shell's code for a process ended by that signal (128 + its number).
            import signal

            return 128 + int(signal.Signals[meta["interrupted"]])
        print(f"trained {meta['algorithm']} for {meta['timesteps']} steps in {meta['wall_s']:.0f} s -> {out}"
              + (f"; last evaluation at {end['timesteps']} steps: return {end['eval_return_mean']:.1f}" if end else ""))
        return 0

    def demo(self, out: Path, config_dir: Path) -> None:
        """The demo's training part: the bundled policies on modes I and II, a short training run, and the
        baseline and the bundled policies compared on modes I, II and 20 seeded random paths."""
        from . import config, train
        from .compare import compare, format_table
        from .evaluate import evaluate_to

        for name in bundled_controllers()[1:]:
            for mode in ("I", "II"):
                out_dir = out / f"mode_{mode}_{name.replace('-', '_')}"
                summary = evaluate_to(name, mode, out_dir, config_dir=config_dir)
                _log(evaluation_line(summary, out_dir))
        demo_config = config_dir / "train" / "demo.toml"
        _log(f"short training run ({demo_config}) -> {out / 'train_demo'}")
        # The demo's own folder: a second demo replaces its run.
        meta = train.train(config.load(demo_config), out / "train_demo", overwrite=True)
        _log(f"trained {meta['algorithm']} for {meta['timesteps']} steps in {meta['wall_s']:.0f} s")
        controllers = bundled_controllers()
        _log(f"comparing {', '.join(controllers)} on modes I, II and 20 seeded random paths:")
        result = compare(controllers, random_paths=20, out=out / "comparison", config_dir=config_dir, log=_log)
        _log(format_table(result))
        _log(f"-> {out / 'comparison'}")


class Compare:
    help = "controllers side by side on modes I, II and seeded random paths"
    takes_config_dir = True

    def add_arguments(self, p: argparse.ArgumentParser) -> None:
        p.add_argument("--controllers", nargs="+", default=None, metavar="C",
                       help="baseline, pretrained, pretrained-direct or MODEL.zip (default: the baseline and every "
                            "bundled policy)")
        p.add_argument("--random", type=int, default=20, metavar="N", help="seeded random paths 0..N-1 (default 20)")
        p.add_argument("--first-random", type=int, default=0, metavar="K",
                       help="start the random seeds at K: K..K+N-1 (default 0; e.g. 100 to choose among checkpoints "
                            "on paths other than the reported ones)")
        p.add_argument("--out", type=Path, required=True, metavar="DIR", help="output folder (created)")
        p.add_argument(
            "--quiet", action="store_true", help="no progress bar (there is none unless stderr is a terminal)"
        )

    def run(self, args: argparse.Namespace) -> int:
        from deepsea_gym.progress import counted_lines

        from .compare import compare, format_table

        from deepsea_gym.outputs import check_out_folder

        check_out_folder(args.out)
        if args.random < 0:
            raise ConfigError(f"--random {args.random}: must be >= 0")
        if args.first_random < 0:
            raise ConfigError(f"--first-random {args.first_random}: must be >= 0")
        controllers = args.controllers or bundled_controllers()
        # compare logs one line per run (modes I and II and the random paths, for each controller).
        with counted_lines(len(controllers) * (2 + args.random), description="compare", unit="run",
                           quiet=args.quiet, plain=_log) as log:
            result = compare(controllers, random_paths=args.random, out=args.out, config_dir=args.config_dir,
                             log=log, first_random=args.first_random)
        print(format_table(result))
        print(f"-> {args.out}/comparison.csv, comparison.json, comparison.png")
        return 0


class Bundle:
    help = "make a trained model a bundled policy (--controller pretrained or pretrained-direct)"
    takes_config_dir = False

    def add_arguments(self, p: argparse.ArgumentParser) -> None:
        p.add_argument(
            "model", type=Path, metavar="MODEL.zip", help="a run's model.zip, best/best_model.zip or a checkpoint"
        )
        p.add_argument("--why", required=True, metavar="TEXT", help="how it was chosen (kept in its meta.json)")
        p.add_argument("--as", dest="name", default="pretrained", choices=["pretrained", "pretrained-direct"],
                       help="the controller name it is bundled as (default pretrained: the residual policy; "
                            "pretrained-direct: the path-following task's policy, which steers itself)")
        p.add_argument("--into", type=Path, default=None, metavar="DIR",
                       help="folder to write (default: the package's policies/<name>, in a checkout under "
                            "training/deepsea_training/policies/)")

    def run(self, args: argparse.Namespace) -> int:
        from .bundle import bundle

        from . import BUNDLED

        kwargs = {"into": BUNDLED[args.name] if args.into is None else args.into}
        meta = bundle(str(args.model), args.why, **kwargs)
        print(f"bundled {meta['bundled_from']} ({meta['bundled_model_timesteps']} steps)"
              + ("" if args.into is None else f" into {args.into}"))
        return 0


class Benchmark:
    help = "the reference results: PPO and SAC on each registered variant over seeds (configs/train/benchmark/)"
    takes_config_dir = False

    def add_arguments(self, p: argparse.ArgumentParser) -> None:
        p.add_argument("--variants", nargs="+", default=None, metavar="ID",
                       help="variant ids without the deepsea_gym/ namespace, or all (every one with configs in "
                            "configs/train/benchmark/; default: the default task, DeepSeaPathFollowingYawRate-v0)")
        p.add_argument("--algorithms", nargs="+", default=None, metavar="A", help="ppo and/or sac (default both)")
        p.add_argument(
            "--seeds", type=int, default=3, metavar="N", help="seeds 0..N-1 per variant and algorithm (default 3)"
        )
        p.add_argument("--timesteps", type=int, default=None, metavar="N",
                       help="every new run's steps instead of its config's (a smoke run; resumed runs keep theirs)")
        p.add_argument("--jobs", type=int, default=1, metavar="N",
                       help="training runs at once, each its own process (default 1; the configs use 1 env thread "
                            "and 1 torch thread, so up to the machine's cores)")
        p.add_argument("--out", type=Path, default=Path("runs/benchmark"), metavar="DIR",
                       help="the set's folder (default runs/benchmark): runs/<variant>/<algorithm>/seed_<k>/, the "
                            "tables, learning_curves.csv/.png and benchmark.json; a set already there is resumed")
        p.add_argument("--random-paths", type=int, default=20, metavar="N",
                       help="seeded random paths 0..N-1 beside modes I and II in each evaluation (default 20)")
        p.add_argument(
            "--evaluate-only", action="store_true", help="no training: the tables and curves from the runs in --out"
        )

    def run(self, args: argparse.Namespace) -> int:
        from deepsea_gym.outputs import check_out_folder

        from .benchmark import ALGORITHMS, format_table, run_benchmark

        check_out_folder(args.out)
        if args.timesteps is not None and args.timesteps < 1:
            raise ConfigError(f"--timesteps {args.timesteps}: must be >= 1")
        steps = None if args.timesteps is None else {a: args.timesteps for a in ALGORITHMS}
        from deepsea_gym.outputs import RunLock

        try:
            with RunLock(args.out, "deepsea benchmark"):
                result = run_benchmark(args.out, args.variants, args.algorithms, args.seeds, steps, args.jobs,
                                       train=not args.evaluate_only, random_paths=args.random_paths, log=_log)
        except KeyboardInterrupt:
            import sys

            print(f"deepsea benchmark: stopped; each stopped run saved its state in {args.out / 'runs'}: run the same "
                  "command to resume", file=sys.stderr)
            return 130
        print(format_table(result))
        print(f"-> {args.out}/benchmark_summary.csv, benchmark_runs.csv, learning_curves.csv, learning_curves.png, "
              "benchmark.json")
        return 1 if result["failed_runs"] else 0


train = Train()
compare = Compare()
bundle = Bundle()
benchmark = Benchmark()
