"""``deepsea sweep`` in this process: the table, its columns and exact values, resuming a
sweep that was killed mid-way with no row lost or duplicated, a torn last line, and the refusals. The Ray
engine's tests are in test_ray.py, on its one local Ray."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from deepsea_gym import ConfigError, sweep

from conftest import CONFIGS, run_cli

# Short paths (a 30-40 m lane, a turn, a 20-30 m cross lane: about 200 s simulated, a fraction of a
# second each) over two sediments and two currents.
SMALL = """\
[sweep]
name = "small"
seeds = {seeds}
episodes_per_task = 3

[settings]
"path.source" = "random"
"path.lanes" = 1
"path.lane_length_m" = [30.0, 40.0]
"path.cross_lane_length_m" = [20.0, 30.0]
"path.turn_radius_m" = 10.0

[[axes]]
key = "sediment.phi_deg"
values = [4.0, 5.6]

[[axes]]
name = "current"
  [[axes.levels]]
  name = "still"
  [[axes.levels]]
  name = "across"
  "current.surface_speed_m_s" = 0.2
  "current.bottom_speed_m_s" = 0.05
  "current.direction_deg" = 90.0

[figure]
x = "time_s"
y = ["lift_deflection_max_deg", "hose_max_tension_n"]
color = "current"
"""


def write_sweep(folder: Path, seeds: int = 2) -> Path:
    """A sweep of 4 x ``seeds`` short episodes, with the repository's configs/ beside it."""
    folder.mkdir(parents=True, exist_ok=True)
    file = folder / "small.toml"
    file.write_text(SMALL.format(seeds=seeds))
    return file


