//! The seafloor: its geometry and the sediment's terramechanics (the paper's (7)–(12):
//! docs/model.md#normal-force to docs/model.md#motion-resistances, parameters in
//! docs/model.md#sediment-parameters).
//!
//! Functions here are per unit area or per element and know nothing of the vehicle, so tests can check
//! them against the closed forms one by one.

use std::f64::consts::{E, PI};

use nalgebra::Vector3;

use crate::config::{SedimentConfig, WaterConfig};

/// A flat, horizontal seafloor at `z = height_m` (world z up).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Seafloor {
    pub height_m: f64,
}

impl Seafloor {
    pub fn flat_at_depth(depth_m: f64) -> Self {
        Seafloor { height_m: -depth_m }
    }
    pub fn height_at(&self, _x: f64, _y: f64) -> f64 {
        self.height_m
    }
    /// The floor's one normal (it is a plane: the same at every point).
    pub fn normal(&self) -> Vector3<f64> {
        Vector3::z()
    }
}

/// arccot(h/b) of (10)'s grouser side shear, for grouser height `grouser_h_m` on a track `b_m` wide.
pub fn grouser_arccot(grouser_h_m: f64, b_m: f64) -> f64 {
    let ratio = grouser_h_m / b_m;
    (1.0 / ratio).atan()
}

/// The sediment's constants in the form the force laws use them.
#[derive(Debug, Clone, PartialEq)]
pub struct Sediment {
    pub k_c: f64,
    pub k_phi: f64,
    pub n: f64,
    pub cohesion_pa: f64,
    pub tan_phi: f64,
    pub k_omega_m: f64,
    pub k_r: f64,
    /// a = 1/(K_r (1 - 1/e)) - 1 of Wong's hump curve.
    pub hump_a: f64,
    /// Passive earth-pressure coefficients of (12): K_c = (N_c - tan φ) cos²φ, K_γ = (2 N_γ/tan φ + 1) cos²φ.
    pub earth_k_c: f64,
    pub earth_k_gamma: f64,
    /// Buoyant unit weight (ρ_s − ρ_w) g, N/m³.
    pub unit_weight_n_m3: f64,
    pub damping_pa_s_per_m: f64,
    pub shear_speed_floor_m_s: f64,
    pub resistance_speed_scale_m_s: f64,
}

impl Sediment {
    pub fn new(s: &SedimentConfig, water: &WaterConfig) -> Self {
        let phi = s.phi_deg.to_radians();
        let tan_phi = phi.tan();
        let cos2 = phi.cos().powi(2);
        // With φ = 0 validation requires N_γ = 0, and the term's limit is then taken as 0.
        let n_gamma_term = if tan_phi > 0.0 { 2.0 * s.n_gamma / tan_phi } else { 0.0 };
        Sediment {
            k_c: s.k_c,
            k_phi: s.k_phi,
            n: s.n,
            cohesion_pa: s.cohesion_pa,
            tan_phi,
            k_omega_m: s.k_omega_m,
            k_r: s.k_r,
            hump_a: 1.0 / (s.k_r * (1.0 - (-1.0f64).exp())) - 1.0,
            earth_k_c: (s.n_c - tan_phi) * cos2,
            earth_k_gamma: (n_gamma_term + 1.0) * cos2,
            unit_weight_n_m3: (s.density_kg_m3 - water.density_kg_m3) * water.gravity_m_s2,
            damping_pa_s_per_m: s.damping_pa_s_per_m,
            shear_speed_floor_m_s: s.shear_speed_floor_m_s,
            resistance_speed_scale_m_s: s.resistance_speed_scale_m_s,
        }
    }

    /// Bekker's modulus k_c/b + k_φ for a contact of smaller side `b`, N/m^(n+2).
    pub fn bekker_modulus(&self, b_m: f64) -> f64 {
        self.k_c / b_m + self.k_phi
    }

    /// Normal pressure (7) at sinkage `z_m` under a contact of width `b_m`; zero out of contact.
    pub fn pressure_pa(&self, z_m: f64, b_m: f64) -> f64 {
        if z_m > 0.0 {
            self.bekker_modulus(b_m) * z_m.powf(self.n)
        } else {
            0.0
        }
    }

    /// Sinkage at which a uniform pressure `p_pa` is carried by a contact of width `b_m`.
    pub fn sinkage_for_pressure(&self, p_pa: f64, b_m: f64) -> f64 {
        (p_pa / self.bekker_modulus(b_m)).powf(1.0 / self.n)
    }

    /// Peak shear strength c + p tan φ at pressure `p_pa`.
    pub fn shear_strength_pa(&self, p_pa: f64) -> f64 {
        self.cohesion_pa + p_pa * self.tan_phi
    }

    /// Wong's hump curve τ(j)/τ_max of (8),(9) at shear displacement magnitude `j_m` >= 0, and its slope
    /// d/dj. Equal to 1 at j = K_ω and to K_r as j grows large.
    pub fn shear_curve(&self, j_m: f64) -> (f64, f64) {
        let k = self.k_omega_m;
        let decay = (-j_m / k).exp();
        let hump = 1.0 + self.hump_a * E * decay;
        let rise = 1.0 - decay;
        let value = self.k_r * hump * rise;
        let slope = self.k_r * (-(self.hump_a * E / k) * decay * rise + hump * decay / k);
        (value, slope)
    }

