"""The RLlib policy module and learner of ``deepsea train`` with ``algorithm = "rllib_ppo"``: RLlib's default
PPO module with its log standard deviation started at ``log_std_init`` (from its model_config; SB3's setting
of the same name) and, with ``orthogonal_init``, its layers initialised as SB3's ActorCriticPolicy does; and
RLlib's PPO learner with, optionally, three more of SB3's PPO's ways (``adam_epsilon``,
``minibatch_advantage_normalization`` and ``shuffle_first_epoch`` in the learner's config dict). A module of its
own because it imports
Ray, which the rest of the training package does not need, and because a checkpoint names its classes by
this import path. It also holds ``RunnerMergedMeanStdFilter``, RLlib's observation filter with the merge of
its remote runners' statistics mended."""

from __future__ import annotations

import numpy as np
import torch
from ray.rllib.connectors.env_to_module import MeanStdFilter
from ray.rllib.algorithms.ppo.torch.default_ppo_torch_rl_module import DefaultPPOTorchRLModule
from ray.rllib.algorithms.ppo.torch.ppo_torch_learner import PPOTorchLearner
from ray.rllib.core.columns import Columns
from ray.rllib.evaluation.postprocessing import Postprocessing


# SB3's ActorCriticPolicy gains (Andrychowicz et al. 2021, "What matters in on-policy RL"): the hidden
# layers sqrt(2), the value's output 1 and the policy's output 0.01, so every observation starts from a
# mean action near zero (RLlib's default, torch's uniform, starts each from a mean of its own).
HIDDEN_GAIN = 2.0 ** 0.5
POLICY_OUTPUT_GAIN = 0.01
VALUE_OUTPUT_GAIN = 1.0


def _orthogonal(module: torch.nn.Module, output_gain: float) -> None:
    linears = [m for m in module.modules() if isinstance(m, torch.nn.Linear)]
    for i, layer in enumerate(linears):
        torch.nn.init.orthogonal_(layer.weight, gain=output_gain if i == len(linears) - 1 else HIDDEN_GAIN)
        torch.nn.init.zeros_(layer.bias)


