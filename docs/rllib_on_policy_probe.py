"""Whether RLlib's PPO learns from the data its runners sampled: at the first minibatch of each update the
log-probability ratio of the batch's actions, under the module being trained against the log-probabilities
the runners stored, must be exactly 1 (docs/training.md#rllib-past-one-machine). Three training iterations
of a config, with RUNNERS remote env runners (0: the local one) sharing its 16 envs.

    python docs/rllib_on_policy_probe.py configs/train/rllib_ppo_rllib_defaults.toml 2
"""

from __future__ import annotations

import sys


def main() -> int:
    from ray.rllib.algorithms.ppo.torch.ppo_torch_learner import PPOTorchLearner
    from ray.rllib.core.columns import Columns

    from deepsea_training import config as training_config
    from deepsea_training import rllib

    cfg = training_config.load(sys.argv[1], timesteps=None)
    runners = int(sys.argv[2]) if len(sys.argv) > 2 else 2
    cfg.rllib["num_env_runners"] = runners
    cfg.rllib["num_envs_per_env_runner"] = 16 // max(1, runners)
    ratios: list[tuple[float, float]] = []
    loss = PPOTorchLearner.compute_loss_for_module

    def recorded(self, *, module_id, config, batch, fwd_out):
        module = self.module[module_id].unwrapped()
        dist = module.get_train_action_dist_cls().from_logits(fwd_out[Columns.ACTION_DIST_INPUTS])
        log_ratio = (dist.logp(batch[Columns.ACTIONS]) - batch[Columns.ACTION_LOGP]).detach()
        mask = batch.get(Columns.LOSS_MASK)
        if mask is not None:
            log_ratio = log_ratio[mask]
        ratios.append((float(log_ratio.abs().max()), float(log_ratio.mean())))
        return loss(self, module_id=module_id, config=config, batch=batch, fwd_out=fwd_out)

    PPOTorchLearner.compute_loss_for_module = recorded
    rllib.start_ray(cfg)
    algo = rllib._ppo_config(cfg).build_algo()
    try:
        for iteration in range(3):
            ratios.clear()
            algo.train()
            (first_max, first_mean), (last_max, _) = ratios[0], ratios[-1]
            print(f"iteration {iteration}: {len(ratios)} minibatch updates; |log ratio| at the first "
                  f"max {first_max:.3g} (mean {first_mean:.3g}), at the last max {last_max:.3g}")
    finally:
        algo.stop()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
