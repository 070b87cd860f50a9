"""The irregular sea as a user meets it: the ship's heave that runs and the peer code share, and its errors."""

import math

import numpy as np
import pytest

import deepsea_gym
from deepsea_gym import ConfigError, _core

JONSWAP = {"ship.sea.spectrum": "jonswap", "ship.sea.hs_m": 4.0, "ship.sea.tp_s": 10.0}


def test_the_regular_sea_is_the_paper_s_harmonic_after_its_ramp():
    times = [8.0 + 0.37 * k for k in range(50)]
    z, rate = _core.ship_heave(times)
    np.testing.assert_allclose(z, [math.sin(2 * math.pi * t / 8.0) for t in times], atol=1e-12)
    np.testing.assert_allclose(rate, [2 * math.pi / 8.0 * math.cos(2 * math.pi * t / 8.0) for t in times], atol=1e-12)


def test_a_run_heaves_the_ship_as_the_core_s_heave_gives_it():
    scenario = {"system": "paper", "components": ["ship", "lift_pipe", "buffer"], "duration_s": 30.0,
                "sample_interval_s": 0.5, "overrides": dict(JONSWAP)}
    run = deepsea_gym.simulate(scenario)
    z, _ = _core.ship_heave(list(run["t_s"]), overrides=JONSWAP)
    np.testing.assert_allclose(run["ship_z_m"], z, rtol=0, atol=1e-12)
    assert np.std(run["ship_z_m"][run["t_s"] > 8.0]) > 0.3, "Hs 4 m heaves the ship by metres"
    # Another seed, another sea.
    other, _ = _core.ship_heave(list(run["t_s"]), overrides={**JONSWAP, "ship.sea.seed": 1})
    assert not np.allclose(other, z)


def test_sea_errors_name_the_key_the_value_and_what_is_allowed():
    with pytest.raises(ConfigError) as e:
        _core.ship_heave([0.0], overrides={"ship.sea.spectrum": "choppy", "ship.sea.hs_m": 40.0})
    message = str(e.value)
    assert "ship.sea.spectrum" in message and "choppy" in message and "jonswap" in message
    with pytest.raises(ConfigError, match=r"ship\.sea\.hs_m = 40: must be in \[0, 20\]"):
        _core.ship_heave([0.0], overrides={"ship.sea.spectrum": "jonswap", "ship.sea.hs_m": 40.0})


def _heave_spread(env, seed: int, steps: int = 120) -> float:
    env.reset(seed=seed)
    z = []
    for _ in range(steps):
        env.step(np.array([0.5, 0.5, 0.5, 0.0], np.float32))
        z.append(env.render_data()["ship_m"][2])
    return float(np.std(z[20:]))


def test_the_env_draws_each_episode_s_sea_state_and_refuses_it_in_a_regular_sea():
    from deepsea_gym.env import DeepSeaMiningEnv

    irregular = {"ship.sea.spectrum": "jonswap"}
    # The regular sea's heave amplitude sets nothing there: its range (mining.toml's [0.5, 1.25]) is refused.
    with pytest.raises(ConfigError, match=r"randomize\.heave_amplitude_m = \[0\.5, 1\.25\]: .*pin it"):
        DeepSeaMiningEnv(path="mode_I", randomize={"sea_hs_m": [1.0, 5.0]}, overrides=irregular)
    env = DeepSeaMiningEnv(path="mode_I", overrides=irregular,
                           randomize={"sea_hs_m": [1.0, 5.0], "sea_tp_s": [6.0, 12.0], "heave_amplitude_m": [1.0, 1.0]})
    spreads = [_heave_spread(env, seed) for seed in (0, 1, 0)]
    assert spreads[0] == spreads[2] and spreads[0] != spreads[1]
    with pytest.raises(ConfigError, match=r'randomize\.sea_hs_m = \[1, 4\]: .*ship\.sea\.spectrum is "regular"'):
        DeepSeaMiningEnv(path="mode_I", randomize={"sea_hs_m": [1.0, 4.0]})
    with pytest.raises(ConfigError, match=r"randomize\.sea_tp_s = \[1\.0, 5\.0\]: must be \[min, max\] with 3"):
        DeepSeaMiningEnv(path="mode_I", randomize={"sea_tp_s": [1.0, 5.0]}, overrides=irregular)


def test_a_sweep_gives_each_seed_its_own_sea_and_keeps_the_regular_sea_as_it_is():
    import json
    from pathlib import Path

    plan = json.loads(_core.plan_sweep(str(Path(__file__).parents[1] / "configs" / "sweeps" / "sea_states.toml")))
    seas = {}
    for e in plan["episodes"]:
        sea = e["system"]["ship"]["sea"]
        if sea["spectrum"] == "regular":
            assert sea["seed"] == 0, "the regular sea's episodes are the system's own"
        else:
            # Each seed its own sea, on a stream other than its path's (seeded by the episode's seed).
            assert sea["seed"] != e["seed"]
            seas.setdefault(sea["hs_m"], set()).add(sea["seed"])
    assert sorted(seas) == [0.875, 1.875, 3.25, 5.0] and all(len(s) == 10 for s in seas.values())
