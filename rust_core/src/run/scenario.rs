//! Running a prepared scenario ([`crate::io::scenario`]): the miner alone, or the pipeline with or
//! without its hose, stepped at the system's time step and sampled into the output columns, either all
//! held for the caller ([`PreparedScenario::run`]) or handed on in chunks as the run goes
//! ([`PreparedScenario::stream`]), so that a run of any length is written in bounded memory.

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
            "element_lengths_m": crate::run::element_lengths_json(&self.system),
        })
        .to_string()
    }

    /// Runs the scenario; `record_elements` keeps every (miner) element's loads at every sample.
    pub fn run(&self, record_elements: bool) -> Result<RunOutput> {
        self.run_with_progress(record_elements, &mut |_, _| true)
    }

    /// [`Self::run`], telling `progress` (simulated time, duration, s) at every sample; the run stops
    /// (an error) when it returns false (a Ctrl-C in the caller). Refused before it allocates when its
    /// samples would take more than [`MAX_OUTPUT_BYTES`].
    pub fn run_with_progress(
        &self,
        record_elements: bool,
        progress: &mut dyn FnMut(f64, f64) -> bool,
    ) -> Result<RunOutput> {
        let mut samples = Samples::held(record_elements);
        let (columns, points) = self.drive(&mut samples, progress)?;
        let Samples { data, shape, elements, rows_total, .. } = samples;
        Ok(RunOutput {
            columns,
            rows: rows_total,
            data,
            elements,
            pipe_shape_m: (points > 0).then_some((points, shape)),
            pipe_modules_m: None,
            resolved_json: self.resolved_json(),
        })
    }

    /// Runs the scenario handing its samples to `sink` `chunk_rows` at a time (the last chunk may be
    /// shorter), holding no more than one chunk: the memory limit of [`Self::run`] does not apply, the
    /// sink decides what it can take (`SampleSink::begin`).
    pub fn stream(
        &self,
        chunk_rows: usize,
        sink: &mut dyn SampleSink,
        progress: &mut dyn FnMut(f64, f64) -> bool,
    ) -> Result<StreamedRun> {
        let mut samples = Samples::streamed(chunk_rows.max(1), sink);
        let (columns, points) = self.drive(&mut samples, progress)?;
        samples.flush()?;
        Ok(StreamedRun { columns, rows: samples.rows_total, shape_points: points, resolved_json: self.resolved_json() })
    }

    /// Steps the scenario into `out`; returns its columns and the pipe's point count (0 for the miner).
    fn drive(
        &self,
        out: &mut Samples,
        progress: &mut dyn FnMut(f64, f64) -> bool,
    ) -> Result<(Vec<&'static str>, usize)> {
        match self.kind {
            ScenarioKind::Miner => self.run_miner(out, progress),
            ScenarioKind::Pipeline | ScenarioKind::PipelineWithHose => self.run_pipeline(out, progress),
        }
    }

    fn told(&self, progress: &mut dyn FnMut(f64, f64) -> bool, t: f64) -> Result<()> {
        if progress(t, self.spec.duration_s) {
            Ok(())
        } else {
            Err(Error::Simulation(format!("{}: stopped by the caller at t = {t:.1} s", self.source_name)))
        }
    }

    fn run_pipeline(
        &self,
        out: &mut Samples,
        progress: &mut dyn FnMut(f64, f64) -> bool,
    ) -> Result<(Vec<&'static str>, usize)> {
        use crate::physics::Ship;
        use crate::physics::{static_pipeline, Integrator};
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
        let (mut chain, layout) =
            static_pipeline(&self.system, top, self.current.clone(), anchor_at(0.0).map(|(p, _)| p))
                .map_err(|e| Error::Simulation(format!("{}: initial static shape: {e}", self.source_name)))?;
        let columns: Vec<&'static str> = if hose_end.is_some() {
            PIPELINE_COLUMNS.iter().chain(HOSE_COLUMNS.iter()).copied().collect()
        } else {
            PIPELINE_COLUMNS.to_vec()
        };
        let integrator = Integrator::from_solver(&self.system.solver);
        let points = chain.len() + 1;
        out.begin(self, &columns, points)?;
        let mut t = 0.0;
        for sample in 0..self.samples {
            let command = self.command_at(t);
            let joints = chain.joint_forces();
            record_pipeline_row(&chain, &layout, &ship, &joints, t, command, &mut out.data);
            if let Some((_, heading)) = anchor_at(t) {
                record_hose_row(&chain, &layout, &joints, heading, &mut out.data);
            }
            chain.joint_points().for_each(|p| out.shape.extend_from_slice(p.as_slice()));
            out.end_row()?;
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
        Ok((columns, points))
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

    fn run_miner(
        &self,
        out: &mut Samples,
        progress: &mut dyn FnMut(f64, f64) -> bool,
    ) -> Result<(Vec<&'static str>, usize)> {
        let floor = Seafloor::flat_at_depth(self.system.water.depth_m);
        let mut miner = Miner::new(&self.system);
        miner.place_at_rest(
            &floor,
            self.spec.initial.x_m,
            self.spec.initial.y_m,
            self.spec.initial.yaw_deg.to_radians(),
        );
        if let Some(rec) = out.elements.as_mut() {
            rec.elements_per_track = miner.params.elements_per_track;
        }
        out.begin(self, &COLUMNS, 0)?;
        let mut yaw_unwrapped = self.spec.initial.yaw_deg.to_radians();
        let mut since_last_row = crate::physics::StepTally::default();
        let mut t = 0.0;
        for sample in 0..self.samples {
            let c = self.command_at(t);
            let command = [c[0], c[1]];
            let (_, _, yaw) = miner.state.orientation.euler_angles();
            yaw_unwrapped = crate::math::unwrap_rad(yaw_unwrapped, yaw);
            record_row(&miner, t, command, yaw_unwrapped, &since_last_row, &mut out.data);
            since_last_row = crate::physics::StepTally::default();
            if let Some(rec) = out.elements.as_mut() {
                record_elements_row(&miner, rec);
            }
            out.end_row()?;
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
        Ok((COLUMNS.to_vec(), 0))
    }
}

/// What a streamed run will hand on, told to its sink before the first step.
#[derive(Debug, Clone)]
pub struct StreamPlan<'a> {
    pub source_name: &'a str,
    pub columns: &'a [&'static str],
    pub samples: usize,
    /// The pipe's joint points in each sample's shape (0: a miner run, no shape).
    pub shape_points: usize,
    pub duration_s: f64,
    pub sample_interval_s: f64,
}

