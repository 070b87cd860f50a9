//! The chain's Jacobians ∂F/∂x and ∂F/∂u in closed form, load by load, in the coordinates the
//! integrator and the finite-difference Jacobian use: per body [δx (world); δθ (body frame, q ← q exp δθ)]
//! and [δv (world); δω (body frame)], against the generalized loads [force (world); moment (body)].
//!
//! Every load is first differentiated as a world force and a world moment about the body's centre;
//! turning the moment into the body frame adds [Rᵀ M]× to the body's own rotation block, and the
//! gyroscopic term adds its velocity block. Rotated vectors follow two rules: ∂(R y)/∂δθ = −R [y]× for a
//! vector y fixed in the body, ∂(Rᵀ w)/∂δθ = [Rᵀ w]× for a world vector w. The relative rotation of two
//! frames, φ = log(R_aᵀ R_b), moves by J_r⁻¹(φ) δθ_b − J_l⁻¹(φ) δθ_a (see `rotational_spring_moment`).
//!
//! Why closed form: the finite-difference Jacobian costs 36 load evaluations of the whole chain per
//! refresh, most of the pipeline's time; these blocks cost about two. They are the exact derivatives of
//! [`Chain::assemble`] (tested against central differences in `tests.rs`), kinks aside: the seafloor
//! contact's onset and the current profile's corners.

use nalgebra::Matrix3;

use super::*;

fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    v.cross_matrix()
}

/// diag(`k`) v, as the product with the diagonal matrix gives it (its zero terms add nothing).
fn diagonal_times(k: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(k.x * v.x, k.y * v.y, k.z * v.z)
}

/// diag(`k`) M: M's rows scaled, as the product with the diagonal matrix gives it.
fn scale_rows(k: &Vector3<f64>, m: &Matrix3<f64>) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| k[i] * m[(i, j)])
}

/// ∂(|w| w)/∂w, the quadratic drag law's derivative (zero at rest, where it is not differentiable).
fn quadratic_drag_derivative(w: &Vector3<f64>) -> Matrix3<f64> {
    let norm = w.norm();
    if norm == 0.0 {
        return Matrix3::zeros();
    }
    Matrix3::identity() * norm + w * w.transpose() / norm
}

/// c(θ) of J⁻¹ = I ± ½[φ]× + c[φ]×², and dc/d(θ²), with the same series below θ² = 1e-2 as
/// `spring_moment` uses (so the derivative is that of the function evaluated).
fn log_jacobian_coefficient(t2: f64) -> (f64, f64) {
    if t2 < 1e-2 {
        (1.0 / 12.0 + t2 * (1.0 / 720.0 + t2 * (1.0 / 30240.0)), 1.0 / 720.0 + t2 * (1.0 / 15120.0))
    } else {
        // c = 1/θ² − cot(θ/2)/(2θ); dc/dθ = −2/θ³ + (θ csc²(θ/2) + 2 cot(θ/2))/(4θ²).
        let t = t2.sqrt();
        let c = 1.0 / t2 - (1.0 + t.cos()) / (2.0 * t * t.sin());
        let half_sin = (0.5 * t).sin();
        let cot = (0.5 * t).cos() / half_sin;
        let dc_dt = -2.0 / (t2 * t) + (t / (half_sin * half_sin) + 2.0 * cot) / (4.0 * t2);
        (c, dc_dt / (2.0 * t))
    }
}

/// J_r⁻¹(φ) (h = +½) or J_l⁻¹(φ) (h = −½): I + h[φ]× + c[φ]×².
fn log_jacobian_inverse(phi: &Vector3<f64>, h: f64) -> Matrix3<f64> {
    let s = skew(phi);
    let (c, _) = log_jacobian_coefficient(phi.norm_squared());
    Matrix3::identity() + s * h + s * s * c
}

/// ∂/∂φ of `spring_moment(φ, k, h)` = K φ + h φ × K φ + c φ × (φ × K φ).
fn spring_moment_derivative(phi: &Vector3<f64>, k: [f64; 3], h: f64) -> Matrix3<f64> {
    let kd = Matrix3::from_diagonal(&Vector3::new(k[0], k[1], k[2]));
    let kphi = kd * phi;
    let s = skew(phi);
    let cross = phi.cross(&kphi);
    let d_cross = s * kd - skew(&kphi);
    let double = phi.cross(&cross);
    let d_double = s * d_cross - skew(&cross);
    let (c, dc_dt2) = log_jacobian_coefficient(phi.norm_squared());
    kd + d_cross * h + d_double * c + double * (phi.transpose() * (2.0 * dc_dt2))
}

