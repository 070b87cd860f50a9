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

use nalgebra::{Matrix3, Matrix6, UnitQuaternion, Vector3, Vector6};

use crate::config::SystemConfig;
use crate::error::{Error, Result};
use crate::physics::{grouser_arccot, Seafloor, Sediment};

/// Track index 0 is the left track (body +y), 1 the right.
pub const LEFT: usize = 0;
pub const RIGHT: usize = 1;

/// Constants of the miner derived once from the configuration.
#[derive(Debug, Clone)]
pub struct MinerParams {
    pub mass_air_kg: f64,
    /// Mass in air plus added mass: the translational inertia.
    pub inertial_mass_kg: f64,
    /// Weight in water (mass in water times g), N.
    pub submerged_weight_n: f64,
    /// Principal moments of inertia about body x, y, z at the mass centre, kg m².
    pub inertia_kg_m2: Vector3<f64>,
    pub track_width_m: f64,
    pub contact_length_m: f64,
    pub grouser_height_m: f64,
    pub elements_per_track: usize,
    pub element_length_m: f64,
    pub element_area_m2: f64,
    /// Element centres along body x, from rear to front, m.
    pub element_s_m: Vec<f64>,
    pub contact_rear_s_m: f64,
    pub contact_front_s_m: f64,
    /// Track centre-lines along body y (left, right), m.
    pub track_y_m: [f64; 2],
    /// Track bottom along body z, m (negative: below the mass centre).
    pub track_bottom_z_m: f64,
    pub road_wheels_per_track: u32,
    pub track_pitch_m: f64,
    pub road_wheel_diameter_m: f64,
    pub internal_resistance_coefficient: f64,
    /// ½ C_d ρ_w A for the body x, y, z axes, kg/m.
    pub drag_factor_kg_m: Vector3<f64>,
    pub drive_time_constant_s: f64,
    pub drive_max_speed_m_s: f64,
    pub drive_max_acceleration_m_s2: f64,
    pub sediment: Sediment,
    /// Constants of the soil laws for this track geometry, computed once (each was a transcendental call
    /// per element or track in every assembly).
    pub grouser_arccot: f64,
    /// ∂(grouser bracket)/∂F_n of (10): (2/π) tan φ (h/b) arccot(h/b).
    pub grouser_per_normal: f64,
    pub compaction_lead: f64,
}

impl MinerParams {
    /// The point `s_m` along track `track`'s line (the bottom of its centre line), body frame, m: where
    /// its elements, contact centre and levers sit.
    pub fn track_point_m(&self, track: usize, s_m: f64) -> Vector3<f64> {
        Vector3::new(s_m, self.track_y_m[track], self.track_bottom_z_m)
    }

    /// The contact's centre along a track, where its resistances act, m.
    pub fn contact_centre_s_m(&self) -> f64 {
        0.5 * (self.contact_rear_s_m + self.contact_front_s_m)
    }

    pub fn new(config: &SystemConfig) -> Self {
        let m = &config.miner;
        let w = &config.water;
        let displaced_volume_m3 = (m.mass_air_kg - m.mass_water_kg) / w.density_kg_m3;
        let added_mass_kg = m.added_mass_coefficient * w.density_kg_m3 * displaced_volume_m3;
        let inertial_mass_kg = m.mass_air_kg + added_mass_kg;
        let (l, b, h) = (m.length_m, m.width_m, m.height_m);
        let box_inertia = Vector3::new(b * b + h * h, l * l + h * h, l * l + b * b) * (inertial_mass_kg / 12.0);
        let n = m.elements_per_track as usize;
        let dx = m.contact_length_m / n as f64;
        let rear = -m.cg_from_contact_rear_m;
        let element_s_m = (0..n).map(|i| rear + (i as f64 + 0.5) * dx).collect();
        // cg_from_side is measured from the right side, so the mass centre sits this far left of the middle.
        let cg_left_of_middle = m.cg_from_side_m - 0.5 * m.width_m;
        let half = 0.5 * m.track_spacing_m;
        let drag_area = Vector3::new(b * h, l * h, l * b);
        let sediment = Sediment::new(&config.sediment, w);
        let grouser_arccot = grouser_arccot(m.grouser_height_m, m.track_width_m);
        let grouser_per_normal =
            sediment.grouser_bracket_with_arccot_n(0.0, m.grouser_height_m, m.track_width_m, grouser_arccot, 1.0);
        let compaction_lead = sediment.compaction_lead(m.track_width_m);
        MinerParams {
            mass_air_kg: m.mass_air_kg,
            inertial_mass_kg,
            submerged_weight_n: m.mass_water_kg * w.gravity_m_s2,
            inertia_kg_m2: box_inertia,
            track_width_m: m.track_width_m,
            contact_length_m: m.contact_length_m,
            grouser_height_m: m.grouser_height_m,
            elements_per_track: n,
            element_length_m: dx,
            element_area_m2: dx * m.track_width_m,
            element_s_m,
            contact_rear_s_m: rear,
            contact_front_s_m: rear + m.contact_length_m,
            track_y_m: [half - cg_left_of_middle, -half - cg_left_of_middle],
            track_bottom_z_m: -m.cg_above_track_bottom_m,
            road_wheels_per_track: m.road_wheels_per_track,
            track_pitch_m: m.track_pitch_m,
            road_wheel_diameter_m: m.road_wheel_diameter_m,
            internal_resistance_coefficient: m.internal_resistance_coefficient,
            drag_factor_kg_m: drag_area * (0.5 * m.drag_coefficient * w.density_kg_m3),
            drive_time_constant_s: m.drive.time_constant_s,
            drive_max_speed_m_s: m.drive.max_speed_m_s,
            drive_max_acceleration_m_s2: m.drive.max_acceleration_m_s2,
            sediment,
            grouser_arccot,
            grouser_per_normal,
            compaction_lead,
        }
    }

    /// Diagonal of the generalized mass for u = [v_world; ω_body].
    pub fn generalized_mass(&self) -> Vector6<f64> {
        let (m, i) = (self.inertial_mass_kg, self.inertia_kg_m2);
        Vector6::new(m, m, m, i.x, i.y, i.z)
    }

    /// Closed-form sinkage of a level miner on flat ground with uniform pressure:
    /// z₀ = (W / (2 D L₁ (k_c/D + k_φ)))^(1/n).
    pub fn static_sinkage_m(&self) -> f64 {
        let pressure = self.submerged_weight_n / (2.0 * self.track_width_m * self.contact_length_m);
        self.sediment.sinkage_for_pressure(pressure, self.track_width_m)
    }
}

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

/// Loads on one mesh element, in the element's ground frame (longitudinal along the track's heading
/// projected on the ground, lateral to its left, normal along the terrain normal), N.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ElementLoad {
    pub s_m: f64,
    /// Seafloor height minus element bottom height; negative when out of contact, m.
    pub sinkage_m: f64,
    pub normal_n: f64,
    /// Shear (8) along the track, grouser term excluded.
    pub longitudinal_n: f64,
    /// Shear (9) across the track.
    pub lateral_n: f64,
    /// Grouser side shear (10), along the track.
    pub grouser_n: f64,
    /// Side bulldozing (12) across the track.
    pub side_bulldozing_n: f64,
}

/// What one track does, summed over its elements.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TrackLoad {
    /// Whole longitudinal traction: shear plus grouser side shear, N.
    pub thrust_n: f64,
    /// Sum of element normal forces, N.
    pub load_n: f64,
    pub compaction_n: f64,
    pub front_bulldozing_n: f64,
    pub internal_n: f64,
    /// Ground speed of the track's contact centre along the track, m/s.
    pub ground_speed_m_s: f64,
    /// 1 - ground speed / track speed (0 while the track stands).
    pub slip: f64,
}

