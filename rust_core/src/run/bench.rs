//! Speed measurements behind `deepsea bench`. Timing lives here, never in tests.

use std::time::Instant;

use crate::config::SystemConfig;
use crate::error::{ConfigError, Result};
use crate::physics::Seafloor;
use crate::physics::{AdaptiveStep, Miner};

/// One benchmark's outcome.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BenchReport {
    pub target: &'static str,
    pub sim_s_per_wall_s: f64,
    pub threads: usize,
    pub dt_s: f64,
    pub elements_per_track: usize,
    pub sim_duration_s: f64,
    pub wall_s: f64,
    pub steps: u64,
}

/// The miner alone on one thread at the configured step, driving straight at 0.5 m/s then turning, so
/// both the symmetric and the sliding contact paths are timed.
/// The one rule for a benchmark's simulated duration: a finite number of seconds > 0.
fn check_duration(name: &str, value_s: f64) -> Result<()> {
    if value_s > 0.0 && value_s.is_finite() {
        Ok(())
    } else {
        Err(ConfigError::single("<bench>", name, value_s.to_string(), "must be a finite number of seconds > 0").into())
    }
}

pub fn bench_miner(config: &SystemConfig, sim_duration_s: f64) -> Result<BenchReport> {
    check_duration("sim_duration_s", sim_duration_s)?;
    let floor = Seafloor::flat_at_depth(config.water.depth_m);
    let mut miner = Miner::new(config);
    let dt = config.solver.dt_s;
    let steps = (sim_duration_s / dt).ceil().max(1.0) as u64;
    let start = Instant::now();
    for k in 0..steps {
        let t = k as f64 * dt;
        let command = if t < 0.5 * sim_duration_s { [0.5, 0.5] } else { [0.3, 0.5] };
        miner.step(&floor, command, dt)?;
    }
    let wall_s = start.elapsed().as_secs_f64();
    let simulated = steps as f64 * dt;
    Ok(BenchReport {
        target: "miner",
        sim_s_per_wall_s: simulated / wall_s.max(1e-12),
        threads: 1,
        dt_s: dt,
        elements_per_track: miner.params.elements_per_track,
        sim_duration_s: simulated,
        wall_s,
        steps,
    })
}

/// The default pipeline: ship + lift pipe + buffer + hose, the hose's end held 3 m above the seafloor
/// 50 m from the ship, on one thread at the configured step with heave and a 0.3 m/s tow of ship and hose
/// end together; also times the static solve. The explicit 0.25 ms run of the same system in the same
/// call is the baseline.
pub fn bench_pipe(config: &SystemConfig, sim_duration_s: f64) -> Result<PipeBenchReport> {
    check_duration("sim_duration_s", sim_duration_s)?;
    use crate::physics::CurrentProfile;
    use crate::physics::Ship;
    use crate::physics::{static_pipeline, Chain, Integrator};
    use nalgebra::Vector3;

    let anchor = Vector3::new(50.0, 0.0, -config.water.depth_m + 3.0);
    let static_start = Instant::now();
    let (chain, layout) = static_pipeline(config, Vector3::zeros(), CurrentProfile::still(), Some(anchor))?;
    let static_solve_s = static_start.elapsed().as_secs_f64();
    let run = |mut chain: Chain, dt: f64, duration: f64, integrator: Integrator| -> Result<f64> {
        let mut ship = Ship::new(&config.ship, 0.0, 0.0);
        let steps = (duration / dt).ceil().max(1.0) as u64;
        let start = Instant::now();
        let mut t = 0.0;
        for _ in 0..steps {
            ship.advance([0.3, 0.0], dt);
            t += dt;
            let (p, v) = ship.hang_off(t);
            chain.top.point_m = p;
            chain.top.velocity_m_s = v;
            if let Some(b) = chain.bottom.as_mut() {
                b.point_m = anchor + Vector3::new(0.3 * t, 0.0, 0.0);
                b.velocity_m_s = Vector3::new(0.3, 0.0, 0.0);
            }
            chain.step(dt, integrator)?;
        }
        Ok(steps as f64 * dt / start.elapsed().as_secs_f64().max(1e-12))
    };
    let dt = config.solver.pipe_dt_s;
    let integrator = Integrator::from_solver(&config.solver);
    let wall_start = Instant::now();
    let rate = run(chain.clone(), dt, sim_duration_s, integrator)?;
    let wall_s = wall_start.elapsed().as_secs_f64();
    let explicit_rate = run(chain, 2.5e-4, 5.0, Integrator::Explicit)?;
    let steps = (sim_duration_s / dt).ceil().max(1.0) as u64;
    Ok(PipeBenchReport {
        explicit_baseline_sim_s_per_wall_s: explicit_rate,
        ratio_to_explicit_baseline: rate / explicit_rate,
        target: "pipe",
        components: "ship + lift_pipe + buffer + hose",
        sim_s_per_wall_s: rate,
        threads: 1,
        dt_s: dt,
        jacobian_refresh_s: config.solver.pipe_jacobian_refresh_s,
        lift_pipe_elements: layout.lift_elements,
        hose_elements: layout.hose_elements,
        static_solve_s,
        sim_duration_s: steps as f64 * dt,
        wall_s,
        steps,
    })
}

