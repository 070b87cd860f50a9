//! The coupled mining system (docs/model.md#coupled-system): ship, lift pipe, buffer and hose, with the
//! hose's lower end attached to the miner at `coupling.attachment_body_m`.
//!
//! Each pipeline step (`solver.pipe_dt_s`) first moves the miner through miner steps (`solver.dt_s`
//! fixed, `solver.miner_cruise_dt_s` while it cruises, or adaptive ones with `solver.miner_step_tolerance_m_s`)
//! under the hose's force from the step's start, then moves the ship and the pipeline with the hose's end
//! at the miner's new attachment point. The force on the miner is, by construction, the force on the
//! hose's end with the opposite sign. The hose's torsion moment on the miner is left out (assumption: it
//! is below 1 N m for the default hose).

use nalgebra::Vector3;

use crate::config::{MinerIntegrator, SystemConfig};
use crate::error::Result;
use crate::physics::CurrentProfile;
use crate::physics::Seafloor;
use crate::physics::Ship;
use crate::physics::{static_pipeline_reusing, Chain, Integrator, PipelineLayout, StaticStarts};
use crate::physics::{AdaptiveStep, Miner, PointLoad, StepTally};

#[derive(Debug, Clone)]
pub struct CoupledSystem {
    pub miner: Miner,
    pub chain: Chain,
    pub layout: PipelineLayout,
    pub ship: Ship,
    pub floor: Seafloor,
    /// Where the hose attaches, in the miner's body frame, m.
    pub attachment_body_m: Vector3<f64>,
    /// The clock the loads are evaluated at: a running sum of the steps (kept as it was, since the ship's
    /// heave reads it; `elapsed_s` is the exact time for outputs).
    pub time_s: f64,
    /// Pipeline steps taken since the start.
    pub steps: u64,
    /// Of those, the steps in which the miner cruised (took `solver.miner_cruise_dt_s` steps).
    pub cruising_steps: u64,
    /// The hose's force on the miner at the current state, world frame, N.
    hose_force_n: Vector3<f64>,
    /// The largest tension in the hose (its connectors and its lower end) at the current state, N.
    hose_max_tension_n: f64,
    hose_top_tension_n: f64,
    lift_top_tension_n: f64,
    miner_substeps: usize,
    /// Miner steps per pipeline step while it cruises (`solver.miner_cruise_dt_s`).
    cruise_substeps: usize,
    pipe_dt_s: f64,
    integrator: Integrator,
    /// The miner's steps while it does not cruise, when they adapt (`solver.miner_step_tolerance_m_s` > 0):
    /// from `solver.miner_min_dt_s` to `solver.miner_cruise_dt_s`.
    adaptive: Option<AdaptiveStep>,
}

/// How close both tracks must be to a common command for the miner to cruise, m/s.
const CRUISE_SPEED_TOLERANCE_M_S: f64 = 1e-3;

/// Miner steps in one pipeline step of `pipe_dt_s` with steps no longer than `miner_dt_s`.
fn substeps(pipe_dt_s: f64, miner_dt_s: f64) -> usize {
    (pipe_dt_s / miner_dt_s - 1e-9).ceil().max(1.0) as usize
}

impl CoupledSystem {
    /// The miner at rest at (x, y) heading `yaw_rad`, the ship at (ship_x, ship_y), the pipeline in its
    /// static shape with the hose's end at the miner's attachment point.
    pub fn new(
        config: &SystemConfig,
        miner_xy_m: [f64; 2],
        yaw_rad: f64,
        ship_xy_m: [f64; 2],
        current: CurrentProfile,
    ) -> Result<Self> {
        Self::new_reusing(config, miner_xy_m, yaw_rad, ship_xy_m, current, &mut StaticStarts::default())
    }

