//! ∂F/∂u, the generalized force's Jacobian with respect to the generalized velocity, from the stiffnesses
//! (∂f/∂v_point) the assembly leaves per point: summed per track in s, then moved to u by each point's lever.

use std::ops::AddAssign;

use nalgebra::{Matrix3, Matrix6};

use super::pose::PoseTerms;
use super::{LEFT, RIGHT};

/// ∂f/∂v_point of one point load, in the frame it was computed in (the track elements' are summed in
/// [`TrackStiffness`]).
#[derive(Clone, Copy)]
pub(super) enum PointStiffness {
    /// In the body frame: R k Rᵀ in the world.
    Body(Matrix3<f64>),
    World(Matrix3<f64>),
}

/// A track's elements' ground-frame stiffnesses k (∂f/∂v_point), summed plain and weighted by each
/// element's distance s along the track and its square: with the lever L(s) = A + s B
/// ([`PoseTerms::track_levers`]), Σ Lᵀ k L = Aᵀ(K₀A + K₁B) + Bᵀ(K₁A + K₂B) and likewise for the other
/// blocks, so an element costs three 3×3 sums instead of two frame changes and three lever products.
///
/// Units: `k` N·s/m, `s_k` N·s, `s2_k` N·s·m.
#[derive(Clone, Copy)]
pub(super) struct TrackStiffness {
    k: Matrix3<f64>,
    s_k: Matrix3<f64>,
    s2_k: Matrix3<f64>,
}

impl TrackStiffness {
    pub(super) fn zeros() -> Self {
        TrackStiffness { k: Matrix3::zeros(), s_k: Matrix3::zeros(), s2_k: Matrix3::zeros() }
    }

    pub(super) fn add(&mut self, s_m: f64, k_local: &Matrix3<f64>) {
        let s_k = k_local * s_m;
        self.k += k_local;
        self.s_k += s_k;
        self.s2_k += s_k * s_m;
    }

    /// The track's elements' share of ∂F/∂u.
    fn jacobian(&self, pose: &PoseTerms, track: usize) -> Matrix6<f64> {
        let world = |k: &Matrix3<f64>| pose.basis * k * pose.basis_t;
        let (k0, k1, k2) = (world(&self.k), world(&self.s_k), world(&self.s2_k));
        let (a, b) = (&pose.track_levers[track], &pose.lever_per_s_m);
        let top_right = k0 * a + k1 * b;
        let bottom_left = a.transpose() * k0 + b.transpose() * k1;
        let bottom_right = a.transpose() * top_right + b.transpose() * (k1 * a + k2 * b);
        let mut jacobian = Matrix6::zeros();
        jacobian.fixed_view_mut::<3, 3>(0, 0).copy_from(&k0);
        jacobian.fixed_view_mut::<3, 3>(0, 3).copy_from(&top_right);
        jacobian.fixed_view_mut::<3, 3>(3, 0).copy_from(&bottom_left);
        jacobian.fixed_view_mut::<3, 3>(3, 3).copy_from(&bottom_right);
        jacobian
    }
}

/// The loads' stiffnesses, in the order the 6×6 sums them: each track's elements and then its contact
/// centre (its resistances), the two tracks added, then the body's own points (drag, the external load).
pub(super) struct StiffnessTerms {
    pub(super) tracks: [TrackStiffness; 2],
    pub(super) mid: [PointStiffness; 2],
    pub(super) centre: PointStiffness,
    /// Only where there is an external load.
    pub(super) external: Option<PointStiffness>,
}

impl StiffnessTerms {
    /// ∂F/∂u: each track summed on its own and the two added, then the body's points (as the force).
    pub(super) fn jacobian(&self, pose: &PoseTerms) -> Matrix6<f64> {
        let world = |k: &PointStiffness| match k {
            PointStiffness::Body(k) => pose.rotation * k * pose.rotation.transpose(),
            PointStiffness::World(k) => *k,
        };
        let per_track = [LEFT, RIGHT].map(|track| {
            let mut sum = self.tracks[track].jacobian(pose, track);
            add_point_stiffness(&mut sum, &pose.mid_levers[track], &world(&self.mid[track]));
            sum
        });
        let mut total = per_track[LEFT] + per_track[RIGHT];
        add_point_stiffness(&mut total, &pose.centre_lever, &world(&self.centre));
        if let (Some(k), Some(lever)) = (&self.external, &pose.external_lever) {
            add_point_stiffness(&mut total, lever, &world(k));
        }
        total
    }
}

/// Adds the velocity Jacobian `k_world` (∂f/∂v_point) of a force at the body point of `b_rot`
/// ([`point_lever`]) to ∂F/∂u.
fn add_point_stiffness(jacobian: &mut Matrix6<f64>, b_rot: &Matrix3<f64>, k_world: &Matrix3<f64>) {
    let k_v = k_world;
    let k_w = k_world * b_rot;
    let top_left = k_v;
    let top_right = k_w;
    let bottom_left = b_rot.transpose() * k_v;
    let bottom_right = b_rot.transpose() * k_w;
    jacobian.fixed_view_mut::<3, 3>(0, 0).add_assign(top_left);
    jacobian.fixed_view_mut::<3, 3>(0, 3).add_assign(&top_right);
    jacobian.fixed_view_mut::<3, 3>(3, 0).add_assign(&bottom_left);
    jacobian.fixed_view_mut::<3, 3>(3, 3).add_assign(&bottom_right);
}
