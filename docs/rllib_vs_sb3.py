"""The docs' figure of RLlib's PPO beside SB3's on the default task: the success rate and the return on the
training evaluation (modes I, II, random:1000-1007) against env steps, SB3's as the mean and min-max of its
three seeds (``docs/path_following_learning_curves.csv``, written by ``deepsea benchmark``), RLlib's run (its
``learning_curve.csv``, written by ``deepsea train --config rllib_ppo``), and for reference the 2M-step run of
RLlib's own settings before the observation filter's merge was mended
(``docs/rllib_ppo_rllib_defaults_learning_curve.csv``, ``rllib_ppo_rllib_defaults.toml``).

    python docs/rllib_vs_sb3.py RLLIB_RUN_DIR_OR_CURVE_CSV    # -> docs/rllib_vs_sb3.png
    python docs/rllib_vs_sb3.py docs/rllib_ppo_sb3_shuffled_mended_seed0_learning_curve.csv    # the docs' figure
"""

from __future__ import annotations

import argparse
import csv
import json
import re
from pathlib import Path

DOCS = Path(__file__).resolve().parent


def _rows(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=Path, help="the RLlib run folder (holds learning_curve.csv), or a learning curve's CSV")
    args = ap.parse_args(argv)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    sb3 = [r for r in _rows(DOCS / "path_following_learning_curves.csv") if r["algorithm"] == "ppo"]
    if args.run.is_dir():
        rllib = _rows(args.run / "learning_curve.csv")
        seed = json.loads((args.run / "meta.json").read_text()).get("seed", "?")
    else:
        rllib = _rows(args.run)
        seed = next(iter(re.findall(r"seed(\d+)", args.run.name)), "?")
    before = _rows(DOCS / "rllib_ppo_rllib_defaults_learning_curve.csv")
    fig = Figure(figsize=(11, 4.2), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, 2)
    for ax, key, label, scale in ((axes[0], "eval_success_rate", "success rate [%]", 100.0),
                                  (axes[1], "eval_return", "return", 1.0)):
        steps = [int(r["timesteps"]) / 1e6 for r in sb3]
        ax.plot(steps, [scale * float(r[f"{key}_mean"]) for r in sb3], "C0-o", ms=3, label="SB3 PPO, mean of 3 seeds")
        ax.fill_between(steps, [scale * float(r[f"{key}_min"]) for r in sb3],
                        [scale * float(r[f"{key}_max"]) for r in sb3], color="C0", alpha=0.2, label="SB3 min-max")
        column = key if key == "eval_success_rate" else "eval_return_mean"
        ax.plot([int(r["timesteps"]) / 1e6 for r in before], [scale * float(r[column]) for r in before], "-",
                color="0.6", lw=1, label="RLlib's own settings, filter merge unmended, seed 0")
        ax.plot([int(r["timesteps"]) / 1e6 for r in rllib], [scale * float(r[column]) for r in rllib], "C3-s", ms=3,
                label=f"RLlib PPO (rllib_ppo.toml), seed {seed}")
        ax.set_xlabel("env steps [millions]")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].set_ylim(-5, 105)
    axes[0].legend(loc="lower right", fontsize="small")
    fig.suptitle("DeepSeaPathFollowingYawRate-v0: training evaluation (modes I, II, random:1000-1007)")
    fig.savefig(DOCS / "rllib_vs_sb3.png", dpi=110)
    print(f"-> {DOCS / 'rllib_vs_sb3.png'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
