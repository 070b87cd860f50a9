//! TR-BDF2 steps for [`Miner::advance`] (`solver.miner_integrator = "tr_bdf2"`): a trapezoidal stage to
//! t + γh, then BDF2 through t, t + γh and t + h (γ = 2 − √2), both implicit in the generalized velocity
//! with the analytic ∂F/∂u, and Hosea and Shampine's embedded estimate sizing the steps.
//!
//! Why TR-BDF2 rather than another SDIRK2: it is L-stable and second order with one explicit first stage
//! (the force at the step's start, reused by the estimate) and two implicit stages sharing one matrix
//! M − d h J (d = γ/2), and its embedded third-order companion costs no extra solve.

use std::f64::consts::SQRT_2;
use std::ops::AddAssign;

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6, LU, U6};

use super::adaptive::{equal_step, AdaptiveStep, ADAPTIVE_LEVER_M};
use super::assembly::Assembly;
use super::loads::MinerLoads;
use super::pose::PoseTerms;
use super::{generalized_velocity, set_generalized_velocity, Miner, MinerState, PointLoad, StepInfo, StepTally};
use crate::error::{Error, Result};
use crate::physics::Seafloor;

/// The trapezoidal stage's end, as a fraction of the step: with it both stages' matrices are M − d h J.
const GAMMA: f64 = 2.0 - SQRT_2;
/// The implicit stages' diagonal coefficient, γ/2.
const D: f64 = GAMMA / 2.0;
/// The BDF2 stage's weight of the step's start and of the trapezoidal stage (w, w, d sum to 1).
const W: f64 = SQRT_2 / 4.0;
/// b − b̂, the weights of the three stage derivatives in the local error estimate: b̂ = ((1 − w)/3,
/// (3w + 1)/3, d/3) is Hosea and Shampine's third-order companion, so the difference is O(h³).
const ERROR_WEIGHTS: [f64; 3] = [(4.0 * W - 1.0) / 3.0, -1.0 / 3.0, 2.0 * D / 3.0];
/// Newton's stopping correction as a fraction of the step's error tolerance: the solve's error must stay
/// below the estimate it feeds, and the thrust is steep in the slip velocity (docs/performance.md, "The
/// miner's TR-BDF2 steps").
const NEWTON_TOLERANCE_FRACTION: f64 = 0.2;
/// A stage whose residual is above this many Newton tolerances after the last iteration has not converged.
const RESIDUAL_ACCEPT_FACTOR: f64 = 0.5;
/// A stage's first Newton start whose residual is below this in every component, m/s (rad/s), is taken
/// alone: ten times backward Euler's `TRUSTED_HINT_RESIDUAL_M_S`, as a longer stage starts further off and
/// Newton from there still converges in its usual iterations, where the other starts cost an assembly each.
const TRUSTED_START_RESIDUAL_M_S: f64 = 1e-3;
const MAX_NEWTON_ITERATIONS: usize = 12;
const MIN_LINE_SEARCH_FRACTION: f64 = 1.0 / 64.0;
/// Largest growth of the step from one step to the next, and largest cut after a rejection.
const MAX_GROWTH: f64 = 2.0;
const MIN_SHRINK: f64 = 0.2;

/// The end of the last accepted TR-BDF2 step: its state and the velocities' derivative there, which the
/// next step takes as its first stage (TR-BDF2 is first-same-as-last) if it starts from exactly that state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct TrBdf2End {
    state: MinerState,
    acceleration: Vector6<f64>,
    /// The external load in that step (the hose's changes between pipeline steps, an exact jump).
    external: Option<PointLoad>,
    /// The current it was in: a change of it makes the derivative stale.
    current_m_s: Vector3<f64>,
}

/// A Newton iterate: the velocities, their assembly, the gyroscopic term's slope and the residual.
type Iterate = (Vector6<f64>, Assembly, Matrix3<f64>, Vector6<f64>);

/// One implicit stage's solution.
struct Stage {
    u: Vector6<f64>,
    iterations: usize,
    converged: bool,
    /// The last Newton matrix's factors (M − d h J), which filter the error estimate.
    lu: Option<LU<f64, U6, U6>>,
}

/// −ω × Iω in the generalized force's rotational rows, and its derivative by ω: [Iω]× − [ω]× I.
fn gyroscopic(inertia_kg_m2: &Vector3<f64>, u: &Vector6<f64>) -> (Vector6<f64>, Matrix3<f64>) {
    let omega = u.fixed_rows::<3>(3).into_owned();
    let momentum = inertia_kg_m2.component_mul(&omega);
    let torque = -omega.cross(&momentum);
    let slope = momentum.cross_matrix() - omega.cross_matrix() * Matrix3::from_diagonal(inertia_kg_m2);
    (Vector6::new(0.0, 0.0, 0.0, torque.x, torque.y, torque.z), slope)
}

