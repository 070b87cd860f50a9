"""Benchmarks measured in Python: the RL env fronts. The core's own targets (miner, pipe, system, static)
are ``_core.bench_*``; ``deepsea bench`` prints both."""

from __future__ import annotations

import os
import time
from typing import Any

import numpy as np

from . import ConfigError


def bench_env(steps: int = 100, config_dir: str | os.PathLike | None = None,
              system: str | None = None) -> dict[str, Any]:
    """Env-steps per second of the native vector env at 1, 16 and 64 envs, and of SB3's DummyVecEnv over
    the single env at 16, in this one call, on mode I with the tracks and the ship at half speed ahead
    (a straight tow: no episode ends, so no reset is timed); and of the native env at 16 under uniform
    random actions (what an untrained direct-action policy sends: the tracks are never commanded alike,
    so the miner takes its turning step throughout) and its ratio to the straight tow at 16; each the
    fastest of 3 repeats. ``system``: a system config name or file (None: the env's default); the report
    names its miner integrator."""
    try:
        from stable_baselines3.common.vec_env import DummyVecEnv
    except ImportError:
        raise ConfigError("deepsea bench env times SB3's DummyVecEnv beside the native one and needs "
                          "stable-baselines3, which is not installed: pip install 'deepsea-gym[sb3]'") from None

    from .env import DeepSeaMiningEnv
    from .vector import DeepSeaMiningVecEnv

    if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 1:
        raise ConfigError(f"steps = {steps!r}: must be an integer >= 1")
    kwargs = {"path": "mode_I", "config_dir": config_dir, **({"system": system} if system is not None else {})}

    def timed(venv, n: int, random_actions: bool = False) -> float:
        # The fastest of 3 repeats from the same reset, as `bench system`: wall times vary with other load.
        ahead = np.tile(np.array([0.5, 0.5, 0.5, 0.0], np.float32), (n, 1))
        best = 0.0
        for _ in range(3):
            venv.seed(0)
            venv.reset()
            # Drawn before the clock starts, the same in every repeat.
            rng = np.random.default_rng(0)
            actions = [
                rng.uniform(-1.0, 1.0, ahead.shape).astype(np.float32) if random_actions else ahead
                for _ in range(steps)
            ]
            start = time.perf_counter()
            for action in actions:
                venv.step(action)
            best = max(best, n * steps / (time.perf_counter() - start))
        return best

    native, control_dt_s = [], None
    for n in (1, 16, 64):
        venv = DeepSeaMiningVecEnv(n, seed=0, **kwargs)
        control_dt_s, threads = venv.control_dt_s, venv._core.threads
        native.append({"num_envs": n, "steps_per_s": timed(venv, n)})
    random_venv = DeepSeaMiningVecEnv(16, seed=0, **kwargs)
    miner_integrator = random_venv._core.system_config()["solver"]["miner_integrator"]
    random_16 = timed(random_venv, 16, random_actions=True)
    dummy = timed(DummyVecEnv([lambda: DeepSeaMiningEnv(**kwargs) for _ in range(16)]), 16)
    n16 = next(r["steps_per_s"] for r in native if r["num_envs"] == 16)
    return {"target": "env", "native": native, "native_16_random_actions_steps_per_s": random_16,
            "random_over_straight_16": random_16 / n16,
            "dummy_vec_env_16_steps_per_s": dummy, "ratio_16": n16 / dummy,
            "threads": threads, "control_dt_s": control_dt_s, "steps": steps, "system": system,
            "miner_integrator": miner_integrator,
            "render_ms_per_frame": _render_ms(kwargs)}


def _render_ms(kwargs: dict[str, Any]) -> float:
    """Milliseconds per ``render()`` frame (640 x 360) of the single env 60 s into mode I; the fastest
    mean of 3 runs of 30 frames."""
    from .env import DeepSeaMiningEnv

    env = DeepSeaMiningEnv(render_mode="rgb_array", **kwargs)
    env.reset(seed=0)
    for _ in range(60):
        env.step(np.array([0.5, 0.5, 0.5, 0.0], np.float32))
    best = float("inf")
    for _ in range(3):
        start = time.perf_counter()
        for _ in range(30):
            env.render()
        best = min(best, (time.perf_counter() - start) / 30 * 1e3)
    return best


def _rss_mb() -> float:
    """This process's resident memory, MB (Linux's /proc; 0 where it is not there)."""
    try:
        with open("/proc/self/status", encoding="ascii") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return 0.0


def _threads() -> int:
    try:
        return len(os.listdir("/proc/self/task"))
    except OSError:
        import threading

        return threading.active_count()


