"""Every kind of bad input is a ConfigError (a ValueError) whose message names the key, the value and the file;
the CLI turns it into one ``deepsea: error:`` line and exit code 2."""

from __future__ import annotations

import math
import shutil

import numpy as np
import pytest

import deepsea_gym
from conftest import CONFIGS, CONTROLS, SCENARIO_HEAD, run_cli
from conftest import tomllib



def config_error(call, *args, **kwargs) -> str:
    with pytest.raises(deepsea_gym.ConfigError) as info:
        call(*args, **kwargs)
    assert isinstance(info.value, ValueError)
    return str(info.value)


def assert_names(message: str, *parts: str) -> None:
    for part in parts:
        assert part in message, f"{part!r} not in {message!r}"


def test_error_types():
    assert issubclass(deepsea_gym.ConfigError, ValueError)
    assert issubclass(deepsea_gym.SimulationError, RuntimeError)


# Each case: the scenario text, then the substrings its message must contain (besides the file name).
SCENARIO_CASES = {
    "unknown_key": (SCENARIO_HEAD + "duraton_s = 5.0\n" + CONTROLS, ["duraton_s"]),
    "negative_duration": (SCENARIO_HEAD.replace("duration_s = 20.0", "duration_s = -5.0") + CONTROLS,
                          ["duration_s", "-5"]),
    "unknown_component": (SCENARIO_HEAD.replace('["miner"]', '["submarine"]') + CONTROLS, ["submarine"]),
    "unknown_system": (SCENARIO_HEAD.replace('"paper"', '"nonexistent_system"') + CONTROLS,
                       ["nonexistent_system"]),
    "controls_out_of_order": (
        SCENARIO_HEAD + CONTROLS.replace("t_s = 0.0", "t_s = 10.0") + CONTROLS.replace("t_s = 0.0", "t_s = 5.0"),
        ["t_s", "5"]),
    "override_unknown_key": (SCENARIO_HEAD + '[overrides]\n"miner.wings" = 2.0\n' + CONTROLS, ["miner.wings"]),
    "override_n": (SCENARIO_HEAD + '[overrides]\n"sediment.n" = 3.0\n' + CONTROLS, ["sediment.n", "3"]),
    "override_k_r": (SCENARIO_HEAD + '[overrides]\n"sediment.k_r" = 1.5\n' + CONTROLS, ["sediment.k_r", "1.5"]),
    "override_phi": (SCENARIO_HEAD + '[overrides]\n"sediment.phi_deg" = 50\n' + CONTROLS,
                     ["sediment.phi_deg", "50"]),
    "override_mass": (SCENARIO_HEAD + '[overrides]\n"miner.mass_air_kg" = -1\n' + CONTROLS,
                      ["miner.mass_air_kg", "-1"]),
}


@pytest.mark.parametrize("case", sorted(SCENARIO_CASES))
def test_bad_scenario_file(case, write_scenario):
    text, parts = SCENARIO_CASES[case]
    path = write_scenario(text, name=f"bad_{case}.toml")
    assert_names(config_error(deepsea_gym.simulate, path), path.name, *parts)


@pytest.mark.parametrize("case", sorted(SCENARIO_CASES))
def test_bad_scenario_dict(case):
    text, parts = SCENARIO_CASES[case]
    assert_names(config_error(deepsea_gym.simulate, tomllib.loads(text)), *parts)


def test_missing_scenario_file(tmp_path):
    path = tmp_path / "no_such_scenario.toml"
    assert_names(config_error(deepsea_gym.simulate, path), "no_such_scenario.toml")


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_non_finite_control_in_dict(value):
    table = tomllib.loads(SCENARIO_HEAD + CONTROLS)
    table["controls"][0]["left_track_m_s"] = value
    assert_names(config_error(deepsea_gym.simulate, table), "left_track_m_s", repr(value))


