//! One implicit step of the miner: backward Euler in the velocities at the step's start pose, solved by
//! Newton's method with a backtracking line search from the best of its starts, halved where it fails.

use nalgebra::{Vector3, Vector6};

use super::assembly::Assembly;
use super::{generalized_velocity, set_generalized_velocity, Miner, MinerState, StepInfo, LEFT, RIGHT};
use crate::error::{Error, Result};
use crate::physics::Seafloor;

/// Newton stops when the velocity correction is below this, m/s (or rad/s), and takes it without evaluating
/// the loads again. Tighter, an extrapolated start (off by about a step's local error) would seldom do;
/// it equals the default `solver.miner_step_tolerance_m_s` but does not follow that key.
pub(super) const NEWTON_TOLERANCE_M_S: f64 = 3e-5;
/// A step whose residual is above this after the last iteration is flagged as not converged.
const NEWTON_RESIDUAL_ACCEPT_M_S: f64 = 1e-5;
const MAX_NEWTON_ITERATIONS: usize = 12;
/// An extrapolated Newton start ([`Miner::advance`]) whose residual is below this in every component, m/s
/// (rad/s for turn rates), is taken alone: ten Newton tolerances, where the other starts are rarely closer.
const TRUSTED_HINT_RESIDUAL_M_S: f64 = 1e-4;
const MIN_LINE_SEARCH_FRACTION: f64 = 1.0 / 64.0;
const MAX_STEP_HALVINGS: u32 = 4;

impl Miner {
    /// Advances by `dt_s` with the commanded track speeds (left, right).
    ///
    /// Backward Euler in the velocities at the current pose, solved by Newton's method with a
    /// backtracking line search, then the pose moved with the new velocities. One linearised step is not
    /// enough: the traction saturates within a 1 % change of slip, so a single step from a steep slope
    /// lands past the peak and the next one swings back.
    /// At crawling speeds the traction's slope grows as 1/speed; a step whose Newton solve does not
    /// converge is redone as two half steps (down to 1/16 of `dt_s`), so the result never rests on an
    /// unconverged solve unless even that fails, which `StepInfo::converged` reports.
    pub fn step(&mut self, floor: &Seafloor, command_m_s: [f64; 2], dt_s: f64) -> Result<StepInfo> {
        let mut info = StepInfo::default();
        self.step_with_halving(floor, command_m_s, dt_s, 0, &mut info)?;
        self.check_finite()?;
        Ok(info)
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
        // The adaptive steps' extrapolation (`advance`) first, as longer steps start far from the solution;
        // where its residual is under `TRUSTED_HINT_RESIDUAL_M_S` throughout, the other starts are skipped.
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
                if let Some(guess) = self.drive_guess(&start, &u_start, track_speed_before) {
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

    /// Where the drive changed speed since `before_m_s`, the velocities of a body at `at` that keeps its slip
    /// from `u`: a Newton start on the rising side of the traction hump rather than past its peak.
    pub(super) fn drive_guess(&self, at: &MinerState, u: &Vector6<f64>, before_m_s: [f64; 2]) -> Option<Vector6<f64>> {
        let now = self.state.track_speed_m_s;
        let change = [now[LEFT] - before_m_s[LEFT], now[RIGHT] - before_m_s[RIGHT]];
        (change != [0.0, 0.0]).then(|| {
            let forward = at.orientation.to_rotation_matrix() * Vector3::x();
            let spacing = self.params.track_y_m[LEFT] - self.params.track_y_m[RIGHT];
            let dv = forward * (0.5 * (change[LEFT] + change[RIGHT]));
            let mut guess = *u;
            guess[0] += dv.x;
            guess[1] += dv.y;
            guess[2] += dv.z;
            guess[5] += (change[RIGHT] - change[LEFT]) / spacing;
            guess
        })
    }

    pub(super) fn check_finite(&self) -> Result<()> {
        let s = &self.state;
        let finite = s.position_m.iter().all(|v| v.is_finite())
            && s.velocity_m_s.iter().all(|v| v.is_finite())
            && s.angular_velocity_rad_s.iter().all(|v| v.is_finite())
            && s.orientation.coords.iter().all(|v| v.is_finite());
        // A tracked vehicle doing 50 m/s or spinning at 10 rad/s has left the model's domain.
        let runaway = s.velocity_m_s.norm() > 50.0 || s.angular_velocity_rad_s.norm() > 10.0;
        if !finite || runaway {
            return Err(Error::Simulation(format!(
                "miner state blew up (position {:?} m, velocity {:?} m/s, angular velocity {:?} rad/s); the inputs \
                 that set it: [miner], [miner.drive], [sediment], solver.dt_s, the track commands and the hose's \
                 force on the miner",
                s.position_m.as_slice(),
                s.velocity_m_s.as_slice(),
                s.angular_velocity_rad_s.as_slice()
            )));
        }
        Ok(())
    }
}
