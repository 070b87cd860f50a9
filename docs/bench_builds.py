"""PPO end to end on two builds in one script: this checkout's and a named earlier one's, alternating, each
run being ``deepsea bench train``'s function (training/deepsea_training/bench.py, this checkout's) over that
build's ``deepsea_gym``. The same work's wall time moves between runs on a shared machine, so a speed-up is
only read as the ratio of runs made side by side (docs/performance.md).

The earlier build is a folder holding its ``deepsea_gym`` package with its compiled extension, and its
``configs`` beside (the env reads its own variants and system there). To make one, for commit C:

    maturin="$PWD/.venv/bin/maturin"; git worktree add /tmp/base C
    (cd /tmp/base && CARGO_TARGET_DIR=/tmp/base/target "$maturin" build --release -o /tmp/base/wheel)
    mkdir /tmp/base/src && unzip -q /tmp/base/wheel/*.whl -d /tmp/base/src

(run from this checkout, whose .venv has maturin; the wheel holds the package and its extension).

    python docs/bench_builds.py --baseline /tmp/base [--alternations 3] [--timesteps 20480]

prints each run's steps/s, each build's fastest, the ratio of the fastest and the median of the
alternations' ratios, and with ``--json`` the same as one JSON object."""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent

# One run of the training benchmark in a fresh interpreter, so each build's extension is the one loaded.
RUN = """
import json, sys
from pathlib import Path
from deepsea_training.bench import run
import deepsea_gym
result = run(timesteps=int(sys.argv[1]), repeats=1, config_dir=Path(sys.argv[2]), config_spec=sys.argv[3])
result["deepsea_gym_file"] = deepsea_gym.__file__
print(json.dumps(result))
"""


def one_run(build: str, baseline: Path, timesteps: int, train_config: str | Path) -> dict:
    env = dict(os.environ)
    if build == "baseline":
        configs = baseline / "configs"
        env["PYTHONPATH"] = os.pathsep.join([str(baseline / "src"), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    else:
        configs = REPO / "configs"
    env["DEEPSEA_CONFIG_DIR"] = str(configs)
    # A name is looked up in this checkout's configs for both builds, so both run the same PPO on the same task.
    out = subprocess.run([sys.executable, "-c", RUN, str(timesteps), str(REPO / "configs"), str(train_config)],
                         env=env, capture_output=True, text=True, check=False)
    if out.returncode != 0:
        sys.exit(f"{build} run failed:\n{out.stderr[-3000:]}")
    lines = out.stdout.strip().splitlines()
    if not lines:
        sys.exit(f"{build} run printed nothing:\n{out.stderr[-3000:]}")
    result = json.loads(lines[-1])
    # Each build's own package, or the ratio compares the wrong builds: the baseline's from its folder,
    # this checkout's from its own source tree (an editable install), not a wheel left in site-packages.
    expected = baseline / "src" if build == "baseline" else REPO / "py_env" / "python"
    loaded = Path(result["deepsea_gym_file"]).resolve()
    if expected.resolve() not in loaded.parents:
        sys.exit(f"the {build} run loaded {loaded}, not the package under {expected}")
    return result


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--baseline", type=Path, required=True,
                        help="the earlier build's folder: src/ (its deepsea_gym with the extension) and configs/")
    parser.add_argument("--alternations", type=int, default=3)
    parser.add_argument("--timesteps", type=int, default=20480)
    parser.add_argument("--train-config", default="ppo", help="a name in configs/train/ or a file (default ppo)")
    parser.add_argument("--baseline-train-config", type=Path, default=None, metavar="FILE",
                        help="the baseline's runs with this training config instead (such as its own "
                             "configs/train/ppo.toml, to compare the two builds' defaults)")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    for needed in (args.baseline / "src" / "deepsea_gym", args.baseline / "configs"):
        if not needed.is_dir():
            sys.exit(f"--baseline {args.baseline}: {needed} is not a folder (see this script's docstring)")
    rates: dict[str, list[float]] = {"baseline": [], "this": []}
    for k in range(args.alternations):
        for build in ("baseline", "this"):
            train_config = (args.baseline_train_config if build == "baseline" and args.baseline_train_config
                            else args.train_config)
            result = one_run(build, args.baseline, args.timesteps, train_config)
            rates[build].append(result["native_steps_per_s"])
            if not args.json:
                print(f"alternation {k + 1}: {build}: {result['native_steps_per_s']:.0f} steps/s "
                      f"({Path(result['config']).name}, {result['env_threads']} env threads; trivial env "
                      f"{result['trivial_steps_per_s']:.0f})", flush=True)
    ratios = [t / b for t, b in zip(rates["this"], rates["baseline"])]
    summary = {
        "train_config": args.train_config,
        "baseline_train_config": str(args.baseline_train_config or args.train_config),
        "timesteps": args.timesteps,
        "alternations": args.alternations,
        "baseline": str(args.baseline),
        "baseline_steps_per_s_runs": rates["baseline"],
        "this_steps_per_s_runs": rates["this"],
        "baseline_fastest_steps_per_s": max(rates["baseline"]),
        "this_fastest_steps_per_s": max(rates["this"]),
        "ratio_of_fastest": max(rates["this"]) / max(rates["baseline"]),
        "median_ratio_by_alternation": statistics.median(ratios),
    }
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(f"fastest: baseline {summary['baseline_fastest_steps_per_s']:.0f}, this "
              f"{summary['this_fastest_steps_per_s']:.0f} steps/s: {summary['ratio_of_fastest']:.2f}x; median of the "
              f"alternations' ratios {summary['median_ratio_by_alternation']:.2f}x")


if __name__ == "__main__":
    main()
