//! The loads on every body: connector springs and damping, end joints, weight and buoyancy with the
//! contents, Morison drag and added mass in the current, buoyancy modules and seafloor contact.

use nalgebra::{SimdRealField, SimdValue};
use simba::simd::WideF64x4;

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
    spring_moment_with(phi, k, h, spring_moment_coefficient(phi.norm_squared()))
}

/// c(θ) of `spring_moment` from θ² = |φ|².
pub(super) fn spring_moment_coefficient(t2: f64) -> f64 {
    // c = 1/12 + θ²/720 + θ⁴/30240 + O(θ⁶) (from the Laurent series of cot(θ/2)); the closed form loses
    // digits to cancellation below θ ~ 0.1, where the series' next term is below 1e-12 of c.
    if t2 < 1e-2 {
        1.0 / 12.0 + t2 * (1.0 / 720.0 + t2 * (1.0 / 30240.0))
    } else {
        let t = t2.sqrt();
        1.0 / t2 - (1.0 + t.cos()) / (2.0 * t * t.sin())
    }
}

/// `spring_moment` with its coefficient c given, for one spring (`T` = f64) or several side by side.
fn spring_moment_with<T: Lane>(phi: &Vector3<T>, k: [T; 3], h: T, c: T) -> Vector3<T> {
    let kphi = Vector3::new(k[0] * phi.x, k[1] * phi.y, k[2] * phi.z);
    let cross = phi.cross(&kphi);
    kphi + cross * h + phi.cross(&cross) * c
}

/// A number, or several side by side in the vector unit's lanes: what `spring_moment_with` is written
/// over. Each lane does the arithmetic one number alone does, in the same order (IEEE sums, products,
/// square roots and sign flips lane by lane; no fused multiply-add), so both give the same bits.
pub(super) trait Lane: SimdRealField + SimdValue<Element = f64> + Copy {}
impl<T: SimdRealField + SimdValue<Element = f64> + Copy> Lane for T {}

/// Connectors evaluated side by side: simba's four-lane f64 (two SSE2 registers on any x86-64).
type Lanes = WideF64x4;
const LANES: usize = 4;

/// What the connectors read of the chain, one array per component (structure of arrays), padded to whole
/// groups of `LANES` by repeating the last body and connector (the padded lanes are computed and not
/// read). Made once per load evaluation: the connectors then read four neighbours' values with one
/// vector load, where gathering them lane by lane from the bodies' records cost as much as the four lanes
/// saved, and reading back a copy just written lane by lane stalled the loads (1.4 times slower).
struct ConnectorTable {
    /// `BODY_QUANTITIES` arrays of `bodies` values, then `CONNECTOR_QUANTITIES` of `connectors`.
    values: Vec<f64>,
    bodies: usize,
    connectors: usize,
}

/// The table's per-body arrays: rotation matrix (column-major), world angular velocity, position,
/// velocity, body-frame angular velocity, half length.
const ROTATION: usize = 0;
const ANGULAR_VELOCITY_WORLD: usize = 9;
const POSITION: usize = 12;
const VELOCITY: usize = 15;
const ANGULAR_VELOCITY_BODY: usize = 18;
const HALF_LENGTH: usize = 21;
const BODY_QUANTITIES: usize = 22;
/// Its per-connector arrays: φ, the spring coefficient, the six stiffnesses and the six dampings.
const PHI: usize = 0;
const SPRING_COEFFICIENT: usize = 3;
const STIFFNESS: usize = 4;
const DAMPING: usize = 10;
const CONNECTOR_QUANTITIES: usize = 16;