/// A force breakdown of one evaluation, for outputs, tests and plots.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MinerLoads {
    pub tracks: [TrackLoad; 2],
    /// Elements of the left track then the right, each from rear to front.
    pub elements: Vec<ElementLoad>,
    /// Hydrodynamic drag in the body frame, N.
    pub drag_body_n: Vector3<f64>,
    /// Compaction + bulldozing + internal resistance + longitudinal drag, as a positive number when it
    /// opposes forward travel, N.
    pub resistance_total_n: f64,
    /// Power of the compaction, bulldozing (front and side) and internal resistances on the body's
    /// ground motion, plus that of drag on its motion through the water, W: never positive, since a
    /// resistance only takes energy out of the motion.
    pub resistance_power_w: f64,
    /// Mean sinkage of the elements in contact, m (0 with none).
    pub mean_sinkage_m: f64,
    pub elements_in_contact: usize,
}

/// An external load (e.g. from the hose) at a body point, world-frame force.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PointLoad {
    pub force_world_n: Vector3<f64>,
    pub point_body_m: Vector3<f64>,
}

/// Generalized force on u = [v_world; ω_body], and what its Jacobian ∂F/∂u is made from.
///
/// The Jacobian is made only when Newton's method asks for it (`jacobian`): the losing Newton starts and a
/// line search's rejected trials never use theirs (about half of all assemblies under changing commands,
/// before a close extrapolation was taken alone), and the 6×6 (then each point's frame change and lever;
/// now per track, see [`TrackStiffness`]) was half of an assembly.
struct Assembly {
    force: Vector6<f64>,
    stiffness: StiffnessTerms,
}

/// What an assembly needs of the pose alone. Every assembly of one implicit step (the extrapolation, the
/// start, the guess, each Newton iterate and line-search trial) is at the step's start pose, since only
/// the velocities are solved for, so these are made once per step: they were the rotation, the ground
/// frame and, per element, the world point, its sinkage and the Bekker pressure's `powf`, repeated with
/// each of the step's assemblies.
struct PoseTerms {
    rotation: Matrix3<f64>,
    frame: [Vector3<f64>; 3],
    basis: Matrix3<f64>,
    basis_t: Matrix3<f64>,
    /// Rᵀ `basis`: a ground-frame force in the body frame.
    body_from_ground: Matrix3<f64>,
    /// Per element, the left track's then the right's, in `element_s_m` order.
    elements: Vec<ElementPose>,
    /// A track element's [`point_lever`] is affine in its distance s along the track, `track_levers` +
    /// s `lever_per_s_m` (each track's points share y and z), so a track's stiffness needs only the sums
    /// of its points' k, s k and s² k ([`TrackStiffness`]).
    track_levers: [Matrix3<f64>; 2],
    lever_per_s_m: Matrix3<f64>,
    /// The [`point_lever`]s of each track's contact centre, the mass centre and the external load's point.
    mid_levers: [Matrix3<f64>; 2],
    centre_lever: Matrix3<f64>,
    external_lever: Option<Matrix3<f64>>,
}

#[derive(Debug, Clone, Copy)]
struct ElementPose {
    sinkage_m: f64,
    /// The static part of the normal force (7), sinkage only: Bekker's pressure times the area, N.
    static_normal_n: f64,
    /// Side bulldozing's blade force before its sign (12), N.
    blade_n: f64,
}

/// ∂f/∂v_point of one point load, in the frame it was computed in (the track elements' are summed in
/// [`TrackStiffness`]).
#[derive(Clone, Copy)]
enum PointStiffness {
    /// In the body frame: R k Rᵀ in the world.
    Body(Matrix3<f64>),
    World(Matrix3<f64>),
}

/// A track's elements' ground-frame stiffnesses k (∂f/∂v_point), summed plain and weighted by each
/// element's distance s along the track and its square: with the lever L(s) = A + s B
/// ([`PoseTerms::track_levers`]), Σ Lᵀ k L = Aᵀ(K₀A + K₁B) + Bᵀ(K₁A + K₂B) and likewise for the other
/// blocks, so an element costs three 3×3 sums instead of two frame changes and three lever products
/// (those were most of the miner's Jacobian, itself a sixth of a step under changing commands).
///
/// Units: `k` N·s/m, `s_k` N·s, `s2_k` N·s·m.
#[derive(Clone, Copy)]
struct TrackStiffness {
    k: Matrix3<f64>,
    s_k: Matrix3<f64>,
    s2_k: Matrix3<f64>,
}

impl TrackStiffness {
    fn zeros() -> Self {
        TrackStiffness { k: Matrix3::zeros(), s_k: Matrix3::zeros(), s2_k: Matrix3::zeros() }
    }

    fn add(&mut self, s_m: f64, k_local: &Matrix3<f64>) {
        let s_k = k_local * s_m;
        self.k += k_local;
        self.s_k += s_k;
        self.s2_k += s_k * s_m;
    }

    /// The track's elements' share of ∂F/∂u.
    fn jacobian(&self, pose: &PoseTerms, track: usize) -> Matrix6<f64> {
        let world = |k: &Matrix3<f64>| pose.basis * k * pose.basis_t;
        let (k0, k1, k2) = (world(&self.k), world(&self.s_k), world(&self.s2_k));
        let (a, b) = (&pose.track_levers[track], &pose.lever_per_s_m);
        let top_right = k0 * a + k1 * b;
        let bottom_left = a.transpose() * k0 + b.transpose() * k1;
        let bottom_right = a.transpose() * top_right + b.transpose() * (k1 * a + k2 * b);
        let mut jacobian = Matrix6::zeros();
        jacobian.fixed_view_mut::<3, 3>(0, 0).copy_from(&k0);
        jacobian.fixed_view_mut::<3, 3>(0, 3).copy_from(&top_right);
        jacobian.fixed_view_mut::<3, 3>(3, 0).copy_from(&bottom_left);
        jacobian.fixed_view_mut::<3, 3>(3, 3).copy_from(&bottom_right);
        jacobian
    }
}

/// The loads' stiffnesses, in the order the 6×6 sums them: each track's elements and then its contact
/// centre (its resistances), the two tracks added, then the body's own points (drag, the external load).
struct StiffnessTerms {
    tracks: [TrackStiffness; 2],
    mid: [PointStiffness; 2],
    centre: PointStiffness,
    /// Only where there is an external load.
    external: Option<PointStiffness>,
}

impl StiffnessTerms {
    /// ∂F/∂u: each track summed on its own and the two added, then the body's points (as the force).
    fn jacobian(&self, pose: &PoseTerms) -> Matrix6<f64> {
        let world = |k: &PointStiffness| match k {
            PointStiffness::Body(k) => pose.rotation * k * pose.rotation.transpose(),
            PointStiffness::World(k) => *k,
        };
        let per_track = [LEFT, RIGHT].map(|track| {
            let mut sum = self.tracks[track].jacobian(pose, track);
            add_point_stiffness(&mut sum, &pose.mid_levers[track], &world(&self.mid[track]));
            sum
        });
        let mut total = per_track[LEFT] + per_track[RIGHT];
        add_point_stiffness(&mut total, &pose.centre_lever, &world(&self.centre));
        if let (Some(k), Some(lever)) = (&self.external, &pose.external_lever) {
            add_point_stiffness(&mut total, lever, &world(k));
        }
        total
    }
}

/// ∂v_point/∂ω of body point `r`: v_point = v + R (ω × r) = [I, -R [r]×] u, and the transpose of
/// [I, -R [r]×] maps the point's force to [f; r × Rᵀ f].
fn point_lever(rotation: &Matrix3<f64>, r: &Vector3<f64>) -> Matrix3<f64> {
    -rotation * r.cross_matrix()
}

