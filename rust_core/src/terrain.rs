//! The seafloor: its geometry and the sediment's terramechanics (MODEL.md §1, the paper's (7)–(12)).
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
    pub fn normal_at(&self, _x: f64, _y: f64) -> Vector3<f64> {
        Vector3::z()
    }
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
        if grouser_h_m <= 0.0 {
            return 0.0;
        }
        let ratio = grouser_h_m / b_m;
        let arccot = (1.0 / ratio).atan();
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
    pub fn compaction_resistance_n(&self, b_m: f64, load_n: f64, road_wheels: u32, pitch_m: f64, wheel_d_m: f64) -> f64 {
        if load_n <= 0.0 {
            return 0.0;
        }
        let n = self.n;
        let lead = b_m / ((n + 1.0) * self.bekker_modulus(b_m).powf(1.0 / n));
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
    use super::*;

    fn paper_sediment() -> Sediment {
        let cfg = crate::test_support::paper_config();
        Sediment::new(&cfg.sediment, &cfg.water)
    }

    #[test]
    fn hump_curve_reaches_peak_strength_at_k_omega_and_settles_at_k_r() {
        let s = paper_sediment();
        let (at_k, _) = s.shear_curve(s.k_omega_m);
        assert!((at_k - 1.0).abs() < 1e-12, "tau(K_omega)/tau_max = {at_k}");
        // As written, (8) is not stationary at K_omega: its maximum, 1.0303 at j = 0.02714 m for K_r = 0.28,
        // comes a little earlier (worked by a fine scan outside this code).
        let scan_max = (1..20_000).map(|i| s.shear_curve(i as f64 * 1e-5).0).fold(0.0, f64::max);
        assert!((scan_max - 1.030_323).abs() < 1e-5, "{scan_max}");
        let (far, _) = s.shear_curve(100.0 * s.k_omega_m);
        assert!((far - s.k_r).abs() < 1e-12);
        assert_eq!(s.shear_curve(0.0).0, 0.0);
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
    fn earth_pressure_coefficients_by_hand() {
        // φ = 5°, N_c = 7.32, N_γ = 0.51: hand values from MODEL.md's formulas.
        let s = paper_sediment();
        let phi = 5.0f64.to_radians();
        let cos2 = phi.cos() * phi.cos();
        assert!((s.earth_k_c - (7.32 - phi.tan()) * cos2).abs() < 1e-12);
        assert!((s.earth_k_c - 7.177_572).abs() < 1e-5);
        assert!((s.earth_k_gamma - 12.562_497).abs() < 1e-5);
        assert!((s.unit_weight_n_m3 - 175.0 * 9.81).abs() < 1e-9);
    }

    #[test]
    fn bulldozing_and_compaction_by_hand() {
        let s = paper_sediment();
        // (12) at z = 1 cm on a 1.7 m blade: 1.7 (0.67·4000·0.01·7.177572 + 0.5·1e-4·1716.75·12.562497)
        // = 1.7 (192.3589 + 1.07831) = 328.843 N, worked on paper.
        let got = 1.7 * s.bulldozing_per_width_n_m(0.01);
        assert!((got / 328.843 - 1.0).abs() < 1e-5, "{got}");
        // (11) for a 57.4 kN track: b/((n+1)(k_c/b+k_phi)^(1/n)) (1.26 W/(2 n_w b sqrt(p d)))^((n+1)/n),
        // evaluated step by step on paper: modulus 77941.18, ^(1/0.56) = 5.4405e8; pressure term 7928.0.
        let w = 57_388.5;
        let lead = 1.7 / (1.56 * 77_941.176_f64.powf(1.0 / 0.56));
        let term = 1.26 * w / (2.0 * 8.0 * 1.7 * (0.25f64 * 0.45).sqrt());
        let by_hand = lead * term.powf(1.56 / 0.56);
        let got = s.compaction_resistance_n(1.7, w, 8, 0.25, 0.45);
        assert!((got / by_hand - 1.0).abs() < 1e-6, "{got} vs {by_hand}");
        // The same worked in a separate calculator session: 145.769 N.
        assert!((got / 145.769 - 1.0).abs() < 1e-5, "{got}");
    }

    #[test]
    fn pressure_and_sinkage_invert() {
        let s = paper_sediment();
        let z = s.sinkage_for_pressure(5000.0, 1.7);
        assert!((s.pressure_pa(z, 1.7) / 5000.0 - 1.0).abs() < 1e-12);
        assert_eq!(s.pressure_pa(-0.01, 1.7), 0.0);
    }
}
