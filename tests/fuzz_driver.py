"""Property-based fuzzing of the env API and the scenario files, run by tests/test_fuzz.py
in a subprocess per group, so that a crash in native code (an abort, a segfault) is seen as the process
dying rather than taking pytest down.

Usage: python fuzz_driver.py GROUP EXAMPLES SEED. Prints one JSON line: the outcome counts of the group's
generated cases. Every case asserts what the README promises: it works, or it raises the documented
exception (ConfigError, a ValueError, for bad input; RuntimeError for a call out of order; SimulationError
for a run that fails) and the message names the argument or key at fault. Any other exception, or a
message that names nothing, fails the group (exit 1) with the case printed."""

from __future__ import annotations

import json
import sys
import tempfile
from collections import Counter
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st

import deepsea_gym
from deepsea_gym import ConfigError, SimulationError

OUTCOMES: Counter = Counter()


def expect_named(error: BaseException, names: list[str]) -> None:
    """The error's message names one of ``names`` (the arguments or keys the case changed)."""
    message = str(error)
    assert "\n" not in message.strip(), f"more than one line: {message!r}"
    assert any(n in message for n in names), f"names none of {names}: {message!r}"


def outcome(kind: str) -> None:
    OUTCOMES[kind] += 1


# -- env keyword arguments -------------------------------------------------------------------------------

NUMBERS = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10, 10**6),
                    st.sampled_from([0.1, 0.2, 1.0, 2.0, 0.05, 0.3]), st.text(max_size=3), st.none(),
                    st.builds(np.float32, st.floats(-10, 10, width=32)), st.booleans())
OVERRIDE_KEYS = ["miner.mass_air_kg", "solver.dt_s", "water.depth_m", "limits.time_cap_s", "bogus.key",
                 "miner", "controller.update_interval_s", "lift_pipe.length_m", ""]
ENV_KWARGS = st.fixed_dictionaries(
    {},
    optional={
        "path": st.one_of(
            st.sampled_from(
                [
                    "mode_I",
                    "mode_II",
                    "random",
                    "nope",
                    "",
                    "random:3",
                    "random:-1",
                    "random:x",
                    "../paths/mode_I",
                    "random_short_lanes",
                    "paper",
                ]
            ),
            st.text(max_size=8),
        ),
        "control_dt_s": NUMBERS,
        "max_episode_steps": st.one_of(st.integers(-5, 2**70), st.floats(allow_nan=True), st.none()),
        "action_mode": st.one_of(
            st.sampled_from(["direct", "residual", "Residual", "steer", "yaw_rate", "heading"]), st.text(max_size=5)
        ),
        "randomize": st.one_of(
            st.booleans(),
            st.dictionaries(
                st.sampled_from(["sediment", "current", "bogus"]),
                st.one_of(st.floats(), st.lists(st.floats(), max_size=3)),
                max_size=2,
            ),
        ),
        "reward": st.one_of(
            st.none(), st.dictionaries(st.sampled_from(["progress", "bogus", "cross_track"]), NUMBERS, max_size=2)
        ),
        "overrides": st.one_of(st.none(), st.dictionaries(st.sampled_from(OVERRIDE_KEYS), NUMBERS, max_size=2)),
        "hose_band": st.one_of(
            st.none(),
            st.dictionaries(st.sampled_from(["vert_n", "long_n", "x"]), st.lists(NUMBERS, max_size=3), max_size=1),
        ),
        "task": st.one_of(
            st.none(),
            st.dictionaries(st.sampled_from(["turn_observation", "penalty_cap", "bogus"]), NUMBERS, max_size=2),
        ),
    },
)


