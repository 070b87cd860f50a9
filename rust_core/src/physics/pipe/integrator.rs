//! The time step: the linearly implicit θ-method with the closed-form Jacobian, remade on a schedule and,
//! from the rows concerned, when bodies have turned too far since their blocks were made; and the
//! central-difference Jacobian the tests and the static solvers use.

use super::*;

/// Steps taken with backward Euler after the chain is made, whatever θ is asked for (Rannacher's start of
/// a θ-method): a start from a static shape leaves the stiff springs a little out of balance with the
/// first step's moves, which backward Euler damps at once and θ near ½ rings out over a second at 5 Hz
/// (+-3 kN in the hose force on the miner in the first 0.5 s, against a smooth 0.5 kN converged).
pub(super) const START_BACKWARD_EULER_STEPS: u64 = 2;

/// A stored Jacobian is remade early once any body has turned this far since it was made, rad.
pub(super) const MAX_TURN_SINCE_JACOBIAN_RAD: f64 = 0.05;

/// A partial remake of the Jacobian starts at a body that has turned less than this since its blocks were
/// made, with the body above it (see `refresh_boundary`), rad.
pub(super) const BOUNDARY_TURN_RAD: f64 = 0.002;

/// Moves one generalized coordinate (or velocity) of body `i` by `eps`; rotations in the body frame,
/// as the integrator and Newton's updates apply them.
pub(super) fn perturb(s: &mut ChainState, i: usize, dof: usize, eps: f64, velocity: bool) {
    if velocity {
        if dof < 3 {
            s.velocity_m_s[i][dof] += eps;
        } else {
            s.angular_velocity_rad_s[i][dof - 3] += eps;
        }
    } else if dof < 3 {
        s.position_m[i][dof] += eps;
    } else {
        let mut w = Vector3::zeros();
        w[dof - 3] = eps;
        s.orientation[i] *= UnitQuaternion::from_scaled_axis(w);
    }
}

impl Chain {
    /// Tangent stiffness ∂F/∂x at the current state by central differences: the reference the closed-form
    /// blocks (which the static solvers and the time step factor) are tested against.
    pub fn stiffness_matrix(&self) -> BlockTridiagonal {
        self.finite_difference_jacobian(false)
    }

    /// ∂F/∂x (velocity = false) or ∂F/∂u (true) by central differences over a 3-colouring.
    ///
    /// Central, with perturbations of 1e-4 m and 1e-5 rad: the connectors' 1e8–1e9 N/m springs turn the
    /// round-off of 10³ m coordinates into force noise that a 1e-6 m forward difference divides up to
    /// ~10 N/m per entry — as much as the whole pipe's bending stiffness — while central differences keep
    /// the truncation error of the larger step second order.
    pub(super) fn finite_difference_jacobian(&self, velocity: bool) -> BlockTridiagonal {
        self.difference_jacobian(velocity, true)
    }

    /// As [`Self::finite_difference_jacobian`], central or (half the evaluations, first-order error in
    /// the perturbation) forward; the time step only needs a matrix close to the Jacobian.
    pub(super) fn difference_jacobian(&self, velocity: bool, central: bool) -> BlockTridiagonal {
        let n = self.len();
        let mut jac = BlockTridiagonal::zeros(n);
        let mut plus = vec![Vector6::zeros(); n];
        let mut minus = vec![Vector6::zeros(); n];
        if !central {
            self.assemble(&self.state, &mut minus);
        }
        for colour in 0..3.min(n) {
            for dof in 0..6 {
                let eps = match (velocity, dof < 3) {
                    (false, true) => 1e-4,
                    (false, false) => 1e-5,
                    (true, true) => 1e-4,
                    (true, false) => 1e-5,
                };
                let mut up = self.state.clone();
                for i in (colour..n).step_by(3) {
                    perturb(&mut up, i, dof, eps, velocity);
                }
                self.assemble(&up, &mut plus);
                if central {
                    let mut down = self.state.clone();
                    for i in (colour..n).step_by(3) {
                        perturb(&mut down, i, dof, -eps, velocity);
                    }
                    self.assemble(&down, &mut minus);
                }
                let span = if central { 2.0 * eps } else { eps };
                for i in (colour..n).step_by(3) {
                    for j in i.saturating_sub(1)..(i + 2).min(n) {
                        let column = (plus[j] - minus[j]) / span;
                        let block = if j == i {
                            &mut jac.diag[j]
                        } else if j + 1 == i {
                            &mut jac.upper[j]
                        } else {
                            &mut jac.lower[j]
                        };
                        block.set_column(dof, &column);
                    }
                }
            }
        }
        jac
    }

