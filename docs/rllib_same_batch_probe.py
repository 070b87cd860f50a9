"""One batch, two learners: whether RLlib's PPO learner updates a policy as SB3's does
(docs/training.md#rllib-past-one-machine).

SB3's PPO (``configs/train/ppo.toml``: 16 envs of the default task behind VecNormalize) trains WARMUP steps, then
collects one more rollout (16 x 256 steps) with its advantages and returns. From the weights that collected it,
each time with a fresh Adam, the batch goes REPEATS times to SB3's ``PPO.train()`` and REPEATS times to RLlib's PPO
learner (``configs/train/rllib_ppo_sb3_exact.toml``'s ``SB3LikePPOLearner`` and module, SB3's weights copied in;
and ``rllib_ppo_sb3_shuffled.toml``'s, which shuffles the batch before the first epoch too), each repeat with a
minibatch order of its own. RLlib's learner gets SB3's advantages and value targets, so only the two learners
differ. Checked first: RLlib's GAE recursion (``compute_value_targets``) against SB3's returns on the same
rollout, and both losses and all their gradients on one minibatch from the same weights.

Printed for each update, over the batch's observations: the rms change of the policy's mean action, the change of
its log std, the rms change of the value, the mean KL divergence from the collecting policy, SB3's clipped
surrogate and value loss after the update, and the cosine between updates' mean-action changes: SB3 against SB3
(the minibatch order's own spread) and RLlib against SB3.

    python docs/rllib_same_batch_probe.py [WARMUP_STEPS] [REPEATS]
"""

from __future__ import annotations

import copy
import itertools
import sys
from pathlib import Path

import numpy as np
import torch

ROOT = Path(__file__).resolve().parent.parent
# SB3's MlpPolicy parameter -> RLlib's default PPO module's (separate networks, a free log std).
SB3_TO_RLLIB = {
    "mlp_extractor.policy_net.0": "encoder.actor_encoder.net.mlp.0",
    "mlp_extractor.policy_net.2": "encoder.actor_encoder.net.mlp.2",
    "mlp_extractor.value_net.0": "encoder.critic_encoder.net.mlp.0",
    "mlp_extractor.value_net.2": "encoder.critic_encoder.net.mlp.2",
    "action_net": "pi.net.mlp.0",
    "value_net": "vf.net.mlp.0",
}


def sb3_setup(warmup: int):
    from deepsea_gym.vector import DeepSeaMiningVecEnv
    from deepsea_training import config as training_config
    from deepsea_training.train import env_kwargs, new_model

    cfg = training_config.load(str(ROOT / "configs/train/ppo.toml"), timesteps=None)
    torch.set_num_threads(1)
    raw = DeepSeaMiningVecEnv(cfg.num_envs, seed=cfg.seed, threads=1, **env_kwargs(cfg))
    _, model = new_model(cfg, raw)
    if warmup:
        model.learn(warmup)
    _, callback = model._setup_learn(model.n_steps * model.n_envs, None, reset_num_timesteps=False)
    callback.on_training_start(locals(), globals())
    model.collect_rollouts(model.env, callback, model.rollout_buffer, n_rollout_steps=model.n_steps)
    return cfg, model


def policy_outputs(policy, obs: torch.Tensor):
    with torch.no_grad():
        dist = policy.get_distribution(obs)
        mean = dist.distribution.mean.numpy().copy()
        values = policy.predict_values(obs).numpy().ravel().copy()
    return mean, policy.log_std.detach().numpy().copy(), values