def group_env_kwargs(examples: int, at_seed: int) -> None:
    from deepsea_gym.env import DeepSeaMiningEnv

    @seed(at_seed)
    @settings(max_examples=examples, deadline=None, database=None, suppress_health_check=list(HealthCheck))
    @given(ENV_KWARGS)
    def case(kwargs):
        OUTCOMES["cases"] += 1
        names = list(kwargs) + [k for v in kwargs.values() if isinstance(v, dict) for k in v]
        try:
            env = DeepSeaMiningEnv(**kwargs)
        except ConfigError as e:
            expect_named(e, names + ["<env kwargs>", ".toml"])
            outcome("env kwargs: ConfigError naming the argument")
            return
        except SimulationError as e:
            expect_named(e, ["static", "shape", "blew up", "pipe", "miner"])
            outcome("env kwargs: SimulationError (the system cannot start)")
            return
        try:
            env.reset(seed=0)
            env.step(np.zeros(4, np.float32))
            outcome("env kwargs: made, reset and stepped")
        except SimulationError as e:
            expect_named(e, ["static", "shape", "blew up", "pipe", "miner"])
            outcome("env kwargs: made; SimulationError on reset or step")

    case()


# -- actions -------------------------------------------------------------------------------------------

DTYPES = [np.float16, np.float32, np.float64, np.int8, np.int64, np.uint8, np.bool_, np.complex64, "U3", object]
SHAPES = [(4,), (3,), (5,), (1, 4), (2, 4), (), (4, 1), (0,)]
VALUES = st.floats(allow_nan=True, allow_infinity=True, width=64)


@st.composite
def actions(draw):
    kind = draw(st.sampled_from(["array", "list", "scalar", "none", "string"]))
    if kind == "none":
        return None
    if kind == "string":
        return draw(st.text(max_size=4))
    if kind == "scalar":
        return draw(VALUES)
    shape = draw(st.sampled_from(SHAPES))
    values = draw(st.lists(VALUES, min_size=int(np.prod(shape)), max_size=int(np.prod(shape))))
    a = np.array(values, dtype=np.float64).reshape(shape)
    if kind == "list":
        return a.tolist()
    dtype = draw(st.sampled_from(DTYPES))
    with np.errstate(all="ignore"):
        return a.astype(dtype) if dtype not in ("U3", object) else a.astype(str).astype(dtype)


def _valid_action(a) -> bool:
    try:
        arr = np.asarray(a)
    except Exception:  # noqa: BLE001
        return False
    if arr.dtype.kind not in "fiub" or arr.shape not in ((4,), (1, 4)):
        return False
    # A float16 or float32 array holds what it holds; wider floats beyond float32's range are clipped to it.
    return bool(np.all(np.isfinite(arr.astype(np.float64))))


def group_actions(examples: int, at_seed: int) -> None:
    from deepsea_gym.env import DeepSeaMiningEnv

    env = DeepSeaMiningEnv(path="mode_I")
    env.reset(seed=0)

    @seed(at_seed)
    @settings(max_examples=examples, deadline=None, database=None, suppress_health_check=list(HealthCheck))
    @given(actions())
    def case(action):
        OUTCOMES["cases"] += 1
        valid = _valid_action(action)
        try:
            _, _, terminated, truncated, info = env.step(action)
        except (ConfigError, ValueError) as e:
            assert not valid, f"a valid action refused: {action!r}: {e}"
            expect_named(e, ["action"])
            outcome("actions: refused, naming the action")
            return
        assert valid, f"accepted an action the README refuses: {action!r}"
        outcome("actions: stepped")
        if terminated or truncated:
            env.reset(seed=1)

    case()


# -- call order ----------------------------------------------------------------------------------------

OPS = st.lists(st.sampled_from(["reset", "reset_seed", "reset_bad_seed", "step", "close", "render", "summary"]),
               min_size=1, max_size=8)


