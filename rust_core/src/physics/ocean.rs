//! The water column: density, gravity, depth and the current profile.

use nalgebra::Vector3;

/// A point of the current profile: speed and the direction it flows towards at a depth.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CurrentPoint {
    /// Depth below the surface, m (positive down).
    pub depth_m: f64,
    pub speed_m_s: f64,
    /// Direction the water flows towards, degrees counter-clockwise from world +x (east).
    pub direction_deg: f64,
}

/// Current as a function of depth: piecewise linear in the velocity vector between profile points,
/// constant above the first and below the last.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CurrentProfile {
    /// (depth, horizontal velocity vector), sorted by depth.
    points: Vec<(f64, Vector3<f64>)>,
}

impl CurrentProfile {
    pub fn still() -> Self {
        CurrentProfile { points: Vec::new() }
    }

    /// `points` must be sorted by strictly increasing depth (the scenario checker ensures it).
    pub fn new(points: &[CurrentPoint]) -> Self {
        let points = points
            .iter()
            .map(|p| {
                let a = p.direction_deg.to_radians();
                (p.depth_m, Vector3::new(p.speed_m_s * a.cos(), p.speed_m_s * a.sin(), 0.0))
            })
            .collect();
        CurrentProfile { points }
    }

    /// A current linear in its velocity vector from `surface_speed_m_s` towards `direction_deg` at the
    /// surface to `bottom_speed_m_s` at `depth_m`, its direction turned by `turn_with_depth_deg` there (so a
    /// turning current is slower at mid-depth than the straight line between its speeds).
    pub fn linear_in_depth(
        surface_speed_m_s: f64,
        bottom_speed_m_s: f64,
        direction_deg: f64,
        turn_with_depth_deg: f64,
        depth_m: f64,
    ) -> Self {
        Self::new(&[
            CurrentPoint { depth_m: 0.0, speed_m_s: surface_speed_m_s, direction_deg },
            CurrentPoint { depth_m, speed_m_s: bottom_speed_m_s, direction_deg: direction_deg + turn_with_depth_deg },
        ])
    }

    /// The same profile with every velocity turned by `angle_rad` about the vertical (counter-clockwise
    /// seen from above).
    pub fn turned(&self, angle_rad: f64) -> Self {
        let (sin, cos) = angle_rad.sin_cos();
        let points = self
            .points
            .iter()
            .map(|(d, v)| (*d, Vector3::new(cos * v.x - sin * v.y, sin * v.x + cos * v.y, v.z)))
            .collect();
        CurrentProfile { points }
    }

    /// The same profile with every velocity times `factor`.
    pub fn scaled(&self, factor: f64) -> Self {
        CurrentProfile { points: self.points.iter().map(|(d, v)| (*d, v * factor)).collect() }
    }

    /// The profile with the velocity components across the vertical plane of world x dropped.
    pub fn projected_xz(&self) -> Self {
        let points = self.points.iter().map(|(d, v)| (*d, Vector3::new(v.x, 0.0, v.z))).collect();
        CurrentProfile { points }
    }

    /// Whether any velocity crosses the vertical plane of world x by more than a rounding error (1e-12
    /// of its speed; a profile turned into that plane keeps ~1e-17 m/s across it).
    pub fn crosses_xz(&self) -> bool {
        self.points.iter().any(|(_, v)| v.y.abs() > 1e-12 * v.norm())
    }

    /// Every depth and velocity the same to the bit (-0.0 is not 0.0): whether a solve from `other` is a
    /// solve from `self`.
    pub fn same_bits(&self, other: &Self) -> bool {
        let bits = |(d, v): &(f64, Vector3<f64>)| [d.to_bits(), v.x.to_bits(), v.y.to_bits(), v.z.to_bits()];
        self.points.len() == other.points.len()
            && self.points.iter().zip(&other.points).all(|(a, b)| bits(a) == bits(b))
    }

    pub fn is_still(&self) -> bool {
        self.points.iter().all(|(_, v)| *v == Vector3::zeros())
    }

    /// The current's change with height, ∂c/∂z at `z_m`, 1/s: the slope of the segment `z_m` lies in
    /// (zero above the first point and below the last), for the pipeline's closed-form Jacobian.
    pub fn gradient_at(&self, z_m: f64) -> Vector3<f64> {
        let depth = -z_m;
        for w in self.points.windows(2) {
            let ((d0, v0), (d1, v1)) = (w[0], w[1]);
            if depth > d0 && depth <= d1 {
                return -(v1 - v0) / (d1 - d0);
            }
        }
        Vector3::zeros()
    }

    /// Current velocity at world height `z_m` (z up, surface at 0).
    pub fn at(&self, z_m: f64) -> Vector3<f64> {
        let depth = -z_m;
        match self.points.as_slice() {
            [] => Vector3::zeros(),
            [only] => only.1,
            pts => {
                if depth <= pts[0].0 {
                    return pts[0].1;
                }
                for w in pts.windows(2) {
                    let ((d0, v0), (d1, v1)) = (w[0], w[1]);
                    if depth <= d1 {
                        let f = (depth - d0) / (d1 - d0);
                        return v0 + (v1 - v0) * f;
                    }
                }
                pts[pts.len() - 1].1
            }
        }
    }
}

/// Water properties every submerged body needs.
#[derive(Debug, Clone, PartialEq)]
pub struct Ocean {
    pub density_kg_m3: f64,
    pub gravity_m_s2: f64,
    pub depth_m: f64,
    pub current: CurrentProfile,
}

impl Ocean {
    pub fn seafloor_z(&self) -> f64 {
        -self.depth_m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profile_interpolates_linearly_and_holds_beyond_its_ends() {
        let p = CurrentProfile::new(&[
            CurrentPoint { depth_m: 0.0, speed_m_s: 0.4, direction_deg: 0.0 },
            CurrentPoint { depth_m: 100.0, speed_m_s: 0.2, direction_deg: 90.0 },
        ]);
        assert!((p.at(10.0) - Vector3::new(0.4, 0.0, 0.0)).norm() < 1e-12);
        let mid = p.at(-50.0);
        assert!((mid - Vector3::new(0.2, 0.1, 0.0)).norm() < 1e-12, "{mid:?}");
        assert!((p.at(-500.0) - Vector3::new(0.0, 0.2, 0.0)).norm() < 1e-12);
        assert_eq!(CurrentProfile::still().at(-10.0), Vector3::zeros());
    }
}
