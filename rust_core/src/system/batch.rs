//! Batches of independent mining runs ([`Episode`]s) stepped together on a worker pool: each run stepped
//! whole by whichever thread draws it, and no reduction across runs, so every run's trajectory is the same
//! bit for bit whatever the thread count. Each run has its own config (overrides), path and state. A run
//! that blows up is stopped and reported alone; the others go on.

use crate::config::SystemConfig;
use crate::error::{Error, Result};
use crate::physics::CurrentProfile;
use crate::system::MiningPath;
use crate::system::{Episode, Status};

/// Commands of one run for one step: left track, right track (m/s), ship vx, vy (m/s).
pub type Command = [f64; 4];

/// What one run of a batch is built from.
#[derive(Debug, Clone)]
pub struct EpisodeSpec {
    pub config: SystemConfig,
    pub path: MiningPath,
    pub current: CurrentProfile,
}

pub struct Batch {
    pub episodes: Vec<Episode>,
    pool: WorkerPool,
}

/// The one worker pool of the batches, the sweeps and the vector env: every item mapped whole by one
/// thread, results in the items' order. On one thread no pool is used at all; a pool inherited through
/// fork (which has no threads behind it in the child) is rebuilt before its first use there.
///
/// The calling thread is one of the `threads`: it takes items beside `threads` − 1 rayon workers, each
/// thread taking the next untaken item until none is left. Handing the whole map to a pool of `threads`
/// (rayon's `install`) left the caller asleep through every call, and its wake-ups cost a noticeable
/// part of a call of the 16-env vector env (docs/performance.md#the-worker-pool).
pub struct WorkerPool {
    pool: Option<rayon::ThreadPool>,
    threads: usize,
    pid: u32,
}

impl WorkerPool {
    pub fn new(threads: usize) -> Result<Self> {
        if threads == 0 {
            return Err(Error::Simulation("a worker pool needs at least one thread".into()));
        }
        Ok(WorkerPool { pool: Self::build(threads)?, threads, pid: std::process::id() })
    }

    fn build(threads: usize) -> Result<Option<rayon::ThreadPool>> {
        if threads == 1 {
            return Ok(None);
        }
        rayon::ThreadPoolBuilder::new().num_threads(threads - 1).build().map(Some).map_err(|e| {
            Error::Simulation(format!("cannot start {} worker threads beside the caller: {e}", threads - 1))
        })
    }

    pub fn threads(&self) -> usize {
        self.threads
    }

    /// `f` of every item, each item mapped whole by one thread.
    pub fn map<T: Send, R: Send>(&mut self, items: Vec<T>, f: impl Fn(T) -> R + Sync + Send) -> Result<Vec<R>> {
        let pid = std::process::id();
        if pid != self.pid {
            // The inherited pool is forgotten, not dropped: dropping it would take its workers' sleep
            // locks, and one that a parent's worker held at the fork stays locked in the child forever.
            std::mem::forget(self.pool.take());
            self.pool = Self::build(self.threads)?;
            self.pid = pid;
        }
        let count = items.len();
        Ok(match &self.pool {
            // A spawned job runs even when no item is left for it, and the caller waits for it: one item
            // or none is mapped here, without waking a worker.
            Some(pool) if count > 1 => {
                use std::sync::atomic::{AtomicUsize, Ordering};
                use std::sync::Mutex;
                let next_index = AtomicUsize::new(0);
                // A mutex per item and per result: each is locked once, by the one thread that drew its
                // index, so they never wait; they only hand the item over and the result back safely.
                let inputs: Vec<Mutex<Option<T>>> = items.into_iter().map(|item| Mutex::new(Some(item))).collect();
                let outputs: Vec<Mutex<Option<R>>> = (0..count).map(|_| Mutex::new(None)).collect();
                let work = || loop {
                    let i = next_index.fetch_add(1, Ordering::Relaxed);
                    if i >= count {
                        break;
                    }
                    let item = inputs[i].lock().expect(UNPOISONED).take().expect("each index is drawn once");
                    let result = f(item);
                    *outputs[i].lock().expect(UNPOISONED) = Some(result);
                };
                pool.in_place_scope(|scope| {
                    for _ in 0..pool.current_num_threads().min(count - 1) {
                        scope.spawn(|_| work());
                    }
                    work();
                });
                outputs.into_iter().map(|m| m.into_inner().expect(UNPOISONED).expect("every index was drawn")).collect()
            }
            _ => items.into_iter().map(f).collect(),
        })
    }
}

