"""How much the two running-return rules of ``[policy] reward_normalization_return`` change the training
rewards' scale (docs/training.md#rllib-past-one-machine): the default task's 16 envs (``configs/train/ppo.toml``'s
env, next-step autoreset) as RLlib's two runners hold them, two vector envs of 8 (seeds 0-7 and 8-15), each
behind its own normaliser, twice: once behind Gymnasium's NormalizeReward and once behind
``EpisodeReturnNormalizeReward`` (SB3 VecNormalize's rule), at gamma 0.999, stepped with the same actions drawn
as an untrained policy draws them (N(0, 0.6) about a zero mean, clipped to the box). The raw rewards are the
same under both rules; printed per window of steps: the spread each runner's normaliser divides by (the square
root of its running return variance), the resulting rewards' rms over the 16 envs and the episodes ended.

    python docs/reward_normalization_probe.py [STEPS_PER_ENV]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def main() -> int:
    from deepsea_training import config as training_config
    from deepsea_training import rllib

    steps = int(sys.argv[1]) if len(sys.argv) > 1 else 3000
    kwargs = training_config.load(str(ROOT / "configs/train/ppo.toml"), timesteps=None).env
    # The 16 envs as RLlib's two runners hold them: two batches of 8, each behind its own normaliser.
    envs = {(rule, runner): rllib.env_creator({"num_envs": 8, "reward_normalization_gamma": 0.999,
                                               "reward_normalization_return": rule, **kwargs})
            for rule in ("gymnasium", "sb3") for runner in (0, 1)}
    for (_, runner), env in envs.items():
        env.reset(seed=list(range(8 * runner, 8 * runner + 8)))
    rng = np.random.default_rng(0)
    window = steps // 10
    squares: dict[str, list[float]] = {"gymnasium": [], "sb3": []}
    ends = 0
    print("| env steps (16 envs) | episodes ended | Gymnasium's spread, runner 0 / 1 | SB3's spread, runner 0 / 1 | "
          "rms reward, Gymnasium | rms reward, SB3 |")
    print("|---|---|---|---|---|---|")
    for step in range(1, steps + 1):
        actions = np.clip(rng.normal(0.0, 0.6, (2, 8, 4)), -1.0, 1.0).astype(np.float32)
        step_squares = {"gymnasium": 0.0, "sb3": 0.0}
        for (rule, runner), env in envs.items():
            _, reward, terminated, truncated, _ = env.step(actions[runner])
            step_squares[rule] += float(np.sum(np.square(reward))) / 16
            if rule == "sb3":
                ends += int(np.sum(terminated | truncated))
        for rule, value in step_squares.items():
            squares[rule].append(value)
        if step % window == 0:
            spread = {key: float(np.sqrt(env.return_rms.var)) for key, env in envs.items()}
            rms = {rule: float(np.sqrt(np.mean(values[-window:]))) for rule, values in squares.items()}
            print(f"| {16 * step:,} | {ends} | {spread['gymnasium', 0]:.3g} / {spread['gymnasium', 1]:.3g} | "
                  f"{spread['sb3', 0]:.3g} / {spread['sb3', 1]:.3g} | {rms['gymnasium']:.3g} | {rms['sb3']:.3g} |",
                  flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
