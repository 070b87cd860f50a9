"""The docs' figure and table of RLlib's PPO with SB3's settings over seeds, beside SB3's PPO: the success rate
on the training evaluation (modes I, II, random:1000-1007) against env steps. SB3's three seeds come from
``docs/path_following_learning_curves.csv`` (``deepsea benchmark``); RLlib's from the learning curves copied
into docs/ from each run folder (``deepsea train --config rllib_ppo_<name>`` with ``--timesteps 610000`` or
less and the seed set in a copy of the config), for the configs in ``CONFIGS``:
``rllib_ppo_sb3_all_learning_curve.csv`` (seed 0) and ``rllib_ppo_<name>_seed<N>_learning_curve.csv``.

    python docs/rllib_seeds_vs_sb3.py    # -> docs/rllib_seeds_vs_sb3.png, and the table printed as Markdown
    python docs/rllib_seeds_vs_sb3.py --spread SB3_RUN RLLIB_RUN ...
        # the policies' mean standard deviation at 100k-600k: SB3's from its checkpoints' log_std, RLlib's
        # from its training log's entropy (a diagonal Gaussian: H = sum of 0.5 ln(2 pi e) + log sigma)
    python docs/rllib_seeds_vs_sb3.py --episodes RLLIB_RUN ...
        # whether the episode metrics add up: episodes an iteration x their mean length, 50k-300k
    python docs/rllib_seeds_vs_sb3.py --filter RLLIB_RUN_OR_CHECKPOINT ...
        # the observation filter a run saved (its last checkpoint's, or the one named): its count, and its mean
        # and std of the entries in FILTER_ENTRIES, whose values are known (heading_error_cos about 0.99)
"""

from __future__ import annotations

import csv
import re
from pathlib import Path

DOCS = Path(__file__).resolve().parent
# The training evaluations every run shares (each within a few hundred steps of these).
CHECKPOINTS = (100_000, 200_000, 300_000, 400_000, 500_000, 600_000)
# The configs (configs/train/rllib_ppo_<name>.toml) in the order they were run, and their figure colours.
CONFIGS = {"sb3_all": "C3", "sb3_exact": "C2", "sb3_shuffled": "C1", "sb3_returns": "C4", "sb3_one_runner": "C5",
           "sb3_shuffled_mended": "C6"}
# The configs whose runs learnt (the right-hand panel): one runner, or the runners' filter merge mended.
LEARNT = ("sb3_one_runner", "sb3_shuffled_mended")
# The default task's action box has four entries (deepsea_gym's action space for DeepSeaPathFollowingYawRate-v0).
ACTION_DIMS = 4
# Observation entries whose standardisation shows a filter's state at a glance: the heading error's cosine
# (about 0.99 on any run that follows its path), a preview's along-path distance, the hose's top tension,
# the progress and the metres left (deepsea_gym.env.ALL_OBSERVATION_NAMES).
FILTER_ENTRIES = ("heading_error_cos", "preview_5m_ahead", "hose_top_tension", "progress", "path_remaining")