/// Adds the velocity Jacobian `k_world` (∂f/∂v_point) of a force at the body point of `b_rot`
/// ([`point_lever`]) to ∂F/∂u.
fn add_point_stiffness(jacobian: &mut Matrix6<f64>, b_rot: &Matrix3<f64>, k_world: &Matrix3<f64>) {
    let k_v = k_world;
    let k_w = k_world * b_rot;
    let top_left = k_v;
    let top_right = k_w;
    let bottom_left = b_rot.transpose() * k_v;
    let bottom_right = b_rot.transpose() * k_w;
    jacobian.fixed_view_mut::<3, 3>(0, 0).add_assign(top_left);
    jacobian.fixed_view_mut::<3, 3>(0, 3).add_assign(&top_right);
    jacobian.fixed_view_mut::<3, 3>(3, 0).add_assign(&bottom_left);
    jacobian.fixed_view_mut::<3, 3>(3, 3).add_assign(&bottom_right);
}

/// Adds a world force acting at body point `r` to the generalized force [f; r × Rᵀ f].
fn add_point_force(force: &mut Vector6<f64>, rotation: &Matrix3<f64>, r: &Vector3<f64>, f_world: &Vector3<f64>) {
    let f_body = rotation.transpose() * f_world;
    let torque = r.cross(&f_body);
    force[0] += f_world.x;
    force[1] += f_world.y;
    force[2] += f_world.z;
    force[3] += torque.x;
    force[4] += torque.y;
    force[5] += torque.z;
}

use std::ops::AddAssign;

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

/// Newton stops when the velocity correction is below this, m/s (or rad/s), and takes that correction
/// without evaluating the loads again. The error left is the next correction, a small fraction of this one
/// where Newton converges quadratically. 3e-5 is the default step tolerance of the coupled miner's adaptive
/// steps (`solver.miner_step_tolerance_m_s` in configs/system/paper.toml), but it does not follow that key:
/// a config with a tighter step tolerance keeps this one.
/// At 1e-5 nearly every step needed a second evaluation: its extrapolated start is off by about the step's
/// local error, 1-5e-5 (issue 13: 6.0 % of mode I's instructions and 8.3 % under random actions). Under the
/// baseline with the start moved 0.5-10 mm sideways, 0 of 12 runs spun at the first turn in mode I and in
/// mode II at 3e-5, as at 1e-5; at 1e-4, 1 of 12 spun in mode I (`examples/mode_i_sensitivity.rs`).
const NEWTON_TOLERANCE_M_S: f64 = 3e-5;
/// A step whose residual is above this after the last iteration is flagged as not converged.
const NEWTON_RESIDUAL_ACCEPT_M_S: f64 = 1e-5;
const MAX_NEWTON_ITERATIONS: usize = 12;
/// An extrapolated Newton start ([`Miner::advance`]) whose residual is below this in every component, m/s
/// (rad/s for the turn rates), is taken without evaluating the step's start and the drive's guess beside
/// it. Ten Newton tolerances: of the steps whose extrapolation was this close, one of the other two was
/// closer still in 56 of 11,950 (mode I's first 750 s under the baseline) and 16 of 13,713 (120 s of random
/// commands held 1 s each), while those two evaluations in such steps were 27 % and 39 % of all the miner's
/// load evaluations. At 3e-4, 194 of 14,607 steps of mode I had a closer start.
const TRUSTED_HINT_RESIDUAL_M_S: f64 = 1e-4;
const MIN_LINE_SEARCH_FRACTION: f64 = 1.0 / 64.0;
const MAX_STEP_HALVINGS: u32 = 4;

fn generalized_velocity(s: &MinerState) -> Vector6<f64> {
    let (v, w) = (s.velocity_m_s, s.angular_velocity_rad_s);
    Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z)
}

fn set_generalized_velocity(s: &mut MinerState, u: &Vector6<f64>) {
    s.velocity_m_s = u.fixed_rows::<3>(0).into_owned();
    s.angular_velocity_rad_s = u.fixed_rows::<3>(3).into_owned();
}

/// Steps of varying length over an interval ([`Miner::advance`]): each backward-Euler step's local error
/// is estimated from how far its velocities land from the straight extrapolation of the step before, and
/// the next step is sized to keep that estimate under `tolerance_m_s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveStep {
    pub min_dt_s: f64,
    pub max_dt_s: f64,
    /// Largest accepted local error of a step: of the mass centre's velocity, m/s, and of the angular
    /// velocity times `ADAPTIVE_LEVER_M` (a point at the tracks' edge).
    pub tolerance_m_s: f64,
}

impl AdaptiveStep {
    /// The coupled miner's adaptive steps of `[solver]`, or None when its tolerance is 0 (fixed steps).
    pub fn from_solver(solver: &crate::config::SolverConfig) -> Option<Self> {
        (solver.miner_step_tolerance_m_s > 0.0).then_some(AdaptiveStep {
            min_dt_s: solver.miner_min_dt_s.unwrap_or(solver.dt_s),
            max_dt_s: solver.miner_cruise_dt_s,
            tolerance_m_s: solver.miner_step_tolerance_m_s,
        })
    }
}

/// The lever that turns an angular velocity error into a point velocity error in the adaptive step's
/// measure, m: about the distance from the mass centre to a track's edge.
const ADAPTIVE_LEVER_M: f64 = 2.0;

/// The last accepted step of [`Miner::advance`]: what the next one's error estimate extrapolates.
#[derive(Debug, Clone, Copy, PartialEq)]
struct StepHistory {
    /// The velocities the step ended with: a history is only used from exactly these (a state set by
    /// hand, a placement or a fixed step in between make it stale).
    velocity_end: Vector6<f64>,
    /// The step's change of the velocities.
    velocity_change: Vector6<f64>,
    dt_s: f64,
    /// The external load during the step: the hose's force changes between pipeline steps, a jump in
    /// acceleration that the extrapolation takes into account instead of reading it as an error.
    external: Option<PointLoad>,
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

    /// Advances by `dt_s` with the commanded track speeds (left, right).
    ///
    /// Backward Euler in the velocities at the current pose, solved by Newton's method with a
    /// backtracking line search, then the pose moved with the new velocities. One linearised step is not
    /// enough: the traction saturates within a 1 % change of slip, so a single step from a steep slope
    /// lands past the peak and the next one swings back (seen as ±45 kN step-to-step chatter when braking).
    /// At crawling speeds the traction's slope grows as 1/speed; a step whose Newton solve does not
    /// converge is redone as two half steps (down to 1/16 of `dt_s`), so the result never rests on an
    /// unconverged solve unless even that fails, which `StepInfo::converged` reports.
    pub fn step(&mut self, floor: &Seafloor, command_m_s: [f64; 2], dt_s: f64) -> Result<StepInfo> {
        let mut info = StepInfo::default();
        self.step_with_halving(floor, command_m_s, dt_s, 0, &mut info)?;
        self.check_finite()?;
        Ok(info)
    }

