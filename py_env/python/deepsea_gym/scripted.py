"""Scripted policies of the path-following task, to check a reward before anything trains on it: a user
ranks them standing still < driving a lane and stopping before the first turn < a clumsy turn that
completes < the baseline controller, and the reward must rank them the same way.

Each policy acts on the direct actions (tracks and ship, ``action_mode="direct"``) from the observation
by name; the baseline is the same env with ``action_mode="residual"`` and a zero action. They need the
turn entries (``task={"turn_observation": True}``), which every ``DeepSeaPathFollowing`` id has.

``python -m deepsea_gym.scripted [--paths mode_I mode_II random:0 ...]`` prints their returns under
``DeepSeaPathFollowing-v0``'s reward (the path-following task's, shared by its yaw-rate and steer ids),
undiscounted and discounted from 15 m before the first turn.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

POLICIES = ("still", "lane_then_stop", "clumsy_turn", "baseline")
# The task's id whose reward the ranking checks (the direct one: the scripted policies act on the tracks), and
# the training discount it is seen with (configs/train/ppo.toml).
TASK = "DeepSeaPathFollowing-v0"
GAMMA = 0.999
# Where the learner's view of a turn is taken: this far before the first turn starts, m.
BEFORE_TURN_M = 15.0

# The scripted drives (direct actions, m/s over the drives' top speeds of 1 m/s): the baseline's cruise, and
# the clumsy turn of the last benchmark note, a pivot on the tracks at +-0.4 while the path point 15 m
# ahead is more than 20 degrees off the miner's heading.
CRUISE = 0.5
PIVOT = 0.4
PIVOT_OFF_DEG = 20.0
# The ship follows as the baseline's does: the buffer trails the miner by 50 m, pulled there at 0.005 /s
# (configs/system/paper.toml [controller]).
TRAIL_M = 50.0
PULL_PER_S = 0.005


class _Obs:
    """One observation by entry name, in its measured units (the env's scales undone where needed)."""

    def __init__(self, names: Sequence[str], obs: np.ndarray) -> None:
        self._at = {n: float(v) for n, v in zip(names, obs)}

    def __getitem__(self, name: str) -> float:
        return self._at[name]


def _ship_follows(o: _Obs) -> tuple[float, float]:
    """The ship's velocity along and across the path (actions of a 1 m/s ship): the miner's velocity plus a
    pull of the buffer towards the point TRAIL_M behind the miner on the line between them."""
    he = math.atan2(o["heading_error_sin"], o["heading_error_cos"])
    vf, vl = 0.5 * o["miner_forward_speed"], 0.5 * o["miner_lateral_speed"]
    v_along, v_across = vf * math.cos(he) - vl * math.sin(he), vf * math.sin(he) + vl * math.cos(he)
    bx, by = 50.0 * o["miner_from_buffer_along"], 50.0 * o["miner_from_buffer_across"]
    d = math.hypot(bx, by)
    k = PULL_PER_S * (1.0 - TRAIL_M / d) if d > 1e-6 else 0.0
    return v_along + k * bx, v_across + k * by


def _drive(o: _Obs, pivot: bool) -> np.ndarray:
    along, across = _ship_follows(o)
    left = right = CRUISE
    if pivot:
        # The path point 15 m ahead, in the body frame: its bearing says which way and whether to pivot.
        bearing = math.degrees(math.atan2(o["preview_15m_left"], o["preview_15m_ahead"]))
        if abs(bearing) > PIVOT_OFF_DEG:
            turn = PIVOT if bearing > 0 else -PIVOT
            left, right = -turn, turn
    return np.array([left, right, along, across], np.float32)


def policy(name: str, names: Sequence[str]) -> Callable[[np.ndarray], np.ndarray]:
    """The scripted policy ``name`` (one of POLICIES but the baseline) over observations of ``names``."""
    stopped = [False]

    def still(obs: np.ndarray) -> np.ndarray:
        return np.zeros(4, np.float32)

    def lane_then_stop(obs: np.ndarray) -> np.ndarray:
        o = _Obs(names, obs)
        # Stops for good once the first turn is BEFORE_TURN_M ahead (its angle is non-zero while one is left).
        if o["next_turn_angle"] != 0.0 and 50.0 * o["next_turn_distance"] <= BEFORE_TURN_M:
            stopped[0] = True
        return still(obs) if stopped[0] else _drive(o, pivot=False)

    def clumsy_turn(obs: np.ndarray) -> np.ndarray:
        return _drive(_Obs(names, obs), pivot=True)

    return {"still": still, "lane_then_stop": lane_then_stop, "clumsy_turn": clumsy_turn}[name]


def rollout(name: str, path: str, env_id: str = TASK, gamma: float = GAMMA,
            env_kwargs: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """One episode of policy ``name`` on ``path`` under ``env_id``'s reward: its return, its discounted
    return from BEFORE_TURN_M before the first turn (None if it never got there), its length and ending."""
    from . import _core, variants
    from .env import DeepSeaMiningEnv

    penalty_terms = set(_core.VecEnvCore.penalty_terms())
    kwargs = {**variants()[env_id]["kwargs"], **(env_kwargs or {}), "path": path}
    if name == "baseline":
        kwargs.update(action_mode="residual")
    env = DeepSeaMiningEnv(**kwargs)
    obs, info = env.reset(seed=0)
    act = (lambda _o: np.zeros(4, np.float32)) if name == "baseline" else policy(name, env.observation_names)
    k_dist, k_angle = env.observation_names.index("next_turn_distance"), env.observation_names.index("next_turn_angle")
    rewards, view_from, most_penalty = [], None, 0.0
    done = False
    while not done:
        if view_from is None and obs[k_angle] != 0.0 and 50.0 * obs[k_dist] <= BEFORE_TURN_M:
            view_from = len(rewards)
        obs, r, terminated, truncated, info = env.step(act(obs))
        rewards.append(r)
        most_penalty = max(most_penalty, -sum(v for k, v in info["reward_terms"].items() if k in penalty_terms))
        done = terminated or truncated
    env.close()
    r = np.asarray(rewards)
    discounted = None
    if view_from is not None:
        tail = r[view_from:]
        discounted = float(np.sum(tail * gamma ** np.arange(len(tail))))
    return {"policy": name, "path": path, "return": float(r.sum()), "discounted_from_turn": discounted,
            "steps": len(r), "completed": bool(info.get("is_success")), "status": info["status"],
            "most_penalty_per_step": most_penalty}


def main(argv: Sequence[str] | None = None) -> None:
    ap = argparse.ArgumentParser(prog="python -m deepsea_gym.scripted", description=__doc__.split("\n\n")[0])
    ap.add_argument("--paths", nargs="+", default=["mode_I", "mode_II"] + [f"random:{k}" for k in range(20)])
    ap.add_argument("--env-id", default=TASK)
    ap.add_argument("--gamma", type=float, default=GAMMA)
    a = ap.parse_args(argv)
    print(
        f"| path | {' | '.join(POLICIES)} | discounted from {BEFORE_TURN_M:.0f} m before the first turn (gamma "
        f"{a.gamma}) |"
    )
    print("|---|" + "---|" * (len(POLICIES) + 1))
    for path in a.paths:
        rows = [rollout(p, path, a.env_id, a.gamma) for p in POLICIES]
        cells = [f"{r['return']:.0f} ({r['steps']} steps, {'done' if r['completed'] else r['status']})" for r in rows]
        disc = " / ".join(
            "-" if r["discounted_from_turn"] is None else f"{r['discounted_from_turn']:.0f}" for r in rows
        )
        print(f"| {path} | {' | '.join(cells)} | {disc} |", flush=True)


if __name__ == "__main__":
    main()
