//! Rotations from rotation vectors.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// Below this |φ|² (rad², φ = 0.05 rad) [`quaternion_from_rotation_vector`] uses its series: a body's turn
/// over one time step (ω dt) is nearly always this small.
const SERIES_BELOW_RAD2: f64 = 0.05 * 0.05;

/// The unit quaternion exp(φ/2) of the rotation vector `phi_rad` (axis times angle), as
/// `UnitQuaternion::from_scaled_axis` makes it. Below 0.05 rad it comes from the series of cos(θ/2) and
/// sin(θ/2)/θ in θ² = |φ|², to five terms each (the next are below 3e-23 of them), so it needs no square
/// root, division or sine: every pipe body and the miner turn once a step, and the square root, the
/// axis's three divisions and the `sincos` were about 4 % of a coupled step.
pub fn quaternion_from_rotation_vector(phi_rad: &Vector3<f64>) -> UnitQuaternion<f64> {
    let t2 = phi_rad.norm_squared();
    if t2 >= SERIES_BELOW_RAD2 {
        return UnitQuaternion::from_scaled_axis(*phi_rad);
    }
    let h2 = 0.25 * t2;
    let cos_half = 1.0 - h2 * (0.5 - h2 * (1.0 / 24.0 - h2 * (1.0 / 720.0 - h2 * (1.0 / 40320.0))));
    let sin_half_over_angle = 0.5 * (1.0 - h2 * (1.0 / 6.0 - h2 * (1.0 / 120.0 - h2 * (1.0 / 5040.0 - h2 * (1.0 / 362880.0)))));
    let v = phi_rad * sin_half_over_angle;
    UnitQuaternion::new_unchecked(Quaternion::new(cos_half, v.x, v.y, v.z))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against nalgebra's closed form (the half angle's sine and cosine), on both sides of the switch and
    /// down to rest; 2e-16 is one ulp of the quaternion's unit components.
    #[test]
    fn series_matches_the_closed_form() {
        let directions = [Vector3::new(1.0, 0.0, 0.0), Vector3::new(0.3, -0.8, 0.52), Vector3::new(-0.1, 0.2, -0.97)];
        for d in directions {
            let d = d.normalize();
            for angle in [0.0, 1e-12, 1e-8, 1e-5, 1e-3, 0.01, 0.03, 0.0499, 0.05, 0.0501, 0.3, 2.0] {
                let phi = d * angle;
                let (ours, theirs) = (quaternion_from_rotation_vector(&phi), UnitQuaternion::from_scaled_axis(phi));
                let error = (ours.coords - theirs.coords).amax();
                assert!(error <= 2.3e-16, "angle {angle}: {ours:?} against {theirs:?} ({error:e})");
                assert!((ours.coords.norm() - 1.0).abs() <= 4.5e-16, "angle {angle}: not unit");
            }
        }
    }
}
