//! The loads on the miner as outputs report them (per element, per track, the whole), and the soil laws
//! on one mesh element in contact with their velocity Jacobian.

use nalgebra::{Matrix3, Vector3};

use super::pose::ElementPose;
use super::MinerParams;

/// Loads on one mesh element, in the element's ground frame (longitudinal along the track's heading
/// projected on the ground, lateral to its left, normal along the terrain normal), N.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ElementLoad {
    pub s_m: f64,
    /// Seafloor height minus element bottom height; negative when out of contact, m.
    pub sinkage_m: f64,
    pub normal_n: f64,
    /// Shear (8) along the track, grouser term excluded.
    pub longitudinal_n: f64,
    /// Shear (9) across the track.
    pub lateral_n: f64,
    /// Grouser side shear (10), along the track.
    pub grouser_n: f64,
    /// Side bulldozing (12) across the track.
    pub side_bulldozing_n: f64,
}

/// What one track does, summed over its elements.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TrackLoad {
    /// Whole longitudinal traction: shear plus grouser side shear, N.
    pub thrust_n: f64,
    /// Sum of element normal forces, N.
    pub load_n: f64,
    pub compaction_n: f64,
    pub front_bulldozing_n: f64,
    pub internal_n: f64,
    /// Ground speed of the track's contact centre along the track, m/s.
    pub ground_speed_m_s: f64,
    /// 1 - ground speed / track speed (0 while the track stands).
    pub slip: f64,
}

/// A force breakdown of one evaluation, for outputs, tests and plots.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MinerLoads {
    pub tracks: [TrackLoad; 2],
    /// Elements of the left track then the right, each from rear to front.
    pub elements: Vec<ElementLoad>,
    /// Hydrodynamic drag in the body frame, N.
    pub drag_body_n: Vector3<f64>,
    /// Compaction + bulldozing + internal resistance + longitudinal drag, as a positive number when it
    /// opposes forward travel, N.
    pub resistance_total_n: f64,
    /// Power of the compaction, bulldozing (front and side) and internal resistances on the body's
    /// ground motion, plus that of drag on its motion through the water, W: never positive, since a
    /// resistance only takes energy out of the motion.
    pub resistance_power_w: f64,
    /// Mean sinkage of the elements in contact, m (0 with none).
    pub mean_sinkage_m: f64,
    pub elements_in_contact: usize,
}

/// Direction of travel for contact time: the faster of belt and ground sets it.
pub(super) fn travel_is_forward(track_speed: f64, ground_speed: f64) -> bool {
    if track_speed.abs() >= ground_speed.abs() {
        track_speed >= 0.0
    } else {
        ground_speed >= 0.0
    }
}