#[derive(Debug, Clone, serde::Serialize)]
pub struct PipeBenchReport {
    pub target: &'static str,
    pub explicit_baseline_sim_s_per_wall_s: f64,
    pub ratio_to_explicit_baseline: f64,
    pub components: &'static str,
    pub sim_s_per_wall_s: f64,
    pub threads: usize,
    pub dt_s: f64,
    pub jacobian_refresh_s: f64,
    pub lift_pipe_elements: usize,
    pub hose_elements: usize,
    pub static_solve_s: f64,
    pub sim_duration_s: f64,
    pub wall_s: f64,
    pub steps: u64,
}

#[derive(Debug, Clone, serde::Serialize)]
pub struct BatchBench {
    pub n: usize,
    pub threads: usize,
    /// Simulated seconds summed over the batch's runs per wall-clock second.
    pub system_s_per_wall_s: f64,
    /// This row's throughput over the one-run batch on one thread (the same stretch of the same run).
    pub ratio_to_one_run_one_thread: f64,
    /// This row's throughput over the same batch on one thread: the threads' scaling alone. The ratio
    /// above also holds the cache's cost of many runs (64 runs on one thread go slower than one: their
    /// chains and matrices, ~0.25 MB each, outgrow the core's cache; docs/performance.md#the-coupled-system).
    pub ratio_to_same_batch_one_thread: f64,
    pub sim_duration_s: f64,
    pub wall_s: f64,
}

#[derive(Debug, Clone, serde::Serialize)]
pub struct SystemBenchReport {
    pub target: &'static str,
    pub components: &'static str,
    pub path: String,
    /// One coupled system under the baseline controller on one thread, from `warm_up_s` on (every figure
    /// here is the fastest of `repeats`).
    pub sim_s_per_wall_s: f64,
    pub threads: usize,
    pub pipe_dt_s: f64,
    pub miner_dt_s: f64,
    /// The miner's step while it cruises (`solver.miner_cruise_dt_s`).
    pub miner_cruise_dt_s: f64,
    /// The local error the miner's steps keep under while it does not cruise, and the shortest of those
    /// steps; both 0 with fixed `miner_dt_s` steps.
    pub miner_step_tolerance_m_s: f64,
    pub miner_min_dt_s: f64,
    /// `solver.miner_integrator`: "backward_euler" or "tr_bdf2".
    pub miner_integrator: crate::config::MinerIntegrator,
    /// The share of the timed pipeline steps in which the miner cruised.
    pub miner_cruising_share: f64,
    /// Simulated time run untimed first, past the start ramp and the first Jacobians.
    pub warm_up_s: f64,
    pub repeats: usize,
    pub sim_duration_s: f64,
    pub wall_s: f64,
    /// Every batch is copies of the warmed-up run, stepped together under each run's baseline, one call
    /// (and one hand-out to the pool) per second of simulated time, as the RL environment steps.
    pub batch: Vec<BatchBench>,
    /// The 64-run batch on 2 threads over the one-run batch on 1 thread.
    pub batch_64_on_2_threads_over_one_thread: f64,
    /// The 64-run batch on 2 threads over the same batch on 1 thread: how well the second thread scales.
    pub batch_64_on_2_threads_over_batch_64_on_1_thread: f64,
    /// The same ratio within each round of repeats, the two timed one after the other (a ratio of
    /// fastests can pair a fast minute with a slow one).
    pub batch_64_on_2_threads_over_batch_64_on_1_thread_by_round: Vec<f64>,
}

/// Each system measurement is the fastest of this many repeats: on a shared machine the same
/// computation's wall time varies from run to run, and the fastest is the reproducible one.
pub const REPEATS: usize = 3;

