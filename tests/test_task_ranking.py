"""The default task's reward ranks behaviours as a user would, before anything trains on it: on modes I, II
and random:0-19, standing still < driving the first lane and stopping before its turn < a clumsy turn that
completes < the baseline controller, by clear margins, for the return and for the discounted return (at the
training discount) from 15 m before the first turn, which is what a learner sees there. The margins were
set before the run from what the ranking is for: giving up must cost far more than any turn (a quarter of
the baseline's return), and accuracy must still pay over clumsiness (5 %)."""

from __future__ import annotations

import pytest

from deepsea_gym import variants
from deepsea_gym.scripted import POLICIES, TASK, rollout

PATHS = ["mode_I", "mode_II"] + [f"random:{k}" for k in range(20)]


@pytest.fixture(scope="module")
def results():
    return {path: {p: rollout(p, path) for p in POLICIES} for path in PATHS}


@pytest.mark.slow
@pytest.mark.parametrize("path", PATHS)
def test_the_returns_rank_the_scripted_policies_as_a_user_would(results, path):
    r = {p: v["return"] for p, v in results[path].items()}
    base = r["baseline"]
    assert r["still"] + 100 < r["lane_then_stop"], r
    assert r["lane_then_stop"] + 0.25 * base < r["clumsy_turn"], r
    assert r["clumsy_turn"] + 0.05 * base < base, r
    got = results[path]
    assert not got["still"]["completed"] and not got["lane_then_stop"]["completed"]
    assert got["clumsy_turn"]["completed"] and got["baseline"]["completed"], {p: v["status"] for p, v in got.items()}


@pytest.mark.slow
@pytest.mark.parametrize("path", PATHS)
def test_from_before_the_first_turn_the_discounted_returns_rank_them_alike(results, path):
    d = {p: v["discounted_from_turn"] for p, v in results[path].items() if p != "still"}
    base = d["baseline"]
    assert d["lane_then_stop"] + 0.5 * abs(base) < d["clumsy_turn"], d
    assert d["clumsy_turn"] + 0.05 * base < base, d


@pytest.mark.slow
def test_no_failure_keeps_what_going_on_earns_and_the_penalties_stay_bounded(results):
    task = variants()[TASK]["kwargs"]
    cap = task["task"]["penalty_cap"]
    # At most the progress of a cruise step (the progress term pays about 1 per step at cruise).
    assert 0 < cap <= task["reward"]["progress"]
    for path, got in results.items():
        for p, v in got.items():
            assert v["most_penalty_per_step"] <= cap + 1e-9, (path, p, v["most_penalty_per_step"])
        # Stopping before the turn ends in a failure that keeps its banked progress less the failure's cost;
        # going on from there earns the rest of the path and the completion bonus: more, on every path.
        assert got["lane_then_stop"]["return"] < got["clumsy_turn"]["return"] - task["reward"]["limit"]


@pytest.mark.parametrize("algorithm", ["ppo", "sac"])
def test_the_default_training_configs_are_the_benchmarks_of_the_default_task(algorithm):
    from deepsea_gym import default_config_dir
    from deepsea_gym.env import DEFAULT_TASK
    from deepsea_training.config import load

    train = default_config_dir() / "train"
    named, bench = load(train / f"{algorithm}.toml"), load(train / "benchmark" / f"{DEFAULT_TASK}_{algorithm}.toml")
    assert named.variant == DEFAULT_TASK
    assert {k: v for k, v in vars(named).items() if k != "source"} == {
        k: v for k, v in vars(bench).items() if k != "source"
    }


@pytest.mark.parametrize("algorithm", ["ppo", "sac"])
def test_the_heading_tasks_benchmark_configs_are_the_yaw_rate_tasks(algorithm):
    # What docs/benchmark.md compares: one set of hyperparameters for the two inner loops.
    from deepsea_gym import default_config_dir
    from deepsea_training.config import load

    bench = default_config_dir() / "train" / "benchmark"
    heading = load(bench / f"DeepSeaPathFollowingHeading-v0_{algorithm}.toml")
    yaw_rate = load(bench / f"DeepSeaPathFollowingYawRate-v0_{algorithm}.toml")
    assert heading.variant == "DeepSeaPathFollowingHeading-v0"
    # The variants' kwargs differ in the action mode alone; the hyperparameters not at all.
    assert (heading.env.pop("action_mode"), yaw_rate.env.pop("action_mode")) == ("heading", "yaw_rate")
    assert {k: v for k, v in vars(heading).items() if k not in ("source", "variant")} == {
        k: v for k, v in vars(yaw_rate).items() if k not in ("source", "variant")
    }
