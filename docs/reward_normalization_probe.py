"""How much the two running-return rules of ``[policy] reward_normalization_return`` change the training
rewards' scale (docs/training.md#rllib-past-one-machine): two copies of the default task's vector env
(``configs/train/ppo.toml``'s env, 16 envs, next-step autoreset, the same seeds), stepped with the same
actions drawn as an untrained policy draws them (N(0, 0.6) about a zero mean, clipped to the box), one behind
Gymnasium's NormalizeReward and one behind ``EpisodeReturnNormalizeReward`` (SB3 VecNormalize's rule), both at
gamma 0.999. The raw rewards are the same; printed per window of steps: the spread each rule divides by
(the square root of its running return variance), the resulting rewards' rms and the episodes ended.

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
    envs = {rule: rllib.env_creator({"num_envs": 16, "reward_normalization_gamma": 0.999,
                                     "reward_normalization_return": rule, **kwargs})
            for rule in ("gymnasium", "sb3")}
    for env in envs.values():
        env.reset(seed=list(range(16)))
    rng = np.random.default_rng(0)
    window = steps // 10
    rows: dict[str, list[float]] = {rule: [] for rule in envs}
    ends = 0
    print("| env steps (all envs) | episodes ended | gymnasium's spread | SB3's spread | rms reward, gymnasium | "
          "rms reward, SB3 |")
    print("|---|---|---|---|---|---|")
    for step in range(1, steps + 1):
        actions = np.clip(rng.normal(0.0, 0.6, (16, 4)), -1.0, 1.0).astype(np.float32)
        for rule, env in envs.items():
            _, reward, terminated, truncated, _ = env.step(actions)
            rows[rule].append(float(np.mean(np.square(reward))))
            if rule == "sb3":
                ends += int(np.sum(terminated | truncated))
        if step % window == 0:
            spread = {rule: float(np.sqrt(env.return_rms.var)) for rule, env in envs.items()}
            rms = {rule: float(np.sqrt(np.mean(rows[rule][-window:]))) for rule in envs}
            print(f"| {16 * step:,} | {ends} | {spread['gymnasium']:.3g} | {spread['sb3']:.3g} | "
                  f"{rms['gymnasium']:.3g} | {rms['sb3']:.3g} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
