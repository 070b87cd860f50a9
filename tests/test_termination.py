"""The episode's own endings (configs/env/mining.toml [termination], DeepSeaMining-v2): a stall and a tighter
off-path band end an episode as a broken limit does; the baseline never meets them; armed but not firing they
change no id's trajectory, and v2 steps as v1 until its own ending; bad values are refused by key."""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest

import deepsea_gym
from deepsea_gym import ConfigError
from deepsea_gym.env import DeepSeaMiningEnv

V2 = deepsea_gym.variants()["DeepSeaMining-v2"]["kwargs"]["termination"]
LIMIT_WEIGHT = 50.0  # configs/env/mining.toml [reward] limit
STILL = np.zeros(4, np.float32)
STRAIGHT = np.array([0.5, 0.5, 0.5, 0.0], np.float32)  # both tracks and the ship at cruise, 0.5 m/s


def run(env, action, steps=4000):
    """Steps `action` until the episode ends; the number of steps and the last step's reward and info."""
    for k in range(1, steps + 1):
        _, r, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            return k, r, terminated, info
    return steps, r, False, info


def test_v2_is_v1_with_the_endings_and_v1_has_them_off():
    variants = deepsea_gym.variants()
    v1, v2 = variants["DeepSeaMining-v1"]["kwargs"], variants["DeepSeaMining-v2"]["kwargs"]
    assert {k: v for k, v in v2.items() if k != "termination"} == v1
    assert V2 == {"stall_progress_m": 3.0, "stall_time_s": 60.0, "cross_track_max_m": 10.0}
    off = gym.make("deepsea_gym/DeepSeaMining-v1").unwrapped._core.env_config()["termination"]
    assert off == {"stall_progress_m": 0.0, "stall_time_s": 0.0, "cross_track_max_m": 0.0}


def test_standing_still_stalls_after_the_window_as_a_failure_with_the_limit_penalty():
    env = gym.make("deepsea_gym/DeepSeaMining-v2")
    env.reset(seed=0)
    steps, r, terminated, info = run(env, STILL)
    assert (steps, terminated) == (60, True) and info["time_s"] == pytest.approx(60.0)
    assert info["status"] == "limit_broken" and info["is_success"] is False
    assert info["reward_terms"]["limit"] == -LIMIT_WEIGHT and r < -LIMIT_WEIGHT + 1
    (reason,) = info["limit_violations"]
    assert reason.startswith("stalled = ") and "termination.stall_progress_m = 3" in reason
    assert info["TimeLimit.truncated"] is False
    # Without the endings (v1) the same policy runs to the step cap.
    env = DeepSeaMiningEnv(path="mode_I")
    env.reset(seed=0)
    assert run(env, STILL, steps=200)[0] == 200


def test_driving_slowly_above_the_stall_rate_does_not_stall():
    env = DeepSeaMiningEnv(path="mode_I", termination=V2)
    env.reset(seed=0)
    # 0.1 m/s would gain 6 m a minute, twice the 3 m the stall needs.
    steps, *_ = run(env, np.array([0.1, 0.1, 0.1, 0.0], np.float32), steps=240)
    assert steps == 240


@pytest.mark.slow
def test_missing_the_first_turn_ends_at_the_envs_band_not_the_systems():
    env = DeepSeaMiningEnv(path="mode_I", termination=V2)
    env.reset(seed=0)
    steps, r, terminated, info = run(env, STRAIGHT)
    assert terminated and 10.0 < abs(info["cross_track_m"]) < 10.5 and info["status"] == "limit_broken"
    (reason,) = info["limit_violations"]
    assert reason.startswith("off_path_env = ") and "termination.cross_track_max_m = 10" in reason
    assert info["reward_terms"]["limit"] == -LIMIT_WEIGHT
    # The system's own 30 m limit ends the same drive later, as before.
    env = DeepSeaMiningEnv(path="mode_I")
    env.reset(seed=0)
    later, _, terminated, info = run(env, STRAIGHT)
    assert terminated and later > steps and info["limit_violations"][0].startswith("off_path = ")
    assert abs(info["cross_track_m"]) > 30.0


@pytest.mark.slow
@pytest.mark.parametrize("path", ["mode_I", "mode_II", "random:0", "random:4"])
def test_the_baseline_completes_with_the_endings_on(path):
    # random:4 has the baseline's slowest minute of random:0-19 (6.0 m gained; variants.toml).
    env = DeepSeaMiningEnv(path=path, action_mode="residual", termination=V2)
    env.reset(seed=0)
    _, _, terminated, info = run(env, STILL)
    assert terminated and info["is_success"] is True and info["limit_violations"] == [], info["limit_violations"]


def test_a_vector_env_autoresets_a_stalled_episode_and_a_pickle_ends_where_the_original_does():
    venv = deepsea_gym.DeepSeaMiningVecEnv(2, seed=3, **deepsea_gym.variants()["DeepSeaMining-v2"]["kwargs"])
    venv.reset()
    for k in range(1, 61):
        _, rewards, dones, infos = venv.step(np.zeros((2, 4), np.float32))
        assert dones.all() == (k == 60)
    assert all(i["limit_violations"][0].startswith("stalled") and i["episode"]["l"] == 60 for i in infos)
    assert rewards.max() < -LIMIT_WEIGHT + 1
    venv.close()
    env = gym.make("deepsea_gym/DeepSeaMining-v2").unwrapped
    env.reset(seed=5)
    for _ in range(30):
        env.step(STILL)
    copy = pickle.loads(pickle.dumps(env))
    (k1, r1, t1, i1), (k2, r2, t2, i2) = run(env, STILL), run(copy, STILL)
    assert (k1, t1) == (k2, t2) == (30, True) and r1 == r2 and i1["limit_violations"] == i2["limit_violations"]


