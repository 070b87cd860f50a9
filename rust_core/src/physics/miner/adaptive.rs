//! Steps of varying length: each backward-Euler step's local error is estimated against the
//! extrapolation of the step before, and the next step sized to keep it under a tolerance.

use nalgebra::Vector6;

use super::assembly::add_point_force;
use super::{generalized_velocity, Miner, MinerState, PointLoad, StepTally};
use crate::config::MinerIntegrator;
use crate::error::Result;
use crate::physics::Seafloor;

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
            max_dt_s: solver.miner_max_dt_s.unwrap_or(solver.miner_cruise_dt_s),
            tolerance_m_s: solver.miner_step_tolerance_m_s,
        })
    }
}

/// The lever that turns an angular velocity error into a point velocity error in the adaptive step's
/// measure, m: about the distance from the mass centre to a track's edge.
pub(super) const ADAPTIVE_LEVER_M: f64 = 2.0;

/// The last accepted step of [`Miner::advance`]: what the next one's error estimate extrapolates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct StepHistory {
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

/// The step for what is left of an interval: equal steps over it, none longer than `planned_s`, so the last
/// one is not a sliver.
pub(super) fn equal_step(remaining_s: f64, planned_s: f64) -> f64 {
    remaining_s / (remaining_s / planned_s - 1e-9).ceil().max(1.0)
}

impl Miner {
    /// The generalized force of the external load now less that of `previous` (the hose's force changes
    /// between pipeline steps), at `at`'s attitude: an exact jump in acceleration, not an integration error.
    pub(super) fn external_load_change(&self, at: &MinerState, previous: &Option<PointLoad>) -> Vector6<f64> {
        let mut jump = Vector6::zeros();
        let rotation = *at.orientation.to_rotation_matrix().matrix();
        if let Some(e) = &self.external {
            add_point_force(&mut jump, &rotation, &e.point_body_m, &e.force_world_n);
        }
        if let Some(e) = previous {
            add_point_force(&mut jump, &rotation, &e.point_body_m, &(-e.force_world_n));
        }
        jump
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
    pub fn advance(
        &mut self,
        floor: &Seafloor,
        command_m_s: [f64; 2],
        duration_s: f64,
        control: &AdaptiveStep,
        tally: &mut StepTally,
    ) -> Result<()> {
        if self.integrator == MinerIntegrator::TrBdf2 {
            return self.advance_tr_bdf2(floor, command_m_s, duration_s, control, tally);
        }
        let mut elapsed = 0.0;
        let end = duration_s * (1.0 - 1e-12);
        while elapsed < end {
            let start_velocity = generalized_velocity(&self.state);
            let history = self.history.filter(|h| h.velocity_end == start_velocity);
            let planned = if history.is_some() {
                self.next_dt_s.clamp(control.min_dt_s, control.max_dt_s)
            } else {
                control.min_dt_s
            };
            let dt = equal_step(duration_s - elapsed, planned);
            let before = self.state;
            let predicted = history.map(|h| {
                start_velocity
                    + h.velocity_change * (dt / h.dt_s)
                    + self.external_load_change(&before, &h.external).component_div(&self.params.generalized_mass())
                        * dt
            });
            self.newton_hint = predicted;
            let outcome = self.step(floor, command_m_s, dt);
            self.newton_hint = None;
            let info = outcome?;
            let end_velocity = generalized_velocity(&self.state);
            let error_ratio = history.zip(predicted).map_or(0.0, |(h, predicted)| {
                let error = (end_velocity - predicted) * (dt / (dt + h.dt_s));
                error.fixed_rows::<3>(0).amax().max(ADAPTIVE_LEVER_M * error.fixed_rows::<3>(3).amax())
                    / control.tolerance_m_s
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
            self.history = Some(StepHistory {
                velocity_end: end_velocity,
                velocity_change: end_velocity - start_velocity,
                dt_s: dt,
                external: self.external,
            });
            self.next_dt_s = (dt * resize.min(2.0)).clamp(control.min_dt_s, control.max_dt_s);
        }
        Ok(())
    }
}
