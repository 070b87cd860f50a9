"""DeepSeaMining-v0: the Gymnasium env, the SB3 VecEnv and the Gymnasium VectorEnv on the Rust batch."""

from __future__ import annotations

import json
import os
import pickle
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import deepsea_gym
from conftest import run_cli
from deepsea_gym.env import OBSERVATION_NAMES, REWARD_TERMS, DeepSeaMiningEnv
from deepsea_gym.vector import DeepSeaMiningVecEnv, DeepSeaMiningVectorEnv

ROOT = Path(__file__).resolve().parents[1]

AHEAD = np.array([0.5, 0.5, 0.5, 0.0], np.float32)


@pytest.mark.slow
@pytest.mark.parametrize("kwargs", [{"path": "mode_I"}, {"path": "mode_II"}, {"path": "random"},
                                    {"path": "random", "randomize": True}])
def test_gymnasium_and_sb3_checkers_pass(kwargs):
    from gymnasium.utils.env_checker import check_env as gym_check
    from stable_baselines3.common.env_checker import check_env as sb3_check

    env = DeepSeaMiningEnv(**kwargs)
    with warnings.catch_warnings():
        warnings.simplefilter("error", category=UserWarning)
        gym_check(env, skip_render_check=True)
    sb3_check(env)


def test_registered_with_its_step_cap_and_vector_entry_point():
    # The step cap has one owner, configs/env/mining.toml: the registration reads its number (for
    # gym.make's TimeLimit, the one cap there: the env's own is lifted) rather than holding a copy.
    spec = gym.spec("deepsea_gym/DeepSeaMining-v0")
    cap = deepsea_gym.load_toml(deepsea_gym.default_config_dir() / "env" / "mining.toml", "env config")[
        "max_episode_steps"
    ]
    assert spec.max_episode_steps == cap
    env = gym.make("deepsea_gym/DeepSeaMining-v0", path="mode_II")
    assert env.spec.max_episode_steps == cap and env.unwrapped.max_episode_steps == 2**32 - 1
    obs, info = env.reset(seed=0)
    assert obs.shape == (len(OBSERVATION_NAMES),) and obs.dtype == np.float32
    assert info["path"] == "mode_II"
    venv = gym.make_vec("deepsea_gym/DeepSeaMining-v0", num_envs=2, vectorization_mode="vector_entry_point")
    assert isinstance(venv.unwrapped, DeepSeaMiningVectorEnv)
    assert venv.metadata["autoreset_mode"] == gym.vector.AutoresetMode.SAME_STEP


def test_step_returns_every_reward_term_and_they_sum_to_the_reward():
    env = DeepSeaMiningEnv()
    env.reset(seed=1)
    for _ in range(3):
        obs, reward, terminated, truncated, info = env.step(AHEAD)
    assert set(info["reward_terms"]) == set(REWARD_TERMS)
    assert reward == pytest.approx(sum(info["reward_terms"].values()))
    assert info["reward_terms"]["progress"] > 0.5  # about 1 at cruise speed
    assert type(reward) is float and type(terminated) is bool and type(truncated) is bool


@pytest.mark.slow
def test_same_seed_same_observations_and_rewards():
    def run(seed):
        env = DeepSeaMiningEnv(path="random", randomize=True)
        out = [env.reset(seed=seed)[0]]
        for _ in range(5):
            o, r, *_ = env.step(AHEAD)
            out.append(np.append(o, r))
        return np.concatenate(out)

    np.testing.assert_array_equal(run(7), run(7))
    assert not np.array_equal(run(7), run(8))


def test_bad_actions_and_calls_out_of_order():
    env = DeepSeaMiningEnv()
    with pytest.raises(RuntimeError, match="reset"):
        env.step(AHEAD)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions\[0\]\[2\].*NaN.*finite"):
        env.step(np.array([0.5, 0.5, np.nan, 0.0], np.float32))
    with pytest.raises(ValueError, match=r"shape \[1, 3\].*\(1, 4\)"):
        env.step(np.zeros(3, np.float32))
    _, _, _, _, info = env.step(np.array([2.0, 0.5, -3.0, 0.0], np.float32))
    assert info["actions_clipped"] == 2
    _, _, _, _, info = env.step(np.array([0.5, 0.5, 1.0, 1.0], np.float32))
    assert info["command_limited"] is True and info["actions_clipped"] == 0