def gae_check(model) -> float:
    """The largest difference between SB3's returns and RLlib's compute_value_targets on the same rollout."""
    from ray.rllib.utils.postprocessing.value_predictions import compute_value_targets

    buf = model.rollout_buffer
    with torch.no_grad():
        last_values = model.policy.predict_values(torch.as_tensor(model._last_obs)).numpy().ravel()
    worst = 0.0
    for j in range(buf.n_envs):
        ends = np.append(buf.episode_starts[1:, j], model._last_episode_starts[j]).astype(np.float32)
        values = np.append(buf.values[:, j], last_values[j]).astype(np.float32)
        rewards = np.append(buf.rewards[:, j], 0.0).astype(np.float32)
        terminated = np.append(ends, 0.0)
        truncated = np.zeros_like(terminated)
        truncated[-2] = 1.0 - ends[-1]  # the rollout's cut: bootstrap from the last value, no propagation past it
        targets = compute_value_targets(values=values, rewards=rewards, terminateds=terminated, truncateds=truncated,
                                        gamma=model.gamma, lambda_=model.gae_lambda)[:-1]
        worst = max(worst, float(np.max(np.abs(targets - buf.returns[:, j]))))
    return worst


def flat(a: np.ndarray) -> np.ndarray:
    return a.swapaxes(0, 1).reshape(a.shape[0] * a.shape[1], *a.shape[2:])


def sb3_update(model, start_state, repeat: int):
    model.policy.load_state_dict(start_state)
    model.policy.optimizer = model.policy.optimizer_class(model.policy.parameters(), lr=model.lr_schedule(1.0),
                                                          **model.policy.optimizer_kwargs)
    np.random.seed(repeat)
    torch.manual_seed(repeat)
    model.train()
    return copy.deepcopy(model.policy.state_dict())


def rllib_learner(rl_cfg, env, start_state):
    """RLlib's learner of the config, its module holding SB3's weights."""
    from ray.rllib.core import DEFAULT_MODULE_ID

    from deepsea_training import rllib

    learner = rllib._ppo_config(rl_cfg).build_learner(env=env)
    params = dict(learner.module[DEFAULT_MODULE_ID].named_parameters())
    with torch.no_grad():
        for sb3_name, rl_name in SB3_TO_RLLIB.items():
            params[rl_name + ".weight"].copy_(start_state[sb3_name + ".weight"])
            params[rl_name + ".bias"].copy_(start_state[sb3_name + ".bias"])
        params["pi.log_std"].copy_(start_state["log_std"])
    return learner


def gradient_check(model, rl_cfg, env, batch, start_state, rows: int) -> str:
    """Both losses and their gradients on the batch's first ``rows`` rows, from the same weights. SB3 has no
    loss function of its own to call: its loss is written here as ``PPO.train()`` writes it (clipped
    surrogate on standardised advantages plus vf_coef times the value's mean squared error, no entropy)."""
    from ray.rllib.core import DEFAULT_MODULE_ID
    from ray.rllib.core.columns import Columns
    from ray.rllib.evaluation.postprocessing import Postprocessing

    part = {k: torch.as_tensor(v[:rows]) for k, v in batch.items()}
    policy = model.policy
    policy.load_state_dict(start_state)
    values, log_prob, _ = policy.evaluate_actions(part[Columns.OBS], part[Columns.ACTIONS])
    advantages = part[Postprocessing.ADVANTAGES]
    advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
    ratio = torch.exp(log_prob - part[Columns.ACTION_LOGP])
    clip = model.clip_range(1.0)
    sb3_loss = (-torch.min(advantages * ratio, advantages * torch.clamp(ratio, 1 - clip, 1 + clip)).mean()
                + model.vf_coef * torch.nn.functional.mse_loss(part[Postprocessing.VALUE_TARGETS], values.flatten()))
    policy.zero_grad()
    sb3_loss.backward()
    learner = rllib_learner(rl_cfg, env, start_state)
    module = learner.module[DEFAULT_MODULE_ID]
    rl_loss = learner.compute_loss_for_module(module_id=DEFAULT_MODULE_ID,
                                              config=learner.config.get_config_for_module(DEFAULT_MODULE_ID),
                                              batch=part, fwd_out=module.forward_train(part))
    module.zero_grad()
    rl_loss.backward()
    sb3_grads, rl_grads = dict(policy.named_parameters()), dict(module.named_parameters())
    pairs = [(sb3_name + end, rl_name + end) for sb3_name, rl_name in SB3_TO_RLLIB.items()
             for end in (".weight", ".bias")]
    pairs.append(("log_std", "pi.log_std"))
    worst = max(float((sb3_grads[a].grad - rl_grads[b].grad).abs().max()) for a, b in pairs)
    largest = max(float(sb3_grads[a].grad.abs().max()) for a, _ in pairs)
    optimizer = learner.get_optimizer()
    return (f"one minibatch ({rows} rows): SB3's loss {sb3_loss.item():.6g}, RLlib's {rl_loss.item():.6g}; "
            f"largest gradient difference {worst:.3g} (largest gradient {largest:.3g}); Adam lr "
            f"{model.policy.optimizer.param_groups[0]['lr']:g} / {optimizer.param_groups[0]['lr']:g}, eps "
            f"{model.policy.optimizer.defaults['eps']:g} / {optimizer.defaults['eps']:g}; gradient clip "
            f"{model.max_grad_norm} / {learner.config.grad_clip} ({learner.config.grad_clip_by})")


