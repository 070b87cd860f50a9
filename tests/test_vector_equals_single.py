"""Every env of a vector env is the single env with its seed: on random paths and drawn
conditions, through autoresets, SB3's DeepSeaMiningVecEnv and the Gymnasium vector env (both autoreset
modes) give the observations, rewards, flags and infos of single envs seeded seed + i, entry by entry.
Before, env i > 0 drew its paths from another stream than the single env seeded alike, so on random
paths its `progress` entry (arc length over a different path's length) was wrong."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

from deepsea_gym.env import DeepSeaMiningEnv
from deepsea_gym.vector import DeepSeaMiningVecEnv, DeepSeaMiningVectorEnv

from test_autoreset import assert_same

# More than a second each on a quiet machine: `make test-quick` leaves them out.
pytestmark = pytest.mark.slow

# Random lane patterns with every randomised condition drawn, short episodes so that each env autoresets
# onto new draws twice; the turn entries on, so the path's geometry ahead is in the observation too.
KWARGS = dict(path="random", randomize=True, max_episode_steps=12, task={"turn_observation": True})
ENVS, SEED, STEPS = 3, 5, 30


def actions(steps: int = STEPS) -> np.ndarray:
    return np.random.default_rng(1).uniform(-1, 1, (steps, ENVS, 4)).astype(np.float32)


@pytest.mark.parametrize("mode", [AutoresetMode.SAME_STEP, AutoresetMode.NEXT_STEP])
def test_the_gymnasium_vector_env_is_its_single_envs_on_random_paths(mode):
    theirs = SyncVectorEnv([lambda: DeepSeaMiningEnv(**KWARGS) for _ in range(ENVS)], autoreset_mode=mode)
    ours = DeepSeaMiningVectorEnv(num_envs=ENVS, autoreset_mode=mode, **KWARGS)
    for a, b in zip(ours.reset(seed=SEED), theirs.reset(seed=SEED)):
        assert_same(a, b, "reset")
    seeds_seen = set()
    for t, a in enumerate(actions()):
        got, expected = ours.step(a), theirs.step(a)
        for name, x, y in zip(("obs", "rewards", "terminated", "truncated", "infos"), got, expected):
            assert_same(x, y, f"step {t} {name}")
        seeds_seen.update(s for s in expected[4]["path_seed"] if s is not None)
    # Each env ran three episodes on paths of their own.
    assert len(seeds_seen) == 3 * ENVS


def test_sb3s_vec_env_is_its_single_envs_on_random_paths():
    ours = DeepSeaMiningVecEnv(ENVS, seed=SEED, **KWARGS)
    singles = [DeepSeaMiningEnv(**KWARGS) for _ in range(ENVS)]
    obs = ours.reset()
    for i, env in enumerate(singles):
        first, _ = env.reset(seed=SEED + i)
        np.testing.assert_array_equal(obs[i], first)
    ended = 0
    for t, a in enumerate(actions()):
        obs, rewards, dones, infos = ours.step(a)
        for i, env in enumerate(singles):
            o, r, terminated, truncated, info = env.step(a[i])
            done = terminated or truncated
            assert rewards[i] == np.float32(r) and dones[i] == done, (t, i)
            if done:
                # SB3's convention: the episode's last observation in the info, the next one's first returned.
                ended += 1
                np.testing.assert_array_equal(infos[i]["terminal_observation"], o)
                o, _ = env.reset()
            np.testing.assert_array_equal(obs[i], o, err_msg=f"step {t} env {i}")
            assert_same(infos[i], info, f"step {t} env {i} info")
    assert ended >= 2 * ENVS