    /// Advances by `duration_s` in backward-Euler steps (each as [`Self::step`]) of between
    /// `control.min_dt_s` and `control.max_dt_s`, each kept within `control.tolerance_m_s` of local
    /// error; the steps end exactly at `duration_s`. A step whose estimate is over the tolerance is redone
    /// shorter, down to `min_dt_s`, which is always taken. The first step after a placement, a state set
    /// by hand or a fixed step has nothing to extrapolate: it is `min_dt_s` long.
    ///
    /// The estimate: backward Euler's local error is −h²/2 u'' to leading order; the velocities at the
    /// end of a step of h land (h² + h h₋)/2 u'' from the straight extrapolation of the step before
    /// (length h₋), so the error is h/(h + h₋) times that distance. The extrapolation adds the change of
    /// the external load since that step (the hose's force changes between pipeline steps: an exact jump
    /// in acceleration, not an error), and it is one of the starts Newton's iterations may take.
    pub fn advance(&mut self, floor: &Seafloor, command_m_s: [f64; 2], duration_s: f64, control: &AdaptiveStep, tally: &mut StepTally) -> Result<()> {
        let mut elapsed = 0.0;
        let end = duration_s * (1.0 - 1e-12);
        while elapsed < end {
            let start_velocity = generalized_velocity(&self.state);
            let history = self.history.filter(|h| h.velocity_end == start_velocity);
            let planned = if history.is_some() { self.next_dt_s.clamp(control.min_dt_s, control.max_dt_s) } else { control.min_dt_s };
            // Equal steps over what is left, none longer than planned, so the last one is not a sliver.
            let remaining = duration_s - elapsed;
            let dt = remaining / (remaining / planned - 1e-9).ceil().max(1.0);
            let before = self.state;
            let predicted = history.map(|h| {
                let mut jump = Vector6::zeros();
                let rotation = *before.orientation.to_rotation_matrix().matrix();
                if let Some(e) = &self.external {
                    add_point_force(&mut jump, &rotation, &e.point_body_m, &e.force_world_n);
                }
                if let Some(e) = &h.external {
                    add_point_force(&mut jump, &rotation, &e.point_body_m, &(-e.force_world_n));
                }
                start_velocity + h.velocity_change * (dt / h.dt_s) + jump.component_div(&self.params.generalized_mass()) * dt
            });
            self.newton_hint = predicted;
            let outcome = self.step(floor, command_m_s, dt);
            self.newton_hint = None;
            let info = outcome?;
            let end_velocity = generalized_velocity(&self.state);
            let error_ratio = history.zip(predicted).map_or(0.0, |(h, predicted)| {
                let error = (end_velocity - predicted) * (dt / (dt + h.dt_s));
                error.fixed_rows::<3>(0).amax().max(ADAPTIVE_LEVER_M * error.fixed_rows::<3>(3).amax()) / control.tolerance_m_s
            });
            // Backward Euler's local error grows as h²: the step that meets the tolerance with a 0.9 margin.
            let resize = 0.9 / error_ratio.max(1e-12).sqrt();
            if error_ratio > 1.0 && dt > control.min_dt_s * (1.0 + 1e-9) {
                self.state = before;
                self.adaptive_steps_rejected += 1;
                self.next_dt_s = (dt * resize.max(0.2)).max(control.min_dt_s);
                continue;
            }
            self.adaptive_steps_accepted += 1;
            tally.add(&info);
            elapsed += dt;
            self.history =
                Some(StepHistory { velocity_end: end_velocity, velocity_change: end_velocity - start_velocity, dt_s: dt, external: self.external });
            self.next_dt_s = (dt * resize.min(2.0)).clamp(control.min_dt_s, control.max_dt_s);
        }
        Ok(())
    }

    fn step_with_halving(
        &mut self,
        floor: &Seafloor,
        command_m_s: [f64; 2],
        dt_s: f64,
        depth: u32,
        info: &mut StepInfo,
    ) -> Result<()> {
        let before = self.state;
        let outcome = self.implicit_step(floor, command_m_s, dt_s)?;
        info.command_clipped |= outcome.command_clipped;
        info.newton_iterations += outcome.newton_iterations;
        if outcome.converged || depth >= MAX_STEP_HALVINGS {
            info.converged = outcome.converged;
            info.substeps += 1;
            return Ok(());
        }
        self.state = before;
        self.step_with_halving(floor, command_m_s, 0.5 * dt_s, depth + 1, info)?;
        self.step_with_halving(floor, command_m_s, 0.5 * dt_s, depth + 1, info)
    }

    fn implicit_step(&mut self, floor: &Seafloor, command_m_s: [f64; 2], dt_s: f64) -> Result<StepInfo> {
        let track_speed_before = self.state.track_speed_m_s;
        let mut info = self.advance_drive(command_m_s, dt_s);
        let mass = self.params.generalized_mass();
        let start = self.state;
        let u_start = generalized_velocity(&start);
        let omega = start.angular_velocity_rad_s;
        let gyroscopic = -omega.cross(&self.params.inertia_kg_m2.component_mul(&omega));
        let gyroscopic = Vector6::new(0.0, 0.0, 0.0, gyroscopic.x, gyroscopic.y, gyroscopic.z);

        let mut loads = std::mem::take(&mut self.loads);
        // Residual G(u) = M (u - u_n) - dt (F(u) + gyro), measured as a velocity, M⁻¹ G.
        let residual = |u: &Vector6<f64>, assembly: &Assembly| {
            (mass.component_mul(&(u - u_start)) - (assembly.force + gyroscopic) * dt_s).component_div(&mass)
        };
        let buffer = std::mem::take(&mut self.pose_buffer);
        let pose = self.pose_terms(floor, buffer);
        // The adaptive steps' extrapolation (`advance`), without which the longer steps started further from
        // the solution and took more iterations and line-search trials. It comes first: where every component
        // of its residual is under `TRUSTED_HINT_RESIDUAL_M_S`, the step's start and the drive's guess are not
        // evaluated.
        let hinted = self.newton_hint.take().map(|hint| {
            set_generalized_velocity(&mut self.state, &hint);
            let hint_assembly = self.assemble(&pose, &mut loads);
            let hint_g = residual(&hint, &hint_assembly);
            (hint, hint_assembly, hint_g)
        });
        let (mut u, mut assembly, mut g) = match hinted {
            // Every component compared, so a NaN in the residual (which `amax` can skip) is never trusted.
            Some(trusted) if trusted.2.iter().all(|r| r.abs() < TRUSTED_HINT_RESIDUAL_M_S) => trusted,
            untrusted => {
                // Each start is evaluated into its own loads, and the step keeps the winner's: where Newton's
                // first correction is already below the tolerance, they are the loads the step ends with.
                let [mut start_loads, mut guess_loads] = std::mem::take(&mut self.spare_loads);
                set_generalized_velocity(&mut self.state, &u_start);
                let start_assembly = self.assemble(&pose, &mut start_loads);
                let start_g = residual(&u_start, &start_assembly);
                let mut best = (u_start, start_assembly, start_g);
                let mut best_loads = &mut start_loads;
                // Where the drive changed speed, a body that keeps its slip follows it: start Newton there if
                // that is closer, so it begins on the rising side of the traction hump rather than past the peak.
                let change = [
                    self.state.track_speed_m_s[LEFT] - track_speed_before[LEFT],
                    self.state.track_speed_m_s[RIGHT] - track_speed_before[RIGHT],
                ];
                if change != [0.0, 0.0] {
                    let rotation = start.orientation.to_rotation_matrix();
                    let forward = rotation * Vector3::x();
                    let spacing = self.params.track_y_m[LEFT] - self.params.track_y_m[RIGHT];
                    let mut guess = u_start;
                    let dv = forward * (0.5 * (change[LEFT] + change[RIGHT]));
                    guess[0] += dv.x;
                    guess[1] += dv.y;
                    guess[2] += dv.z;
                    guess[5] += (change[RIGHT] - change[LEFT]) / spacing;
                    set_generalized_velocity(&mut self.state, &guess);
                    let guess_assembly = self.assemble(&pose, &mut guess_loads);
                    let guess_g = residual(&guess, &guess_assembly);
                    if guess_g.norm() < best.2.norm() {
                        best = (guess, guess_assembly, guess_g);
                        best_loads = &mut guess_loads;
                    }
                }
                // `loads` holds the hint's, if there was one.
                match untrusted {
                    Some(hint) if hint.2.norm() < best.2.norm() => best = hint,
                    _ => std::mem::swap(&mut loads, best_loads),
                }
                self.spare_loads = [start_loads, guess_loads];
                best
            }
        };
        // At least one Newton step, so even forces too small to matter for convergence act on the body.
        let mut converged = false;
        let mut singular = false;
        let mut iterations = 0;
        while iterations < MAX_NEWTON_ITERATIONS {
            iterations += 1;
            let mut system = -assembly.stiffness.jacobian(&pose) * dt_s;
            for i in 0..6 {
                system[(i, i)] += mass[i];
            }
            let rhs = -g.component_mul(&mass);
            let Some(du) = system.lu().solve(&rhs) else {
                singular = true;
                break;
            };
            if du.amax() < NEWTON_TOLERANCE_M_S {
                // So small a correction is exact to first order: take it without re-evaluating.
                u += du;
                converged = true;
                break;
            }
            let mut fraction = 1.0;
            loop {
                let trial = u + du * fraction;
                set_generalized_velocity(&mut self.state, &trial);
                let trial_assembly = self.assemble(&pose, &mut loads);
                let trial_g = residual(&trial, &trial_assembly);
                if trial_g.norm() < g.norm() || fraction <= MIN_LINE_SEARCH_FRACTION {
                    (u, assembly, g) = (trial, trial_assembly, trial_g);
                    break;
                }
                fraction *= 0.5;
            }
        }
        // The loads and the pose buffer go back whatever the outcome: taken for the step, they would be lost
        // with an error, and `loads()` would read empty after it.
        self.loads = loads;
        self.pose_buffer = pose.elements;
        if singular {
            return Err(Error::Simulation(format!(
                "miner: the implicit step matrix is singular in a step of {dt_s} s at position {:?} m",
                start.position_m.as_slice()
            )));
        }
        info.newton_iterations = iterations;
        info.converged = converged || g.amax() < NEWTON_RESIDUAL_ACCEPT_M_S;

        let s = &mut self.state;
        *s = MinerState { track_speed_m_s: s.track_speed_m_s, ..start };
        set_generalized_velocity(s, &u);
        s.position_m += s.velocity_m_s * dt_s;
        s.orientation = crate::math::turned_by(&s.orientation, &(s.angular_velocity_rad_s * dt_s));
        Ok(info)
    }