/// The point measure of the adaptive steps: the mass centre's velocity and the angular velocity times
/// [`ADAPTIVE_LEVER_M`], m/s.
fn point_measure(e: &Vector6<f64>) -> f64 {
    e.fixed_rows::<3>(0).amax().max(ADAPTIVE_LEVER_M * e.fixed_rows::<3>(3).amax())
}

impl Miner {
    /// [`Miner::advance`] in TR-BDF2 steps: each step's embedded estimate (filtered through the stages'
    /// matrix, so that stiff components already damped do not read as error) is kept under
    /// `control.tolerance_m_s`, the next step resized by 0.9 (tolerance/estimate)^(1/3) as the local error
    /// grows as h³; a step over the tolerance, or whose stages did not converge, is redone shorter down to
    /// `control.min_dt_s`, which is always taken. The steps end exactly at `duration_s`.
    pub(super) fn advance_tr_bdf2(
        &mut self,
        floor: &Seafloor,
        command_m_s: [f64; 2],
        duration_s: f64,
        control: &AdaptiveStep,
        tally: &mut StepTally,
    ) -> Result<()> {
        let newton_tolerance_m_s = NEWTON_TOLERANCE_FRACTION * control.tolerance_m_s;
        let (min_dt, max_dt) = (control.min_dt_s, control.max_dt_s);
        let mut elapsed = 0.0;
        let end = duration_s * (1.0 - 1e-12);
        while elapsed < end {
            let planned = if self.next_dt_s > 0.0 { self.next_dt_s.clamp(min_dt, max_dt) } else { min_dt };
            let dt = equal_step(duration_s - elapsed, planned);
            let before = self.state;
            let (info, error_m_s, end_acceleration) =
                self.tr_bdf2_step(floor, command_m_s, dt, newton_tolerance_m_s)?;
            let error_ratio = error_m_s / control.tolerance_m_s;
            let resize = 0.9 * error_ratio.max(1e-12).powf(-1.0 / 3.0);
            if (error_ratio > 1.0 || !info.converged) && dt > min_dt * (1.0 + 1e-9) {
                self.state = before;
                self.adaptive_steps_rejected += 1;
                let shorter = if info.converged { dt * resize.clamp(MIN_SHRINK, 0.9) } else { 0.5 * dt };
                self.next_dt_s = shorter.max(min_dt);
                continue;
            }
            self.adaptive_steps_accepted += 1;
            self.tr_bdf2_end = Some(TrBdf2End {
                state: self.state,
                acceleration: end_acceleration,
                external: self.external,
                current_m_s: self.current_m_s,
            });
            tally.add(&info);
            elapsed += dt;
            self.next_dt_s = (dt * resize.min(MAX_GROWTH)).clamp(min_dt, max_dt);
        }
        // The backward-Euler steps' extrapolation does not span these steps.
        self.history = None;
        self.check_finite()
    }

