//! Every kind of bad system file and bad scenario gives one clear error naming the source, the dotted
//! key, the value and what is allowed.

use std::path::{Path, PathBuf};

use deepsea_core::config::{MinerIntegrator, SystemConfig};
use deepsea_core::io::load_system;
use deepsea_core::io::scenario::{prepare, prepare_file, ScenarioSpec};
use deepsea_core::test_support::configs_dir;
use deepsea_core::Error;

fn paper_text() -> String {
    std::fs::read_to_string(configs_dir().join("system").join("paper.toml")).unwrap()
}

fn system_error(text: &str) -> String {
    SystemConfig::from_toml_str(text, "bad.toml").expect_err("must be rejected").to_string()
}

fn assert_mentions(message: &str, parts: &[&str]) {
    for p in parts {
        assert!(message.contains(p), "message {message:?} should mention {p:?}");
    }
}

#[test]
fn paper_config_is_valid() {
    let c = SystemConfig::from_toml_str(&paper_text(), "paper.toml").unwrap();
    assert_eq!(c.miner.elements_per_track, 8);
    assert_eq!(c.sediment.phi_deg, 5.0);
}

#[test]
fn unknown_key_names_file_and_path() {
    let text = paper_text().replace("grouser_height_m = 0.13", "grouser_height_m = 0.13\nwings = 2");
    assert_mentions(&system_error(&text), &["bad.toml", "miner.wings", "unknown field"]);
}

#[test]
fn wrong_type_and_missing_key() {
    let text = paper_text().replace("n = 0.56", "n = \"soft\"");
    assert_mentions(&system_error(&text), &["bad.toml", "sediment.n", "invalid type"]);
    let text = paper_text().replace("k_r = 0.28", "");
    assert_mentions(&system_error(&text), &["sediment", "missing field `k_r`"]);
}

#[test]
fn out_of_range_values_are_all_reported() {
    let text = paper_text()
        .replace("n = 0.56", "n = 2.5")
        .replace("k_r = 0.28", "k_r = 1.0")
        .replace("phi_deg = 5.0", "phi_deg = 45.0")
        .replace("mass_air_kg = 32000.0", "mass_air_kg = -1.0")
        .replace("depth_m = 1000.0", "depth_m = nan");
    let message = system_error(&text);
    assert_mentions(
        &message,
        &[
            "bad.toml",
            "sediment.n = 2.5: must be in (0, 2]",
            "sediment.k_r = 1: must be in (0, 1)",
            "sediment.phi_deg = 45: must be in [0, 45)",
            "miner.mass_air_kg = -1: must be a finite number > 0",
            "water.depth_m = NaN",
        ],
    );
}

#[test]
fn relations_between_values_are_checked() {
    let text = paper_text().replace("phi_deg = 5.0", "phi_deg = 0.0");
    assert_mentions(&system_error(&text), &["sediment.n_gamma = 0.51", "phi_deg = 0"]);
    let text = paper_text().replace("mass_water_kg = 11700.0", "mass_water_kg = 40000.0");
    assert_mentions(&system_error(&text), &["miner.mass_water_kg = 40000", "must not exceed miner.mass_air_kg"]);
    let text = paper_text().replace("elements_per_track = 8", "elements_per_track = 0");
    assert_mentions(&system_error(&text), &["miner.elements_per_track = 0", "[1, 10000]"]);
}

#[test]
fn not_toml_at_all() {
    assert_mentions(&system_error("[miner\nmass = "), &["bad.toml", "not valid TOML"]);
}