    /// Makes the step's matrix M − θ dt C − (θ dt)² K anew, or from block row `first` on (the bodies from
    /// `first` + 1 turned too far; the rows above keep the blocks, frames and factors they were made with).
    pub(super) fn refresh_jacobian(&mut self, dt_s: f64, theta: f64, first: usize) -> Result<()> {
        self.jacobian_refreshes += 1;
        let n = self.len();
        let mut scratch = std::mem::take(&mut self.jacobian_scratch);
        for matrix in [&mut scratch.stiffness, &mut scratch.damping, &mut scratch.system] {
            if matrix.len() != n {
                *matrix = BlockTridiagonal::zeros(n);
            }
        }
        let JacobianScratch { stiffness, damping, system } = &mut scratch;
        self.analytic_jacobians_into(&self.state, first, stiffness, Some(damping));
        let (h, h2) = (theta * dt_s, theta * theta * dt_s * dt_s);
        for i in first..n {
            system.diag[i] = self.mass_block(i) - damping.diag[i] * h - stiffness.diag[i] * h2;
            system.lower[i] = -damping.lower[i] * h - stiffness.lower[i] * h2;
            system.upper[i] = -damping.upper[i] * h - stiffness.upper[i] * h2;
        }
        let singular =
            || Error::Simulation(format!("pipe: the implicit step matrix is singular at t = {:.3} s", self.time_s));
        let outcome = match self.jacobian.as_mut() {
            Some(stored) if first > 0 => {
                if stored.factors.refactor_from(system, first) {
                    stored.orientations[first..].copy_from_slice(&self.state.orientation[first..]);
                    stored.stiffness.diag[first..].copy_from_slice(&stiffness.diag[first..]);
                    stored.stiffness.lower[first..].copy_from_slice(&stiffness.lower[first..]);
                    stored.stiffness.upper[first..].copy_from_slice(&stiffness.upper[first..]);
                    Ok(())
                } else {
                    Err(singular())
                }
            }
            // Remade whole in the stored matrices' place: factoring from row 0 is `factor`'s arithmetic.
            Some(stored) => {
                if stored.factors.refactor_from(system, 0) {
                    stored.made_at_s = self.time_s;
                    stored.dt_s = dt_s;
                    stored.theta = theta;
                    stored.orientations.copy_from_slice(&self.state.orientation);
                    std::mem::swap(&mut stored.stiffness, stiffness);
                    Ok(())
                } else {
                    Err(singular())
                }
            }
            None => match system.factor() {
                Some(factors) => {
                    self.jacobian = Some(StoredJacobian {
                        made_at_s: self.time_s,
                        dt_s,
                        theta,
                        orientations: self.state.orientation.clone(),
                        stiffness: stiffness.clone(),
                        factors,
                    });
                    Ok(())
                }
                None => Err(singular()),
            },
        };
        if outcome.is_err() {
            self.jacobian = None;
        }
        self.jacobian_scratch = scratch;
        outcome
    }

    /// Advances by `dt_s`; the end joints' points must already be at their positions for the step's end.
    ///
    /// The end joints' points (`top.point_m`, `bottom.point_m`) are where they will be at the step's end;
    /// where they were at its start is remembered from the previous step. Loads are taken with the joints
    /// at the start, and the joints' move over the step enters as the exact linear term k Δp: evaluated
    /// against the end points instead, a hang-off moving 2.5 cm per step reads as meganewtons of
    /// spring compression in the Jacobian's geometric stiffness, and the top element buckled numerically.
    pub fn step(&mut self, dt_s: f64, integrator: Integrator) -> Result<()> {
        let n = self.len();
        let integrator = match integrator {
            Integrator::LinearlyImplicit { refresh_s, .. } if self.steps_taken < START_BACKWARD_EULER_STEPS => {
                Integrator::LinearlyImplicit { refresh_s, theta: 1.0 }
            }
            other => other,
        };
        self.steps_taken += 1;
        let mut forces = std::mem::take(&mut self.forces);
        forces.resize(n, Vector6::zeros());
        let top_end = self.top;
        let bottom_end = self.bottom;
        // The joints' points and velocities at the step's start, so the loads are all of one instant.
        self.top = self.joint_starts.0.unwrap_or(top_end);
        if let (Some(b), Some(start)) = (self.bottom.as_mut(), self.joint_starts.1) {
            *b = start;
        }
        // The cache stays (its buffers are reused); the step's move makes it stale.
        let reusable = self
            .loads_now
            .as_ref()
            .filter(|c| c.state.same_bits(&self.state) && c.top == self.top && c.bottom == self.bottom);
        match reusable {
            Some(c) => forces.copy_from_slice(&c.forces),
            None => {
                self.assemble(&self.state, &mut forces);
            }
        }
        if let Integrator::LinearlyImplicit { theta, .. } = integrator {
            // The step's force is (1 − θ) of the start's and θ of the end's, whose joints have moved
            // (spring and damper).
            let change = |e: &EndJoint, s: &EndJoint| {
                ((e.point_m - s.point_m) * s.stiffness_n_m + (e.velocity_m_s - s.velocity_m_s) * s.damping_n_s_m)
                    * theta
            };
            let top_change = change(&top_end, &self.top);
            let bottom_change = bottom_end.zip(self.bottom).map(|(e, s)| change(&e, &s));
            self.add_joint_motion(&mut forces, top_change, bottom_change);
        }
        self.joint_starts = (Some(top_end), bottom_end);
        let outcome = self.advance(dt_s, integrator, &forces);
        self.top = top_end;
        self.bottom = bottom_end;
        self.forces = forces;
        outcome?;
        self.time_s += dt_s;
        self.check_finite()
    }