    /// One TR-BDF2 step of `dt_s`; returns what it flagged, its filtered local error estimate, m/s, and
    /// the velocities' derivative at its end.
    ///
    /// The poses: the velocities are solved at a pose frozen per stage, formed by the stage's own
    /// quadrature of the velocities (x_γ = x + d h (u + u_γ), x₁ = x + h (w u + w u_γ + d u₁)) with the
    /// unknown stage velocity replaced by its extrapolation. That extrapolation is off by O(h²), so the
    /// forces are off by O(h³) per step and the step stays second order, while the Jacobian stays ∂F/∂u
    /// alone (the soil's pose stiffness has no analytic Jacobian). The step's end pose is that quadrature
    /// with the solved velocities. Rotations compose in the body frame from the start's.
    fn tr_bdf2_step(
        &mut self,
        floor: &Seafloor,
        command_m_s: [f64; 2],
        dt_s: f64,
        newton_tolerance_m_s: f64,
    ) -> Result<(StepInfo, f64, Vector6<f64>)> {
        let mass = self.params.generalized_mass();
        let start = self.state;
        let u0 = generalized_velocity(&start);
        let mut loads = std::mem::take(&mut self.loads);

        // The force at the step's start (the drive's speeds there): the explicit stage, the last step's last
        // where this one starts from its end (the pose it was evaluated at is off by d h times its
        // extrapolation's error, O(h³)), with the external load's change since added.
        let k0 = match self.tr_bdf2_end.filter(|end| end.state == start && end.current_m_s == self.current_m_s) {
            Some(end) => end.acceleration + self.external_load_change(&start, &end.external).component_div(&mass),
            None => {
                let buffer = std::mem::take(&mut self.pose_buffer);
                let pose = self.pose_terms(floor, buffer);
                let assembly = self.assemble(&pose, &mut loads);
                self.tr_bdf2_assemblies += 1;
                self.pose_buffer = pose.elements;
                (assembly.force + gyroscopic(&self.params.inertia_kg_m2, &u0).0).component_div(&mass)
            }
        };

        // Trapezoidal stage to t + γh.
        let track_speed_start = self.state.track_speed_m_s;
        let mut info = self.advance_drive(command_m_s, GAMMA * dt_s);
        // Explicit Euler from the start: a closer first start than the last step's velocity change
        // extrapolated (docs/performance.md).
        let predicted_gamma = u0 + k0 * (GAMMA * dt_s);
        let drive_guess = self.drive_guess(&start, &u0, track_speed_start);
        self.set_pose(&start, &(u0 + predicted_gamma), D * dt_s);
        let base = u0 + k0 * (D * dt_s);
        let starts = [Some(predicted_gamma), Some(u0), drive_guess];
        let stage1 = self.tr_bdf2_stage(floor, &base, D * dt_s, &starts, newton_tolerance_m_s, &mut loads);
        let stage1 = match stage1 {
            Ok(stage) => stage,
            Err(e) => {
                self.loads = loads;
                return Err(e);
            }
        };
        let u_gamma = stage1.u;
        let k1 = (u_gamma - u0) / (D * dt_s) - k0;

        // BDF2 stage to t + h.
        let track_speed_gamma = self.state.track_speed_m_s;
        let drive = self.advance_drive(command_m_s, (1.0 - GAMMA) * dt_s);
        info.command_clipped |= drive.command_clipped;
        let predicted_end = u0 + (u_gamma - u0) / GAMMA;
        let gamma_state = MinerState { track_speed_m_s: track_speed_gamma, ..start };
        let drive_guess = self.drive_guess(&gamma_state, &u_gamma, track_speed_gamma);
        let explicit_part = (u0 + u_gamma) * W;
        self.set_pose(&start, &(explicit_part + predicted_end * D), dt_s);
        let base = u0 + (k0 + k1) * (W * dt_s);
        let starts = [Some(predicted_end), Some(u_gamma), drive_guess];
        let stage2 = self.tr_bdf2_stage(floor, &base, D * dt_s, &starts, newton_tolerance_m_s, &mut loads);
        self.loads = loads;
        let stage2 = stage2?;
        let u1 = stage2.u;
        let k2 = (u1 - base) / (D * dt_s);

        let raw = (k0 * ERROR_WEIGHTS[0] + k1 * ERROR_WEIGHTS[1] + k2 * ERROR_WEIGHTS[2]) * dt_s;
        // Filtered (M − d h J)⁻¹ M e: the raw estimate of a stiff component the step damps is O(1).
        let filtered = stage2.lu.as_ref().and_then(|lu| lu.solve(&raw.component_mul(&mass))).unwrap_or(raw);

        self.set_pose(&start, &(explicit_part + u1 * D), dt_s);
        set_generalized_velocity(&mut self.state, &u1);
        self.tr_bdf2_solves += 2;
        info.newton_iterations = stage1.iterations + stage2.iterations;
        info.converged = stage1.converged && stage2.converged;
        info.substeps = 1;
        Ok((info, point_measure(&filtered), k2))
    }

    /// Moves the state's pose to `start`'s advanced by `mean_u` (the weighted velocities) over `dt_s`.
    fn set_pose(&mut self, start: &MinerState, mean_u: &Vector6<f64>, dt_s: f64) {
        let s = &mut self.state;
        s.position_m = start.position_m + mean_u.fixed_rows::<3>(0) * dt_s;
        s.orientation = crate::math::turned_by(&start.orientation, &(mean_u.fixed_rows::<3>(3) * dt_s));
    }

