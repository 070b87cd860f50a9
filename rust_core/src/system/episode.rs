//! One mining run: the coupled system on a path, with its progress, its limits and its statistics. The
//! batch, `deepsea evaluate` and the RL environment all step this; it knows nothing of rewards.

use crate::config::SystemConfig;
use crate::error::{Error, Result};
use crate::math::{unwrap_rad, wrap_angle_rad};
use crate::physics::CurrentProfile;
use crate::physics::StepTally;
use crate::physics::{CoupledSystem, StaticStarts};
use crate::system::BaselineController;
use crate::system::{read_limits, LimitMonitor, LimitReading, Violation};
use crate::system::{MiningPath, Projection};

#[derive(Debug, Clone, PartialEq)]
pub enum Status {
    Running,
    /// The miner reached the path's end.
    Completed,
    /// A limit of `[limits]` was broken (the violations say which).
    LimitBroken,
    /// `limits.time_cap_s` passed first.
    TimeCapped,
    /// The simulation failed (blew up, or a solve diverged); the message says how.
    Failed(String),
}

impl Status {
    pub fn name(&self) -> &'static str {
        match self {
            Status::Running => "running",
            Status::Completed => "completed",
            Status::LimitBroken => "limit_broken",
            Status::TimeCapped => "time_capped",
            Status::Failed(_) => "failed",
        }
    }
}

/// Running statistics over every pipeline step (not only the recorded rows).
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeStats {
    pub steps: usize,
    pub cross_track_sq_sum_m2: f64,
    pub cross_track_max_m: f64,
    pub lift_deflection_max_deg: f64,
    /// Largest deflection on straights before the first turn, and from the first turn on.
    pub lift_deflection_max_first_straight_deg: f64,
    pub lift_deflection_max_from_first_turn_deg: f64,
    /// Hose force on the miner in its body frame (x forward, y left, z up): extremes and sum, N.
    pub hose_force_min_n: [f64; 3],
    pub hose_force_max_n: [f64; 3],
    pub hose_force_sum_n: [f64; 3],
    pub hose_max_tension_n: f64,
    /// The lift pipe's tension at the hang-off: extremes, N (what a sea's heave changes most).
    pub lift_top_tension_min_n: f64,
    pub lift_top_tension_max_n: f64,
    pub buffer_clearance_min_m: f64,
    pub miner_unconverged_steps: usize,
    pub miner_commands_clipped: usize,
}

impl Default for EpisodeStats {
    fn default() -> Self {
        EpisodeStats {
            steps: 0,
            cross_track_sq_sum_m2: 0.0,
            cross_track_max_m: 0.0,
            lift_deflection_max_deg: 0.0,
            lift_deflection_max_first_straight_deg: 0.0,
            lift_deflection_max_from_first_turn_deg: 0.0,
            hose_force_min_n: [f64::INFINITY; 3],
            hose_force_max_n: [f64::NEG_INFINITY; 3],
            hose_force_sum_n: [0.0; 3],
            hose_max_tension_n: 0.0,
            lift_top_tension_min_n: f64::INFINITY,
            lift_top_tension_max_n: f64::NEG_INFINITY,
            buffer_clearance_min_m: f64::INFINITY,
            miner_unconverged_steps: 0,
            miner_commands_clipped: 0,
        }
    }
}

impl EpisodeStats {
    pub fn cross_track_rms_m(&self) -> f64 {
        if self.steps == 0 {
            0.0
        } else {
            (self.cross_track_sq_sum_m2 / self.steps as f64).sqrt()
        }
    }
    pub fn hose_force_mean_n(&self) -> [f64; 3] {
        let n = self.steps.max(1) as f64;
        self.hose_force_sum_n.map(|v| v / n)
    }
}

/// How far back and ahead of the arc length reached the projection looks, m: less than the along-path
/// distance between neighbouring lanes, so a miner off its lane is not taken to be on the next one.
pub const PROJECTION_WINDOW_M: f64 = 30.0;

