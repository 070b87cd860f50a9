//! The RL environment core (`deepsea_core::rl::VecEnvCore`) for Python: argument conversion, numpy
//! arrays, error mapping and GIL release only.

use std::path::{Path, PathBuf};

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use deepsea_core::io::{find_config_dir, load_system};
use deepsea_core::rl::{ActionMode, EnvConfig, EnvSpec, PathSource, VecEnvCore as Core, ACT, OBSERVATION_NAMES, OBS, REWARD_TERMS};
use deepsea_core::ConfigError;

use crate::{detached, parse_overrides, resolve};

#[pyclass(module = "deepsea_gym._core")]
pub struct VecEnvCore {
    inner: Core,
}

fn observations<'py>(py: Python<'py>, core: &Core) -> Bound<'py, PyArray2<f32>> {
    let mut a = Array2::<f32>::zeros((core.num_envs(), OBS));
    for (i, o) in core.observations.iter().enumerate() {
        a.row_mut(i).as_slice_mut().expect("rows are contiguous").copy_from_slice(o);
    }
    a.into_pyarray(py)
}

#[pymethods]
impl VecEnvCore {
    #[new]
    #[pyo3(signature = (*, num_envs, path, system = "paper".to_string(), overrides_json = None, config_dir = None,
        env_config = None, reward_json = None, randomize = false, randomize_json = None, control_dt_s = None,
        max_episode_steps = None, threads = 1, autoreset = true, action_mode = "direct".to_string(),
        residual_json = None, hose_band_json = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        num_envs: usize,
        path: String,
        system: String,
        overrides_json: Option<String>,
        config_dir: Option<PathBuf>,
        env_config: Option<PathBuf>,
        reward_json: Option<String>,
        randomize: bool,
        randomize_json: Option<String>,
        control_dt_s: Option<f64>,
        max_episode_steps: Option<u32>,
        threads: usize,
        autoreset: bool,
        action_mode: String,
        residual_json: Option<String>,
        hose_band_json: Option<String>,
    ) -> PyResult<Self> {
        let inner = detached(py, move || {
            let system_path = resolve(&system, config_dir.as_deref())?;
            let config = load_system(&system_path, &parse_overrides(overrides_json.as_deref())?, "<overrides>")?;
            let dir = find_config_dir(config_dir.as_deref(), Path::new("."));
            let env_file = match env_config {
                Some(p) => p,
                None => dir
                    .as_ref()
                    .map(|d| d.join("env").join("mining.toml"))
                    .ok_or_else(|| ConfigError::single("<env kwargs>", "env_config", "", "cannot find configs/env/mining.toml; set DEEPSEA_CONFIG_DIR or pass env_config"))?,
            };
            let mut env = EnvConfig::load_with(
                &env_file,
                &[
                    ("reward", reward_json.as_deref()),
                    ("randomize", randomize_json.as_deref()),
                    ("residual", residual_json.as_deref()),
                    ("hose_band", hose_band_json.as_deref()),
                ],
            )?;
            if let Some(dt) = control_dt_s {
                if !(dt > 0.0 && dt <= 60.0 && dt.is_finite()) {
                    return Err(ConfigError::single("<env kwargs>", "control_dt_s", dt.to_string(), "must be in (0, 60] s").into());
                }
                env.control_dt_s = dt;
            }
            if let Some(m) = max_episode_steps {
                if m == 0 {
                    return Err(ConfigError::single("<env kwargs>", "max_episode_steps", "0", "must be >= 1").into());
                }
                env.max_episode_steps = m;
            }
            let source = match path.as_str() {
                "random" => {
                    let d = dir.as_ref().ok_or_else(|| ConfigError::single("<env kwargs>", "path", "\"random\"", "cannot find configs/paths/random.toml"))?;
                    PathSource::Random(deepsea_core::system::path::LaneGeneratorSpec::from_file(&d.join("paths").join("random.toml"))?)
                }
                other if other.starts_with("random:") => {
                    let seed: u64 = other["random:".len()..].parse().map_err(|_| {
                        ConfigError::single("<env kwargs>", "path", format!("\"{other}\""), "random:N needs an integer seed N >= 0")
                    })?;
                    PathSource::Fixed(deepsea_core::run::evaluate::resolve_path("random", seed, dir.as_deref())?)
                }
                other => PathSource::Fixed(deepsea_core::run::evaluate::resolve_path(other, 0, dir.as_deref())?),
            };
            let action_mode = match action_mode.as_str() {
                "direct" => ActionMode::Direct,
                "residual" => ActionMode::Residual,
                other => return Err(ConfigError::single("<env kwargs>", "action_mode", format!("\"{other}\""), "must be \"direct\" or \"residual\"").into()),
            };
            let spec = EnvSpec { system: config, path: source, env, randomize, action_mode };
            Core::new(spec, num_envs, threads, autoreset)
        })?;
        Ok(VecEnvCore { inner })
    }

    #[getter]
    fn num_envs(&self) -> usize {
        self.inner.num_envs()
    }

    #[getter]
    fn control_dt_s(&self) -> f64 {
        self.inner.spec.env.control_dt_s
    }

    #[getter]
    fn max_episode_steps(&self) -> u32 {
        self.inner.spec.env.max_episode_steps
    }

    /// (max track speed, max ship speed), m/s: what an action of 1 means.
    #[getter]
    fn action_scale(&self) -> (f64, f64) {
        (self.inner.spec.system.miner.drive.max_speed_m_s, self.inner.spec.system.ship.max_speed_m_s)
    }

    #[staticmethod]
    fn observation_names() -> Vec<&'static str> {
        OBSERVATION_NAMES.to_vec()
    }

    #[staticmethod]
    fn reward_terms() -> Vec<&'static str> {
        REWARD_TERMS.to_vec()
    }

    /// The resolved env config (reward weights, bands, ranges) as JSON text.
    fn env_config_json(&self) -> String {
        serde_json::to_string(&self.inner.spec.env).expect("an env config serialises")
    }

    /// Resets every env (with one seed per env, or continuing their streams); returns the observations.
    #[pyo3(signature = (seeds = None))]
    fn reset<'py>(&mut self, py: Python<'py>, seeds: Option<Vec<u64>>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let inner = &mut self.inner;
        detached(py, move || inner.reset_all(seeds.as_deref()))?;
        Ok(observations(py, &self.inner))
    }

    /// Resets env `index` alone; returns its observation.
    #[pyo3(signature = (index, seed = None))]
    fn reset_one<'py>(&mut self, py: Python<'py>, index: usize, seed: Option<u64>) -> PyResult<Bound<'py, PyArray1<f32>>> {
        self.check_index(index)?;
        let inner = &mut self.inner;
        detached(py, move || inner.reset_one(index, seed))?;
        Ok(self.inner.observations[index].to_vec().into_pyarray(py))
    }

    /// Steps every env with `actions` (num_envs x 4, float32). Returns (obs, rewards, terminated,
    /// truncated, reward_terms, actions_clipped, ship_speed_limited, is_success, finished), where
    /// `finished` lists a dict per env whose episode ended this step (its index, final observation,
    /// return, length, status, limit violations, failure).
    #[allow(clippy::type_complexity)]
    fn step<'py>(&mut self, py: Python<'py>, actions: PyReadonlyArray2<'py, f32>) -> PyResult<Bound<'py, PyAny>> {
        let shape = actions.as_array().shape().to_vec();
        if shape.len() != 2 || shape[0] != self.inner.num_envs() || shape[1] != ACT {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "actions: shape {:?}, but must be (num_envs, 4) = ({}, 4)",
                shape,
                self.inner.num_envs()
            )));
        }
        let flat: Vec<f32> = actions.as_array().iter().copied().collect();
        let inner = &mut self.inner;
        let results = detached(py, move || inner.step(&flat))?;
        let n = results.len();
        let obs = observations(py, &self.inner);
        let rewards: Vec<f64> = results.iter().map(|r| r.reward).collect();
        let terminated: Vec<bool> = results.iter().map(|r| r.terminated).collect();
        let truncated: Vec<bool> = results.iter().map(|r| r.truncated).collect();
        let mut terms = Array2::<f64>::zeros((n, REWARD_TERMS.len()));
        for (i, r) in results.iter().enumerate() {
            terms.row_mut(i).as_slice_mut().expect("contiguous").copy_from_slice(&r.terms);
        }
        let clipped: Vec<u32> = results.iter().map(|r| r.actions_clipped).collect();
        let limited: Vec<bool> = results.iter().map(|r| r.ship_speed_limited || r.tracks_limited).collect();
        let success: Vec<bool> = results.iter().map(|r| r.is_success).collect();
        let finished = PyList::empty(py);
        for (i, r) in results.iter().enumerate() {
            if let Some(fo) = &r.final_observation {
                let d = PyDict::new(py);
                d.set_item("index", i)?;
                d.set_item("final_observation", fo.to_vec().into_pyarray(py))?;
                d.set_item("episode_return", r.episode_return)?;
                d.set_item("episode_length", r.episode_length)?;
                d.set_item("status", r.status)?;
                d.set_item("limit_violations", r.violations.clone())?;
                d.set_item("failure", r.failure.clone())?;
                d.set_item("terminated", r.terminated)?;
                d.set_item("truncated", r.truncated)?;
                d.set_item("is_success", r.is_success)?;
                finished.append(d)?;
            }
        }
        let out = (
            obs,
            rewards.into_pyarray(py),
            terminated.into_pyarray(py),
            truncated.into_pyarray(py),
            terms.into_pyarray(py),
            clipped.into_pyarray(py),
            limited.into_pyarray(py),
            success.into_pyarray(py),
            finished,
        );
        Ok(out.into_pyobject(py)?.into_any())
    }

    /// Env `index`'s stream before its episode's reset (seed bytes, stream, word position) and its
    /// actions since: the state a pickle carries.
    fn record<'py>(&self, py: Python<'py>, index: usize) -> PyResult<Bound<'py, PyAny>> {
        self.check_index(index)?;
        let ((seed, stream, word), actions) = self.inner.record(index);
        let flat: Vec<f32> = actions.iter().flatten().copied().collect();
        let rows = actions.len();
        let arr = Array2::from_shape_vec((rows, ACT), flat).expect("rows x 4");
        Ok((seed.to_vec(), stream, word.to_string(), arr.into_pyarray(py)).into_pyobject(py)?.into_any())
    }

    /// Rebuilds env `index` from a `record`.
    fn restore(&mut self, py: Python<'_>, index: usize, seed: Vec<u8>, stream: u64, word_pos: String, actions: PyReadonlyArray2<'_, f32>) -> PyResult<()> {
        self.check_index(index)?;
        let seed: [u8; 32] = seed.try_into().map_err(|_| pyo3::exceptions::PyValueError::new_err("restore: the seed must be 32 bytes"))?;
        let word: u128 = word_pos.parse().map_err(|_| pyo3::exceptions::PyValueError::new_err("restore: bad word position"))?;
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
        let samples = 200;
        let mut path = Array2::<f64>::zeros((samples + 1, 2));
        for k in 0..=samples {
            let (p, _) = e.path.point_at(e.path.length_m * k as f64 / samples as f64);
            path[[k, 0]] = p[0];
            path[[k, 1]] = p[1];
        }
        d.set_item("path", path.into_pyarray(py))?;
        let m = s.miner.state.position_m;
        d.set_item("miner", vec![m.x, m.y, m.z])?;
        let (_, _, yaw) = s.miner.state.orientation.euler_angles();
        d.set_item("miner_yaw_rad", yaw)?;
        let b = s.chain.state.position_m[s.layout.buffer_index];
        d.set_item("buffer", vec![b.x, b.y, b.z])?;
        let (h, _) = s.ship.hang_off(s.time_s);
        d.set_item("ship", vec![h.x, h.y, h.z])?;
        let points = s.chain.len() + 1;
        let mut pipe = Array2::<f64>::zeros((points, 3));
        for i in 0..s.chain.len() {
            let p = s.chain.top_point(i);
            pipe.row_mut(i).as_slice_mut().expect("contiguous").copy_from_slice(p.as_slice());
        }
        let last = s.chain.bottom_point(s.chain.len() - 1);
        pipe.row_mut(points - 1).as_slice_mut().expect("contiguous").copy_from_slice(last.as_slice());
        d.set_item("pipe", pipe.into_pyarray(py))?;
        d.set_item("seafloor_z", s.floor.height_m)?;
        d.set_item("time_s", s.time_s)?;
        d.set_item("s_m", e.at.s_m)?;
        d.set_item("cross_track_m", e.at.cross_track_m)?;
        d.set_item("lift_deflection_deg", e.reading.lift_deflection_deg)?;
        Ok(d)
    }

    /// Env `index`'s run summary (status, statistics over every pipeline step, limit violations, the
    /// paper's values beside ours) as JSON text: the keys of `deepsea evaluate`'s summary.json.
    fn episode_summary(&self, index: usize) -> PyResult<String> {
        self.check_index(index)?;
        Ok(deepsea_core::run::evaluate::episode_summary(&self.inner.episodes[index]).to_string())
    }

    /// Per env: the current arc length, cross-track error, deflection and status (for infos and tests).
    fn progress<'py>(&self, py: Python<'py>, index: usize) -> PyResult<Bound<'py, PyDict>> {
        self.check_index(index)?;
        let e = &self.inner.episodes[index];
        let d = PyDict::new(py);
        d.set_item("time_s", e.time_s())?;
        d.set_item("path_s_m", e.at.s_m)?;
        d.set_item("path_length_m", e.path.length_m)?;
        d.set_item("path", e.path.name.clone())?;
        d.set_item("cross_track_m", e.at.cross_track_m)?;
        d.set_item("lift_deflection_deg", e.reading.lift_deflection_deg)?;
        d.set_item("status", e.status.name())?;
        let f = e.system.hose_force_body_n();
        d.set_item("hose_force_body_n", vec![f.x, f.y, f.z])?;
        d.set_item("path_seed", self.inner.path_seed(index))?;
        Ok(d)
    }
}

impl VecEnvCore {
    fn check_index(&self, index: usize) -> PyResult<()> {
        if index >= self.inner.num_envs() {
            return Err(pyo3::exceptions::PyIndexError::new_err(format!("env index {index}: there are {} envs", self.inner.num_envs())));
        }
        Ok(())
    }
}