@pytest.mark.parametrize("kwargs, words", [
    ({"path": "nowhere"}, ["path", "nowhere", "mode_I"]),
    ({"reward": {"speed": 1.0}}, ["reward", "speed", "progress"]),
    ({"control_dt_s": 0}, ["control_dt_s", "0"]),
    ({"randomize": {"sediment_phi_deg": [6.0, 5.0]}}, ["randomize.sediment_phi_deg", "6.0"]),
    ({"overrides": {"miner.mass_air_kg": -1.0}}, ["miner.mass_air_kg", "-1"]),
    ({"render_mode": "video"}, ["render_mode", "video"]),
    # Checked once, by the core (the Python layers pass them on as they are).
    ({"path": 5}, ["path", "5"]),
    ({"control_dt_s": "a"}, ["control_dt_s", "'a'", "number"]),
    ({"control_dt_s": 61.0}, ["control_dt_s", "61", "(0, 60]"]),
    ({"max_episode_steps": 0}, ["max_episode_steps", "0"]),
    ({"action_mode": "sideways"}, ["action_mode", "sideways", "residual"]),
])
def test_bad_kwargs_name_the_argument(kwargs, words):
    with pytest.raises(deepsea_gym.ConfigError) as e:
        DeepSeaMiningEnv(**kwargs)
    for w in words:
        assert w in str(e.value), (w, str(e.value))


@pytest.mark.slow
def test_a_pickled_env_steps_identically():
    env = DeepSeaMiningEnv(path="random", randomize=True)
    env.reset(seed=4)
    for _ in range(4):
        env.step(AHEAD)
    copy = pickle.loads(pickle.dumps(env))
    for k in range(4):
        a = np.array([0.4, 0.6 - 0.1 * k, 0.5, 0.05], np.float32)
        o1, r1, *_ = env.step(a)
        o2, r2, *_ = copy.step(a)
        np.testing.assert_array_equal(o1, o2)
        assert r1 == r2


def test_rgb_array_frames():
    from deepsea_gym import render

    env = gym.make("deepsea_gym/DeepSeaMining-v0", render_mode="rgb_array", action_mode="residual")
    env.reset(seed=0)
    first = env.render()
    assert first.shape == (360, 640, 3) and first.dtype == np.uint8
    # Every colour of the drawing is there: path, miner and tracks, lift pipe, hose, modules, floor, water.
    colours = {tuple(c) for c in np.unique(first.reshape(-1, 3), axis=0)}
    for c in (render.PATH, render.MINER, render.TRACK, render.LIFT, render.HOSE, render.MODULE, render.FLOOR,
              render.WATER, render.TEXT):
        assert c in colours, c
    for _ in range(60):
        env.step(np.zeros(env.action_space.shape, np.float32))
    later = env.render()
    # The miner moved 20-odd m: the top view follows it, the path scrolls, the text changed.
    assert (first != later).any(axis=2).mean() > 0.01
    data = env.unwrapped.render_data()
    assert render.frame(data, size=(960, 540)).shape == (540, 960, 3)
    with pytest.raises(ValueError, match="render size"):
        render.frame(data, size=(100, 100))