def group_call_order(examples: int, at_seed: int) -> None:
    from deepsea_gym.env import DeepSeaMiningEnv

    @seed(at_seed)
    @settings(max_examples=examples, deadline=None, database=None, suppress_health_check=list(HealthCheck))
    @given(OPS, st.sampled_from([None, "rgb_array"]))
    def case(ops, render_mode):
        OUTCOMES["cases"] += 1
        env = DeepSeaMiningEnv(render_mode=render_mode)
        ready = False
        for op in ops:
            try:
                if op == "reset":
                    env.reset()
                    ready = True
                elif op == "reset_seed":
                    env.reset(seed=7)
                    ready = True
                elif op == "reset_bad_seed":
                    env.reset(seed=-3)
                    raise AssertionError("a negative seed was accepted")
                elif op == "step":
                    _, _, te, tr, _ = env.step(np.zeros(4, np.float32))
                    assert ready, "stepped before a reset"
                    ready = not (te or tr)
                elif op == "close":
                    env.close()
                elif op == "render":
                    frame = env.render()
                    assert (frame is None) == (render_mode is None)
                elif op == "summary":
                    assert "status" in env.episode_summary()
                outcome(f"call order: {op} worked")
            except RuntimeError as e:
                assert op == "step" and not ready, f"{op}: {e}"
                expect_named(e, ["reset()"])
                outcome("call order: step before reset refused")
            except ConfigError as e:
                assert op == "reset_bad_seed", f"{op}: {e}"
                expect_named(e, ["seed"])
                outcome("call order: bad seed refused")

    case()


# -- the vector envs -----------------------------------------------------------------------------------

def group_vector(examples: int, at_seed: int) -> None:
    from deepsea_gym.vector import DeepSeaMiningVecEnv

    envs = {n: DeepSeaMiningVecEnv(n, seed=0) for n in (1, 2, 3)}
    for v in envs.values():
        v.reset()

    @seed(at_seed)
    @settings(max_examples=examples, deadline=None, database=None, suppress_health_check=list(HealthCheck))
    @given(st.sampled_from([1, 2, 3]), st.sampled_from([(1, 4), (2, 4), (3, 4), (4,), (2, 3), (3, 4, 1)]),
           st.sampled_from([np.float32, np.float64, np.int64, np.complex64]), VALUES)
    def case(n, shape, dtype, value):
        OUTCOMES["cases"] += 1
        venv = envs[n]
        with np.errstate(all="ignore"):
            a = np.full(shape, value).astype(dtype)
        # What the array holds decides (a NaN cast to int64 is a finite integer).
        valid = ((a.shape == (n, 4) or n == 1 and a.shape == (4,)) and a.dtype.kind in "fiu"
                 and bool(np.all(np.isfinite(a.astype(np.float64)))))
        try:
            venv.step(a)
        except (ConfigError, ValueError) as e:
            assert not valid, f"a valid batch refused: {shape} {dtype} {value}: {e}"
            expect_named(e, ["action"])
            outcome("vector: refused, naming the action")
            return
        assert valid, f"accepted a batch the README refuses: {a!r}"
        outcome("vector: stepped")

    case()


# -- misuse of the SB3 vector env: indices, seeds, shapes at step_async, calls after close -------------

INDICES = st.one_of(st.none(), st.integers(-5, 5), st.lists(st.integers(-5, 5), max_size=3), st.sampled_from(
    [2**70, -(2**70), 1.5, "0", [0, "x"], np.int64(1), np.int64(-1), (0, 1), range(2)]))
SEEDS = st.one_of(st.none(), st.integers(-3, 2**64 + 3), st.sampled_from(
    [2**70, -1, 1.5, "7", np.int64(3), np.uint64(2**63), True]))
MISUSE = st.lists(st.one_of(
    st.tuples(st.sampled_from(["get_attr", "set_attr", "env_method", "env_is_wrapped"]), INDICES),
    st.tuples(st.just("seed"), SEEDS),
    st.tuples(st.just("step_async"), st.sampled_from([(2, 4), (3, 4), (4,), (2, 3), (2, 4, 1), ()])),
    st.tuples(st.sampled_from(["step_wait", "reset", "close"]), st.none()),
), min_size=1, max_size=6)


def _index_ok(i, n: int) -> bool:
    return isinstance(i, (int, np.integer)) and not isinstance(i, bool) and -n <= int(i) < n