def test_non_finite_override_in_dict():
    table = tomllib.loads(SCENARIO_HEAD + CONTROLS)
    table["overrides"] = {"sediment.cohesion_pa": math.nan}
    assert_names(config_error(deepsea_gym.simulate, table), "sediment.cohesion_pa", "nan")
    assert_names(config_error(deepsea_gym.load_system, "paper", overrides={"sediment.n": math.inf}),
                 "sediment.n", "inf")


def test_bad_override_in_load_system():
    assert_names(config_error(deepsea_gym.load_system, "paper", overrides={"sediment.n": 3.0}), "sediment.n", "3")
    assert_names(config_error(deepsea_gym.load_system, "paper", overrides={"miner.wings": 1.0}), "miner.wings")


@pytest.fixture
def bad_config_dir(tmp_path):
    """A configs/ folder in tmp_path holding system/bad.toml, a copy of paper.toml for each test to spoil."""
    root = tmp_path / "configs"
    (root / "system").mkdir(parents=True)
    bad = root / "system" / "bad.toml"
    shutil.copy(CONFIGS / "system" / "paper.toml", bad)
    return root, bad


def _spoil(path, old: str, new: str) -> None:
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new, 1))


def test_bad_system_unknown_key(bad_config_dir, write_scenario):
    root, bad = bad_config_dir
    _spoil(bad, "mass_air_kg = 32000.0", "mass_air_kg = 32000.0\nwingspan_m = 3.0")
    assert_names(config_error(deepsea_gym.load_system, "bad", config_dir=root), "bad.toml", "wingspan_m")
    scenario = write_scenario(SCENARIO_HEAD.replace('"paper"', '"bad"') + CONTROLS)
    assert_names(config_error(deepsea_gym.simulate, scenario, config_dir=root), "bad.toml", "wingspan_m")


def test_bad_system_wrong_type(bad_config_dir):
    root, bad = bad_config_dir
    _spoil(bad, "mass_air_kg = 32000.0", 'mass_air_kg = "heavy"')
    assert_names(config_error(deepsea_gym.load_system, "bad", config_dir=root), "bad.toml", "mass_air_kg", "heavy")


def test_bad_system_out_of_range(bad_config_dir):
    root, bad = bad_config_dir
    _spoil(bad, "k_r = 0.28", "k_r = 1.5")
    assert_names(config_error(deepsea_gym.load_system, "bad", config_dir=root), "bad.toml", "k_r", "1.5")


def test_cli_bad_scenario_exits_2(tmp_path, write_scenario):
    path = write_scenario(SCENARIO_HEAD + '[overrides]\n"sediment.n" = 3.0\n' + CONTROLS, name="bad_n.toml")
    proc = run_cli("simulate", path, "--out", tmp_path / "out")
    assert proc.returncode == 2
    assert proc.stderr.startswith("deepsea: error:")
    assert_names(proc.stderr, "sediment.n", "bad_n.toml")
    assert "Traceback" not in proc.stderr
    assert not (tmp_path / "out" / "timeseries.csv").exists()