#[test]
fn overrides_are_checked_like_file_values() {
    let path = configs_dir().join("system").join("paper.toml");
    let ok = load_system(&path, &[("sediment.phi_deg".into(), toml::Value::Integer(4))], "s.toml").unwrap();
    assert_eq!(ok.sediment.phi_deg, 4.0);
    let err = load_system(&path, &[("miner.wings".into(), toml::Value::Float(1.0))], "s.toml").unwrap_err().to_string();
    assert_mentions(&err, &["s.toml", "miner.wings", "no such key"]);
    let err = load_system(&path, &[("sediment.n".into(), toml::Value::Float(3.0))], "s.toml").unwrap_err().to_string();
    assert_mentions(&err, &["paper.toml", "sediment.n = 3", "(0, 2]", "set by [overrides] in s.toml"]);
    let err = load_system(&path, &[("miner".into(), toml::Value::Float(3.0))], "s.toml").unwrap_err().to_string();
    assert_mentions(&err, &["is a section"]);
    // A value of the wrong type is marked as the overrides', with the value given, as a range error is.
    let four = toml::Value::String("four".into());
    let err = load_system(&path, &[("sediment.phi_deg".into(), four)], "s.toml").unwrap_err();
    assert_eq!(err.problems[0].key, "sediment.phi_deg");
    assert_eq!(err.problems[0].value, "\"four\"");
    assert_mentions(&err.to_string(), &["sediment.phi_deg = \"four\"", "set by [overrides] in s.toml"]);
}

const GOOD_SCENARIO: &str = r#"
system = "paper"
components = ["miner"]
duration_s = 2.0
sample_interval_s = 0.5
[[controls]]
t_s = 0.0
left_track_m_s = 0.5
right_track_m_s = 0.5
"#;

fn scenario_error(text: &str) -> String {
    let base: PathBuf = configs_dir().join("scenarios");
    let result = ScenarioSpec::from_toml_str(text, "s.toml")
        .map_err(Error::from)
        .and_then(|spec| prepare(spec, "s.toml", &base, None));
    rejection(result.map(|_| ()), text)
}

/// The message of a scenario's rejection (a config error, not a simulation's).
fn rejection(result: Result<(), Error>, text: &str) -> String {
    match result {
        Err(Error::Config(e)) => e.to_string(),
        Err(other) => panic!("expected a config error, got {other}"),
        Ok(()) => panic!("scenario should be rejected:\n{text}"),
    }
}

#[test]
fn good_scenario_runs_and_samples_on_time() {
    let spec = ScenarioSpec::from_toml_str(GOOD_SCENARIO, "s.toml").unwrap();
    let prepared = prepare(spec, "s.toml", &configs_dir().join("scenarios"), None).unwrap();
    let out = prepared.run(false).unwrap();
    assert_eq!(out.rows, 5);
    assert_eq!(out.column("t_s").unwrap(), vec![0.0, 0.5, 1.0, 1.5, 2.0]);
}