    /// As [`CoupledSystem::new`], the pipeline's in-plane static shape taken from `starts` when solved
    /// before ([`StaticStarts`]).
    pub fn new_reusing(
        config: &SystemConfig,
        miner_xy_m: [f64; 2],
        yaw_rad: f64,
        ship_xy_m: [f64; 2],
        current: CurrentProfile,
        starts: &mut StaticStarts,
    ) -> Result<Self> {
        let attachment_body_m = Vector3::from(config.coupling.attachment_body_m);
        let floor = Seafloor::flat_at_depth(config.water.depth_m);
        let mut miner = Miner::new(config);
        miner.current_m_s = current.at(floor.height_m);
        miner.place_at_rest(&floor, miner_xy_m[0], miner_xy_m[1], yaw_rad);
        let anchor = miner.state.position_m + miner.state.orientation * attachment_body_m;
        let ship = Ship::new(&config.ship, ship_xy_m[0], ship_xy_m[1]);
        let (top, _) = ship.hang_off(0.0);
        let (chain, layout) = static_pipeline_reusing(config, top, current, Some(anchor), starts)?;
        let pipe_dt_s = config.solver.pipe_dt_s;
        let miner_substeps = substeps(pipe_dt_s, config.solver.dt_s);
        let cruise_substeps = substeps(pipe_dt_s, config.solver.miner_cruise_dt_s);
        let mut system = CoupledSystem {
            miner,
            chain,
            layout,
            ship,
            floor,
            attachment_body_m,
            time_s: 0.0,
            steps: 0,
            cruising_steps: 0,
            hose_force_n: Vector3::zeros(),
            hose_max_tension_n: 0.0,
            hose_top_tension_n: 0.0,
            lift_top_tension_n: 0.0,
            miner_substeps,
            cruise_substeps,
            pipe_dt_s,
            integrator: Integrator::from_solver(&config.solver),
            adaptive: AdaptiveStep::from_solver(&config.solver),
        };
        system.refresh_hose_force();
        Ok(system)
    }

    /// The attachment point's position and velocity in the world frame.
    pub fn attachment_world(&self) -> (Vector3<f64>, Vector3<f64>) {
        let s = &self.miner.state;
        let arm = s.orientation * self.attachment_body_m;
        let omega_world = s.orientation * s.angular_velocity_rad_s;
        (s.position_m + arm, s.velocity_m_s + omega_world.cross(&arm))
    }

    /// The force the hose exerts on the miner, world frame, N.
    pub fn hose_force_world_n(&self) -> Vector3<f64> {
        self.hose_force_n
    }

    /// Tension at the hose's top (its joint below the buffer), N.
    pub fn hose_top_tension_n(&self) -> f64 {
        self.hose_top_tension_n
    }

    /// The lift pipe's tension at the ship's hang-off (the top joint's force), N.
    pub fn lift_top_tension_n(&self) -> f64 {
        self.lift_top_tension_n
    }

    /// The largest tension in the hose: its connectors and its lower end, N.
    pub fn hose_max_tension_n(&self) -> f64 {
        self.hose_max_tension_n
    }

    /// The same in the miner's body frame (longitudinal +forward, lateral +left, vertical +up).
    pub fn hose_force_body_n(&self) -> Vector3<f64> {
        self.miner.state.orientation.inverse() * self.hose_force_world_n()
    }

    /// Evaluates the hose's force at the current state and applies it to the miner.
    fn refresh_hose_force(&mut self) {
        let first_hose_connector = self.layout.buffer_index;
        let loads = self.chain.loads_now();
        self.hose_force_n = loads.joints.bottom_on_anchor_n;
        self.hose_max_tension_n =
            loads.connector_tension_n[first_hose_connector..].iter().copied().fold(self.hose_force_n.norm(), f64::max);
        self.hose_top_tension_n = loads.connector_tension_n[first_hose_connector];
        self.lift_top_tension_n = loads.joints.top_on_ship_n.norm();
        self.miner.external =
            Some(PointLoad { force_world_n: self.hose_force_n, point_body_m: self.attachment_body_m });
    }

    /// The pipeline step, s.
    pub fn dt_s(&self) -> f64 {
        self.pipe_dt_s
    }

    /// Steps from now on with pipeline step `pipe_dt_s` and `integrator`, the miner's steps fixed and no
    /// longer than `miner_dt_s`, cruising too (for converged small-step references of the same model).
    pub fn set_stepping(&mut self, pipe_dt_s: f64, miner_dt_s: f64, integrator: Integrator) {
        self.pipe_dt_s = pipe_dt_s;
        self.miner_substeps = substeps(pipe_dt_s, miner_dt_s);
        self.adaptive = None;
        self.cruise_substeps = self.miner_substeps;
        self.integrator = integrator;
    }

