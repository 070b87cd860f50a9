//! Sweep files: their expansion (order, levels, values, defaults), the errors a bad one gets, and the rows
//! of their episodes: the same bits on one thread or two, and the same figures as `evaluate` (an
//! independent route from the path file to the summary) for the same path and system.

use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::sync::Mutex;

use deepsea_core::io::sweep::{plan_sweep, EpisodePath, SweepPlan};
use deepsea_core::run::evaluate::{evaluate, EvaluateRequest};
use deepsea_core::run::sweep::run_episodes;
use deepsea_core::test_support::configs_dir;
use serde_json::Value;

/// A short lane, a turn and a short cross lane: about 200 s of simulated time.
const SHORT_PATHS: &str = r#"
[settings]
"path.source" = "random"
"path.lanes" = 1
"path.lane_length_m" = [30.0, 40.0]
"path.cross_lane_length_m" = [20.0, 30.0]
"path.turn_radius_m" = 10.0
"#;

fn plan(dir: &Path, text: &str) -> Result<SweepPlan, deepsea_core::error::ConfigError> {
    let file = dir.join("sweep.toml");
    std::fs::write(&file, text).unwrap();
    plan_sweep(&file, Some(&configs_dir()))
}

fn temp_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("deepsea_sweep_{name}_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Each sweep text is refused with a message holding every wanted piece.
fn assert_refused(dir: &Path, cases: &[(&str, &[&str])]) {
    for (text, wanted) in cases {
        let message = plan(dir, text).unwrap_err().to_string();
        for w in *wanted {
            assert!(message.contains(w), "{text}\n-> {message}\n(wanted {w:?})");
        }
    }
}

fn rows(plan: &SweepPlan, threads: usize) -> Vec<Value> {
    let collected = Mutex::new(Vec::new());
    let give = |row: Value| {
        collected.lock().unwrap().push(row);
        true
    };
    let given = run_episodes(plan.episodes.clone(), threads, &give, &AtomicBool::new(false)).unwrap();
    let mut rows = collected.into_inner().unwrap();
    assert_eq!(given, rows.len());
    rows.sort_by_key(|r| r["episode_id"].as_u64().unwrap());
    rows
}

#[test]
fn a_grid_expands_in_axis_order_with_every_value_in_force() {
    let dir = temp_dir("grid");
    let text = format!(
        r#"
[sweep]
name = "grid"
seeds = [3, 7]
{SHORT_PATHS}
[[axes]]
key = "sediment.phi_deg"
values = [4.0, 5.6]

[[axes]]
name = "tow"
  [[axes.levels]]
  name = "near"
  "controller.buffer_trail_distance_m" = 25.0
  [[axes.levels]]
  name = "default"
  [[axes.levels]]
  name = "across"
  "current.surface_speed_m_s" = 0.2
  "current.direction_deg" = 90.0
"#
    );
    let p = plan(&dir, &text).unwrap();
    assert_eq!(p.episodes.len(), 2 * 3 * 2);
    // Controllers outermost: a second one adds a block of ids after the first's.
    let two =
        plan(&dir, &text.replace("seeds = [3, 7]", "seeds = [3, 7]\ncontrollers = [\"baseline\", \"pretrained\"]"))
            .unwrap();
    assert_eq!(two.episodes.len(), 2 * p.episodes.len());
    assert_eq!(
        two.episodes[..12].iter().map(|e| (&e.controller, e.seed)).collect::<Vec<_>>(),
        p.episodes.iter().map(|e| (&e.controller, e.seed)).collect::<Vec<_>>()
    );
    assert!(two.episodes[12..].iter().all(|e| e.controller == "pretrained"));
    assert_eq!(p.axes, ["sediment.phi_deg", "tow"]);
    let e = &p.episodes;
    // The last axis fastest, seeds innermost.
    assert_eq!((e[0].seed, e[1].seed), (3, 7));
    assert_eq!(e[2].levels[1], ("tow".to_string(), "default".to_string()));
    assert_eq!(e[6].levels[0], ("sediment.phi_deg".to_string(), "5.6".to_string()));
    assert_eq!(e[6].system.sediment.phi_deg, 5.6);
    assert_eq!(e[0].system.controller.buffer_trail_distance_m, 25.0);
    // A level that leaves a key alone shows the value in force: the system's, or no current.
    let paper = deepsea_core::test_support::paper_config();
    assert_eq!(
        e[2].values["controller.buffer_trail_distance_m"].as_float(),
        Some(paper.controller.buffer_trail_distance_m)
    );
    assert_eq!(e[2].values["current.surface_speed_m_s"].as_float(), Some(0.0));
    assert_eq!((e[4].current.surface_speed_m_s, e[4].current.direction_deg), (0.2, 90.0));
    // The generator's ranges pinned or narrowed; the seed draws within them.
    match &e[0].path {
        EpisodePath::Generated { generator, seed } => {
            assert_eq!((generator.lanes, generator.turn_radius_m, *seed), ([1, 1], [10.0, 10.0], 3));
        }
        other => panic!("{other:?}"),
    }
    assert!(
        e.iter().all(|x| (40.0..=120.0).contains(&x.path_length_m)),
        "{:?}",
        e.iter().map(|x| x.path_length_m).collect::<Vec<_>>()
    );
}

#[test]
fn draws_are_seeded_per_episode() {
    let dir = temp_dir("draws");
    let header = "[sweep]\nname = \"draws\"\n";
    let sample = "\n[sample]\nseed = 5\nranges = { \"sediment.cohesion_pa\" = [3000.0, 5000.0] }\n";
    let many = plan(&dir, &format!("{header}seeds = 4\n{SHORT_PATHS}{sample}")).unwrap();
    let one = plan(&dir, &format!("{header}seeds = [2]\n{SHORT_PATHS}{sample}")).unwrap();
    let drawn: Vec<f64> = many.episodes.iter().map(|e| e.system.sediment.cohesion_pa).collect();
    assert!(drawn.iter().all(|c| (3000.0..5000.0).contains(c)), "{drawn:?}");
    assert!(drawn.windows(2).all(|w| w[0] != w[1]), "{drawn:?}");
    // Seed 2's draw does not depend on which other seeds are planned.
    assert_eq!(one.episodes[0].system.sediment.cohesion_pa.to_bits(), drawn[2].to_bits());
}

#[test]
fn bad_sweep_files_name_the_key_the_value_and_what_is_allowed() {
    let dir = temp_dir("errors");
    let cases: [(&str, &[&str]); 8] = [
        ("[sweep]\nname = \"x\"\nseeds = 0\n", &["sweep.seeds", "must be a count"]),
        ("[sweep]\nname = \"x\"\nseeds = 1\nepisodes_per_task = 0\n", &["sweep.episodes_per_task", "1 to 10000"]),
        (
            "[sweep]\nname = \"x\"\nseeds = 1\ncontrollers = [\"baseline\", \"baseline\"]\n",
            &["sweep.controllers", "must be a list of different controllers"],
        ),
        ("[sweep]\nname = \"x\"\nseeds = 1\n[grid]\n", &["grid", "is not a sweep key"]),
        (
            "[sweep]\nname = \"x\"\nseeds = 1\n[settings]\n\"sediment.phi_degg\" = 4.0\n",
            &["sediment.phi_degg", "no such key"],
        ),
        (
            "[sweep]\nname = \"x\"\nseeds = 1\n[settings]\n\"current.speed_m_s\" = 0.1\n",
            &["current.speed_m_s", "current.surface_speed_m_s"],
        ),
        (
            "[sweep]\nname = \"x\"\nseeds = 1\n[settings]\n\"path.source\" = \"mode_I\"\n\"path.lanes\" = 2\n",
            &["path.lanes", "only with path.source = \"random\""],
        ),
        (
            "[sweep]\nname = \"x\"\nseeds = 1\n[[axes]]\nname = \"seed\"\nkey = \"sediment.phi_deg\"\nvalues = [4.0]\n",
            &["axes[0].name", "\"seed\"", "a column of the results"],
        ),
    ];
    assert_refused(&dir, &cases);
    let message = plan(&dir, "[sweep]\nname = \"x\"\nseeds = 1\n[settings]\n\"current.surface_speed_m_s\" = 9.0\n")
        .unwrap_err()
        .to_string();
    assert!(
        message.contains("current.surface_speed_m_s")
            && message.contains("9")
            && message.contains("[0, 2]")
            && message.contains("episode 0"),
        "{message}"
    );
}

#[test]
fn rows_are_the_same_bits_on_one_thread_or_two() {
    let dir = temp_dir("threads");
    let text = format!(
        "[sweep]\nname = \"t\"\nseeds = 2\n{SHORT_PATHS}\n[[axes]]\nkey = \"current.direction_deg\"\nvalues = [0.0, 90.0]\n[[axes]]\nkey = \"current.surface_speed_m_s\"\nvalues = [0.0, 0.2]\n"
    );
    let p = plan(&dir, &text).unwrap();
    let one = rows(&p, 1);
    let two = rows(&p, 2);
    assert_eq!(one.len(), 8);
    // JSON text carries every f64 exactly (shortest round-trip digits).
    assert_eq!(
        one.iter().map(Value::to_string).collect::<Vec<_>>(),
        two.iter().map(Value::to_string).collect::<Vec<_>>()
    );
    assert!(one.iter().all(|r| r["status"] == "completed"), "{one:?}");
    assert_ne!(one[0]["lift_deflection_max_deg"], one[3]["lift_deflection_max_deg"], "a current changes the run");
}

#[test]
fn a_sweep_episode_gives_evaluates_figures_for_the_same_path_and_system() {
    let dir = temp_dir("evaluate");
    let p = plan(
        &dir,
        "[sweep]\nname = \"e\"\nseeds = [0]\n[settings]\n\"path.source\" = \"mode_I\"\n\"sediment.phi_deg\" = 4.6\n",
    )
    .unwrap();
    let row = &rows(&p, 1)[0];
    let reference = evaluate(&EvaluateRequest {
        path: "mode_I".into(),
        overrides: vec![("sediment.phi_deg".into(), toml::Value::Float(4.6))],
        config_dir: Some(configs_dir()),
        sample_interval_s: 100.0,
        ..EvaluateRequest::default()
    })
    .unwrap()
    .summary;
    for key in [
        "status",
        "time_s",
        "cross_track_rms_m",
        "lift_deflection_max_deg",
        "hose_force_long_min_n",
        "hose_force_vert_mean_n",
        "hose_max_tension_n",
    ] {
        assert_eq!(row[key], reference[key], "{key}");
    }
}

#[test]
fn a_trained_controllers_episode_is_not_run_as_the_baselines() {
    let dir = temp_dir("trained");
    let p = plan(&dir, &format!("[sweep]\nname = \"c\"\nseeds = 1\ncontrollers = [\"pretrained\"]\n{SHORT_PATHS}"))
        .unwrap();
    let row = &rows(&p, 1)[0];
    assert_eq!((row["status"].as_str(), row["controller"].as_str()), (Some("failed"), Some("pretrained")));
    assert!(row["failure"].as_str().unwrap().contains("run through the env"), "{row}");
}

#[test]
fn a_stop_ends_the_episodes_and_gives_no_row() {
    let dir = temp_dir("stop");
    let p = plan(&dir, &format!("[sweep]\nname = \"s\"\nseeds = 3\n{SHORT_PATHS}")).unwrap();
    let count = Mutex::new(0);
    // The first row asks to stop: the others, on one thread, are never run.
    let give = |_row: Value| {
        *count.lock().unwrap() += 1;
        false
    };
    let given = run_episodes(p.episodes.clone(), 1, &give, &AtomicBool::new(false)).unwrap();
    assert_eq!((given, *count.lock().unwrap()), (1, 1));
}

#[test]
fn keys_set_twice_duplicate_seeds_and_unbounded_draws_are_refused() {
    let dir = temp_dir("refused");
    let cases: [(&str, &[&str]); 5] = [
        (
            "[sweep]\nname = \"x\"\nseeds = 1\n[settings]\n\"sediment.phi_deg\" = 4.0\n[[axes]]\nkey = \"sediment.phi_deg\"\nvalues = [5.0]\n",
            &["sediment.phi_deg", "is set by settings and axis sediment.phi_deg"],
        ),
        ("[sweep]\nname = \"x\"\nseeds = [1, 2, 1]\n", &["sweep.seeds", "lists seed 1 twice"]),
        ("[sweep]\nname = \"x\"\nseeds = -1\n", &["sweep.seeds", "-1", "a count from 1"]),
        ("[sweep]\nname = \"x\"\nseeds = 1\n[sample]\nseed = 0\nranges = { \"sediment.cohesion_pa\" = [-1e308, 1e308] }\n", &["sample.ranges.sediment.cohesion_pa", "finite"]),
        ("[sweep]\nname = \"x\"\nseeds = 1\n[settings]\n\"path.source\" = \"mode_i\"\n", &["path.source", "\"mode_i\"", "relative to the sweep file's folder"]),
    ];
    assert_refused(&dir, &cases);
    // Unquoted dotted keys are nested tables in TOML: they mean the same as quoted ones.
    let nested =
        plan(&dir, "[sweep]\nname = \"x\"\nseeds = 1\n[settings]\nsediment.phi_deg = 4.2\npath.source = \"mode_I\"\n")
            .unwrap();
    assert_eq!(nested.episodes[0].system.sediment.phi_deg, 4.2);
    assert!(matches!(nested.episodes[0].path, EpisodePath::Fixed(_)));
}
