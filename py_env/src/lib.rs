//! Python bindings of deepsea_core: argument conversion, error mapping and GIL release only.
//! No physics lives here.

use std::path::{Path, PathBuf};

use numpy::{PyArray1, PyArrayMethods};
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use deepsea_core::io::scenario::{prepare_file, prepare_json};
use deepsea_core::io::{find_config_dir, load_system as core_load_system, Override};
use deepsea_core::{run::bench, Error};

mod args;
mod vec_env;

create_exception!(_core, ConfigError, PyValueError, "A configuration or scenario value that cannot be used; the message names the file, the key, the value and what is allowed.");
create_exception!(
    _core,
    SimulationError,
    PyRuntimeError,
    "A simulation that blew up (non-finite or runaway state); the message says when."
);

/// A seed argument (default 0): converted here, checked by the core's one seed rule.
fn seed_arg(seed: Option<&Bound<'_, PyAny>>) -> PyResult<u64> {
    match seed {
        None => Ok(0),
        Some(s) => deepsea_core::io::env::seed("seed", args::int_arg("seed", s)?).map_err(|e| to_py_err(e.into())),
    }
}

pub(crate) fn to_py_err(e: Error) -> PyErr {
    match e {
        Error::Config(c) => config_error(&c),
        Error::Simulation(s) => SimulationError::new_err(s),
    }
}

/// A ConfigError whose `problems` attribute holds every problem as a record (key, value, allowed, source,
/// message), for programs to read without parsing the message (`ConfigError.errors()`).
fn config_error(c: &deepsea_core::error::ConfigError) -> PyErr {
    let err = ConfigError::new_err(c.to_string());
    Python::attach(|py| {
        let records: PyResult<Vec<Bound<'_, PyDict>>> = c
            .problems
            .iter()
            .map(|p| {
                let record = PyDict::new(py);
                record.set_item("key", &p.key)?;
                record.set_item("value", &p.value)?;
                record.set_item("allowed", &p.allowed)?;
                record.set_item("source", &c.source_name)?;
                record.set_item("message", p.to_string())?;
                Ok(record)
            })
            .collect();
        // The message alone is still a complete error if the records cannot be made.
        if let Ok(records) = records {
            let _ = err.value(py).setattr("problems", records);
        }
    });
    err
}

/// Runs `body` without the GIL and turns a Rust panic into a Python exception rather than an abort.
fn detached<T: Send>(py: Python<'_>, body: impl FnOnce() -> Result<T, Error> + Send) -> PyResult<T> {
    let outcome = py.detach(|| std::panic::catch_unwind(std::panic::AssertUnwindSafe(body)));
    match outcome {
        Ok(result) => result.map_err(to_py_err),
        Err(panic) => {
            let message = deepsea_core::error::panic_message(panic.as_ref());
            Err(PyRuntimeError::new_err(format!("internal error in deepsea_core (please report): {message}")))
        }
    }
}

/// A report (any serialisable value) as plain Python values: dicts, lists, numbers, strings, None. Through
/// a JSON value, as the reports are written to files: a non-finite float is None, as in their JSON.
fn to_py<'py>(py: Python<'py>, report: &impl serde::Serialize) -> PyResult<Bound<'py, PyAny>> {
    let value = serde_json::to_value(report)
        .map_err(|e| PyRuntimeError::new_err(format!("a report does not serialise: {e}")))?;
    Ok(pythonize::pythonize(py, &value)?)
}

fn column_array<'py>(py: Python<'py>, values: Vec<f64>, shape: &[usize]) -> PyResult<Bound<'py, PyAny>> {
    let flat = PyArray1::from_vec(py, values);
    Ok(flat.reshape(shape.to_vec())?.into_any())
}

/// Runs a scenario (a TOML file path, or JSON text with `is_json=True`) and returns its columns.
#[pyfunction]
#[pyo3(signature = (source, *, is_json = false, base_dir = None, config_dir = None, record_elements = false, progress = None))]
fn run_scenario<'py>(
    py: Python<'py>,
    source: String,
    is_json: bool,
    base_dir: Option<PathBuf>,
    config_dir: Option<PathBuf>,
    record_elements: bool,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let output =
        run_prepared(py, ScenarioSource { source, is_json, base_dir, config_dir }, progress, |prepared, tell, _| {
            prepared.run_with_progress(record_elements, tell)
        })?;
    output_dict(py, output)
}

