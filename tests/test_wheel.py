"""The installed package, as a user gets it: both wheels built from this checkout, installed into a
temporary folder (not a new venv: torch would be downloaded again; the test env's dependencies are used),
and used from a temporary working directory with no configs/ around and no $DEEPSEA_CONFIG_DIR, so
nothing of the checkout can leak in: the env, a short evaluate, and the bundled policy."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

# More than a second each on a quiet machine: `make test-quick` leaves them out.
pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("wheel")
    wheels, target = tmp / "wheels", tmp / "site"
    bin_dir = Path(sys.executable).parent
    subprocess.run([bin_dir / "maturin", "build", "--release", "--out", wheels], cwd=ROOT, check=True,
                   capture_output=True)
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-w", wheels,
                    ROOT / "training"], check=True, capture_output=True)
    built = sorted(wheels.glob("*.whl"))
    assert [w.name.split("-")[0] for w in built] == ["deepsea_gym", "deepsea_training"], built
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "--target", target, *built], check=True,
                   capture_output=True)
    work = tmp / "elsewhere"
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if k != "DEEPSEA_CONFIG_DIR"}
    env |= {"PYTHONPATH": str(target), "XDG_CACHE_HOME": str(tmp / "cache"), "MPLBACKEND": "Agg"}
    return {"target": target, "work": work, "env": env, "wheels": built}


def run(installed, *args):
    return subprocess.run([sys.executable, *args], cwd=installed["work"], env=installed["env"],
                          capture_output=True, text=True, timeout=600)


def test_wheels_carry_the_configs_and_the_bundled_policy(installed):
    import zipfile

    gym_wheel, training_wheel = installed["wheels"]
    training_names = zipfile.ZipFile(training_wheel).namelist()
    assert "deepsea_training/policies/pretrained/model.zip" in training_names
    assert "deepsea_training/policies/pretrained/vecnormalize.pkl" in training_names
    # The configs are embedded in the extension, not files beside it: the paper system's text is in it.
    with zipfile.ZipFile(gym_wheel) as wheel:
        assert not any(n.startswith("configs/") for n in wheel.namelist())
        extension = next(n for n in wheel.namelist() if n.startswith("deepsea_gym/_core") and n.endswith(".so"))
        assert (ROOT / "configs/system/paper.toml").read_bytes() in wheel.read(extension)


def test_env_and_evaluate_from_another_directory(installed):
    script = textwrap.dedent(f"""
        import deepsea_gym, gymnasium as gym
        assert deepsea_gym.__file__.startswith({str(installed["target"])!r}), deepsea_gym.__file__
        env = gym.make("deepsea_gym/DeepSeaMining-v0", path="mode_I")
        env.reset(seed=0)
        for _ in range(5):
            env.step(env.action_space.sample())
        s = deepsea_gym.evaluate("I", overrides={{"limits.time_cap_s": 30.0}}, plot=False)
        print(s["status"], deepsea_gym.default_config_dir())
    """)
    proc = run(installed, "-c", script)
    assert proc.returncode == 0, proc.stderr
    status, config_dir = proc.stdout.split()
    assert status == "time_capped"
    assert config_dir.startswith(installed["env"]["XDG_CACHE_HOME"]), config_dir
    proc = run(installed, "-m", "deepsea_gym", "evaluate", "--mode", "I", "--out", "base", "--no-plot")
    assert proc.returncode == 0, proc.stderr
    assert (installed["work"] / "base" / "summary.json").is_file()


def test_bundled_policy_from_another_directory(installed):
    proc = run(installed, "-c", "import deepsea_training; print(deepsea_training.PRETRAINED)")
    assert proc.returncode == 0 and proc.stdout.startswith(str(installed["target"])), (proc.stdout, proc.stderr)
    proc = run(installed, "-m", "deepsea_gym", "evaluate", "--mode", "I", "--controller", "pretrained",
               "--out", "pretrained", "--no-plot")
    assert proc.returncode == 0, proc.stderr
    assert "pretrained" in proc.stdout


def test_train_by_config_name_from_another_directory(installed):
    # `--config NAME` is looked up where the configs are: here the packaged ones.
    proc = run(installed, "-m", "deepsea_gym", "train", "--config", "demo", "--timesteps", "512", "--out", "run",
               "--no-progress-bar")
    assert proc.returncode == 0, proc.stderr
    assert (installed["work"] / "run" / "model.zip").is_file()
