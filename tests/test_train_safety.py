"""Training loses nothing: --out into a run refuses without --resume or --overwrite, a
SIGINT or SIGTERM saves a state --resume continues, a run killed outright resumes from its newest whole
checkpoint, and files are written whole."""

from __future__ import annotations

import json
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from conftest import run_cli

pytest.importorskip("deepsea_training")
ROOT = Path(__file__).resolve().parents[1]
DEMO = ROOT / "configs" / "train" / "demo.toml"


@pytest.fixture
def config(tmp_path):
    path = tmp_path / "quick.toml"
    # Checkpoints every 256 steps, evaluations rare: the runs here are seconds long.
    path.write_text(DEMO.read_text().replace("every_steps = 25000", "every_steps = 256")
                    .replace("every_steps = 10000", "every_steps = 100000"))
    return path


def train_cli(config, out, *extra):
    return run_cli("train", "--config", config, "--out", out, "--no-progress-bar", *extra)


@pytest.mark.slow
def test_a_run_is_not_written_over(config, tmp_path):
    run = tmp_path / "run"
    assert train_cli(config, run, "--timesteps", "256").returncode == 0
    model_bytes = (run / "model.zip").read_bytes()
    proc = train_cli(config, run, "--timesteps", "256")
    assert proc.returncode == 2
    assert "holds a run" in proc.stderr and "--resume" in proc.stderr and "--overwrite" in proc.stderr
    assert (run / "model.zip").read_bytes() == model_bytes
    assert json.loads((run / "meta.json").read_text())["finished"] is True
    proc = train_cli(config, run, "--timesteps", "256", "--resume", "--overwrite")
    assert proc.returncode == 2 and "give one" in proc.stderr
    (run / "notes.txt").write_text("mine")
    proc = train_cli(config, run, "--timesteps", "256", "--overwrite")
    assert proc.returncode == 0, proc.stderr
    assert (run / "notes.txt").read_text() == "mine", "--overwrite removes the run's files only"
    assert json.loads((run / "meta.json").read_text())["resumed"] is False


