//! The loads on every body: connector springs and damping, end joints, weight and buoyancy with the
//! contents, Morison drag and added mass in the current, buoyancy modules and seafloor contact.

use super::*;

/// J_r⁻ᵀ(φ) K φ: the rotational spring's moment for the energy E = ½ φᵀ K φ of the relative rotation
/// φ = log(R_aᵀ R_b) (components in the common frame, R_ab φ = φ), K = diag(`k`). Turning b by δ in its
/// own frame changes φ by J_r⁻¹(φ) δ (the right Jacobian's inverse of SO(3)), so −∂E/∂δ = −J_r⁻ᵀ K φ is
/// the moment on b in b's frame; turning a by δ changes φ by −J_l⁻¹ δ, and R_a J_l⁻ᵀ = R_b J_r⁻ᵀ, so the
/// world moment on a is +R_b J_r⁻ᵀ K φ, on b its negative. K φ alone (per axis) is that gradient only
/// when K is isotropic or φ lies on one of its axes; otherwise it does work round a closed loop of
/// rotations, and the in-plane static shape had spurious negative stiffness out of the plane.
/// J_r⁻¹ = I + ½[φ]× + c(θ)[φ]×², c = 1/θ² − (1 + cos θ)/(2θ sin θ); J_r⁻ᵀ = I − ½[φ]× + c[φ]×².
pub fn rotational_spring_moment(phi: &Vector3<f64>, k: [f64; 3]) -> Vector3<f64> {
    spring_moment(phi, k, -0.5)
}

/// The same moment in the frame of the spring's first body i, J_l⁻ᵀ(φ) K φ (R_i J_l⁻ᵀ = R_j J_r⁻ᵀ), so a
/// connector turns it into the world with the frame its damper already uses: one rotation, not two.
pub(super) fn rotational_spring_moment_first_frame(phi: &Vector3<f64>, k: [f64; 3]) -> Vector3<f64> {
    spring_moment(phi, k, 0.5)
}

/// K φ + h φ × K φ + c φ × (φ × K φ): J_r⁻ᵀ(φ) K φ for h = −½, J_l⁻ᵀ(φ) K φ = J_r⁻ᵀ(−φ) K φ for h = +½.
pub(super) fn spring_moment(phi: &Vector3<f64>, k: [f64; 3], h: f64) -> Vector3<f64> {
    let kphi = Vector3::new(k[0] * phi.x, k[1] * phi.y, k[2] * phi.z);
    let t2 = phi.norm_squared();
    // c = 1/12 + θ²/720 + θ⁴/30240 + O(θ⁶) (from the Laurent series of cot(θ/2)); the closed form loses
    // digits to cancellation below θ ~ 0.1, where the series' next term is below 1e-12 of c.
    let c = if t2 < 1e-2 {
        1.0 / 12.0 + t2 * (1.0 / 720.0 + t2 * (1.0 / 30240.0))
    } else {
        let t = t2.sqrt();
        1.0 / t2 - (1.0 + t.cos()) / (2.0 * t * t.sin())
    };
    let cross = phi.cross(&kphi);
    kphi + cross * h + phi.cross(&cross) * c
}

/// A body's rotation matrix and its angular velocity in the world, as the loads read them.
pub(super) struct BodyFrame {
    rotation: Matrix3<f64>,
    angular_velocity_world_rad_s: Vector3<f64>,
}

impl BodyFrame {
    /// Body `i`'s frame at `state`.
    fn at(state: &ChainState, i: usize) -> Self {
        let rotation = *state.orientation[i].to_rotation_matrix().matrix();
        BodyFrame { rotation, angular_velocity_world_rad_s: rotation * state.angular_velocity_rad_s[i] }
    }
}

/// Adds `v` to the three rows of `loads` from `row` (0 the force's, 3 the moment's).
fn add_rows(loads: &mut Vector6<f64>, row: usize, v: &Vector3<f64>) {
    loads[row] += v.x;
    loads[row + 1] += v.y;
    loads[row + 2] += v.z;
}