fn best_of(repeats: usize, mut measure: impl FnMut() -> Result<f64>) -> Result<f64> {
    let mut best = f64::INFINITY;
    for _ in 0..repeats {
        best = best.min(measure()?);
    }
    Ok(best)
}

/// Simulated time every system benchmark run goes through untimed, s: the start ramp (120 s) and the
/// first pipeline Jacobians are not what a long run spends its time on.
pub const SYSTEM_WARM_UP_S: f64 = 150.0;

/// The run every system benchmark starts from: `path` under the baseline, stepped untimed for
/// [`SYSTEM_WARM_UP_S`].
pub fn warmed_up_run(config: &SystemConfig, path: &crate::system::MiningPath) -> Result<crate::system::Episode> {
    let mut warm = crate::system::Episode::new(config, path.clone(), crate::physics::CurrentProfile::still())?;
    let warm_steps = (SYSTEM_WARM_UP_S / warm.system.dt_s()).round() as u64;
    for _ in 0..warm_steps {
        let c = warm.baseline_command();
        warm.step(c)?;
    }
    Ok(warm)
}

/// `n` copies of `warm` in one batch on `threads` threads, stepped `steps` pipeline steps under their
/// baselines, `per_call` steps per call (at least one): (wall-clock s, simulated s summed over the runs).
/// A run that fails fails the measurement.
pub fn time_batch_of_copies(
    warm: &crate::system::Episode,
    n: usize,
    threads: usize,
    steps: usize,
    per_call: usize,
) -> Result<(f64, f64)> {
    let mut batch = crate::system::Batch::new(vec![warm.clone(); n], threads)?;
    let start = Instant::now();
    let mut done = 0;
    while done < steps {
        let k = per_call.max(1).min(steps - done);
        batch.advance(None, k)?;
        done += k;
    }
    let wall_s = start.elapsed().as_secs_f64();
    if let Some(message) = batch.failures().into_iter().flatten().next() {
        return Err(crate::error::Error::Simulation(format!("bench system: a run failed: {message}")));
    }
    Ok((wall_s, batch.episodes.iter().map(|e| e.time_s() - warm.time_s()).sum()))
}