#[test]
fn bad_scenarios_name_their_key() {
    let cases: Vec<(String, Vec<&str>)> = vec![
        (GOOD_SCENARIO.replace("duration_s", "duraton_s"), vec!["s.toml", "duraton_s", "unknown field"]),
        (GOOD_SCENARIO.replace("duration_s = 2.0", "duration_s = -2.0"), vec!["duration_s = -2", "> 0"]),
        (GOOD_SCENARIO.replace("[\"miner\"]", "[\"miner\", \"submarine\"]"), vec!["components[1]", "submarine", "lift_pipe"]),
        (
            GOOD_SCENARIO.replace("[\"miner\"]", "[\"ship\", \"lift_pipe\", \"buffer\", \"hose\"]"),
            vec!["hose_end", "is required with \"hose\" in components"],
        ),
        (GOOD_SCENARIO.replace("[\"miner\"]", "[\"ship\"]"), vec!["components", "must be one of the sets"]),
        (
            GOOD_SCENARIO.replace("[\"miner\"]", "[\"ship\", \"lift_pipe\", \"buffer\"]"),
            vec!["controls[0].left_track_m_s", "commands the miner, which is not in components"],
        ),
        (format!("{GOOD_SCENARIO}\n[current]\nprofile = [{{ depth_m = 100.0, speed_m_s = 0.3, direction_deg = 0.0 }}, {{ depth_m = 50.0, speed_m_s = 0.1, direction_deg = 0.0 }}]\n"), vec!["current.profile[1].depth_m = 50", "increase"]),
        (format!("{GOOD_SCENARIO}\n[current]\nprofile = [{{ depth_m = 0.0, speed_m_s = -0.3, direction_deg = 0.0 }}]\n"), vec!["current.profile[0].speed_m_s = -0.3"]),
        (format!("{GOOD_SCENARIO}\n[waves]\nheave_period_s = 0.0\n"), vec!["waves.heave_period_s = 0", "> 0"]),
        (format!("{GOOD_SCENARIO}\n[waves]\nheight_m = 2.0\n"), vec!["waves.height_m", "unknown field"]),
        (
            format!("{GOOD_SCENARIO}\n[[controls]]\nt_s = 1.5\n[[controls]]\nt_s = 1.0\n"),
            vec!["controls[2].t_s = 1", "increasing time order", "controls[1].t_s = 1.5"],
        ),
        (GOOD_SCENARIO.replace("left_track_m_s = 0.5", "left_track_m_s = 1.5"), vec!["controls[0].left_track_m_s = 1.5", "max_speed_m_s = 1"]),
        (GOOD_SCENARIO.replace("left_track_m_s = 0.5", "left_track_m_s = nan"), vec!["controls[0].left_track_m_s = NaN"]),
        (GOOD_SCENARIO.replace("t_s = 0.0", "t_s = 0.0\nspeed = 1"), vec!["controls[0].speed", "unknown field"]),
        (GOOD_SCENARIO.replace("\"paper\"", "\"nonexistent\""), vec!["system = \"nonexistent\"", "known: paper"]),
        (GOOD_SCENARIO.replace("\"paper\"", "\"missing/file.toml\""), vec!["system", "no system file"]),
        (format!("{GOOD_SCENARIO}\n[overrides]\n\"sediment.k_r\" = 1.5\n"), vec!["sediment.k_r = 1.5", "(0, 1)", "set by [overrides] in s.toml"]),
        (format!("{GOOD_SCENARIO}\n[overrides]\n\"miner.wings\" = 1\n"), vec!["s.toml", "overrides.\"miner.wings\"", "no such key"]),
        (GOOD_SCENARIO.replace("sample_interval_s = 0.5", "sample_interval_s = 5.0"), vec!["sample_interval_s = 5", "duration_s"]),
    ];
    for (text, parts) in cases {
        let message = scenario_error(&text);
        assert_mentions(&message, &parts);
    }
}

#[test]
fn scenario_files_in_configs_are_valid() {
    let dir = configs_dir().join("scenarios");
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            prepare_file(Path::new(&path), None).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        }
    }
}

const PIPELINE_SCENARIO: &str = r#"
system = "paper"
components = ["ship", "lift_pipe", "buffer"]
duration_s = 4.0
sample_interval_s = 1.0
[current]
profile = [{ depth_m = 0.0, speed_m_s = 0.3, direction_deg = 90.0 }, { depth_m = 800.0, speed_m_s = 0.1, direction_deg = 90.0 }]
[waves]
heave_amplitude_m = 0.5
[[controls]]
t_s = 0.0
ship_vx_m_s = 0.3
"#;

#[test]
fn pipeline_scenario_runs_from_its_static_shape() {
    let spec = ScenarioSpec::from_toml_str(PIPELINE_SCENARIO, "p.toml").unwrap();
    let prepared = prepare(spec, "p.toml", &configs_dir().join("scenarios"), None).unwrap();
    assert_eq!(prepared.system.ship.heave_amplitude_m, 0.5, "[waves] sets the heave");
    let out = prepared.run(false).unwrap();
    assert_eq!(out.rows, 5);
    let buffer_y = out.column("buffer_y_m").unwrap();
    // The current flows towards +y: the buffer starts already displaced that way (static shape in current).
    assert!(buffer_y[0] > 1.0, "{buffer_y:?}");
    let tension = out.column("lift_top_tension_n").unwrap();
    assert!(tension.iter().all(|t| *t > 5e5 && *t < 8e5), "{tension:?}");
    let ship_z = out.column("ship_z_m").unwrap();
    assert!(ship_z.iter().all(|z| z.abs() <= 0.5 + 1e-12));
}

