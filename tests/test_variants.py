"""The registered variants (configs/env/variants.toml): every id is made by gym.make and make_vec with its
keyword arguments and step cap, passes Gymnasium's env checker, and means what its entry says."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import deepsea_gym
from deepsea_gym import ConfigError, _core

VARIANTS = deepsea_gym.variants()
MINING_STEP_CAP = 4000  # configs/env/mining.toml max_episode_steps


def test_every_variant_is_registered_with_its_entry():
    assert {"DeepSeaMining-v0", "DeepSeaMining-v1", "DeepSeaMiningResidual-v1", "DeepSeaMiningRandomized-v1"} <= set(
        VARIANTS
    )
    for name, v in VARIANTS.items():
        spec = gym.spec(f"deepsea_gym/{name}")
        assert spec.kwargs == v["kwargs"] and spec.max_episode_steps == (v["max_episode_steps"] or MINING_STEP_CAP)
        assert v["difficulty"] and v["description"] and v["success"]
        assert spec.reward_threshold is None  # the return grows with the path's length (variants.toml)


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(VARIANTS))
def test_each_variant_passes_the_env_checker_and_acts_as_its_kwargs_say(name):
    env = gym.make(f"deepsea_gym/{name}")
    check_env(env.unwrapped, skip_render_check=True)
    kwargs = VARIANTS[name]["kwargs"]
    core = env.unwrapped._core
    assert env.unwrapped._kwargs["action_mode"] == kwargs.get("action_mode", "direct")
    _, info = env.reset(seed=3)
    if kwargs.get("path") == "random":
        assert info["path"].startswith("random-") and info["path_seed"] is not None
    else:
        assert info["path"] == "mode_I"
    for key, value in kwargs.get("reward", {}).items():
        assert env.unwrapped.reward_weights[key] == value
    _, _, _, _, info = env.step(np.zeros(4, np.float32))
    assert "cost" in info and core.num_envs == 1
    env.close()


def test_a_variant_through_make_vec_is_the_native_vector_env_with_the_variants_kwargs():
    envs = gym.make_vec("deepsea_gym/DeepSeaMiningResidual-v1", num_envs=2, vectorization_mode="vector_entry_point")
    try:
        assert type(envs).__name__ == "DeepSeaMiningVectorEnv"
        assert envs._env_kwargs["action_mode"] == "residual" and envs._env_kwargs["residual"]["ship_along_m_s"] == 0.15
        obs, _ = envs.reset(seed=1)
        assert obs.shape[0] == 2
    finally:
        envs.close()


def test_a_bad_variants_file_names_the_id_and_key(tmp_path):
    import shutil
    from pathlib import Path

    src = Path(deepsea_gym.default_config_dir())
    dst = tmp_path / "configs"
    shutil.copytree(src, dst)
    text = (dst / "env" / "variants.toml").read_text()
    (dst / "env" / "variants.toml").write_text(text.replace('difficulty = "easy"', 'difficulty = "easy"\nlevel = 2', 1))
    with pytest.raises(ConfigError) as e:
        deepsea_gym.variants(dst)
    assert '"DeepSeaMiningResidual-v1"' in str(e.value) and "level" in str(e.value)
    (dst / "env" / "variants.toml").write_text(
        text.replace('difficulty = "easy"', 'difficulty = "easy"\nmax_episode_steps = 0', 1)
    )
    with pytest.raises(ConfigError, match=r"DeepSeaMiningResidual-v1.*max_episode_steps.*0"):
        _core.env_variants(str(dst))


def test_a_broken_variants_file_warns_at_import_and_keeps_the_original_id(tmp_path):
    import os
    import shutil
    import subprocess
    import sys

    dst = tmp_path / "configs"
    shutil.copytree(deepsea_gym.default_config_dir(), dst)
    (dst / "env" / "variants.toml").write_text('["X-v1"]\ndifficulty = 3\n')
    code = "import gymnasium, deepsea_gym; print(sorted(k for k in gymnasium.registry if k.startswith('deepsea_gym/')))"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env={**os.environ, "DEEPSEA_CONFIG_DIR": str(dst)})
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "['deepsea_gym/DeepSeaMining-v0']"
    assert "X-v1" in proc.stderr and "only deepsea_gym/DeepSeaMining-v0 is registered" in proc.stderr
