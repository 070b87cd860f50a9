//! Angles.

use std::f64::consts::{PI, TAU};

/// `a` wrapped into [-π, π). The one wrap of the crate: the episode's heading errors and the scenario's
/// unwrapped yaw both use it, so the two cannot drift apart.
pub fn wrap_angle_rad(a: f64) -> f64 {
    (a + PI).rem_euclid(TAU) - PI
}

/// `angle_rad` (any branch) unwrapped onto the branch nearest `previous_rad`: how a yaw read from a
/// quaternion keeps counting turns.
pub fn unwrap_rad(previous_rad: f64, angle_rad: f64) -> f64 {
    previous_rad + wrap_angle_rad(angle_rad - previous_rad)
}

/// The angle of `v` from the downward vertical, degrees (0 for a pipe hanging straight down).
pub fn tilt_from_vertical_deg(v: nalgebra::Vector3<f64>) -> f64 {
    v.x.hypot(v.y).atan2(-v.z).to_degrees()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wraps_into_the_half_open_interval() {
        for (a, want) in [
            (0.0, 0.0),
            (PI, -PI),
            (-PI, -PI),
            (3.0 * PI / 2.0, -PI / 2.0),
            (-5.0 * PI / 2.0, -PI / 2.0),
            (10.0 * TAU + 0.5, 0.5),
        ] {
            assert!((wrap_angle_rad(a) - want).abs() < 1e-12, "wrap({a}) = {} != {want}", wrap_angle_rad(a));
        }
    }
}