#[test]
fn bad_pipe_and_ship_values_are_named() {
    let text = paper_text()
        .replace("inner_diameter_m = 0.187", "inner_diameter_m = 0.3")
        .replace(
            "element_length_m = 10.0       # assumption (docs/model.md#pipeline-parameters): elements of about 10 m",
            "element_length_m = 900.0",
        )
        .replace("arc_length_m = 267.0", "arc_length_m = 450.0")
        .replace("heave_period_s = 8.0", "heave_period_s = -8.0")
        .replace(
            "cd_tangential = 0.008         # on the wetted perimeter pi D, as MoorDyn does",
            "cd_tangential = -0.1",
        );
    assert_mentions(
        &system_error(&text),
        &[
            "lift_pipe.inner_diameter_m = 0.3: must be below lift_pipe.outer_diameter_m = 0.219",
            "lift_pipe.element_length_m = 900: must not exceed lift_pipe.length_m = 800",
            "hose.buoyancy_modules[1].arc_length_m = 450: must be in [0, 400]",
            "ship.heave_period_s = -8",
            "lift_pipe.cd_tangential = -0.1",
        ],
    );
    // Zero is a valid value for every drag and added-mass coefficient and for the heave amplitude.
    let zeros = paper_text()
        .replace("cd_normal = 1.2", "cd_normal = 0.0")
        .replace("ca_normal = 1.0", "ca_normal = 0.0")
        .replace("heave_amplitude_m = 1.0", "heave_amplitude_m = 0.0");
    SystemConfig::from_toml_str(&zeros, "zeros.toml").expect("zero coefficients are allowed");
}

#[test]
fn hose_scenario_starts_from_the_lazy_wave_and_reports_the_end_force() {
    let text = r#"
system = "paper"
components = ["ship", "lift_pipe", "buffer", "hose"]
duration_s = 20.0
sample_interval_s = 1.0
[hose_end]
x_m = 50.0
y_m = 0.0
height_above_seafloor_m = 3.0
[[controls]]
t_s = 0.0
ship_vx_m_s = 0.1
"#;
    let spec = ScenarioSpec::from_toml_str(text, "h.toml").unwrap();
    let prepared = prepare(spec, "h.toml", &configs_dir().join("scenarios"), None).unwrap();
    let out = prepared.run(false).unwrap();
    let vert = out.column("hose_force_vert_n").unwrap();
    // The tether below the modules pulls its end up by some kN (docs/model.md#hose-weight-tuning: about
    // 17.5 kN on the miner, which the default hose weight is tuned for).
    assert!(vert.iter().all(|f| *f > 5e3 && *f < 3e4), "{vert:?}");
    let top = out.column("hose_top_tension_n").unwrap();
    assert!(top.iter().all(|t| *t > 1e3), "{top:?}");
    let err = ScenarioSpec::from_toml_str(&text.replace("x_m = 50.0", "x_m = 500.0"), "h.toml")
        .map_err(Error::from)
        .and_then(|spec| prepare(spec, "h.toml", &configs_dir().join("scenarios"), None))
        .and_then(|p| p.run(false))
        .unwrap_err()
        .to_string();
    // Refused before the run, naming the key (the static solve's "cannot reach" named none).
    assert!(err.contains("hose_end = (500, 0): must be within 349.8"), "{err}");
}

#[test]
fn controller_interval_must_be_whole_pipeline_steps() {
    let text = paper_text().replace("update_interval_s = 0.1", "update_interval_s = 0.25");
    assert_mentions(&system_error(&text), &["controller.update_interval_s", "0.25", "whole number of pipeline steps"]);
    let text = paper_text().replace("update_interval_s = 0.1", "update_interval_s = 0.3");
    SystemConfig::from_toml_str(&text, "ok.toml").expect("0.3 s is three 0.1 s steps");
}