def rllib_update(rl_cfg, env, batch, start_state, repeat: int):
    from ray.rllib.core import DEFAULT_MODULE_ID
    from ray.rllib.policy.sample_batch import MultiAgentBatch, SampleBatch
    from ray.rllib.utils.metrics import NUM_ENV_STEPS_SAMPLED_LIFETIME

    learner = rllib_learner(rl_cfg, env, start_state)
    # After the build, which seeds numpy and torch with the config's seed.
    np.random.seed(repeat)
    torch.manual_seed(repeat)
    n = len(batch["obs"])
    learner.update(batch=MultiAgentBatch({DEFAULT_MODULE_ID: SampleBatch(batch)}, env_steps=n),
                   timesteps={NUM_ENV_STEPS_SAMPLED_LIFETIME: 0}, num_epochs=rl_cfg.rllib["num_epochs"],
                   minibatch_size=rl_cfg.rllib["minibatch_size"], shuffle_batch_per_epoch=True)
    # Back into SB3's names, so that both updates are read by the same policy code.
    params = {k: v.detach().clone() for k, v in learner.module[DEFAULT_MODULE_ID].named_parameters()}
    state = copy.deepcopy(start_state)
    for sb3_name, rl_name in SB3_TO_RLLIB.items():
        state[sb3_name + ".weight"] = params[rl_name + ".weight"]
        state[sb3_name + ".bias"] = params[rl_name + ".bias"]
    state["log_std"] = params["pi.log_std"]
    return state