#[derive(Debug, Clone)]
pub struct Episode {
    pub system: CoupledSystem,
    pub path: MiningPath,
    pub controller: BaselineController,
    pub monitor: LimitMonitor,
    /// Where the miner is on the path now.
    pub at: Projection,
    /// Farthest arc length reached, m.
    pub s_reached_m: f64,
    pub reading: LimitReading,
    pub violations: Vec<Violation>,
    pub status: Status,
    pub stats: EpisodeStats,
    /// The command of the last step (left, right, ship vx, ship vy) and what the miner's steps flagged.
    pub last_command: [f64; 4],
    pub last_tally: StepTally,
    pub yaw_unwrapped_rad: f64,
    first_turn_s_m: f64,
    completion_tolerance_m: f64,
    completion_cross_track_m: f64,
    time_cap_s: f64,
}

impl Episode {
    /// The miner at rest at the path's start facing along it, the buffer (under the ship) trailing it by
    /// `controller.buffer_trail_distance_m`, the pipeline in its static shape.
    pub fn new(config: &SystemConfig, path: MiningPath, current: CurrentProfile) -> Result<Self> {
        Self::with_offset(config, path, current, 0.0, 0.0)
    }

    /// As [`Episode::new`], with the miner `lateral_m` to the left of the path's start and turned
    /// `heading_offset_rad` from it (the ship and buffer trail the miner along the path's heading).
    pub fn with_offset(
        config: &SystemConfig,
        path: MiningPath,
        current: CurrentProfile,
        lateral_m: f64,
        heading_offset_rad: f64,
    ) -> Result<Self> {
        Self::with_offset_reusing(config, path, current, lateral_m, heading_offset_rad, &mut StaticStarts::default())
    }

    /// As [`Episode::with_offset`], the pipeline's in-plane static shape taken from `starts` when solved
    /// before (an env's resets keep theirs).
    pub fn with_offset_reusing(
        config: &SystemConfig,
        path: MiningPath,
        current: CurrentProfile,
        lateral_m: f64,
        heading_offset_rad: f64,
        starts: &mut StaticStarts,
    ) -> Result<Self> {
        let (start, heading) = path.point_at(0.0);
        let miner_xy = [start[0] - lateral_m * heading.sin(), start[1] + lateral_m * heading.cos()];
        let trail = config.controller.buffer_trail_distance_m;
        // The ship trails the miner along the miner's heading, so the initial static shape lies in one
        // vertical plane: the static solver converges only in such a plane (static_pipeline).
        let miner_heading = heading + heading_offset_rad;
        let ship = [miner_xy[0] - trail * miner_heading.cos(), miner_xy[1] - trail * miner_heading.sin()];
        let system = CoupledSystem::new_reusing(config, miner_xy, heading + heading_offset_rad, ship, current, starts)?;
        let first_turn_s_m = path.first_turn_start_m();
        let mut episode = Episode {
            at: path.project_within(start, 0.0, PROJECTION_WINDOW_M),
            path,
            controller: BaselineController::new(config),
            monitor: LimitMonitor::new(&config.limits),
            s_reached_m: 0.0,
            reading: read_limits(&system),
            system,
            violations: Vec::new(),
            status: Status::Running,
            stats: EpisodeStats::default(),
            last_command: [0.0; 4],
            last_tally: StepTally::default(),
            yaw_unwrapped_rad: heading + heading_offset_rad,
            first_turn_s_m,
            completion_tolerance_m: config.controller.completion_tolerance_m,
            completion_cross_track_m: config.controller.completion_cross_track_m,
            time_cap_s: config.limits.time_cap_s,
        };
        episode.at = episode.project();
        Ok(episode)
    }

    pub fn is_running(&self) -> bool {
        self.status == Status::Running
    }

    pub fn time_s(&self) -> f64 {
        self.system.time_s
    }

    fn project(&self) -> Projection {
        let p = self.system.miner.state.position_m;
        self.path.project_within(
            [p.x, p.y],
            self.s_reached_m - PROJECTION_WINDOW_M,
            self.s_reached_m + PROJECTION_WINDOW_M,
        )
    }

