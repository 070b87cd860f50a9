"""One step record, one info: the single env, the SB3 VecEnv and the Gymnasium VectorEnv give the same info
keys and values for the same seeded actions (the vector env as arrays with ``_key`` masks)."""

from __future__ import annotations

import numpy as np
import pytest

import deepsea_gym
from deepsea_gym.env import COST_TERMS, REWARD_TERMS, DeepSeaMiningEnv
from deepsea_gym.vector import DeepSeaMiningVecEnv, DeepSeaMiningVectorEnv

KWARGS = dict(path="random", randomize=True, max_episode_steps=4)
EVERY_STEP = {
    "reward_terms",
    "cost",
    "cost_terms",
    "actions_clipped",
    "command_limited",
    "is_success",
    "time_s",
    "path_s_m",
    "path_length_m",
    "path",
    "cross_track_m",
    "lift_deflection_deg",
    "status",
    "hose_force_body_n",
    "path_seed",
}
AT_EPISODE_END = {"episode", "limit_violations", "simulation_failed", "terminal_observation", "TimeLimit.truncated"}


def _same(a, b) -> bool:
    if isinstance(a, dict) or isinstance(b, dict):
        return set(a) == set(b) and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.array_equal(np.asarray(a), np.asarray(b))
    return a == b


def _vector_entry(infos: dict, i: int) -> dict:
    """Env ``i``'s info out of a Gymnasium vector info (the keys its masks give it)."""
    out = {}
    for key, value in infos.items():
        if key.startswith("_") or key in ("final_obs", "final_info") or not infos[f"_{key}"][i]:
            continue
        out[key] = _vector_entry(value, i) if isinstance(value, dict) else value[i]
    return out


def _step_entry(infos: dict, i: int) -> dict:
    """Env ``i``'s step info: under same-step autoreset an env whose episode ended has it in
    ``final_info`` (its new episode's reset info is at the top level), as Gymnasium's own vector envs."""
    if "final_info" in infos and infos["_final_info"][i]:
        return _vector_entry(infos["final_info"], i)
    return _vector_entry(infos, i)


def _actions(steps: int, n: int) -> np.ndarray:
    return np.random.default_rng(4).uniform(-1.2, 1.2, (steps, n, 4)).astype(np.float32)


@pytest.mark.slow
def test_the_three_fronts_give_the_same_info_for_the_same_seeded_actions():
    actions = _actions(10, 1)
    single = DeepSeaMiningEnv(**KWARGS)
    single.reset(seed=9)
    sb3 = DeepSeaMiningVecEnv(1, seed=9, threads=1, **KWARGS)
    sb3.reset()
    gym_vec = DeepSeaMiningVectorEnv(num_envs=1, threads=1, **KWARGS)
    gym_vec.reset(seed=9)
    ends = 0
    for a in actions:
        _, r1, te, tr, info = single.step(a[0])
        _, r2, _, sb3_infos = sb3.step(a)
        _, r3, _, _, vec_infos = gym_vec.step(a)
        assert r1 == r3[0] and np.float32(r1) == r2[0]
        from_vector = _step_entry(vec_infos, 0)
        assert set(info) == set(sb3_infos[0]) == set(from_vector)
        assert EVERY_STEP <= set(info) and set(info["reward_terms"]) == set(REWARD_TERMS)
        assert set(info["cost_terms"]) == set(COST_TERMS) and info["cost"] == sum(info["cost_terms"].values())
        for key in info:
            assert _same(info[key], sb3_infos[0][key]), key
            assert _same(info[key], from_vector[key]), key
        if te or tr:
            ends += 1
            assert AT_EPISODE_END <= set(info)
            assert vec_infos["_final_obs"][0] and np.array_equal(
                vec_infos["final_obs"][0], info["terminal_observation"]
            )
            single.reset()
        else:
            assert not AT_EPISODE_END & set(info)
    assert ends == 2


