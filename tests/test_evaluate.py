"""``deepsea evaluate`` and ``deepsea_gym.evaluate``: the coupled system on a path under the baseline."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

import deepsea_gym
from conftest import run_cli

SUMMARY_KEYS = {
    "path_completed", "time_s", "cross_track_rms_m", "cross_track_max_m", "lift_deflection_max_deg",
    "hose_force_long_min_n", "hose_force_long_max_n", "hose_force_lat_absmax_n", "hose_force_vert_mean_n",
    "limit_violations", "paper_comparison",
}


@pytest.fixture(scope="module")
def mode_i():
    return deepsea_gym.evaluate("I")


def test_mode_i_completes_within_limits_and_reports_against_the_paper(mode_i):
    assert SUMMARY_KEYS <= set(mode_i)
    assert mode_i["path_completed"] is True and mode_i["status"] == "completed"
    assert mode_i["limit_violations"] == []
    assert mode_i["lift_deflection_max_deg"] < 8.0
    rows = {row["key"]: row for row in mode_i["paper_comparison"]}
    assert rows["hose_force_vert_mean_n"]["paper"] == 17500.0
    for row in rows.values():
        assert row["difference"] == pytest.approx(row["ours"] - row["paper"])
        assert row["ours"] == pytest.approx(mode_i[row["key"]])


def test_the_time_series_carries_path_and_hose_columns_consistent_with_the_summary(mode_i):
    res = mode_i["result"]
    for name in (
        "t_s",
        "miner_x_m",
        "ship_x_m",
        "buffer_x_m",
        "lift_deflection_deg",
        "hose_force_long_n",
        "hose_force_lat_n",
        "hose_force_vert_n",
        "path_s_m",
        "cross_track_m",
    ):
        assert name in res.columns, name
    assert np.all(np.diff(res["t_s"]) > 0)
    assert res["path_s_m"][-1] >= mode_i["path_length_m"] - 1.0
    # Rows are samples; the summary is over every step, so it bounds them.
    assert float(np.max(np.abs(res["cross_track_m"]))) <= mode_i["cross_track_max_m"] + 1e-12
    assert float(np.max(res["lift_deflection_deg"])) <= mode_i["lift_deflection_max_deg"] + 1e-12
    assert float(np.min(res["hose_force_long_n"])) >= mode_i["hose_force_long_min_n"] - 1e-9
    top = res["lift_top_tension_n"]
    assert mode_i["lift_top_tension_min_n"] - 1e-9 <= float(np.min(top))
    assert float(np.max(top)) <= mode_i["lift_top_tension_max_n"] + 1e-9
    # The ship's heave a sin(w t) swings the hang-off's tension by at least the inertia of what hangs from it,
    # m a w^2 (the lift pipe with its contents and the buffer with its added mass; the lift pipe has no axial
    # added mass), both ways; drag, the hose and the tow add to it, 1.5 times allows them.
    system = deepsea_gym.load_system("paper")
    lp, b, ship = system["lift_pipe"], system["buffer"], system["ship"]
    wall_m2 = np.pi / 4 * (lp["outer_diameter_m"] ** 2 - lp["inner_diameter_m"] ** 2)
    bore_m2 = np.pi / 4 * lp["inner_diameter_m"] ** 2
    mass_kg = ((lp["density_kg_m3"] * wall_m2 + system["contents"]["density_kg_m3"] * bore_m2) * lp["length_m"]
               + b["mass_kg"] + b["added_mass_coefficient"] * system["water"]["density_kg_m3"] * b["volume_m3"])
    inertia_n = mass_kg * ship["heave_amplitude_m"] * (2 * np.pi / ship["heave_period_s"]) ** 2
    swing_n = mode_i["lift_top_tension_max_n"] - mode_i["lift_top_tension_min_n"]
    assert 2 * inertia_n <= swing_n <= 1.5 * 2 * inertia_n, (swing_n, inertia_n)
    assert res["pipe_shape_m"].shape[0] == res.samples


def test_random_paths_are_seeded():
    a = deepsea_gym.evaluate("random", seed=3, overrides={"limits.time_cap_s": 60.0})
    b = deepsea_gym.evaluate("random", seed=3, overrides={"limits.time_cap_s": 60.0})
    c = deepsea_gym.evaluate("random", seed=4, overrides={"limits.time_cap_s": 60.0})
    assert a["status"] == "time_capped" and a["path"] == "random-3"
    np.testing.assert_array_equal(a["result"].table(), b["result"].table())
    assert a["path_length_m"] != c["path_length_m"]


@pytest.mark.slow
def test_cli_evaluate_writes_series_summary_and_figures(tmp_path):
    out = tmp_path / "mode_II"
    proc = run_cli("evaluate", "--mode", "II", "--controller", "baseline", "--out", out)
    assert proc.returncode == 0, proc.stderr
    assert "mode_II (baseline): completed" in proc.stdout
    assert "paper" in proc.stdout and "vertical, mean" in proc.stdout
    summary = json.loads((out / "summary.json").read_text())
    assert summary["path_completed"] is True and summary["limit_violations"] == []
    with open(out / "timeseries.csv", newline="") as f:
        header = next(csv.reader(f))
    assert "cross_track_m" in header and "path_s_m" in header
    for name in ("trajectories.png", "hose_force.png", "deflection.png"):
        data = (out / name).read_bytes()
        assert data.startswith(b"\x89PNG") and len(data) > 10_000, name


@pytest.mark.parametrize("args, words", [
    (["--mode", "III"], ["path", "III", "mode_I"]),
    (["--mode", "I", "--seed", "-1"], ["seed = -1", "integer >= 0"]),
    (["--mode", "I", "--controller", "ppo"], ["controller", "ppo", "pretrained"]),
])
def test_cli_evaluate_refuses_bad_arguments(tmp_path, args, words):
    proc = run_cli("evaluate", *args, "--out", tmp_path / "x")
    assert proc.returncode == 2
    for w in words:
        assert w in proc.stderr, (w, proc.stderr)


def test_evaluate_refuses_a_bad_override_naming_it():
    with pytest.raises(deepsea_gym.ConfigError, match=r"limits\.lift_deflection_max_deg.*-1"):
        deepsea_gym.evaluate("I", overrides={"limits.lift_deflection_max_deg": -1.0})


def test_bench_system_reports_single_and_batch_throughput():
    proc = run_cli("bench", "system", "--json", "--duration", "5", "--batch-duration", "0.5")
    assert proc.returncode == 0, proc.stderr
    report = json.loads(proc.stdout)
    assert report["sim_s_per_wall_s"] > 0 and report["threads"] == 1
    assert report["miner_integrator"] == "backward_euler"
    assert [(row["n"], row["threads"]) for row in report["batch"]] == [(1, 1), (1, 2), (8, 1), (8, 2), (64, 1), (64, 2)]
    assert all(row["system_s_per_wall_s"] > 0 for row in report["batch"])
    by_round = report["batch_64_on_2_threads_over_batch_64_on_1_thread_by_round"]
    assert len(by_round) == report["repeats"] and all(r > 0 for r in by_round)
