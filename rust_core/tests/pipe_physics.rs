//! The discrete-element pipe against closed forms (docs/model.md#pipeline-closed-forms): hanging-chain
//! frequencies, cantilever, axial stretch, inextensible catenary, and a weighted pipe in uniform current.

use deepsea_core::run::validation;
use deepsea_core::test_support::paper_config;

// The closed-form cases (hanging chain, cantilever, axial stretch, catenary, pipe in current, seabed
// contact and creep) live in `deepsea_core::run::validation` with their tolerances, so that `deepsea validate`
// reports the same rows these tests assert.

#[test]
fn hanging_chain_natural_frequencies() {
    validation::hanging_chain_modes(&paper_config()).unwrap().assert_passed();
}

#[test]
fn cantilever_tip_deflection() {
    validation::cantilever(&paper_config()).unwrap().assert_passed();
}

#[test]
fn axial_stretch_under_end_load() {
    validation::axial_stretch(&paper_config()).unwrap().assert_passed();
}

#[test]
fn inextensible_catenary() {
    validation::catenary(&paper_config()).unwrap().assert_passed();
}

#[test]
fn weighted_pipe_in_uniform_current() {
    validation::pipe_in_current(&paper_config()).unwrap().assert_passed();
}

#[test]
fn pipe_on_the_seafloor_rests_at_its_contact_sinkage_and_creeps_under_a_current() {
    validation::seabed_contact_creep(&paper_config()).unwrap().assert_passed();
}

/// Gravity and buoyancy are vertical and the seafloor is flat, so the static pipeline with its hose end
/// turned about the ship by an angle is the unturned one turned by that angle (an exact symmetry). The
/// static solver converges only in the vertical plane of world x, so this also checks that a hose end
/// anywhere else (a yawed miner, a ship off the lane's line) is solved at all.
#[test]
fn static_pipeline_turned_about_the_ship_is_the_turned_shape() {
    use deepsea_core::physics::static_pipeline;
    use deepsea_core::physics::{CurrentPoint, CurrentProfile};
    use nalgebra::{UnitQuaternion, Vector3};

    let config = deepsea_core::test_support::paper_config();
    let ship = Vector3::new(-50.0, 3.0, 0.0);
    let end = Vector3::new(-4.5, 3.0, -997.0);
    // A current in the plane of the shape, turned with it.
    let current =
        |direction_deg: f64| CurrentProfile::new(&[CurrentPoint { depth_m: 0.0, speed_m_s: 0.05, direction_deg }]);
    let (reference, _) = static_pipeline(&config, ship, current(0.0), Some(end)).unwrap();
    for angle_deg in [0.5f64, 30.0, 135.0, -100.0] {
        let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), angle_deg.to_radians());
        let turned_end = ship + turn * (end - ship);
        let (chain, _) = static_pipeline(&config, ship, current(angle_deg), Some(turned_end)).unwrap();
        for i in 0..chain.len() {
            let expected = ship + turn * (reference.state.position_m[i] - ship);
            assert!((chain.state.position_m[i] - expected).norm() < 1e-6, "{angle_deg} deg, body {i}");
            assert!(chain.state.orientation[i].angle_to(&(turn * reference.state.orientation[i])) < 1e-9);
        }
        let force = chain.joint_forces().bottom_on_anchor_n;
        let expected = turn * reference.joint_forces().bottom_on_anchor_n;
        assert!((force - expected).norm() < 1e-6 * expected.norm(), "{angle_deg} deg: {force:?} vs {expected:?}");
        assert_eq!(chain.bottom.as_ref().unwrap().point_m, turned_end);
    }
}