/// A scenario run's `progress(time_s, duration_s)` callable as the core's progress: false (stop) once it
/// raised, its exception kept in `raised` for the caller to raise in the run's place.
fn time_progress<'a>(progress: &'a Option<Py<PyAny>>, raised: &'a Raised) -> impl FnMut(f64, f64) -> bool + 'a {
    move |t, duration| match progress {
        None => true,
        Some(callable) => Python::attach(|py| match callable.call1(py, (t, duration)) {
            Ok(_) => true,
            Err(e) => {
                *raised.lock().expect("not poisoned") = Some(e);
                false
            }
        }),
    }
}

/// A scenario argument: a TOML file path, or JSON text (`is_json`) whose relative paths resolve from
/// `base_dir`.
struct ScenarioSource {
    source: String,
    is_json: bool,
    base_dir: Option<PathBuf>,
    config_dir: Option<PathBuf>,
}

type Raised = std::sync::Mutex<Option<PyErr>>;

/// Prepares the scenario and runs `body` on it without the GIL, with the `progress` callable as the
/// core's progress; an exception a Python callable raised (kept in the `Raised` slot) is raised in the
/// run's place.
fn run_prepared<T: Send>(
    py: Python<'_>,
    scenario: ScenarioSource,
    progress: Option<Py<PyAny>>,
    body: impl FnOnce(
            &deepsea_core::io::scenario::PreparedScenario,
            &mut dyn FnMut(f64, f64) -> bool,
            &Raised,
        ) -> Result<T, Error>
        + Send,
) -> PyResult<T> {
    let raised: Raised = std::sync::Mutex::new(None);
    let outcome = detached(py, || {
        let ScenarioSource { source, is_json, base_dir, config_dir } = scenario;
        let prepared = if is_json {
            let base = base_dir.unwrap_or_else(|| PathBuf::from("."));
            prepare_json(&source, "<scenario>", &base, config_dir.as_deref())?
        } else {
            prepare_file(Path::new(&source), config_dir.as_deref())?
        };
        body(&prepared, &mut time_progress(&progress, &raised), &raised)
    });
    if let Some(e) = raised.into_inner().expect("not poisoned") {
        return Err(e);
    }
    outcome
}

/// A Python object with `begin(plan: dict)` and `chunk(data, shape_m)` as the core's sample sink. An
/// exception either raises stops the run and is kept for the caller to raise in the run's place.
struct PySink<'a> {
    sink: &'a Py<PyAny>,
    raised: &'a Raised,
}

impl PySink<'_> {
    fn call(&self, body: impl FnOnce(Python<'_>) -> PyResult<()>) -> deepsea_core::Result<()> {
        Python::attach(body).map_err(|e| {
            *self.raised.lock().expect("not poisoned") = Some(e);
            Error::Simulation("stopped by the sample sink".to_string())
        })
    }
}

impl deepsea_core::run::scenario::SampleSink for PySink<'_> {
    fn begin(&mut self, plan: &deepsea_core::run::scenario::StreamPlan) -> deepsea_core::Result<()> {
        self.call(|py| {
            let d = PyDict::new(py);
            d.set_item("source", plan.source_name)?;
            d.set_item("columns", plan.columns.to_vec())?;
            d.set_item("samples", plan.samples)?;
            d.set_item("shape_points", plan.shape_points)?;
            d.set_item("duration_s", plan.duration_s)?;
            d.set_item("sample_interval_s", plan.sample_interval_s)?;
            self.sink.call_method1(py, "begin", (d,)).map(drop)
        })
    }

    fn chunk(&mut self, rows: usize, data: &[f64], shape_m: &[f64]) -> deepsea_core::Result<()> {
        self.call(|py| {
            let table = PyArray1::from_slice(py, data).reshape([rows, data.len() / rows])?;
            let shape = if shape_m.is_empty() {
                py.None().into_bound(py)
            } else {
                PyArray1::from_slice(py, shape_m).reshape([rows, shape_m.len() / (3 * rows), 3])?.into_any()
            };
            self.sink.call_method1(py, "chunk", (table, shape)).map(drop)
        })
    }
}