    /// The velocity update and the move, with the end joints at the step's start.
    pub(super) fn advance(&mut self, dt_s: f64, integrator: Integrator, forces: &[Vector6<f64>]) -> Result<()> {
        let n = self.len();
        // The move takes (1 − θ) of the start's velocities and θ of the end's.
        let mut start_weight = 0.0;
        match integrator {
            Integrator::Explicit => {
                for i in 0..n {
                    // The mass block is a 3×3 translational block and a diagonal rotational one.
                    let m = self.mass_block(i);
                    let translational = m
                        .fixed_view::<3, 3>(0, 0)
                        .into_owned()
                        .try_inverse()
                        .ok_or_else(|| Error::Simulation("pipe: singular mass block".into()))?
                        * forces[i].fixed_rows::<3>(0);
                    let du = Vector6::new(
                        translational.x,
                        translational.y,
                        translational.z,
                        forces[i][3] / m[(3, 3)],
                        forces[i][4] / m[(4, 4)],
                        forces[i][5] / m[(5, 5)],
                    ) * dt_s;
                    self.apply_velocity_change(i, &du);
                }
            }
            Integrator::LinearlyImplicit { refresh_s, theta } => {
                // Which block rows to remake: all of them when there is no matrix for this step, or every
                // `refresh_s`; else those of the bodies that turned too far and their upper neighbours.
                let remake = match &self.jacobian {
                    None => Some(0),
                    Some(j) if j.dt_s != dt_s || j.theta != theta || self.time_s - j.made_at_s >= refresh_s - 1e-9 => {
                        Some(0)
                    }
                    Some(j) => self.first_turned_too_far(j).map(|i| self.refresh_boundary(j, i)),
                };
                if let Some(first) = remake {
                    self.refresh_jacobian(dt_s, theta, first)?;
                }
                start_weight = 1.0 - theta;
                if start_weight != 0.0 {
                    self.start_velocities.clone_from(&self.state.velocity_m_s);
                    self.start_angular_velocities.clone_from(&self.state.angular_velocity_rad_s);
                }
                self.implicit_velocities(dt_s, theta, forces);
            }
        }
        for i in 0..n {
            let s = &mut self.state;
            let (mut v, mut w) = (s.velocity_m_s[i], s.angular_velocity_rad_s[i]);
            if start_weight != 0.0 {
                v += (self.start_velocities[i] - v) * start_weight;
                w += (self.start_angular_velocities[i] - w) * start_weight;
            }
            s.position_m[i] += v * dt_s;
            s.orientation[i] = crate::math::turned_by(&s.orientation[i], &(w * dt_s));
        }
        Ok(())
    }

    /// Adds the load change that moving an end joint's point makes on its body, `top` and `bottom` the
    /// force changes at the joints, N (with the moment about the body's centre).
    pub(super) fn add_joint_motion(
        &self,
        forces: &mut [Vector6<f64>],
        top: Vector3<f64>,
        bottom: Option<Vector3<f64>>,
    ) {
        let n = self.len();
        let mut apply = |i: usize, arm_sign: f64, f: Vector3<f64>| {
            let q = self.state.orientation[i];
            let arm = axis(&q) * (arm_sign * 0.5 * self.bodies[i].length_m);
            let m = q.inverse() * arm.cross(&f);
            forces[i] += Vector6::new(f.x, f.y, f.z, m.x, m.y, m.z);
        };
        apply(0, -1.0, top);
        if let Some(f) = bottom {
            apply(n - 1, 1.0, f);
        }
    }

