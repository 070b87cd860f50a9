//! The generalized force on the miner at one state, from the step's pose terms: the elements' soil loads
//! summed per track, the tracks' resistances, drag, weight and the external load, with the stiffnesses
//! the Jacobian is made from.

use nalgebra::{Matrix3, Vector3, Vector6};

use super::jacobian::{PointStiffness, StiffnessTerms, TrackStiffness};
use super::loads::{element_loads, travel_is_forward, ElementLoad, MinerLoads, TrackLoad};
use super::pose::PoseTerms;
use super::{Miner, LEFT, RIGHT};

/// Generalized force on u = [v_world; ω_body], and what its Jacobian ∂F/∂u is made from: the Jacobian is
/// made only when Newton asks for it, as losing starts and rejected line-search trials never use theirs.
pub(super) struct Assembly {
    pub(super) force: Vector6<f64>,
    pub(super) stiffness: StiffnessTerms,
}

/// Adds a world force acting at body point `r` to the generalized force [f; r × Rᵀ f].
pub(super) fn add_point_force(
    force: &mut Vector6<f64>,
    rotation: &Matrix3<f64>,
    r: &Vector3<f64>,
    f_world: &Vector3<f64>,
) {
    let f_body = rotation.transpose() * f_world;
    let torque = r.cross(&f_body);
    force[0] += f_world.x;
    force[1] += f_world.y;
    force[2] += f_world.z;
    force[3] += torque.x;
    force[4] += torque.y;
    force[5] += torque.z;
}