/// Runs a scenario ([`run_scenario`]'s arguments) handing its samples to `sink` `chunk_rows` at a time
/// (see `PySink`), so that no more than a chunk is held; returns the columns, the sample count, the
/// shape's point count and the resolved config.
#[pyfunction]
#[pyo3(signature = (source, sink, *, is_json = false, base_dir = None, config_dir = None, chunk_rows = 4096, progress = None))]
fn stream_scenario<'py>(
    py: Python<'py>,
    source: String,
    sink: Py<PyAny>,
    is_json: bool,
    base_dir: Option<PathBuf>,
    config_dir: Option<PathBuf>,
    chunk_rows: usize,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let run = run_prepared(
        py,
        ScenarioSource { source, is_json, base_dir, config_dir },
        progress,
        |prepared, tell, raised| prepared.stream(chunk_rows, &mut PySink { sink: &sink, raised }, tell),
    )?;
    let dict = PyDict::new(py);
    dict.set_item("columns", run.columns)?;
    dict.set_item("rows", run.rows)?;
    dict.set_item("shape_points", run.shape_points)?;
    dict.set_item("resolved", run.resolved_json)?;
    Ok(dict)
}

/// A run's columns, data, resolved config and per-sample arrays (miner elements, pipe shape) as a dict.
fn output_dict(py: Python<'_>, output: deepsea_core::io::columns::RunOutput) -> PyResult<Bound<'_, PyDict>> {
    let dict = PyDict::new(py);
    let ncol = output.columns.len();
    dict.set_item("columns", output.columns.clone())?;
    dict.set_item("data", column_array(py, output.data, &[output.rows, ncol])?)?;
    dict.set_item("resolved", output.resolved_json)?;
    let elements = PyDict::new(py);
    if let Some(rec) = output.elements {
        let shape = [output.rows, 2, rec.elements_per_track];
        for (name, values) in [
            ("s_m", rec.s_m),
            ("sinkage_m", rec.sinkage_m),
            ("normal_n", rec.normal_n),
            ("longitudinal_n", rec.longitudinal_n),
            ("lateral_n", rec.lateral_n),
            ("grouser_n", rec.grouser_n),
            ("side_bulldozing_n", rec.side_bulldozing_n),
        ] {
            elements.set_item(name, column_array(py, values, &shape)?)?;
        }
    }
    if let Some((points, values)) = output.pipe_shape_m {
        elements.set_item("pipe_shape_m", column_array(py, values, &[output.rows, points, 3])?)?;
    }
    if let Some((modules, values)) = output.pipe_modules_m {
        elements.set_item("pipe_modules_m", column_array(py, values, &[output.rows, modules, 3])?)?;
    }
    dict.set_item("elements", elements)?;
    Ok(dict)
}

/// The `overrides` argument, read by the core (io::toml).
fn parse_overrides(overrides: Option<&deepsea_core::io::env::LooseTable>) -> Result<Vec<Override>, Error> {
    Ok(deepsea_core::io::overrides_from_table(overrides)?)
}

fn resolve(system: &str, config_dir: Option<&Path>) -> Result<PathBuf, Error> {
    Ok(deepsea_core::io::system_file(system, &deepsea_core::io::working_dir(), config_dir, "<arguments>")?.0)
}

/// Runs the coupled system along a path with the baseline controller; returns the columns, the pipe's
/// shape and the summary and scene (dicts).
#[pyfunction]
#[pyo3(signature = (path, *, seed = None, system = None, overrides = None, config_dir = None, sample_interval_s = 1.0, progress = None))]
fn evaluate<'py>(
    py: Python<'py>,
    path: String,
    seed: Option<&Bound<'py, PyAny>>,
    system: Option<String>,
    overrides: Option<&Bound<'py, PyAny>>,
    config_dir: Option<PathBuf>,
    sample_interval_s: f64,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let seed = seed_arg(seed)?;
    let system = system.unwrap_or_else(|| deepsea_core::io::env::DEFAULT_SYSTEM.into());
    let overrides = overrides.map(|v| args::table_arg("overrides", v)).transpose()?;
    // An exception the progress callable raised (a KeyboardInterrupt, say): it stops the run and is
    // raised in its place.
    let raised: std::sync::Mutex<Option<PyErr>> = std::sync::Mutex::new(None);
    let outcome = detached(py, || {
        let request = deepsea_core::run::evaluate::EvaluateRequest {
            path,
            seed,
            system,
            overrides: parse_overrides(overrides.as_ref())?,
            config_dir,
            sample_interval_s,
        };
        let mut tell = |p: deepsea_core::run::evaluate::Progress| match &progress {
            None => true,
            Some(callable) => Python::attach(|py| match callable.call1(py, (p.time_s, p.path_s_m, p.path_length_m)) {
                Ok(_) => true,
                Err(e) => {
                    *raised.lock().expect("not poisoned") = Some(e);
                    false
                }
            }),
        };
        deepsea_core::run::evaluate::evaluate_with_progress(&request, &mut tell)
    });
    if let Some(e) = raised.into_inner().expect("not poisoned") {
        return Err(e);
    }
    let evaluation = outcome?;
    let dict = output_dict(py, evaluation.output)?;
    dict.set_item("summary", to_py(py, &evaluation.summary)?)?;
    dict.set_item("scene", to_py(py, &evaluation.scene)?)?;
    Ok(dict)
}