def bench_soak(steps: int = 1_000_000, config_dir: str | os.PathLike | None = None, num_envs: int = 16,
               seed: int = 0, progress: Any = None) -> dict[str, Any]:
    """A long run of the native vector env as training drives it: ``num_envs`` envs on random lanes with
    the env config's randomisation, random actions (seeded), autoreset, for ``steps`` env steps in all.
    Reports the rate, the resident memory's slope per 100k env steps (a least-squares line through a
    reading every ~``steps``/50 steps, after the first tenth, which holds the allocator's warm-up), the
    threads at the start and the end, and the episodes and failures seen."""
    from .vector import DeepSeaMiningVecEnv

    if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or not 1 <= steps <= 10**9:
        raise ConfigError(f"steps = {steps!r}: must be an integer from 1 to 1e9")
    venv = DeepSeaMiningVecEnv(num_envs, seed=seed, path="random", randomize=True, config_dir=config_dir)
    rng = np.random.default_rng(seed)
    venv.reset()
    threads_start = _threads()
    calls = max(int(steps) // num_envs, 1)
    every = max(calls // 50, 1)
    readings: list[tuple[int, float]] = []
    episodes = failures = 0
    start = time.perf_counter()
    for k in range(calls):
        actions = rng.uniform(-1.0, 1.0, (num_envs, 4)).astype(np.float32)
        _, _, dones, infos = venv.step(actions)
        if dones.any():
            episodes += int(dones.sum())
            failures += sum(1 for i in np.flatnonzero(dones) if infos[i].get("simulation_failed"))
        if k % every == 0 or k == calls - 1:
            readings.append(((k + 1) * num_envs, _rss_mb()))
            if progress is not None:
                progress((k + 1) * num_envs, calls * num_envs)
    wall = time.perf_counter() - start
    settled = [r for r in readings if r[0] >= 0.1 * calls * num_envs] or readings
    x = np.array([r[0] for r in settled], dtype=float)
    y = np.array([r[1] for r in settled], dtype=float)
    slope = float(np.polyfit(x, y, 1)[0]) * 1e5 if len(settled) >= 2 and np.ptp(x) > 0 else 0.0
    venv.close()
    return {"target": "soak", "num_envs": num_envs, "steps": calls * num_envs, "wall_s": wall,
            "steps_per_s": calls * num_envs / wall, "rss_mb_start": readings[0][1], "rss_mb_end": readings[-1][1],
            "rss_mb_per_100k_steps": slope, "threads_start": threads_start, "threads_end": _threads(),
            "episodes_ended": episodes, "simulations_failed": failures, "seed": seed}


def bench_sweep(file: str | os.PathLike, episodes: int = 48, repeats: int = 1,
                config_dir: str | os.PathLike | None = None) -> dict[str, Any]:
    """Episodes per second of the same ``episodes`` episodes of the sweep in ``file`` (its longest, which
    a sweep runs first) in this process on the rayon pool (the machine's cores) and as Ray tasks on a
    local Ray of the same cores, in this one call; each the fastest of ``repeats``. Ray's start is timed
    apart (a cluster pays it once, not per sweep). Also whether the two tables are the same."""
    import tempfile

    from . import sweep

    for name, value, top in (("episodes", episodes, 10**6), ("repeats", repeats, 100)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 1 <= value <= top:
            raise ConfigError(f"{name} = {value!r}: must be an integer from 1 to {top}")
    import ray

    best = {"in_process": 0.0, "ray": 0.0}
    same = True
    start = time.perf_counter()
    started = sweep.start_ray()
    ray_start_s = time.perf_counter() - start
    try:
        for _ in range(repeats):
            with tempfile.TemporaryDirectory(prefix="deepsea_bench_sweep_") as tmp:
                outcomes = {}
                for engine in ("in_process", "ray"):
                    outcomes[engine] = sweep.run(
                        file,
                        os.path.join(tmp, engine),
                        use_ray=engine == "ray",
                        config_dir=config_dir,
                        quiet=True,
                        log=lambda _: None,
                        limit=episodes,
                    )
                    best[engine] = max(best[engine], outcomes[engine].episodes_per_s)
                same = same and sweep.read_results(os.path.join(tmp, "ray")) == sweep.read_results(
                    os.path.join(tmp, "in_process")
                )
        cpus = int(ray.cluster_resources().get("CPU", 1))
    finally:
        if started:
            ray.shutdown()
    return {"target": "sweep", "sweep_file": str(file), "episodes": outcomes["ray"].ran, "repeats": repeats,
            "in_process_episodes_per_s": best["in_process"], "ray_episodes_per_s": best["ray"],
            "ratio_ray_to_in_process": best["ray"] / best["in_process"], "ray_start_s": ray_start_s, "ray_cpus": cpus,
            "threads": os.cpu_count(), "tables_identical": same, "ray_engine": outcomes["ray"].engine}
