//! The seafloor tracked miner (docs/model.md#miner-body, the paper's §2): one 6-DOF rigid body on two tracks
//! whose ground contact is cut into mesh elements, each carrying normal (7), shear (8)–(10) and side
//! bulldozing (12) forces, plus per-track compaction (11), front bulldozing (12) and internal resistance, and
//! hydrodynamic drag with added mass (13).
//!
//! Integration is linearly implicit in the velocities: the soil's shear forces depend on slip velocity
//! so steeply (about 2e7 N/(m/s) near the traction peak, a 3 ms time constant on a 52 t body) that an
//! explicit step would need ~1 ms. Each step assembles the analytic Jacobian of the generalized force
//! with respect to the generalized velocity and solves (M - dt K) du = dt F, then moves the pose with
//! the new velocity (semi-implicit Euler). Steady states are those of the force balance exactly.
//!
//! The files: [`params`] derives the miner's constants from the config; [`pose`] makes what a step's
//! assemblies share of its start pose; [`loads`] holds the load breakdowns and the soil laws on one mesh
//! element; [`assembly`] sums the elements, the tracks' resistances, drag, weight and the external load
//! into the generalized force; [`jacobian`] sums their velocity stiffnesses into ∂F/∂u; [`drive`] lags
//! the tracks behind their commands; [`integrator`] takes one implicit step (Newton with a line search,
//! halving on failure); [`adaptive`] sizes the steps to a local-error tolerance.

use nalgebra::{UnitQuaternion, Vector3, Vector6};

use crate::config::{MinerIntegrator, SystemConfig};
use crate::physics::Seafloor;

mod adaptive;
mod assembly;
mod drive;
mod integrator;
mod jacobian;
mod loads;
mod params;
mod pose;
#[cfg(test)]
mod tests;
mod tr_bdf2;

pub use self::adaptive::AdaptiveStep;
pub use self::loads::{ElementLoad, MinerLoads, TrackLoad};
pub use self::params::MinerParams;

use self::adaptive::StepHistory;
use self::pose::ElementPose;

/// Track index 0 is the left track (body +y), 1 the right.
pub const LEFT: usize = 0;
pub const RIGHT: usize = 1;

/// The miner's dynamic state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MinerState {
    /// Mass centre in the world frame, m.
    pub position_m: Vector3<f64>,
    /// Body-to-world rotation.
    pub orientation: UnitQuaternion<f64>,
    /// Mass-centre velocity in the world frame, m/s.
    pub velocity_m_s: Vector3<f64>,
    /// Angular velocity in the body frame, rad/s.
    pub angular_velocity_rad_s: Vector3<f64>,
    /// Sprocket-driven track speeds (left, right) after the drive's lag, m/s.
    pub track_speed_m_s: [f64; 2],
}

/// An external load (e.g. from the hose) at a body point, world-frame force.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PointLoad {
    pub force_world_n: Vector3<f64>,
    pub point_body_m: Vector3<f64>,
}

/// Result of one step, for flags in outputs.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepInfo {
    /// A commanded track speed was beyond the drive's limit and was clipped.
    pub command_clipped: bool,
    /// Newton iterations the implicit velocity update took.
    pub newton_iterations: usize,
    /// The update met its residual tolerance (a step that did not is still taken, and flagged).
    pub converged: bool,
    /// Implicit solves the step was split into (1 unless a solve needed halving).
    pub substeps: usize,
}

/// What a run of miner steps (between two output rows, or in one pipeline step) flagged.
#[derive(Debug, Default, Clone, Copy)]
pub struct StepTally {
    pub clipped: bool,
    pub iterations_max: usize,
    pub substeps_max: usize,
    pub unconverged: usize,
}

impl StepTally {
    pub fn add(&mut self, info: &StepInfo) {
        self.clipped |= info.command_clipped;
        self.iterations_max = self.iterations_max.max(info.newton_iterations);
        self.substeps_max = self.substeps_max.max(info.substeps);
        self.unconverged += usize::from(!info.converged);
    }
}

/// u = [v_world; ω_body], the velocities the implicit step solves for.
fn generalized_velocity(s: &MinerState) -> Vector6<f64> {
    let (v, w) = (s.velocity_m_s, s.angular_velocity_rad_s);
    Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z)
}

fn set_generalized_velocity(s: &mut MinerState, u: &Vector6<f64>) {
    s.velocity_m_s = u.fixed_rows::<3>(0).into_owned();
    s.angular_velocity_rad_s = u.fixed_rows::<3>(3).into_owned();
}