/// The resolved, validated system configuration as a dict.
#[pyfunction]
#[pyo3(signature = (system, *, overrides = None, config_dir = None))]
fn load_system<'py>(
    py: Python<'py>,
    system: String,
    overrides: Option<&Bound<'py, PyAny>>,
    config_dir: Option<PathBuf>,
) -> PyResult<Bound<'py, PyAny>> {
    let overrides = overrides.map(|v| args::table_arg("overrides", v)).transpose()?;
    let config = detached(py, move || {
        let path = resolve(&system, config_dir.as_deref())?;
        let overrides = parse_overrides(overrides.as_ref())?;
        Ok(core_load_system(&path, &overrides, "<overrides>")?)
    })?;
    to_py(py, &config)
}

/// The ship's heave and its rate at `times_s` in the system's sea (the regular (16) or its irregular sea),
/// as the coupled runs prescribe it: what a peer code is driven by to compare the same input.
#[pyfunction]
#[pyo3(signature = (times_s, *, system = "paper".to_string(), overrides = None, config_dir = None))]
fn ship_heave<'py>(
    py: Python<'py>,
    times_s: Vec<f64>,
    system: String,
    overrides: Option<&Bound<'py, PyAny>>,
    config_dir: Option<PathBuf>,
) -> PyResult<(Vec<f64>, Vec<f64>)> {
    let overrides = overrides.map(|v| args::table_arg("overrides", v)).transpose()?;
    detached(py, move || {
        let path = resolve(&system, config_dir.as_deref())?;
        let overrides = parse_overrides(overrides.as_ref())?;
        let config = core_load_system(&path, &overrides, "<overrides>")?;
        let ship = deepsea_core::physics::Ship::new(&config.ship, 0.0, 0.0);
        Ok((
            times_s.iter().map(|&t| ship.heave_m(t)).collect(),
            times_s.iter().map(|&t| ship.heave_rate_m_s(t)).collect(),
        ))
    })
}

/// Simulated seconds per wall-clock second of the miner alone, one thread.
#[pyfunction]
#[pyo3(signature = (*, sim_duration_s = 600.0, system = "paper".to_string(), config_dir = None))]
fn bench_miner<'py>(
    py: Python<'py>,
    sim_duration_s: f64,
    system: String,
    config_dir: Option<PathBuf>,
) -> PyResult<Bound<'py, PyAny>> {
    let report = detached(py, move || {
        let path = resolve(&system, config_dir.as_deref())?;
        let config = core_load_system(&path, &[], "")?;
        bench::bench_miner(&config, sim_duration_s)
    })?;
    to_py(py, &report)
}

/// Simulated seconds per wall-clock second of ship + lift pipe + buffer, one thread.
#[pyfunction]
#[pyo3(signature = (*, sim_duration_s = 600.0, system = "paper".to_string(), config_dir = None))]
fn bench_pipe(
    py: Python<'_>,
    sim_duration_s: f64,
    system: String,
    config_dir: Option<PathBuf>,
) -> PyResult<Bound<'_, PyAny>> {
    let report = detached(py, move || {
        let path = resolve(&system, config_dir.as_deref())?;
        let config = core_load_system(&path, &[], "")?;
        bench::bench_pipe(&config, sim_duration_s)
    })?;
    to_py(py, &report)
}