@pytest.mark.parametrize(
    "termination, words",
    [
        ({"stall_time_s": -1}, ["<env kwargs>", "termination.stall_time_s", "-1", "0 (off)"]),
        (
            {"stall_progress_m": 3.0},
            ["<env kwargs>", "termination.stall_time_s", "0", "together with termination.stall_progress_m"],
        ),
        ({"cross_track_max_m": -1}, ["<env kwargs>", "termination.cross_track_max_m", "-1", "distance > 0"]),
        (
            {"cross_track_max_m": 40},
            ["<env kwargs>", "termination.cross_track_max_m", "40", "(0, 30]", "limits.cross_track_max_m"],
        ),
        ({"stall_m": 5}, ["<env kwargs>", "termination", "stall_m", "stall_progress_m"]),
        # Refused before the core, as every table's non-finite number is.
        ({"stall_progress_m": float("nan"), "stall_time_s": 60}, ["termination", "stall_progress_m", "nan", "finite"]),
    ],
)
def test_bad_termination_values_are_refused_naming_the_key(termination, words):
    with pytest.raises(ConfigError) as e:
        DeepSeaMiningEnv(termination=termination)
    for w in words:
        assert w in str(e.value), (w, str(e.value))


def test_a_bad_value_in_the_env_config_file_names_the_file(tmp_path):
    import shutil

    dst = tmp_path / "configs"
    shutil.copytree(deepsea_gym.default_config_dir(), dst)
    mining = dst / "env" / "mining.toml"
    mining.write_text(mining.read_text().replace("stall_time_s = 0.0", "stall_time_s = -5.0"))
    with pytest.raises(ConfigError) as e:
        DeepSeaMiningEnv(config_dir=dst)
    assert "mining.toml" in str(e.value) and "termination.stall_time_s" in str(e.value) and "-5" in str(e.value)


# -- the endings change nothing but the ending ------------------------------------------------------------

def recorded_actions(name: str, steps: int = 250) -> np.ndarray:
    """Scripted actions: ahead with a counter-rotating turn, and noise (residual: noise)."""
    rng = np.random.default_rng(7)
    a = np.zeros((steps, 4), np.float32)
    a[:, :2] = 0.6
    a[:, 2] = 0.3
    a[100:140, 0], a[100:140, 1] = 0.5, -0.5
    a += rng.normal(0.0, 0.2, a.shape).astype(np.float32)
    if "Residual" in name:
        a = rng.normal(0.0, 0.3, a.shape).astype(np.float32)
    return np.clip(a, -1, 1)


def rollout(name: str, seed: int = 11, **kwargs) -> dict[str, np.ndarray]:
    """`name`'s rollout under `recorded_actions` from reset(seed), resetting when an episode ends."""
    env = gym.make(f"deepsea_gym/{name}", **kwargs)
    obs, _ = env.reset(seed=seed)
    out: dict[str, list] = {"obs": [obs], "rewards": [], "terms": [], "done": [], "cost": []}
    for a in recorded_actions(name):
        obs, r, terminated, truncated, info = env.step(a)
        out["obs"].append(obs)
        out["rewards"].append(r)
        out["terms"].append([info["reward_terms"][k] for k in sorted(info["reward_terms"])])
        out["cost"].append(info["cost"])
        out["done"].append([terminated, truncated])
        if terminated or truncated:
            obs, _ = env.reset()
            out["obs"].append(obs)
    env.close()
    return {k: np.asarray(v) for k, v in out.items()}


# Endings switched on that cannot fire in a 250-step rollout: the stall's window (a day) never fills, and the
# env's band is the system's own 30 m, whose limit ends the episode first.
ARMED_NEVER_FIRING = {"stall_progress_m": 1e-9, "stall_time_s": 86_400.0, "cross_track_max_m": 30.0}


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore:.*out of date")
@pytest.mark.parametrize(
    "name", ["DeepSeaMining-v0", "DeepSeaMining-v1", "DeepSeaMiningResidual-v1", "DeepSeaMiningRandomized-v1"]
)
def test_armed_endings_that_never_fire_leave_every_id_bit_for_bit_as_it_steps_without_them(name):
    # The reference is the same id with the endings off, in the same build: checking them costs the
    # trajectory nothing, whatever the platform's rounding.
    off, armed = rollout(name), rollout(name, termination=ARMED_NEVER_FIRING)
    for key, values in off.items():
        np.testing.assert_array_equal(armed[key], values, err_msg=f"{name}/{key}")
    if name == "DeepSeaMining-v1":
        assert off["done"].any()  # the rollout covers an ending and the reset after it


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore:.*out of date")
def test_v2_steps_as_v1_until_its_own_ending():
    v1, v2 = rollout("DeepSeaMining-v1"), rollout("DeepSeaMining-v2")
    # Every step before v2's first ending is v1's, bit for bit; at it v2 ends where v1 goes on.
    ends = np.flatnonzero(v2["done"].any(axis=1) & ~v1["done"].any(axis=1))
    same = int(ends[0]) if ends.size else len(v1["rewards"])
    assert same > 0
    for key in ("rewards", "terms", "cost", "done"):
        np.testing.assert_array_equal(v2[key][:same], v1[key][:same], err_msg=key)
    np.testing.assert_array_equal(v2["obs"][: same + 1], v1["obs"][: same + 1])