/// The full coupled default system (ship, lift pipe, buffer, hose, miner) on `path` under the baseline
/// controller, warmed up for [`SYSTEM_WARM_UP_S`]: alone on one thread for `sim_duration_s`, then copies of
/// it in batches of 1, 8 and 64 on 1 and 2 threads for `batch_duration_s` each.
pub fn bench_system(
    config: &SystemConfig,
    path: &crate::system::MiningPath,
    sim_duration_s: f64,
    batch_duration_s: f64,
) -> Result<SystemBenchReport> {
    check_duration("sim_duration_s", sim_duration_s)?;
    check_duration("batch_duration_s", batch_duration_s)?;

    let warm = warmed_up_run(config, path)?;
    let dt = warm.system.dt_s();

    let steps = (sim_duration_s / dt).ceil().max(1.0) as u64;
    let mut taken = 0u64;
    let mut cruising = 0u64;
    let wall_s = best_of(REPEATS, || {
        let mut episode = warm.clone();
        let start = Instant::now();
        taken = 0;
        while taken < steps && episode.is_running() {
            let c = episode.baseline_command();
            episode.step(c)?;
            taken += 1;
        }
        let wall = start.elapsed().as_secs_f64();
        cruising = episode.system.cruising_steps - warm.system.cruising_steps;
        Ok(wall)
    })?;
    let single = taken as f64 * dt / wall_s.max(1e-12);

    let batch_steps = (batch_duration_s / dt).ceil().max(1.0) as usize;
    // As the RL environment steps: one call per 1 s control interval (`time_batch_of_copies` takes at
    // least one step a call).
    let per_call = (1.0 / dt).round() as usize;
    // The repeats go round every row in turn, rather than one row's repeats back to back, so a slow spell
    // of a shared machine (the same work can vary by tens of % from run to run) lands on every row
    // alike, and each round's 64 runs on 1 and on 2 threads are timed one right after the other: forwards
    // in even rounds and backwards in odd ones, so a drift within a round leans neither way throughout.
    const LAYOUT: [(usize, usize); 6] = [(1, 1), (1, 2), (8, 1), (8, 2), (64, 1), (64, 2)];
    let row_of = |n: usize, threads: usize| LAYOUT.iter().position(|&r| r == (n, threads)).expect("in the layout");
    // Per row: the fastest repeat's (wall s, simulated s).
    let mut fastest = [(f64::INFINITY, 0.0); LAYOUT.len()];
    let mut b64_scaling_by_round = Vec::with_capacity(REPEATS);
    for round in 0..REPEATS {
        let mut walls_s = [0.0; LAYOUT.len()];
        let mut order: Vec<usize> = (0..LAYOUT.len()).collect();
        if round % 2 == 1 {
            order.reverse();
        }
        for k in order {
            let (n, threads) = LAYOUT[k];
            let (wall_s, simulated_s) = time_batch_of_copies(&warm, n, threads, batch_steps, per_call)?;
            walls_s[k] = wall_s;
            if wall_s < fastest[k].0 {
                fastest[k] = (wall_s, simulated_s);
            }
        }
        b64_scaling_by_round.push(walls_s[row_of(64, 1)] / walls_s[row_of(64, 2)].max(1e-12));
    }
    let mut rows: Vec<BatchBench> = Vec::new();
    for (&(n, threads), &(wall, simulated)) in LAYOUT.iter().zip(&fastest) {
        let rate = simulated / wall.max(1e-12);
        let reference = rows.first().map_or(rate, |r| r.system_s_per_wall_s);
        let same_batch = rows.iter().find(|r| r.n == n && r.threads == 1).map_or(rate, |r| r.system_s_per_wall_s);
        rows.push(BatchBench {
            n,
            threads,
            system_s_per_wall_s: rate,
            ratio_to_one_run_one_thread: rate / reference,
            ratio_to_same_batch_one_thread: rate / same_batch,
            sim_duration_s: batch_steps as f64 * dt,
            wall_s: wall,
        });
    }
    let b64_row = rows.iter().find(|r| r.n == 64 && r.threads == 2);
    let b64 = b64_row.map_or(0.0, |r| r.ratio_to_one_run_one_thread);
    let b64_scaling = b64_row.map_or(0.0, |r| r.ratio_to_same_batch_one_thread);
    let adaptive = AdaptiveStep::from_solver(&config.solver);
    Ok(SystemBenchReport {
        target: "system",
        components: "ship + lift_pipe + buffer + hose + miner, baseline controller",
        path: path.name.clone(),
        sim_s_per_wall_s: single,
        threads: 1,
        pipe_dt_s: dt,
        miner_dt_s: config.solver.dt_s,
        miner_cruise_dt_s: config.solver.miner_cruise_dt_s,
        miner_step_tolerance_m_s: adaptive.map_or(0.0, |a| a.tolerance_m_s),
        miner_min_dt_s: adaptive.map_or(0.0, |a| a.min_dt_s),
        miner_integrator: config.solver.miner_integrator,
        miner_cruising_share: cruising as f64 / taken.max(1) as f64,
        warm_up_s: warm.time_s(),
        repeats: REPEATS,
        sim_duration_s: taken as f64 * dt,
        wall_s,
        batch: rows,
        batch_64_on_2_threads_over_one_thread: b64,
        batch_64_on_2_threads_over_batch_64_on_1_thread: b64_scaling,
        batch_64_on_2_threads_over_batch_64_on_1_thread_by_round: b64_scaling_by_round,
    })
}

/// The ranges `bench static` draws from: current speed at the surface and at the
/// seafloor, its direction at the surface (any) and how far it turns by the seafloor, the miner's
/// distance and bearing from the ship and its yaw (any).
#[derive(Debug, Clone, serde::Serialize)]
pub struct StaticDrawRanges {
    pub surface_speed_m_s: [f64; 2],
    pub bottom_speed_m_s: [f64; 2],
    pub surface_direction_deg: [f64; 2],
    pub turn_with_depth_deg: [f64; 2],
    pub ship_to_miner_m: [f64; 2],
    pub bearing_deg: [f64; 2],
    pub yaw_deg: [f64; 2],
}

/// The static start's test ranges; the miner 20–100 m from the ship (the baseline holds the buffer 50 m behind it).
pub fn static_draw_ranges() -> StaticDrawRanges {
    StaticDrawRanges {
        surface_speed_m_s: [0.0, 0.5],
        bottom_speed_m_s: [0.0, 0.2],
        surface_direction_deg: [0.0, 360.0],
        turn_with_depth_deg: [-90.0, 90.0],
        ship_to_miner_m: [20.0, 100.0],
        bearing_deg: [0.0, 360.0],
        yaw_deg: [0.0, 360.0],
    }
}