/// Derivatives of one 3-vector load with respect to one body's coordinates (x, θ) or velocities (v, ω).
#[derive(Clone, Copy)]
struct Columns {
    translation: Matrix3<f64>,
    rotation: Matrix3<f64>,
}

/// The blocks being assembled: rows [force (world); moment (world, about the centre)] until `finish`.
struct Assembly<'a> {
    stiffness: &'a mut BlockTridiagonal,
    /// None where only the stiffness is wanted (the static solves): the velocity blocks are skipped.
    damping: Option<&'a mut BlockTridiagonal>,
}

impl Assembly<'_> {
    fn block(jac: &mut BlockTridiagonal, row: usize, column: usize) -> &mut Matrix6<f64> {
        if row == column {
            &mut jac.diag[row]
        } else if column == row + 1 {
            &mut jac.upper[row]
        } else {
            debug_assert_eq!(column + 1, row);
            &mut jac.lower[row]
        }
    }

    /// Adds ∂(force or moment, `moment_rows`) of body `row` with respect to body `column`'s coordinates
    /// (`velocity` = false) or velocities.
    fn add(&mut self, row: usize, moment_rows: bool, column: usize, velocity: bool, d: &Columns) {
        let jac = match (velocity, self.damping.as_deref_mut()) {
            (false, _) => &mut *self.stiffness,
            (true, Some(damping)) => damping,
            (true, None) => return,
        };
        let block = Self::block(jac, row, column);
        let r = if moment_rows { 3 } else { 0 };
        let mut t = block.fixed_view_mut::<3, 3>(r, 0);
        t += d.translation;
        let mut w = block.fixed_view_mut::<3, 3>(r, 3);
        w += d.rotation;
    }

    /// A load `f` at arm `arm_m` from body `i`'s centre (arm fixed in the body, `arm_body_m` in its frame):
    /// adds its force rows and the moment rows of arm × f, given ∂f for body i's own coordinates and
    /// velocities.
    fn add_point_load(
        &mut self,
        i: usize,
        rotation: &Matrix3<f64>,
        arm_body_m: &Vector3<f64>,
        f: &Vector3<f64>,
        df: &Columns,
        dfv: &Columns,
    ) {
        let arm = rotation * arm_body_m;
        let d_arm = -rotation * skew(arm_body_m);
        let s_arm = skew(&arm);
        self.add(i, false, i, false, df);
        self.add(i, false, i, true, dfv);
        let dm = Columns { translation: s_arm * df.translation, rotation: s_arm * df.rotation - skew(f) * d_arm };
        self.add(i, true, i, false, &dm);
        let dmv = Columns { translation: s_arm * dfv.translation, rotation: s_arm * dfv.rotation };
        self.add(i, true, i, true, &dmv);
    }
}

impl Chain {
    /// ∂F/∂x and ∂F/∂u at the current state, in closed form: what the time step factors.
    pub fn tangent_jacobians(&self) -> (BlockTridiagonal, BlockTridiagonal) {
        self.analytic_jacobians(&self.state)
    }

    /// ∂F/∂x and ∂F/∂u of [`Chain::assemble`] at `state`, in closed form (the module's doc).
    pub(super) fn analytic_jacobians(&self, state: &ChainState) -> (BlockTridiagonal, BlockTridiagonal) {
        self.analytic_jacobians_from(state, 0)
    }

    /// As [`Self::analytic_jacobians`], the block rows from `first` on only (those above are not to be
    /// read): the loads on bodies from `first`, and the connector above `first`, which acts on it too.
    pub(super) fn analytic_jacobians_from(
        &self,
        state: &ChainState,
        first: usize,
    ) -> (BlockTridiagonal, BlockTridiagonal) {
        let n = self.len();
        let (mut stiffness, mut damping) = (BlockTridiagonal::zeros(n), BlockTridiagonal::zeros(n));
        self.analytic_jacobians_into(state, first, &mut stiffness, Some(&mut damping));
        (stiffness, damping)
    }