def main() -> int:
    from ray.rllib.core.columns import Columns
    from ray.rllib.evaluation.postprocessing import Postprocessing

    from deepsea_gym.env import DeepSeaMiningEnv
    from deepsea_training import config as training_config

    warmup = int(sys.argv[1]) if len(sys.argv) > 1 else 0
    repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    cfg, model = sb3_setup(warmup)
    print(f"SB3's returns against RLlib's compute_value_targets on the same rollout: largest difference "
          f"{gae_check(model):.3g}")
    buf = model.rollout_buffer
    obs = flat(buf.observations).astype(np.float32)
    obs_t = torch.as_tensor(obs)
    start_state = copy.deepcopy(model.policy.state_dict())
    mean0, log_std0, values0 = policy_outputs(model.policy, obs_t)
    actions, logp = flat(buf.actions).astype(np.float32), flat(buf.log_probs).ravel().astype(np.float32)
    advantages, returns = flat(buf.advantages).ravel().astype(np.float32), flat(buf.returns).ravel().astype(np.float32)
    batch = {
        Columns.OBS: obs, Columns.ACTIONS: actions, Columns.ACTION_LOGP: logp,
        Columns.ACTION_DIST_INPUTS: np.concatenate([mean0, np.broadcast_to(log_std0, mean0.shape)],
                                                   1).astype(np.float32),
        Columns.VF_PREDS: flat(buf.values).ravel().astype(np.float32),
        Postprocessing.ADVANTAGES: advantages, Postprocessing.VALUE_TARGETS: returns,
    }
    rl_cfg = training_config.load(str(ROOT / "configs/train/rllib_ppo_sb3_exact.toml"), timesteps=None)
    shuffled_cfg = training_config.load(str(ROOT / "configs/train/rllib_ppo_sb3_shuffled.toml"), timesteps=None)
    env = DeepSeaMiningEnv(**rl_cfg.env)
    adv_std = (advantages - advantages.mean()) / (advantages.std() + 1e-8)

    def measures(state) -> dict[str, float | np.ndarray]:
        model.policy.load_state_dict(state)
        mean, log_std, values = policy_outputs(model.policy, obs_t)
        var0, var = np.exp(2 * log_std0), np.exp(2 * log_std)
        kl = np.sum(log_std - log_std0 + (var0 + (mean0 - mean) ** 2) / (2 * var) - 0.5, axis=1)
        logp_new = np.sum(-((actions - mean) ** 2) / (2 * var) - log_std - 0.5 * np.log(2 * np.pi), axis=1)
        ratio = np.exp(logp_new - logp)
        surrogate = np.minimum(adv_std * ratio, adv_std * np.clip(ratio, 0.8, 1.2)).mean()
        return {"dmean": (mean - mean0).ravel(), "dmean_rms": float(np.sqrt(np.mean((mean - mean0) ** 2))),
                "dlog_std": float(np.mean(log_std - log_std0)),
                "dvalue_rms": float(np.sqrt(np.mean((values - values0) ** 2))), "kl": float(kl.mean()),
                "surrogate": float(surrogate), "value_loss": float(np.mean((values - returns) ** 2))}

    print(gradient_check(model, rl_cfg, env, batch, start_state, rl_cfg.rllib["minibatch_size"]))
    before = measures(start_state)
    print(f"warm-up {warmup} steps; batch {len(obs)} steps; before the update: surrogate {before['surrogate']:.4f}, "
          f"value loss {before['value_loss']:.4f}")
    runs = {"sb3": [measures(sb3_update(model, start_state, r)) for r in range(repeats)],
            "rllib": [measures(rllib_update(rl_cfg, env, batch, start_state, r)) for r in range(repeats)],
            "rllib_shuffled": [measures(rllib_update(shuffled_cfg, env, batch, start_state, r))
                               for r in range(repeats)]}
    print("learner         repeat  d mean rms  d log std  d value rms      KL  surrogate  value loss")
    for name, rows in runs.items():
        for r, m in enumerate(rows):
            print(f"{name:14s}  {r:6d}  {m['dmean_rms']:10.4f}  {m['dlog_std']:9.4f}  {m['dvalue_rms']:11.4f}  "
                  f"{m['kl']:6.4f}  {m['surrogate']:9.4f}  {m['value_loss']:10.4f}")

    def cosine(a, b) -> float:
        return float(a @ b / (np.linalg.norm(a) * np.linalg.norm(b)))

    within = [cosine(a["dmean"], b["dmean"]) for a, b in itertools.combinations(runs["sb3"], 2)]
    across = [cosine(a["dmean"], b["dmean"]) for a in runs["sb3"] for b in runs["rllib"]]
    within_rl = [cosine(a["dmean"], b["dmean"]) for a, b in itertools.combinations(runs["rllib"], 2)]
    shuffled = [cosine(a["dmean"], b["dmean"]) for a in runs["sb3"] for b in runs["rllib_shuffled"]]
    print(f"cosine of the mean-action changes: SB3 vs SB3 {np.mean(within):.3f} ({min(within):.3f}-{max(within):.3f}), "
          f"RLlib vs RLlib {np.mean(within_rl):.3f}, RLlib vs SB3 {np.mean(across):.3f} "
          f"({min(across):.3f}-{max(across):.3f}), RLlib shuffled vs SB3 {np.mean(shuffled):.3f} "
          f"({min(shuffled):.3f}-{max(shuffled):.3f})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
