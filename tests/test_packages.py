"""The environment package depends on no training code: it imports none, and the ``deepsea`` command
works without the training package, whose commands reach it through entry points only."""

from __future__ import annotations

import re
import subprocess
import sys

import pytest

import deepsea_gym
from conftest import REPO, run_cli

# deepsea_gym's CLI with the training package made unimportable and its entry points hidden: as if it
# were not installed.
WITHOUT_TRAINING = """
import sys
import importlib.metadata as metadata
sys.modules["deepsea_training"] = None
_entry_points = metadata.entry_points
metadata.entry_points = lambda **kw: [] if kw.get("group", "").startswith("deepsea.") else _entry_points(**kw)
from deepsea_gym.cli import main
sys.exit(main(sys.argv[1:]))
"""


def without_training(*args) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", WITHOUT_TRAINING, *map(str, args)], capture_output=True,
                          text=True, timeout=600)


def test_deepsea_gym_imports_no_training_code():
    package = REPO / "py_env" / "python" / "deepsea_gym"
    importing = [p.relative_to(REPO) for p in package.rglob("*.py")
                 if re.search(r"^\s*(from|import)\s+deepsea_training", p.read_text(), re.M)]
    assert importing == []
    training = REPO / "training" / "deepsea_training"
    assert [p.name for p in training.glob("*.py") if "deepsea_gym.cli" in p.read_text()] == []


def test_without_the_training_package_train_says_how_to_install_it():
    proc = without_training("train", "--config", "configs/train/demo.toml")
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "pip install deepsea-training" in proc.stderr, proc.stderr
    proc = without_training("--help")
    assert proc.returncode == 0
    for name in ("simulate", "bench", "evaluate", "view", "validate", "demo"):
        assert name in proc.stdout
    assert "train PPO" not in proc.stdout


@pytest.mark.slow
def test_without_the_training_package_the_baseline_evaluates_and_trained_controllers_say_why_not(tmp_path):
    proc = without_training("evaluate", "--mode", "I", "--out", tmp_path / "b", "--no-plot")
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "b" / "summary.json").is_file()
    proc = without_training("evaluate", "--mode", "I", "--controller", "pretrained", "--out", tmp_path / "p")
    assert proc.returncode == 2 and "pip install deepsea-training" in proc.stderr, proc.stderr


def test_with_the_training_package_its_commands_are_listed():
    proc = run_cli("--help")
    assert proc.returncode == 0
    # A name longer than the column puts its help on the next line.
    listed = re.findall(r"^ {4}(\w+)(?: |$)", proc.stdout, re.M)
    assert sorted(listed) == sorted(
        [
            "simulate",
            "bench",
            "sweep",
            "evaluate",
            "view",
            "compare",
            "bundle",
            "train",
            "benchmark",
            "validate",
            "demo",
        ]
    )


def test_one_toml_reader_names_the_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("a = [1,\n")
    with pytest.raises(deepsea_gym.ConfigError, match=r"bad\.toml: not valid TOML"):
        deepsea_gym.load_toml(bad, "training config")
    with pytest.raises(deepsea_gym.ConfigError, match=r"none\.toml: no such training config"):
        deepsea_gym.load_toml(tmp_path / "none.toml", "training config")


@pytest.mark.parametrize("seed", [-1, 1.5, True, "3"])
def test_seeds_are_checked_once_naming_the_argument(seed):
    # The core owns the seed rule (deepsea_core::io::env::seed); the bindings convert the Python value and
    # name the argument when its type is wrong.
    with pytest.raises(deepsea_gym.ConfigError, match=r"seed = .*: must be an integer"):
        deepsea_gym.evaluate("random", seed=seed)


def test_a_command_package_that_cannot_be_imported_is_left_out_with_one_line(monkeypatch, capsys):
    import importlib.metadata

    from deepsea_gym import cli

    broken = importlib.metadata.EntryPoint("train", "no_such_package.commands:train", cli.COMMANDS_GROUP)
    monkeypatch.setattr(
        importlib.metadata, "entry_points", lambda group=None: [broken] if group == cli.COMMANDS_GROUP else []
    )
    assert cli.discover_commands() == {}
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "command 'train' from no_such_package.commands:train is left out" in err


def test_the_version_is_the_installed_distribution_s():
    from importlib.metadata import version

    import deepsea_gym

    assert deepsea_gym.__version__ == version("deepsea-gym")
    proc = run_cli("--version")
    assert proc.returncode == 0 and proc.stdout.strip() == f"deepsea {deepsea_gym.__version__}", (
        proc.stdout + proc.stderr
    )


# The base install, as `pip install deepsea-gym` gives it: no SB3, no torch (the sb3 extra brings them).
WITHOUT_SB3 = """
import sys
sys.modules["stable_baselines3"] = None
sys.modules["torch"] = None
import gymnasium as gym
import deepsea_gym
from deepsea_gym.vector import DeepSeaMiningVecEnv, DeepSeaMiningVectorEnv
env = gym.make("deepsea_gym/DeepSeaPathFollowingYawRate-v0")
env.reset(seed=0)
env.step(env.action_space.sample())
vec = gym.make_vec("deepsea_gym/DeepSeaPathFollowingYawRate-v0", num_envs=2, vectorization_mode="vector_entry_point")
vec.reset(seed=0)
try:
    DeepSeaMiningVecEnv(2)
except ImportError as e:
    print("refused:", e)
"""


@pytest.mark.slow
def test_the_base_install_works_without_sb3_and_torch_and_says_what_sb3s_vec_env_needs():
    proc = subprocess.run([sys.executable, "-c", WITHOUT_SB3], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert "refused: DeepSeaMiningVecEnv is SB3's VecEnv" in proc.stdout
    assert "pip install 'deepsea-gym[sb3]'" in proc.stdout


def test_the_views_an_evaluation_asks_for_are_checked_before_it_runs(monkeypatch, tmp_path):
    import importlib.util

    from deepsea_gym import ConfigError

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name in ("plotly", "imageio_ffmpeg") else real(name, *a))
    with pytest.raises(ConfigError) as e:
        deepsea_gym.evaluate("I", out=tmp_path / "run", video=tmp_path / "run.mp4", html=True)
    assert "a video needs imageio-ffmpeg; a replay page needs plotly" in str(e.value)
    assert 'pip install "deepsea-gym[views]"' in str(e.value)
    assert not (tmp_path / "run").exists(), "refused before the run, nothing written"