impl ConnectorTable {
    fn new(chain: &Chain, state: &ChainState, frames: &[BodyFrame]) -> Self {
        let (n, m) = (chain.bodies.len(), chain.connectors.len());
        let connectors = m.div_ceil(LANES) * LANES;
        let bodies = connectors + 1;
        let mut values = vec![0.0; BODY_QUANTITIES * bodies + CONNECTOR_QUANTITIES * connectors];
        let (body_values, connector_values) = values.split_at_mut(BODY_QUANTITIES * bodies);
        for k in 0..bodies {
            let i = k.min(n - 1);
            let mut put = |quantity: usize, v: f64| body_values[quantity * bodies + k] = v;
            let frame = &frames[i];
            for (c, &v) in frame.rotation.iter().enumerate() {
                put(ROTATION + c, v);
            }
            for axis in 0..3 {
                put(ANGULAR_VELOCITY_WORLD + axis, frame.angular_velocity_world_rad_s[axis]);
                put(POSITION + axis, state.position_m[i][axis]);
                put(VELOCITY + axis, state.velocity_m_s[i][axis]);
                put(ANGULAR_VELOCITY_BODY + axis, state.angular_velocity_rad_s[i][axis]);
            }
            put(HALF_LENGTH, 0.5 * chain.bodies[i].length_m);
        }
        for k in 0..connectors {
            let i = k.min(m - 1);
            let mut put = |quantity: usize, v: f64| connector_values[quantity * connectors + k] = v;
            // φ = log(R_aᵀ R_b) one connector at a time: its branches (and the coefficient's) do not vectorise.
            let phi_rad = rotation_vector(&(state.orientation[i].inverse() * state.orientation[i + 1]));
            for axis in 0..3 {
                put(PHI + axis, phi_rad[axis]);
            }
            put(SPRING_COEFFICIENT, spring_moment_coefficient(phi_rad.norm_squared()));
            let connector = &chain.connectors[i];
            for axis in 0..6 {
                put(STIFFNESS + axis, connector.stiffness[axis]);
                put(DAMPING + axis, connector.damping[axis]);
            }
        }
        ConnectorTable { values, bodies, connectors }
    }

    /// Connectors `first` to `first` + `LANES` − 1 (`first` a multiple of `LANES`), side by side.
    #[inline(always)]
    fn inputs(&self, first: usize) -> ConnectorInputs {
        let lanes = |start: usize| Lanes::from_arr(self.values[start..start + LANES].try_into().expect("LANES values"));
        let body_a = |quantity: usize| lanes(quantity * self.bodies + first);
        let body_b = |quantity: usize| lanes(quantity * self.bodies + first + 1);
        let connector = |quantity: usize| lanes(BODY_QUANTITIES * self.bodies + quantity * self.connectors + first);
        fn vector(get: impl Fn(usize) -> Lanes, quantity: usize) -> Vector3<Lanes> {
            Vector3::new(get(quantity), get(quantity + 1), get(quantity + 2))
        }
        ConnectorInputs {
            rotation_a: Matrix3::from_iterator((0..9).map(|c| body_a(ROTATION + c))),
            rotation_b: Matrix3::from_iterator((0..9).map(|c| body_b(ROTATION + c))),
            position_a_m: vector(body_a, POSITION),
            position_b_m: vector(body_b, POSITION),
            velocity_a_m_s: vector(body_a, VELOCITY),
            velocity_b_m_s: vector(body_b, VELOCITY),
            angular_velocity_world_a_rad_s: vector(body_a, ANGULAR_VELOCITY_WORLD),
            angular_velocity_world_b_rad_s: vector(body_b, ANGULAR_VELOCITY_WORLD),
            angular_velocity_body_a_rad_s: vector(body_a, ANGULAR_VELOCITY_BODY),
            half_length_a_m: body_a(HALF_LENGTH),
            half_length_b_m: body_b(HALF_LENGTH),
            phi_rad: vector(connector, PHI),
            spring_coefficient: connector(SPRING_COEFFICIENT),
            stiffness: std::array::from_fn(|axis| connector(STIFFNESS + axis)),
            damping: std::array::from_fn(|axis| connector(DAMPING + axis)),
        }
    }
}

/// What `LANES` neighbouring connectors' loads read (body a above, b below), side by side.
struct ConnectorInputs {
    rotation_a: Matrix3<Lanes>,
    rotation_b: Matrix3<Lanes>,
    position_a_m: Vector3<Lanes>,
    position_b_m: Vector3<Lanes>,
    velocity_a_m_s: Vector3<Lanes>,
    velocity_b_m_s: Vector3<Lanes>,
    angular_velocity_world_a_rad_s: Vector3<Lanes>,
    angular_velocity_world_b_rad_s: Vector3<Lanes>,
    angular_velocity_body_a_rad_s: Vector3<Lanes>,
    half_length_a_m: Lanes,
    half_length_b_m: Lanes,
    /// φ = log(R_aᵀ R_b) and its `spring_moment_coefficient`.
    phi_rad: Vector3<Lanes>,
    spring_coefficient: Lanes,
    stiffness: [Lanes; 6],
    damping: [Lanes; 6],
}