/// The miner: parameters, state, and the loads of its last step's solution (or placement).
#[derive(Debug, Clone)]
pub struct Miner {
    pub params: MinerParams,
    pub state: MinerState,
    pub current_m_s: Vector3<f64>,
    pub external: Option<PointLoad>,
    loads: MinerLoads,
    /// The allocation of the last step's `PoseTerms::elements`, reused.
    pose_buffer: Vec<ElementPose>,
    /// Loads buffers for the implicit step's other Newton starts (the step's start, the drive's guess), reused.
    spare_loads: [MinerLoads; 2],
    history: Option<StepHistory>,
    /// A start for the next implicit solve's Newton iterations besides the step's start (taken by it): tried
    /// first, and taken alone when its residual is under `TRUSTED_HINT_RESIDUAL_M_S`.
    newton_hint: Option<Vector6<f64>>,
    /// The step the next [`Miner::advance`] starts with, s (0 until the first).
    next_dt_s: f64,
    /// Steps [`Miner::advance`] took and redid (for benchmarks and tuning).
    pub adaptive_steps_accepted: u64,
    pub adaptive_steps_rejected: u64,
    /// The method of [`Miner::advance`]'s steps (`solver.miner_integrator`); [`Miner::step`] is backward Euler.
    pub integrator: MinerIntegrator,
    /// Implicit solves (Newton iterations' assemblies aside) and assemblies [`Miner::advance`]'s TR-BDF2
    /// steps made, rejected steps included (for benchmarks and tuning).
    pub tr_bdf2_solves: u64,
    pub tr_bdf2_assemblies: u64,
    /// Of those assemblies, the Newton starts'; and the Newton iterations (each a Jacobian and an LU).
    pub tr_bdf2_start_assemblies: u64,
    pub tr_bdf2_iterations: u64,
    /// The last TR-BDF2 step's end, the next one's first stage.
    tr_bdf2_end: Option<tr_bdf2::TrBdf2End>,
}

impl Miner {
    pub fn new(config: &SystemConfig) -> Self {
        let params = MinerParams::new(config);
        let state = MinerState {
            position_m: Vector3::zeros(),
            orientation: UnitQuaternion::identity(),
            velocity_m_s: Vector3::zeros(),
            angular_velocity_rad_s: Vector3::zeros(),
            track_speed_m_s: [0.0; 2],
        };
        let mut miner = Miner {
            params,
            state,
            current_m_s: Vector3::zeros(),
            external: None,
            loads: MinerLoads::default(),
            pose_buffer: Default::default(),
            spare_loads: Default::default(),
            history: None,
            newton_hint: None,
            next_dt_s: 0.0,
            adaptive_steps_accepted: 0,
            adaptive_steps_rejected: 0,
            integrator: config.solver.miner_integrator,
            tr_bdf2_solves: 0,
            tr_bdf2_assemblies: 0,
            tr_bdf2_start_assemblies: 0,
            tr_bdf2_iterations: 0,
            tr_bdf2_end: None,
        };
        miner.place_at_rest(&Seafloor::flat_at_depth(config.water.depth_m), 0.0, 0.0, 0.0);
        miner
    }

    /// Puts the miner level at (x, y) with heading `yaw_rad`, at the closed-form static sinkage, at rest.
    pub fn place_at_rest(&mut self, floor: &Seafloor, x_m: f64, y_m: f64, yaw_rad: f64) {
        let z = floor.height_at(x_m, y_m) - self.params.track_bottom_z_m - self.params.static_sinkage_m();
        self.state = MinerState {
            position_m: Vector3::new(x_m, y_m, z),
            orientation: UnitQuaternion::from_euler_angles(0.0, 0.0, yaw_rad),
            velocity_m_s: Vector3::zeros(),
            angular_velocity_rad_s: Vector3::zeros(),
            track_speed_m_s: [0.0; 2],
        };
        self.loads = self.evaluate(floor);
    }

    /// The loads of the last step (or placement).
    pub fn loads(&self) -> &MinerLoads {
        &self.loads
    }

    /// Loads at the current state, without stepping.
    pub fn evaluate(&self, floor: &Seafloor) -> MinerLoads {
        let mut loads = MinerLoads::default();
        let pose = self.pose_terms(floor, Default::default());
        self.assemble(&pose, &mut loads);
        loads
    }
}