impl Miner {
    /// Every load at the current state, whose pose `pose` was made at: fills `loads` and returns the
    /// generalized force, with the points' stiffnesses its Jacobian is made from on demand
    /// ([`StiffnessTerms::jacobian`]).
    pub(super) fn assemble(&self, pose: &PoseTerms, loads: &mut MinerLoads) -> Assembly {
        let p = &self.params;
        let sed = &p.sediment;
        let s = &self.state;
        let PoseTerms { rotation, frame, basis, basis_t, body_from_ground, .. } = *pose;
        // Reuse the element buffer across steps; every other field is recomputed from zero.
        let mut elements = std::mem::take(&mut loads.elements);
        elements.clear();
        elements.reserve(2 * p.elements_per_track);
        *loads = MinerLoads { elements, ..Default::default() };

        let mut contact_count = 0usize;
        let mut sinkage_sum = 0.0;
        let mut resistance_power_w = 0.0;
        let mut tracks = [TrackStiffness::zeros(); 2];
        let mut mid = [PointStiffness::World(Matrix3::zeros()); 2];
        // Each track is summed on its own and the two are added last, so swapping the tracks' commands
        // mirrors the motion to round-off.
        let mut per_track = [Vector6::zeros(), Vector6::zeros()];
        for track in [LEFT, RIGHT] {
            let acc = &mut per_track[track];
            let track_speed = s.track_speed_m_s[track];
            let mut track_load = TrackLoad::default();
            let mut lead_sinkage = 0.0;
            let mut forward_travel = true;
            // Contact area whose normal force responds to the sinkage rate (not clamped at zero).
            let mut damped_area = 0.0;
            let element_poses = &pose.elements[track * p.element_s_m.len()..(track + 1) * p.element_s_m.len()];
            // An element's point r = r0 + s e1 lies on the track's line, so its ground-frame velocity is affine
            // in s, and the track's force and torque need only the elements' force sum and first moment in s.
            let r0 = p.track_point_m(track, 0.0);
            let ground_velocity_at_r0_m_s = basis_t * (s.velocity_m_s + rotation * s.angular_velocity_rad_s.cross(&r0));
            let ground_velocity_per_s_m = basis_t * (rotation * s.angular_velocity_rad_s.cross(&Vector3::x()));
            let mut ground_force_n = Vector3::zeros();
            let mut ground_force_moment_n_m = Vector3::zeros();
            for (&s_m, element_pose) in p.element_s_m.iter().zip(element_poses) {
                let sinkage = element_pose.sinkage_m;
                let mut element = ElementLoad { s_m, sinkage_m: sinkage, ..Default::default() };
                if sinkage > 0.0 {
                    contact_count += 1;
                    sinkage_sum += sinkage;
                    let ground_velocity_m_s = ground_velocity_at_r0_m_s + ground_velocity_per_s_m * s_m;
                    let (v_long, v_lat, v_norm) = (ground_velocity_m_s.x, ground_velocity_m_s.y, ground_velocity_m_s.z);
                    let mut k_local = Matrix3::zeros();
                    element_loads(p, track_speed, v_long, v_lat, v_norm, element_pose, &mut element, &mut k_local);
                    resistance_power_w += element.side_bulldozing_n * v_lat;
                    forward_travel = travel_is_forward(track_speed, v_long);
                    let force_local = Vector3::new(
                        element.longitudinal_n + element.grouser_n,
                        element.lateral_n + element.side_bulldozing_n,
                        element.normal_n,
                    );
                    ground_force_n += force_local;
                    ground_force_moment_n_m += force_local * s_m;
                    tracks[track].add(s_m, &k_local);
                    track_load.thrust_n += element.longitudinal_n + element.grouser_n;
                    track_load.load_n += element.normal_n;
                    if element.normal_n > 0.0 {
                        damped_area += p.element_area_m2;
                    }
                }
                loads.elements.push(element);
            }
            // Σ r × Rᵀ basis f over the elements = r0 × (Rᵀ basis Σ f) + e1 × (Rᵀ basis Σ s f).
            let torque = r0.cross(&(body_from_ground * ground_force_n))
                + Vector3::x().cross(&(body_from_ground * ground_force_moment_n_m));
            let elements_force = basis * ground_force_n;
            *acc += Vector6::new(elements_force.x, elements_force.y, elements_force.z, torque.x, torque.y, torque.z);
            // Leading element: the front one when travelling forward.
            let first = loads.elements.len() - p.elements_per_track;
            let lead = if forward_travel { loads.elements.last() } else { loads.elements.get(first) };
            if let Some(e) = lead {
                lead_sinkage = e.sinkage_m.max(0.0);
            }

            // Per-track resistances act along the track at its contact centre.
            let r_mid = p.track_point_m(track, p.contact_centre_s_m());
            let mid_velocity = s.velocity_m_s + rotation * s.angular_velocity_rad_s.cross(&r_mid);
            let ground_speed = mid_velocity.dot(&frame[0]);
            track_load.ground_speed_m_s = ground_speed;
            track_load.slip = if track_speed.abs() > 1e-9 { 1.0 - ground_speed / track_speed } else { 0.0 };
            if track_load.load_n > 0.0 {
                track_load.compaction_n = sed.compaction_resistance_with_lead_n(
                    p.compaction_lead,
                    p.track_width_m,
                    track_load.load_n,
                    p.road_wheels_per_track,
                    p.track_pitch_m,
                    p.road_wheel_diameter_m,
                );
                track_load.front_bulldozing_n = p.track_width_m * sed.bulldozing_per_width_n_m(lead_sinkage);
                track_load.internal_n = p.internal_resistance_coefficient * track_load.load_n;
            }
            // Compaction, bulldozing and internal resistance (in the body's balance, as in the paper's (6)) take
            // the ground speed's sign, not the belt's: a resistance only takes energy out of the ground motion.
            let (ground_sign, ground_sign_slope) = sed.smooth_sign(ground_speed);
            let resisting = track_load.compaction_n + track_load.front_bulldozing_n + track_load.internal_n;
            let along = -resisting * ground_sign;
            resistance_power_w += along * ground_speed;
            let f_world = frame[0] * along;
            // The load, and with it compaction and internal resistance, follows the soil damping, at the contact
            // centre's normal velocity (the elements' mean, exactly so with every element in contact).
            let d_compaction_d_load = if track_load.load_n > 0.0 {
                track_load.compaction_n * (sed.n + 1.0) / (sed.n * track_load.load_n)
            } else {
                0.0
            };
            let d_along_d_load = -(d_compaction_d_load + p.internal_resistance_coefficient) * ground_sign;
            let d_load_d_vn = -sed.damping_pa_s_per_m * damped_area;
            let k_world = frame[0] * frame[0].transpose() * (-resisting * ground_sign_slope)
                + frame[0] * frame[2].transpose() * (d_along_d_load * d_load_d_vn);
            add_point_force(acc, &rotation, &r_mid, &f_world);
            mid[track] = PointStiffness::World(k_world);
            loads.resistance_total_n += resisting * ground_sign;
            loads.tracks[track] = track_load;
        }
        let mut force = per_track[LEFT] + per_track[RIGHT];

        // Drag (13) per body axis on its projected area, at the mass centre; added mass is in the inertia.
        let relative_body = rotation.transpose() * (self.current_m_s - s.velocity_m_s);
        let drag_body = p.drag_factor_kg_m.component_mul(&relative_body.component_mul(&relative_body.abs()));
        let drag_slope_body = Matrix3::from_diagonal(&(-2.0 * p.drag_factor_kg_m.component_mul(&relative_body.abs())));
        let centre = Vector3::zeros();
        add_point_force(&mut force, &rotation, &centre, &(rotation * drag_body));
        let centre = PointStiffness::Body(drag_slope_body);
        loads.drag_body_n = drag_body;
        // Drag's power on the motion through the water (the ground motion in still water).
        resistance_power_w -= drag_body.dot(&relative_body);
        loads.resistance_power_w = resistance_power_w;
        loads.resistance_total_n -= drag_body.x;

        // Weight in water at the mass centre (buoyancy centre assumed at the mass centre).
        force[2] -= p.submerged_weight_n;

        // The external load does not follow the miner's velocity within a step.
        let external = self.external.as_ref().map(|ext| {
            add_point_force(&mut force, &rotation, &ext.point_body_m, &ext.force_world_n);
            PointStiffness::World(Matrix3::zeros())
        });

        loads.elements_in_contact = contact_count;
        loads.mean_sinkage_m = if contact_count > 0 { sinkage_sum / contact_count as f64 } else { 0.0 };
        Assembly { force, stiffness: StiffnessTerms { tracks, mid, centre, external } }
    }
}