/// A connector's force on body a (world), the moments on a and on b about their centres (world), and
/// the force's size.
struct ConnectorLoad {
    force_on_a_n: Vector3<Lanes>,
    moment_on_a_n_m: Vector3<Lanes>,
    moment_on_b_n_m: Vector3<Lanes>,
    tension_n: Lanes,
}

/// The six springs and dampers between a's lower joint and b's upper one, in a's frame. Both halves act
/// at b's joint point: with the spring held in a's frame, the force on a at its own end would leave a net
/// moment d × f in every sheared connector (angular momentum not conserved, and a towed pipe fluttered
/// at ~60 rad/s whatever the step).
#[inline(always)]
fn connector_load(c: &ConnectorInputs) -> ConnectorLoad {
    let (ra, rb) = (&c.rotation_a, &c.rotation_b);
    let arm_a = ra.column(0) * c.half_length_a_m;
    let arm_b = -rb.column(0) * c.half_length_b_m;
    let pb = c.position_b_m + arm_b;
    let va = c.velocity_a_m_s + c.angular_velocity_world_a_rad_s.cross(&arm_a);
    let vb = c.velocity_b_m_s + c.angular_velocity_world_b_rad_s.cross(&arm_b);
    let d = ra.transpose() * (pb - c.position_a_m - arm_a);
    let dd = ra.transpose() * (vb - va);
    let dphi = ra.transpose() * c.angular_velocity_world_b_rad_s - c.angular_velocity_body_a_rad_s;
    let (k, damping) = (&c.stiffness, &c.damping);
    let f_local =
        Vector3::new(k[0] * d.x + damping[0] * dd.x, k[1] * d.y + damping[1] * dd.y, k[2] * d.z + damping[2] * dd.z);
    // The spring is the gradient of ½ φᵀ K φ (see `rotational_spring_moment`), here in body a's frame; the
    // damper stays per axis of that frame: it only dissipates and is no energy's gradient.
    let spring = spring_moment_with(&c.phi_rad, [k[3], k[4], k[5]], Lanes::splat(0.5), c.spring_coefficient);
    let damper = Vector3::new(damping[3] * dphi.x, damping[4] * dphi.y, damping[5] * dphi.z);
    let force = ra * f_local;
    let moment = ra * (spring + damper);
    ConnectorLoad {
        force_on_a_n: force,
        moment_on_a_n_m: (pb - c.position_a_m).cross(&force) + moment,
        moment_on_b_n_m: (pb - c.position_b_m).cross(&(-force)) - moment,
        tension_n: force.norm(),
    }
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

        // Connectors between neighbours, `LANES` at a time (the last group padded with the last connector,
        // whose copies are not read), added to their bodies in the connectors' order.
        let connectors = self.connectors.len();
        let table = ConnectorTable::new(self, state, &frames);
        for first in (0..connectors).step_by(LANES) {
            let load = connector_load(&table.inputs(first));
            let lane = |v: &Vector3<Lanes>, k: usize| v.map(|x| x.extract(k));
            for k in 0..LANES.min(connectors - first) {
                let (i, j) = (first + k, first + k + 1);
                let f = lane(&load.force_on_a_n, k);
                if let Some(t) = tensions.as_deref_mut() {
                    t[i] = load.tension_n.extract(k);
                }
                add_rows(&mut out[i], 0, &f);
                add_rows(&mut out[i], 3, &lane(&load.moment_on_a_n_m, k));
                add_rows(&mut out[j], 0, &-f);
                add_rows(&mut out[j], 3, &lane(&load.moment_on_b_n_m, k));
            }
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
        let frames: Vec<BodyFrame> = (0..self.len()).map(|k| BodyFrame::at(&self.state, k)).collect();
        let first = i / LANES * LANES;
        let load = connector_load(&ConnectorTable::new(self, &self.state, &frames).inputs(first));
        -load.force_on_a_n.map(|x| x.extract(i - first))
    }
}
