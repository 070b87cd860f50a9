"""The Gymnasium vector env's two autoreset modes, step for step against Gymnasium's
own SyncVectorEnv over the single env: observations, rewards, both flags and every info key and mask."""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import deepsea_gym
from deepsea_gym.env import DeepSeaMiningEnv
from deepsea_gym.vector import DeepSeaMiningVectorEnv

# A fixed path without randomisation: every episode of every env starts alike (test_vector_equals_single.py
# compares them on random paths and drawn conditions).
KWARGS = dict(path="mode_I", max_episode_steps=3)


def assert_same(ours, theirs, where=""):
    if isinstance(theirs, dict):
        assert isinstance(ours, dict) and set(ours) == set(theirs), (where, sorted(set(ours) ^ set(theirs)))
        for key in theirs:
            assert_same(ours[key], theirs[key], f"{where}.{key}")
    elif isinstance(theirs, np.ndarray) and theirs.dtype == object:
        assert isinstance(ours, np.ndarray) and ours.shape == theirs.shape, where
        for k, (a, b) in enumerate(zip(ours, theirs)):
            assert_same(a, b, f"{where}[{k}]")
    elif isinstance(theirs, np.ndarray):
        assert isinstance(ours, np.ndarray) and ours.dtype == theirs.dtype, (
            where,
            getattr(ours, "dtype", None),
            theirs.dtype,
        )
        np.testing.assert_array_equal(ours, theirs, err_msg=where)
    else:
        assert ours == theirs, (where, ours, theirs)


@pytest.mark.parametrize("mode", [AutoresetMode.SAME_STEP, AutoresetMode.NEXT_STEP])
def test_the_native_vector_env_steps_as_sync_vector_env_over_the_single_env(mode):
    theirs = SyncVectorEnv([lambda: DeepSeaMiningEnv(**KWARGS) for _ in range(2)], autoreset_mode=mode)
    ours = DeepSeaMiningVectorEnv(num_envs=2, autoreset_mode=mode, **KWARGS)
    assert ours.metadata["autoreset_mode"] == mode == theirs.metadata["autoreset_mode"]
    for a, b in zip(ours.reset(seed=3), theirs.reset(seed=3)):
        assert_same(a, b, "reset")
    rng = np.random.default_rng(0)
    ended_steps = 0
    for t in range(9):
        actions = rng.uniform(-1, 1, (2, 4)).astype(np.float32)
        got, expected = ours.step(actions), theirs.step(actions)
        for name, a, b in zip(("obs", "rewards", "terminated", "truncated", "infos"), got, expected):
            assert_same(a, b, f"step {t} {name}")
        ended_steps += bool(expected[3].any())
    # Three-step episodes: ends at steps 2, 5 (same step) or 2, 6 (next step: a step for the reset).
    assert ended_steps == (3 if mode == AutoresetMode.SAME_STEP else 2)


def test_next_step_autoreset_returns_the_last_observation_then_the_first_with_reward_zero():
    venv = DeepSeaMiningVectorEnv(num_envs=2, autoreset_mode="next_step", **KWARGS)
    first, _ = venv.reset(seed=0)
    ahead = np.tile(np.array([1, 1, 0, 0], np.float32), (2, 1))
    for _ in range(2):
        venv.step(ahead)
    last, rewards, terminated, truncated, infos = venv.step(ahead)
    assert truncated.all() and "final_obs" not in infos
    assert not np.array_equal(last, first) and infos["_episode"].all()
    # The reset step ignores its action (full astern here).
    obs, rewards, terminated, truncated, infos = venv.step(-ahead)
    np.testing.assert_array_equal(obs, first)
    assert (rewards == 0).all() and not terminated.any() and not truncated.any()
    # A reset's info: the progress keys, no step keys.
    assert "reward_terms" not in infos and infos["time_s"].tolist() == [0.0, 0.0]


def test_next_step_autoreset_through_make_vec_and_in_a_pickle():
    venv = gym.make_vec("deepsea_gym/DeepSeaMining-v0", num_envs=2, vectorization_mode="vector_entry_point",
                        autoreset_mode="next_step", path="mode_I", max_episode_steps=2)
    assert venv.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    venv.reset(seed=1)
    ahead = np.tile(np.array([1, 1, 0, 0], np.float32), (2, 1))
    venv.step(ahead)
    _, _, _, truncated, _ = venv.step(ahead)
    assert truncated.all()
    # Pickled between the end and its reset, the copy still has the reset to come.
    copy = pickle.loads(pickle.dumps(venv.unwrapped))
    assert copy.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    obs, rewards, _, _, _ = venv.step(ahead)
    obs_copy, rewards_copy, _, _, _ = copy.step(ahead)
    assert (rewards == 0).all() and (rewards_copy == 0).all()
    np.testing.assert_array_equal(obs_copy, obs)
    for _ in range(3):
        np.testing.assert_array_equal(copy.step(ahead)[0], venv.step(ahead)[0])


@pytest.mark.parametrize("bad", ["disabled", AutoresetMode.DISABLED, "sometimes"])
def test_an_autoreset_mode_it_does_not_offer_is_refused_by_name(bad):
    with pytest.raises(deepsea_gym.ConfigError, match="autoreset_mode"):
        DeepSeaMiningVectorEnv(num_envs=1, autoreset_mode=bad)


@pytest.mark.slow
def test_gymnasiums_own_vector_envs_take_random_paths_whose_seeds_fit_an_int64():
    # Gymnasium's vector envs put each info value into an array of its type: a path seed above 2**63
    # failed SyncVectorEnv's step with "Python int too large to convert to C long".
    venv = gym.make_vec("deepsea_gym/DeepSeaMining-v0", num_envs=3, vectorization_mode="sync",
                        path="random", randomize=True, max_episode_steps=2)
    _, infos = venv.reset(seed=11)
    seeds = list(infos["path_seed"])
    first_length_m = float(infos["path_length_m"][0])
    for _ in range(6):
        _, _, _, _, infos = venv.step(np.zeros((3, 4), np.float32))
        seeds += list(infos["path_seed"])
    assert len(seeds) == 21 and all(0 <= s < 2**63 for s in seeds)
    # The seed an info reports gives that path again.
    summary = deepsea_gym.evaluate("random", seed=int(seeds[0]), sample_interval_s=50.0)
    assert summary["path"] == f"random-{seeds[0]}" and summary["path_length_m"] == first_length_m