    /// The block row from which to remake the matrix when body `turned` turned too far: the nearest row
    /// above it whose body and the body above it have barely turned since their blocks were made (0 if
    /// none). The rows above keep blocks that read their lower neighbour in its old frame while the
    /// remade rows read it in its new one: consistent only where that neighbour has not turned. (Cut
    /// just above the turned body instead, the mismatch was its whole turn times the axial springs'
    /// 1e8 N/m, and the buffer of a heaving, towed pipeline strayed 0.10 m from the converged run,
    /// against 0.005 m with every row remade.)
    pub(super) fn refresh_boundary(&self, j: &StoredJacobian, turned: usize) -> usize {
        let still = (0.5 * BOUNDARY_TURN_RAD).cos();
        let barely_turned = |i: usize| j.orientations[i].coords.dot(&self.state.orientation[i].coords).abs() >= still;
        (1..turned).rev().find(|&k| barely_turned(k) && barely_turned(k - 1)).unwrap_or(0)
    }

    /// The first body that turned more than `MAX_TURN_SINCE_JACOBIAN_RAD` since its blocks were made.
    pub(super) fn first_turned_too_far(&self, j: &StoredJacobian) -> Option<usize> {
        // angle > θ ⇔ |⟨a, b⟩| < cos(θ/2), without a trigonometric call per body and step. In mode I the
        // hose's first elements below the heaving buffer set this off about every 1.2 s (bodies 89-94 of
        // 121, so only the last third of the rows is remade); a looser 0.1 rad let the hose's tension run
        // away in the turn.
        let limit = (0.5 * MAX_TURN_SINCE_JACOBIAN_RAD).cos();
        j.orientations.iter().zip(&self.state.orientation).position(|(a, b)| a.coords.dot(&b.coords).abs() < limit)
    }

    /// The linearised backward-Euler velocity update (M − dt C − dt² K) Δu = dt F + dt² K u with the stored
    /// matrix, applied in frames that turned with each body since the matrix was made: the connectors'
    /// stiff axial springs turn with the pipe, and held in world axes a tilt of a few milliradians would
    /// leave a share of them explicit. Body-frame moments and angular velocities turn with their bodies
    /// already.
    pub(super) fn implicit_velocities(&mut self, dt_s: f64, theta: f64, start_forces: &[Vector6<f64>]) {
        let n = self.len();
        let jac = self.jacobian.as_ref().expect("made before");
        let ImplicitScratch { mut turns, mut u_local, mut ku, mut delta } = std::mem::take(&mut self.implicit_scratch);
        turns.clear();
        turns.extend(
            jac.orientations
                .iter()
                .zip(&self.state.orientation)
                .map(|(then, now)| *(now * then.inverse()).to_rotation_matrix().matrix()),
        );
        let to_local = |i: usize, v: &Vector6<f64>| {
            let t = turns[i].transpose() * v.fixed_rows::<3>(0);
            Vector6::new(t.x, t.y, t.z, v[3], v[4], v[5])
        };
        u_local.clear();
        u_local.extend((0..n).map(|i| {
            let (v, w) = (self.state.velocity_m_s[i], self.state.angular_velocity_rad_s[i]);
            to_local(i, &Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z))
        }));
        // mul_vec writes every entry: only the length needs to be right.
        ku.resize(n, Vector6::zeros());
        jac.stiffness.mul_vec(&u_local, &mut ku);
        delta.clear();
        delta.extend((0..n).map(|i| to_local(i, &start_forces[i]) * dt_s + ku[i] * (theta * dt_s * dt_s)));
        jac.factors.solve_in_place(&mut delta);
        for (i, d) in delta.iter().enumerate() {
            let t = turns[i] * d.fixed_rows::<3>(0);
            self.apply_velocity_change(i, &Vector6::new(t.x, t.y, t.z, d[3], d[4], d[5]));
        }
        self.implicit_scratch = ImplicitScratch { turns, u_local, ku, delta };
    }

    pub(super) fn apply_velocity_change(&mut self, i: usize, du: &Vector6<f64>) {
        self.state.velocity_m_s[i] += du.fixed_rows::<3>(0);
        self.state.angular_velocity_rad_s[i] += du.fixed_rows::<3>(3);
    }

    pub(super) fn check_finite(&self) -> Result<()> {
        for (i, (x, v)) in self.state.position_m.iter().zip(&self.state.velocity_m_s).enumerate() {
            let w = &self.state.angular_velocity_rad_s[i];
            let bad = !x.iter().chain(v.iter()).chain(w.iter()).all(|c| c.is_finite());
            // A pipe element at 30 m/s or spinning at 50 rad/s has left the model's domain (squared: no
            // square roots for 121 bodies every step).
            if bad || v.norm_squared() > 30.0 * 30.0 || w.norm_squared() > 50.0 * 50.0 {
                let part = self.bodies[i].part;
                return Err(Error::Simulation(format!(
                    "pipe body {i} ({part:?}) blew up at t = {:.3} s: position {:?} m, velocity {:?} m/s; the \
                     inputs that set it: {}",
                    self.time_s,
                    x.as_slice(),
                    v.as_slice(),
                    part.inputs()
                )));
            }
        }
        Ok(())
    }
}