    fn check_finite(&self) -> Result<()> {
        let s = &self.state;
        let finite = s.position_m.iter().all(|v| v.is_finite())
            && s.velocity_m_s.iter().all(|v| v.is_finite())
            && s.angular_velocity_rad_s.iter().all(|v| v.is_finite())
            && s.orientation.coords.iter().all(|v| v.is_finite());
        // A tracked vehicle doing 50 m/s or spinning at 10 rad/s has left the model's domain.
        let runaway = s.velocity_m_s.norm() > 50.0 || s.angular_velocity_rad_s.norm() > 10.0;
        if !finite || runaway {
            return Err(Error::Simulation(format!(
                "miner state blew up (position {:?} m, velocity {:?} m/s, angular velocity {:?} rad/s)",
                s.position_m.as_slice(),
                s.velocity_m_s.as_slice(),
                s.angular_velocity_rad_s.as_slice()
            )));
        }
        Ok(())
    }

    /// First-order lag towards the clipped command, then the acceleration limit; exact for the lag.
    fn advance_drive(&mut self, command_m_s: [f64; 2], dt_s: f64) -> StepInfo {
        let p = &self.params;
        let mut info = StepInfo::default();
        let blend = if p.drive_time_constant_s > 0.0 { 1.0 - (-dt_s / p.drive_time_constant_s).exp() } else { 1.0 };
        let max_change = p.drive_max_acceleration_m_s2 * dt_s;
        for (speed, &command) in self.state.track_speed_m_s.iter_mut().zip(command_m_s.iter()) {
            let target = command.clamp(-p.drive_max_speed_m_s, p.drive_max_speed_m_s);
            info.command_clipped |= target != command;
            let change = ((target - *speed) * blend).clamp(-max_change, max_change);
            *speed += change;
        }
        info
    }

    /// The pose's share of the assemblies at the current pose, with `elements` the last step's allocation.
    fn pose_terms(&self, floor: &Seafloor, mut elements: Vec<ElementPose>) -> PoseTerms {
        let p = &self.params;
        let s = &self.state;
        let rotation = *s.orientation.to_rotation_matrix().matrix();
        let body_forward = rotation.column(0).into_owned();
        // The seafloor is one plane, so every element and track centre shares one ground frame: one
        // normalisation and two 3x3 products a step instead of per element and assembly.
        let frame = ground_frame(&body_forward, &floor.normal());
        let basis = Matrix3::from_columns(&frame);
        let basis_t = basis.transpose();
        elements.clear();
        for track in [LEFT, RIGHT] {
            for &s_m in &p.element_s_m {
                let r = p.track_point_m(track, s_m);
                let world_point = s.position_m + rotation * r;
                let sinkage_m = floor.height_at(world_point.x, world_point.y) - world_point.z;
                let (static_normal_n, blade_n) = if sinkage_m > 0.0 {
                    (
                        p.sediment.pressure_pa(sinkage_m, p.track_width_m) * p.element_area_m2,
                        p.element_length_m * p.sediment.bulldozing_per_width_n_m(sinkage_m),
                    )
                } else {
                    (0.0, 0.0)
                };
                elements.push(ElementPose { sinkage_m, static_normal_n, blade_n });
            }
        }
        let lever = |r: &Vector3<f64>| point_lever(&rotation, r);
        let track_levers = [LEFT, RIGHT].map(|track| lever(&p.track_point_m(track, 0.0)));
        let lever_per_s_m = lever(&Vector3::x());
        let mid_levers = [LEFT, RIGHT].map(|track| lever(&p.track_point_m(track, p.contact_centre_s_m())));
        let centre_lever = lever(&Vector3::zeros());
        let external_lever = self.external.as_ref().map(|ext| lever(&ext.point_body_m));
        let body_from_ground = rotation.transpose() * basis;
        PoseTerms { rotation, frame, basis, basis_t, body_from_ground, elements, track_levers, lever_per_s_m, mid_levers, centre_lever, external_lever }
    }