def kill_after_rows(engine: list[str], file: Path, out: Path, rows: int = 3) -> None:
    """``deepsea sweep FILE --out OUT ENGINE...`` in its own session, killed (SIGKILL: no handler runs, as
    when a machine dies) with its whole session (a local Ray it started, too) once ``rows`` rows are in."""
    command = [sys.executable, "-m", "deepsea_gym.cli", "sweep", str(file), "--out", str(out), *engine, "--config-dir",
               str(CONFIGS), "--quiet"]
    proc = subprocess.Popen(command, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    table = out / sweep.RESULTS
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and proc.poll() is None:
        if table.exists() and table.read_text().count("\n") >= rows + 1:  # and the header
            break
        time.sleep(0.05)
    assert proc.poll() is None, "the sweep ended before it could be killed"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()


def run_in_process(file: Path, out: Path, **kw) -> sweep.SweepOutcome:
    return sweep.run(file, out, use_ray=False, config_dir=CONFIGS, quiet=True, log=lambda _: None, **kw)


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> list[dict[str, str]]:
    """The 8-episode sweep run once in this process, uninterrupted, on two threads."""
    folder = tmp_path_factory.mktemp("reference")
    outcome = run_in_process(write_sweep(folder), folder / "out", threads=2)
    assert (outcome.ran, outcome.already_done, outcome.failed) == (8, 0, 0)
    return sweep.read_results(folder / "out")


@pytest.mark.slow
def test_the_table_has_a_row_per_episode_with_levels_values_and_summary(reference, tmp_path):
    assert [int(r["episode_id"]) for r in reference] == list(range(8))
    first = reference[0]
    assert (first["sediment.phi_deg"], first["current"], first["seed"]) == ("4.0", "still", "0")
    # A level that sets nothing still shows the value in force.
    assert first["current.surface_speed_m_s"] == "0.0"
    assert reference[2]["current.surface_speed_m_s"] == "0.2"
    assert all(r["status"] == "completed" and r["path_completed"] == "true" for r in reference)
    assert all(150.0 < float(r["time_s"]) < 1000.0 for r in reference), [r["time_s"] for r in reference]
    # The time is the steps' to the microsecond, not their product's last bit (754.4000000000001).
    assert all(len(r["time_s"].partition(".")[2]) <= 6 for r in reference), [r["time_s"] for r in reference]
    # A range's column holds the value the episode drew from it: a lane, a 90° corner of radius r (2r of
    # straight replaced by a quarter circle) and a cross lane make the path's length.
    import math

    for r in reference:
        lane, cross, radius = (float(r[k]) for k in ("path.lane_length_m", "path.cross_lane_length_m",
                                                     "path.turn_radius_m"))
        assert 30.0 <= lane < 40.0 and 20.0 <= cross < 30.0 and radius == 10.0, r
        assert float(r["path_length_m"]) == pytest.approx(lane + cross - 2 * radius + math.pi * radius / 2, abs=1e-9)
    # Seeds draw the same path in every cell (common random numbers): same length, different runs.
    assert reference[0]["path_length_m"] == reference[2]["path_length_m"] == reference[4]["path_length_m"]
    assert reference[0]["lift_deflection_max_deg"] != reference[2]["lift_deflection_max_deg"]
    # The floats are the core's exact bits (repr round-trips).
    from deepsea_gym import _core

    p = sweep.plan(write_sweep(tmp_path), CONFIGS)
    rows = []
    _core.run_sweep_episodes([json.dumps(p.episodes[1])], threads=1, on_row=lambda t: rows.append(json.loads(t)))
    assert float(reference[1]["hose_force_vert_mean_n"]) == rows[0]["hose_force_vert_mean_n"]


@pytest.mark.slow
def test_one_thread_gives_the_rows_of_two(reference, tmp_path):
    run_in_process(write_sweep(tmp_path), tmp_path / "out", threads=1)
    assert sweep.read_results(tmp_path / "out") == reference
    assert (tmp_path / "out" / sweep.FIGURE).stat().st_size > 10_000


@pytest.mark.slow
def test_a_killed_sweep_resumes_with_no_row_lost_or_duplicated(reference, tmp_path):
    file = write_sweep(tmp_path)
    out = tmp_path / "out"
    kill_after_rows(["--no-ray", "--threads", "1"], file, out)
    done_before = len(sweep.read_results(out))
    assert 3 <= done_before < 8
    again = run_cli("sweep", file, "--out", out, "--no-ray", "--config-dir", CONFIGS)
    assert again.returncode == 0, again.stderr
    assert (
        f"{done_before} of 8 episodes already" in again.stdout and f"sweep: {8 - done_before} episodes" in again.stdout
    )
    assert sweep.read_results(out) == reference
    # A finished sweep run again runs nothing.
    outcome = run_in_process(file, out)
    assert (outcome.ran, outcome.already_done) == (0, 8)


@pytest.mark.slow
def test_a_torn_last_line_is_cut_and_its_episode_run_again(reference, tmp_path):
    file = write_sweep(tmp_path)
    out = tmp_path / "out"
    run_in_process(file, out, limit=3)
    table = out / sweep.RESULTS
    text = table.read_text()
    lines = text.splitlines(keepends=True)
    # The last row half written, as a kill during the write leaves it.
    table.write_text("".join(lines[:-1]) + lines[-1][: len(lines[-1]) // 2])
    outcome = run_in_process(file, out)
    assert (outcome.already_done, outcome.ran) == (2, 6)
    assert sweep.read_results(out) == reference


def test_a_different_sweep_is_refused_in_a_folder_that_holds_one(tmp_path):
    file = write_sweep(tmp_path)
    out = tmp_path / "out"
    run_in_process(file, out, limit=1)
    before = (out / sweep.RESULTS).read_bytes()
    other = write_sweep(tmp_path / "other", seeds=3)
    with pytest.raises(ConfigError, match="holds the results of a different sweep"):
        run_in_process(other, out)
    assert (out / sweep.RESULTS).read_bytes() == before


@pytest.mark.slow
def test_bad_sweeps_and_arguments_get_one_clear_line(tmp_path):
    file = write_sweep(tmp_path)
    bad = tmp_path / "bad.toml"
    bad.write_text(file.read_text().replace('"sediment.phi_deg"', '"sediment.phi"'))
    proc = run_cli("sweep", bad, "--out", tmp_path / "o", "--no-ray", "--config-dir", CONFIGS)
    assert proc.returncode == 2 and "sediment.phi" in proc.stderr and "no such key" in proc.stderr, proc.stderr
    assert not (tmp_path / "o").exists()
    proc = run_cli("sweep", file, "--out", tmp_path / "o", "--no-ray", "--threads", "0", "--config-dir", CONFIGS)
    # The pool's own rule, from the core.
    assert proc.returncode == 2 and "threads = 0: must be an integer from 1 to 1024" in proc.stderr, proc.stderr
    figure = tmp_path / "figure.toml"
    figure.write_text(file.read_text().replace('x = "time_s"', 'x = "time"'))
    with pytest.raises(ConfigError, match="figure.x = 'time'"):
        sweep.plan(figure, CONFIGS)
    # Every problem of the file at once: the header's unknown key and wrong type, a table that is not one, an
    # unknown table.
    many = tmp_path / "many.toml"
    header = 'name = "small"\ncolour = 1\nepisodes_per_task = "3"'
    many.write_text("settngs = 1\n" + file.read_text().replace("episodes_per_task = 3\n", "")
                    .replace('name = "small"', header))
    with pytest.raises(ConfigError) as e:
        sweep.plan(many, CONFIGS)
    message = str(e.value)
    for part in ("3 problems", "sweep.colour: unknown field", "sweep.episodes_per_task: invalid type", "settngs"):
        assert part in message, message


@pytest.mark.slow
def test_ctrl_c_stops_a_sweep_on_two_threads_and_it_resumes(reference, tmp_path):
    file = write_sweep(tmp_path)
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "deepsea_gym.cli", "sweep", str(file), "--out", str(out), "--no-ray",
                             "--threads", "2", "--config-dir", str(CONFIGS), "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            # A shell's background job inherits SIGINT ignored, and Python then leaves it
                            # ignored: the child gets the default, as a terminal's foreground command has.
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    table = out / sweep.RESULTS
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and proc.poll() is None:
        if table.exists() and table.read_text().count("\n") >= 2:
            break
        time.sleep(0.02)
    assert proc.poll() is None, "the sweep ended before it could be stopped"
    proc.send_signal(signal.SIGINT)
    # Python runs its handler on the main thread, which waits on the pool: it must look at signals itself.
    _, stderr = proc.communicate(timeout=30)
    assert proc.returncode == 130 and "run the same command to resume" in stderr, stderr
    assert 1 <= len(sweep.read_results(out)) < 8
    run_in_process(file, out)
    assert sweep.read_results(out) == reference


@pytest.mark.slow
def test_a_trained_controller_runs_its_episodes_through_the_env_with_evaluates_figures(tmp_path):
    pytest.importorskip("deepsea_training", reason="trained controllers come with the training package")
    from deepsea_training.evaluate import Controller, run

    file = tmp_path / "policy.toml"
    file.write_text('[sweep]\nname = "policy"\nseeds = [0]\ncontrollers = ["pretrained", "baseline"]\n'
                    '[settings]\n"path.source" = "mode_I"\n')
    outcome = run_in_process(file, tmp_path / "out")
    assert (outcome.ran, outcome.failed) == (2, 0)
    rows = sweep.read_results(tmp_path / "out")
    assert [r["controller"] for r in rows] == ["pretrained", "baseline"]
    # The same policy on the same path through the single Gymnasium env (deepsea evaluate's route).
    reference, _ = run(Controller("pretrained"), "mode_I", config_dir=CONFIGS)
    for key in ("status", "cross_track_rms_m", "lift_deflection_max_deg", "hose_force_long_min_n"):
        assert rows[0][key] == sweep._cell(reference[key]), key
    # The table's time is the run's to the microsecond.
    assert rows[0]["time_s"] == sweep._cell(round(reference["time_s"], 6))
    assert rows[0]["time_s"] != rows[1]["time_s"], "the policy drives otherwise than the baseline"
    bad = tmp_path / "bad.toml"
    bad.write_text(file.read_text().replace('"pretrained"', '"no/such/model.zip"'))
    with pytest.raises(ConfigError, match="no/such/model.zip"):
        run_in_process(bad, tmp_path / "bad_out")
    assert not (tmp_path / "bad_out" / sweep.RESULTS).exists()


def test_the_sweep_engine_is_ray_when_installed_and_this_process_otherwise(monkeypatch, capsys):
    import argparse

    from deepsea_gym import ConfigError
    from deepsea_gym.cli import CliError, sweep_engine_is_ray

    def args(**given):
        return argparse.Namespace(**{"no_ray": False, "threads": None, "ray_address": None, "num_cpus": None, **given})

    assert sweep_engine_is_ray(args(no_ray=True)) is False and sweep_engine_is_ray(args(threads=2)) is False
    with pytest.raises(ConfigError, match="--num-cpus with --threads"):
        sweep_engine_is_ray(args(threads=2, num_cpus=2))
    monkeypatch.setitem(sys.modules, "ray", None)  # as on a plain install: `import ray` raises ImportError
    capsys.readouterr()
    assert sweep_engine_is_ray(args()) is False
    assert "Ray is not installed, so the episodes run in this process" in capsys.readouterr().err
    with pytest.raises(CliError, match="runs on Ray, which is not installed"):
        sweep_engine_is_ray(args(num_cpus=2))