def test_cli_missing_scenario_exits_2(tmp_path):
    proc = run_cli("simulate", tmp_path / "nope.toml", "--out", tmp_path / "out")
    assert proc.returncode == 2
    assert proc.stderr.startswith("deepsea: error:") and "nope.toml" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_cli_simulation_error_exits_1(tmp_path, monkeypatch, capsys):
    from deepsea_gym import cli

    def blow_up(*args, **kwargs):
        raise deepsea_gym.SimulationError("case.toml: at t = 1.000 s: state is not finite")

    monkeypatch.setattr(cli, "simulate_to", blow_up)
    assert cli.main(["simulate", str(CONFIGS / "scenarios" / "straight.toml"), "--out", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert err == "deepsea: error: case.toml: at t = 1.000 s: state is not finite\n"


def test_config_error_records_every_problem():
    # Several bad overrides at once: one record each, as pydantic-core's ValidationError.errors() gives.
    with pytest.raises(deepsea_gym.ConfigError) as info:
        deepsea_gym.load_system("paper", overrides={"sediment.n": 3.0, "miner.mass_air_kg": -1.0})
    records = info.value.errors()
    by_key = {r["key"]: r for r in records}
    assert {"sediment.n", "miner.mass_air_kg"} <= set(by_key), records
    assert by_key["sediment.n"]["value"] == "3" and by_key["sediment.n"]["allowed"]
    assert all(r["source"].endswith("paper.toml") for r in records)
    assert all(r["message"] in str(info.value) for r in records)
    # One raised by the Python layer: one record, its message only.
    plain = deepsea_gym.ConfigError("somewhere: something")
    assert plain.errors() == [{"key": None, "value": None, "allowed": None, "source": None,
                               "message": "somewhere: something"}]


def test_every_problem_of_a_scenario_file_is_listed_at_once(tmp_path, write_scenario):
    # Four faults that different stages find: an unknown key, a system value its override sets out of range,
    # a control after the end and a command beyond the drive's limit. serde alone stops at the first.
    controls = CONTROLS.replace("left_track_m_s = 0.5", "left_track_m_s = 1.5")
    path = write_scenario('colour = "red"\n' + SCENARIO_HEAD + controls
                          + '[[controls]]\nt_s = 220.0\n[overrides]\n"sediment.phi_deg" = -4.0\n')
    proc = run_cli("--verbose", "simulate", path, "--out", tmp_path / "out")
    assert proc.returncode == 2
    assert_names(proc.stderr, "4 problems", "colour: unknown field", "controls[1].t_s = 220",
                 "sediment.phi_deg = -4", "set by [overrides]", "controls[0].left_track_m_s = 1.5")
    # --verbose: each problem on its own line, as the one-line message words it.
    assert "\n  colour: unknown field" in proc.stderr
    # The same scenario given as a dict: the same four, through the same checks.
    table = tomllib.loads(path.read_text())
    table["system"] = str(CONFIGS / "system" / "paper.toml")
    assert_names(config_error(deepsea_gym.simulate, table), "<scenario>: 4 problems", "colour: unknown field",
                 "controls[1].t_s = 220", "sediment.phi_deg = -4", "controls[0].left_track_m_s = 1.5")


def test_every_problem_of_the_env_arguments_is_listed_at_once():
    import gymnasium as gym

    env_id = "deepsea_gym/DeepSeaPathFollowingYawRate-v0"
    message = config_error(gym.make, env_id, reward={"bogus": 1.0, "progress": "high"},
                           termination={"stall_time_s": "long"})
    assert_names(message, "<env kwargs>: 3 problems", 'reward["bogus"]', 'reward.progress = "high": invalid type',
                 'termination.stall_time_s = "long": invalid type')
    message = config_error(gym.make, env_id, reward={"bogus": 1.0}, termination={"stall_time_s": -5.0})
    assert_names(message, "<env kwargs>: 2 problems", 'reward["bogus"]', "termination.stall_time_s = -5")


def test_path_arguments_are_made_absolute_and_an_empty_one_is_refused(tmp_path, monkeypatch):
    import argparse
    from pathlib import Path

    from deepsea_gym.cli import resolve_paths

    monkeypatch.chdir(tmp_path)
    args = argparse.Namespace(out=Path("runs/x"), config="ppo", scenarios=[Path("a.toml")], seed=3, why="")
    resolve_paths(args, ["--out", "runs/x", "--why", ""])
    assert args.out == tmp_path / "runs" / "x" and args.scenarios == [tmp_path / "a.toml"]
    assert args.config == "ppo" and args.seed == 3 and args.why == "", "what is not a path stays as given"
    for argv in (["evaluate", "--mode", "I", "--out", ""], ["evaluate", "--mode", "I", "--out="]):
        proc = run_cli(*argv, cwd=tmp_path)
        assert proc.returncode == 2 and "--out '': an empty path" in proc.stderr
        assert not (tmp_path / "summary.json").exists(), "nothing written into the current folder"


# -- nothing changed silently --------------------------------------------------------------------------------

@pytest.mark.parametrize("dt", [0.01, 0.25, 0.05, 1.05])
def test_a_control_step_that_is_not_whole_pipeline_steps_is_refused(dt):
    from deepsea_gym.env import DeepSeaMiningEnv

    message = config_error(DeepSeaMiningEnv, control_dt_s=dt)
    assert_names(message, "control_dt_s", str(dt), "whole number of pipeline steps", "0.1 s")


@pytest.mark.parametrize("dt", [0.1, 0.3, 2.0])
def test_whole_pipeline_steps_are_taken_as_given(dt):
    import numpy as np

    from deepsea_gym.env import DeepSeaMiningEnv

    env = DeepSeaMiningEnv(control_dt_s=dt)
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.zeros(4, np.float32))
    assert env.control_dt_s == dt
    assert info["time_s"] == pytest.approx(dt, abs=1e-9)


@pytest.mark.parametrize("action", [np.zeros(4, np.complex128), np.array(["0", "0", "0", "0"]), np.array([None] * 4)],
                         ids=["complex", "string", "object"])
def test_actions_that_are_not_real_numbers_are_refused(action):
    from deepsea_gym.env import DeepSeaMiningEnv
    from deepsea_gym.vector import DeepSeaMiningVecEnv

    env = DeepSeaMiningEnv()
    env.reset(seed=0)
    assert_names(config_error(env.step, action), "action", str(action.dtype), "must be real numbers")
    venv = DeepSeaMiningVecEnv(2)
    venv.reset()
    assert_names(config_error(venv.step, np.stack([action, action])), "action", "must be real numbers")


@pytest.mark.parametrize(
    "name, value, allowed",
    [
        ("num_envs", 2**40, "from 1 to 65536"),
        ("num_envs", 0, "from 1 to 65536"),
        ("num_envs", 2**70, "a 64-bit integer"),
    ],
)
def test_env_counts_have_a_named_range(name, value, allowed):
    from deepsea_gym.vector import DeepSeaMiningVecEnv

    assert_names(config_error(DeepSeaMiningVecEnv, value), name, str(value), allowed)


def test_numpy_scalars_are_numbers():
    from deepsea_gym.env import DeepSeaMiningEnv
    from deepsea_gym.vector import DeepSeaMiningVecEnv

    assert DeepSeaMiningEnv(control_dt_s=np.float32(1.0)).control_dt_s == 1.0
    assert DeepSeaMiningVecEnv(np.int64(2)).num_envs == 2


# -- bounded runs --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("duration, interval, limit", [("1e9", "1.0", "at most 2 GiB of samples in memory"),
                                                     ("1e308", "1.0", "at most 1e12"),
                                                     ("300.0", "1e-9", "at most 2 GiB of samples in memory")])
