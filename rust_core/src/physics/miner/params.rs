//! The miner's constants, derived once from the system config: masses and inertia, the tracks' geometry
//! and mesh, drag, the drive's limits and the soil laws' constants for this geometry.

use nalgebra::{Vector3, Vector6};

use crate::config::SystemConfig;
use crate::physics::{grouser_arccot, Sediment};

/// Constants of the miner derived once from the configuration.
#[derive(Debug, Clone)]
pub struct MinerParams {
    pub mass_air_kg: f64,
    /// Mass in air plus added mass: the translational inertia.
    pub inertial_mass_kg: f64,
    /// Weight in water (mass in water times g), N.
    pub submerged_weight_n: f64,
    /// Principal moments of inertia about body x, y, z at the mass centre, kg m².
    pub inertia_kg_m2: Vector3<f64>,
    pub track_width_m: f64,
    pub contact_length_m: f64,
    pub grouser_height_m: f64,
    pub elements_per_track: usize,
    pub element_length_m: f64,
    pub element_area_m2: f64,
    /// Element centres along body x, from rear to front, m.
    pub element_s_m: Vec<f64>,
    pub contact_rear_s_m: f64,
    pub contact_front_s_m: f64,
    /// Track centre-lines along body y (left, right), m.
    pub track_y_m: [f64; 2],
    /// Track bottom along body z, m (negative: below the mass centre).
    pub track_bottom_z_m: f64,
    pub road_wheels_per_track: u32,
    pub track_pitch_m: f64,
    pub road_wheel_diameter_m: f64,
    pub internal_resistance_coefficient: f64,
    /// ½ C_d ρ_w A for the body x, y, z axes, kg/m.
    pub drag_factor_kg_m: Vector3<f64>,
    pub drive_time_constant_s: f64,
    pub drive_max_speed_m_s: f64,
    pub drive_max_acceleration_m_s2: f64,
    pub sediment: Sediment,
    /// Constants of the soil laws for this track geometry, computed once here rather than per element and
    /// assembly (each is a transcendental call).
    pub grouser_arccot: f64,
    /// ∂(grouser bracket)/∂F_n of (10): (2/π) tan φ (h/b) arccot(h/b).
    pub grouser_per_normal: f64,
    pub compaction_lead: f64,
}

impl MinerParams {
    /// The point `s_m` along track `track`'s line (the bottom of its centre line), body frame, m: where
    /// its elements, contact centre and levers sit.
    pub fn track_point_m(&self, track: usize, s_m: f64) -> Vector3<f64> {
        Vector3::new(s_m, self.track_y_m[track], self.track_bottom_z_m)
    }

    /// The contact's centre along a track, where its resistances act, m.
    pub fn contact_centre_s_m(&self) -> f64 {
        0.5 * (self.contact_rear_s_m + self.contact_front_s_m)
    }

    pub fn new(config: &SystemConfig) -> Self {
        let m = &config.miner;
        let w = &config.water;
        let displaced_volume_m3 = (m.mass_air_kg - m.mass_water_kg) / w.density_kg_m3;
        let added_mass_kg = m.added_mass_coefficient * w.density_kg_m3 * displaced_volume_m3;
        let inertial_mass_kg = m.mass_air_kg + added_mass_kg;
        let (l, b, h) = (m.length_m, m.width_m, m.height_m);
        let box_inertia = Vector3::new(b * b + h * h, l * l + h * h, l * l + b * b) * (inertial_mass_kg / 12.0);
        let n = m.elements_per_track as usize;
        let dx = m.contact_length_m / n as f64;
        let rear = -m.cg_from_contact_rear_m;
        let element_s_m = (0..n).map(|i| rear + (i as f64 + 0.5) * dx).collect();
        // cg_from_side is measured from the right side, so the mass centre sits this far left of the middle.
        let cg_left_of_middle = m.cg_from_side_m - 0.5 * m.width_m;
        let half = 0.5 * m.track_spacing_m;
        let drag_area = Vector3::new(b * h, l * h, l * b);
        let sediment = Sediment::new(&config.sediment, w);
        let grouser_arccot = grouser_arccot(m.grouser_height_m, m.track_width_m);
        let grouser_per_normal =
            sediment.grouser_bracket_with_arccot_n(0.0, m.grouser_height_m, m.track_width_m, grouser_arccot, 1.0);
        let compaction_lead = sediment.compaction_lead(m.track_width_m);
        MinerParams {
            mass_air_kg: m.mass_air_kg,
            inertial_mass_kg,
            submerged_weight_n: m.mass_water_kg * w.gravity_m_s2,
            inertia_kg_m2: box_inertia,
            track_width_m: m.track_width_m,
            contact_length_m: m.contact_length_m,
            grouser_height_m: m.grouser_height_m,
            elements_per_track: n,
            element_length_m: dx,
            element_area_m2: dx * m.track_width_m,
            element_s_m,
            contact_rear_s_m: rear,
            contact_front_s_m: rear + m.contact_length_m,
            track_y_m: [half - cg_left_of_middle, -half - cg_left_of_middle],
            track_bottom_z_m: -m.cg_above_track_bottom_m,
            road_wheels_per_track: m.road_wheels_per_track,
            track_pitch_m: m.track_pitch_m,
            road_wheel_diameter_m: m.road_wheel_diameter_m,
            internal_resistance_coefficient: m.internal_resistance_coefficient,
            drag_factor_kg_m: drag_area * (0.5 * m.drag_coefficient * w.density_kg_m3),
            drive_time_constant_s: m.drive.time_constant_s,
            drive_max_speed_m_s: m.drive.max_speed_m_s,
            drive_max_acceleration_m_s2: m.drive.max_acceleration_m_s2,
            sediment,
            grouser_arccot,
            grouser_per_normal,
            compaction_lead,
        }
    }

    /// Diagonal of the generalized mass for u = [v_world; ω_body].
    pub fn generalized_mass(&self) -> Vector6<f64> {
        let (m, i) = (self.inertial_mass_kg, self.inertia_kg_m2);
        Vector6::new(m, m, m, i.x, i.y, i.z)
    }

    /// Closed-form sinkage of a level miner on flat ground with uniform pressure:
    /// z₀ = (W / (2 D L₁ (k_c/D + k_φ)))^(1/n).
    pub fn static_sinkage_m(&self) -> f64 {
        let pressure = self.submerged_weight_n / (2.0 * self.track_width_m * self.contact_length_m);
        self.sediment.sinkage_for_pressure(pressure, self.track_width_m)
    }
}
