"""A training config's ``[imitation]``: a warm start of PPO's policy and value from the baseline controller,
before the run's reinforcement learning.

The baseline drives the run's own vector env (through ``baseline_actions``, the action that in this action
mode drives as the baseline does) with Gaussian noise of ``noise`` on each action component, so that the
data holds states off the baseline's line and the baseline's way back from them (DART: Laskey et al.,
2017, "DART: noise injection for robust imitation learning"). The policy's mean is fitted to the
baseline's action (mean squared error) and its value to the discounted return of the normalised rewards
that the baseline earned (at the run's gamma; a trajectory the data cuts short is completed with the
value fitted on the whole ones, then fitted again), so that PPO's first advantages are not a fresh
critic's noise. The policy's spread starts at ``log_std``."""

from __future__ import annotations

from typing import Any

import numpy as np

KEYS = {"steps", "noise", "epochs", "log_std"}
DEFAULTS: dict[str, Any] = {"steps": 65536, "noise": 0.1, "epochs": 30, "log_std": -2.0}


def check(table: dict, problems: list[str]) -> dict[str, Any]:
    """The ``[imitation]`` table with its defaults, every problem named by its key."""
    out = dict(DEFAULTS)
    for key, value in table.items():
        if key not in KEYS:
            problems.append(f"imitation.{key}: not a key here; known: {', '.join(sorted(KEYS))}")
            continue
        if key in ("steps", "epochs"):
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                problems.append(f"imitation.{key} = {value!r}: must be an integer >= 1")
                continue
        elif isinstance(value, bool) or not isinstance(value, (int, float)):
            problems.append(f"imitation.{key} = {value!r}: must be a number")
            continue
        elif key == "noise" and not 0 <= value <= 1:
            problems.append(f"imitation.noise = {value!r}: must be in [0, 1] (of the action box's half width)")
            continue
        elif key == "log_std" and not -5 <= value <= 1:
            problems.append(f"imitation.log_std = {value!r}: must be in [-5, 1]")
            continue
        out[key] = value
    return out


def _returns(rewards: np.ndarray, dones: np.ndarray, tail_values: np.ndarray | None, gamma: float):
    """Discounted returns of (T, n) rewards; an episode that ends (done) returns nothing past its end; the
    data's last step bootstraps from ``tail_values`` (None: a mask of the steps whose return is whole)."""
    t_len, n = rewards.shape
    returns = np.zeros((t_len, n))
    whole = np.zeros((t_len, n), dtype=bool)
    running = np.zeros(n) if tail_values is None else np.asarray(tail_values, dtype=float)
    ended = np.zeros(n, dtype=bool) if tail_values is None else np.ones(n, dtype=bool)
    for t in range(t_len - 1, -1, -1):
        running = np.where(dones[t], 0.0, running)
        ended = ended | dones[t]
        running = rewards[t] + gamma * running
        returns[t] = running
        whole[t] = ended
    return returns, whole


def imitate(model, venv, settings: dict[str, Any], seed: int, log=print) -> dict[str, Any]:
    """Fits ``model`` (SB3 PPO on ``venv``, a VecNormalize over a DeepSeaMiningVecEnv) to the baseline; the
    normalisation's statistics are those of the data. Returns what it did, for the run's meta.json."""
    import torch

    raw = venv.venv
    n = raw.num_envs
    t_len = max(1, settings["steps"] // n)
    rng = np.random.default_rng(seed)
    gamma = float(model.gamma)
    venv.reset()
    obs_raw = np.empty((t_len, n, raw.observation_space.shape[0]), dtype=np.float32)
    targets = np.empty((t_len, n, 4), dtype=np.float32)
    rewards_raw = np.empty((t_len, n))
    dones = np.empty((t_len, n), dtype=bool)
    completed = ended = 0
    for t in range(t_len):
        obs_raw[t] = venv.get_original_obs()
        targets[t] = raw.baseline_actions()
        noisy = np.clip(targets[t] + settings["noise"] * rng.standard_normal(targets[t].shape), -1, 1)
        _, _, done, infos = venv.step(noisy.astype(np.float32))
        rewards_raw[t] = venv.get_original_reward()
        dones[t] = done
        ended += int(done.sum())
        completed += sum(1 for i in np.flatnonzero(done) if infos[i].get("status") == "completed")
    obs = torch.as_tensor(venv.normalize_obs(obs_raw.reshape(t_len * n, -1)), dtype=torch.float32)
    rewards = venv.normalize_reward(rewards_raw)
    policy = model.policy
    actions = torch.as_tensor(targets.reshape(t_len * n, -1))
    optimizer = torch.optim.Adam(policy.parameters(), lr=1e-3)
    generator = torch.Generator().manual_seed(seed)

    def fit(returns: np.ndarray, mask: np.ndarray) -> tuple[float, float]:
        ret = torch.as_tensor(returns.reshape(-1), dtype=torch.float32)
        keep = torch.as_tensor(mask.reshape(-1))
        for _ in range(settings["epochs"]):
            for batch in torch.randperm(len(obs), generator=generator).split(1024):
                features = policy.extract_features(obs[batch])
                latent_pi, latent_vf = policy.mlp_extractor(features)
                action_loss = torch.mean((policy.action_net(latent_pi) - actions[batch]) ** 2)
                value = policy.value_net(latent_vf).squeeze(-1)
                m = keep[batch]
                value_loss = torch.mean((value[m] - ret[batch][m]) ** 2) if m.any() else torch.zeros(())
                optimizer.zero_grad()
                (action_loss + value_loss).backward()
                optimizer.step()
        return float(action_loss.detach()), float(value_loss.detach())

    returns, whole = _returns(rewards, dones, None, gamma)
    fit(returns, whole)
    with torch.no_grad():
        last = torch.as_tensor(venv.normalize_obs(venv.get_original_obs()), dtype=torch.float32)
        tail = policy.predict_values(last).squeeze(-1).numpy()
    returns, _ = _returns(rewards, dones, tail, gamma)
    action_loss, value_loss = fit(returns, np.ones_like(whole))
    with torch.no_grad():
        policy.log_std.fill_(settings["log_std"])
    report = {**settings, "transitions": t_len * n, "episodes_ended": ended, "episodes_completed": completed,
              "action_mse": action_loss, "value_mse": value_loss}
    log(f"imitation: {t_len * n} baseline transitions ({completed} of {ended} episodes ended completed), action "
        f"mse {action_loss:.4f}, value mse {value_loss:.3f}")
    return report