def test_a_run_too_large_to_hold_is_refused_before_it_starts(write_scenario, duration, interval, limit):
    text = (SCENARIO_HEAD + CONTROLS).replace("duration_s = 20.0", f"duration_s = {duration}")
    text = text.replace("sample_interval_s = 0.5", f"sample_interval_s = {interval}")
    assert f"duration_s = {duration}" in text and f"sample_interval_s = {interval}" in text
    message = config_error(deepsea_gym.simulate, write_scenario(text))
    assert_names(message, "duration_s", "sample_interval_s", limit)
    assert len(message) < 400


@pytest.mark.parametrize(
    "command",
    [
        ["evaluate", "--mode", "I", "--no-plot"],
        ["simulate", str(CONFIGS / "scenarios" / "straight.toml")],
        ["compare", "--random", "0", "--controllers", "baseline"],
        ["validate", "--quick"],
    ],
    ids=["evaluate", "simulate", "compare", "validate"],
)
def test_an_output_folder_that_is_a_file_is_bad_input(tmp_path, command):
    existing = tmp_path / "taken"
    existing.write_text("a user's file")
    proc = run_cli(*command, "--out", existing)
    assert proc.returncode == 2, proc.stderr
    assert "is a file, must be a folder" in proc.stderr and proc.stderr.count("\n") == 1
    assert existing.read_text() == "a user's file"