/// One draw that did not start, with what was drawn.
#[derive(Debug, Clone, serde::Serialize)]
pub struct StaticFailure {
    pub draw: usize,
    pub surface_speed_m_s: f64,
    pub bottom_speed_m_s: f64,
    pub surface_direction_deg: f64,
    pub turn_with_depth_deg: f64,
    pub ship_to_miner_m: f64,
    pub bearing_deg: f64,
    pub yaw_deg: f64,
    pub error: String,
}

#[derive(Debug, Clone, serde::Serialize)]
pub struct StaticBenchReport {
    pub target: &'static str,
    pub draws: usize,
    pub seed: u64,
    pub ranges: StaticDrawRanges,
    pub converged_count: usize,
    pub converged_fraction: f64,
    /// Wall time of the whole start (miner placement and static pipeline) per draw, converged or not.
    pub median_solve_s: f64,
    pub p95_solve_s: f64,
    pub max_solve_s: f64,
    /// Median over the converged draws only.
    pub median_converged_solve_s: f64,
    pub wall_s: f64,
    /// The first failures (at most 10).
    pub failures: Vec<StaticFailure>,
}

/// Starts the coupled system (miner at rest, static pipeline) `draws` times with a current profile, a
/// miner position and a yaw drawn from [`static_draw_ranges`] by a seeded stream, on one thread: the
/// share that converges and the time each start takes. The profile is linear in the velocity vector
/// between the surface and the seafloor ([`CurrentProfile::linear_in_depth`]).
pub fn bench_static(config: &SystemConfig, draws: usize, seed: u64) -> Result<StaticBenchReport> {
    if draws == 0 {
        return Err(ConfigError::single("<bench>", "draws", "0", "must be an integer >= 1").into());
    }
    use crate::physics::CoupledSystem;
    use crate::physics::CurrentProfile;
    use rand::SeedableRng;

    let ranges = static_draw_ranges();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut pick = |r: [f64; 2]| crate::rl::draw(&mut rng, r);
    let mut times = Vec::with_capacity(draws);
    let mut converged_times = Vec::new();
    let mut failures = Vec::new();
    let mut converged = 0;
    let start_all = Instant::now();
    for draw in 0..draws {
        let surface = pick(ranges.surface_speed_m_s);
        let bottom = pick(ranges.bottom_speed_m_s);
        let direction = pick(ranges.surface_direction_deg);
        let turn = pick(ranges.turn_with_depth_deg);
        let distance = pick(ranges.ship_to_miner_m);
        let bearing = pick(ranges.bearing_deg);
        let yaw = pick(ranges.yaw_deg);
        let current = CurrentProfile::linear_in_depth(surface, bottom, direction, turn, config.water.depth_m);
        let b = bearing.to_radians();
        let miner = [distance * b.cos(), distance * b.sin()];
        let start = Instant::now();
        let outcome = CoupledSystem::new(config, miner, yaw.to_radians(), [0.0, 0.0], current);
        let elapsed = start.elapsed().as_secs_f64();
        times.push(elapsed);
        match outcome {
            Ok(_) => {
                converged += 1;
                converged_times.push(elapsed);
            }
            Err(e) if failures.len() < 10 => failures.push(StaticFailure {
                draw,
                surface_speed_m_s: surface,
                bottom_speed_m_s: bottom,
                surface_direction_deg: direction,
                turn_with_depth_deg: turn,
                ship_to_miner_m: distance,
                bearing_deg: bearing,
                yaw_deg: yaw,
                error: e.to_string(),
            }),
            Err(_) => {}
        }
    }
    let wall_s = start_all.elapsed().as_secs_f64();
    let quantile = |v: &mut Vec<f64>, q: f64| {
        if v.is_empty() {
            return f64::NAN;
        }
        v.sort_by(f64::total_cmp);
        v[((v.len() - 1) as f64 * q).round() as usize]
    };
    Ok(StaticBenchReport {
        target: "static",
        draws,
        seed,
        ranges,
        converged_count: converged,
        converged_fraction: converged as f64 / draws.max(1) as f64,
        median_solve_s: quantile(&mut times, 0.5),
        p95_solve_s: quantile(&mut times, 0.95),
        max_solve_s: quantile(&mut times, 1.0),
        median_converged_solve_s: quantile(&mut converged_times, 0.5),
        wall_s,
        failures,
    })
}