    /// The baseline controller's command for the current state.
    pub fn baseline_command(&mut self) -> [f64; 4] {
        let finished = !self.is_running();
        self.controller.command_held(&self.system, &self.path, &self.at, finished)
    }

    /// Heading of the miner minus the path's, rad.
    pub fn heading_error_rad(&self) -> f64 {
        wrap_angle_rad(self.yaw_unwrapped_rad - self.at.heading_rad)
    }

    /// One pipeline step; then progress, limits and statistics. A run that is over refuses to step.
    pub fn step(&mut self, command: [f64; 4]) -> Result<()> {
        if !self.is_running() {
            return Err(Error::Simulation(format!(
                "the run is over ({}); reset it before stepping",
                self.status.name()
            )));
        }
        let tally = match self.system.step([command[0], command[1]], [command[2], command[3]]) {
            Ok(t) => t,
            Err(e) => {
                let message = format!("at t = {:.1} s: {e}", self.system.time_s);
                self.status = Status::Failed(message.clone());
                return Err(Error::Simulation(message));
            }
        };
        self.last_command = command;
        self.last_tally = tally;
        let (_, _, yaw) = self.system.miner.state.orientation.euler_angles();
        self.yaw_unwrapped_rad = unwrap_rad(self.yaw_unwrapped_rad, yaw);
        self.at = self.project();
        self.s_reached_m = self.s_reached_m.max(self.at.s_m);
        self.reading = LimitReading { cross_track_m: self.at.cross_track_m, ..read_limits(&self.system) };
        let driving = command[0].abs().max(command[1].abs()) > 0.01;
        let dt = self.system.dt_s();
        let broken = self.monitor.check(&self.reading, driving, self.system.time_s, dt);
        self.accumulate(&tally);
        if !broken.is_empty() {
            self.violations.extend(broken);
            self.status = Status::LimitBroken;
        } else if self.at.s_m >= self.path.length_m - self.completion_tolerance_m
            && self.at.cross_track_m.abs() <= self.completion_cross_track_m
        {
            self.status = Status::Completed;
        } else if self.system.time_s >= self.time_cap_s - 1e-9 {
            self.status = Status::TimeCapped;
        }
        Ok(())
    }

    fn accumulate(&mut self, tally: &StepTally) {
        let st = &mut self.stats;
        st.steps += 1;
        let e = self.at.cross_track_m;
        st.cross_track_sq_sum_m2 += e * e;
        st.cross_track_max_m = st.cross_track_max_m.max(e.abs());
        let d = self.reading.lift_deflection_deg;
        st.lift_deflection_max_deg = st.lift_deflection_max_deg.max(d);
        if self.at.s_m < self.first_turn_s_m {
            st.lift_deflection_max_first_straight_deg = st.lift_deflection_max_first_straight_deg.max(d);
        } else {
            st.lift_deflection_max_from_first_turn_deg = st.lift_deflection_max_from_first_turn_deg.max(d);
        }
        let f = self.system.hose_force_body_n();
        for k in 0..3 {
            st.hose_force_min_n[k] = st.hose_force_min_n[k].min(f[k]);
            st.hose_force_max_n[k] = st.hose_force_max_n[k].max(f[k]);
            st.hose_force_sum_n[k] += f[k];
        }
        st.hose_max_tension_n = st.hose_max_tension_n.max(self.reading.hose_max_tension_n);
        let top = self.system.lift_top_tension_n();
        st.lift_top_tension_min_n = st.lift_top_tension_min_n.min(top);
        st.lift_top_tension_max_n = st.lift_top_tension_max_n.max(top);
        st.buffer_clearance_min_m = st.buffer_clearance_min_m.min(self.reading.buffer_clearance_m);
        st.miner_unconverged_steps += tally.unconverged;
        st.miner_commands_clipped += usize::from(tally.clipped);
    }

    /// Runs the baseline controller until the run is over; returns the steps taken.
    pub fn run_baseline(&mut self) -> Result<usize> {
        let mut steps = 0;
        while self.is_running() {
            let c = self.baseline_command();
            self.step(c)?;
            steps += 1;
        }
        Ok(steps)
    }
}