/// The full coupled system on mode I under the baseline, one thread, and batches on 1 and 2 threads.
#[pyfunction]
#[pyo3(signature = (*, sim_duration_s = 600.0, batch_duration_s = 60.0, system = "paper".to_string(), config_dir = None))]
fn bench_system(
    py: Python<'_>,
    sim_duration_s: f64,
    batch_duration_s: f64,
    system: String,
    config_dir: Option<PathBuf>,
) -> PyResult<Bound<'_, PyAny>> {
    let report = detached(py, move || {
        let path = resolve(&system, config_dir.as_deref())?;
        let config = core_load_system(&path, &[], "")?;
        let dir = find_config_dir(config_dir.as_deref(), Path::new("."));
        let mining_path = deepsea_core::io::env::resolve_path("I", 0, dir.as_deref())?;
        bench::bench_system(&config, &mining_path, sim_duration_s, batch_duration_s)
    })?;
    to_py(py, &report)
}

/// Level 1 of `deepsea validate`: the closed-form cases of `deepsea_core::run::validation` on the paper system
/// (every case, or the quick subset), as JSON text: a list of cases, each with its rows, curves and wall
/// time.
#[pyfunction]
#[pyo3(signature = (*, quick = false, config_dir = None))]
fn validate_closed_forms(py: Python<'_>, quick: bool, config_dir: Option<PathBuf>) -> PyResult<String> {
    detached(py, move || {
        let path = resolve("paper", config_dir.as_deref())?;
        let config = core_load_system(&path, &[], "")?;
        deepsea_core::run::validation::run_json(&config, quick)
    })
}

/// Convergence rate and time of the static start over `draws` random currents, miner positions and yaws,
/// one thread.
#[pyfunction]
#[pyo3(signature = (*, draws = 1000, seed = None, system = "paper".to_string(), config_dir = None))]
fn bench_static<'py>(
    py: Python<'py>,
    draws: usize,
    seed: Option<&Bound<'py, PyAny>>,
    system: String,
    config_dir: Option<PathBuf>,
) -> PyResult<Bound<'py, PyAny>> {
    let seed = seed_arg(seed)?;
    let report = detached(py, move || {
        let path = resolve(&system, config_dir.as_deref())?;
        let config = core_load_system(&path, &[], "")?;
        bench::bench_static(&config, draws, seed)
    })?;
    to_py(py, &report)
}

/// The `configs/` folder in the core's one lookup order (`deepsea_core::io::find_config_dir`), or None.
#[pyfunction]
#[pyo3(signature = (config_dir = None, start = None))]
fn find_configs(config_dir: Option<PathBuf>, start: Option<PathBuf>) -> Option<PathBuf> {
    find_config_dir(config_dir.as_deref(), start.as_deref().unwrap_or(Path::new(".")))
}

/// The step cap of the env config in `config_dir`'s `env/mining.toml` (found in the core's lookup order),
/// or None when there is none: what the Gymnasium registration gives as its `max_episode_steps`.
#[pyfunction]
#[pyo3(signature = (config_dir = None))]
fn env_step_cap(py: Python<'_>, config_dir: Option<PathBuf>) -> PyResult<Option<u32>> {
    detached(py, move || {
        let Some(file) = env_file(config_dir.as_deref(), "mining.toml") else { return Ok(None) };
        Ok(Some(deepsea_core::io::env::load_env_config(&file, &[], None, None)?.max_episode_steps))
    })
}

/// `env/<name>` of the configs found in the core's lookup order, if that file exists: the one lookup of
/// the registration's two readers.
fn env_file(config_dir: Option<&Path>, name: &str) -> Option<PathBuf> {
    let file = find_config_dir(config_dir, Path::new("."))?.join("env").join(name);
    file.is_file().then_some(file)
}

/// The registered variants of `config_dir`'s `env/variants.toml` (found in the core's lookup order) as
/// JSON text (`[[id, {difficulty, description, success, max_episode_steps, kwargs}], ...]`), or None when
/// there is no such file.
#[pyfunction]
#[pyo3(signature = (config_dir = None))]
fn env_variants(py: Python<'_>, config_dir: Option<PathBuf>) -> PyResult<Option<String>> {
    detached(py, move || {
        let Some(file) = env_file(config_dir.as_deref(), "variants.toml") else { return Ok(None) };
        let variants = deepsea_core::io::env::load_variants(&file)?;
        Ok(Some(serde_json::to_string(&variants).expect("variants serialise")))
    })
}