#[test]
fn track_rate_limit_must_not_be_negative() {
    let text = paper_text().replace("track_rate_limit_m_s2 = 0.0", "track_rate_limit_m_s2 = -0.2");
    assert_mentions(&system_error(&text), &["controller.track_rate_limit_m_s2", "-0.2"]);
}

#[test]
fn the_speed_after_the_first_turn_must_be_a_track_speed() {
    let text = paper_text()
        .replace("cruise_speed_after_first_turn_m_s = 0.0", "cruise_speed_after_first_turn_m_s = -0.1")
        .replace("track_rate_limit_m_s2 = 0.0", "track_rate_limit_m_s2 = -0.2");
    // Both problems at once, each with its key and value.
    assert_mentions(
        &system_error(&text),
        &["controller.cruise_speed_after_first_turn_m_s", "-0.1", "controller.track_rate_limit_m_s2", "-0.2"],
    );
    let text =
        paper_text().replace("cruise_speed_after_first_turn_m_s = 0.0", "cruise_speed_after_first_turn_m_s = 9.0");
    assert_mentions(&system_error(&text), &["controller.cruise_speed_after_first_turn_m_s", "9"]);
}

#[test]
fn hinged_module_joints_need_every_module_on_a_joint() {
    // The paper's modules sit at 134 m and 267 m, inside 10 m elements: hinged, both are named at once.
    let text = paper_text().replace("module_joints = \"continuous\"", "module_joints = \"hinged\"");
    assert_mentions(
        &system_error(&text),
        &[
            "hose.buoyancy_modules[0].arc_length_m",
            "134",
            "hose.buoyancy_modules[1].arc_length_m",
            "267",
            "hose.module_joints = \"hinged\"",
            "the nearest 130 m and 140 m",
        ],
    );
    let on_joints = text
        .replace("arc_length_m = 134.0", "arc_length_m = 130.0")
        .replace("arc_length_m = 267.0", "arc_length_m = 270.0");
    assert!(SystemConfig::from_toml_str(&on_joints, "hinged.toml").is_ok());
    let unknown = paper_text().replace("module_joints = \"continuous\"", "module_joints = \"welded\"");
    assert_mentions(&system_error(&unknown), &["module_joints", "welded"]);
}

#[test]
fn a_joint_at_each_module_needs_room_for_each_element() {
    let layout = paper_text().replace("element_layout = \"uniform\"", "element_layout = \"joint_at_each_module\"");
    // At the paper's 134 m and 267 m there is room, hinged too: every module is on a joint.
    assert!(SystemConfig::from_toml_str(&layout, "layout.toml").is_ok());
    let hinged = layout.replace("module_joints = \"continuous\"", "module_joints = \"hinged\"");
    assert!(SystemConfig::from_toml_str(&hinged, "hinged.toml").is_ok());
    // 2 m from the buffer and 3 m from the other module: both too close for elements of at least 5 m, both named.
    let crowded = layout
        .replace("arc_length_m = 134.0", "arc_length_m = 2.0")
        .replace("arc_length_m = 267.0", "arc_length_m = 5.0");
    assert_mentions(
        &system_error(&crowded),
        &[
            "hose.buoyancy_modules[0].arc_length_m",
            "is 2 m from the top of the hose",
            "hose.buoyancy_modules[1].arc_length_m",
            "is 3 m from buoyancy_modules[0] at 2 m",
            "at least 5 m",
            "element_layout = \"uniform\"",
        ],
    );
    let unknown = paper_text().replace("element_layout = \"uniform\"", "element_layout = \"graded\"");
    assert_mentions(&system_error(&unknown), &["element_layout", "graded"]);
}

#[test]
fn cruise_step_must_not_be_shorter_than_the_miner_step() {
    let text = paper_text().replace("miner_cruise_dt_s = 0.05", "miner_cruise_dt_s = 0.005");
    assert_mentions(&system_error(&text), &["solver.miner_cruise_dt_s", "0.005", "solver.dt_s = 0.01"]);
}

