//! Batches of independent coupled systems stepped together on a rayon pool: one system per task and no
//! reduction across systems, so every system's trajectory is the same bit for bit whatever the thread
//! count. A system that blows up is stopped and reported alone; the others go on.

use crate::coupling::CoupledSystem;
use crate::error::{Error, Result};

/// Commands of one system for one step: left track, right track (m/s), ship vx, vy (m/s).
pub type Command = [f64; 4];

pub struct Batch {
    pub systems: Vec<CoupledSystem>,
    /// Why each stopped system stopped (None while it runs).
    pub failures: Vec<Option<String>>,
    pool: rayon::ThreadPool,
}

impl Batch {
    pub fn new(systems: Vec<CoupledSystem>, threads: usize) -> Result<Self> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads.max(1))
            .build()
            .map_err(|e| Error::Simulation(format!("cannot start {threads} worker threads: {e}")))?;
        let failures = vec![None; systems.len()];
        Ok(Batch { systems, failures, pool })
    }

    pub fn len(&self) -> usize {
        self.systems.len()
    }

    pub fn is_empty(&self) -> bool {
        self.systems.is_empty()
    }

    /// One pipeline step of every running system; `commands[i]` drives system i.
    pub fn step(&mut self, commands: &[Command]) -> Result<()> {
        if commands.len() != self.systems.len() {
            return Err(Error::Simulation(format!(
                "batch step: {} commands for {} systems",
                commands.len(),
                self.systems.len()
            )));
        }
        use rayon::prelude::*;
        let systems = &mut self.systems;
        let failures = &mut self.failures;
        self.pool.install(|| {
            systems.par_iter_mut().zip(failures.par_iter_mut()).zip(commands.par_iter()).for_each(|((system, failure), c)| {
                if failure.is_none() {
                    if let Err(e) = system.step([c[0], c[1]], [c[2], c[3]]) {
                        *failure = Some(e.to_string());
                    }
                }
            });
        });
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ocean::CurrentProfile;

    fn systems(count: usize) -> Vec<CoupledSystem> {
        (0..count)
            .map(|k| {
                let mut config = crate::test_support::paper_config();
                // Each system its own sediment, so the batch really holds different trajectories.
                config.sediment.phi_deg = 4.0 + 0.4 * k as f64;
                CoupledSystem::new(&config, [50.0, 0.0], 0.0, [0.0, 0.0], CurrentProfile::still()).unwrap()
            })
            .collect()
    }

    fn fingerprint(s: &CoupledSystem) -> Vec<u64> {
        let m = &s.miner.state;
        let mut bits: Vec<u64> = m.position_m.iter().chain(m.velocity_m_s.iter()).chain(m.orientation.coords.iter()).map(|v| v.to_bits()).collect();
        for (p, q) in s.chain.state.position_m.iter().zip(&s.chain.state.orientation) {
            bits.extend(p.iter().chain(q.coords.iter()).map(|v| v.to_bits()));
        }
        bits
    }

    fn run(threads: usize, sabotage: Option<usize>) -> Batch {
        let mut batch = Batch::new(systems(4), threads).unwrap();
        if let Some(k) = sabotage {
            batch.systems[k].miner.state.velocity_m_s.x = f64::NAN;
        }
        let commands: Vec<Command> = (0..4).map(|k| [0.3, 0.3 + 0.02 * k as f64, 0.3, 0.0]).collect();
        for _ in 0..20 {
            batch.step(&commands).unwrap();
        }
        batch
    }

    #[test]
    fn one_and_two_threads_give_identical_bits() {
        let one = run(1, None);
        let two = run(2, None);
        for (a, b) in one.systems.iter().zip(&two.systems) {
            assert_eq!(fingerprint(a), fingerprint(b));
        }
        assert_ne!(fingerprint(&one.systems[0]), fingerprint(&one.systems[1]), "the systems differ");
    }

    #[test]
    fn a_blown_up_system_stops_alone() {
        let clean = run(2, None);
        let hurt = run(2, Some(2));
        assert!(hurt.failures[2].as_deref().is_some_and(|m| m.contains("blew up")), "{:?}", hurt.failures[2]);
        for k in [0, 1, 3] {
            assert!(hurt.failures[k].is_none());
            assert_eq!(fingerprint(&clean.systems[k]), fingerprint(&hurt.systems[k]));
        }
    }
}