def group_vector_misuse(examples: int, at_seed: int) -> None:
    from deepsea_gym.vector import DeepSeaMiningVecEnv

    @seed(at_seed)
    @settings(max_examples=examples, deadline=None, database=None, suppress_health_check=list(HealthCheck))
    @given(MISUSE)
    def case(ops):
        OUTCOMES["cases"] += 1
        n = 2
        venv = DeepSeaMiningVecEnv(n, seed=0)
        venv.reset()
        closed, pending = False, False
        for op, arg in ops:
            try:
                if op in ("get_attr", "set_attr", "env_method", "env_is_wrapped"):
                    given_ = (range(n) if arg is None else [arg] if isinstance(arg, (int, np.integer))
                              else list(arg) if isinstance(arg, (list, tuple, range)) else [arg])
                    valid = not closed and all(_index_ok(i, n) for i in given_)
                    if op == "get_attr":
                        venv.get_attr("render_mode", indices=arg)
                    elif op == "set_attr":
                        venv.set_attr("note", 1, indices=arg)
                    elif op == "env_method":
                        venv.env_method("progress", indices=arg)
                    else:
                        venv.env_is_wrapped(object, indices=arg)
                elif op == "seed":
                    big = isinstance(arg, (int, np.integer)) and not isinstance(arg, bool) and not (
                        0 <= int(arg) and int(arg) + n - 1 < 2**63)
                    valid = not closed and (arg is None or (isinstance(arg, (int, np.integer))
                                                            and not isinstance(arg, bool) and not big))
                    venv.seed(arg)
                elif op == "step_async":
                    valid = not closed and arg == (n, 4)
                    venv.step_async(np.zeros(arg, np.float32))
                    pending = True
                elif op == "step_wait":
                    valid = not closed and pending
                    venv.step_wait()
                    pending = False
                elif op == "reset":
                    valid = not closed
                    venv.reset()
                    pending = False
                else:
                    valid = True
                    venv.close()
                    closed = True
            except (IndexError, ValueError, TypeError, RuntimeError) as e:
                assert not valid, f"{op}({arg!r}) refused though valid: {type(e).__name__}: {e}"
                expect_named(e, ["indices", "seed", "action", "closed", "step_async", "index", "integer"])
                outcome(f"vector misuse: {op} refused")
                continue
            assert valid, f"{op}({arg!r}) accepted (closed={closed}, pending={pending})"
            outcome(f"vector misuse: {op} worked")

    case()


# -- mutated scenario files ----------------------------------------------------------------------------

BASE_SCENARIO = """\
system = "paper"
components = ["miner"]
duration_s = 5.0
sample_interval_s = 0.5

[overrides]
"miner.mass_air_kg" = 52000.0

[[controls]]
t_s = 0.0
left_track_m_s = 0.5
right_track_m_s = 0.5

[[controls]]
t_s = 2.0
left_track_m_s = 0.3
right_track_m_s = 0.6
"""
# What a mutated number becomes. No long durations: a scenario of hours is valid, and runs for long.
REPLACEMENTS = ["0", "-1", "1e-9", "1e308", "nan", "inf", "-inf", '"x"', "true", "[]", "2.5", "30", "{}", ""]
KEYS = ["duration_s", "sample_interval_s", "t_s", "left_track_m_s", "right_track_m_s", '"miner.mass_air_kg"',
        "system", "components"]


