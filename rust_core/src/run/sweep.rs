//! A sweep's episodes run to their end under the baseline controller, one row each: the swept levels and
//! values, and the figures of the run's `summary.json`. Each episode is one task of the worker pool and
//! depends on nothing else, so its row is the same bit for bit whatever the thread count or the task it was
//! grouped in; io::sweep resolves everything before a worker sees it, so a worker needs no files (nodes
//! of another build or maths library could still differ in the last bits).

use std::sync::atomic::{AtomicBool, Ordering};

use serde_json::{json, Map, Value};

use crate::error::{panic_message, Result};
use crate::io::sweep::{EpisodePath, SweepEpisode, BASELINE, SUMMARY_COLUMNS};
use crate::physics::CurrentProfile;
use crate::run::evaluate::episode_summary;
use crate::system::{Episode, LaneGeneratorSpec, MiningPath, WorkerPool};

/// Pipeline steps between looks at the stop flag: a few milliseconds of work.
const STEPS_PER_CHECK: usize = 200;

/// Runs `episodes` on `threads` threads, handing each finished row to `on_row` (from the thread that ran
/// it, a pool worker or the caller's, in finishing order). A false from `on_row`, or `stop` set, stops the
/// episodes still running; their rows are not given. Returns how many rows were given.
pub fn run_episodes(
    episodes: Vec<SweepEpisode>,
    threads: usize,
    on_row: &(dyn Fn(Value) -> bool + Sync),
    stop: &AtomicBool,
) -> Result<usize> {
    let mut pool = WorkerPool::new(threads)?;
    let given = pool.map(episodes, |episode| {
        if stop.load(Ordering::Relaxed) {
            return false;
        }
        // A panic inside one episode (a bug) is that episode's failed row, not the end of the sweep, so a
        // resumed sweep does not meet it again and again.
        let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| run_episode(&episode, stop)))
            .unwrap_or_else(|panic| {
                Some(row(
                    &episode,
                    &failed(format!(
                        "internal error in deepsea_core (please report): {}",
                        panic_message(panic.as_ref())
                    )),
                ))
            });
        match outcome {
            Some(row) => {
                if !on_row(row) {
                    stop.store(true, Ordering::Relaxed);
                }
                true
            }
            None => false,
        }
    })?;
    Ok(given.into_iter().filter(|g| *g).count())
}

/// One episode to its end (None when `stop` was set before it ended). An episode whose start cannot be
/// built or whose step blows up is a row with status "failed" and the reason: one bad corner of a sweep
/// is a result, not the end of the sweep.
pub fn run_episode(episode: &SweepEpisode, stop: &AtomicBool) -> Option<Value> {
    if episode.controller != BASELINE {
        let message = format!(
            "controller \"{}\" is not the baseline: its episodes run through the env (deepsea_gym.sweep)",
            episode.controller
        );
        return Some(row(episode, &failed(message)));
    }
    let summary = match build_episode(episode) {
        Ok(mut run) => {
            while run.is_running() {
                if stop.load(Ordering::Relaxed) {
                    return None;
                }
                for _ in 0..STEPS_PER_CHECK {
                    if !run.is_running() {
                        break;
                    }
                    let command = run.baseline_command();
                    // A failure is kept in the episode's status.
                    let _ = run.step(command);
                }
            }
            return Some(finished_row(episode, &run));
        }
        Err(message) => failed(message),
    };
    Some(row(episode, &summary))
}

/// The episode's start: its path, current and offsets on its system, the pipeline in its static shape.
/// An episode from another planner (a cluster node of another version, say) is checked again here; the
/// error is the failed row's reason.
pub fn build_episode(episode: &SweepEpisode) -> std::result::Result<Episode, String> {
    let path = match &episode.path {
        EpisodePath::Fixed(spec) => MiningPath::new(spec, "the episode's path"),
        EpisodePath::Generated { generator, seed } => {
            LaneGeneratorSpec::checked(generator.clone(), "the episode's lane generator")
                .map(|g| g.generate(*seed, [0.0, 0.0]))
        }
    }
    .map_err(|e| format!("path: {e}"))?;
    let c = &episode.current;
    let current = if c.surface_speed_m_s > 0.0 || c.bottom_speed_m_s > 0.0 {
        let (_, heading) = path.point_at(0.0);
        CurrentProfile::linear_in_depth(
            c.surface_speed_m_s,
            c.bottom_speed_m_s,
            heading.to_degrees() + c.direction_deg,
            c.turn_with_depth_deg,
            episode.system.water.depth_m,
        )
    } else {
        CurrentProfile::still()
    };
    Episode::with_offset(
        &episode.system,
        path,
        current,
        episode.initial_cross_track_m,
        episode.initial_heading_deg.to_radians(),
    )
    .map_err(|e| format!("initial state: {e}"))
}

/// The row of `episode` once `run` (its episode, under any controller) has ended.
pub fn finished_row(episode: &SweepEpisode, run: &Episode) -> Value {
    let mut summary = episode_summary(run);
    let limit = summary["limit_violations"]
        .as_array()
        .and_then(|v| v.first())
        .map(|v| v["limit"].clone())
        .unwrap_or(Value::Null);
    summary["limit_violated"] = limit;
    row(episode, &summary)
}

fn failed(message: String) -> Value {
    json!({"status": "failed", "path_completed": false, "failure": message})
}

fn row(episode: &SweepEpisode, summary: &Value) -> Value {
    let mut row = Map::new();
    row.insert("episode_id".into(), json!(episode.episode_id));
    row.insert("seed".into(), json!(episode.seed));
    row.insert("controller".into(), json!(episode.controller));
    for (axis, level) in &episode.levels {
        row.insert(axis.clone(), json!(level));
    }
    for (key, value) in &episode.values {
        row.insert(key.clone(), serde_json::to_value(value).unwrap_or(Value::Null));
    }
    for key in SUMMARY_COLUMNS {
        let mut value = summary.get(key).cloned().unwrap_or(Value::Null);
        if key == "time_s" {
            // The table's time to the microsecond: steps × dt carries the product's last-bit error
            // (754.4000000000001), which the run's own files keep so that they agree with each other.
            if let Some(t) = value.as_f64() {
                value = json!((t * 1e6).round() / 1e6);
            }
        }
        row.insert(key.into(), value);
    }
    Value::Object(row)
}
