//! Running a prepared scenario ([`crate::io::scenario`]): the miner alone, or the pipeline with or
//! without its hose, stepped at the system's time step and sampled into the output columns.

use crate::error::{Error, Result};
use crate::io::columns::*;
use crate::io::scenario::{PreparedScenario, ScenarioKind};
use crate::physics::Miner;
use crate::physics::Seafloor;

impl PreparedScenario {
    /// Commands (left track, right track, ship vx, ship vy) in force at time `t_s`.
    pub fn command_at(&self, t_s: f64) -> [f64; 4] {
        // A control takes effect from the first step that starts at or after its time.
        let tolerance = 1e-9 * self.dt_s;
        self.schedule.iter().take_while(|(t, _)| *t <= t_s + tolerance).last().map(|(_, c)| *c).unwrap_or([0.0; 4])
    }

    pub fn resolved_json(&self) -> String {
        serde_json::json!({
            "scenario": self.spec,
            "scenario_source": self.source_name,
            "system_file": self.system_path.display().to_string(),
            "system": self.system,
            "dt_s": self.dt_s,
        })
        .to_string()
    }

    /// Runs the scenario; `record_elements` keeps every (miner) element's loads at every sample.
    pub fn run(&self, record_elements: bool) -> Result<RunOutput> {
        self.run_with_progress(record_elements, &mut |_, _| true)
    }

    /// [`Self::run`], telling `progress` (simulated time, duration, s) at every sample; the run stops
    /// (an error) when it returns false (a Ctrl-C in the caller).
    pub fn run_with_progress(&self, record_elements: bool, progress: &mut dyn FnMut(f64, f64) -> bool) -> Result<RunOutput> {
        match self.kind {
            ScenarioKind::Miner => self.run_miner(record_elements, progress),
            ScenarioKind::Pipeline | ScenarioKind::PipelineWithHose => self.run_pipeline(progress),
        }
    }

    fn told(&self, progress: &mut dyn FnMut(f64, f64) -> bool, t: f64) -> Result<()> {
        if progress(t, self.spec.duration_s) {
            Ok(())
        } else {
            Err(Error::Simulation(format!("{}: stopped by the caller at t = {t:.1} s", self.source_name)))
        }
    }

    fn run_pipeline(&self, progress: &mut dyn FnMut(f64, f64) -> bool) -> Result<RunOutput> {
        use crate::physics::{static_pipeline, Integrator};
        use crate::physics::Ship;
        let mut ship = Ship::new(&self.system.ship, self.spec.initial.ship_x_m, self.spec.initial.ship_y_m);
        let (top, _) = ship.hang_off(0.0);
        let hose_end = self.spec.hose_end.as_ref().filter(|_| self.kind == ScenarioKind::PipelineWithHose);
        let floor_z = -self.system.water.depth_m;
        let anchor_at = |t: f64| {
            hose_end.map(|end| {
                let ([x, y], heading) = end.at(t);
                (nalgebra::Vector3::new(x, y, floor_z + end.height_above_seafloor_m), heading)
            })
        };
        let (mut chain, layout) = static_pipeline(&self.system, top, self.current.clone(), anchor_at(0.0).map(|(p, _)| p))
            .map_err(|e| Error::Simulation(format!("{}: initial static shape: {e}", self.source_name)))?;
        let columns: Vec<&'static str> =
            if hose_end.is_some() { PIPELINE_COLUMNS.iter().chain(HOSE_COLUMNS.iter()).copied().collect() } else { PIPELINE_COLUMNS.to_vec() };
        let integrator = Integrator::from_solver(&self.system.solver);
        self.check_output(columns.len() + (chain.len() + 1) * 3)?;
        let mut data = Vec::with_capacity(self.samples * columns.len());
        let mut shape = Vec::with_capacity(self.samples * (chain.len() + 1) * 3);
        let mut t = 0.0;
        for sample in 0..self.samples {
            let command = self.command_at(t);
            let joints = chain.joint_forces();
            record_pipeline_row(&chain, &layout, &ship, &joints, t, command, &mut data);
            if let Some((_, heading)) = anchor_at(t) {
                record_hose_row(&chain, &layout, &joints, heading, &mut data);
            }
            chain.joint_points().for_each(|p| shape.extend_from_slice(p.as_slice()));
            self.told(progress, t)?;
            if sample + 1 == self.samples {
                break;
            }
            for k in 0..self.steps_per_sample {
                let step_start = (sample * self.steps_per_sample + k) as f64 * self.dt_s;
                let c = self.command_at(step_start);
                ship.advance([c[2], c[3]], self.dt_s);
                let step_end = step_start + self.dt_s;
                let (p, v) = ship.hang_off(step_end);
                chain.top.point_m = p;
                chain.top.velocity_m_s = v;
                if let (Some((end, _)), Some((start, _))) = (anchor_at(step_end), anchor_at(step_start)) {
                    if let Some(b) = chain.bottom.as_mut() {
                        b.point_m = end;
                        b.velocity_m_s = (end - start) / self.dt_s;
                    }
                }
                chain
                    .step(self.dt_s, integrator)
                    .map_err(|e| Error::Simulation(format!("{}: at t = {step_start:.3} s: {e}", self.source_name)))?;
            }
            t = ((sample + 1) * self.steps_per_sample) as f64 * self.dt_s;
        }
        Ok(RunOutput {
            columns,
            rows: self.samples,
            data,
            elements: None,
            pipe_shape_m: Some((chain.len() + 1, shape)),
            pipe_modules_m: None,
            resolved_json: self.resolved_json(),
        })
    }

