//! The hose's element layout (`hose.element_layout`): a joint at each buoyancy module wherever the config
//! places it, and what that joint does to the still-water start's stability when the hose is hinged there
//! (`hose.module_joints = "hinged"`, MoorDyn's structure, whose static end force it then matches:
//! docs/validation.md#the-buoyed-hose-against-moordyn).

use deepsea_core::config::{ElementLayout, ModuleJoints, SystemConfig};
use deepsea_core::physics::*;
use deepsea_core::test_support::{default_hose_anchor, paper_config};
use nalgebra::Vector3;

fn joint_at_each_module(hinged: bool) -> SystemConfig {
    let mut config = paper_config();
    config.hose.element_layout = ElementLayout::JointAtEachModule;
    if hinged {
        config.hose.module_joints = ModuleJoints::Hinged;
    }
    config
}

/// At the paper's 134 m and 267 m the layout cuts the hose at both modules and lays equal elements of
/// nearly 10 m between (13 + 13 + 13 of 10.23-10.31 m), each module carried at the top joint of the element
/// that starts there; uniform, the same modules ride 4 m and 7 m along 10 m elements.
#[test]
fn each_module_sits_on_a_joint_of_nearly_nominal_elements() {
    let config = joint_at_each_module(false);
    let hose = &config.hose;
    let lengths_m = hose.element_lengths_m();
    assert_eq!(lengths_m.len(), 39);
    let total_m: f64 = lengths_m.iter().sum();
    assert!((total_m - hose.length_m).abs() < 1e-9, "the elements add up to {total_m} m");
    // 134 m in 13, then 133 m in 13 twice.
    let (shortest_m, longest_m) = lengths_m.iter().fold((f64::INFINITY, 0.0f64), |(a, b), &l| (a.min(l), b.max(l)));
    assert!((shortest_m - 133.0 / 13.0).abs() < 1e-12 && (longest_m - 134.0 / 13.0).abs() < 1e-12);
    assert!(shortest_m > 10.23 && longest_m < 10.31, "{shortest_m} to {longest_m} m");
    let ocean = Ocean { density_kg_m3: 1025.0, gravity_m_s2: 9.81, depth_m: 5000.0, current: CurrentProfile::still() };
    let bodies = pipe_bodies(hose, Part::Hose, config.contents.density_kg_m3, &ocean);
    let arcs_m = hose.joint_arcs_m();
    for m in &hose.buoyancy_modules {
        let joint = hose.joint_at(m.arc_length_m).expect("every module on a joint");
        assert!((arcs_m[joint] - m.arc_length_m).abs() < 1e-9);
        // Carried by the element below that joint, at its top end.
        let carrier = &bodies[joint];
        let attachment = carrier.attachments.iter().find(|a| a.net_buoyancy_n == m.net_buoyancy_n).expect("carried");
        assert!((attachment.offset_m + 0.5 * carrier.length_m).abs() < 1e-12, "offset {}", attachment.offset_m);
    }
    // Uniform, the modules fall inside elements: no joint at 134 m.
    assert_eq!(paper_config().hose.joint_at(134.0), None);
}

/// The stability criterion: from the still-water static start with the miner 50 m from the ship,
/// every hose body moved 1 mm sideways (a half sine along the hose, so no joint opens), the pipeline alone
/// at the default step stays within 0.1 m of the start for 300 s. With a joint at each module and the hose
/// hinged there it does; the default hose (uniform, continuous through its modules) starts on a saddle
/// and falls to one side, as does the continuous hose with a joint at each module (the test checks both, so
/// it tells the structures apart).
#[test]
fn hinged_at_its_modules_the_still_water_start_is_stable() {
    let drift = |config: &SystemConfig| {
        let (mut chain, layout) =
            static_pipeline(config, Vector3::zeros(), CurrentProfile::still(), Some(default_hose_anchor(config)))
                .expect("the static start converges");
        let start = chain.state.position_m.clone();
        let first = layout.buffer_index + 1;
        let n = layout.hose_elements;
        for k in 0..n {
            let bump = (std::f64::consts::PI * (k as f64 + 0.5) / n as f64).sin();
            chain.state.position_m[first + k].y += 1e-3 * bump;
        }
        chain.invalidate_jacobian();
        let integrator = Integrator::from_solver(&config.solver);
        let steps = (300.0 / config.solver.pipe_dt_s).round() as usize;
        let mut worst_m: f64 = 0.0;
        for _ in 0..steps {
            chain.step(config.solver.pipe_dt_s, integrator).expect("the step");
            let moved = start.iter().zip(&chain.state.position_m).map(|(a, b)| (a - b).norm()).fold(0.0, f64::max);
            worst_m = worst_m.max(moved);
        }
        worst_m
    };
    let hinged_m = drift(&joint_at_each_module(true));
    let continuous_m = drift(&joint_at_each_module(false));
    let default_m = drift(&paper_config());
    println!(
        "largest move in 300 s: hinged at the modules' joints {hinged_m:.2e} m, continuous through them \
         {continuous_m:.2e} m, the default hose {default_m:.2e} m"
    );
    assert!(hinged_m < 0.1, "hinged at the modules' joints: a body moved {hinged_m:.3} m in 300 s");
    assert!(continuous_m > 0.1, "continuous through the modules' joints: a body moved only {continuous_m:.3} m");
    assert!(default_m > 0.1, "the default hose's start: a body moved only {default_m:.3} m in 300 s");
}