def test_the_vector_infos_are_arrays_with_masks_matching_the_sb3_dicts():
    n = 3
    sb3 = DeepSeaMiningVecEnv(n, seed=2, threads=2, path="mode_I", max_episode_steps=3)
    sb3.reset()
    gym_vec = DeepSeaMiningVectorEnv(num_envs=n, threads=2, path="mode_I", max_episode_steps=3)
    gym_vec.reset(seed=2)
    for a in _actions(4, n):
        _, _, _, sb3_infos = sb3.step(a)
        _, _, _, _, infos = gym_vec.step(a)
        assert isinstance(infos["time_s"], np.ndarray) and infos["time_s"].shape == (n,)
        steps = infos["final_info"] if "final_info" in infos else infos
        assert steps["reward_terms"]["progress"].shape == (n,) and steps["_reward_terms"].all()
        assert infos["hose_force_body_n"].shape == (n, 3)
        for i in range(n):
            entry = _step_entry(infos, i)
            assert set(entry) == set(sb3_infos[i])
            for key in entry:
                assert _same(entry[key], sb3_infos[i][key]), key


def test_bad_counts_and_seeds_are_named():
    for kwargs, words in [
        ({"num_envs": 0}, ["num_envs", "0", "from 1 to 65536"]),
        ({"num_envs": 2, "threads": 0}, ["threads", "0"]),
    ]:
        with pytest.raises(deepsea_gym.ConfigError) as e:
            DeepSeaMiningVecEnv(path="mode_I", **kwargs)
        assert all(w in str(e.value) for w in words), str(e.value)
    env = DeepSeaMiningEnv()
    with pytest.raises(deepsea_gym.ConfigError, match=r"seed = -1: must be an integer >= 0"):
        env.reset(seed=-1)
    # Construction starts from the seed, so a bad one is named there.
    with pytest.raises(deepsea_gym.ConfigError, match=r"seed = -1"):
        DeepSeaMiningVecEnv(2, seed=-1, path="mode_I")


@pytest.mark.slow
def test_the_three_fronts_reset_with_the_same_progress_keys():
    env = DeepSeaMiningEnv(**KWARGS)
    _, single = env.reset(seed=7)
    sb3 = DeepSeaMiningVecEnv(2, seed=7, **KWARGS)
    sb3.reset()
    vector = DeepSeaMiningVectorEnv(num_envs=2, **KWARGS)
    _, infos = vector.reset(seed=7)
    assert set(single) == set(sb3.reset_infos[0]) == set(_vector_entry(infos, 0))
    # Env 0 of each front starts from the same seed, so the same episode.
    assert _same(single, sb3.reset_infos[0]) and _same(single, _vector_entry(infos, 0))


# -- isolated resets -----------------------------------------------------------------------------------------

HOPELESS = {"current_speed_m_s": [1.5, 1.5], "current_bottom_speed_m_s": [1.5, 1.5]}


@pytest.mark.slow
def test_a_start_that_cannot_be_drawn_falls_back_and_says_so_without_failing_its_neighbours():
    # Seeds 2 and 3: in this current every one of their 8 draws fails (seed 4's first draw starts: the current's
    # direction is drawn, and along the lane the static shape is found).
    venv = DeepSeaMiningVecEnv(2, seed=2, path="mode_I", randomize=HOPELESS, max_episode_steps=2)
    venv.reset()
    for info in venv.reset_infos:
        assert info["reset_redraws"] == 8
        assert "8 randomised starts failed, started unrandomised" in info["reset_redraw_reason"]
        assert "static shape" in info["reset_redraw_reason"]
    # Autoreset at the step cap redraws inside a step (a draw may now and then start, and break a limit
    # at once in such a current); the step returns either way, for both envs.
    for _ in range(3):
        _, _, dones, infos = venv.step(np.zeros((2, 4), np.float32))
    assert len(infos) == 2 and all(i["reset_redraws"] >= 1 and i["reset_redraw_reason"] for i in infos)


@pytest.mark.slow
def test_a_start_that_draws_at_once_reports_no_redraws():
    venv = DeepSeaMiningVecEnv(2, seed=3, path="mode_I", randomize=True)
    venv.reset()
    assert [i["reset_redraws"] for i in venv.reset_infos] == [0, 0]
    assert [i["reset_redraw_reason"] for i in venv.reset_infos] == ["", ""]
    env = DeepSeaMiningEnv(randomize=True)
    _, info = env.reset(seed=1)
    assert info["reset_redraws"] == 0


def test_construction_starts_from_the_given_seed():
    seeded = DeepSeaMiningVecEnv(3, seed=11, path="random")
    before = [seeded._core.progress(i)["path_seed"][0] for i in range(3)]
    seeded.reset()
    after = [info["path_seed"] for info in seeded.reset_infos]
    assert before == after
    unseeded = DeepSeaMiningVecEnv(3, path="random")
    assert [unseeded._core.progress(i)["path_seed"][0] for i in range(3)] != before