    fn check_output(&self, values_per_sample: usize) -> Result<()> {
        Ok(check_output_size(
            &self.source_name,
            self.samples as f64,
            values_per_sample,
            ("duration_s", self.spec.duration_s),
            ("sample_interval_s", self.spec.sample_interval_s),
        )?)
    }

    fn run_miner(&self, record_elements: bool, progress: &mut dyn FnMut(f64, f64) -> bool) -> Result<RunOutput> {
        let floor = Seafloor::flat_at_depth(self.system.water.depth_m);
        let mut miner = Miner::new(&self.system);
        miner.place_at_rest(&floor, self.spec.initial.x_m, self.spec.initial.y_m, self.spec.initial.yaw_deg.to_radians());
        let ncol = COLUMNS.len();
        let per_element = if record_elements { 7 * 2 * miner.params.elements_per_track } else { 0 };
        self.check_output(ncol + per_element)?;
        let mut data = Vec::with_capacity(self.samples * ncol);
        let mut elements = record_elements.then(|| ElementRecord {
            elements_per_track: miner.params.elements_per_track,
            ..Default::default()
        });
        let mut yaw_unwrapped = self.spec.initial.yaw_deg.to_radians();
        let mut since_last_row = crate::physics::StepTally::default();
        let mut t = 0.0;
        for sample in 0..self.samples {
            let c = self.command_at(t);
            let command = [c[0], c[1]];
            let (_, _, yaw) = miner.state.orientation.euler_angles();
            yaw_unwrapped = crate::math::unwrap_rad(yaw_unwrapped, yaw);
            record_row(&miner, t, command, yaw_unwrapped, &since_last_row, &mut data);
            since_last_row = crate::physics::StepTally::default();
            if let Some(rec) = elements.as_mut() {
                record_elements_row(&miner, rec);
            }
            self.told(progress, t)?;
            if sample + 1 == self.samples {
                break;
            }
            for k in 0..self.steps_per_sample {
                let step_start = (sample * self.steps_per_sample + k) as f64 * self.dt_s;
                let c = self.command_at(step_start);
                let info = miner
                    .step(&floor, [c[0], c[1]], self.dt_s)
                    .map_err(|e| Error::Simulation(format!("{}: at t = {step_start:.3} s: {e}", self.source_name)))?;
                since_last_row.add(&info);
            }
            t = ((sample + 1) * self.steps_per_sample) as f64 * self.dt_s;
        }
        Ok(RunOutput { columns: COLUMNS.to_vec(), rows: self.samples, data, elements, pipe_shape_m: None, pipe_modules_m: None, resolved_json: self.resolved_json() })
    }
}
