"""A training config's ``[imitation]``: a warm start of PPO's policy and value from the baseline controller,
before the run's reinforcement learning.

The baseline drives the run's own vector env (through ``baseline_actions``, the action that in this action
mode drives as the baseline does) with Gaussian noise of ``noise`` on each action component, so that the
data holds states off the baseline's line and the baseline's way back from them (DART: Laskey et al.,
2017, "DART: noise injection for robust imitation learning"); ``rounds`` more collections driven by the
fitted policy itself (DAgger) add the states its own errors lead to. The policy's mean is fitted to the
baseline's action (mean squared error) and its value to the discounted return of the normalised rewards
that the baseline earned (at the run's gamma; a trajectory the data cuts short is completed with the
value fitted on the whole ones, then fitted again), so that PPO's first advantages are not a fresh
critic's noise. The policy's spread starts at ``log_std``."""

from __future__ import annotations

from typing import Any

import numpy as np

KEYS = {"steps", "noise", "epochs", "log_std", "rounds"}
DEFAULTS: dict[str, Any] = {"steps": 65536, "noise": 0.1, "epochs": 30, "log_std": -2.0, "rounds": 0}


def check(table: dict, problems: list[str]) -> dict[str, Any]:
    """The ``[imitation]`` table with its defaults, every problem named by its key."""
    out = dict(DEFAULTS)
    for key, value in table.items():
        if key not in KEYS:
            problems.append(f"imitation.{key}: not a key here; known: {', '.join(sorted(KEYS))}")
            continue
        if key in ("steps", "epochs", "rounds"):
            lo = 0 if key == "rounds" else 1
            if isinstance(value, bool) or not isinstance(value, int) or value < lo:
                problems.append(f"imitation.{key} = {value!r}: must be an integer >= {lo}")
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


def _collect(venv, t_len: int, act, noise: float, rng) -> dict[str, Any]:
    """``t_len`` steps of every env under ``act(raw_obs)`` plus noise, labelled with the baseline's actions."""
    raw = venv.venv
    n = raw.num_envs
    data = {"obs": np.empty((t_len, n, raw.observation_space.shape[0]), dtype=np.float32),
            "targets": np.empty((t_len, n, 4), dtype=np.float32), "rewards": np.empty((t_len, n)),
            "dones": np.empty((t_len, n), dtype=bool), "ended": 0, "completed": 0}
    for t in range(t_len):
        data["obs"][t] = venv.get_original_obs()
        data["targets"][t] = raw.baseline_actions()
        chosen = act(data["obs"][t], data["targets"][t])
        noisy = np.clip(chosen + noise * rng.standard_normal(chosen.shape), -1, 1)
        _, _, done, infos = venv.step(noisy.astype(np.float32))
        data["rewards"][t] = venv.get_original_reward()
        data["dones"][t] = done
        data["ended"] += int(done.sum())
        data["completed"] += sum(1 for i in np.flatnonzero(done) if infos[i].get("status") == "completed")
    data["last_obs"] = venv.get_original_obs()
    return data


def imitate(model, venv, settings: dict[str, Any], seed: int, log=print) -> dict[str, Any]:
    """Fits ``model`` (SB3 PPO on ``venv``, a VecNormalize over a DeepSeaMiningVecEnv) to the baseline; the
    normalisation's statistics are those of the data. With ``rounds`` > 0, each further round drives by the
    fitted policy (with the same noise), labels its states with the baseline's actions and fits again on
    all the data (DAgger: Ross, Gordon and Bagnell, 2011), so the policy learns the way back from the
    states its own errors lead to. Returns what it did, for the run's meta.json."""
    import time

    import torch

    start = time.perf_counter()
    n = venv.venv.num_envs
    t_len = max(1, settings["steps"] // n)
    rng = np.random.default_rng(seed)
    gamma = float(model.gamma)
    policy = model.policy
    optimizer = torch.optim.Adam(policy.parameters(), lr=1e-3)
    generator = torch.Generator().manual_seed(seed)
    venv.reset()
    segments = [_collect(venv, t_len, lambda obs, target: target, settings["noise"], rng)]

    def as_tensor(raw_obs: np.ndarray):
        return torch.as_tensor(venv.normalize_obs(raw_obs.reshape(-1, raw_obs.shape[-1])), dtype=torch.float32)

    def fit(bootstrap: bool) -> tuple[float, float]:
        """Policy mean to the labels, value to the returns (a cut-off trajectory's from the value so far,
        else only the steps whose return the data holds whole)."""
        obs = torch.cat([as_tensor(d["obs"]) for d in segments])
        actions = torch.cat([torch.as_tensor(d["targets"].reshape(-1, 4)) for d in segments])
        returns, masks = [], []
        for d in segments:
            rewards = venv.normalize_reward(d["rewards"])
            tail = None
            if bootstrap:
                with torch.no_grad():
                    tail = policy.predict_values(as_tensor(d["last_obs"])).squeeze(-1).numpy()
            r, whole = _returns(rewards, d["dones"], tail, gamma)
            returns.append(r.reshape(-1))
            masks.append(np.ones(whole.size, dtype=bool) if bootstrap else whole.reshape(-1))
        ret = torch.as_tensor(np.concatenate(returns), dtype=torch.float32)
        keep = torch.as_tensor(np.concatenate(masks))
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
        # The errors over all the data (the last minibatch alone can be a small remainder).
        with torch.no_grad():
            latent_pi, latent_vf = policy.mlp_extractor(policy.extract_features(obs))
            action_mse = torch.mean((policy.action_net(latent_pi) - actions) ** 2)
            value_mse = torch.mean((policy.value_net(latent_vf).squeeze(-1)[keep] - ret[keep]) ** 2)
        return float(action_mse), float(value_mse)

    def policy_mean(raw_obs: np.ndarray, target: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            features = policy.extract_features(as_tensor(raw_obs))
            return policy.action_net(policy.mlp_extractor(features)[0]).numpy()

    fit(bootstrap=False)
    action_loss, value_loss = fit(bootstrap=True)
    rounds = [{"driver": "baseline", "episodes_ended": segments[0]["ended"],
               "episodes_completed": segments[0]["completed"], "action_mse": action_loss}]
    for _ in range(settings["rounds"]):
        segments.append(_collect(venv, t_len, policy_mean, settings["noise"], rng))
        action_loss, value_loss = fit(bootstrap=True)
        rounds.append({"driver": "policy", "episodes_ended": segments[-1]["ended"],
                       "episodes_completed": segments[-1]["completed"], "action_mse": action_loss})
    with torch.no_grad():
        policy.log_std.fill_(settings["log_std"])
    report = {**settings, "transitions": t_len * n * len(segments), "episodes_ended": rounds[0]["episodes_ended"],
              "episodes_completed": rounds[0]["episodes_completed"], "action_mse": action_loss,
              "value_mse": value_loss, "rounds_driven": rounds, "wall_s": time.perf_counter() - start}
    for k, r in enumerate(rounds):
        log(f"imitation round {k} ({r['driver']} driving): {t_len * n} transitions, {r['episodes_completed']} of "
            f"{r['episodes_ended']} episodes ended completed; action mse after the fit {r['action_mse']:.5f}")
    log(f"imitation: value mse {value_loss:.3f}")
    return report