def _rows(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _at(rows: list[dict[str, str]], steps: int, key: str) -> float | None:
    """The first row within 10k steps of ``steps`` (the runs evaluate every 100k), or None."""
    near = [r for r in rows if abs(float(r["timesteps"]) - steps) <= 10_000]
    return float(near[0][key]) if near else None


def rllib_runs() -> dict[str, dict[int, list[dict[str, str]]]]:
    """{config: {seed: learning curve rows}} for the RLlib runs kept in docs/."""
    runs: dict[str, dict[int, list[dict[str, str]]]] = {config: {} for config in CONFIGS}
    runs["sb3_all"][0] = _rows(DOCS / "rllib_ppo_sb3_all_learning_curve.csv")
    for path in sorted(DOCS.glob("rllib_ppo_sb3_*_seed*_learning_curve.csv")):
        m = re.fullmatch(r"rllib_ppo_(sb3_[a-z_]+)_seed(\d+)_learning_curve\.csv", path.name)
        if m and m.group(1) in runs:
            runs[m.group(1)][int(m.group(2))] = _rows(path)
    return {config: seeds for config, seeds in runs.items() if seeds}


def sb3_curve() -> list[dict[str, str]]:
    """SB3 PPO's three seeds, as deepsea benchmark keeps them: the success rate's mean, min and max per step."""
    return [r for r in _rows(DOCS / "path_following_learning_curves.csv") if r["algorithm"] == "ppo"]


def table() -> str:
    """Markdown: each run's success at the shared checkpoints and its best up to 600k."""
    header = "| run | seed | " + " | ".join(f"{s // 1000}k" for s in CHECKPOINTS) + " | best to 600k |"
    lines = [header, "|" + "---|" * (len(CHECKPOINTS) + 3)]

    def line(name: str, seed: int, rows: list[dict[str, str]]) -> str:
        values = [_at(rows, s, "eval_success_rate") for s in CHECKPOINTS]
        cells = ["–" if v is None else f"{100 * v:.0f} %" for v in values]
        present = [v for v in values if v is not None]
        best = f"{100 * max(present):.0f} %" if present else "–"
        return f"| {name} | {seed} | " + " | ".join(cells) + f" | {best} |"

    sb3 = sb3_curve()
    cells = []
    for step in CHECKPOINTS:
        mean, low, high = (_at(sb3, step, f"eval_success_rate_{k}") for k in ("mean", "min", "max"))
        cells.append("–" if mean is None else f"{100 * mean:.0f} % ({100 * low:.0f}–{100 * high:.0f})")
    lines.append("| SB3 PPO, mean (min–max) | 0, 1, 2 | " + " | ".join(cells) + " | – |")
    for config, seeds in rllib_runs().items():
        for seed, rows in sorted(seeds.items()):
            lines.append(line(f"RLlib {config}", seed, rows))
    return "\n".join(lines) + "\n"


def spread(sb3_run: Path, rllib_runs: list[Path]) -> str:
    """The Gaussian policies' geometric-mean standard deviation at the shared checkpoints, one line per run."""
    import io
    import math
    import zipfile

    import torch

    lines = []
    values = []
    for path in sorted(sb3_run.glob("checkpoints/*_steps.zip"), key=lambda p: int(p.stem.split("_")[-2])):
        with zipfile.ZipFile(path) as f:
            log_std = torch.load(io.BytesIO(f.read("policy.pth")), map_location="cpu")["log_std"]
        values.append(f"{int(path.stem.split('_')[-2]) // 1000}k: {math.exp(float(log_std.mean())):.3f}")
    lines.append(f"SB3 {sb3_run}: " + ", ".join(values))
    per_dim = 0.5 * math.log(2 * math.pi * math.e)
    for run in rllib_runs:
        rows = _rows(run / "training_log.csv")
        values = []
        for step in CHECKPOINTS:
            near = min(rows, key=lambda r: abs(float(r["timesteps"]) - step))
            if abs(float(near["timesteps"]) - step) <= 10_000:
                mean_log_std = float(near["entropy"]) / ACTION_DIMS - per_dim
                values.append(f"{step // 1000}k: {math.exp(mean_log_std):.3f}")
        lines.append(f"RLlib {run}: " + ", ".join(values))
    return "\n".join(lines)


def episodes(rllib_runs: list[Path], first_steps: int = 50_000, last_steps: int = 300_000) -> str:
    """Whether a run's episode metrics add up: over its iterations between ``first_steps`` and ``last_steps``,
    the mean of (episodes completed in the iteration x their mean length), against the steps an iteration
    samples."""
    lines = []
    for run in rllib_runs:
        rows = [r for r in _rows(run / "training_log.csv")
                if first_steps < float(r["timesteps"]) < last_steps and r["num_episodes"] and r["episode_len_mean"]]
        if not rows:
            lines.append(f"RLlib {run}: no iterations with episodes between {first_steps} and {last_steps} steps")
            continue
        steps = [float(r["num_episodes"]) * float(r["episode_len_mean"]) for r in rows]
        counts = [float(r["num_episodes"]) for r in rows]
        lines.append(f"RLlib {run}: {len(rows)} iterations, episodes x mean length {sum(steps) / len(steps):,.0f} "
                     f"steps an iteration, {sum(counts) / len(counts):.2f} episodes an iteration")
    return "\n".join(lines)


def filters(runs: list[Path]) -> str:
    """Each run's saved observation filter (``observation_filter.json``), for the entries in FILTER_ENTRIES."""
    import json

    from deepsea_gym.env import ALL_OBSERVATION_NAMES

    at = [ALL_OBSERVATION_NAMES.index(name) for name in FILTER_ENTRIES]
    lines = []
    for run in runs:
        f = next((q / "observation_filter.json" for q in (run / "checkpoint", run)
                  if (q / "observation_filter.json").is_file()), None)
        if f is None:
            lines.append(f"{run}: no observation_filter.json")
            continue
        d = json.loads(f.read_text())
        cells = ", ".join(f"{name} {d['mean'][i]:.3f} ± {d['std'][i]:.3f}" for name, i in zip(FILTER_ENTRIES, at))
        lines.append(f"{f.parent}: count {d['count']:,}; mean ± std: {cells}")
    return "\n".join(lines)


def main() -> int:
    import sys

    if len(sys.argv) > 2 and sys.argv[1] == "--spread":
        print(spread(Path(sys.argv[2]), [Path(p) for p in sys.argv[3:]]))
        return 0
    if len(sys.argv) > 2 and sys.argv[1] == "--filter":
        print(filters([Path(p) for p in sys.argv[2:]]))
        return 0
    if len(sys.argv) > 2 and sys.argv[1] == "--episodes":
        print(episodes([Path(p) for p in sys.argv[2:]]))
        return 0
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(12, 4.5), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, 2, sharey=True)
    sb3 = [r for r in sb3_curve() if float(r["timesteps"]) <= 650_000]
    steps = [float(r["timesteps"]) for r in sb3]
    runs = rllib_runs()
    panels = ((axes[0], [c for c in runs if c not in LEARNT], "two remote runners, RLlib's filter merge"),
              (axes[1], [c for c in runs if c in LEARNT], "one local runner; two remote runners, the merge mended"))
    for ax, configs, title in panels:
        ax.fill_between(steps, [100 * float(r["eval_success_rate_min"]) for r in sb3],
                        [100 * float(r["eval_success_rate_max"]) for r in sb3], color="C0", alpha=0.2,
                        label="SB3 PPO, 3 seeds: min-max")
        ax.plot(steps, [100 * float(r["eval_success_rate_mean"]) for r in sb3], color="C0", lw=2, label="SB3 PPO: mean")
        for config in configs:
            for k, (_seed, rows) in enumerate(sorted(runs[config].items())):
                rows = [r for r in rows if float(r["timesteps"]) <= 650_000]
                ax.plot([float(r["timesteps"]) for r in rows], [100 * float(r["eval_success_rate"]) for r in rows],
                        color=CONFIGS[config], lw=1.2, alpha=0.8, marker="o", ms=3,
                        label=f"RLlib {config}, {len(runs[config])} seeds" if k == 0 else None)
        ax.set_xlabel("env steps")
        ax.set_xlim(0, 650_000)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        ax.set_title(title, fontsize=10)
    axes[0].set_ylabel("success rate, training evaluation [%]")
    fig.suptitle("RLlib's PPO with SB3's settings, per seed, beside SB3's PPO")
    fig.savefig(DOCS / "rllib_seeds_vs_sb3.png", dpi=120)
    print(table())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