#[test]
fn adaptive_miner_steps_are_checked() {
    let text = paper_text().replace("miner_min_dt_s = 0.001", "miner_min_dt_s = 0.2");
    assert_mentions(&system_error(&text), &["solver.miner_min_dt_s", "0.2", "solver.miner_cruise_dt_s = 0.05"]);
    let text = paper_text().replace("miner_min_dt_s = 0.001", "miner_min_dt_s = 0");
    assert_mentions(&system_error(&text), &["solver.miner_min_dt_s", "0", "(0, "]);
    let text = paper_text().replace("miner_step_tolerance_m_s = 3e-5", "miner_step_tolerance_m_s = -1e-5");
    assert_mentions(&system_error(&text), &["solver.miner_step_tolerance_m_s", "-0.00001", ">= 0"]);
}

#[test]
fn the_miner_integrator_is_one_of_the_known_methods() {
    let with = |value: &str| {
        paper_text().replace("miner_integrator = \"backward_euler\"", &format!("miner_integrator = {value}"))
    };
    assert_eq!(
        SystemConfig::from_toml_str(&with("\"tr_bdf2\""), "tr.toml").unwrap().solver.miner_integrator,
        MinerIntegrator::TrBdf2
    );
    assert_eq!(
        SystemConfig::from_toml_str(&paper_text(), "paper.toml").unwrap().solver.miner_integrator,
        MinerIntegrator::BackwardEuler
    );
    assert_mentions(&system_error(&with("\"rk4\"")), &["miner_integrator", "rk4", "backward_euler", "tr_bdf2"]);
    // The longest adaptive step: 0.1 s for TR-BDF2 only, and never below the shortest.
    let longest = |method: &str, max: &str| {
        with(method).replace("miner_min_dt_s = 0.001", &format!("miner_min_dt_s = 0.001\nminer_max_dt_s = {max}"))
    };
    assert_eq!(
        SystemConfig::from_toml_str(&longest("\"tr_bdf2\"", "0.1"), "tr.toml").unwrap().solver.miner_max_dt_s,
        Some(0.1)
    );
    assert_mentions(
        &system_error(&longest("\"backward_euler\"", "0.1")),
        &["solver.miner_max_dt_s", "0.1", "0.05]", "backward_euler"],
    );
    assert_mentions(
        &system_error(&longest("\"tr_bdf2\"", "0.2")),
        &["solver.miner_max_dt_s", "0.2", "0.1]", "tr_bdf2"],
    );
    assert_mentions(
        &system_error(&longest("\"tr_bdf2\"", "0.0005")),
        &["solver.miner_max_dt_s", "0.0005", "[the shortest adaptive step 0.001"],
    );
}