@st.composite
def mutated(draw):
    lines = BASE_SCENARIO.splitlines()
    for _ in range(draw(st.integers(1, 3))):
        kind = draw(st.sampled_from(["value", "drop", "duplicate", "unknown", "truncate", "garbage", "rename"]))
        i = draw(st.integers(0, len(lines) - 1)) if lines else 0
        if kind == "value" and lines and "=" in lines[i]:
            key = lines[i].split("=")[0].strip()
            lines[i] = f"{key} = {draw(st.sampled_from(REPLACEMENTS))}"
        elif kind == "drop" and lines:
            del lines[i]
        elif kind == "duplicate" and lines:
            lines.insert(i, lines[i])
        elif kind == "unknown":
            lines.insert(i, f"{draw(st.sampled_from(['duraton_s', 'speed', 'x.y']))} = 1.0")
        elif kind == "truncate":
            text = "\n".join(lines)
            lines = text[: draw(st.integers(0, len(text)))].splitlines()
        elif kind == "garbage":
            lines.insert(i, draw(st.text(max_size=6)))
        elif kind == "rename" and lines and "=" in lines[i]:
            lines[i] = f"{draw(st.sampled_from(KEYS))} =" + lines[i].split("=", 1)[1]
    return "\n".join(lines) + "\n"


def group_scenarios(examples: int, at_seed: int) -> None:
    folder = Path(tempfile.mkdtemp(prefix="fuzz_scenarios_"))

    @seed(at_seed)
    @settings(max_examples=examples, deadline=None, database=None, suppress_health_check=list(HealthCheck))
    @given(mutated())
    def case(text):
        OUTCOMES["cases"] += 1
        path = folder / "case.toml"
        path.write_text(text, encoding="utf-8")
        # An override's problem is the system's, named by its key (which the scenario holds).
        keys = [line.split("=")[0].strip().strip('"') for line in text.splitlines() if "=" in line]
        try:
            deepsea_gym.simulate(path)
            outcome("scenarios: ran")
        except ConfigError as e:
            expect_named(e, [str(path), "case.toml"] + [k for k in keys if k])
            outcome("scenarios: ConfigError naming the file")
        except SimulationError as e:
            expect_named(e, [str(path), "case.toml", "miner"])
            outcome("scenarios: SimulationError (the run failed, reported)")

    case()


# -- training faults ---------------------------------------------------------------------------------------

FAULT_CONFIG = Path(__file__).resolve().parents[1] / "configs" / "train" / "demo.toml"


def _train(run: Path, config: Path, *extra: str, wait: bool = True):
    import subprocess

    command = [sys.executable, "-m", "deepsea_gym.cli", "train", "--config", str(config), "--out", str(run),
               "--no-progress-bar", *extra]
    if wait:
        return subprocess.run(command, capture_output=True, text=True, timeout=600)
    return subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _checkpoint_steps(run: Path) -> list[int]:
    return sorted(int(p.stem.split("_")[1]) for p in (run / "checkpoints").glob("ppo_*_steps.zip"))


def _wait_for_new_checkpoint(run: Path, proc, before: list[int], timeout_s: float = 300.0) -> None:
    import time

    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise AssertionError(f"training ended before its fault: {proc.communicate()[1][-2000:]}")
        if [k for k in _checkpoint_steps(run) if k not in before]:
            return
        time.sleep(0.2)
    raise AssertionError("no checkpoint in time")


@st.composite
def fault_plans(draw):
    """What happens to a run: stopped while training (a signal, or killed outright) once or twice, a second
    writer tried while it trains, then its newest files cut short or removed as a crash leaves them."""
    rounds = draw(st.lists(st.sampled_from(["SIGINT", "SIGTERM", "SIGKILL"]), min_size=1, max_size=2))
    second_writer = draw(st.booleans())
    damage = draw(st.lists(st.sampled_from(["cut_checkpoint", "cut_statistics", "remove_model", "cut_model"]),
                           max_size=3, unique=True))
    fraction = draw(st.floats(0.0, 0.999))
    return rounds, second_writer, damage, fraction


