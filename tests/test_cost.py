"""The constraint cost (info["cost"], info["cost_terms"]): each term is the indicator of its constraint,
checked against the quantities the same info reports (the deflection, the hose force) with thresholds
chosen so that the constraints bind; 0 for the baseline on mode I with the packaged thresholds; the reward's
penalty terms switched off; bad thresholds named."""

from __future__ import annotations

import numpy as np
import pytest

from deepsea_gym import ConfigError
from deepsea_gym.env import COST_TERMS, DeepSeaMiningEnv
from deepsea_gym.vector import DeepSeaMiningVecEnv, DeepSeaMiningVectorEnv

DEFLECTION_LIMIT_DEG = 8.0  # configs/system/paper.toml [limits]


def _run(steps: int, **kwargs) -> list[dict]:
    env = DeepSeaMiningEnv(path="mode_I", action_mode="residual", **kwargs)
    env.reset(seed=0)
    infos = []
    for _ in range(steps):
        _, _, terminated, truncated, info = env.step(np.zeros(4, np.float32))
        infos.append(info)
        assert not (terminated or truncated)
    return infos


def test_the_baseline_breaks_no_constraint_at_the_packaged_thresholds():
    infos = _run(300)
    assert all(i["cost"] == 0.0 and set(i["cost_terms"]) == set(COST_TERMS) for i in infos)


def test_each_term_is_its_constraints_indicator_of_the_reported_state():
    # Thresholds inside what the baseline does in its first 300 s, so every term takes both values.
    fraction, long_band = 0.3, [-5000.0, 5000.0]
    infos = _run(300, cost={"lift_deflection_fraction": fraction, "hose_long_n": long_band, "buffer_clearance_m": 1e4})
    deflection = np.array([i["lift_deflection_deg"] for i in infos])
    force = np.array([i["hose_force_body_n"] for i in infos])
    expected_deflection = (deflection > fraction * DEFLECTION_LIMIT_DEG).astype(float)
    expected_hose = ((force[:, 0] < long_band[0]) | (force[:, 0] > long_band[1])
                     | (np.abs(force[:, 1]) > 5000.0) | (force[:, 2] < 12500.0) | (force[:, 2] > 22500.0)).astype(float)
    got = {k: np.array([i["cost_terms"][k] for i in infos]) for k in COST_TERMS}
    assert 0 < expected_deflection.sum() < len(infos) and 0 < expected_hose.sum() < len(infos)
    np.testing.assert_array_equal(got["lift_deflection"], expected_deflection)
    np.testing.assert_array_equal(got["hose_force"], expected_hose)
    # The buffer hangs about 190 m above the seafloor: below a 10 km threshold on every step.
    np.testing.assert_array_equal(got["buffer_clearance"], np.ones(len(infos)))
    np.testing.assert_array_equal([i["cost"] for i in infos], sum(got.values()))


def test_penalties_off_leaves_the_constraints_to_the_cost_alone():
    on, off = DeepSeaMiningEnv(path="mode_I"), DeepSeaMiningEnv(path="mode_I", cost={"penalize_in_reward": False})
    assert on.reward_weights["lift_deflection"] > 0 and on.reward_weights["hose_force"] > 0
    assert off.reward_weights["lift_deflection"] == 0.0 and off.reward_weights["hose_force"] == 0.0
    assert {k: v for k, v in off.reward_weights.items() if k not in ("lift_deflection", "hose_force")} == \
        {k: v for k, v in on.reward_weights.items() if k not in ("lift_deflection", "hose_force")}
    tight = {"lift_deflection_fraction": 0.3}
    a = _run(200, cost=tight)
    b = _run(200, cost={**tight, "penalize_in_reward": False})
    assert any(i["reward_terms"]["lift_deflection"] < 0 for i in a)
    assert all(i["reward_terms"]["lift_deflection"] == 0.0 and i["reward_terms"]["hose_force"] == 0.0 for i in b)
    # Same trajectory and the same cost: only the reward changed.
    assert [i["cost"] for i in a] == [i["cost"] for i in b]
    assert [i["path_s_m"] for i in a] == [i["path_s_m"] for i in b]


def test_both_vector_envs_report_the_single_envs_cost():
    # A vertical band the heaving hose's force (17.0-18.9 kN in these steps) crosses in and out of.
    tight = {"hose_vert_n": [17500.0, 22500.0]}
    single = _run(20, cost=tight)
    kwargs = dict(path="mode_I", action_mode="residual", cost=tight)
    sb3 = DeepSeaMiningVecEnv(2, seed=0, threads=1, **kwargs)
    sb3.reset()
    gym_vec = DeepSeaMiningVectorEnv(num_envs=2, threads=1, **kwargs)
    gym_vec.reset(seed=0)
    for i in single:
        _, _, _, sb3_infos = sb3.step(np.zeros((2, 4), np.float32))
        _, _, _, _, vec = gym_vec.step(np.zeros((2, 4), np.float32))
        assert sb3_infos[0]["cost"] == sb3_infos[1]["cost"] == i["cost"]
        assert sb3_infos[1]["cost_terms"] == i["cost_terms"]
        assert vec["_cost"].all() and list(vec["cost"]) == [i["cost"]] * 2
        assert {k: float(vec["cost_terms"][k][1]) for k in COST_TERMS} == i["cost_terms"]
    assert 0 < sum(i["cost"] for i in single) < len(single)


@pytest.mark.parametrize("cost, named", [
    ({"lift_deflection_fraction": 2.0}, ["cost.lift_deflection_fraction", "2", "(0, 1]"]),
    ({"hose_lat_n": [5.0, -5.0]}, ["cost.hose_lat_n", "[5.0, -5.0]", "min <= max"]),
    ({"buffer_clearance_m": -3.0}, ["cost.buffer_clearance_m", "-3", ">= 0"]),
    ({"clearance": 3.0}, ["cost[\"clearance\"]", "not a cost name", "buffer_clearance_m"]),
])
def test_a_bad_threshold_is_named_with_its_value_and_what_is_allowed(cost, named):
    with pytest.raises(ConfigError) as e:
        DeepSeaMiningEnv(path="mode_I", cost=cost)
    for part in named:
        assert part in str(e.value), (part, str(e.value))