/// No lock is held while `f` runs, so its panic (which the scope re-raises in the caller) poisons none.
const UNPOISONED: &str = "no lock is held while an item is mapped";

impl Batch {
    pub fn new(episodes: Vec<Episode>, threads: usize) -> Result<Self> {
        Ok(Batch { episodes, pool: WorkerPool::new(threads)? })
    }

    /// Builds every run (each solves its pipeline's static shape) on the pool.
    pub fn build(specs: &[EpisodeSpec], threads: usize) -> Result<Self> {
        let mut pool = WorkerPool::new(threads)?;
        let episodes = pool
            .map(specs.iter().enumerate().collect(), |(i, s)| {
                Episode::new(&s.config, s.path.clone(), s.current.clone())
                    .map_err(|e| Error::Simulation(format!("batch run {i}: initial state: {e}")))
            })?
            .into_iter()
            .collect::<Result<Vec<_>>>()?;
        Ok(Batch { episodes, pool })
    }

    pub fn len(&self) -> usize {
        self.episodes.len()
    }

    pub fn is_empty(&self) -> bool {
        self.episodes.is_empty()
    }

    pub fn threads(&self) -> usize {
        self.pool.threads()
    }

    /// One pipeline step of every running run; `commands[i]` drives run i. Runs that are over are left as
    /// they are; a run whose step fails is marked failed (its status carries the message).
    pub fn step(&mut self, commands: &[Command]) -> Result<()> {
        self.advance(Some(commands), 1)
    }

    /// One step of every running run under its own baseline controller, computed inside its task.
    pub fn step_baseline(&mut self) {
        self.advance(None, 1).expect("no commands to count");
    }

    /// `steps` pipeline steps of every running run, each run's steps taken by one thread: holding
    /// `commands[i]`, or under its own baseline (recomputed every step) when `commands` is None. A run that
    /// ends stops there. Handing each run many steps at once keeps the pool's hand-outs (several steps'
    /// worth each, docs/performance.md#the-worker-pool) off the per-step cost.
    pub fn advance(&mut self, commands: Option<&[Command]>, steps: usize) -> Result<()> {
        if let Some(c) = commands {
            if c.len() != self.episodes.len() {
                return Err(Error::Simulation(format!(
                    "batch step: {} commands for {} runs",
                    c.len(),
                    self.episodes.len()
                )));
            }
        }
        let run = |e: &mut Episode, command: Option<&Command>| {
            for _ in 0..steps {
                if !e.is_running() {
                    break;
                }
                let c = command.copied().unwrap_or_else(|| e.baseline_command());
                // A failure is recorded in the episode's status.
                let _ = e.step(c);
            }
        };
        let items: Vec<(usize, &mut Episode)> = self.episodes.iter_mut().enumerate().collect();
        self.pool.map(items, |(i, e)| run(e, commands.map(|c| &c[i])))?;
        Ok(())
    }