/// The sweep file expanded (JSON text): its name, axes, value keys, the table's columns and every
/// episode, resolved.
#[pyfunction]
#[pyo3(signature = (file, *, config_dir = None))]
fn plan_sweep(py: Python<'_>, file: PathBuf, config_dir: Option<PathBuf>) -> PyResult<String> {
    detached(py, move || {
        let plan = deepsea_core::io::sweep::plan_sweep(&file, config_dir.as_deref())?;
        Ok(serde_json::to_string(&plan).expect("a plan always serialises"))
    })
}

/// The `i`-th planned sweep episode from its JSON text.
pub(crate) fn parse_sweep_episode(i: usize, text: &str) -> Result<deepsea_core::io::sweep::SweepEpisode, Error> {
    serde_json::from_str(text).map_err(|e| {
        deepsea_core::error::ConfigError::single(
            "<sweep episodes>",
            format!("episodes[{i}]"),
            "",
            format!("is not a planned sweep episode: {e}"),
        )
        .into()
    })
}

/// Runs sweep episodes (each the JSON text of one planned episode) on `threads` threads; `on_row` gets
/// each finished row as JSON text, from the thread that ran it, as it finishes. An exception `on_row`
/// raises, or a signal's (a KeyboardInterrupt), stops the episodes still running (within a few
/// milliseconds of stepping) and is raised here. Returns how many rows were given.
#[pyfunction]
#[pyo3(signature = (episodes, *, threads, on_row))]
fn run_sweep_episodes(
    py: Python<'_>,
    episodes: Vec<String>,
    threads: &Bound<'_, PyAny>,
    on_row: Py<PyAny>,
) -> PyResult<usize> {
    let threads = args::int_arg("threads", threads)?;
    let raised: std::sync::Mutex<Option<PyErr>> = std::sync::Mutex::new(None);
    let stop = std::sync::atomic::AtomicBool::new(false);
    let given = detached(py, || {
        let threads = deepsea_core::io::env::count("threads", threads, deepsea_core::io::env::MAX_THREADS)?;
        let parsed = episodes
            .iter()
            .enumerate()
            .map(|(i, text)| parse_sweep_episode(i, text))
            .collect::<Result<Vec<_>, Error>>()?;
        let give = |row: serde_json::Value| {
            Python::attach(|py| match on_row.call1(py, (row.to_string(),)) {
                Ok(_) => true,
                Err(e) => {
                    raised.lock().expect("not poisoned").get_or_insert(e);
                    false
                }
            })
        };
        // The episodes run on a thread of their own while this one looks for signals (a Ctrl-C) every
        // 100 ms: Python runs its signal handlers only on the main thread, which is here, not in the pool.
        std::thread::scope(|scope| {
            let work = scope.spawn(|| deepsea_core::run::sweep::run_episodes(parsed, threads, &give, &stop));
            while !work.is_finished() {
                std::thread::sleep(std::time::Duration::from_millis(100));
                if let Err(e) = Python::attach(|py| py.check_signals()) {
                    raised.lock().expect("not poisoned").get_or_insert(e);
                    stop.store(true, std::sync::atomic::Ordering::Relaxed);
                }
            }
            work.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic))
        })
    })?;
    if let Some(e) = raised.into_inner().expect("not poisoned") {
        return Err(e);
    }
    Ok(given)
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("ConfigError", m.py().get_type::<ConfigError>())?;
    m.add("SimulationError", m.py().get_type::<SimulationError>())?;
    m.add_function(wrap_pyfunction!(find_configs, m)?)?;
    m.add_function(wrap_pyfunction!(env_step_cap, m)?)?;
    m.add_function(wrap_pyfunction!(env_variants, m)?)?;
    m.add_function(wrap_pyfunction!(run_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(stream_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(load_system, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(ship_heave, m)?)?;
    m.add_function(wrap_pyfunction!(bench_miner, m)?)?;
    m.add_function(wrap_pyfunction!(bench_pipe, m)?)?;
    m.add_function(wrap_pyfunction!(bench_system, m)?)?;
    m.add_function(wrap_pyfunction!(validate_closed_forms, m)?)?;
    m.add_function(wrap_pyfunction!(bench_static, m)?)?;
    m.add_function(wrap_pyfunction!(plan_sweep, m)?)?;
    m.add_function(wrap_pyfunction!(run_sweep_episodes, m)?)?;
    m.add_class::<vec_env::VecEnvCore>()?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
