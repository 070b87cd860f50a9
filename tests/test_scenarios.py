"""The shipped scenarios, the dict form of a scenario, and the ``deepsea simulate`` outputs."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

import deepsea_gym
from conftest import CONTROLS, REQUIRED_COLUMNS, SCENARIO_HEAD, SCENARIOS, run_cli
from conftest import tomllib


SHIPPED = ["straight", "turn_left", "stop_and_go", "soft_sediment"]
PIPELINE_SHIPPED = ["pipe_tow_in_current", "pipe_hose_lazy_wave"]
PIPELINE_COLUMNS = ["t_s", "ship_x_m", "ship_y_m", "ship_z_m", "buffer_x_m", "buffer_y_m", "buffer_z_m",
                    "lift_deflection_deg", "lift_max_tilt_deg", "lift_top_tension_n"]
_cache: dict[str, deepsea_gym.SimulationResult] = {}


def shipped(name: str) -> deepsea_gym.SimulationResult:
    """Each shipped scenario is simulated once per test session."""
    if name not in _cache:
        _cache[name] = deepsea_gym.simulate(SCENARIOS / f"{name}.toml")
    return _cache[name]


def at(res, column: str, t_s: float) -> float:
    return float(np.interp(t_s, res["t_s"], res[column]))


def test_shipped_scenarios_are_all_there():
    assert sorted(p.stem for p in SCENARIOS.glob("*.toml")) == sorted(SHIPPED + PIPELINE_SHIPPED)


@pytest.mark.parametrize("name", SHIPPED)
def test_scenario_has_required_columns_finite_and_equal_length(name):
    res = shipped(name)
    scenario = tomllib.loads((SCENARIOS / f"{name}.toml").read_text())
    assert isinstance(res, dict)
    assert list(res.keys()) == res.columns
    missing = [c for c in REQUIRED_COLUMNS if c not in res.columns]
    assert not missing
    lengths = {len(res[c]) for c in res.columns}
    assert len(lengths) == 1 and lengths.pop() >= 2
    for c in res.columns:
        assert res[c].ndim == 1 and res[c].dtype == np.float64
        assert np.all(np.isfinite(res[c])), c
    t = res["t_s"]
    assert t[0] == pytest.approx(0.0)
    assert np.all(np.diff(t) > 0)
    assert t[-1] == pytest.approx(scenario["duration_s"], abs=scenario["sample_interval_s"])
    assert set(res.config) >= {"scenario", "system", "dt_s"}
    assert res.config["dt_s"] > 0


def test_straight_goes_east_without_turning():
    res = shipped("straight")
    assert res["miner_x_m"][-1] > 0.5 * 0.5 * 120.0  # well over half the track travel, however it slips
    assert abs(res["miner_y_m"][-1]) < 0.5
    assert abs(res["miner_yaw_deg"][-1]) < 1.0
    assert np.all(res["miner_sinkage_m"][len(res["t_s"]) // 2:] > 0)


def test_turn_left_turns_counter_clockwise():
    res = shipped("turn_left")
    late = res["t_s"] > 20.0
    assert np.mean(res["miner_yaw_rate_deg_s"][late]) > 0
    assert at(res, "miner_y_m", 30.0) > 0  # heading turns from +x towards +y (north)


def test_stop_and_go_stops_then_reverses():
    res = shipped("stop_and_go")
    assert abs(at(res, "track_speed_left_m_s", 85.0)) < 0.01
    assert abs(at(res, "miner_u_m_s", 85.0)) < 0.01
    assert at(res, "track_speed_right_m_s", 140.0) == pytest.approx(-0.3, abs=0.01)
    assert res["miner_x_m"][-1] < at(res, "miner_x_m", 90.0)


def test_soft_sediment_slips_more_than_the_default():
    soft, base = shipped("soft_sediment"), shipped("straight")
    assert soft.config["system"]["sediment"]["phi_deg"] == pytest.approx(4.0)
    assert soft.config["system"]["sediment"]["cohesion_pa"] == pytest.approx(3000.0)
    late = base["t_s"] > 60.0
    assert np.mean(np.abs(soft["slip_left"][late])) > np.mean(np.abs(base["slip_left"][late]))


def test_dict_scenario_matches_the_file(write_scenario):
    table = tomllib.loads(SCENARIO_HEAD + CONTROLS)
    from_dict = deepsea_gym.simulate(table)
    from_file = deepsea_gym.simulate(write_scenario())
    assert from_dict.columns == from_file.columns
    for c in from_dict.columns:
        np.testing.assert_array_equal(from_dict[c], from_file[c])


def test_record_elements_gives_per_track_arrays():
    table = tomllib.loads(SCENARIO_HEAD + CONTROLS)
    res = deepsea_gym.simulate(table, record_elements=True)
    plain = deepsea_gym.simulate(table)
    assert not any(k.startswith("element_") for k in plain)
    n = res.config["system"]["miner"]["elements_per_track"]
    rows = len(res["t_s"])
    for key in ["sinkage_m", "normal_n", "longitudinal_n", "lateral_n", "grouser_n", "side_bulldozing_n", "s_m"]:
        arr = res[f"element_{key}"]
        assert arr.shape == (rows, 2, n), key
        assert np.all(np.isfinite(arr)), key
    assert np.all(res["element_normal_n"] >= 0)


def test_load_system_returns_the_resolved_config():
    cfg = deepsea_gym.load_system("paper")
    assert cfg["miner"]["mass_air_kg"] == pytest.approx(32000.0)
    cfg = deepsea_gym.load_system("paper", overrides={"sediment.phi_deg": 4.5})
    assert cfg["sediment"]["phi_deg"] == pytest.approx(4.5)


@pytest.mark.slow
def test_cli_simulate_writes_csv_and_summary(tmp_path, write_scenario):
    out = tmp_path / "out"
    scenario = write_scenario()
    proc = run_cli("simulate", scenario, "--out", out)
    assert proc.returncode == 0, proc.stderr
    assert "case" in proc.stdout
    with open(out / "timeseries.csv", newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    assert [c for c in REQUIRED_COLUMNS if c not in header] == []
    assert len(body) >= 2 and all(len(r) == len(header) for r in body)
    table = np.array(body, dtype=float)
    assert np.all(np.isfinite(table))

    summary = json.loads((out / "summary.json").read_text())
    assert summary["scenario"].endswith("case.toml")
    assert set(summary["columns"]) == set(header)
    for name in header:
        stats = summary["columns"][name]
        assert set(stats) == {"min", "mean", "max"}
        assert stats["min"] <= stats["mean"] <= stats["max"]
    col = header.index("miner_x_m")
    assert summary["columns"]["miner_x_m"]["max"] == pytest.approx(table[:, col].max())
    assert summary["config"]["system"]["miner"]["mass_air_kg"] == pytest.approx(32000.0)
    assert summary["config"]["scenario"]["duration_s"] == pytest.approx(20.0)
    assert not any(out.glob("*.png"))


@pytest.mark.slow
def test_cli_simulate_plot_writes_three_pngs(tmp_path):
    out = tmp_path / "straight"
    proc = run_cli("simulate", SCENARIOS / "straight.toml", "--out", out, "--plot")
    assert proc.returncode == 0, proc.stderr
    for name in ["trajectory.png", "speeds_slip.png", "forces.png"]:
        data = (out / name).read_bytes()
        assert data.startswith(b"\x89PNG") and len(data) > 10_000, name


@pytest.mark.slow
def test_cli_demo_runs_every_scenario(tmp_path):
    proc = run_cli("demo", "--out", tmp_path, "--no-training")
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    scenario_lines = [line for line in lines if ": " in line and "->" in line and "baseline" not in line]
    assert len(scenario_lines) == len(SHIPPED) + len(PIPELINE_SHIPPED)
    for mode in ("I", "II"):
        summary = json.loads((tmp_path / f"mode_{mode}_baseline" / "summary.json").read_text())
        assert summary["path_completed"] is True
    for name in SHIPPED:
        assert (tmp_path / name / "trajectory.png").is_file()
        assert (tmp_path / name / "timeseries.csv").is_file()


def test_pipeline_scenario_tows_the_buffer_behind_the_ship():
    res = deepsea_gym.simulate(SCENARIOS / "pipe_tow_in_current.toml")
    assert [c for c in PIPELINE_COLUMNS if c not in res.columns] == []
    for c in res.columns:
        assert np.all(np.isfinite(res[c])), c
    assert res["buffer_y_m"][0] > 1.0  # the current (towards +y) displaces the static shape
    shape = res["pipe_shape_m"]
    assert shape.shape == (len(res["t_s"]), 82, 3)  # 80 lift-pipe elements and the buffer: 82 joint points
    assert np.allclose(shape[:, 0, 0], res["ship_x_m"], atol=1e-3)  # the top joint hangs from the ship
    assert np.allclose(shape[:, -2, 2], res["buffer_z_m"] + 1.5, atol=0.05)  # buffer top, 1.5 m above its centre
    towing = (res["t_s"] > 60) & (res["t_s"] < 150)
    assert np.all(res["buffer_x_m"][towing] < res["ship_x_m"][towing])  # the buffer trails the ship
    assert 0.5 < float(np.max(res["lift_deflection_deg"])) < 8.0
    assert np.max(np.abs(res["ship_z_m"])) == pytest.approx(1.0, abs=0.01)  # the heave of [waves]


@pytest.mark.slow
def test_pipeline_plot(tmp_path):
    proc = run_cli("simulate", str(SCENARIOS / "pipe_tow_in_current.toml"), "--out", str(tmp_path), "--plot")
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "pipeline.png").read_bytes().startswith(b"\x89PNG")


@pytest.mark.slow
def test_hose_scenario_follows_its_end_and_reports_the_end_force(tmp_path):
    res = deepsea_gym.simulate(SCENARIOS / "pipe_hose_lazy_wave.toml")
    for c in ["hose_top_tension_n", "hose_force_long_n", "hose_force_lat_n", "hose_force_vert_n"]:
        assert np.all(np.isfinite(res[c])), c
    assert np.all(res["hose_force_vert_n"] > 5e3)  # the tether below the modules pulls its end up
    assert np.max(np.abs(res["hose_force_lat_n"])) < 1e3  # motion and loads are in the x-z plane
    assert res["pipe_shape_m"].shape[1] == 80 + 1 + 40 + 1
    assert res["pipe_shape_m"][-1, -1, 0] == pytest.approx(116.0, abs=0.05)  # the end followed its track
    proc = run_cli("simulate", str(SCENARIOS / "pipe_hose_lazy_wave.toml"), "--out", str(tmp_path), "--plot")
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "pipeline.png").is_file()