class ResidualPPOModule(DefaultPPOTorchRLModule):
    def setup(self):
        super().setup()
        config = self.model_config if isinstance(self.model_config, dict) else {}
        if config.get("orthogonal_init"):
            with torch.no_grad():
                _orthogonal(self.encoder, HIDDEN_GAIN)  # the encoder's layers are all hidden ones
                _orthogonal(self.pi, POLICY_OUTPUT_GAIN)
                _orthogonal(self.vf, VALUE_OUTPUT_GAIN)
        log_std = config.get("log_std_init")
        if log_std is None:
            return
        with torch.no_grad():
            if isinstance(getattr(self.pi, "log_std", None), torch.nn.Parameter):
                # free_log_std: one parameter, SB3's state-independent log std.
                self.pi.log_std.fill_(float(log_std))
            else:
                # RLlib reads the policy head's second half as the Gaussian's log std.
                last = [m for m in self.pi.modules() if isinstance(m, torch.nn.Linear)][-1]
                last.bias[last.out_features // 2:] = float(log_std)


class SB3LikePPOLearner(PPOTorchLearner):
    """RLlib's PPO learner, with three of SB3's PPO's ways when its config's learner_config_dict asks:
    ``adam_epsilon`` (SB3 builds Adam with eps 1e-5, RLlib with torch's 1e-8),
    ``minibatch_advantage_normalization`` (SB3 standardises the advantages in each minibatch; RLlib once over
    the whole batch, so each minibatch's advantages keep the batch's mean and spread) and
    ``shuffle_first_epoch`` (SB3 draws every epoch's minibatches at random; RLlib's MiniBatchCyclicIterator
    shuffles only when it wraps round, so its first epoch's minibatches are runs of whole episodes of a few
    envs, in the order they were sampled)."""

    def _make_batch_if_necessary(self, training_data):
        # The hook between the learner connector (GAE) and the minibatch iterator: the one place that sees the
        # whole train batch before its first minibatch. Private in RLlib 2.61; tests/test_ray.py watches it.
        batch = super()._make_batch_if_necessary(training_data)
        if self.config.learner_config_dict.get("shuffle_first_epoch"):
            for module_batch in batch.policy_batches.values():
                if len(module_batch):
                    module_batch.shuffle()
        return batch

    def configure_optimizers_for_module(self, module_id, config=None):
        eps = self.config.learner_config_dict.get("adam_epsilon")
        if eps is None:
            return super().configure_optimizers_for_module(module_id, config)
        params = self.get_parameters(self._module[module_id])
        self.register_optimizer(module_id=module_id, optimizer=torch.optim.Adam(params, eps=eps), params=params,
                                lr_or_lr_schedule=config.lr)

    def compute_loss_for_module(self, *, module_id, config, batch, fwd_out):
        if self.config.learner_config_dict.get("minibatch_advantage_normalization"):
            advantages = batch[Postprocessing.ADVANTAGES]
            mask = batch.get(Columns.LOSS_MASK)
            # The episodes' padding steps (masked out of the loss) are left out of the minibatch's statistics.
            valid = advantages[mask] if mask is not None else advantages
            # Under two steps there is no spread to divide by: SB3 leaves such a minibatch as it is too.
            if valid.numel() >= 2:
                batch = dict(batch)
                batch[Postprocessing.ADVANTAGES] = (advantages - valid.mean()) / (valid.std() + 1e-8)
        return super().compute_loss_for_module(module_id=module_id, config=config, batch=batch, fwd_out=fwd_out)


class RunnerMergedMeanStdFilter(MeanStdFilter):
    """RLlib's MeanStdFilter connector, whose merge of the remote runners' statistics is mended.

    Between two merges each runner pushes its new observations into its RunningStat. The merge then reads the
    ``*_delta`` fields as the new observations' own count, mean and sum of squares. But ``push`` adds to
    ``mean_delta_array`` how much the whole running mean moved, not the new observations' mean. So every merge
    pulls the merged mean towards zero by the new share, and the merged spread grows by the lost mean
    (RLlib 2.61; what it did to the runs: docs/training.md#rllib-past-one-machine).

    Each runner starts from the merged state with zero deltas, so its state gives back its new observations'
    statistics exactly: with n pushes in all, n2 of them new, and the running mean M moved by dM since the
    merge, their mean is ``M - dM + dM * n / n2``. Their own sum of squares is the sum-of-squares delta less
    the between-group term of Chan's formula. Each state is rewritten to those figures, then merged by
    RLlib's own code. With one runner there is no merge, and the filter is RLlib's."""

    def merge_states(self, states):
        return super().merge_states([_new_observations_as_deltas(state) for state in states])


def _new_observations_as_deltas(state: dict) -> dict:
    from ray.rllib.utils.filter import RunningStat

    fixed = {}
    for agent, agent_state in state.items():
        stats = []
        for raw in agent_state["running_stats"]:
            rs = RunningStat.from_state(raw)
            new = rs.num_pushes_delta
            if new > 0:
                total, before = float(rs.num_pushes), float(rs.num_pushes - new)
                mean_before = rs.mean_array - rs.mean_delta_array
                mean_new = mean_before + rs.mean_delta_array * (total / new)
                # Chan et al.: S = S_before + S_new + n_before * n_new / n * (mean_before - mean_new)^2.
                gap = mean_before - mean_new
                rs.mean_delta_array = mean_new
                rs.sum_sq_diff_delta_array = np.maximum(
                    rs.sum_sq_diff_delta_array - gap * gap * (before * new / total), 0.0)
            stats.append(rs.to_state())
        fixed[agent] = {**agent_state, "running_stats": stats}
    return fixed