def test_the_env_step_cap_can_be_set_and_is_checked_and_kept_when_pickled():
    import pickle

    import gymnasium as gym

    env = gym.make("deepsea_gym/DeepSeaMining-v0")
    env.unwrapped.max_episode_steps = 3
    env.reset(seed=0)
    truncated = [env.step(np.zeros(4, np.float32))[3] for _ in range(3)]
    assert truncated == [False, False, True]
    assert pickle.loads(pickle.dumps(env.unwrapped)).max_episode_steps == 3
    for bad in (0, -1, 2**40, 1.5):
        assert_names(config_error(setattr, env.unwrapped, "max_episode_steps", bad), "max_episode_steps", str(bad))


def test_gym_make_gives_the_one_step_cap():
    import gymnasium as gym

    from deepsea_gym import _core, default_config_dir
    from deepsea_gym.env import NO_STEP_CAP

    config_cap = _core.env_step_cap(str(default_config_dir()))
    assert config_cap == 4000
    env = gym.make("deepsea_gym/DeepSeaMining-v0")
    # TimeLimit holds mining.toml's number; the env's own cap is lifted, so there are not two.
    assert env.spec.max_episode_steps == config_cap and env.unwrapped.max_episode_steps == NO_STEP_CAP
    longer = gym.make("deepsea_gym/DeepSeaMining-v0", max_episode_steps=5000)
    assert longer.spec.max_episode_steps == 5000 and longer.unwrapped.max_episode_steps == NO_STEP_CAP
    short = gym.make("deepsea_gym/DeepSeaMining-v0", max_episode_steps=3)
    short.reset(seed=0)
    assert [short.step(np.zeros(4, np.float32))[3] for _ in range(3)] == [False, False, True]
    # Gymnasium's TimeLimit refuses it: a ValueError from 1.3 on, an AssertionError in the 1.2 that RLlib pins.
    with pytest.raises((ValueError, AssertionError), match="max_episode_steps"):
        gym.make("deepsea_gym/DeepSeaMining-v0", max_episode_steps=0)
    # The native vector env truncates itself, at the same number.
    vec = gym.make_vec("deepsea_gym/DeepSeaMining-v0", num_envs=2, vectorization_mode="vector_entry_point")
    assert vec._core.max_episode_steps == config_cap
    vec = gym.make_vec("deepsea_gym/DeepSeaMining-v0", num_envs=2, vectorization_mode="vector_entry_point",
                       max_episode_steps=7)
    assert vec._core.max_episode_steps == 7
    # Made directly, the env keeps its own cap.
    from deepsea_gym.env import DeepSeaMiningEnv

    assert DeepSeaMiningEnv().max_episode_steps == config_cap


def test_a_bad_value_given_as_an_env_keyword_is_named_under_the_arguments():
    from deepsea_gym.vector import DeepSeaMiningVecEnv

    message = config_error(DeepSeaMiningVecEnv, 2, randomize={"current_speed_m_s": [3.0, 3.0]})
    assert message.startswith("<env kwargs>: randomize.current_speed_m_s = [3.0, 3.0]"), message


def test_randomised_ranges_are_checked_against_the_system_they_draw_into():
    """A range whose end the system's own checks refuse (here φ = 0, with the paper's N_γ > 0) is refused
    when the env is made, naming the range, the end and the system's rule; the same range passes on a
    system where that end is allowed."""
    from deepsea_gym.env import DeepSeaMiningEnv

    with pytest.raises(deepsea_gym.ConfigError) as e:
        DeepSeaMiningEnv(path="mode_I", randomize={"sediment_phi_deg": [0.0, 5.0]})
    message = str(e.value)
    assert message.startswith("<env kwargs>: randomize.sediment_phi_deg = [0, 5]: its end 0 sets sediment.phi_deg")
    assert "sediment.n_gamma" in message and "\n" not in message
    DeepSeaMiningEnv(path="mode_I", randomize={"sediment_phi_deg": [0.0, 5.0]}, overrides={"sediment.n_gamma": 0.0})