    /// Every load at the current state, whose pose `pose` was made at: fills `loads` and returns the
    /// generalized force, with the points' stiffnesses its Jacobian is made from on demand
    /// ([`StiffnessTerms::jacobian`]).
    fn assemble(&self, pose: &PoseTerms, loads: &mut MinerLoads) -> Assembly {
        let p = &self.params;
        let sed = &p.sediment;
        let s = &self.state;
        let PoseTerms { rotation, frame, basis, basis_t, body_from_ground, .. } = *pose;
        // Reuse the element buffer across steps; every other field is recomputed from zero.
        let mut elements = std::mem::take(&mut loads.elements);
        elements.clear();
        elements.reserve(2 * p.elements_per_track);
        *loads = MinerLoads { elements, ..Default::default() };

        let mut contact_count = 0usize;
        let mut sinkage_sum = 0.0;
        let mut resistance_power_w = 0.0;
        let mut tracks = [TrackStiffness::zeros(); 2];
        let mut mid = [PointStiffness::World(Matrix3::zeros()); 2];
        // Each track is summed on its own and the two are added last, so swapping the tracks' commands
        // mirrors the motion to round-off.
        let mut per_track = [Vector6::zeros(), Vector6::zeros()];
        for track in [LEFT, RIGHT] {
            let acc = &mut per_track[track];
            let track_speed = s.track_speed_m_s[track];
            let mut track_load = TrackLoad::default();
            let mut lead_sinkage = 0.0;
            let mut forward_travel = true;
            // Contact area whose normal force responds to the sinkage rate (not clamped at zero).
            let mut damped_area = 0.0;
            let element_poses = &pose.elements[track * p.element_s_m.len()..(track + 1) * p.element_s_m.len()];
            // An element's point r = r0 + s e1 lies on the track's line, so its velocity v + R (ω × r) is
            // affine in s, and so are its ground-frame components; and the elements' forces need only
            // their sum and their first moment in s for the track's force and torque. An element then
            // costs its own loads and a few multiplications, not three frame changes and a cross product.
            let r0 = p.track_point_m(track, 0.0);
            let ground_velocity_at_r0_m_s = basis_t * (s.velocity_m_s + rotation * s.angular_velocity_rad_s.cross(&r0));
            let ground_velocity_per_s_m = basis_t * (rotation * s.angular_velocity_rad_s.cross(&Vector3::x()));
            let mut ground_force_n = Vector3::zeros();
            let mut ground_force_moment_n_m = Vector3::zeros();
            for (&s_m, element_pose) in p.element_s_m.iter().zip(element_poses) {
                let sinkage = element_pose.sinkage_m;
                let mut element = ElementLoad { s_m, sinkage_m: sinkage, ..Default::default() };
                if sinkage > 0.0 {
                    contact_count += 1;
                    sinkage_sum += sinkage;
                    let ground_velocity_m_s = ground_velocity_at_r0_m_s + ground_velocity_per_s_m * s_m;
                    let (v_long, v_lat, v_norm) = (ground_velocity_m_s.x, ground_velocity_m_s.y, ground_velocity_m_s.z);
                    let mut k_local = Matrix3::zeros();
                    element_loads(p, track_speed, v_long, v_lat, v_norm, element_pose, &mut element, &mut k_local);
                    resistance_power_w += element.side_bulldozing_n * v_lat;
                    forward_travel = travel_is_forward(track_speed, v_long);
                    let force_local = Vector3::new(
                        element.longitudinal_n + element.grouser_n,
                        element.lateral_n + element.side_bulldozing_n,
                        element.normal_n,
                    );
                    ground_force_n += force_local;
                    ground_force_moment_n_m += force_local * s_m;
                    tracks[track].add(s_m, &k_local);
                    track_load.thrust_n += element.longitudinal_n + element.grouser_n;
                    track_load.load_n += element.normal_n;
                    if element.normal_n > 0.0 {
                        damped_area += p.element_area_m2;
                    }
                }
                loads.elements.push(element);
            }
            // Σ r × Rᵀ basis f over the elements = r0 × (Rᵀ basis Σ f) + e1 × (Rᵀ basis Σ s f).
            let torque = r0.cross(&(body_from_ground * ground_force_n)) + Vector3::x().cross(&(body_from_ground * ground_force_moment_n_m));
            let elements_force = basis * ground_force_n;
            *acc += Vector6::new(elements_force.x, elements_force.y, elements_force.z, torque.x, torque.y, torque.z);
            // Leading element: the front one when travelling forward.
            let first = loads.elements.len() - p.elements_per_track;
            let lead = if forward_travel { loads.elements.last() } else { loads.elements.get(first) };
            if let Some(e) = lead {
                lead_sinkage = e.sinkage_m.max(0.0);
            }

            // Per-track resistances act along the track at its contact centre.
            let r_mid = p.track_point_m(track, p.contact_centre_s_m());
            let mid_velocity = s.velocity_m_s + rotation * s.angular_velocity_rad_s.cross(&r_mid);
            let ground_speed = mid_velocity.dot(&frame[0]);
            track_load.ground_speed_m_s = ground_speed;
            track_load.slip = if track_speed.abs() > 1e-9 { 1.0 - ground_speed / track_speed } else { 0.0 };
            if track_load.load_n > 0.0 {
                track_load.compaction_n = sed.compaction_resistance_with_lead_n(
                    p.compaction_lead,
                    p.track_width_m,
                    track_load.load_n,
                    p.road_wheels_per_track,
                    p.track_pitch_m,
                    p.road_wheel_diameter_m,
                );
                track_load.front_bulldozing_n = p.track_width_m * sed.bulldozing_per_width_n_m(lead_sinkage);
                track_load.internal_n = p.internal_resistance_coefficient * track_load.load_n;
            }
            // Compaction, bulldozing and the running gear's internal resistance all take the sign of the
            // ground speed: a resistance only takes energy out of the body's motion over the ground. The
            // internal resistance stays in the body's balance, as in the paper's (6), but it opposes the
            // body's travel, not the belt's: a belt spinning on a body at rest loses that energy in the
            // drive (a speed-controlled motor feels it as load) and pushes nothing. With the belt's sign, a
            // miner whose tracks spun past the shear peak on weak soil was driven backwards.
            let (ground_sign, ground_sign_slope) = sed.smooth_sign(ground_speed);
            let resisting = track_load.compaction_n + track_load.front_bulldozing_n + track_load.internal_n;
            let along = -resisting * ground_sign;
            resistance_power_w += along * ground_speed;
            let f_world = frame[0] * along;
            // The load, and with it compaction and internal resistance, follows the soil damping; the
            // contact centre's normal velocity stands for the mean over the elements (exact for a rigid body
            // with every element in contact).
            let d_compaction_d_load = if track_load.load_n > 0.0 {
                track_load.compaction_n * (sed.n + 1.0) / (sed.n * track_load.load_n)
            } else {
                0.0
            };
            let d_along_d_load = -(d_compaction_d_load + p.internal_resistance_coefficient) * ground_sign;
            let d_load_d_vn = -sed.damping_pa_s_per_m * damped_area;
            let k_world = frame[0] * frame[0].transpose() * (-resisting * ground_sign_slope)
                + frame[0] * frame[2].transpose() * (d_along_d_load * d_load_d_vn);
            add_point_force(acc, &rotation, &r_mid, &f_world);
            mid[track] = PointStiffness::World(k_world);
            loads.resistance_total_n += resisting * ground_sign;
            loads.tracks[track] = track_load;
        }
        let mut force = per_track[LEFT] + per_track[RIGHT];

        // Drag (13) per body axis on its projected area, at the mass centre; added mass is in the inertia.
        let relative_body = rotation.transpose() * (self.current_m_s - s.velocity_m_s);
        let drag_body = p.drag_factor_kg_m.component_mul(&relative_body.component_mul(&relative_body.abs()));
        let drag_slope_body = Matrix3::from_diagonal(&(-2.0 * p.drag_factor_kg_m.component_mul(&relative_body.abs())));
        let centre = Vector3::zeros();
        add_point_force(&mut force, &rotation, &centre, &(rotation * drag_body));
        let centre = PointStiffness::Body(drag_slope_body);
        loads.drag_body_n = drag_body;
        // Drag's power on the motion through the water (the ground motion in still water).
        resistance_power_w -= drag_body.dot(&relative_body);
        loads.resistance_power_w = resistance_power_w;
        loads.resistance_total_n -= drag_body.x;

        // Weight in water at the mass centre (buoyancy centre assumed at the mass centre).
        force[2] -= p.submerged_weight_n;

        // The external load does not follow the miner's velocity within a step.
        let external = self.external.as_ref().map(|ext| {
            add_point_force(&mut force, &rotation, &ext.point_body_m, &ext.force_world_n);
            PointStiffness::World(Matrix3::zeros())
        });

        loads.elements_in_contact = contact_count;
        loads.mean_sinkage_m = if contact_count > 0 { sinkage_sum / contact_count as f64 } else { 0.0 };
        Assembly { force, stiffness: StiffnessTerms { tracks, mid, centre, external } }
    }
}