@pytest.mark.slow
@pytest.mark.parametrize("size", [(640, 360), (1280, 720)])
def test_each_frame_panel_stays_in_its_rectangle(size):
    import importlib.util

    from deepsea_gym import render

    spec = importlib.util.spec_from_file_location("render_frames", ROOT / "docs" / "render_frames.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    width, height = size
    split = int(width * 0.5)
    for name, image in module.frames(size).items():
        colours = lambda region: {tuple(c) for c in np.unique(region.reshape(-1, 3), axis=0)}  # noqa: E731
        top, right = colours(image[:, : split - 1]), colours(image[:, split + 2 :])
        # The top view's path (its green part done; its grey is anti-aliased text's too) never reaches the side
        # view or the display, and the side
        # view's hose, water and seafloor never the top view (the lift pipe's grey is also anti-aliased text's).
        assert render.PATH_DONE in top or render.PATH in top, name
        assert render.PATH_DONE not in right, name
        assert not {render.HOSE, render.WATER, render.FLOOR} & top, name
        # The labels of the ship and the buffer are not covered: their colours' text pixels are there.
        assert render.SHIP in top and render.BUFFER in top, name


@pytest.mark.slow
def test_record_video_records_an_episode(tmp_path):
    # Gymnasium's RecordVideo over the env's rgb_array frames (a short episode: a 60 s time cap).
    from gymnasium.wrappers import RecordVideo

    env = gym.make("deepsea_gym/DeepSeaMining-v0", render_mode="rgb_array", action_mode="residual",
                   overrides={"limits.time_cap_s": 60.0})
    env = RecordVideo(env, str(tmp_path / "videos"), episode_trigger=lambda k: k == 0, disable_logger=True)
    env.reset(seed=0)
    done = False
    while not done:
        _, _, terminated, truncated, _ = env.step(np.zeros(env.action_space.shape, np.float32))
        done = terminated or truncated
    env.close()
    videos = list((tmp_path / "videos").glob("*.mp4"))
    assert len(videos) == 1 and videos[0].stat().st_size > 10_000, videos


@pytest.mark.slow
def test_sb3_vec_env_is_thread_count_independent_and_autoresets_in_the_same_step():
    def run(threads):
        venv = DeepSeaMiningVecEnv(3, seed=11, threads=threads, path="random", randomize=True, max_episode_steps=4)
        obs = [venv.reset()]
        infos = []
        for _ in range(5):
            o, r, d, i = venv.step(np.tile(AHEAD, (3, 1)))
            obs.append(o)
            infos.append((d, i))
        return np.concatenate(obs), infos

    one, infos = run(1)
    two, _ = run(2)
    np.testing.assert_array_equal(one, two)
    dones, info = infos[3]
    assert dones.all()
    for i in info:
        assert i["TimeLimit.truncated"] is True
        assert i["terminal_observation"].shape == (len(OBSERVATION_NAMES),)
        assert i["episode"]["l"] == 4
    # The returned observation is already the next episode's first: progress back at 0.
    assert np.all(one[4 * 3:5 * 3, OBSERVATION_NAMES.index("progress")] == 0.0)


def test_sb3_vec_env_seed_and_attr_contract():
    venv = DeepSeaMiningVecEnv(2, path="mode_I")
    assert venv.seed(5) == [5, 6]
    a = venv.reset()
    venv.seed(5)
    np.testing.assert_array_equal(a, venv.reset())
    assert venv.get_attr("render_mode") == [None, None]
    venv.set_attr("note", "x", indices=[1])
    assert venv.get_attr("note", indices=[1]) == ["x"]
    assert venv.env_is_wrapped(gym.Wrapper) == [False, False]
    assert venv.env_method("progress", indices=0)[0]["path"] == "mode_I"
    with pytest.raises(ValueError, match="shape"):
        venv.step(np.zeros((3, 4), np.float32))
    copy = pickle.loads(pickle.dumps(venv))
    o1, r1, *_ = venv.step(np.tile(AHEAD, (2, 1)))
    o2, r2, *_ = copy.step(np.tile(AHEAD, (2, 1)))
    np.testing.assert_array_equal(o1, o2)


def test_vec_env_misuse_is_refused_at_the_call():
    import warnings

    venv = DeepSeaMiningVecEnv(2, path="mode_I")
    venv.reset()
    # Indices: negative ones from the end, as DummyVecEnv's list takes them; past the end, one clear line.
    assert venv.env_method("progress", indices=-1)[0]["path"] == "mode_I"
    for call in (lambda: venv.get_attr("render_mode", indices=5), lambda: venv.set_attr("x", 1, indices=[0, 2]),
                 lambda: venv.env_method("progress", indices=-3)):
        with pytest.raises(IndexError, match=r"is not an env index; there are 2 envs, 0 to 1"):
            call()
    # Seeds and shapes at the call that gives them, not at the reset or step_wait after.
    with pytest.raises(deepsea_gym.ConfigError, match="seed = -1: must be an integer >= 0"):
        venv.seed(-1)
    with pytest.raises(deepsea_gym.ConfigError, match="seed = 1180591620717411303424"):
        venv.seed(2**70)
    assert venv.seed(np.int64(5)) == [5, 6]
    with pytest.raises(ValueError, match=r"shape \[3, 4\], but must be \(num_envs, 4\) = \(2, 4\)"):
        venv.step_async(np.zeros((3, 4), np.float32))
    venv.close()
    for call in (venv.reset, lambda: venv.step(np.zeros((2, 4), np.float32)), lambda: venv.get_attr("render_mode")):
        with pytest.raises(RuntimeError, match="DeepSeaMiningVecEnv is closed"):
            call()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        DeepSeaMiningVecEnv(1, threads=(os.cpu_count() or 1) + 1)
    assert any("more than this machine's" in str(w.message) for w in caught)


def test_a_reset_refused_leaves_the_env_as_it_was_and_a_closed_vector_env_refuses_calls():
    env = gym.make("deepsea_gym/DeepSeaMining-v0")
    env.reset(seed=np.int64(4))  # a numpy integer, as Python's (Gymnasium alone refuses it)
    obs, *_ = env.step(AHEAD)
    with pytest.raises(deepsea_gym.ConfigError, match="seed = -1"):
        env.reset(seed=-1)
    twin = gym.make("deepsea_gym/DeepSeaMining-v0")
    twin.reset(seed=4)
    twin.step(AHEAD)
    np.testing.assert_array_equal(env.step(AHEAD)[0], twin.step(AHEAD)[0])
    env.close()
    env.reset()  # a single env is reusable after close(), as Gymnasium's own are
    vector = gym.make_vec("deepsea_gym/DeepSeaMining-v0", num_envs=2, vectorization_mode="vector_entry_point")
    vector.reset(seed=np.int64(3))
    vector.close()
    with pytest.raises(RuntimeError, match="DeepSeaMiningVectorEnv is closed"):
        vector.step(np.zeros((2, 4), np.float32))


@pytest.mark.slow
def test_ppo_runs_a_few_updates_on_the_native_vec_env():
    import torch
    from stable_baselines3 import PPO

    torch.set_num_threads(1)
    venv = DeepSeaMiningVecEnv(2, seed=0, path="mode_I")
    model = PPO("MlpPolicy", venv, n_steps=16, batch_size=16, n_epochs=1, seed=0, device="cpu")
    model.learn(total_timesteps=64)
    assert model.num_timesteps >= 64


def test_gymnasium_vector_env_same_step_autoreset():
    venv = DeepSeaMiningVectorEnv(num_envs=2, max_episode_steps=2)
    obs, _ = venv.reset(seed=3)
    first = obs.copy()
    venv.step(np.tile(AHEAD, (2, 1)))
    obs, rewards, terminated, truncated, infos = venv.step(np.tile(AHEAD, (2, 1)))
    assert truncated.all() and not terminated.any()
    assert infos["_final_obs"].all()
    assert infos["final_obs"][0].shape == (len(OBSERVATION_NAMES),)
    # Fixed path, no randomisation: the next episode starts where the first did.
    np.testing.assert_array_equal(obs, first)
    # Gymnasium's vector style: a dict value is a dict of arrays, each beside its "_name" mask; the ended
    # step's info is under final_info, the new episode's reset info at the top level.
    assert {k for k in infos["final_info"]["reward_terms"] if not k.startswith("_")} == set(REWARD_TERMS)
    assert "reward_terms" not in infos and infos["time_s"].tolist() == [0.0, 0.0]


@pytest.mark.slow
def test_bench_env_reports_native_and_dummy_throughput(tmp_path):
    # On another system file, whose miner integrator the report names.
    paper = (deepsea_gym.default_config_dir() / "system" / "paper.toml").read_text()
    system = tmp_path / "paper_tr_bdf2.toml"
    system.write_text(paper.replace('miner_integrator = "backward_euler"', 'miner_integrator = "tr_bdf2"'))
    proc = run_cli("bench", "env", "--json", "--steps", "2", "--system", system)
    assert proc.returncode == 0, proc.stderr
    report = json.loads(proc.stdout)
    assert report["system"] == str(system) and report["miner_integrator"] == "tr_bdf2"
    assert [r["num_envs"] for r in report["native"]] == [1, 16, 64]
    assert report["dummy_vec_env_16_steps_per_s"] > 0 and report["ratio_16"] > 0
    assert report["native_16_random_actions_steps_per_s"] > 0
    n16 = next(r["steps_per_s"] for r in report["native"] if r["num_envs"] == 16)
    assert report["random_over_straight_16"] == report["native_16_random_actions_steps_per_s"] / n16
    assert report["render_ms_per_frame"] > 0


@pytest.mark.slow
def test_a_zero_residual_action_drives_like_the_baseline():
    env = DeepSeaMiningEnv(path="mode_I", action_mode="residual")
    env.reset(seed=0)
    steps = 0
    while True:
        _, _, terminated, truncated, info = env.step(np.zeros(4, np.float32))
        steps += 1
        if terminated or truncated:
            break
    assert info["is_success"] is True and terminated
    baseline = deepsea_gym.evaluate("I", sample_interval_s=10.0)
    # The env checks completion once per 1 s step, the evaluation every 0.1 s.
    assert baseline["time_s"] <= steps <= baseline["time_s"] + 1.0


def test_the_baseline_action_is_zero_for_residual_the_command_for_direct_and_refused_for_yaw_rate():
    from deepsea_gym.vector import DeepSeaMiningVectorEnv

    residual = DeepSeaMiningEnv(path="mode_I", action_mode="residual")
    residual.reset(seed=0)
    assert residual.baseline_action().tolist() == [0.0] * 4
    heading = DeepSeaMiningVectorEnv(num_envs=2, path="mode_I", action_mode="heading")
    heading.reset(seed=0)
    a = heading.baseline_actions()
    # At the start: the start ramp's speed (a twentieth of cruise), the path's heading, the ship as it tows.
    assert a.shape == (2, 4) and a.dtype == np.float32 and np.all(np.abs(a) <= 1)
    assert np.all(a[:, 2:] == 0) and np.all(a[:, 0] > 0)
    with pytest.raises(deepsea_gym.ConfigError, match="action_mode = \"yaw_rate\""):
        DeepSeaMiningEnv(path="mode_I", action_mode="yaw_rate").baseline_action()


@pytest.mark.slow
def test_episodes_start_yawed_and_in_a_current():
    """The static shape every episode starts from is solved with the miner yawed and in a current (its
    direction and turn with depth from configs/env/mining.toml: any direction, so mostly across the
    ship-miner plane; the solver used to fail at any yaw, then across the plane)."""
    env = DeepSeaMiningEnv(path="random", randomize={"current_speed_m_s": [0.05, 0.1],
                                                     "initial_heading_deg": [-15.0, 15.0]})
    headings = []
    for seed in range(6):
        obs, _ = env.reset(seed=seed)
        headings.append(float(obs[1]))  # sin of the heading error
        obs, *_ = env.step(np.zeros(4, np.float32))
        assert np.all(np.isfinite(obs))
    assert max(abs(h) for h in headings) > np.sin(np.radians(3.0))
