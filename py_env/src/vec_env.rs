//! The RL environment core (`deepsea_core::rl::VecEnvCore`) for Python: argument conversion, numpy
//! arrays, error mapping and GIL release only.

use std::path::PathBuf;

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use deepsea_core::io::env::EnvArgs;
use deepsea_core::rl::{
    ActionMode, Progress, StepResult, VecEnvCore as Core, ACT, COST_TERMS, OBS, OBSERVATION_BOUND, OBSERVATION_NAMES,
    PENALTY_TERM_NAMES, REWARD_TERMS,
};

use crate::args::{float_arg, int_arg, randomize_arg, str_arg, table_arg};
use crate::{detached, parse_overrides, to_py_err};

#[pyclass(module = "deepsea_gym._core")]
pub struct VecEnvCore {
    inner: Core,
}

/// The rows' first `width` entries as a (rows, width) array.
fn rows<'py, const N: usize>(
    py: Python<'py>,
    rows: impl ExactSizeIterator<Item = [f32; N]>,
    width: usize,
) -> Bound<'py, PyArray2<f32>> {
    let mut a = Array2::<f32>::zeros((rows.len(), width));
    for (i, o) in rows.enumerate() {
        a.row_mut(i).as_slice_mut().expect("rows are contiguous").copy_from_slice(&o[..width]);
    }
    a.into_pyarray(py)
}

fn observations<'py>(py: Python<'py>, core: &Core) -> Bound<'py, PyArray2<f32>> {
    rows(py, core.observations.iter().copied(), core.observation_len())
}

/// Where episodes stand, one array (or list) per key over the envs: the progress keys of the env's info.
fn set_progress<'py>(py: Python<'py>, d: &Bound<'py, PyDict>, progress: &[&Progress]) -> PyResult<()> {
    let column = |f: fn(&Progress) -> f64| progress.iter().map(|p| f(p)).collect::<Vec<f64>>().into_pyarray(py);
    d.set_item("time_s", column(|p| p.time_s))?;
    d.set_item("path_s_m", column(|p| p.path_s_m))?;
    d.set_item("path_length_m", column(|p| p.path_length_m))?;
    d.set_item("path", progress.iter().map(|p| p.path.clone()).collect::<Vec<_>>())?;
    d.set_item("cross_track_m", column(|p| p.cross_track_m))?;
    d.set_item("lift_deflection_deg", column(|p| p.lift_deflection_deg))?;
    d.set_item("status", progress.iter().map(|p| p.status).collect::<Vec<_>>())?;
    let mut f = Array2::<f64>::zeros((progress.len(), 3));
    for (i, p) in progress.iter().enumerate() {
        f.row_mut(i).as_slice_mut().expect("contiguous").copy_from_slice(&p.hose_force_body_n);
    }
    d.set_item("hose_force_body_n", f.into_pyarray(py))?;
    d.set_item("path_seed", progress.iter().map(|p| p.path_seed).collect::<Vec<_>>())?;
    d.set_item(
        "reset_redraws",
        progress.iter().map(|p| i64::from(p.reset_redraws)).collect::<Vec<i64>>().into_pyarray(py),
    )?;
    d.set_item("reset_redraw_reason", progress.iter().map(|p| p.reset_redraw_reason.clone()).collect::<Vec<_>>())?;
    Ok(())
}