/// Loads on one element in contact, in its ground frame, and their Jacobian with respect to the
/// element's ground-frame velocity (longitudinal, lateral, normal).
///
/// Shear uses the resultant slip: the belt's slip displacement j = (x/D)(v_t - v_x, -v_y) with
/// D = max(|v_t|, |v_x|, ε) and x the distance from the patch's leading edge; the hump stress τ(|j|) acts
/// along j. With pure longitudinal slip this is (8) exactly, with pure lateral slip (9); with both, the
/// soil's strength is shared between them rather than counted twice.
pub(super) fn element_loads(
    p: &MinerParams,
    track_speed: f64,
    v_long: f64,
    v_lat: f64,
    v_norm: f64,
    pose: &ElementPose,
    element: &mut ElementLoad,
    k_local: &mut Matrix3<f64>,
) {
    let sed = &p.sediment;
    let area = p.element_area_m2;
    let dx = p.element_length_m;

    // Normal (7) with soil damping; the soil cannot pull.
    let static_normal = pose.static_normal_n;
    let damping = sed.damping_pa_s_per_m * area;
    let normal = static_normal - damping * v_norm;
    if normal <= 0.0 {
        return;
    }
    element.normal_n = normal;
    k_local[(2, 2)] = -damping;

    // Shear displacement from the contact time.
    let forward = travel_is_forward(track_speed, v_long);
    let contact_distance = if forward { p.contact_front_s_m - element.s_m } else { element.s_m - p.contact_rear_s_m };
    let speed_scale = track_speed.abs().max(v_long.abs()).max(sed.shear_speed_floor_m_s);
    let lever = contact_distance / speed_scale;
    let j = nalgebra::Vector2::new((track_speed - v_long) * lever, -v_lat * lever);
    let j_norm = j.norm();
    let strength = sed.shear_strength_pa(normal / area) * area;
    let grouser = sed.grouser_bracket_with_arccot_n(dx, p.grouser_height_m, p.track_width_m, p.grouser_arccot, normal);
    let (curve, curve_slope) = sed.shear_curve(j_norm);
    // curve/|j| and the direction, with their small-|j| limits.
    let (curve_over_j, dir) = if j_norm > 1e-12 {
        (curve / j_norm, j / j_norm)
    } else {
        (sed.shear_curve_initial_slope(), nalgebra::Vector2::new(1.0, 0.0))
    };
    element.longitudinal_n = strength * curve_over_j * j.x;
    element.lateral_n = strength * curve_over_j * j.y;
    element.grouser_n = grouser * curve_over_j * j.x;

    // ∂f/∂j for f = g(|j|) ĵ: g' ĵĵᵀ + (g/|j|)(I - ĵĵᵀ). The falling branch of the hump (g' < 0) is left
    // out of the Jacobian so the implicit matrix stays positive definite; it only sets the step's damping.
    let outer = dir * dir.transpose();
    let identity = nalgebra::Matrix2::identity();
    let radial = curve_slope.max(0.0);
    let d_shear = (outer * radial + (identity - outer) * curve_over_j) * strength;
    // Grouser: f_x = G curve(|j|) j_x/|j|.
    let ex = nalgebra::Vector2::new(1.0, 0.0);
    let d_grouser_row = (dir * (radial * dir.x) + (ex - dir * dir.x) * curve_over_j) * grouser;
    let mut d_force_d_j = d_shear;
    d_force_d_j[(0, 0)] += d_grouser_row.x;
    d_force_d_j[(0, 1)] += d_grouser_row.y;
    // ∂j/∂(v_x, v_y): through the slip velocity, and through D when the ground speed sets it (braking).
    let d_lever_d_vx = if v_long.abs() > track_speed.abs() && v_long.abs() > sed.shear_speed_floor_m_s {
        -contact_distance / (speed_scale * speed_scale) * v_long.signum()
    } else {
        0.0
    };
    let d_j_d_v =
        nalgebra::Matrix2::new(-lever + (track_speed - v_long) * d_lever_d_vx, 0.0, -v_lat * d_lever_d_vx, -lever);
    let d_force_d_v = d_force_d_j * d_j_d_v;
    k_local[(0, 0)] = d_force_d_v[(0, 0)];
    k_local[(0, 1)] = d_force_d_v[(0, 1)];
    k_local[(1, 0)] = d_force_d_v[(1, 0)];
    k_local[(1, 1)] = d_force_d_v[(1, 1)];
    // Soil damping changes the normal force, and with it the friction part of the shear and grouser terms.
    let d_normal_d_vn = -damping;
    k_local[(0, 2)] = (sed.tan_phi + p.grouser_per_normal) * curve_over_j * j.x * d_normal_d_vn;
    k_local[(1, 2)] = sed.tan_phi * curve_over_j * j.y * d_normal_d_vn;

    // Side bulldozing (12) with Δx as the blade, on the side facing a lateral slide.
    let (lat_sign, lat_sign_slope) = sed.smooth_sign(v_lat);
    let blade = pose.blade_n;
    element.side_bulldozing_n = -blade * lat_sign;
    k_local[(1, 1)] += -blade * lat_sign_slope;
}