def group_training_faults(examples: int, at_seed: int) -> None:
    """``deepsea train`` in a subprocess under faults: whatever happened, ``--resume`` finishes the run with a
    model that loads, or refuses naming why (nothing whole left); a second writer is refused naming the
    first; no traceback reaches the user."""
    import shutil
    import signal

    folder = Path(tempfile.mkdtemp(prefix="fuzz_training_"))
    config = folder / "quick.toml"
    # Checkpoints every 256 steps, evaluations rare: a run reaches its first checkpoint in seconds.
    text = FAULT_CONFIG.read_text()
    assert "every_steps = 25000" in text and "every_steps = 10000" in text, f"{FAULT_CONFIG} changed its steps"
    config.write_text(text.replace("every_steps = 25000", "every_steps = 256")
                      .replace("every_steps = 10000", "every_steps = 100000"))
    running: list = []

    @seed(at_seed)
    @settings(max_examples=examples, deadline=None, database=None, suppress_health_check=list(HealthCheck))
    @given(fault_plans())
    def case(plan):
        rounds, second_writer, damage, fraction = plan
        OUTCOMES["cases"] += 1
        run = folder / "run"
        shutil.rmtree(run, ignore_errors=True)
        for i, stop in enumerate(rounds):
            before = _checkpoint_steps(run) if run.exists() else []
            proc = _train(run, config, *(["--resume"] if i else ["--timesteps", "200000"]), wait=False)
            running.append(proc)
            _wait_for_new_checkpoint(run, proc, before)
            if second_writer and i == 0:
                other = _train(run, config, "--resume")
                assert other.returncode == 2 and f"pid {proc.pid}" in other.stderr, other.stderr[-2000:]
                outcome("training: a second writer refused, naming the first")
            proc.send_signal(getattr(signal, stop))
            _, err = proc.communicate(timeout=300)
            assert "Traceback" not in err, err[-3000:]
            outcome(f"training: stopped by {stop}")
        steps = _checkpoint_steps(run)
        newest = run / "checkpoints" / f"ppo_{steps[-1]}_steps.zip"
        statistics = run / "checkpoints" / f"ppo_vecnormalize_{steps[-1]}_steps.pkl"
        for d in damage:
            target = {"cut_checkpoint": newest, "cut_statistics": statistics, "remove_model": None,
                      "cut_model": run / "model.zip"}[d]
            if d == "remove_model":
                (run / "model.zip").unlink(missing_ok=True)
            elif target.is_file():
                data = target.read_bytes()
                target.write_bytes(data[: int(len(data) * fraction)])
            outcome(f"training: {d}")
        meta = json.loads((run / "meta.json").read_text())
        # The run's planned 200,000 steps shortened, as a user would not, to keep the case short.
        meta.update(finished=False, target_timesteps=max(steps[-1], int(meta.get("timesteps") or 0)) + 256)
        (run / "meta.json").write_text(json.dumps(meta))
        proc = _train(run, config, "--resume")
        assert "Traceback" not in proc.stderr, proc.stderr[-3000:]
        if proc.returncode == 2:
            assert "--resume" in proc.stderr and "whole" in proc.stderr, proc.stderr[-2000:]
            outcome("training: resume refused, nothing whole left")
            return
        assert proc.returncode == 0, proc.stderr[-3000:]
        after = json.loads((run / "meta.json").read_text())
        assert after["finished"] is True, after
        from stable_baselines3 import PPO

        PPO.load(run / "model.zip", device="cpu")
        outcome("training: resumed to the end, the model loads")

    try:
        case()
    finally:
        # A case that failed mid-run leaves no training behind it, nor its folder.
        for proc in running:
            if proc.poll() is None:
                proc.kill()
                proc.communicate()
        shutil.rmtree(folder, ignore_errors=True)


GROUPS = {"env_kwargs": group_env_kwargs, "actions": group_actions, "call_order": group_call_order,
          "vector": group_vector, "vector_misuse": group_vector_misuse, "scenarios": group_scenarios,
          "training_faults": group_training_faults}

if __name__ == "__main__":
    name, examples, at_seed = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    try:
        GROUPS[name](examples, at_seed)
    except Exception as error:  # noqa: BLE001 - the group's failure, printed for the test
        print(json.dumps({"group": name, "failed": f"{type(error).__name__}: {error}"[:4000],
                          "outcomes": dict(OUTCOMES)}))
        sys.exit(1)
    print(json.dumps({"group": name, "outcomes": dict(OUTCOMES)}))