impl Chain {
    /// Mass matrix block of body i: translational (world) and rotational (body) parts.
    pub(super) fn mass_block(&self, i: usize) -> Matrix6<f64> {
        let b = &self.bodies[i];
        let a = axis(&self.state.orientation[i]);
        let aat = a * a.transpose();
        let trans = Matrix3::identity() * (b.mass_kg + b.added_mass_normal_kg)
            + aat * (b.added_mass_axial_kg - b.added_mass_normal_kg);
        let mut m = Matrix6::zeros();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&trans);
        m[(3, 3)] = b.inertia_axial_kg_m2;
        m[(4, 4)] = b.inertia_transverse_kg_m2;
        m[(5, 5)] = b.inertia_transverse_kg_m2;
        m
    }

    /// Mass matrix blocks (added mass included) at the current state.
    pub fn mass_matrix(&self) -> Vec<Matrix6<f64>> {
        (0..self.len()).map(|i| self.mass_block(i)).collect()
    }

    /// Generalized loads [force (world); moment (body)] on every body, gyroscopic terms included.
    pub(super) fn assemble(&self, state: &ChainState, out: &mut [Vector6<f64>]) -> JointForces {
        self.assemble_with_tensions(state, out, None)
    }

    /// [`Self::assemble`], also writing each connector's tension into `tensions`.
    pub(super) fn assemble_with_tensions(
        &self,
        state: &ChainState,
        out: &mut [Vector6<f64>],
        mut tensions: Option<&mut Vec<f64>>,
    ) -> JointForces {
        let n = self.bodies.len();
        let rho = self.ocean.density_kg_m3;
        // Each body's rotation and its angular velocity in the world, made once: its connectors on both
        // sides, its attachments and its contacts all read them.
        let frames: Vec<BodyFrame> = (0..n).map(|i| BodyFrame::at(state, i)).collect();
        // Forces and moments (world frame, about the body centre) are summed in `out` itself, the force in
        // its first three rows and the moment in its last, and the moments turned into the body frame at
        // the end.
        let out = &mut out[..n];
        let point_velocity = |i: usize, r_world: &Vector3<f64>| {
            state.velocity_m_s[i] + frames[i].angular_velocity_world_rad_s.cross(r_world)
        };

        for i in 0..n {
            let b = &self.bodies[i];
            let x = &state.position_m[i];
            let v = &state.velocity_m_s[i];
            let a = frames[i].rotation.column(0).into_owned();
            let mut force = Vector3::zeros();
            let mut moment = Vector3::zeros();
            force.z -= b.net_weight_n;
            let relative = self.ocean.current.at(x.z) - v;
            match b.drag {
                Drag::Cylinder { diameter_m, cd_normal, cd_tangential } => {
                    let along = a * relative.dot(&a);
                    let normal = relative - along;
                    let half_rho_l = 0.5 * rho * b.length_m;
                    force += normal * (half_rho_l * cd_normal * diameter_m * normal.norm());
                    force += along * (half_rho_l * cd_tangential * std::f64::consts::PI * diameter_m * along.norm());
                }
                Drag::Bluff { cd_area_m2 } => {
                    force += relative * (0.5 * rho * cd_area_m2 * relative.norm());
                }
            }
            for att in &b.attachments {
                let r = a * att.offset_m;
                let p = x + r;
                let rel = self.ocean.current.at(p.z) - point_velocity(i, &r);
                let f = Vector3::z() * att.net_buoyancy_n + rel * (0.5 * rho * att.cd_area_m2 * rel.norm());
                force += f;
                moment += r.cross(&f);
            }
            // Seafloor contact at both ends, each standing for half the body.
            if self.contact.stiffness_n_m2 > 0.0 {
                let floor = self.ocean.seafloor_z();
                for sign in [-1.0, 1.0] {
                    let r = a * (sign * 0.5 * b.length_m);
                    let p = x + r;
                    let penetration = floor - (p.z - b.contact_radius_m);
                    if penetration > 0.0 {
                        let normal = self.contact.stiffness_n_m2 * 0.5 * b.length_m * penetration;
                        let vp = point_velocity(i, &r);
                        let vh = Vector3::new(vp.x, vp.y, 0.0);
                        let s = self.contact.friction_speed_scale_m_s;
                        let friction =
                            -vh * (self.contact.friction_coefficient * normal / (vh.norm_squared() + s * s).sqrt());
                        let f = Vector3::z() * normal + friction;
                        force += f;
                        moment += r.cross(&f);
                    }
                }
            }
            out[i] = Vector6::new(force.x, force.y, force.z, moment.x, moment.y, moment.z);
        }

        // Connectors between neighbours.
        for i in 0..self.connectors.len() {
            let j = i + 1;
            let (f, m, pb) = self.connector_load(state, &frames[i], &frames[j], i);
            if let Some(t) = tensions.as_deref_mut() {
                t[i] = f.norm();
            }
            add_rows(&mut out[i], 0, &f);
            // Both halves act at the lower joint point: with the spring held in body i's frame, the force
            // on i at its own end would leave a net moment d × f in every sheared connector (angular
            // momentum not conserved, and a towed pipe fluttered at ~60 rad/s whatever the step).
            add_rows(&mut out[i], 3, &((pb - state.position_m[i]).cross(&f) + m));
            add_rows(&mut out[j], 0, &-f);
            add_rows(&mut out[j], 3, &((pb - state.position_m[j]).cross(&(-f)) - m));
        }

        // End joints: translation and torsion, no bending moment.
        let mut joints = JointForces::default();
        let end_joint = |joint: &EndJoint, i: usize, arm: Vector3<f64>, loads: &mut Vector6<f64>| {
            let p = state.position_m[i] + arm;
            let vp = point_velocity(i, &arm);
            let f = -(p - joint.point_m) * joint.stiffness_n_m - (vp - joint.velocity_m_s) * joint.damping_n_s_m;
            let phi = rotation_vector(&(joint.reference.inverse() * state.orientation[i]));
            let w = state.angular_velocity_rad_s[i];
            // The torsion (and any bending) spring as the gradient of ½ φᵀ K φ, φ = log(reference⁻¹ q): on
            // the body, in its frame, −J_r⁻ᵀ(φ) K φ (see `rotational_spring_moment`); the damper per axis.
            let spring =
                rotational_spring_moment(&phi, [joint.torsion_n_m_rad, joint.bending_n_m_rad, joint.bending_n_m_rad]);
            let m_body = -spring - Vector3::new(joint.torsion_damping * w.x, 0.0, 0.0);
            let m = frames[i].rotation * m_body;
            add_rows(loads, 0, &f);
            add_rows(loads, 3, &(arm.cross(&f) + m));
            -f
        };
        let top_arm = -frames[0].rotation.column(0) * (0.5 * self.bodies[0].length_m);
        joints.top_on_ship_n = end_joint(&self.top, 0, top_arm, &mut out[0]);
        if let Some(bottom) = &self.bottom {
            let last = n - 1;
            let arm = frames[last].rotation.column(0) * (0.5 * self.bodies[last].length_m);
            joints.bottom_on_anchor_n = end_joint(bottom, last, arm, &mut out[last]);
        }

        for (i, loads) in out.iter_mut().enumerate() {
            let b = &self.bodies[i];
            let w = state.angular_velocity_rad_s[i];
            let inertia = Vector3::new(b.inertia_axial_kg_m2, b.inertia_transverse_kg_m2, b.inertia_transverse_kg_m2);
            let gyro = -w.cross(&inertia.component_mul(&w));
            let moment = Vector3::new(loads[3], loads[4], loads[5]);
            let body_moment = frames[i].rotation.transpose() * moment + gyro;
            loads.fixed_rows_mut::<3>(3).copy_from(&body_moment);
        }
        joints
    }

    /// Loads at the current state and end joints, evaluated once and kept until the state or the end
    /// joints change; the next step reuses them when it starts from exactly this state.
    pub fn loads_now(&mut self) -> &LoadsNow {
        let fresh = self
            .loads_now
            .as_ref()
            .is_some_and(|c| c.state.same_bits(&self.state) && c.top == self.top && c.bottom == self.bottom);
        if !fresh {
            // Into the stale entry's buffers: this runs once a step.
            let (mut state, mut forces, mut tensions) = match self.loads_now.take() {
                Some(stale) => (stale.state, stale.forces, stale.connector_tension_n),
                None => (self.state.clone(), Vec::new(), Vec::new()),
            };
            forces.resize(self.len(), Vector6::zeros());
            tensions.resize(self.connectors.len(), 0.0);
            let joints = self.assemble_with_tensions(&self.state, &mut forces, Some(&mut tensions));
            state.clone_from(&self.state);
            self.loads_now = Some(LoadsNow {
                state,
                top: self.top,
                bottom: self.bottom,
                forces,
                joints,
                connector_tension_n: tensions,
            });
        }
        self.loads_now.as_ref().expect("just filled")
    }

    /// Joint forces at the current state.
    pub fn joint_forces(&self) -> JointForces {
        let mut scratch = vec![Vector6::zeros(); self.len()];
        self.assemble(&self.state, &mut scratch)
    }

    /// World force in connector `i` (between bodies i and i+1), as it acts on body i+1, N.
    pub fn connector_force_n(&self, i: usize) -> Vector3<f64> {
        -self.connector_load(&self.state, &BodyFrame::at(&self.state, i), &BodyFrame::at(&self.state, i + 1), i).0
    }

    /// Force (on body i, world), moment (on body i, world) and the lower joint point of connector i:
    /// the six springs and dampers in body i's frame.
    pub(super) fn connector_load(
        &self,
        state: &ChainState,
        a: &BodyFrame,
        b: &BodyFrame,
        i: usize,
    ) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let j = i + 1;
        let (ra, rb) = (&a.rotation, &b.rotation);
        let arm_a = ra.column(0) * (0.5 * self.bodies[i].length_m);
        let arm_b = -rb.column(0) * (0.5 * self.bodies[j].length_m);
        let pb = state.position_m[j] + arm_b;
        let va = state.velocity_m_s[i] + a.angular_velocity_world_rad_s.cross(&arm_a);
        let vb = state.velocity_m_s[j] + b.angular_velocity_world_rad_s.cross(&arm_b);
        let d = ra.transpose() * (pb - state.position_m[i] - arm_a);
        let dd = ra.transpose() * (vb - va);
        let phi = rotation_vector(&(state.orientation[i].inverse() * state.orientation[j]));
        let dphi = ra.transpose() * b.angular_velocity_world_rad_s - state.angular_velocity_rad_s[i];
        let (k, c) = (&self.connectors[i].stiffness, &self.connectors[i].damping);
        let f_local = Vector3::new(k[0] * d.x + c[0] * dd.x, k[1] * d.y + c[1] * dd.y, k[2] * d.z + c[2] * dd.z);
        // The spring is the gradient of ½ φᵀ K φ (see `rotational_spring_moment`), here in body i's frame; the
        // damper stays per axis of that frame: it only dissipates and is no energy's gradient.
        let spring = rotational_spring_moment_first_frame(&phi, [k[3], k[4], k[5]]);
        let damper = Vector3::new(c[3] * dphi.x, c[4] * dphi.y, c[5] * dphi.z);
        (ra * f_local, ra * (spring + damper), pb)
    }
}
