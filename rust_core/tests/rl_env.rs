//! The RL environment core (`rl/`) from Rust: what a residual action does to the commands, and that a
//! batch of seeded environments gives the same bits on one and two threads.

use deepsea_core::io::env::{load_env_config, resolve_path, EnvArgs, LooseTable};
use deepsea_core::rl::{
    baseline_action, ActionMode, Autoreset, EnvConfig, EnvSpec, PathSource, RewardTerms, VecEnvCore, ACT, OBSERVATION,
    OBSERVATION_NAMES, REWARD_TERMS,
};
use deepsea_core::system::LaneGeneratorSpec;
use deepsea_core::test_support::{configs_dir, paper_config};

fn env_config(residual: &str) -> EnvConfig {
    load_env_config(&configs_dir().join("env").join("mining.toml"), &[("residual", Some(&table(residual)))], None, None)
        .unwrap()
}

fn mode_i_core(residual_json: &str) -> VecEnvCore {
    let spec = EnvSpec {
        system: paper_config(),
        path: PathSource::Fixed(resolve_path("mode_I", 0, Some(&configs_dir())).unwrap()),
        env: env_config(residual_json),
        randomize: false,
        action_mode: ActionMode::Residual,
    };
    VecEnvCore::new(spec, 1, 1, Autoreset::Disabled, None).unwrap()
}

/// The track commands of every pipeline step under a constant `action`.
fn track_commands(residual_json: &str, action: [f32; ACT], steps: usize) -> Vec<[f64; 2]> {
    let mut core = mode_i_core(residual_json);
    (0..steps)
        .map(|_| {
            let r = core.step(&action).unwrap();
            assert!(!r[0].tracks_limited);
            let c = core.episodes[0].last_command;
            [c[0], c[1]]
        })
        .collect()
}

#[test]
fn a_zero_difference_scale_makes_opposite_track_actions_the_baseline() {
    // Mean scale only: a_left = +1, a_right = -1 has mean 0, so the tracks get no correction at all and
    // the run is the baseline's, bit for bit.
    let mean_only =
        r#"{"track_mean_m_s": 0.1, "track_difference_m_s": 0.0, "ship_along_m_s": 0.0, "ship_across_m_s": 0.0}"#;
    let opposite = track_commands(mean_only, [1.0, -1.0, 0.7, -0.3], 40);
    let zero = track_commands(mean_only, [0.0; ACT], 40);
    assert_eq!(opposite, zero);
}

#[test]
fn the_mean_scale_moves_both_tracks_and_the_difference_scale_turns() {
    // With one pipeline step per env step, the step's command is the baseline's at the known initial
    // state plus the correction: compare with that command given to the episode directly.
    let scales =
        r#"{"track_mean_m_s": 0.1, "track_difference_m_s": 0.2, "ship_along_m_s": 0.0, "ship_across_m_s": 0.0}"#;
    let mut spec = mode_i_core(scales).spec().clone();
    spec.env.control_dt_s = spec.system.solver.pipe_dt_s;
    for (action, correction) in [
        ([1.0f32, 1.0, 0.0, 0.0], [0.1, 0.1]),
        ([-1.0, 1.0, 0.0, 0.0], [-0.2, 0.2]),
        // mean 0.25 x 0.1, half difference -0.25 x 0.2
        ([0.5, 0.0, 0.0, 0.0], [0.025 + 0.05, 0.025 - 0.05]),
    ] {
        let mut core = VecEnvCore::new(spec.clone(), 1, 1, Autoreset::Disabled, None).unwrap();
        let mut direct = core.episodes[0].clone();
        let base = direct.baseline_command();
        direct.step([base[0] + correction[0], base[1] + correction[1], base[2], base[3]]).unwrap();
        core.step(&action).unwrap();
        let via_env = &core.episodes[0];
        assert_eq!(via_env.last_command, direct.last_command, "action {action:?}");
        assert_eq!(via_env.system.miner.state.position_m, direct.system.miner.state.position_m, "action {action:?}");
    }
}

