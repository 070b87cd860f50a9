//! The hose force over a mode II turn, replayed: shared by the test against a converged small-step run
//! (tests/hose_force_ringing.rs) and its studies (examples/hose_force_studies.rs).

use deepsea_core::config::SystemConfig;
use deepsea_core::physics::{CoupledSystem, CurrentProfile, Integrator};
use deepsea_core::system::{Episode, MiningPath};
use deepsea_core::test_support::{configs_dir, paper_config};

/// The system at the moment the miner is `before_turn_m` short of mode II's first turn under the baseline
/// controller, and the baseline's commands (one per 0.1 s pipeline step) over the next `duration_s`.
pub fn mode_ii_turn(before_turn_m: f64, duration_s: f64) -> (CoupledSystem, Vec<[f64; 4]>, Vec<[f64; 3]>) {
    let path = MiningPath::from_file(&configs_dir().join("paths").join("mode_II.toml")).unwrap();
    first_turn(&paper_config(), path, before_turn_m, duration_s)
}

/// As [`mode_ii_turn`], for any system config and path.
pub fn first_turn(
    config: &SystemConfig,
    path: MiningPath,
    before_turn_m: f64,
    duration_s: f64,
) -> (CoupledSystem, Vec<[f64; 4]>, Vec<[f64; 3]>) {
    let turn_m = path.first_turn_start_m();
    let mut e = Episode::new(config, path, CurrentProfile::still()).unwrap();
    while e.at.s_m < turn_m - before_turn_m {
        let c = e.baseline_command();
        e.step(c).unwrap();
    }
    let start = e.system.clone();
    let steps = (duration_s / e.system.dt_s()).round() as usize;
    let mut commands = Vec::with_capacity(steps);
    let mut forces = Vec::with_capacity(steps);
    for _ in 0..steps {
        let c = e.baseline_command();
        e.step(c).unwrap();
        commands.push(c);
        forces.push(e.system.hose_force_body_n().into());
    }
    (start, commands, forces)
}

/// The hose force on the miner (body frame) at the end of each 0.1 s command interval, the system stepped
/// with `pipe_dt_s` and `integrator` (the miner's step at most 0.01 s).
pub fn replay(
    start: &CoupledSystem,
    commands: &[[f64; 4]],
    pipe_dt_s: f64,
    integrator: Option<Integrator>,
) -> Vec<[f64; 3]> {
    let mut s = start.clone();
    let interval = s.dt_s();
    if let Some(integrator) = integrator {
        s.set_stepping(pipe_dt_s, 0.01, integrator);
    }
    let per_command = (interval / pipe_dt_s).round() as usize;
    commands
        .iter()
        .map(|c| {
            for _ in 0..per_command {
                s.step([c[0], c[1]], [c[2], c[3]]).unwrap();
            }
            s.hose_force_body_n().into()
        })
        .collect()
}

/// The coupling's handoff alone: the miner moves through each 0.1 s under the force from its start (as
/// the default coupling does), the chain follows explicitly in 1 ms steps with its end moved linearly.
pub fn replay_lagged(start: &CoupledSystem, commands: &[[f64; 4]]) -> Vec<[f64; 3]> {
    use deepsea_core::physics::PointLoad;
    let mut s = start.clone();
    let arm = s.attachment_body_m;
    commands
        .iter()
        .map(|c| {
            let (p0, _) = s.attachment_world();
            for _ in 0..10 {
                s.miner.step(&s.floor, [c[0], c[1]], 0.01).unwrap();
            }
            let (p1, _) = s.attachment_world();
            let v = (p1 - p0) / 0.1;
            for k in 1..=100 {
                let t = s.chain.time_s + 1e-3;
                s.ship.advance([c[2], c[3]], 1e-3);
                let (top, tv) = s.ship.hang_off(t);
                s.chain.top.point_m = top;
                s.chain.top.velocity_m_s = tv;
                let b = s.chain.bottom.as_mut().unwrap();
                b.point_m = p0 + (p1 - p0) * (k as f64 / 100.0);
                b.velocity_m_s = v;
                s.chain.step(1e-3, Integrator::Explicit).unwrap();
            }
            let f = s.chain.joint_forces().bottom_on_anchor_n;
            s.miner.external = Some(PointLoad { force_world_n: f, point_body_m: arm });
            (s.miner.state.orientation.inverse() * f).into()
        })
        .collect()
}

pub fn rms_difference(a: &[[f64; 3]], b: &[[f64; 3]], k: usize) -> f64 {
    (a.iter().zip(b).map(|(x, y)| (x[k] - y[k]).powi(2)).sum::<f64>() / a.len() as f64).sqrt()
}
