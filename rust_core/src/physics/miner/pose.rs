//! What every assembly of one implicit step shares, made once per step at its start pose: the rotation,
//! the ground frame, the points' levers and each element's sinkage and static loads.

use nalgebra::{Matrix3, Vector3};

use super::{Miner, LEFT, RIGHT};
use crate::physics::Seafloor;

/// What an assembly needs of the pose alone, made once per step: only the velocities are solved for, so
/// every assembly of one implicit step (each start, Newton iterate and line-search trial) is at its start pose.
pub(super) struct PoseTerms {
    pub(super) rotation: Matrix3<f64>,
    pub(super) frame: [Vector3<f64>; 3],
    pub(super) basis: Matrix3<f64>,
    pub(super) basis_t: Matrix3<f64>,
    /// Rᵀ `basis`: a ground-frame force in the body frame.
    pub(super) body_from_ground: Matrix3<f64>,
    /// Per element, the left track's then the right's, in `element_s_m` order.
    pub(super) elements: Vec<ElementPose>,
    /// A track element's [`point_lever`] is affine in its distance s along the track, `track_levers` +
    /// s `lever_per_s_m`, so a track's stiffness needs only sums over its points (`TrackStiffness`).
    pub(super) track_levers: [Matrix3<f64>; 2],
    pub(super) lever_per_s_m: Matrix3<f64>,
    /// The [`point_lever`]s of each track's contact centre, the mass centre and the external load's point.
    pub(super) mid_levers: [Matrix3<f64>; 2],
    pub(super) centre_lever: Matrix3<f64>,
    pub(super) external_lever: Option<Matrix3<f64>>,
}

#[derive(Debug, Clone, Copy)]
pub(super) struct ElementPose {
    pub(super) sinkage_m: f64,
    /// The static part of the normal force (7), sinkage only: Bekker's pressure times the area, N.
    pub(super) static_normal_n: f64,
    /// Side bulldozing's blade force before its sign (12), N.
    pub(super) blade_n: f64,
}

/// ∂v_point/∂ω of body point `r`: v_point = v + R (ω × r) = [I, -R [r]×] u, and the transpose of
/// [I, -R [r]×] maps the point's force to [f; r × Rᵀ f].
fn point_lever(rotation: &Matrix3<f64>, r: &Vector3<f64>) -> Matrix3<f64> {
    -rotation * r.cross_matrix()
}

/// Ground frame of an element: longitudinal = body forward projected on the terrain plane, lateral to
/// its left, normal.
fn ground_frame(body_forward: &Vector3<f64>, normal: &Vector3<f64>) -> [Vector3<f64>; 3] {
    let along = (body_forward - normal * body_forward.dot(normal)).normalize();
    let left = normal.cross(&along);
    [along, left, *normal]
}

impl Miner {
    /// The pose's share of the assemblies at the current pose, with `elements` the last step's allocation.
    pub(super) fn pose_terms(&self, floor: &Seafloor, mut elements: Vec<ElementPose>) -> PoseTerms {
        let p = &self.params;
        let s = &self.state;
        let rotation = *s.orientation.to_rotation_matrix().matrix();
        let body_forward = rotation.column(0).into_owned();
        // The seafloor is one plane, so every element and track centre shares one ground frame: one
        // normalisation and two 3x3 products a step instead of per element and assembly.
        let frame = ground_frame(&body_forward, &floor.normal());
        let basis = Matrix3::from_columns(&frame);
        let basis_t = basis.transpose();
        elements.clear();
        for track in [LEFT, RIGHT] {
            for &s_m in &p.element_s_m {
                let r = p.track_point_m(track, s_m);
                let world_point = s.position_m + rotation * r;
                let sinkage_m = floor.height_at(world_point.x, world_point.y) - world_point.z;
                let (static_normal_n, blade_n) = if sinkage_m > 0.0 {
                    (
                        p.sediment.pressure_pa(sinkage_m, p.track_width_m) * p.element_area_m2,
                        p.element_length_m * p.sediment.bulldozing_per_width_n_m(sinkage_m),
                    )
                } else {
                    (0.0, 0.0)
                };
                elements.push(ElementPose { sinkage_m, static_normal_n, blade_n });
            }
        }
        let lever = |r: &Vector3<f64>| point_lever(&rotation, r);
        let track_levers = [LEFT, RIGHT].map(|track| lever(&p.track_point_m(track, 0.0)));
        let lever_per_s_m = lever(&Vector3::x());
        let mid_levers = [LEFT, RIGHT].map(|track| lever(&p.track_point_m(track, p.contact_centre_s_m())));
        let centre_lever = lever(&Vector3::zeros());
        let external_lever = self.external.as_ref().map(|ext| lever(&ext.point_body_m));
        let body_from_ground = rotation.transpose() * basis;
        PoseTerms {
            rotation,
            frame,
            basis,
            basis_t,
            body_from_ground,
            elements,
            track_levers,
            lever_per_s_m,
            mid_levers,
            centre_lever,
            external_lever,
        }
    }
}