/// One step of every env as named arrays (the `_StepRecord` of `_core.pyi`).
fn step_record<'py>(py: Python<'py>, core: &Core, results: &[StepResult]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let bools = |f: fn(&StepResult) -> bool| results.iter().map(f).collect::<Vec<bool>>().into_pyarray(py);
    d.set_item("obs", observations(py, core))?;
    d.set_item("rewards", results.iter().map(|r| r.reward).collect::<Vec<f64>>().into_pyarray(py))?;
    d.set_item("terminated", bools(|r| r.terminated))?;
    d.set_item("truncated", bools(|r| r.truncated))?;
    d.set_item("is_success", bools(|r| r.is_success))?;
    let mut terms = Array2::<f64>::zeros((results.len(), REWARD_TERMS.len()));
    for (i, r) in results.iter().enumerate() {
        terms.row_mut(i).as_slice_mut().expect("contiguous").copy_from_slice(&r.terms.to_array());
    }
    d.set_item("reward_terms", terms.into_pyarray(py))?;
    d.set_item("cost", results.iter().map(|r| r.cost).collect::<Vec<f64>>().into_pyarray(py))?;
    let mut costs = Array2::<f64>::zeros((results.len(), COST_TERMS.len()));
    for (i, r) in results.iter().enumerate() {
        costs.row_mut(i).as_slice_mut().expect("contiguous").copy_from_slice(&r.cost_terms.to_array());
    }
    d.set_item("cost_terms", costs.into_pyarray(py))?;
    d.set_item("actions_clipped", results.iter().map(|r| r.actions_clipped).collect::<Vec<u32>>().into_pyarray(py))?;
    d.set_item("command_limited", bools(|r| r.ship_speed_limited || r.tracks_limited))?;
    set_progress(py, &d, &results.iter().map(|r| &r.progress).collect::<Vec<_>>())?;
    d.set_item("ended", bools(|r| r.final_observation.is_some()))?;
    d.set_item("reset_step", bools(|r| r.reset_step))?;
    d.set_item(
        "final_observation",
        rows(py, results.iter().map(|r| r.final_observation.unwrap_or([0.0; OBS])), core.observation_len()),
    )?;
    d.set_item("episode_return", results.iter().map(|r| r.episode_return).collect::<Vec<f64>>().into_pyarray(py))?;
    d.set_item("episode_length", results.iter().map(|r| r.episode_length).collect::<Vec<u32>>().into_pyarray(py))?;
    let violations = PyList::empty(py);
    for r in results {
        violations.append(r.violations.clone())?;
    }
    d.set_item("limit_violations", violations)?;
    d.set_item("simulation_failed", results.iter().map(|r| r.failure.clone()).collect::<Vec<_>>())?;
    Ok(d)
}