    /// As [`Self::analytic_jacobians_from`], into matrices of the chain's size that the caller keeps
    /// (the time step's, remade every few steps, so not allocated anew each time:
    /// docs/performance.md#pipeline-buffers-and-the-load-cache). The rows
    /// from `first` − 1 on are cleared first, those above are left as they are. Without `damping` only
    /// ∂F/∂x is made, with the same bits.
    pub(super) fn analytic_jacobians_into(
        &self,
        state: &ChainState,
        first: usize,
        stiffness: &mut BlockTridiagonal,
        mut damping: Option<&mut BlockTridiagonal>,
    ) {
        let n = self.len();
        let rho = self.ocean.density_kg_m3;
        let rotations: Vec<Matrix3<f64>> = state.orientation.iter().map(|q| *q.to_rotation_matrix().matrix()).collect();
        for jac in std::iter::once(&mut *stiffness).chain(damping.as_deref_mut()) {
            debug_assert_eq!(jac.len(), n);
            // The connector above `first` writes into row `first` − 1 too (unread, but kept bounded).
            let from = first.saturating_sub(1);
            for blocks in [&mut jac.diag, &mut jac.lower, &mut jac.upper] {
                blocks[from..].fill(Matrix6::zeros());
            }
        }
        let mut jac = Assembly { stiffness, damping };
        // The world moment on every body about its centre: its turn into the body frame has a derivative.
        let mut moment = vec![Vector3::zeros(); n];
        let e1 = Vector3::x();
        let ez = Vector3::z();
        let identity = Matrix3::identity();

        for i in first..n {
            let b = &self.bodies[i];
            let r = &rotations[i];
            let x = state.position_m[i];
            let v = state.velocity_m_s[i];
            let w = state.angular_velocity_rad_s[i];
            let a = r.column(0).into_owned();
            let d_axis = -r * skew(&e1);
            let relative = self.ocean.current.at(x.z) - v;
            // ∂(relative)/∂x: the current's change with depth.
            let d_current = self.ocean.current.gradient_at(x.z) * ez.transpose();
            let df_dr = match b.drag {
                Drag::Cylinder { diameter_m, cd_normal, cd_tangential } => {
                    let along_speed = a.dot(&relative);
                    let along = a * along_speed;
                    let normal = relative - along;
                    let half_rho_l = 0.5 * rho * b.length_m;
                    let g_normal = quadratic_drag_derivative(&normal) * (half_rho_l * cd_normal * diameter_m);
                    let g_along = quadratic_drag_derivative(&along)
                        * (half_rho_l * cd_tangential * std::f64::consts::PI * diameter_m);
                    let aat = a * a.transpose();
                    let d_along_dtheta = d_axis * along_speed + a * (relative.transpose() * d_axis);
                    let df_dtheta = (g_along - g_normal) * d_along_dtheta;
                    jac.add(i, false, i, false, &Columns { translation: Matrix3::zeros(), rotation: df_dtheta });
                    g_normal * (identity - aat) + g_along * aat
                }
                Drag::Bluff { cd_area_m2 } => quadratic_drag_derivative(&relative) * (0.5 * rho * cd_area_m2),
            };
            jac.add(i, false, i, false, &Columns { translation: df_dr * d_current, rotation: Matrix3::zeros() });
            jac.add(i, false, i, true, &Columns { translation: -df_dr, rotation: Matrix3::zeros() });

            for att in &b.attachments {
                let y = e1 * att.offset_m;
                let arm = r * y;
                let p = x + arm;
                let wy = w.cross(&y);
                let rel = self.ocean.current.at(p.z) - (v + r * wy);
                let f = ez * att.net_buoyancy_n + rel * (0.5 * rho * att.cd_area_m2 * rel.norm());
                let g = quadratic_drag_derivative(&rel) * (0.5 * rho * att.cd_area_m2);
                let dz = self.ocean.current.gradient_at(p.z) * ez.transpose();
                let df = Columns { translation: g * dz, rotation: g * (dz * (-r * skew(&y)) + r * skew(&wy)) };
                let dfv = Columns { translation: -g, rotation: g * r * skew(&y) };
                jac.add_point_load(i, r, &y, &f, &df, &dfv);
                moment[i] += arm.cross(&f);
            }

            if self.contact.stiffness_n_m2 > 0.0 {
                let floor = self.ocean.seafloor_z();
                for sign in [-1.0, 1.0] {
                    let y = e1 * (sign * 0.5 * b.length_m);
                    let arm = r * y;
                    let p = x + arm;
                    let penetration = floor - (p.z - b.contact_radius_m);
                    if penetration <= 0.0 {
                        continue;
                    }
                    let k_normal = self.contact.stiffness_n_m2 * 0.5 * b.length_m;
                    let normal = k_normal * penetration;
                    let wy = w.cross(&y);
                    let vp = v + r * wy;
                    let vh = Vector3::new(vp.x, vp.y, 0.0);
                    let s = self.contact.friction_speed_scale_m_s;
                    let mu = self.contact.friction_coefficient;
                    let sigma = (vh.norm_squared() + s * s).sqrt();
                    let slide = vh / sigma;
                    let f = ez * normal - slide * (mu * normal);
                    // ∂(vh/σ)/∂vp, the horizontal part only.
                    let horizontal = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 0.0));
                    let d_slide = (identity / sigma - vh * vh.transpose() / (sigma * sigma * sigma)) * horizontal;
                    let df_dnormal = ez - slide * mu;
                    let d_arm = -r * skew(&y);
                    let dn_dx = -ez.transpose() * k_normal;
                    let dn_dtheta = -(ez.transpose() * d_arm) * k_normal;
                    let friction = d_slide * (-mu * normal);
                    let df = Columns {
                        translation: df_dnormal * dn_dx,
                        rotation: df_dnormal * dn_dtheta + friction * (-r * skew(&wy)),
                    };
                    let dfv = Columns { translation: friction, rotation: friction * d_arm };
                    jac.add_point_load(i, r, &y, &f, &df, &dfv);
                    moment[i] += arm.cross(&f);
                }
            }
        }

        for ci in first.saturating_sub(1)..self.connectors.len() {
            self.connector_jacobian(state, &rotations, ci, &mut jac, &mut moment);
        }

        if first == 0 {
            let top_arm = -e1 * (0.5 * self.bodies[0].length_m);
            self.end_joint_jacobian(state, &rotations, &self.top, 0, top_arm, &mut jac, &mut moment);
        }
        if let Some(bottom) = &self.bottom {
            let last = n - 1;
            self.end_joint_jacobian(
                state,
                &rotations,
                bottom,
                last,
                e1 * (0.5 * self.bodies[last].length_m),
                &mut jac,
                &mut moment,
            );
        }

        // Moments into the body frame, and the gyroscopic term.
        let Assembly { stiffness, mut damping } = jac;
        for i in first..n {
            let rt = rotations[i].transpose();
            for jac in std::iter::once(&mut *stiffness).chain(damping.as_deref_mut()) {
                let rows: [Option<&mut Matrix6<f64>>; 3] = {
                    let (d, l, u) = (&mut jac.diag[i], &mut jac.lower[i], &mut jac.upper[i]);
                    [Some(d), (i > 0).then_some(l), (i + 1 < n).then_some(u)]
                };
                for block in rows.into_iter().flatten() {
                    let turned = rt * block.fixed_view::<3, 6>(3, 0);
                    block.fixed_view_mut::<3, 6>(3, 0).copy_from(&turned);
                }
            }
            let mut frame = stiffness.diag[i].fixed_view_mut::<3, 3>(3, 3);
            frame += skew(&(rt * moment[i]));
            let b = &self.bodies[i];
            let w = state.angular_velocity_rad_s[i];
            let inertia = Matrix3::from_diagonal(&Vector3::new(
                b.inertia_axial_kg_m2,
                b.inertia_transverse_kg_m2,
                b.inertia_transverse_kg_m2,
            ));
            if let Some(damping) = damping.as_deref_mut() {
                let mut gyro = damping.diag[i].fixed_view_mut::<3, 3>(3, 3);
                gyro += skew(&(inertia * w)) - skew(&w) * inertia;
            }
        }
    }

    /// Connector `ci`'s blocks: the six springs and dampers in body a's frame (`connector_load`), with
    /// the moments about each body's centre of the force at the lower joint point.
    fn connector_jacobian(
        &self,
        state: &ChainState,
        rotations: &[Matrix3<f64>],
        ci: usize,
        jac: &mut Assembly,
        moment: &mut [Vector3<f64>],
    ) {
        let (ia, ib) = (ci, ci + 1);
        let (ra, rb) = (&rotations[ia], &rotations[ib]);
        let e1 = Vector3::x();
        let ya = e1 * (0.5 * self.bodies[ia].length_m);
        let yb = -e1 * (0.5 * self.bodies[ib].length_m);
        let (xa, xb) = (state.position_m[ia], state.position_m[ib]);
        let (wa, wb) = (state.angular_velocity_rad_s[ia], state.angular_velocity_rad_s[ib]);
        let arm_b = rb * yb;
        let pb = xb + arm_b;
        let ra_t = ra.transpose();
        let d = ra_t * (pb - xa - ra * ya);
        let (wa_y, wb_y) = (wa.cross(&ya), wb.cross(&yb));
        let dv = (state.velocity_m_s[ib] + rb * wb_y) - (state.velocity_m_s[ia] + ra * wa_y);
        let dd = ra_t * dv;
        let phi = rotation_vector(&(state.orientation[ia].inverse() * state.orientation[ib]));
        let rab = ra_t * rb;
        let dphi = rab * wb - wa;
        let (k, c) = (&self.connectors[ci].stiffness, &self.connectors[ci].damping);
        let (kt, ct, cr) =
            (Vector3::new(k[0], k[1], k[2]), Vector3::new(c[0], c[1], c[2]), Vector3::new(c[3], c[4], c[5]));
        let kr = [k[3], k[4], k[5]];
        let f_local = diagonal_times(&kt, &d) + diagonal_times(&ct, &dd);
        let m_local = super::loads::rotational_spring_moment_first_frame(&phi, kr) + diagonal_times(&cr, &dphi);
        let f = ra * f_local;
        let mc = ra * m_local;
        let dg = spring_moment_derivative(&phi, kr, 0.5);

        // Columns [x_a, θ_a, x_b, θ_b] and [v_a, ω_a, v_b, ω_b] of the local force and moment, turned into
        // the world (df, dmc), and of the moments about each body's centre (dma, dmb). Written out per
        // column: half of the local derivatives are zero, ±identity or diagonal, and taking them as full 3×3
        // products cost about a tenth of a refresh. Every term kept is the same product in the same order
        // (same bits).
        let rho_a = pb - xa;
        let d_arm_b = -rb * skew(&yb);
        let (s_f, s_rho_a, s_rho_b) = (skew(&f), skew(&rho_a), skew(&arm_b));
        let minus_s_rho_b = -s_rho_b;
        let rab_yb = -rab * skew(&yb);
        // The moments of a column with no local moment: ρ_a × and −(arm_b ×) of the force's column (for x_a and
        // x_b the change of ρ_a adds ±[f]× to the first).
        let translation_only = |df: Matrix3<f64>| (s_rho_a * df, minus_s_rho_b * df);

        // ∂/∂x: x_a, θ_a, x_b, θ_b. Moving a is moving b backwards for the springs: x_a's column is x_b's
        // negated, which negating every product gives to the bit (IEEE rounding is symmetric).
        let df2 = ra * scale_rows(&kt, &ra_t);
        let (m2, mb2) = translation_only(df2);
        let df0 = -df2;
        let (m, mb0) = (-m2, -mb2);
        let dma0 = m + s_f;
        let mut df1 = ra * (scale_rows(&kt, &(skew(&ya) + skew(&d))) + scale_rows(&ct, &(skew(&wa_y) + skew(&dd))));
        let mut dmc1 = ra * (dg * -log_jacobian_inverse(&phi, -0.5) + scale_rows(&cr, &skew(&(rab * wb))));
        // The spring and damper are held in a's frame, which turns with θ_a.
        df1 -= ra * skew(&f_local);
        dmc1 -= ra * skew(&m_local);
        let (dma1, dmb1) = (s_rho_a * df1 + dmc1, minus_s_rho_b * df1 - dmc1);
        let dma2 = m2 - s_f;
        let df3 = ra * (scale_rows(&kt, &rab_yb) + scale_rows(&ct, &(-rab * skew(&wb_y))));
        let dmc3 = ra * (dg * log_jacobian_inverse(&phi, 0.5) + scale_rows(&cr, &(-rab * skew(&wb))));
        let dma3 = s_rho_a * df3 - s_f * d_arm_b + dmc3;
        let dmb3 = minus_s_rho_b * df3 + s_f * d_arm_b - dmc3;
        let position = ([df0, df1, df2, df3], [dma0, dma1, dma2, dma3], [mb0, dmb1, mb2, dmb3]);

        // ∂/∂u: v_a, ω_a, v_b, ω_b (v_a's column v_b's negated, as for x).
        let dv2 = ra * scale_rows(&ct, &ra_t);
        let (va2, vb2) = translation_only(dv2);
        let dv0 = -dv2;
        let (va0, vb0) = (-va2, -vb2);
        let dv1 = ra * scale_rows(&ct, &skew(&ya));
        let dmv1 = ra * Matrix3::from_diagonal(&(-cr));
        let (va1, vb1) = (s_rho_a * dv1 + dmv1, minus_s_rho_b * dv1 - dmv1);
        let dv3 = ra * scale_rows(&ct, &rab_yb);
        let dmv3 = ra * scale_rows(&cr, &rab);
        let (va3, vb3) = (s_rho_a * dv3 + dmv3, minus_s_rho_b * dv3 - dmv3);
        let velocity_columns = ([dv0, dv1, dv2, dv3], [va0, va1, va2, va3], [vb0, vb1, vb2, vb3]);

        for (velocity, (df, dma, dmb)) in [(false, position), (true, velocity_columns)] {
            let pair =
                |a: &[Matrix3<f64>; 4], body: usize| Columns { translation: a[2 * body], rotation: a[2 * body + 1] };
            let minus = df.map(|m| -m);
            for (row, row_body) in [ia, ib].into_iter().enumerate() {
                for (col, col_body) in [ia, ib].into_iter().enumerate() {
                    let (forces, moments) = if row == 0 { (&df, &dma) } else { (&minus, &dmb) };
                    jac.add(row_body, false, col_body, velocity, &pair(forces, col));
                    jac.add(row_body, true, col_body, velocity, &pair(moments, col));
                }
            }
        }
        moment[ia] += rho_a.cross(&f) + mc;
        moment[ib] -= arm_b.cross(&f) + mc;
    }

    /// An end joint's blocks on body `i` (`arm_body_m`: the joint point from the centre, body frame):
    /// translational spring and damper at the point, torsion (and bending) spring, torsion damper.
    fn end_joint_jacobian(
        &self,
        state: &ChainState,
        rotations: &[Matrix3<f64>],
        joint: &EndJoint,
        i: usize,
        arm_body_m: Vector3<f64>,
        jac: &mut Assembly,
        moment: &mut [Vector3<f64>],
    ) {
        let r = &rotations[i];
        let arm = r * arm_body_m;
        let w = state.angular_velocity_rad_s[i];
        let wy = w.cross(&arm_body_m);
        let p = state.position_m[i] + arm;
        let vp = state.velocity_m_s[i] + r * wy;
        let f = -(p - joint.point_m) * joint.stiffness_n_m - (vp - joint.velocity_m_s) * joint.damping_n_s_m;
        let identity = Matrix3::identity();
        let d_arm = -r * skew(&arm_body_m);
        let df = Columns {
            translation: -identity * joint.stiffness_n_m,
            rotation: -d_arm * joint.stiffness_n_m + r * skew(&wy) * joint.damping_n_s_m,
        };
        let dfv = Columns {
            translation: -identity * joint.damping_n_s_m,
            rotation: r * skew(&arm_body_m) * joint.damping_n_s_m,
        };
        jac.add_point_load(i, r, &arm_body_m, &f, &df, &dfv);
        moment[i] += arm.cross(&f);

        let phi = rotation_vector(&(joint.reference.inverse() * state.orientation[i]));
        let k = [joint.torsion_n_m_rad, joint.bending_n_m_rad, joint.bending_n_m_rad];
        let m_body = -rotational_spring_moment(&phi, k) - Vector3::new(joint.torsion_damping * w.x, 0.0, 0.0);
        let dm_body = -spring_moment_derivative(&phi, k, -0.5) * log_jacobian_inverse(&phi, 0.5);
        let dm = Columns { translation: Matrix3::zeros(), rotation: -r * skew(&m_body) + r * dm_body };
        let damper = Matrix3::from_diagonal(&Vector3::new(-joint.torsion_damping, 0.0, 0.0));
        let dmv = Columns { translation: Matrix3::zeros(), rotation: r * damper };
        jac.add(i, true, i, false, &dm);
        jac.add(i, true, i, true, &dmv);
        moment[i] += r * m_body;
    }
}
