//! Rotations and rotation vectors: exp and log of the rotation group, as the time steps and the
//! connectors' springs use them.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// Below this |φ|² (rad², φ = 0.05 rad) [`quaternion_from_rotation_vector`] uses its series: a body's turn
/// over one time step (ω dt) is nearly always this small.
const SERIES_BELOW_RAD2: f64 = 0.05 * 0.05;

/// The unit quaternion exp(φ/2) of the rotation vector `phi_rad` (axis times angle), as
/// `UnitQuaternion::from_scaled_axis` makes it. Below 0.05 rad it comes from the series of cos(θ/2) and
/// sin(θ/2)/θ in θ² = |φ|², to five terms each (the next are below 3e-23 of them), so it needs no square
/// root, division or sine: every pipe body and the miner turn once a step, which made `sincos` a
/// visible share of a coupled step's time (docs/performance.md#rotations).
pub fn quaternion_from_rotation_vector(phi_rad: &Vector3<f64>) -> UnitQuaternion<f64> {
    let t2 = phi_rad.norm_squared();
    if t2 >= SERIES_BELOW_RAD2 {
        return UnitQuaternion::from_scaled_axis(*phi_rad);
    }
    let h2 = 0.25 * t2;
    let cos_half = 1.0 - h2 * (0.5 - h2 * (1.0 / 24.0 - h2 * (1.0 / 720.0 - h2 * (1.0 / 40320.0))));
    let sin_half_over_angle =
        0.5 * (1.0 - h2 * (1.0 / 6.0 - h2 * (1.0 / 120.0 - h2 * (1.0 / 5040.0 - h2 * (1.0 / 362880.0)))));
    let v = phi_rad * sin_half_over_angle;
    UnitQuaternion::new_unchecked(Quaternion::new(cos_half, v.x, v.y, v.z))
}

/// `q` turned by the rotation vector `phi_rad` in its own frame, q exp(φ/2), renormalised: a body's
/// orientation after a step with body-frame angular velocity ω is `turned_by(q, ω dt)`, for the pipe's
/// bodies and the miner alike.
// Always inlined: it runs once per body and step, and LLVM declines a plain `#[inline]`, so as a call it
// costs measurably more (docs/performance.md#rotations).
#[inline(always)]
pub fn turned_by(q: &UnitQuaternion<f64>, phi_rad: &Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::new_normalize(q.into_inner() * quaternion_from_rotation_vector(phi_rad).into_inner())
}

/// Rotation vector of `q`, precise for small angles (nalgebra's goes through acos of the scalar part,
/// which leaves ~3e-8 rad of noise near identity: the size of the finite-difference perturbations).
pub fn rotation_vector(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let (w, v) = if q.w < 0.0 { (-q.w, -q.imag()) } else { (q.w, q.imag()) };
    let s2 = v.norm_squared();
    // Connector angles are mostly tiny: atan(x)/x = 1 − x²/3 + x⁴/5 is exact to 1e-17 for x = |v|/w
    // < 1e-3, and needs only x², so no square root; one division (with the series' constants as
    // products) where there were four, since this runs for every connector and end joint at every load
    // evaluation.
    let inverse_w = 1.0 / w;
    let x2 = s2 * inverse_w * inverse_w;
    if x2 < 1e-6 {
        return v * (2.0 * inverse_w * (1.0 - x2 * (1.0 / 3.0) + x2 * x2 * (1.0 / 5.0)));
    }
    // Up to x = 0.032 (a relative rotation of 3.6°; in mode I about half the connectors at every load
    // evaluation are past the branch above), the series to x¹⁰, whose next term is below 1e-19 of it,
    // instead of `atan2`. It would serve the branch above too, but the short series is the common case
    // and cheaper there (docs/performance.md#rotations).
    if x2 < 1e-3 {
        let series =
            1.0 - x2 * (1.0 / 3.0 - x2 * (1.0 / 5.0 - x2 * (1.0 / 7.0 - x2 * (1.0 / 9.0 - x2 * (1.0 / 11.0)))));
        return v * (2.0 * inverse_w * series);
    }
    let s = s2.sqrt();
    v * (2.0 * s.atan2(w) / s)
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

    /// `rotation_vector` against the closed form 2 atan2(|v|, w) v/|v| on both sides of its two series'
    /// switches (relative rotations of 2 mrad and 3.6°) and at large angles; 1e-15 relative is about four
    /// ulps, the closed form's own rounding (`atan2`, a norm and a division) included.
    #[test]
    fn rotation_vector_matches_the_closed_form() {
        for d in [Vector3::new(1.0, 0.0, 0.0), Vector3::new(0.3, -0.8, 0.52), Vector3::new(-0.1, 0.2, -0.97)] {
            let d = d.normalize();
            for angle in [1e-9, 1e-4, 1.99e-3, 2.0e-3, 2.01e-3, 0.01, 0.03, 0.0632, 0.0633, 0.0634, 0.2, 1.5, 3.0] {
                let q = UnitQuaternion::from_scaled_axis(d * angle);
                let (w, v): (f64, Vector3<f64>) = (q.w, q.imag());
                let closed = v * (2.0 * v.norm().atan2(w) / v.norm());
                let ours = rotation_vector(&q);
                assert!((ours - closed).norm() <= 1e-15 * angle, "angle {angle}: {ours:?} against {closed:?}");
                assert!((ours - d * angle).norm() <= 1e-15 * angle.max(1.0), "angle {angle}: {ours:?}");
            }
        }
    }
}