#[pymethods]
impl VecEnvCore {
    /// The env's arguments are converted here and checked in `deepsea_core::io::env`; one not given
    /// (or None) takes `EnvArgs::default()`'s value, the default `ENV_ARGUMENTS` declares.
    #[new]
    #[pyo3(signature = (*, num_envs = None, path = None, system = None, overrides = None, config_dir = None,
        env_config = None, reward = None, randomize = None, control_dt_s = None, max_episode_steps = None,
        threads = None, autoreset_mode = None, action_mode = None, residual = None, hose_band = None, cost = None,
        termination = None, task = None, seed = None))]
    fn new(
        py: Python<'_>,
        num_envs: Option<&Bound<'_, PyAny>>,
        path: Option<&Bound<'_, PyAny>>,
        system: Option<&Bound<'_, PyAny>>,
        overrides: Option<&Bound<'_, PyAny>>,
        config_dir: Option<PathBuf>,
        env_config: Option<PathBuf>,
        reward: Option<&Bound<'_, PyAny>>,
        randomize: Option<&Bound<'_, PyAny>>,
        control_dt_s: Option<&Bound<'_, PyAny>>,
        max_episode_steps: Option<&Bound<'_, PyAny>>,
        threads: Option<&Bound<'_, PyAny>>,
        autoreset_mode: Option<&Bound<'_, PyAny>>,
        action_mode: Option<&Bound<'_, PyAny>>,
        residual: Option<&Bound<'_, PyAny>>,
        hose_band: Option<&Bound<'_, PyAny>>,
        cost: Option<&Bound<'_, PyAny>>,
        termination: Option<&Bound<'_, PyAny>>,
        task: Option<&Bound<'_, PyAny>>,
        seed: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let table = |name: &str, value: Option<&Bound<'_, PyAny>>| value.map(|v| table_arg(name, v)).transpose();
        let defaults = EnvArgs::default();
        let (randomize, randomize_ranges) =
            randomize.map(randomize_arg).transpose()?.unwrap_or((defaults.randomize, None));
        let overrides = table("overrides", overrides)?;
        let args = EnvArgs {
            num_envs: num_envs.map(|v| int_arg("num_envs", v)).transpose()?.unwrap_or(defaults.num_envs),
            threads: threads.map(|t| int_arg("threads", t)).transpose()?.unwrap_or(defaults.threads),
            autoreset: autoreset_mode
                .map(|v| str_arg("autoreset_mode", v))
                .transpose()?
                .unwrap_or_else(|| defaults.autoreset.clone()),
            path: path.map(|v| str_arg("path", v)).transpose()?.unwrap_or_else(|| defaults.path.clone()),
            system: system.map(|s| str_arg("system", s)).transpose()?.unwrap_or_else(|| defaults.system.clone()),
            config_dir,
            env_config,
            reward: table("reward", reward)?,
            randomize,
            randomize_ranges,
            residual: table("residual", residual)?,
            hose_band: table("hose_band", hose_band)?,
            cost: table("cost", cost)?,
            termination: table("termination", termination)?,
            task: table("task", task)?,
            control_dt_s: control_dt_s.map(|v| float_arg("control_dt_s", v)).transpose()?,
            max_episode_steps: max_episode_steps.map(|v| int_arg("max_episode_steps", v)).transpose()?,
            action_mode: action_mode
                .map(|v| str_arg("action_mode", v))
                .transpose()?
                .unwrap_or_else(|| defaults.action_mode.clone()),
            seed: seed.map(|v| int_arg("seed", v)).transpose()?,
            ..defaults
        };
        let inner = detached(py, move || {
            let args = EnvArgs { overrides: parse_overrides(overrides.as_ref())?, ..args };
            args.build()
        })?;
        Ok(VecEnvCore { inner })
    }

    /// Every keyword argument of the env and the vector envs (`deepsea_core::io::env::ENV_ARGUMENTS`):
    /// name, python_type, default, fronts, core, meaning.
    #[staticmethod]
    fn env_arguments(py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
        Ok(pythonize::pythonize(py, &deepsea_core::io::env::ENV_ARGUMENTS)?)
    }

    /// Worker threads stepping the batch.
    #[getter]
    fn threads(&self) -> usize {
        self.inner.threads()
    }

    #[getter]
    fn num_envs(&self) -> usize {
        self.inner.num_envs()
    }

    #[getter]
    fn control_dt_s(&self) -> f64 {
        self.inner.spec().env.control_dt_s
    }

    #[getter]
    fn max_episode_steps(&self) -> u32 {
        self.inner.spec().env.max_episode_steps
    }

    #[setter]
    fn set_max_episode_steps(&mut self, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let steps = deepsea_core::io::env::episode_step_cap(int_arg("max_episode_steps", value)?)
            .map_err(|e| crate::to_py_err(e.into()))?;
        self.inner.set_max_episode_steps(steps);
        Ok(())
    }

    /// (max track speed, max ship speed), m/s: what an action of 1 means.
    #[getter]
    fn action_scale(&self) -> (f64, f64) {
        (self.inner.spec().system.miner.drive.max_speed_m_s, self.inner.spec().system.ship.max_speed_m_s)
    }

    /// Every observation entry's name, the turn entries last (an env has the first `observation_len`).
    #[staticmethod]
    fn observation_names() -> Vec<&'static str> {
        OBSERVATION_NAMES.to_vec()
    }

    /// The entries of this env's observation.
    #[getter]
    fn observation_len(&self) -> usize {
        self.inner.observation_len()
    }

    /// Every observation entry lies in +-this.
    #[staticmethod]
    fn observation_bound() -> f64 {
        OBSERVATION_BOUND
    }

    #[staticmethod]
    fn reward_terms() -> Vec<&'static str> {
        REWARD_TERMS.to_vec()
    }

    /// The reward terms that `task={"penalty_cap": C}` holds together.
    #[staticmethod]
    fn penalty_terms() -> Vec<&'static str> {
        PENALTY_TERM_NAMES.to_vec()
    }

    #[staticmethod]
    fn cost_terms() -> Vec<&'static str> {
        COST_TERMS.to_vec()
    }

    /// The resolved env config (reward weights, bands, ranges, endings) as a dict.
    fn env_config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        // Straight from the struct (not through a JSON value, whose maps sort their keys): the sections and
        // names in the config's own order.
        Ok(pythonize::pythonize(py, &self.inner.spec().env)?)
    }

    /// The resolved system config the envs run, overrides applied, as a dict.
    fn system_config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(pythonize::pythonize(py, &self.inner.spec().system)?)
    }

    /// Resets every env (with one seed per env, or continuing their streams); returns the observations.
    #[pyo3(signature = (seeds = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seeds: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let seeds = seeds.map(seeds_arg).transpose()?;
        let inner = &mut self.inner;
        detached(py, move || inner.reset_all(seeds.as_deref()))?;
        Ok(observations(py, &self.inner))
    }

    /// Resets env `index` alone; returns its observation.
    #[pyo3(signature = (index, seed = None))]
    fn reset_one<'py>(
        &mut self,
        py: Python<'py>,
        index: usize,
        seed: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        self.check_index(index)?;
        let given = seed.map(|s| int_arg("seed", s)).transpose()?;
        let inner = &mut self.inner;
        detached(py, move || {
            let seed = given.map(|g| deepsea_core::io::env::seeds("seed", &[g]).map(|s| s[0])).transpose()?;
            inner.reset_one(index, seed)
        })?;
        Ok(self.inner.observations[index][..self.inner.observation_len()].to_vec().into_pyarray(py))
    }

    /// Steps every env with `actions` (num_envs x 4, float32); returns the step's record, named arrays
    /// over the envs (`_StepRecord` in `_core.pyi`).
    fn step<'py>(&mut self, py: Python<'py>, actions: PyReadonlyArray2<'py, f32>) -> PyResult<Bound<'py, PyDict>> {
        self.check_actions(actions.clone())?;
        let flat: Vec<f32> = actions.as_array().iter().copied().collect();
        let inner = &mut self.inner;
        let results = detached(py, move || inner.step(&flat))?;
        step_record(py, &self.inner, &results)
    }

    /// The action modes that have an action equal to the baseline's (what `baseline_actions` serves).
    #[staticmethod]
    fn baseline_action_modes() -> Vec<&'static str> {
        ActionMode::NAMED.iter().filter(|(_, m)| m.has_baseline_action()).map(|(n, _)| *n).collect()
    }

    /// Every env's action that drives now as the baseline controller would (num_envs x 4, float32): the
    /// target of an imitation of the baseline. A ConfigError for the action modes that have none.
    fn baseline_actions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let actions = self.inner.baseline_actions().map_err(to_py_err)?;
        Ok(rows(py, actions.into_iter(), ACT))
    }

    /// Checks an action batch's shape as `step` does, without stepping: SB3's `step_async` refuses a wrong
    /// one at its call, not at `step_wait`'s.
    fn check_actions(&self, actions: PyReadonlyArray2<'_, f32>) -> PyResult<()> {
        let shape = actions.as_array().shape().to_vec();
        if shape.len() != 2 || shape[0] != self.inner.num_envs() || shape[1] != ACT {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "actions: shape {:?}, but must be (num_envs, 4) = ({}, 4)",
                shape,
                self.inner.num_envs()
            )));
        }
        Ok(())
    }

    /// Checks seeds as `reset` does, without resetting: SB3's `seed()` keeps them for the next reset and
    /// refuses a bad one at its call.
    fn check_seeds(&self, seeds: &Bound<'_, PyAny>) -> PyResult<()> {
        seeds_arg(seeds).map(|_| ())
    }

    /// Starts every env on a planned sweep episode (the JSON text of each, one per env), each reset
    /// returning to it; resets them all and returns the observations. An episode whose start cannot be
    /// built is an error naming it.
    fn set_sweep_episodes<'py>(
        &mut self,
        py: Python<'py>,
        episodes: Vec<String>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let inner = &mut self.inner;
        detached(py, move || {
            let starts = episodes
                .iter()
                .enumerate()
                .map(|(i, text)| {
                    let planned = crate::parse_sweep_episode(i, text)?;
                    deepsea_core::run::sweep::build_episode(&planned).map_err(|m| {
                        deepsea_core::Error::Simulation(format!("sweep episode {}: {m}", planned.episode_id))
                    })
                })
                .collect::<Result<Vec<_>, deepsea_core::Error>>()?;
            inner.set_starts(starts)
        })?;
        Ok(observations(py, &self.inner))
    }

    /// The sweep row (JSON text) of env `index`'s episode as it stands, for the planned episode `episode`
    /// (its JSON text) that env runs.
    fn sweep_row(&self, index: usize, episode: String) -> PyResult<String> {
        self.check_index(index)?;
        let planned = crate::parse_sweep_episode(0, &episode).map_err(crate::to_py_err)?;
        Ok(deepsea_core::run::sweep::finished_row(&planned, &self.inner.episodes[index]).to_string())
    }

    /// Env `index`'s stream before its episode's reset (seed bytes, stream, word position) and its
    /// actions since: the state a pickle carries.
    fn record<'py>(&self, py: Python<'py>, index: usize) -> PyResult<Bound<'py, PyAny>> {
        self.check_index(index)?;
        if self.inner.has_fixed_starts() {
            return Err(pyo3::exceptions::PyTypeError::new_err("an env running sweep episodes (set_sweep_episodes) cannot be pickled: its starts are not in its record"));
        }
        let ((seed, stream, word), actions) = self.inner.record(index);
        let flat: Vec<f32> = actions.iter().flatten().copied().collect();
        let rows = actions.len();
        let arr = Array2::from_shape_vec((rows, ACT), flat).expect("rows x 4");
        Ok((seed.to_vec(), stream, word.to_string(), arr.into_pyarray(py)).into_pyobject(py)?.into_any())
    }

    /// Rebuilds env `index` from a `record`.
    fn restore(
        &mut self,
        py: Python<'_>,
        index: usize,
        seed: Vec<u8>,
        stream: u64,
        word_pos: String,
        actions: PyReadonlyArray2<'_, f32>,
    ) -> PyResult<()> {
        self.check_index(index)?;
        let seed: [u8; 32] = seed
            .try_into()
            .map_err(|_| pyo3::exceptions::PyValueError::new_err("restore: the seed must be 32 bytes"))?;
        let word: u128 =
            word_pos.parse().map_err(|_| pyo3::exceptions::PyValueError::new_err("restore: bad word position"))?;
        let a = actions.as_array();
        let list: Vec<[f32; ACT]> = a.rows().into_iter().map(|r| [r[0], r[1], r[2], r[3]]).collect();
        let inner = &mut self.inner;
        detached(py, move || inner.restore(index, (seed, stream, word), &list))
    }

    /// What a frame needs of env `index`: the path, the miner, buffer and ship, the pipe's joints.
    fn render_data<'py>(&self, py: Python<'py>, index: usize) -> PyResult<Bound<'py, PyDict>> {
        self.check_index(index)?;
        let e = &self.inner.episodes[index];
        let s = &e.system;
        let d = PyDict::new(py);
        let samples = e.path.sampled_xy(deepsea_core::run::evaluate::PATH_DRAW_INTERVALS);
        let mut path = Array2::<f64>::zeros((samples.len(), 2));
        for (k, p) in samples.iter().enumerate() {
            path[[k, 0]] = p[0];
            path[[k, 1]] = p[1];
        }
        d.set_item("path_xy_m", path.into_pyarray(py))?;
        let m = s.miner.state.position_m;
        d.set_item("miner_m", vec![m.x, m.y, m.z])?;
        let (_, _, yaw) = s.miner.state.orientation.euler_angles();
        d.set_item("miner_yaw_rad", yaw)?;
        let b = s.chain.state.position_m[s.layout.buffer_index];
        d.set_item("buffer_m", vec![b.x, b.y, b.z])?;
        let (h, _) = s.ship.hang_off(s.time_s);
        d.set_item("ship_m", vec![h.x, h.y, h.z])?;
        let mut pipe = Array2::<f64>::zeros((s.chain.len() + 1, 3));
        for (i, p) in s.chain.joint_points().enumerate() {
            pipe.row_mut(i).as_slice_mut().expect("contiguous").copy_from_slice(p.as_slice());
        }
        d.set_item("pipe_m", pipe.into_pyarray(py))?;
        d.set_item("seafloor_z_m", s.floor.height_m)?;
        d.set_item("time_s", s.elapsed_s())?;
        d.set_item("path_s_m", e.at.s_m)?;
        d.set_item("cross_track_m", e.at.cross_track_m)?;
        d.set_item("lift_deflection_deg", e.reading.lift_deflection_deg)?;
        // What the frame's display shows beside the geometry.
        let spec = self.inner.spec();
        d.set_item("path_length_m", e.path.length_m)?;
        d.set_item("buffer_index", s.layout.buffer_index)?;
        let modules: Vec<[f64; 3]> = s.chain.attachment_points().map(|p| [p.x, p.y, p.z]).collect();
        d.set_item("modules_m", modules)?;
        let f = s.hose_force_body_n();
        d.set_item("hose_force_body_n", vec![f.x, f.y, f.z])?;
        let band = spec.env.hose_band;
        let bands = PyDict::new(py);
        bands.set_item("long_n", band.long_n.to_vec())?;
        bands.set_item("lat_n", band.lat_n.to_vec())?;
        bands.set_item("vert_n", band.vert_n.to_vec())?;
        d.set_item("hose_band_n", bands)?;
        d.set_item("lift_deflection_limit_deg", spec.system.limits.lift_deflection_max_deg)?;
        d.set_item("command_m_s", e.last_command.to_vec())?;
        let m = &spec.system.miner;
        d.set_item("miner_size_m", vec![m.length_m, m.width_m])?;
        d.set_item("miner_tracks_m", vec![m.track_width_m, m.track_spacing_m])?;
        Ok(d)
    }

    /// Env `index`'s run summary (status, statistics over every pipeline step, limit violations, the
    /// paper's values beside ours) as JSON text: the keys of `deepsea evaluate`'s summary.json.
    fn episode_summary(&self, index: usize) -> PyResult<String> {
        self.check_index(index)?;
        Ok(deepsea_core::run::evaluate::episode_summary(&self.inner.episodes[index]).to_string())
    }

    /// Where env `index`'s episode stands: the progress keys of the step record, over this one env
    /// (`deepsea_gym.env.progress_info` makes the info of it).
    fn progress<'py>(&self, py: Python<'py>, index: usize) -> PyResult<Bound<'py, PyDict>> {
        self.check_index(index)?;
        let d = PyDict::new(py);
        set_progress(py, &d, &[&self.inner.progress(index)])?;
        Ok(d)
    }
}

impl VecEnvCore {
    fn check_index(&self, index: usize) -> PyResult<()> {
        if index >= self.inner.num_envs() {
            return Err(pyo3::exceptions::PyIndexError::new_err(format!(
                "env index {index}: there are {} envs",
                self.inner.num_envs()
            )));
        }
        Ok(())
    }
}

/// A list of seeds as `reset` takes them: each converted here, all checked by the core's one seed rule.
fn seeds_arg(list: &Bound<'_, PyAny>) -> PyResult<Vec<u64>> {
    let given = list.try_iter()?.map(|s| int_arg("seed", &s?)).collect::<PyResult<Vec<i64>>>()?;
    deepsea_core::io::env::seeds("seed", &given).map_err(|e| to_py_err(e.into()))
}