/// The receiver of a streamed run's samples ([`PreparedScenario::stream`]).
pub trait SampleSink {
    /// Before the first step: an error here (no room for the output, say) stops the run before it starts.
    fn begin(&mut self, plan: &StreamPlan) -> Result<()>;
    /// `rows` samples: `data` row-major (rows × columns), `shape_m` rows × points × 3 (empty for the miner).
    fn chunk(&mut self, rows: usize, data: &[f64], shape_m: &[f64]) -> Result<()>;
}

/// A streamed run's account: its columns and the number of samples handed on.
#[derive(Debug, Clone)]
pub struct StreamedRun {
    pub columns: Vec<&'static str>,
    pub rows: usize,
    pub shape_points: usize,
    pub resolved_json: String,
}

/// The samples of a run as it goes: all of them, or the current chunk of a streamed run.
struct Samples<'s> {
    data: Vec<f64>,
    shape: Vec<f64>,
    elements: Option<ElementRecord>,
    rows_held: usize,
    rows_total: usize,
    /// A streamed run's chunk length and sink.
    sink: Option<(usize, &'s mut dyn SampleSink)>,
}

impl<'s> Samples<'s> {
    fn held(record_elements: bool) -> Self {
        Samples {
            data: Vec::new(),
            shape: Vec::new(),
            elements: record_elements.then(ElementRecord::default),
            rows_held: 0,
            rows_total: 0,
            sink: None,
        }
    }

    fn streamed(chunk_rows: usize, sink: &'s mut dyn SampleSink) -> Self {
        Samples {
            data: Vec::new(),
            shape: Vec::new(),
            elements: None,
            rows_held: 0,
            rows_total: 0,
            sink: Some((chunk_rows, sink)),
        }
    }

    /// Before the first step: a held run checks its whole output against the memory limit and reserves
    /// it; a streamed run asks its sink.
    fn begin(&mut self, run: &PreparedScenario, columns: &[&'static str], points: usize) -> Result<()> {
        let rows = match &mut self.sink {
            None => {
                let per_element = self.elements.as_ref().map_or(0, |rec| 7 * 2 * rec.elements_per_track);
                run.check_output(columns.len() + points * 3 + per_element)?;
                run.samples
            }
            Some((chunk_rows, sink)) => {
                sink.begin(&StreamPlan {
                    source_name: &run.source_name,
                    columns,
                    samples: run.samples,
                    shape_points: points,
                    duration_s: run.spec.duration_s,
                    sample_interval_s: run.spec.sample_interval_s,
                })?;
                (*chunk_rows).min(run.samples)
            }
        };
        self.data.reserve_exact(rows * columns.len());
        self.shape.reserve_exact(rows * points * 3);
        Ok(())
    }

    fn end_row(&mut self) -> Result<()> {
        self.rows_held += 1;
        self.rows_total += 1;
        if matches!(self.sink, Some((chunk_rows, _)) if self.rows_held == chunk_rows) {
            self.flush()?;
        }
        Ok(())
    }

    /// Hands a streamed run's held rows to its sink (nothing for a held run).
    fn flush(&mut self) -> Result<()> {
        if let Some((_, sink)) = self.sink.as_mut() {
            if self.rows_held > 0 {
                sink.chunk(self.rows_held, &self.data, &self.shape)?;
            }
            self.data.clear();
            self.shape.clear();
            self.rows_held = 0;
        }
        Ok(())
    }
}