def _start_training(config, out, timesteps):
    return subprocess.Popen(
        [
            sys.executable,
            "-m",
            "deepsea_gym.cli",
            "train",
            "--config",
            str(config),
            "--out",
            str(out),
            "--no-progress-bar",
            "--timesteps",
            str(timesteps),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _wait_for_checkpoint(run: Path, proc, timeout_s=240.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if list((run / "checkpoints").glob("ppo_*_steps.zip")) and proc.poll() is None:
            return
        if proc.poll() is not None:
            pytest.fail(f"training ended before it could be stopped: {proc.stderr.read()}")
        time.sleep(0.2)
    pytest.fail("no checkpoint in time")


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_saves_a_state_that_resume_finishes(config, tmp_path, sig):
    run = tmp_path / "run"
    proc = _start_training(config, run, 200_000)
    _wait_for_checkpoint(run, proc)
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 128 + sig, err
    assert "resumable state" in err and "--resume continues it" in out
    meta = json.loads((run / "meta.json").read_text())
    assert meta["finished"] is False and meta["interrupted"] == signal.Signals(sig).name
    assert 0 < meta["timesteps"] < 200_000 and meta["model_timesteps"] == meta["timesteps"]
    assert (run / "model.zip").is_file() and (run / "vecnormalize.pkl").is_file()
    assert not [p for p in run.iterdir() if p.name.startswith(".") and p.name != ".deepsea.lock"], "no temporary files"
    # Resumed, the run goes on to the 200,000 steps it was started for: shortened here by editing its
    # target, as a user would not, to keep the test short.
    meta["target_timesteps"] = meta["timesteps"] + 256
    (run / "meta.json").write_text(json.dumps(meta))
    proc = train_cli(config, run, "--resume")
    assert proc.returncode == 0, proc.stderr
    after = json.loads((run / "meta.json").read_text())
    assert after["finished"] is True and after["resumed"] is True
    assert after["timesteps"] >= meta["target_timesteps"] and after["timesteps"] < meta["target_timesteps"] + 8 * 64
    # The wall time is the whole run's: the part before the stop and the part after.
    assert after["wall_s_parts"][0] == meta["wall_s"] and len(after["wall_s_parts"]) == 2
    assert after["wall_s"] == sum(after["wall_s_parts"])


@pytest.mark.slow
def test_a_killed_run_resumes_from_its_newest_whole_checkpoint(config, tmp_path):
    run = tmp_path / "run"
    proc = _start_training(config, run, 200_000)
    _wait_for_checkpoint(run, proc)
    time.sleep(1.0)
    proc.kill()
    proc.communicate(timeout=60)
    assert not (run / "model.zip").exists()
    checkpoints = sorted(run.glob("checkpoints/ppo_*_steps.zip"), key=lambda p: int(p.stem.split("_")[1]))
    newest = int(checkpoints[-1].stem.split("_")[1])
    # A checkpoint cut short as a kill during its write would leave it: skipped, with a line.
    cut = run / "checkpoints" / f"ppo_{newest + 256}_steps.zip"
    cut.write_bytes(checkpoints[-1].read_bytes()[:100])
    (run / "checkpoints" / f"ppo_vecnormalize_{newest + 256}_steps.pkl").write_bytes(b"x")
    meta = json.loads((run / "meta.json").read_text())
    meta["target_timesteps"] = newest + 256
    (run / "meta.json").write_text(json.dumps(meta))
    proc = train_cli(config, run, "--resume")
    assert proc.returncode == 0, proc.stderr
    assert "not a whole model file" in proc.stderr
    after = json.loads((run / "meta.json").read_text())
    assert after["finished"] is True and newest < after["timesteps"] <= newest + 256 + 8 * 64


@pytest.mark.slow
def test_a_checkpoint_cut_at_any_length_is_skipped_and_resume_finishes(config, tmp_path):
    import zipfile

    from deepsea_training.train import whole_model

    run = tmp_path / "run"
    assert train_cli(config, run, "--timesteps", "512").returncode == 0
    whole = (run / "checkpoints" / "ppo_512_steps.zip").read_bytes()
    assert whole_model(run / "checkpoints" / "ppo_512_steps.zip")
    # Every 256th prefix of a real checkpoint, as a kill during its write leaves it: none counts as a model.
    # The old rule (the archive opens and its checksums hold) took some, because a prefix that ends after an
    # inner torch archive opens as that archive.
    cut = tmp_path / "cut.zip"
    fooled_old_rule = []
    for length in range(0, len(whole), 256):
        cut.write_bytes(whole[:length])
        assert not whole_model(cut), length
        try:
            with zipfile.ZipFile(cut) as z:
                if z.testzip() is None:
                    fooled_old_rule.append(length)
        except zipfile.BadZipFile:
            pass
    assert fooled_old_rule, "the cut lengths include some the old rule took for whole files"
    # Resumed with the newest checkpoint cut (at a length the old rule took, the shortest and the longest):
    # each skips it, naming it, and finishes from the one before.
    def resumed_past_the_cut(name: str, cut: str, data: bytes, skipped: str) -> None:
        """A copy of the run killed before its model was saved, with `cut` (under the run) replaced by
        `data`: --resume skips that checkpoint, naming it, and finishes from the one before."""
        trial = tmp_path / name
        shutil.copytree(run, trial)
        (trial / "model.zip").unlink()
        (trial / cut).write_bytes(data)
        meta = json.loads((trial / "meta.json").read_text())
        meta.update(finished=False, target_timesteps=768)
        (trial / "meta.json").write_text(json.dumps(meta))
        proc = train_cli(config, trial, "--resume")
        assert proc.returncode == 0, proc.stderr
        assert skipped in proc.stderr
        after = json.loads((trial / "meta.json").read_text())
        assert after["finished"] is True and 256 < after["timesteps"] <= 768 + 8 * 64

    for length in (fooled_old_rule[0], 100, len(whole) - 1):
        resumed_past_the_cut(f"run_{length}", "checkpoints/ppo_512_steps.zip", whole[:length],
                             "ppo_512_steps.zip is not a whole model file")
    # A whole checkpoint whose statistics were cut short (they do not unpickle): refused as a controller,
    # naming the file, and skipped by --resume, naming it.
    statistics = run / "checkpoints" / "ppo_vecnormalize_512_steps.pkl"
    controller = tmp_path / "cut_statistics"
    controller.mkdir()
    shutil.copy(run / "checkpoints" / "ppo_512_steps.zip", controller)
    (controller / "ppo_vecnormalize_512_steps.pkl").write_bytes(statistics.read_bytes()[:200])
    proc = run_cli("evaluate", "--mode", "I", "--controller", controller / "ppo_512_steps.zip",
                   "--out", tmp_path / "eval", "--no-plot")
    assert proc.returncode == 2
    assert "ppo_vecnormalize_512_steps.pkl (the model's statistics) does not load" in proc.stderr
    resumed_past_the_cut("run_statistics", "checkpoints/ppo_vecnormalize_512_steps.pkl", statistics.read_bytes()[:200],
                         "ppo_vecnormalize_512_steps.pkl (the statistics of ppo_512_steps.zip) does not load")


@pytest.mark.slow
def test_two_writers_are_refused_and_a_dead_one_s_lock_is_taken_over(config, tmp_path):
    run = tmp_path / "run"
    first = _start_training(config, run, 200_000)
    _wait_for_checkpoint(run, first)
    proc = train_cli(config, run, "--resume")
    assert proc.returncode == 2
    assert "another run writes there (deepsea train, pid" in proc.stderr and str(first.pid) in proc.stderr
    for command in (["evaluate", "--mode", "I", "--out", run], ["sweep", "none.toml", "--out", run]):
        proc = run_cli(*command)
        assert proc.returncode == 2 and "another run writes there" in proc.stderr, proc.stderr
    first.kill()
    first.communicate(timeout=60)
    meta = json.loads((run / "meta.json").read_text())
    meta["target_timesteps"] = 512
    (run / "meta.json").write_text(json.dumps(meta))
    proc = train_cli(config, run, "--resume")
    assert proc.returncode == 0, proc.stderr
    assert f"took over the lock of a run that ended without releasing it (deepsea train, pid {first.pid}" in proc.stderr
    assert (run / ".deepsea.lock").read_text() == "", "released at the end"


def test_a_run_folder_that_cannot_be_written_is_refused_before_training(config, tmp_path):
    (tmp_path / "file").write_text("")
    proc = train_cli(config, tmp_path / "file" / "run", "--timesteps", "256")
    assert proc.returncode == 2 and "--out" in proc.stderr and "file" in proc.stderr, proc.stderr


@pytest.mark.slow
def test_a_model_that_cannot_be_saved_names_the_newest_whole_checkpoint(config, tmp_path, monkeypatch):
    from deepsea_training import config as train_config
    from deepsea_training import train

    def full_disk(*args, **kwargs):
        raise OSError(28, "No space left on device")

    run = tmp_path / "run"
    cfg = train_config.load(config, timesteps=512)
    monkeypatch.setattr(train, "save_set", full_disk)
    with pytest.raises(OSError, match="stopped at 256 steps: cannot write a checkpoint .No space left on device.; "
                                      "cannot save the model into .*: No space left on device; no whole checkpoint "
                                      "is left"):
        train.train(cfg, run, progress_bar=False)
    assert not (run / "model.zip").exists()
    # A set written partly leaves none of it: the statistics are not replaced when the model fails.
    monkeypatch.undo()
    assert train_cli(config, run, "--timesteps", "512", "--overwrite").returncode == 0
    statistics = (run / "vecnormalize.pkl").read_bytes()

    class Broken:
        def save(self, path):
            raise OSError(28, "No space left on device")

    class Statistics:
        def save(self, path):
            Path(path).write_bytes(b"new statistics")

    with pytest.raises(OSError, match=r"the newest whole checkpoint, at 512 steps, is in .*checkpoints"):
        train._save_model(Broken(), Statistics(), run)
    assert (run / "vecnormalize.pkl").read_bytes() == statistics
    assert not [p for p in run.iterdir() if p.name.startswith(".vecnormalize")], "temporary files removed"


def test_outputs_are_written_whole(tmp_path):
    from deepsea_gym.outputs import replacing

    target = tmp_path / "summary.json"
    target.write_text("old")
    with pytest.raises(RuntimeError):
        with replacing(target) as tmp:
            tmp.write_text("half")
            raise RuntimeError("killed")
    assert target.read_text() == "old" and list(tmp_path.iterdir()) == [target]


@pytest.fixture(scope="module")
def _evaluated_source(tmp_path_factory):
    """A run of 1,024 steps with evaluations and checkpoints every 512, its episodes cut to 30 steps so that
    they are cheap; trained once for the tests that each take a copy."""
    tmp = tmp_path_factory.mktemp("evaluated")
    config = tmp / "evals.toml"
    config.write_text(DEMO.read_text().replace("every_steps = 25000", "every_steps = 512")
                      .replace("every_steps = 10000", "every_steps = 512")
                      .replace("control_dt_s = 1.0", "control_dt_s = 1.0\nmax_episode_steps = 30"))
    run = tmp / "run"
    assert train_cli(config, run, "--timesteps", "1024").returncode == 0
    return config, run


@pytest.fixture
def evaluated_run(_evaluated_source, tmp_path):
    import shutil

    config, source = _evaluated_source
    run = tmp_path / "run"
    shutil.copytree(source, run)
    return config, run


@pytest.mark.slow
def test_a_resumed_run_keeps_its_evaluations_and_their_grid(evaluated_run):
    config, run = evaluated_run
    before = dict(np.load(run / "eval" / "evaluations.npz"))
    assert list(before["timesteps"]) == [512, 1024]
    best_before = (run / "best" / "best_model.zip").read_bytes()
    proc = train_cli(config, run, "--timesteps", "1024", "--resume")
    assert proc.returncode == 0, proc.stderr
    after = dict(np.load(run / "eval" / "evaluations.npz"))
    assert list(after["timesteps"]) == [512, 1024, 1536, 2048], "on the whole run's grid, the first two kept"
    assert np.array_equal(after["results"][:2], before["results"]) and np.array_equal(
        after["ep_lengths"][:2], before["ep_lengths"]
    )
    means = after["results"].mean(axis=1)
    if means[2:].max() <= means[:2].max():
        assert (run / "best" / "best_model.zip").read_bytes() == best_before, "the best model replaced by a worse one"
    assert sorted(int(p.stem.split("_")[1]) for p in run.glob("checkpoints/ppo_*_steps.zip")) == [512, 1024, 1536, 2048]


@pytest.mark.slow
def test_checkpoints_evaluated_afterwards_equal_the_run_s_own_evaluations(evaluated_run):
    config, run = evaluated_run
    recorded = dict(np.load(run / "eval" / "evaluations.npz"))
    # Lost, as a resume of an older version lost them: the file with its second evaluation only.
    np.savez(run / "eval" / "evaluations.npz", **{k: v[1:] for k, v in recorded.items()})
    proc = train_cli(config, run, "--evaluate-checkpoints")
    assert proc.returncode == 0, proc.stderr
    assert "evaluated 1 checkpoints" in proc.stdout
    restored = dict(np.load(run / "eval" / "evaluations.npz"))
    assert set(restored) == set(recorded)
    for key in recorded:
        assert np.array_equal(restored[key], recorded[key]), key
    assert (run / "learning_curve.csv").read_text().splitlines()[0].endswith("eval_success_rate")