    /// Why each run stopped (None while it runs or when it ended normally).
    pub fn failures(&self) -> Vec<Option<String>> {
        self.episodes
            .iter()
            .map(|e| match &e.status {
                Status::Failed(m) => Some(m.clone()),
                _ => None,
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pool_maps_every_item_once_in_order_on_any_thread_count() {
        for threads in [1, 2, 3] {
            let mut pool = WorkerPool::new(threads).unwrap();
            for count in [0usize, 1, 2, 5, 1000] {
                let items: Vec<usize> = (0..count).collect();
                let squares = pool.map(items, |i| i * i).unwrap();
                assert_eq!(squares, (0..count).map(|i| i * i).collect::<Vec<_>>(), "{threads} threads, {count} items");
            }
        }
    }

    #[test]
    fn a_panicking_item_reaches_the_caller_as_that_panic() {
        let mut pool = WorkerPool::new(2).unwrap();
        let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            pool.map((0..64).collect(), |i: usize| if i == 37 { panic!("item {i} failed") } else { i })
        }));
        let payload = outcome.expect_err("the panic is re-raised");
        assert_eq!(crate::error::panic_message(payload.as_ref()), "item 37 failed");
        // The pool still works afterwards.
        assert_eq!(pool.map((0..8).collect(), |i: usize| i + 1).unwrap(), (1..9).collect::<Vec<_>>());
    }

    fn specs(count: usize) -> Vec<EpisodeSpec> {
        let path =
            crate::system::MiningPath::from_file(&crate::test_support::configs_dir().join("paths").join("mode_I.toml"))
                .unwrap();
        (0..count)
            .map(|k| {
                let mut config = crate::test_support::paper_config();
                // Each run its own sediment, so the batch really holds different trajectories.
                config.sediment.phi_deg = 4.0 + 0.4 * k as f64;
                EpisodeSpec { config, path: path.clone(), current: CurrentProfile::still() }
            })
            .collect()
    }

    fn fingerprint(e: &Episode) -> Vec<u64> {
        let s = &e.system;
        let m = &s.miner.state;
        let mut bits: Vec<u64> = m
            .position_m
            .iter()
            .chain(m.velocity_m_s.iter())
            .chain(m.orientation.coords.iter())
            .map(|v| v.to_bits())
            .collect();
        for (p, q) in s.chain.state.position_m.iter().zip(&s.chain.state.orientation) {
            bits.extend(p.iter().chain(q.coords.iter()).map(|v| v.to_bits()));
        }
        bits.push(e.at.cross_track_m.to_bits());
        bits.push(e.stats.lift_deflection_max_deg.to_bits());
        bits
    }

    fn run(threads: usize, sabotage: Option<usize>) -> Batch {
        let mut batch = Batch::build(&specs(4), threads).unwrap();
        if let Some(k) = sabotage {
            batch.episodes[k].system.miner.state.velocity_m_s.x = f64::NAN;
        }
        // Scripted commands for a while, then each run's own baseline controller.
        let commands: Vec<Command> = (0..4).map(|k| [0.3, 0.3 + 0.02 * k as f64, 0.3, 0.0]).collect();
        for _ in 0..20 {
            batch.step(&commands).unwrap();
        }
        for _ in 0..30 {
            batch.step_baseline();
        }
        batch
    }

    #[test]
    fn one_and_two_threads_give_identical_bits() {
        let one = run(1, None);
        let two = run(2, None);
        assert_eq!(two.threads(), 2);
        for (a, b) in one.episodes.iter().zip(&two.episodes) {
            assert_eq!(fingerprint(a), fingerprint(b));
        }
        assert_ne!(fingerprint(&one.episodes[0]), fingerprint(&one.episodes[1]), "the runs differ");
    }

    #[test]
    fn a_blown_up_run_stops_alone() {
        let clean = run(2, None);
        let hurt = run(2, Some(2));
        let failures = hurt.failures();
        assert!(failures[2].as_deref().is_some_and(|m| m.contains("blew up")), "{:?}", failures[2]);
        assert_eq!(hurt.episodes[2].status.name(), "failed");
        for k in [0, 1, 3] {
            assert!(failures[k].is_none());
            assert!(hurt.episodes[k].is_running());
            assert_eq!(fingerprint(&clean.episodes[k]), fingerprint(&hurt.episodes[k]));
        }
    }

    #[test]
    fn a_wrong_number_of_commands_is_refused() {
        let mut batch = Batch::build(&specs(2), 1).unwrap();
        let message = batch.step(&[[0.0; 4]]).unwrap_err().to_string();
        assert!(message.contains("1 commands for 2 runs"), "{message}");
    }
}