    /// Limit of shear_curve(j)/j as j -> 0 (the curve's initial slope).
    pub fn shear_curve_initial_slope(&self) -> f64 {
        self.k_r * (1.0 + self.hump_a * E) / self.k_omega_m
    }

    /// Grouser side-shear bracket of (10) for an element of length `dx_m` carrying `normal_n`:
    /// 2 Δx h c + (2/π) F_n tan φ (h/b) arccot(h/b). Multiply by the shear curve for the force.
    pub fn grouser_bracket_n(&self, dx_m: f64, grouser_h_m: f64, b_m: f64, normal_n: f64) -> f64 {
        self.grouser_bracket_with_arccot_n(dx_m, grouser_h_m, b_m, grouser_arccot(grouser_h_m, b_m), normal_n)
    }

    /// The same with arccot(h/b) from `grouser_arccot`, which a miner computes once: it is constant,
    /// and it was two of the miner step's transcendental calls per element.
    pub fn grouser_bracket_with_arccot_n(
        &self,
        dx_m: f64,
        grouser_h_m: f64,
        b_m: f64,
        arccot: f64,
        normal_n: f64,
    ) -> f64 {
        if grouser_h_m <= 0.0 {
            return 0.0;
        }
        let ratio = grouser_h_m / b_m;
        2.0 * dx_m * grouser_h_m * self.cohesion_pa + (2.0 / PI) * normal_n * self.tan_phi * ratio * arccot
    }

    /// Bulldozing resistance (12) per metre of blade width at sinkage `z_m`: 0.67 c z K_c + 0.5 z² γ K_γ.
    pub fn bulldozing_per_width_n_m(&self, z_m: f64) -> f64 {
        if z_m <= 0.0 {
            return 0.0;
        }
        0.67 * self.cohesion_pa * z_m * self.earth_k_c + 0.5 * z_m * z_m * self.unit_weight_n_m3 * self.earth_k_gamma
    }

    /// Compaction resistance (11) of one track of width `b_m` carrying `load_n` on `road_wheels` wheels
    /// of diameter `wheel_d_m` with track pitch `pitch_m`.
    pub fn compaction_resistance_n(
        &self,
        b_m: f64,
        load_n: f64,
        road_wheels: u32,
        pitch_m: f64,
        wheel_d_m: f64,
    ) -> f64 {
        if load_n <= 0.0 {
            return 0.0;
        }
        self.compaction_resistance_with_lead_n(self.compaction_lead(b_m), b_m, load_n, road_wheels, pitch_m, wheel_d_m)
    }

    /// The load-independent factor b / ((n + 1) k^(1/n)) of (11), for a track of width `b_m`.
    pub fn compaction_lead(&self, b_m: f64) -> f64 {
        let n = self.n;
        b_m / ((n + 1.0) * self.bekker_modulus(b_m).powf(1.0 / n))
    }

    /// (11) with `lead` from `compaction_lead` (constant for a track: a miner computes it once).
    pub fn compaction_resistance_with_lead_n(
        &self,
        lead: f64,
        b_m: f64,
        load_n: f64,
        road_wheels: u32,
        pitch_m: f64,
        wheel_d_m: f64,
    ) -> f64 {
        if load_n <= 0.0 {
            return 0.0;
        }
        let n = self.n;
        let pressure_term = 1.26 * load_n / (2.0 * road_wheels as f64 * b_m * (pitch_m * wheel_d_m).sqrt());
        lead * pressure_term.powf((n + 1.0) / n)
    }

    /// sign(v) smoothed as v/sqrt(v² + s²), and its derivative; resistances use it so a body at rest
    /// feels none and the implicit step sees a finite slope.
    pub fn smooth_sign(&self, v: f64) -> (f64, f64) {
        let s = self.resistance_speed_scale_m_s;
        let root = (v * v + s * s).sqrt();
        (v / root, s * s / (root * root * root))
    }
}

#[cfg(test)]
mod tests {
    // The hump curve's values, the earth-pressure coefficients, bulldozing and compaction against hand
    // values are rows of `validation::resistance_terms` (its test asserts them).
    use super::*;

    fn paper_sediment() -> Sediment {
        let cfg = crate::test_support::paper_config();
        Sediment::new(&cfg.sediment, &cfg.water)
    }

    #[test]
    fn hump_curve_slope_matches_finite_difference() {
        let s = paper_sediment();
        for j in [1e-4, 0.01, 0.035, 0.05, 0.2] {
            let h = 1e-7;
            let fd = (s.shear_curve(j + h).0 - s.shear_curve(j - h).0) / (2.0 * h);
            let (_, slope) = s.shear_curve(j);
            assert!((fd - slope).abs() < 1e-5 * (1.0 + slope.abs()), "j {j}: fd {fd} vs {slope}");
        }
        let small = 1e-9;
        assert!((s.shear_curve(small).0 / small / s.shear_curve_initial_slope() - 1.0).abs() < 1e-6);
    }

    #[test]
    fn pressure_and_sinkage_invert() {
        let s = paper_sediment();
        let z = s.sinkage_for_pressure(5000.0, 1.7);
        assert!((s.pressure_pa(z, 1.7) / 5000.0 - 1.0).abs() < 1e-12);
        assert_eq!(s.pressure_pa(-0.01, 1.7), 0.0);
    }
}