/// Ground frame of an element: longitudinal = body forward projected on the terrain plane, lateral to
/// its left, normal.
fn ground_frame(body_forward: &Vector3<f64>, normal: &Vector3<f64>) -> [Vector3<f64>; 3] {
    let along = (body_forward - normal * body_forward.dot(normal)).normalize();
    let left = normal.cross(&along);
    [along, left, *normal]
}

/// Direction of travel for contact time: the faster of belt and ground sets it.
fn travel_is_forward(track_speed: f64, ground_speed: f64) -> bool {
    if track_speed.abs() >= ground_speed.abs() {
        track_speed >= 0.0
    } else {
        ground_speed >= 0.0
    }
}

/// Loads on one element in contact, in its ground frame, and their Jacobian with respect to the
/// element's ground-frame velocity (longitudinal, lateral, normal).
///
/// Shear uses the resultant slip: the belt's slip displacement j = (x/D)(v_t - v_x, -v_y) with
/// D = max(|v_t|, |v_x|, ε) and x the distance from the patch's leading edge; the hump stress τ(|j|) acts
/// along j. With pure longitudinal slip this is (8) exactly, with pure lateral slip (9); with both, the
/// soil's strength is shared between them rather than counted twice.
fn element_loads(
    p: &MinerParams,
    track_speed: f64,
    v_long: f64,
    v_lat: f64,
    v_norm: f64,
    pose: &ElementPose,
    element: &mut ElementLoad,
    k_local: &mut Matrix3<f64>,
) {
    let sed = &p.sediment;
    let area = p.element_area_m2;
    let dx = p.element_length_m;

    // Normal (7) with soil damping; the soil cannot pull.
    let static_normal = pose.static_normal_n;
    let damping = sed.damping_pa_s_per_m * area;
    let normal = static_normal - damping * v_norm;
    if normal <= 0.0 {
        return;
    }
    element.normal_n = normal;
    k_local[(2, 2)] = -damping;

    // Shear displacement from the contact time.
    let forward = travel_is_forward(track_speed, v_long);
    let contact_distance = if forward { p.contact_front_s_m - element.s_m } else { element.s_m - p.contact_rear_s_m };
    let speed_scale = track_speed.abs().max(v_long.abs()).max(sed.shear_speed_floor_m_s);
    let lever = contact_distance / speed_scale;
    let j = nalgebra::Vector2::new((track_speed - v_long) * lever, -v_lat * lever);
    let j_norm = j.norm();
    let strength = sed.shear_strength_pa(normal / area) * area;
    let grouser = sed.grouser_bracket_with_arccot_n(dx, p.grouser_height_m, p.track_width_m, p.grouser_arccot, normal);
    let (curve, curve_slope) = sed.shear_curve(j_norm);
    // curve/|j| and the direction, with their small-|j| limits.
    let (curve_over_j, dir) = if j_norm > 1e-12 {
        (curve / j_norm, j / j_norm)
    } else {
        (sed.shear_curve_initial_slope(), nalgebra::Vector2::new(1.0, 0.0))
    };
    element.longitudinal_n = strength * curve_over_j * j.x;
    element.lateral_n = strength * curve_over_j * j.y;
    element.grouser_n = grouser * curve_over_j * j.x;

    // ∂f/∂j for f = g(|j|) ĵ: g' ĵĵᵀ + (g/|j|)(I - ĵĵᵀ). The falling branch of the hump (g' < 0) is left
    // out of the Jacobian so the implicit matrix stays positive definite; it only sets the step's damping.
    let outer = dir * dir.transpose();
    let identity = nalgebra::Matrix2::identity();
    let radial = curve_slope.max(0.0);
    let d_shear = (outer * radial + (identity - outer) * curve_over_j) * strength;
    // Grouser: f_x = G curve(|j|) j_x/|j|.
    let ex = nalgebra::Vector2::new(1.0, 0.0);
    let d_grouser_row = (dir * (radial * dir.x) + (ex - dir * dir.x) * curve_over_j) * grouser;
    let mut d_force_d_j = d_shear;
    d_force_d_j[(0, 0)] += d_grouser_row.x;
    d_force_d_j[(0, 1)] += d_grouser_row.y;
    // ∂j/∂(v_x, v_y): through the slip velocity, and through D when the ground speed sets it (braking).
    let d_lever_d_vx = if v_long.abs() > track_speed.abs() && v_long.abs() > sed.shear_speed_floor_m_s {
        -contact_distance / (speed_scale * speed_scale) * v_long.signum()
    } else {
        0.0
    };
    let d_j_d_v = nalgebra::Matrix2::new(
        -lever + (track_speed - v_long) * d_lever_d_vx,
        0.0,
        -v_lat * d_lever_d_vx,
        -lever,
    );
    let d_force_d_v = d_force_d_j * d_j_d_v;
    k_local[(0, 0)] = d_force_d_v[(0, 0)];
    k_local[(0, 1)] = d_force_d_v[(0, 1)];
    k_local[(1, 0)] = d_force_d_v[(1, 0)];
    k_local[(1, 1)] = d_force_d_v[(1, 1)];
    // Soil damping changes the normal force, and with it the friction part of the shear and grouser terms.
    let d_normal_d_vn = -damping;
    k_local[(0, 2)] = (sed.tan_phi + p.grouser_per_normal) * curve_over_j * j.x * d_normal_d_vn;
    k_local[(1, 2)] = sed.tan_phi * curve_over_j * j.y * d_normal_d_vn;

    // Side bulldozing (12) with Δx as the blade, on the side facing a lateral slide.
    let (lat_sign, lat_sign_slope) = sed.smooth_sign(v_lat);
    let blade = pose.blade_n;
    element.side_bulldozing_n = -blade * lat_sign;
    k_local[(1, 1)] += -blade * lat_sign_slope;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::paper_config;

    #[test]
    fn drive_lag_is_first_order() {
        let mut c = paper_config();
        c.miner.drive.max_acceleration_m_s2 = 1e9;
        let mut miner = Miner::new(&c);
        let dt = 0.001;
        for _ in 0..500 {
            miner.advance_drive([0.8, -0.4], dt);
        }
        // One time constant (0.5 s): 1 - 1/e of the step.
        let expected = 1.0 - (-1.0f64).exp();
        assert!((miner.state.track_speed_m_s[LEFT] / 0.8 - expected).abs() < 1e-9);
        assert!((miner.state.track_speed_m_s[RIGHT] / -0.4 - expected).abs() < 1e-9);
    }

    #[test]
    fn drive_rate_and_speed_limits() {
        let mut c = paper_config();
        c.miner.drive.time_constant_s = 0.0;
        let mut miner = Miner::new(&c);
        let info = miner.advance_drive([0.9, 0.0], 0.1);
        assert!(!info.command_clipped);
        assert!((miner.state.track_speed_m_s[LEFT] - 0.05).abs() < 1e-12, "0.5 m/s² for 0.1 s");
        for _ in 0..100 {
            let info = miner.advance_drive([2.0, 0.0], 0.1);
            assert!(info.command_clipped, "beyond max_speed_m_s is flagged");
        }
        assert_eq!(miner.state.track_speed_m_s[LEFT], 1.0);
    }

    /// The analytic Jacobian that the implicit step uses matches central differences of the
    /// generalized force, away from the hump's falling branch (left out on purpose).
    #[test]
    fn jacobian_matches_finite_differences() {
        let c = paper_config();
        let floor = Seafloor::flat_at_depth(c.water.depth_m);
        let mut miner = Miner::new(&c);
        // Slips of ±0.1 % (one track driving, one braking) keep every element on the hump's rising side.
        miner.state.track_speed_m_s = [0.5, 0.499];
        miner.state.velocity_m_s = Vector3::new(0.4995 * 0.3f64.cos(), 0.4995 * 0.3f64.sin(), 0.0005);
        miner.state.angular_velocity_rad_s = Vector3::new(0.0002, -0.0001, 0.0001);
        miner.state.orientation = UnitQuaternion::from_euler_angles(0.001, -0.0005, 0.3);
        let mut loads = MinerLoads::default();
        // Only velocities are perturbed below, so every assembly shares this pose.
        let pose = miner.pose_terms(&floor, Default::default());
        let analytic = miner.assemble(&pose, &mut loads).stiffness.jacobian(&pose);
        let h = 1e-7;
        for col in 0..6 {
            let mut plus = miner.clone();
            let mut minus = miner.clone();
            if col < 3 {
                plus.state.velocity_m_s[col] += h;
                minus.state.velocity_m_s[col] -= h;
            } else {
                plus.state.angular_velocity_rad_s[col - 3] += h;
                minus.state.angular_velocity_rad_s[col - 3] -= h;
            }
            let fp = plus.assemble(&pose, &mut loads).force;
            let fm = minus.assemble(&pose, &mut loads).force;
            let numeric = (fp - fm) / (2.0 * h);
            for row in 0..6 {
                let a = analytic[(row, col)];
                let n = numeric[row];
                let scale = analytic.column(col).amax().max(numeric.amax());
                assert!((a - n).abs() <= 1e-4 * scale, "J[{row},{col}] analytic {a} vs numeric {n} (scale {scale})");
            }
        }
    }

    /// The generalized force is the sum of its point loads, each element's taken at its own point: rebuilt
    /// here from the loads the assembly reports, as [f; r × Rᵀ f] point by point, it checks the
    /// assembly's per-track sums in s (and the finite-difference test above, whose two sides share those
    /// sums, cannot). With every element in contact, sliding sideways and an external load at an
    /// off-centre point.
    #[test]
    fn generalized_force_is_the_sum_of_its_point_loads() {
        let c = paper_config();
        let floor = Seafloor::flat_at_depth(c.water.depth_m);
        let mut miner = Miner::new(&c);
        miner.state.track_speed_m_s = [0.6, 0.3];
        miner.state.velocity_m_s = Vector3::new(0.35, 0.12, 0.001);
        miner.state.angular_velocity_rad_s = Vector3::new(0.003, -0.002, 0.04);
        miner.state.orientation = UnitQuaternion::from_euler_angles(0.002, -0.001, 0.7);
        miner.external = Some(PointLoad { force_world_n: Vector3::new(1500.0, -800.0, 9000.0), point_body_m: Vector3::new(1.2, 0.3, 1.8) });
        let p = &miner.params;
        let pose = miner.pose_terms(&floor, Default::default());
        let mut loads = MinerLoads::default();
        let force = miner.assemble(&pose, &mut loads).force;
        assert_eq!(loads.elements_in_contact, 2 * p.elements_per_track, "every element in contact");

        let rotation = pose.rotation;
        let mut expected = Vector6::zeros();
        let per_track = [LEFT, RIGHT].map(|track| {
            let mut sum = Vector6::zeros();
            for e in &loads.elements[track * p.elements_per_track..(track + 1) * p.elements_per_track] {
                let r = Vector3::new(e.s_m, p.track_y_m[track], p.track_bottom_z_m);
                let local = Vector3::new(e.longitudinal_n + e.grouser_n, e.lateral_n + e.side_bulldozing_n, e.normal_n);
                add_point_force(&mut sum, &rotation, &r, &(pose.basis * local));
            }
            let t = &loads.tracks[track];
            let along = -(t.compaction_n + t.front_bulldozing_n + t.internal_n) * p.sediment.smooth_sign(t.ground_speed_m_s).0;
            let s_mid = 0.5 * (p.contact_rear_s_m + p.contact_front_s_m);
            add_point_force(&mut sum, &rotation, &Vector3::new(s_mid, p.track_y_m[track], p.track_bottom_z_m), &(pose.frame[0] * along));
            sum
        });
        expected += per_track[LEFT] + per_track[RIGHT];
        add_point_force(&mut expected, &rotation, &Vector3::zeros(), &(rotation * loads.drag_body_n));
        expected[2] -= p.submerged_weight_n;
        let ext = miner.external.expect("set above");
        add_point_force(&mut expected, &rotation, &ext.point_body_m, &ext.force_world_n);
        // The sums in s reorder a few dozen products of forces of up to 1e5 N at levers of a few metres.
        let scale = expected.amax();
        assert!((force - expected).amax() <= 1e-12 * scale, "assembled {force:?} against point by point {expected:?}");
        assert!(per_track[LEFT][5].abs() > 1e3 && per_track[LEFT][3].abs() > 1e2, "the tracks carry torques about every axis: {per_track:?}");
    }

    /// The loads a step leaves (the outputs', the limits' and the observation's) are those of the velocities
    /// it solved for, not those of a losing Newton start: a start 0.2 m/s off is offered as the extrapolation
    /// and loses, to the step's start on a steady straight (the drive not changing, so no guess), and to the
    /// drive's guess when the command has just stepped up.
    #[test]
    fn a_step_leaves_the_loads_of_its_solution_not_of_a_losing_start() {
        let c = paper_config();
        let floor = Seafloor::flat_at_depth(c.water.depth_m);
        for (case, command) in [("steady", [0.3, 0.3]), ("command stepped up", [0.301, 0.301])] {
            let mut miner = Miner::new(&c);
            for _ in 0..600 {
                miner.step(&floor, [0.3, 0.3], 0.01).unwrap();
            }
            // Exactly at the command, so the steady case's drive does not change within the step.
            miner.state.track_speed_m_s = [0.3, 0.3];
            let before = miner.state;
            let mut far_off = generalized_velocity(&before);
            far_off[0] += 0.2;
            miner.newton_hint = Some(far_off);
            let info = miner.step(&floor, command, 0.01).unwrap();
            // The old bug showed only where the winner needed no line-search trial (a trial's loads are
            // the last evaluated either way): that is what this case must be.
            assert_eq!((info.newton_iterations, info.substeps), (1, 1), "{case}: the step's first correction converged");
            // Backward Euler's loads: at the step's start pose, with the velocities the step ended with.
            let mut solved = miner.clone();
            solved.state = MinerState { position_m: before.position_m, orientation: before.orientation, ..miner.state };
            let pose = solved.pose_terms(&floor, Default::default());
            let thrust_at = |u: &Vector6<f64>| {
                let mut probe = solved.clone();
                set_generalized_velocity(&mut probe.state, u);
                let mut loads = MinerLoads::default();
                probe.assemble(&pose, &mut loads);
                [loads.tracks[LEFT].thrust_n, loads.tracks[RIGHT].thrust_n]
            };
            let u_end = generalized_velocity(&miner.state);
            let want = thrust_at(&u_end);
            // The loads were evaluated one Newton correction (under NEWTON_TOLERANCE_M_S in every component)
            // before the end: each track's thrust moves by at most the sum of its changes over a tolerance in
            // each component, taken twice for the curvature over so short a range.
            let mut allowed_n = [0.0; 2];
            for j in 0..6 {
                let mut u = u_end;
                u[j] += NEWTON_TOLERANCE_M_S;
                let moved = thrust_at(&u);
                for k in [LEFT, RIGHT] {
                    allowed_n[k] += 2.0 * (moved[k] - want[k]).abs();
                }
            }
            for k in [LEFT, RIGHT] {
                let got = miner.loads().tracks[k].thrust_n;
                assert!(
                    (got - want[k]).abs() <= allowed_n[k],
                    "{case}, track {k}: thrust {got} N against {} N at the solution (allowed {} N)",
                    want[k],
                    allowed_n[k]
                );
            }
        }
    }
}
