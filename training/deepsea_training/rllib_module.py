"""The RLlib policy module of ``deepsea train`` with ``algorithm = "rllib_ppo"``: RLlib's default PPO module
with its log standard deviation started at ``log_std_init`` (from its model_config; SB3's setting of the
same name). A module of its own because it imports Ray, which the rest of the training package does not
need, and because a checkpoint names its class by this import path."""

from __future__ import annotations

import torch
from ray.rllib.algorithms.ppo.torch.default_ppo_torch_rl_module import DefaultPPOTorchRLModule


class ResidualPPOModule(DefaultPPOTorchRLModule):
    def setup(self):
        super().setup()
        config = self.model_config if isinstance(self.model_config, dict) else {}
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