#[test]
fn seeded_random_environments_give_the_same_bits_on_one_and_two_threads() {
    let spec = EnvSpec {
        system: paper_config(),
        path: PathSource::Random(
            LaneGeneratorSpec::from_file(&configs_dir().join("paths").join("random.toml")).unwrap(),
        ),
        env: env_config(r#"{"track_mean_m_s": 0.2, "track_difference_m_s": 0.2}"#),
        randomize: true,
        action_mode: ActionMode::Residual,
    };
    let run = |threads: usize| {
        let mut core = VecEnvCore::new(spec.clone(), 3, threads, Autoreset::SameStep, None).unwrap();
        core.reset_all(Some(&[7, 8, 9])).unwrap();
        let mut rewards = Vec::new();
        for k in 0..30 {
            let a: Vec<f32> = (0..3 * ACT).map(|j| (((k * 7 + j * 3) % 11) as f32 / 5.0 - 1.0) * 0.5).collect();
            rewards.extend(core.step(&a).unwrap().iter().map(|r| r.reward));
        }
        (rewards, core.observations.clone())
    };
    let (r1, o1) = run(1);
    let (r2, o2) = run(2);
    assert_eq!(r1, r2);
    assert_eq!(o1, o2);
}

/// A reset onto a new lane pattern in still water reuses the static shape its env solved before
/// (physics::StaticStarts): the episode it starts has the bits of the same seed's reset in a fresh env,
/// whatever that env ran before.
#[test]
fn a_reset_that_reuses_a_static_shape_starts_the_fresh_env_s_episode() {
    let spec = EnvSpec {
        system: paper_config(),
        path: PathSource::Random(
            LaneGeneratorSpec::from_file(&configs_dir().join("paths").join("random.toml")).unwrap(),
        ),
        env: env_config("{}"),
        randomize: false,
        action_mode: ActionMode::Direct,
    };
    let mut used = VecEnvCore::new(spec.clone(), 1, 1, Autoreset::Disabled, Some(3)).unwrap();
    for _ in 0..5 {
        used.step(&[0.8, 0.3, 0.1, -0.2]).unwrap();
    }
    used.reset_one(0, Some(11)).unwrap();
    assert_eq!(used.static_shapes_kept(0), 1, "the second reset reused the first one's shape");
    // Its first reset, from the same stream, solves the shape.
    let mut fresh = VecEnvCore::new(spec, 1, 1, Autoreset::Disabled, Some(11)).unwrap();
    assert_eq!(used.observations, fresh.observations);
    let (a, b) = (&used.episodes[0].system, &fresh.episodes[0].system);
    assert_eq!(a.chain.state.position_m, b.chain.state.position_m);
    assert_eq!(a.chain.state.orientation, b.chain.state.orientation);
    assert_eq!(a.miner.state.position_m, b.miner.state.position_m);
    for _ in 0..3 {
        used.step(&[0.5, -0.5, 0.0, 0.0]).unwrap();
        fresh.step(&[0.5, -0.5, 0.0, 0.0]).unwrap();
    }
    assert_eq!(used.observations, fresh.observations);
}

#[test]
fn next_step_autoreset_ends_with_the_last_observation_and_resets_in_the_following_step() {
    let mut spec = mode_i_core("{}").spec().clone();
    spec.env.max_episode_steps = 2;
    let step_all = |autoreset: Autoreset, threads: usize| {
        let mut core = VecEnvCore::new(spec.clone(), 2, threads, autoreset, None).unwrap();
        let first = core.observations.clone();
        let mut steps = Vec::new();
        for _ in 0..5 {
            let r = core.step(&[0.5; 2 * ACT]).unwrap();
            steps.push((
                r.iter().map(|r| (r.reward, r.truncated, r.reset_step)).collect::<Vec<_>>(),
                core.observations.clone(),
            ));
        }
        (first, steps)
    };
    let (first, next) = step_all(Autoreset::NextStep, 1);
    // Steps 1 and 2 play the episode (2 ends it, its own last observation returned); step 3 resets
    // without stepping: reward 0, no flag, the first observation again; 4 and 5 play the next one.
    assert!(next[1].0.iter().all(|&(_, truncated, reset)| truncated && !reset));
    assert_ne!(next[1].1, first);
    assert!(next[2].0.iter().all(|&(reward, truncated, reset)| reward == 0.0 && !truncated && reset));
    assert_eq!(next[2].1, first);
    assert!(next[4].0.iter().all(|&(_, truncated, _)| truncated));
    // The same step's episode under same-step autoreset, one step earlier; and the same bits on 2 threads.
    let (_, same) = step_all(Autoreset::SameStep, 1);
    assert_eq!(same[1].1, first);
    assert_eq!(same[2].0[0].0, next[3].0[0].0);
    assert_eq!(step_all(Autoreset::NextStep, 2).1, next);
}

fn args() -> EnvArgs {
    EnvArgs { threads: 1, config_dir: Some(configs_dir()), ..EnvArgs::default() }
}

/// A table argument as the bindings hand it over.
fn table(json: &str) -> LooseTable {
    serde_json::from_str(json).expect("a JSON object")
}

#[test]
fn every_bad_argument_is_named_with_its_value_and_what_is_allowed() {
    let cases: Vec<(EnvArgs, [&str; 3])> = vec![
        (EnvArgs { num_envs: 0, ..args() }, ["num_envs", "0", "from 1 to 65536"]),
        (EnvArgs { threads: -2, ..args() }, ["threads", "-2", "from 1 to 1024"]),
        (EnvArgs { control_dt_s: Some(0.0), ..args() }, ["control_dt_s", "0", "(0, 60]"]),
        (EnvArgs { control_dt_s: Some(f64::NAN), ..args() }, ["control_dt_s", "NaN", "(0, 60]"]),
        (EnvArgs { max_episode_steps: Some(0), ..args() }, ["max_episode_steps", "0", "from 1"]),
        (EnvArgs { max_episode_steps: Some(-5), ..args() }, ["max_episode_steps", "-5", "from 1"]),
        (EnvArgs { action_mode: "sideways".into(), ..args() }, ["action_mode", "sideways", "residual"]),
        (EnvArgs { path: "nowhere".into(), ..args() }, ["path", "nowhere", "mode_I"]),
        (EnvArgs { path: "random:x".into(), ..args() }, ["path", "random:x", "N >= 0"]),
        (EnvArgs { reward: Some(table(r#"{"speed": 1}"#)), ..args() }, ["reward", "speed", "progress"]),
        (
            EnvArgs { termination: Some(table(r#"{"stall_time_s": -1}"#)), ..args() },
            ["termination.stall_time_s", "-1", "0 (off)"],
        ),
        (
            EnvArgs { termination: Some(table(r#"{"stall_progress_m": 5}"#)), ..args() },
            ["termination.stall_time_s", "0", "together with"],
        ),
        (
            EnvArgs { termination: Some(table(r#"{"cross_track_max_m": 40}"#)), ..args() },
            ["termination.cross_track_max_m", "40", "(0, 30]"],
        ),
        (
            EnvArgs { termination: Some(table(r#"{"stall_m": 5}"#)), ..args() },
            ["termination", "stall_m", "stall_progress_m"],
        ),
        (EnvArgs { task: Some(table(r#"{"penalty_cap": -1}"#)), ..args() }, ["task.penalty_cap", "-1", "0 (no cap)"]),
        (EnvArgs { task: Some(table(r#"{"turn_observation": 1}"#)), ..args() }, ["task", "turn_observation", "bool"]),
    ];
    for (a, words) in cases {
        let message = a.build().err().expect("refused").to_string();
        for w in words {
            assert!(message.contains(w), "{w:?} not in {message:?}");
        }
    }
    let message = deepsea_core::io::env::seeds("seed", &[3, -1]).unwrap_err().to_string();
    assert!(message.contains("seed = -1") && message.contains(">= 0"), "{message}");
}

#[test]
fn names_come_from_one_table_each() {
    assert_eq!(OBSERVATION_NAMES.len(), OBSERVATION.len());
    assert_eq!(OBSERVATION_NAMES[27], "hose_force_vert");
    let weights = load_env_config(&configs_dir().join("env").join("mining.toml"), &[], None, None).unwrap().reward;
    let json = serde_json::to_value(weights).unwrap();
    let keys: Vec<&str> = json.as_object().unwrap().keys().map(String::as_str).collect();
    let mut expected = REWARD_TERMS.to_vec();
    expected.sort();
    let mut keys = keys;
    keys.sort();
    assert_eq!(keys, expected);
    assert_eq!(RewardTerms::from_array(weights.to_array()), weights);
}

#[test]
fn given_starts_are_where_every_reset_returns() {
    let mut spec = mode_i_core("{}").spec().clone();
    spec.env.max_episode_steps = 3;
    let mut core = VecEnvCore::new(spec.clone(), 2, 1, Autoreset::NextStep, None).unwrap();
    // Env 1 on a softer sediment and a random lane: its own start, not the env's path.
    let mut soft = paper_config();
    soft.sediment.phi_deg = 4.0;
    let lane =
        LaneGeneratorSpec::from_file(&configs_dir().join("paths").join("random.toml")).unwrap().generate(5, [0.0, 0.0]);
    let starts = vec![
        deepsea_core::system::Episode::new(
            &paper_config(),
            resolve_path("mode_I", 0, Some(&configs_dir())).unwrap(),
            Default::default(),
        )
        .unwrap(),
        deepsea_core::system::Episode::new(&soft, lane.clone(), Default::default()).unwrap(),
    ];
    core.set_starts(starts).unwrap();
    assert!(core.has_fixed_starts());
    assert_eq!(core.episodes[1].path, lane);
    let first = core.observations.clone();
    let mut observed = Vec::new();
    for _ in 0..8 {
        core.step(&[0.2; 2 * ACT]).unwrap();
        observed.push(core.observations.clone());
    }
    // Three steps, the ending, a reset step back to the given starts, and the same three steps again.
    assert_eq!(observed[3], first);
    assert_eq!(observed[4..7], observed[0..3]);
    assert_eq!(core.episodes[1].path, lane);
    assert!(VecEnvCore::new(spec, 2, 1, Autoreset::NextStep, None)
        .unwrap()
        .set_starts(Vec::new())
        .unwrap_err()
        .to_string()
        .contains("one start per env (2)"));
}

#[test]
fn the_packaged_variants_load_and_a_bad_entry_is_named_by_id_and_key() {
    use deepsea_core::io::env::load_variants;
    let variants =
        load_variants(&configs_dir().join("env").join("variants.toml")).expect("the repository's variants load");
    let ids: Vec<&str> = variants.iter().map(|(id, _)| id.as_str()).collect();
    for needed in ["DeepSeaMining-v0", "DeepSeaMining-v1", "DeepSeaMiningResidual-v1", "DeepSeaMiningRandomized-v1"] {
        assert!(ids.contains(&needed), "{needed} not in {ids:?}");
    }
    let dir = std::env::temp_dir().join(format!("deepsea_variants_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("variants.toml");
    for (text, named) in [
        ("[\"X-v1\"]\ndifficulty = \"easy\"\ndescription = \"d\"\nsuccess = \"s\"\nlevel = 3\n[\"X-v1\".kwargs]\n", ["\"X-v1\"", "level"]),
        ("[\"X-v1\"]\ndifficulty = \"easy\"\ndescription = \"d\"\nsuccess = \"s\"\nmax_episode_steps = 0\n[\"X-v1\".kwargs]\n", ["\"X-v1\".max_episode_steps", "0"]),
        ("[\"X-v1\"]\ndescription = \"d\"\nsuccess = \"s\"\n[\"X-v1\".kwargs]\n", ["\"X-v1\"", "difficulty"]),
    ] {
        std::fs::write(&file, text).unwrap();
        let message = load_variants(&file).expect_err("refused").to_string();
        for part in named {
            assert!(message.contains(part), "{part} not in {message}");
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_cost_counts_the_constraints_the_steps_end_state_breaks() {
    // A deflection threshold inside what the baseline reaches early in mode I, so the term takes both
    // values; checked against the deflection the same step reports.
    let config = load_env_config(
        &configs_dir().join("env").join("mining.toml"),
        &[("cost", Some(&table(r#"{"lift_deflection_fraction": 0.02}"#)))],
        None,
        None,
    )
    .unwrap();
    let limit_deg = paper_config().limits.lift_deflection_max_deg;
    let path = resolve_path("mode_I", 0, Some(&configs_dir())).unwrap();
    let spec = EnvSpec {
        system: paper_config(),
        path: PathSource::Fixed(path),
        env: config,
        randomize: false,
        action_mode: ActionMode::Residual,
    };
    let mut core = VecEnvCore::new(spec, 1, 1, Autoreset::Disabled, None).unwrap();
    let mut seen = [false; 2];
    for _ in 0..60 {
        let r = core.step(&[0.0; ACT]).unwrap().remove(0);
        let broken = r.progress.lift_deflection_deg > 0.02 * limit_deg;
        assert_eq!(r.cost_terms.lift_deflection, if broken { 1.0 } else { 0.0 });
        assert_eq!(r.cost, r.cost_terms.to_array().iter().sum::<f64>());
        seen[usize::from(broken)] = true;
    }
    assert_eq!(seen, [true, true], "the threshold should be crossed in the first 60 s");
}

/// The baseline's command at the start of each 1 s control step as a steering action: the tracks' mean,
/// a turn demand of ±1 when the baseline runs a turning pair, the ship's velocity in the path frame.
fn baseline_as_steer(core: &mut VecEnvCore) -> [f32; ACT] {
    let e = &mut core.episodes[0];
    let [l, r, vx, vy] = e.baseline_command();
    let heading = e.at.heading_rad;
    let (along, across) = (vx * heading.cos() + vy * heading.sin(), -vx * heading.sin() + vy * heading.cos());
    let turn = if (r - l).abs() > 0.1 { (r - l).signum() } else { 0.0 };
    [(0.5 * (l + r)) as f32, turn as f32, along as f32, across as f32]
}

/// Env 0 of `core` under `act` until its episode ends (at most 4,000 steps): the last step's result.
fn until_done(
    core: &mut VecEnvCore,
    mut act: impl FnMut(&mut VecEnvCore) -> [f32; ACT],
) -> deepsea_core::rl::StepResult {
    for _ in 0..4000 {
        let a = act(core);
        let r = core.step(&a).unwrap().remove(0);
        if r.terminated || r.truncated {
            return r;
        }
    }
    panic!("no ending in 4,000 steps")
}

#[test]
fn the_steering_action_expresses_the_baselines_turns_at_the_control_step() {
    // The baseline's relay, sampled once a control step instead of every 0.1 s, driven through the
    // steering parametrisation: it completes mode I with no limit broken, so that action space can
    // follow the path; it cannot be the reason a policy does not.
    let path = resolve_path("mode_I", 0, Some(&configs_dir())).unwrap();
    let env = load_env_config(&configs_dir().join("env").join("mining.toml"), &[], None, None).unwrap();
    let spec = EnvSpec {
        system: paper_config(),
        path: PathSource::Fixed(path),
        env,
        randomize: false,
        action_mode: ActionMode::Steer,
    };
    let mut core = VecEnvCore::new(spec, 1, 1, Autoreset::Disabled, None).unwrap();
    let r = until_done(&mut core, baseline_as_steer);
    assert!(
        r.is_success,
        "steering the baseline's way: {} at {:.0} of {:.0} m, violations {:?}",
        r.progress.status, r.progress.path_s_m, r.progress.path_length_m, r.violations
    );
}

#[test]
fn a_lane_generator_file_or_its_name_draws_a_new_pattern_from_its_ranges() {
    use deepsea_core::io::env::path_source;
    let dir = configs_dir();
    let file = dir.join("paths").join("random_short_lanes.toml");
    for choice in ["random_short_lanes".to_string(), file.display().to_string()] {
        let Ok(PathSource::Random(g)) = path_source(&choice, Some(&dir)) else { panic!("{choice}: a generator") };
        assert_eq!(g.lane_length_m, [60.0, 120.0], "{choice}");
    }
    // A waypoint file by bare name is a fixed path, as by its file name.
    assert!(matches!(path_source("mode_II", Some(&dir)), Ok(PathSource::Fixed(_))));
    let err = path_source("no_such_paths", Some(&dir)).expect_err("refused").to_string();
    assert!(err.contains("no_such_paths") && err.contains("lane generator"), "{err}");
}

#[test]
fn a_yaw_rate_demand_turns_the_miner_at_about_that_rate_and_follows_mode_i() {
    use deepsea_core::rl::YAW_RATE_DEMAND_MAX_RAD_S;
    let spec = |path: &str| EnvSpec {
        system: paper_config(),
        path: PathSource::Fixed(resolve_path(path, 0, Some(&configs_dir())).unwrap()),
        env: load_env_config(&configs_dir().join("env").join("mining.toml"), &[], None, None).unwrap(),
        randomize: false,
        action_mode: ActionMode::YawRate,
    };
    // Held demands on a straight start: the miner's heading after 60 s against demand x 60 s (after a first
    // 30 s at cruise). The loop is a relay on a stick-slip turn, so the tolerance is a third of the demand.
    for demand in [-0.5f32, 0.3, 0.6] {
        let mut core = VecEnvCore::new(spec("mode_I"), 1, 1, Autoreset::Disabled, None).unwrap();
        for _ in 0..30 {
            core.step(&[0.5, 0.0, 0.0, 0.0]).unwrap();
        }
        let yaw = |c: &VecEnvCore| c.episodes[0].yaw_unwrapped_rad;
        let before = yaw(&core);
        for _ in 0..60 {
            core.step(&[0.3, demand, 0.0, 0.0]).unwrap();
        }
        let turned = yaw(&core) - before;
        let wanted = demand as f64 * YAW_RATE_DEMAND_MAX_RAD_S * 60.0;
        assert!(
            (turned - wanted).abs() < wanted.abs() / 3.0,
            "demand {demand}: turned {turned:.3} rad, wanted {wanted:.3}"
        );
    }
    // A path follower through the demand (the path's rate at the speed, less the heading and cross-track
    // errors) completes mode I with no limit broken: the action space can follow the path.
    let mut core = VecEnvCore::new(spec("mode_I"), 1, 1, Autoreset::Disabled, None).unwrap();
    let r = until_done(&mut core, |core| {
        // The ship: a zero correction, the baseline's trailing law.
        let (along, across) = (0.0, 0.0);
        let e = &core.episodes[0];
        let speed = 0.3;
        let rate =
            speed * e.path.curvature_at(e.at.s_m + 3.0) - 0.05 * e.heading_error_rad() - 0.01 * e.at.cross_track_m;
        [speed as f32, (rate / YAW_RATE_DEMAND_MAX_RAD_S) as f32, along, across]
    });
    assert!(
        r.is_success,
        "following through yaw-rate demands: {} at {:.0} of {:.0} m, violations {:?}",
        r.progress.status, r.progress.path_s_m, r.progress.path_length_m, r.violations
    );
}

#[test]
fn a_heading_demand_is_held_by_the_relay_and_the_baselines_guidance_through_it_drives_as_the_baseline() {
    use deepsea_core::rl::HEADING_DEMAND_MAX_DEG;
    let spec = |mode: ActionMode| EnvSpec {
        system: paper_config(),
        path: PathSource::Fixed(resolve_path("mode_I", 0, Some(&configs_dir())).unwrap()),
        env: load_env_config(&configs_dir().join("env").join("mining.toml"), &[], None, None).unwrap(),
        randomize: false,
        action_mode: mode,
    };
    let band_deg = paper_config().controller.heading_deadband_deg;
    // Held demands on mode I's straight start (after 30 s at cruise): 40 s later the miner's heading off the
    // path's is the demand within the relay's dead band, plus one 0.1 s update of the firm pair's turn
    // (about 0.1 rad/s, 0.6°) and its stick-slip: 1° beyond the band.
    for demand in [-0.5f32, 0.2, 0.6] {
        let mut core = VecEnvCore::new(spec(ActionMode::Heading), 1, 1, Autoreset::Disabled, None).unwrap();
        for _ in 0..30 {
            core.step(&[0.5, 0.0, 0.0, 0.0]).unwrap();
        }
        for _ in 0..40 {
            core.step(&[0.3, demand, 0.0, 0.0]).unwrap();
        }
        let off_deg = core.episodes[0].heading_error_rad().to_degrees();
        let wanted_deg = demand as f64 * HEADING_DEMAND_MAX_DEG;
        assert!(
            (off_deg - wanted_deg).abs() < band_deg + 1.0,
            "demand {demand}: {off_deg:.2}° off the path, wanted {wanted_deg:.2}° within {band_deg}° + 1°"
        );
    }
    // The baseline's guidance (its intercept and its heading 3 m ahead, its speeds) as the heading action,
    // sampled once a control step (`baseline_action`, the target a training config's `[imitation]` fits), completes mode I
    // about as the baseline does: the inner loop is the baseline's relay, so the action space costs no
    // accuracy. The reference is the baseline itself (a zero residual action), run here.
    let rms = |r: &[f64]| (r.iter().map(|e| e * e).sum::<f64>() / r.len() as f64).sqrt();
    let run = |mode: ActionMode, act: &dyn Fn(&deepsea_core::system::Episode) -> [f32; ACT]| {
        let mut core = VecEnvCore::new(spec(mode), 1, 1, Autoreset::Disabled, None).unwrap();
        let mut cross_track = vec![];
        let r = until_done(&mut core, |core| {
            cross_track.push(core.episodes[0].at.cross_track_m);
            act(&core.episodes[0])
        });
        (r, rms(&cross_track), core.episodes[0].system.elapsed_s())
    };
    let (base, base_rms, base_s) = run(ActionMode::Residual, &|_| [0.0; ACT]);
    let as_baseline =
        |mode: ActionMode| move |e: &deepsea_core::system::Episode| baseline_action(mode, e).unwrap().map(|v| v as f32);
    let (guided, guided_rms, guided_s) = run(ActionMode::Heading, &as_baseline(ActionMode::Heading));
    // The direct action of the baseline's command is that command, but held for a control step (1 s) where
    // the baseline recomputes it every 0.1 s: its relay switches ten times more coarsely, within the heading
    // action's tolerance.
    let (direct, direct_rms, direct_s) = run(ActionMode::Direct, &as_baseline(ActionMode::Direct));
    assert!(direct.is_success, "direct: {:?}", direct.violations);
    assert!(
        direct_rms < 1.5 * base_rms + 0.05 && direct_s < 1.05 * base_s,
        "direct through baseline_action: {direct_rms:.3} m rms in {direct_s:.0} s; the baseline {base_rms:.3} m in \
         {base_s:.0} s"
    );
    assert!(baseline_action(
        ActionMode::YawRate,
        &VecEnvCore::new(spec(ActionMode::YawRate), 1, 1, Autoreset::Disabled, None).unwrap().episodes[0]
    )
    .is_none());
    assert!(base.is_success && guided.is_success, "baseline {:?}, guided {:?}", base.violations, guided.violations);
    assert!(
        guided_rms < 1.5 * base_rms + 0.05 && guided_s < 1.05 * base_s,
        "guided: {guided_rms:.3} m rms in {guided_s:.0} s; the baseline {base_rms:.3} m in {base_s:.0} s"
    );
}