    /// Whether the miner cruises under `track_command_m_s`: both tracks commanded alike and already within
    /// `CRUISE_SPEED_TOLERANCE_M_S` of it, so its step can be `solver.miner_cruise_dt_s`.
    fn cruising(&self, track_command_m_s: [f64; 2]) -> bool {
        track_command_m_s[0] == track_command_m_s[1]
            && self
                .miner
                .state
                .track_speed_m_s
                .iter()
                .all(|v| (v - track_command_m_s[0]).abs() <= CRUISE_SPEED_TOLERANCE_M_S)
    }

    /// The time since the start as steps × dt, s: exact where the running clock `time_s` has summed
    /// rounding (0.9999999999999999 after ten 0.1 s steps).
    pub fn elapsed_s(&self) -> f64 {
        self.steps as f64 * self.pipe_dt_s
    }

    /// One pipeline step with the track commands (left, right) and the ship's velocity command; returns
    /// what the miner's steps within it flagged.
    pub fn step(&mut self, track_command_m_s: [f64; 2], ship_command_m_s: [f64; 2]) -> Result<StepTally> {
        let cruising = self.cruising(track_command_m_s);
        self.cruising_steps += u64::from(cruising);
        let substeps = if cruising { self.cruise_substeps } else { self.miner_substeps };
        let miner_dt = self.pipe_dt_s / substeps as f64;
        let mut tally = StepTally::default();
        match self.adaptive {
            // TR-BDF2 adapts while cruising too: its steps grow to the longest there by themselves, and a
            // first-order cruise would leave the turn that follows to start from a first-order state.
            Some(control) if !cruising || self.miner.integrator == MinerIntegrator::TrBdf2 => {
                self.miner.advance(&self.floor, track_command_m_s, self.pipe_dt_s, &control, &mut tally)?
            }
            _ => {
                for _ in 0..substeps {
                    tally.add(&self.miner.step(&self.floor, track_command_m_s, miner_dt)?);
                }
            }
        }
        self.ship.advance(ship_command_m_s, self.pipe_dt_s);
        self.time_s += self.pipe_dt_s;
        self.steps += 1;
        let (top, top_velocity) = self.ship.hang_off(self.time_s);
        self.chain.top.point_m = top;
        self.chain.top.velocity_m_s = top_velocity;
        let (end, end_velocity) = self.attachment_world();
        if let Some(b) = self.chain.bottom.as_mut() {
            b.point_m = end;
            b.velocity_m_s = end_velocity;
        }
        self.chain.step(self.pipe_dt_s, self.integrator)?;
        self.refresh_hose_force();
        Ok(tally)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn system() -> CoupledSystem {
        let config = crate::test_support::paper_config();
        CoupledSystem::new(&config, [50.0, 0.0], 0.0, [0.0, 0.0], CurrentProfile::still()).unwrap()
    }

    #[test]
    fn force_on_the_miner_is_the_force_on_the_hose_end_reversed() {
        let mut s = system();
        for _ in 0..50 {
            s.step([0.3, 0.3], [0.3, 0.0]).unwrap();
            // The joint's force on the hose's last element, from the chain, against the miner's load.
            let on_hose_end = -s.chain.joint_forces().bottom_on_anchor_n;
            let on_miner = s.miner.external.unwrap().force_world_n;
            assert_eq!(on_miner + on_hose_end, Vector3::zeros());
        }
    }

    #[test]
    fn coupled_straight_run_stays_stable_and_the_hose_pulls_the_miner_up() {
        let mut s = system();
        let start_x = s.miner.state.position_m.x;
        for _ in 0..600 {
            s.step([0.3, 0.3], [0.3, 0.0]).unwrap();
        }
        let travelled = s.miner.state.position_m.x - start_x;
        assert!(travelled > 15.0, "{travelled}");
        let f = s.hose_force_body_n();
        assert!(f.z > 5e3 && f.z < 3e4, "vertical pull {f:?}");
        assert!(s.miner.state.position_m.y.abs() < 0.05, "stays on its line: {:?}", s.miner.state.position_m);
        // The pull really acts on the miner: the soil carries the weight in water less the hose's lift.
        let soil: f64 = s.miner.loads().tracks.iter().map(|t| t.load_n).sum();
        let expected = s.miner.params.submerged_weight_n - s.hose_force_world_n().z;
        assert!((soil / expected - 1.0).abs() < 0.01, "soil {soil} vs weight less lift {expected}");
    }
}