fn scenario_file_error(text: &str) -> String {
    let dir = std::env::temp_dir().join(format!("deepsea_all_problems_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("s.toml");
    std::fs::write(&path, text).unwrap();
    let result = prepare_file(&path, Some(&configs_dir()));
    std::fs::remove_dir_all(&dir).ok();
    rejection(result.map(|_| ()), text)
}

#[test]
fn every_problem_of_a_scenario_file_is_reported_at_once() {
    // Four faults of different stages in one file: an unknown key (deserialisation), a system value that an
    // override sets out of range (the system's validation), a control after the end (the scenario's own rule)
    // and a command beyond the drive's limit (the commands against the system).
    let text = format!(
        "colour = \"red\"\n{}\n[[controls]]\nt_s = 202.0\n[overrides]\n\"sediment.phi_deg\" = -4.0\n",
        GOOD_SCENARIO.replace("left_track_m_s = 0.5", "left_track_m_s = 1.5")
    );
    let message = scenario_file_error(&text);
    assert_mentions(
        &message,
        &[
            "4 problems",
            "colour: unknown field",
            "sediment.phi_deg = -4",
            "set by [overrides]",
            "controls[1].t_s = 202: must not be after duration_s = 2",
            "controls[0].left_track_m_s = 1.5",
        ],
    );
    // Two type errors and an unknown key: each named, none hiding the others, and no "missing field" for
    // the keys they took out.
    let text =
        GOOD_SCENARIO.replace("duration_s = 2.0", "duration_s = \"two\"").replace("t_s = 0.0", "t_s = []\nspeed = 1")
            + "[overrides]\n\"sediment.n\" = \"soft\"\n";
    let message = scenario_file_error(&text);
    assert_mentions(
        &message,
        &["duration_s: invalid type", "controls[0].t_s: invalid type", "controls[0].speed: unknown field"],
    );
    assert!(!message.contains("missing field"), "{message}");
    // The scenario's own faults found before its system's name or an override's key is refused come with it.
    let text = format!("colour = \"red\"\n{}", GOOD_SCENARIO.replace("\"paper\"", "\"nonexistent\""));
    assert_mentions(&scenario_file_error(&text), &["2 problems", "colour: unknown field", "system = \"nonexistent\""]);
    let text = format!("colour = \"red\"\n{GOOD_SCENARIO}\n[overrides]\n\"miner.wings\" = 1\n");
    assert_mentions(&scenario_file_error(&text), &["2 problems", "colour: unknown field", "overrides.\"miner.wings\""]);
}

#[test]
fn every_problem_of_a_system_file_is_reported_at_once() {
    let wings = paper_text().replace("grouser_height_m = 0.13", "grouser_height_m = 0.13\nwings = 2");
    // Unknown keys beside values of the wrong type, all of them.
    let text = wings.replace("n = 0.56", "n = \"soft\"").replace("k_r = 0.28", "k_r = [1]");
    let message = system_error(&text);
    assert_mentions(
        &message,
        &["3 problems", "miner.wings: unknown field", "sediment.n: invalid type", "sediment.k_r: invalid type"],
    );
    // Unknown keys beside range errors. (Ranges are checked once every value has its type: a placeholder
    // for a wrong one would be no value to check.)
    let message = system_error(&wings.replace("phi_deg = 5.0", "phi_deg = 45.0").replace("n = 0.56", "n = 2.5"));
    assert_mentions(
        &message,
        &["3 problems", "miner.wings: unknown field", "sediment.phi_deg = 45", "sediment.n = 2.5"],
    );
}

#[test]
fn physically_absurd_values_are_refused_naming_the_key_and_the_range() {
    // Values that ran before (a 219 m pipe, gravity of 5e-324, a 1e12 kg miner, ...), each refused with its
    // range and where the range comes from.
    let path = configs_dir().join("system").join("paper.toml");
    let cases: &[(&str, f64, &str)] = &[
        ("lift_pipe.outer_diameter_m", 219.0, "under 2 m across"),
        ("water.gravity_m_s2", 5e-324, "Earth's"),
        ("water.gravity_m_s2", 1e300, "Earth's"),
        ("water.density_kg_m3", 1e-9, "seawater"),
        ("sediment.cohesion_pa", 1e12, "stiff clay"),
        ("lift_pipe.youngs_modulus_pa", 1e20, "steel"),
        ("miner.mass_air_kg", 1e12, "seafloor vehicle"),
        ("ship.heave_period_s", 0.01, "10 pipeline steps"),
        ("ship.heave_amplitude_m", 500.0, "roughest seas"),
        ("water.depth_m", 10.0, "the buffer would be in the seafloor"),
    ];
    for (key, value, reason) in cases {
        let err = load_system(&path, &[(key.to_string(), toml::Value::Float(*value))], "s.toml").unwrap_err();
        let message = err.to_string();
        assert_mentions(&message, &[key, reason, "set by [overrides] in s.toml"]);
    }
    let text = format!("{GOOD_SCENARIO}\n[initial]\nyaw_deg = 1e9\n[current]\nprofile = [{{ depth_m = 0.0, speed_m_s = 0.1, direction_deg = 1e308 }}]\n");
    assert_mentions(
        &scenario_error(&text),
        &["initial.yaw_deg = 1000000000: must be an angle in [-360, 360]", "current.profile[0].direction_deg = 1e308"],
    );
}

#[test]
fn a_hose_end_out_of_the_hoses_reach_is_refused_before_the_run() {
    // The paper's system: 1,000 m of water, an 800 m lift pipe, a 3 m buffer, a 400 m hose; an end 3 m above
    // the seafloor is 194 m below the buffer, so the hose reaches sqrt(400² - 194²) = 349.8 m out.
    let hose = |start_x: f64, track: &str| {
        format!(
            "system = \"paper\"\ncomponents = [\"ship\", \"lift_pipe\", \"buffer\", \"hose\"]\nduration_s = 300.0\n\
             sample_interval_s = 1.0\n[hose_end]\nx_m = {start_x}\ny_m = 0.0\nheight_above_seafloor_m = 3.0\n{track}\
             [[controls]]\nt_s = 0.0\nship_vx_m_s = 0.0\n"
        )
    };
    // A start out of reach, a track point 5 km away at 250 s (the ship covers at most 250 m by then), and a
    // leg faster than the miner's 1 m/s: all three at once.
    let track = "[[hose_end.track]]\nt_s = 30.0\nx_m = 100.0\ny_m = 0.0\n\
                 [[hose_end.track]]\nt_s = 250.0\nx_m = 5000.0\ny_m = 0.0\n";
    let message = scenario_error(&hose(360.0, track));
    assert_mentions(
        &message,
        &[
            "hose_end = (360, 0): must be within 349.8",
            "hose_end.track[1] = (5000, 0): must be within 599.8",
            "hose_end.track[1] = (5000, 0) at t = 250 s: must be reached at most at miner.drive.max_speed_m_s = 1",
        ],
    );
    // The same scenario within reach runs.
    let ok = hose(50.0, "[[hose_end.track]]\nt_s = 30.0\nx_m = 50.0\ny_m = 0.0\n");
    let spec = ScenarioSpec::from_toml_str(&ok, "s.toml").unwrap();
    assert!(prepare(spec, "s.toml", &configs_dir().join("scenarios"), None).is_ok());
    // A hose too short to reach the seafloor from the buffer, in the system itself.
    let path = configs_dir().join("system").join("paper.toml");
    let err = load_system(&path, &[("hose.length_m".to_string(), toml::Value::Float(150.0))], "s.toml").unwrap_err();
    assert_mentions(&err.to_string(), &["hose.length_m = 150", "would not reach the seafloor from the buffer"]);
}

#[test]
fn an_irregular_sea_s_values_are_checked_together_naming_each_key() {
    let text = paper_text()
        .replace("spectrum = \"regular\"", "spectrum = \"jonswap\"")
        .replace("tp_s = 8.0", "tp_s = 1.0")
        .replace("gamma = 3.3 ", "gamma = 12.0 ")
        .replace("components = 200", "components = 5")
        .replace("phase_deg =       [0.0, 0.0,  0.0,", "phase_deg =       [0.0, 0.0,");
    assert_mentions(
        &system_error(&text),
        &[
            "ship.sea.tp_s = 1: must be in [3, 30]",
            "ship.sea.gamma = 12: must be in [1, 7]",
            "ship.sea.components = 5: must be from 16 to 4096",
            "ship.heave_rao.phase_deg = 8 values: needs one value per ship.heave_rao.period_s (9)",
        ],
    );
    let choppy = paper_text().replace("spectrum = \"regular\"", "spectrum = \"choppy\"");
    assert_mentions(
        &system_error(&choppy),
        &["ship.sea.spectrum", "choppy", "regular", "pierson_moskowitz", "jonswap"],
    );
    let unordered = paper_text().replace("period_s =        [3.0, 4.0,", "period_s =        [3.0, 2.0,");
    assert_mentions(&system_error(&unordered), &["ship.heave_rao.period_s[1] = 2: the periods must increase"]);
}