    /// Solves u − `base` − `dh_s` M⁻¹ (F(u) + gyroscopic(u)) = 0 at the state's pose and drive speeds by
    /// Newton's method with a backtracking line search from the best of `starts` (the first taken alone
    /// where its residual is under `TRUSTED_START_RESIDUAL_M_S` throughout); `loads` ends with the loads of
    /// the last evaluation, that of the solution up to its last correction.
    fn tr_bdf2_stage(
        &mut self,
        floor: &Seafloor,
        base: &Vector6<f64>,
        dh_s: f64,
        starts: &[Option<Vector6<f64>>; 3],
        newton_tolerance_m_s: f64,
        loads: &mut MinerLoads,
    ) -> Result<Stage> {
        let mass = self.params.generalized_mass();
        let inertia = self.params.inertia_kg_m2;
        let buffer = std::mem::take(&mut self.pose_buffer);
        let pose = self.pose_terms(floor, buffer);
        let outcome = self.tr_bdf2_newton(&pose, base, dh_s, starts, newton_tolerance_m_s, loads, &mass, &inertia);
        self.pose_buffer = pose.elements;
        outcome
    }

    fn tr_bdf2_newton(
        &mut self,
        pose: &PoseTerms,
        base: &Vector6<f64>,
        dh_s: f64,
        starts: &[Option<Vector6<f64>>; 3],
        newton_tolerance_m_s: f64,
        loads: &mut MinerLoads,
        mass: &Vector6<f64>,
        inertia: &Vector3<f64>,
    ) -> Result<Stage> {
        // The residual as a velocity, and the Jacobian's parts: the loads' (made on demand) and the gyroscopic.
        let evaluate = |miner: &mut Miner, u: &Vector6<f64>, loads: &mut MinerLoads| {
            set_generalized_velocity(&mut miner.state, u);
            let assembly = miner.assemble(pose, loads);
            miner.tr_bdf2_assemblies += 1;
            let (gyro, gyro_slope) = gyroscopic(inertia, u);
            let g = (u - base) - (assembly.force + gyro).component_div(mass) * dh_s;
            (assembly, gyro_slope, g)
        };
        // Each start is evaluated into its own loads, and the stage keeps the winner's.
        let [mut spare_a, mut spare_b] = std::mem::take(&mut self.spare_loads);
        let mut best: Option<Iterate> = None;
        let mut best_slot = 0;
        for (i, start) in starts.iter().flatten().enumerate() {
            let slot: &mut MinerLoads = match i {
                0 => &mut *loads,
                1 => &mut spare_a,
                _ => &mut spare_b,
            };
            let (assembly, slope, g) = evaluate(self, start, slot);
            self.tr_bdf2_start_assemblies += 1;
            let trusted = i == 0 && g.iter().all(|r| r.abs() < TRUSTED_START_RESIDUAL_M_S);
            if best.as_ref().is_none_or(|b| g.norm() < b.3.norm()) {
                best = Some((*start, assembly, slope, g));
                best_slot = i;
            }
            if trusted || i >= 2 {
                break;
            }
        }
        match best_slot {
            1 => std::mem::swap(loads, &mut spare_a),
            2 => std::mem::swap(loads, &mut spare_b),
            _ => {}
        }
        self.spare_loads = [spare_a, spare_b];
        let (mut u, mut assembly, mut gyro_slope, mut g) = best.expect("at least one start");

        let mut converged = false;
        let mut iterations = 0;
        let mut lu = None;
        while iterations < MAX_NEWTON_ITERATIONS {
            iterations += 1;
            self.tr_bdf2_iterations += 1;
            let mut jacobian: Matrix6<f64> = assembly.stiffness.jacobian(pose);
            jacobian.fixed_view_mut::<3, 3>(3, 3).add_assign(&gyro_slope);
            let mut system = -jacobian * dh_s;
            for i in 0..6 {
                system[(i, i)] += mass[i];
            }
            let factors = system.lu();
            let Some(du) = factors.solve(&(-g.component_mul(mass))) else {
                return Err(Error::Simulation(format!(
                    "miner: the TR-BDF2 stage matrix is singular in a stage of {dh_s} s at position {:?} m",
                    self.state.position_m.as_slice()
                )));
            };
            lu = Some(factors);
            if du.amax() < newton_tolerance_m_s {
                // So small a correction is exact to first order: take it without re-evaluating.
                u += du;
                converged = true;
                break;
            }
            let mut fraction = 1.0;
            loop {
                let trial = u + du * fraction;
                let (trial_assembly, trial_slope, trial_g) = evaluate(self, &trial, loads);
                if trial_g.norm() < g.norm() || fraction <= MIN_LINE_SEARCH_FRACTION {
                    (u, assembly, gyro_slope, g) = (trial, trial_assembly, trial_slope, trial_g);
                    break;
                }
                fraction *= 0.5;
            }
        }
        let converged = converged || g.amax() < RESIDUAL_ACCEPT_FACTOR * newton_tolerance_m_s;
        set_generalized_velocity(&mut self.state, &u);
        Ok(Stage { u, iterations, converged, lu })
    }
}
