//! The mining pipeline (MODEL.md §2, the paper's §3): lift pipe, buffer and hose as one chain of rigid
//! bodies (6 DOF each) joined by six-spring connectors with the stiffnesses of (14) and
//! stiffness-proportional structural damping. Loads: weight, buoyancy and contents, Morison drag split
//! into normal and tangential parts with normal added mass (15), current from a depth profile, buoyancy
//! modules, and seafloor contact with friction. The top hangs from the ship through a joint that passes
//! force and torsion but no bending moment; the bottom either hangs free or is held at a kinematic point
//! by the same kind of joint.
//!
//! Integration (the decision that makes the project fast): the connectors' axial springs are so stiff
//! (EA/L ≈ 2e8 N/m on ~1 t elements) that an explicit step must stay under ~2 ms, while the motions that
//! matter last seconds. Each step is linearly implicit (Baraff–Witkin backward Euler):
//! (M − dt C − dt² K) Δu = dt F + dt² K u, with K = ∂F/∂x and C = ∂F/∂u block-tridiagonal. K and C are
//! computed by finite differences with a 3-colouring of the chain (every body's load depends only on its
//! neighbours, so 3 × 6 perturbed evaluations give every block) and the matrix is factored only every
//! `solver.pipe_jacobian_refresh_s`; between refreshes each step costs one load evaluation, one
//! block-tridiagonal product and one solve with the stored factors. Using a Jacobian from a slightly
//! different state keeps the method consistent (a W-method) and, as the stiff part is the nearly
//! constant material stiffness, stable.

use nalgebra::{Matrix3, Matrix6, UnitQuaternion, Vector3, Vector6};

use crate::config::{PipeConfig, SystemConfig};
use crate::error::{Error, Result};
use crate::math::{BlockFactorization, BlockTridiagonal};
use crate::physics::ocean::{CurrentProfile, Ocean};

/// What a body of the chain is, for outputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    LiftPipe,
    Buffer,
    Hose,
}

/// Hydrodynamic drag model of a body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Drag {
    /// Morison on a cylinder along the body axis: normal C_d on D L, tangential C_d on π D L.
    Cylinder { diameter_m: f64, cd_normal: f64, cd_tangential: f64 },
    /// A bluff body: C_d A for the relative velocity in any direction.
    Bluff { cd_area_m2: f64 },
}

/// A point load carried by a body (a buoyancy module), `offset_m` along the axis from its centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Attachment {
    pub offset_m: f64,
    pub net_buoyancy_n: f64,
    pub cd_area_m2: f64,
}

/// A rigid body of the chain. Its body x axis points down the chain (from its top joint to its bottom
/// joint), which are `length_m` apart with the centre midway.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    pub part: Part,
    pub length_m: f64,
    /// Structure, contents and attachments, kg.
    pub mass_kg: f64,
    pub added_mass_normal_kg: f64,
    pub added_mass_axial_kg: f64,
    /// About the body x axis and about the two transverse axes (added inertia included), kg m².
    pub inertia_axial_kg_m2: f64,
    pub inertia_transverse_kg_m2: f64,
    /// Weight minus buoyancy of the body itself (attachments apart), N, positive down.
    pub net_weight_n: f64,
    pub drag: Drag,
    pub attachments: Vec<Attachment>,
    /// Radius used for seafloor contact, m.
    pub contact_radius_m: f64,
}

/// Six springs and dampers between the bottom joint of body i and the top joint of body i+1, in the
/// frame of body i: translations (axial, y, z), rotations (torsion, about y, about z).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Connector {
    pub stiffness: [f64; 6],
    pub damping: [f64; 6],
}

/// A joint to a kinematic point: isotropic translational spring and a torsional spring about the body
/// axis; no bending moment unless `bending_n_m_rad` > 0 (a clamp, for tests).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EndJoint {
    pub stiffness_n_m: f64,
    pub damping_n_s_m: f64,
    pub torsion_n_m_rad: f64,
    pub torsion_damping: f64,
    pub bending_n_m_rad: f64,
    /// Orientation of the attached body at which the joint carries no torsion.
    pub reference: UnitQuaternion<f64>,
    pub point_m: Vector3<f64>,
    pub velocity_m_s: Vector3<f64>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct ChainState {
    pub position_m: Vec<Vector3<f64>>,
    pub orientation: Vec<UnitQuaternion<f64>>,
    pub velocity_m_s: Vec<Vector3<f64>>,
    /// Body-frame angular velocities, rad/s.
    pub angular_velocity_rad_s: Vec<Vector3<f64>>,
}

/// Seafloor contact of pipe bodies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactModel {
    pub stiffness_n_m2: f64,
    pub friction_coefficient: f64,
    pub friction_speed_scale_m_s: f64,
}

/// How a chain is stepped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Integrator {
    /// Linearly implicit with a refreshed finite-difference Jacobian (the default): the θ-method on
    /// positions and velocities, linearised about the step's start. `theta` = 1 is backward Euler,
    /// 1/2 the trapezoidal rule.
    LinearlyImplicit { refresh_s: f64, theta: f64 },
    /// Symplectic Euler, for converged small-step references.
    Explicit,
}

impl Integrator {
    /// The default integrator of `[solver]`.
    pub fn from_solver(solver: &crate::config::SolverConfig) -> Self {
        Integrator::LinearlyImplicit { refresh_s: solver.pipe_jacobian_refresh_s, theta: solver.pipe_theta }
    }
}

/// Forces at the joints, for outputs.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct JointForces {
    /// Force the top joint exerts on the ship's hang-off point, N (world).
    pub top_on_ship_n: Vector3<f64>,
    /// Force the chain exerts on its bottom attachment, N (world); zero with a free bottom.
    pub bottom_on_anchor_n: Vector3<f64>,
}

#[derive(Debug, Clone)]
pub struct Chain {
    pub bodies: Vec<Body>,
    pub connectors: Vec<Connector>,
    pub top: EndJoint,
    pub bottom: Option<EndJoint>,
    pub state: ChainState,
    pub ocean: Ocean,
    pub contact: ContactModel,
    pub time_s: f64,
    /// End joints at the end of the last step (the start of the next), top and bottom.
    joint_starts: (Option<EndJoint>, Option<EndJoint>),
    jacobian: Option<StoredJacobian>,
    forces: Vec<Vector6<f64>>,
    /// Loads last evaluated between steps (for the coupling's force and the limits), which the next step
    /// starts from when neither the state nor the end joints changed in between.
    loads_now: Option<LoadsNow>,
    /// Jacobians made so far (for benchmarks and tuning).
    pub jacobian_refreshes: u64,
    /// Steps taken since the chain was made.
    steps_taken: u64,
    /// Velocities at the step's start, kept for the θ-method's move (scratch).
    start_velocities: Vec<Vector3<f64>>,
    start_angular_velocities: Vec<Vector3<f64>>,
}

/// Loads at a state with the end joints as they were, and the tension of every connector.
#[derive(Debug, Clone)]
pub struct LoadsNow {
    state: ChainState,
    top: EndJoint,
    bottom: Option<EndJoint>,
    forces: Vec<Vector6<f64>>,
    pub joints: JointForces,
    /// |force| in connector i (between bodies i and i + 1), N.
    pub connector_tension_n: Vec<f64>,
}

#[derive(Debug, Clone)]
struct StoredJacobian {
    made_at_s: f64,
    dt_s: f64,
    theta: f64,
    /// Body orientations when the Jacobian was made: the step works in frames that turned with the bodies
    /// since then.
    orientations: Vec<UnitQuaternion<f64>>,
    stiffness: BlockTridiagonal,
    factors: BlockFactorization,
}

/// Steps taken with backward Euler after the chain is made, whatever θ is asked for (Rannacher's start of
/// a θ-method): a start from a static shape leaves the stiff springs a little out of balance with the
/// first step's moves, which backward Euler damps at once and θ near ½ rings out over a second at 5 Hz
/// (+-3 kN in the hose force on the miner in the first 0.5 s, against a smooth 0.5 kN converged).
const START_BACKWARD_EULER_STEPS: u64 = 2;

/// The largest pseudo time step τ (s²) of the 3D static solve: past it M/τ is below 1e-3 of the softest
/// stiffness and the pseudo step is Newton's (Newton proper is taken once the stiffness is definite).
const PTC_MAX_TAU_S2: f64 = 1e6;

/// A stored Jacobian is remade early once any body has turned this far since it was made, rad.
const MAX_TURN_SINCE_JACOBIAN_RAD: f64 = 0.05;

/// Geometric and material properties of one pipe as the connectors and bodies need them.
#[derive(Debug, Clone, Copy)]
pub struct PipeSection {
    pub wall_area_m2: f64,
    pub bore_area_m2: f64,
    pub outer_area_m2: f64,
    pub second_moment_m4: f64,
    pub polar_moment_m4: f64,
}

impl PipeSection {
    pub fn new(p: &PipeConfig) -> Self {
        let (o, i) = (p.outer_diameter_m, p.inner_diameter_m);
        let quarter_pi = std::f64::consts::FRAC_PI_4;
        let second = std::f64::consts::PI / 64.0 * (o.powi(4) - i.powi(4));
        PipeSection {
            wall_area_m2: quarter_pi * (o * o - i * i),
            bore_area_m2: quarter_pi * i * i,
            outer_area_m2: quarter_pi * o * o,
            second_moment_m4: second,
            polar_moment_m4: 2.0 * second,
        }
    }
}

/// Element count and length of a pipe: round(length / element length) equal elements, at least one.
pub fn element_layout(p: &PipeConfig) -> (usize, f64) {
    let n = ((p.length_m / p.element_length_m).round() as usize).max(1);
    (n, p.length_m / n as f64)
}

/// The connector of (14) for elements of length `l_m`, with damping β K.
pub fn pipe_connector(p: &PipeConfig, l_m: f64) -> Connector {
    let s = PipeSection::new(p);
    let (e, g) = (p.youngs_modulus_pa, p.shear_modulus_pa);
    let ei = e * s.second_moment_m4;
    let axial = e * s.wall_area_m2 / l_m;
    let shear = match p.connector_shear {
        crate::config::ConnectorShear::Beam => 12.0 * ei / l_m.powi(3),
        crate::config::ConnectorShear::Pinned => axial,
    };
    let stiffness = [
        axial,
        shear,
        shear,
        g * s.polar_moment_m4 / l_m,
        ei / l_m,
        ei / l_m,
    ];
    let damping = stiffness.map(|k| k * p.structural_damping_s);
    Connector { stiffness, damping }
}

/// The elements of a pipe, top to bottom, with its buoyancy modules attached where they sit.
pub fn pipe_bodies(p: &PipeConfig, part: Part, contents_density: f64, water: &Ocean) -> Vec<Body> {
    let s = PipeSection::new(p);
    let (n, l) = element_layout(p);
    let rho_w = water.density_kg_m3;
    let mass = (p.density_kg_m3 * s.wall_area_m2 + contents_density * s.bore_area_m2) * l;
    let displaced = rho_w * s.outer_area_m2 * l;
    let added_normal = p.ca_normal * rho_w * s.outer_area_m2 * l;
    // Torsion: wall and contents turn together (assumption; only the torsional modes' speed depends on it).
    let inertia_axial = (p.density_kg_m3 * s.polar_moment_m4 + contents_density * s.bore_area_m2 * p.inner_diameter_m.powi(2) / 8.0) * l;
    let inertia_transverse = (mass + added_normal) * l * l / 12.0 + 0.5 * inertia_axial;
    let mut bodies: Vec<Body> = (0..n)
        .map(|_| Body {
            part,
            length_m: l,
            mass_kg: mass,
            added_mass_normal_kg: added_normal,
            added_mass_axial_kg: 0.0,
            inertia_axial_kg_m2: inertia_axial,
            inertia_transverse_kg_m2: inertia_transverse,
            net_weight_n: (mass - displaced) * water.gravity_m_s2,
            drag: Drag::Cylinder { diameter_m: p.outer_diameter_m, cd_normal: p.cd_normal, cd_tangential: p.cd_tangential },
            attachments: Vec::new(),
            contact_radius_m: 0.5 * p.outer_diameter_m,
        })
        .collect();
    for m in &p.buoyancy_modules {
        let index = ((m.arc_length_m / l).floor() as usize).min(n - 1);
        let offset = m.arc_length_m - (index as f64 + 0.5) * l;
        let b = &mut bodies[index];
        // The module's mass rides with the element; its weight is inside its net buoyancy.
        b.mass_kg += m.mass_kg;
        b.added_mass_normal_kg += m.added_mass_kg;
        b.added_mass_axial_kg += m.added_mass_kg;
        b.inertia_transverse_kg_m2 += (m.mass_kg + m.added_mass_kg) * offset * offset;
        b.attachments.push(Attachment { offset_m: offset, net_buoyancy_n: m.net_buoyancy_n, cd_area_m2: m.cd * m.drag_area_m2 });
    }
    bodies
}

/// Moves one generalized coordinate (or velocity) of body `i` by `eps`; rotations in the body frame,
/// as the integrator and Newton's updates apply them.
fn perturb(s: &mut ChainState, i: usize, dof: usize, eps: f64, velocity: bool) {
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
        s.orientation[i] = s.orientation[i] * UnitQuaternion::from_scaled_axis(w);
    }
}

/// Rotation vector of `q`, precise for small angles (nalgebra's goes through acos of the scalar part,
/// which leaves ~3e-8 rad of noise near identity: the size of the finite-difference perturbations).
pub fn rotation_vector(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let (w, v) = if q.w < 0.0 { (-q.w, -q.imag()) } else { (q.w, q.imag()) };
    let s = v.norm();
    // Connector angles are mostly tiny: atan(x)/x = 1 − x²/3 + x⁴/5 is exact to 1e-17 for x < 1e-3.
    let x = s / w;
    if x < 1e-3 {
        let x2 = x * x;
        return v * (2.0 / w * (1.0 - x2 / 3.0 + x2 * x2 / 5.0));
    }
    v * (2.0 * s.atan2(w) / s)
}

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
fn rotational_spring_moment_first_frame(phi: &Vector3<f64>, k: [f64; 3]) -> Vector3<f64> {
    spring_moment(phi, k, 0.5)
}

/// K φ + h φ × K φ + c φ × (φ × K φ): J_r⁻ᵀ(φ) K φ for h = −½, J_l⁻ᵀ(φ) K φ = J_r⁻ᵀ(−φ) K φ for h = +½.
fn spring_moment(phi: &Vector3<f64>, k: [f64; 3], h: f64) -> Vector3<f64> {
    let kphi = Vector3::new(k[0] * phi.x, k[1] * phi.y, k[2] * phi.z);
    let t2 = phi.norm_squared();
    // c = 1/12 + θ²/720 + θ⁴/30240 + O(θ⁶) (from the Laurent series of cot(θ/2)); the closed form loses
    // digits to cancellation below θ ~ 0.1, where the series' next term is below 1e-12 of c.
    let c = if t2 < 1e-2 {
        1.0 / 12.0 + t2 * (1.0 / 720.0 + t2 / 30240.0)
    } else {
        let t = t2.sqrt();
        1.0 / t2 - (1.0 + t.cos()) / (2.0 * t * t.sin())
    };
    let cross = phi.cross(&kphi);
    kphi + cross * h + phi.cross(&cross) * c
}

fn axis(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    q * Vector3::x()
}

/// Rotation taking body x onto world -z (a pipe hanging straight down).
pub fn hanging_orientation() -> UnitQuaternion<f64> {
    UnitQuaternion::rotation_between(&Vector3::x(), &(-Vector3::z())).expect("not antiparallel")
}

impl Chain {
    /// A chain hanging straight down from `top_point` (each body's top at the previous one's bottom).
    pub fn hanging(
        bodies: Vec<Body>,
        connectors: Vec<Connector>,
        top: EndJoint,
        ocean: Ocean,
        contact: ContactModel,
    ) -> Self {
        let q = hanging_orientation();
        let mut position = Vec::with_capacity(bodies.len());
        let mut z = top.point_m;
        for b in &bodies {
            position.push(z - Vector3::z() * (0.5 * b.length_m));
            z -= Vector3::z() * b.length_m;
        }
        let n = bodies.len();
        let state = ChainState {
            position_m: position,
            orientation: vec![q; n],
            velocity_m_s: vec![Vector3::zeros(); n],
            angular_velocity_rad_s: vec![Vector3::zeros(); n],
        };
        Chain {
            bodies,
            connectors,
            top,
            bottom: None,
            state,
            ocean,
            contact,
            time_s: 0.0,
            joint_starts: (None, None),
            loads_now: None,
            jacobian_refreshes: 0,
            steps_taken: 0,
            start_velocities: Vec::new(),
            start_angular_velocities: Vec::new(),
            jacobian: None,
            forces: vec![Vector6::zeros(); n],
        }
    }

    pub fn len(&self) -> usize {
        self.bodies.len()
    }

    pub fn is_empty(&self) -> bool {
        self.bodies.is_empty()
    }

    pub fn top_point(&self, i: usize) -> Vector3<f64> {
        self.state.position_m[i] - axis(&self.state.orientation[i]) * (0.5 * self.bodies[i].length_m)
    }

    pub fn bottom_point(&self, i: usize) -> Vector3<f64> {
        self.state.position_m[i] + axis(&self.state.orientation[i]) * (0.5 * self.bodies[i].length_m)
    }

    /// Tangent stiffness ∂F/∂x at the current state (finite differences), for modal analysis and tests.
    pub fn stiffness_matrix(&self) -> BlockTridiagonal {
        self.finite_difference_jacobian(false)
    }

    /// Mass matrix blocks (added mass included) at the current state.
    pub fn mass_matrix(&self) -> Vec<Matrix6<f64>> {
        (0..self.len()).map(|i| self.mass_block(i)).collect()
    }

    /// Turns the chain, its end joints (points, velocities and torsion references) and the current by
    /// `angle_rad` about the vertical through `pivot_m`. A static shape stays static, since gravity and
    /// buoyancy are vertical and the seafloor is flat; body-frame angular velocities are unchanged.
    pub fn turn_about_vertical(&mut self, pivot_m: Vector3<f64>, angle_rad: f64) {
        let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), angle_rad);
        for i in 0..self.len() {
            self.state.position_m[i] = pivot_m + turn * (self.state.position_m[i] - pivot_m);
            self.state.orientation[i] = turn * self.state.orientation[i];
            self.state.velocity_m_s[i] = turn * self.state.velocity_m_s[i];
        }
        for joint in std::iter::once(&mut self.top).chain(self.bottom.as_mut()) {
            joint.point_m = pivot_m + turn * (joint.point_m - pivot_m);
            joint.velocity_m_s = turn * joint.velocity_m_s;
            joint.reference = turn * joint.reference;
        }
        self.ocean.current = self.ocean.current.turned(angle_rad);
        self.invalidate_jacobian();
    }

    /// Forgets the stored Jacobian (after the state or the model was changed by hand).
    pub fn invalidate_jacobian(&mut self) {
        self.jacobian = None;
        self.joint_starts = (None, None);
        self.loads_now = None;
    }

    /// Mass matrix block of body i: translational (world) and rotational (body) parts.
    fn mass_block(&self, i: usize) -> Matrix6<f64> {
        let b = &self.bodies[i];
        let a = axis(&self.state.orientation[i]);
        let aat = a * a.transpose();
        let trans = Matrix3::identity() * (b.mass_kg + b.added_mass_normal_kg) + aat * (b.added_mass_axial_kg - b.added_mass_normal_kg);
        let mut m = Matrix6::zeros();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&trans);
        m[(3, 3)] = b.inertia_axial_kg_m2;
        m[(4, 4)] = b.inertia_transverse_kg_m2;
        m[(5, 5)] = b.inertia_transverse_kg_m2;
        m
    }

    /// Generalized loads [force (world); moment (body)] on every body, gyroscopic terms included.
    fn assemble(&self, state: &ChainState, out: &mut [Vector6<f64>]) -> JointForces {
        self.assemble_with_tensions(state, out, None)
    }

    /// [`Self::assemble`], also writing each connector's tension into `tensions`.
    fn assemble_with_tensions(&self, state: &ChainState, out: &mut [Vector6<f64>], mut tensions: Option<&mut Vec<f64>>) -> JointForces {
        let n = self.bodies.len();
        let rho = self.ocean.density_kg_m3;
        let rotations: Vec<Matrix3<f64>> = state.orientation.iter().map(|q| *q.to_rotation_matrix().matrix()).collect();
        let mut force = vec![Vector3::zeros(); n];
        let mut moment = vec![Vector3::zeros(); n]; // world frame, about the body centre
        let point_velocity = |i: usize, r_world: &Vector3<f64>| {
            state.velocity_m_s[i] + (rotations[i] * state.angular_velocity_rad_s[i]).cross(r_world)
        };

        for i in 0..n {
            let b = &self.bodies[i];
            let x = &state.position_m[i];
            let v = &state.velocity_m_s[i];
            let a = rotations[i].column(0).into_owned();
            force[i].z -= b.net_weight_n;
            let relative = self.ocean.current.at(x.z) - v;
            match b.drag {
                Drag::Cylinder { diameter_m, cd_normal, cd_tangential } => {
                    let along = a * relative.dot(&a);
                    let normal = relative - along;
                    let half_rho_l = 0.5 * rho * b.length_m;
                    force[i] += normal * (half_rho_l * cd_normal * diameter_m * normal.norm());
                    force[i] += along * (half_rho_l * cd_tangential * std::f64::consts::PI * diameter_m * along.norm());
                }
                Drag::Bluff { cd_area_m2 } => {
                    force[i] += relative * (0.5 * rho * cd_area_m2 * relative.norm());
                }
            }
            for att in &b.attachments {
                let r = a * att.offset_m;
                let p = x + r;
                let rel = self.ocean.current.at(p.z) - point_velocity(i, &r);
                let f = Vector3::z() * att.net_buoyancy_n + rel * (0.5 * rho * att.cd_area_m2 * rel.norm());
                force[i] += f;
                moment[i] += r.cross(&f);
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
                        let friction = -vh * (self.contact.friction_coefficient * normal / (vh.norm_squared() + s * s).sqrt());
                        let f = Vector3::z() * normal + friction;
                        force[i] += f;
                        moment[i] += r.cross(&f);
                    }
                }
            }
        }

        // Connectors between neighbours.
        for i in 0..self.connectors.len() {
            let j = i + 1;
            let (f, m, pb) = self.connector_load(state, &rotations[i], &rotations[j], i);
            if let Some(t) = tensions.as_deref_mut() {
                t[i] = f.norm();
            }
            force[i] += f;
            // Both halves act at the lower joint point: with the spring held in body i's frame, the force
            // on i at its own end would leave a net moment d × f in every sheared connector (angular
            // momentum not conserved, and a towed pipe fluttered at ~60 rad/s whatever the step).
            moment[i] += (pb - state.position_m[i]).cross(&f) + m;
            force[j] -= f;
            moment[j] += (pb - state.position_m[j]).cross(&(-f)) - m;
        }

        // End joints: translation and torsion, no bending moment.
        let mut joints = JointForces::default();
        let end_joint = |joint: &EndJoint, i: usize, arm: Vector3<f64>, force: &mut Vector3<f64>, moment: &mut Vector3<f64>| {
            let p = state.position_m[i] + arm;
            let vp = point_velocity(i, &arm);
            let f = -(p - joint.point_m) * joint.stiffness_n_m - (vp - joint.velocity_m_s) * joint.damping_n_s_m;
            let phi = rotation_vector(&(joint.reference.inverse() * state.orientation[i]));
            let w = state.angular_velocity_rad_s[i];
            // The torsion (and any bending) spring as the gradient of ½ φᵀ K φ, φ = log(reference⁻¹ q): on
            // the body, in its frame, −J_r⁻ᵀ(φ) K φ (see `rotational_spring_moment`); the damper per axis.
            let spring = rotational_spring_moment(&phi, [joint.torsion_n_m_rad, joint.bending_n_m_rad, joint.bending_n_m_rad]);
            let m_body = -spring - Vector3::new(joint.torsion_damping * w.x, 0.0, 0.0);
            let m = rotations[i] * m_body;
            *force += f;
            *moment += arm.cross(&f) + m;
            -f
        };
        let top_arm = -rotations[0].column(0) * (0.5 * self.bodies[0].length_m);
        joints.top_on_ship_n = end_joint(&self.top, 0, top_arm, &mut force[0], &mut moment[0]);
        if let Some(bottom) = &self.bottom {
            let last = n - 1;
            let arm = rotations[last].column(0) * (0.5 * self.bodies[last].length_m);
            joints.bottom_on_anchor_n = end_joint(bottom, last, arm, &mut force[last], &mut moment[last]);
        }

        for i in 0..n {
            let b = &self.bodies[i];
            let w = state.angular_velocity_rad_s[i];
            let inertia = Vector3::new(b.inertia_axial_kg_m2, b.inertia_transverse_kg_m2, b.inertia_transverse_kg_m2);
            let gyro = -w.cross(&inertia.component_mul(&w));
            let body_moment = rotations[i].transpose() * moment[i] + gyro;
            out[i] = Vector6::new(force[i].x, force[i].y, force[i].z, body_moment.x, body_moment.y, body_moment.z);
        }
        joints
    }

    /// Loads at the current state and end joints, evaluated once and kept until the state or the end
    /// joints change; the next step reuses them when it starts from exactly this state.
    pub fn loads_now(&mut self) -> &LoadsNow {
        let fresh = self.loads_now.as_ref().is_some_and(|c| c.state == self.state && c.top == self.top && c.bottom == self.bottom);
        if !fresh {
            let mut forces = vec![Vector6::zeros(); self.len()];
            let mut tensions = vec![0.0; self.connectors.len()];
            let joints = self.assemble_with_tensions(&self.state, &mut forces, Some(&mut tensions));
            self.loads_now = Some(LoadsNow {
                state: self.state.clone(),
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
        let rotation = |b: usize| *self.state.orientation[b].to_rotation_matrix().matrix();
        -self.connector_load(&self.state, &rotation(i), &rotation(i + 1), i).0
    }

    /// Force (on body i, world), moment (on body i, world) and the lower joint point of connector i:
    /// the six springs and dampers in body i's frame.
    fn connector_load(
        &self,
        state: &ChainState,
        ra: &Matrix3<f64>,
        rb: &Matrix3<f64>,
        i: usize,
    ) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let j = i + 1;
        let arm_a = ra.column(0) * (0.5 * self.bodies[i].length_m);
        let arm_b = -rb.column(0) * (0.5 * self.bodies[j].length_m);
        let pb = state.position_m[j] + arm_b;
        let va = state.velocity_m_s[i] + (ra * state.angular_velocity_rad_s[i]).cross(&arm_a);
        let vb = state.velocity_m_s[j] + (rb * state.angular_velocity_rad_s[j]).cross(&arm_b);
        let d = ra.transpose() * (pb - state.position_m[i] - arm_a);
        let dd = ra.transpose() * (vb - va);
        let phi = rotation_vector(&(state.orientation[i].inverse() * state.orientation[j]));
        let dphi = ra.transpose() * (rb * state.angular_velocity_rad_s[j]) - state.angular_velocity_rad_s[i];
        let (k, c) = (&self.connectors[i].stiffness, &self.connectors[i].damping);
        let f_local = Vector3::new(k[0] * d.x + c[0] * dd.x, k[1] * d.y + c[1] * dd.y, k[2] * d.z + c[2] * dd.z);
        // The spring is the gradient of ½ φᵀ K φ (see `rotational_spring_moment`), here in body i's frame; the
        // damper stays per axis of that frame: it only dissipates and is no energy's gradient.
        let spring = rotational_spring_moment_first_frame(&phi, [k[3], k[4], k[5]]);
        let damper = Vector3::new(c[3] * dphi.x, c[4] * dphi.y, c[5] * dphi.z);
        (ra * f_local, ra * (spring + damper), pb)
    }

    /// ∂F/∂x (velocity = false) or ∂F/∂u (true) by central differences over a 3-colouring.
    ///
    /// Central, with perturbations of 1e-4 m and 1e-5 rad: the connectors' 1e8–1e9 N/m springs turn the
    /// round-off of 10³ m coordinates into force noise that a 1e-6 m forward difference divides up to
    /// ~10 N/m per entry — as much as the whole pipe's bending stiffness — while central differences keep
    /// the truncation error of the larger step second order.
    fn finite_difference_jacobian(&self, velocity: bool) -> BlockTridiagonal {
        self.difference_jacobian(velocity, true)
    }

    /// As [`Self::finite_difference_jacobian`], central or (half the evaluations, first-order error in
    /// the perturbation) forward; the time step only needs a matrix close to the Jacobian.
    fn difference_jacobian(&self, velocity: bool, central: bool) -> BlockTridiagonal {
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

    fn refresh_jacobian(&mut self, dt_s: f64, theta: f64) -> Result<()> {
        self.jacobian_refreshes += 1;
        let stiffness = self.difference_jacobian(false, false);
        let damping = self.difference_jacobian(true, false);
        let n = self.len();
        let (h, h2) = (theta * dt_s, theta * theta * dt_s * dt_s);
        let mut system = BlockTridiagonal::zeros(n);
        for i in 0..n {
            system.diag[i] = self.mass_block(i) - damping.diag[i] * h - stiffness.diag[i] * h2;
            system.lower[i] = -damping.lower[i] * h - stiffness.lower[i] * h2;
            system.upper[i] = -damping.upper[i] * h - stiffness.upper[i] * h2;
        }
        let factors = system
            .factor()
            .ok_or_else(|| Error::Simulation(format!("pipe: the implicit step matrix is singular at t = {:.3} s", self.time_s)))?;
        self.jacobian = Some(StoredJacobian {
            made_at_s: self.time_s,
            dt_s,
            theta,
            orientations: self.state.orientation.clone(),
            stiffness,
            factors,
        });
        Ok(())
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
        let reusable = self.loads_now.take().filter(|c| c.state == self.state && c.top == self.top && c.bottom == self.bottom);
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
                ((e.point_m - s.point_m) * s.stiffness_n_m + (e.velocity_m_s - s.velocity_m_s) * s.damping_n_s_m) * theta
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
    fn advance(&mut self, dt_s: f64, integrator: Integrator, forces: &[Vector6<f64>]) -> Result<()> {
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
                let stale = match &self.jacobian {
                    None => true,
                    Some(j) => j.dt_s != dt_s || j.theta != theta || self.time_s - j.made_at_s >= refresh_s - 1e-9 || self.turned_too_far(j),
                };
                if stale {
                    self.refresh_jacobian(dt_s, theta)?;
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
            let turn = UnitQuaternion::from_scaled_axis(w * dt_s);
            s.orientation[i] = UnitQuaternion::new_normalize(s.orientation[i].into_inner() * turn.into_inner());
        }
        Ok(())
    }

    /// Adds the load change that moving an end joint's point makes on its body, `top` and `bottom` the
    /// force changes at the joints, N (with the moment about the body's centre).
    fn add_joint_motion(&self, forces: &mut [Vector6<f64>], top: Vector3<f64>, bottom: Option<Vector3<f64>>) {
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

    fn turned_too_far(&self, j: &StoredJacobian) -> bool {
        // angle > θ ⇔ |⟨a, b⟩| < cos(θ/2), without a trigonometric call per body and step. In mode I the
        // hose's sag below the heaving buffer sets this off about every 1.4 s; a looser 0.1 rad let the
        // hose's tension run away in the turn.
        let limit = (0.5 * MAX_TURN_SINCE_JACOBIAN_RAD).cos();
        j.orientations.iter().zip(&self.state.orientation).any(|(a, b)| a.coords.dot(&b.coords).abs() < limit)
    }

    /// The linearised backward-Euler velocity update (M − dt C − dt² K) Δu = dt F + dt² K u with the stored
    /// matrix, applied in frames that turned with each body since the matrix was made: the connectors'
    /// stiff axial springs turn with the pipe, and held in world axes a tilt of a few milliradians would
    /// leave a share of them explicit. Body-frame moments and angular velocities turn with their bodies
    /// already.
    fn implicit_velocities(&mut self, dt_s: f64, theta: f64, start_forces: &[Vector6<f64>]) {
        let n = self.len();
        let jac = self.jacobian.as_ref().expect("made before");
        let turns: Vec<Matrix3<f64>> = jac
            .orientations
            .iter()
            .zip(&self.state.orientation)
            .map(|(then, now)| *(now * then.inverse()).to_rotation_matrix().matrix())
            .collect();
        let to_local = |i: usize, v: &Vector6<f64>| {
            let t = turns[i].transpose() * v.fixed_rows::<3>(0);
            Vector6::new(t.x, t.y, t.z, v[3], v[4], v[5])
        };
        let u_local: Vec<Vector6<f64>> = (0..n)
            .map(|i| {
                let (v, w) = (self.state.velocity_m_s[i], self.state.angular_velocity_rad_s[i]);
                to_local(i, &Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z))
            })
            .collect();
        let mut ku = vec![Vector6::zeros(); n];
        jac.stiffness.mul_vec(&u_local, &mut ku);
        let mut delta: Vec<Vector6<f64>> = (0..n).map(|i| to_local(i, &start_forces[i]) * dt_s + ku[i] * (theta * dt_s * dt_s)).collect();
        jac.factors.solve_in_place(&mut delta);
        for (i, d) in delta.iter().enumerate() {
            let t = turns[i] * d.fixed_rows::<3>(0);
            self.apply_velocity_change(i, &Vector6::new(t.x, t.y, t.z, d[3], d[4], d[5]));
        }
    }

    fn apply_velocity_change(&mut self, i: usize, du: &Vector6<f64>) {
        self.state.velocity_m_s[i] += du.fixed_rows::<3>(0);
        self.state.angular_velocity_rad_s[i] += du.fixed_rows::<3>(3);
    }

    fn check_finite(&self) -> Result<()> {
        for (i, (x, v)) in self.state.position_m.iter().zip(&self.state.velocity_m_s).enumerate() {
            let w = &self.state.angular_velocity_rad_s[i];
            let bad = !x.iter().chain(v.iter()).chain(w.iter()).all(|c| c.is_finite());
            // A pipe element at 30 m/s or spinning at 50 rad/s has left the model's domain.
            if bad || v.norm() > 30.0 || w.norm() > 50.0 {
                return Err(Error::Simulation(format!(
                    "pipe body {i} ({:?}) blew up at t = {:.3} s: position {:?} m, velocity {:?} m/s",
                    self.bodies[i].part,
                    self.time_s,
                    x.as_slice(),
                    v.as_slice()
                )));
            }
        }
        Ok(())
    }

    /// Stops every body, and gives the body lengths and the size of a displacement the static solves
    /// measure steps with: translations in m, rotations as the displacement they give at the body's ends.
    fn at_rest_for_static(&mut self) -> (Vec<f64>, impl Fn(&[Vector6<f64>]) -> f64) {
        for s in [&mut self.state.velocity_m_s, &mut self.state.angular_velocity_rad_s] {
            s.iter_mut().for_each(|v| *v = Vector3::zeros());
        }
        let lengths: Vec<f64> = self.bodies.iter().map(|b| b.length_m.max(1e-3)).collect();
        let halves: Vec<f64> = lengths.iter().map(|l| 0.5 * l).collect();
        let size = move |dx: &[Vector6<f64>]| {
            dx.iter()
                .zip(&halves)
                .map(|(d, h)| d.fixed_rows::<3>(0).norm_squared() + d.fixed_rows::<3>(3).norm_squared() * h * h)
                .sum::<f64>()
                .sqrt()
        };
        (lengths, size)
    }

    /// Newton's method on the static balance F(x) = 0 at rest (current drag included), from the present
    /// shape, damped by Deuflhard's natural monotonicity test: a step λΔx is kept when the simplified
    /// Newton correction at the new point (same factors) is smaller than (1 − λ/2) of Δx. A residual test
    /// would refuse good steps: the stiff axial and shear springs turn the second-order gap that any
    /// rotation opens at a joint into forces far above the soft bending balance being sought.
    /// Returns the iterations used.
    pub fn solve_static(&mut self, max_iterations: usize) -> Result<usize> {
        let n = self.len();
        let (lengths, size) = self.at_rest_for_static();
        let mut f = vec![Vector6::zeros(); n];
        let mut lambda: f64 = 1.0;
        let mut last_size = f64::INFINITY;
        for iteration in 1..=max_iterations {
            self.assemble(&self.state, &mut f);
            let k = self.finite_difference_jacobian(false);
            let factors = k
                .factor()
                .ok_or_else(|| Error::Simulation("pipe: the static stiffness matrix is singular".into()))?;
            let mut dx: Vec<Vector6<f64>> = f.iter().map(|v| -v).collect();
            factors.solve_in_place(&mut dx);
            let dx_size = size(&dx);
            if dx_size < 1e-9 * (1.0 + lengths.iter().sum::<f64>()) {
                self.jacobian = None;
                return Ok(iteration);
            }
            let start = self.state.clone();
            lambda = (lambda * 2.0).min(1.0);
            loop {
                self.state = start.clone();
                self.apply_displacement(&dx, lambda);
                self.assemble(&self.state, &mut f);
                let mut simplified: Vec<Vector6<f64>> = f.iter().map(|v| -v).collect();
                factors.solve_in_place(&mut simplified);
                if size(&simplified) <= (1.0 - 0.5 * lambda) * dx_size || lambda < 1e-4 {
                    break;
                }
                lambda *= 0.5;
            }
            last_size = dx_size;
        }
        Err(Error::Simulation(format!(
            "pipe: the static shape did not converge in {max_iterations} Newton iterations (last step {last_size:.3e} m)"
        )))
    }

    /// The static balance by pseudo-transient continuation: (D/τ + S) Δx = F with S = −∂F/∂x the static
    /// stiffness and D the mass blocks of the bodies from `shifted_from` on (where the unstable
    /// directions are; 0 for all). Where S is indefinite (near the in-plane shape, a saddle of the
    /// model: the hose's arch swings sideways at 0.12 1/s; rust_core/tests/static_3d.rs) τ (s²) is kept
    /// small enough that D/τ + S is positive definite, checked by the inertia of its block
    /// factorization: the step is then a heavily damped implicit time step, which moves downhill in
    /// energy off the saddle towards a stable shape, where Newton's step would go to the saddle. τ
    /// doubles on every accepted step, so once S is definite (near a stable shape) the step becomes
    /// Newton's. The merit is the next pseudo step with the same matrix. Converged when the Newton
    /// correction |S⁻¹F| is below the tolerance, whatever S's inertia, so a problem that keeps the
    /// shape exactly in a plane of symmetry finds its in-plane equilibrium too. Returns the iterations.
    pub fn solve_static_pseudo_transient(&mut self, max_iterations: usize, shifted_from: usize) -> Result<usize> {
        let n = self.len();
        let (lengths, size) = self.at_rest_for_static();
        let tolerance = 1e-9 * (1.0 + lengths.iter().sum::<f64>());
        let mut f = vec![Vector6::zeros(); n];
        self.assemble(&self.state, &mut f);
        // τ = 1 s² starts well inside the positive-definite range of the unstable swing
        // (τ < 1 / 0.12² s²) and is a relaxation time of seconds for the soft lateral modes.
        let mut tau: f64 = 1.0;
        let mut last_size = f64::INFINITY;
        let solve = |factors: &crate::math::BlockFactorization, f: &[Vector6<f64>]| {
            let mut c = f.to_vec();
            factors.solve_in_place(&mut c);
            c
        };
        // The stiffness and its factors at the present state, remade after each accepted step only: a
        // rejected step returns to the same state. Forward differences (half the evaluations of
        // central ones): the pseudo step needs a matrix close to the stiffness, and the convergence
        // test a correction of the right size, not Newton's quadratic rate.
        let mut at_state: Option<(BlockTridiagonal, bool)> = None;
        for iteration in 1..=max_iterations {
            if at_state.is_none() {
                let mut stiffness = self.difference_jacobian(false, false);
                for i in 0..n {
                    stiffness.diag[i] = -stiffness.diag[i];
                    stiffness.lower[i] = -stiffness.lower[i];
                    stiffness.upper[i] = -stiffness.upper[i];
                }
                let mut definite = false;
                if let Some((newton_factors, negatives)) = stiffness.factor_with_inertia() {
                    definite = negatives == 0;
                    last_size = size(&solve(&newton_factors, &f));
                    if last_size < tolerance {
                        self.jacobian = None;
                        return Ok(iteration);
                    }
                }
                at_state = Some((stiffness, definite));
            }
            let (stiffness, definite) = at_state.as_ref().expect("made above");
            let definite = *definite;
            let factors = loop {
                let mut a = stiffness.clone();
                for i in shifted_from..n {
                    a.diag[i] += self.mass_block(i) / tau;
                }
                match a.factor_with_inertia() {
                    Some((factors, 0)) => break factors,
                    _ if tau > 1e-8 => tau *= 0.25,
                    _ => return Err(Error::Simulation("pipe: the 3D static solve found no positive-definite pseudo-transient step".into())),
                }
            };
            let dx = solve(&factors, &f);
            let d_size = size(&dx);
            let start = self.state.clone();
            self.apply_displacement(&dx, 1.0);
            let mut trial = vec![Vector6::zeros(); n];
            self.assemble(&self.state, &mut trial);
            // The next pseudo step with the same matrix as the merit. Off a stable shape (S indefinite)
            // it may grow (walking off the saddle), to at most twice this step; where S is definite
            // it must shrink (else the linearisation no longer holds: back, and a quarter of τ).
            let growth = if definite { 1.0 } else { 2.0 };
            if size(&solve(&factors, &trial)) > growth * d_size {
                self.state = start;
                tau *= 0.25;
            } else {
                f = trial;
                at_state = None;
                tau = (tau * 2.0).min(PTC_MAX_TAU_S2);
            }
        }
        Err(Error::Simulation(format!(
            "pipe: the 3D static shape did not converge in {max_iterations} pseudo-transient iterations (last Newton correction {last_size:.3e} m)"
        )))
    }

    fn apply_displacement(&mut self, dx: &[Vector6<f64>], fraction: f64) {
        for (i, d) in dx.iter().enumerate() {
            self.state.position_m[i] += d.fixed_rows::<3>(0) * fraction;
            let w: Vector3<f64> = d.fixed_rows::<3>(3) * fraction;
            self.state.orientation[i] = self.state.orientation[i] * UnitQuaternion::from_scaled_axis(w);
        }
    }
}

/// The ship + lift pipe + buffer (+ hose) chain of the configuration, as built for a scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PipelineLayout {
    pub lift_elements: usize,
    pub buffer_index: usize,
    pub hose_elements: usize,
}

/// Builds the pipeline chain hanging straight from the ship at `ship_point`; with `hose` the hose follows
/// the buffer. The shape is a straight drop: call [`place_hose`] and [`Chain::solve_static`] next.
pub fn build_pipeline(config: &SystemConfig, ship_point: Vector3<f64>, current: CurrentProfile, hose: bool) -> (Chain, PipelineLayout) {
    let ocean = Ocean {
        density_kg_m3: config.water.density_kg_m3,
        gravity_m_s2: config.water.gravity_m_s2,
        depth_m: config.water.depth_m,
        current,
    };
    let contents = config.contents.density_kg_m3;
    let mut bodies = pipe_bodies(&config.lift_pipe, Part::LiftPipe, contents, &ocean);
    let (lift_n, lift_l) = element_layout(&config.lift_pipe);
    let lift_connector = pipe_connector(&config.lift_pipe, lift_l);
    let mut connectors = vec![lift_connector; lift_n];
    let b = &config.buffer;
    let rho = ocean.density_kg_m3;
    let radius = (b.volume_m3 / (std::f64::consts::PI * b.height_m)).sqrt();
    let added = b.added_mass_coefficient * rho * b.volume_m3;
    bodies.push(Body {
        part: Part::Buffer,
        length_m: b.height_m,
        mass_kg: b.mass_kg,
        added_mass_normal_kg: added,
        added_mass_axial_kg: added,
        // Assumption: a solid cylinder of the buffer's volume and height.
        inertia_axial_kg_m2: 0.5 * b.mass_kg * radius * radius,
        inertia_transverse_kg_m2: (b.mass_kg + added) * (3.0 * radius * radius + b.height_m * b.height_m) / 12.0,
        net_weight_n: (b.mass_kg - rho * b.volume_m3) * ocean.gravity_m_s2,
        drag: Drag::Bluff { cd_area_m2: b.cd * b.drag_area_m2 },
        attachments: Vec::new(),
        contact_radius_m: radius,
    });
    let buffer_index = lift_n;
    let mut hose_n = 0;
    if hose {
        let (n, l) = element_layout(&config.hose);
        hose_n = n;
        connectors.push(pipe_connector(&config.hose, l));
        bodies.extend(pipe_bodies(&config.hose, Part::Hose, contents, &ocean));
        connectors.extend(std::iter::repeat(pipe_connector(&config.hose, l)).take(n - 1));
    }
    // The hang-off's translational spring stands for the first element's elasticity (so N springs for N
    // elements); it carries no damper, as the ship's gimbal is rigid and undamped.
    let top = EndJoint {
        stiffness_n_m: lift_connector.stiffness[0],
        damping_n_s_m: 0.0,
        torsion_n_m_rad: lift_connector.stiffness[3],
        torsion_damping: lift_connector.damping[3],
        bending_n_m_rad: 0.0,
        reference: hanging_orientation(),
        point_m: ship_point,
        velocity_m_s: Vector3::zeros(),
    };
    let contact = ContactModel {
        stiffness_n_m2: config.pipe_contact.stiffness_n_m2,
        friction_coefficient: config.pipe_contact.friction_coefficient,
        friction_speed_scale_m_s: config.pipe_contact.friction_speed_scale_m_s,
    };
    let chain = Chain::hanging(bodies, connectors, top, ocean, contact);
    (chain, PipelineLayout { lift_elements: lift_n, buffer_index, hose_elements: hose_n })
}

/// Shape of an inextensible, bending-free cable of weight `w_n_m` per metre (positive down) with point
/// forces `lifts` = (arc length from the top, upward force) hanging from `top` to `bottom`: the starting
/// guess for the hose's static solve. Returns points at arc lengths `0, l, 2l, … L` from the top.
pub fn cable_shape(top: Vector3<f64>, bottom: Vector3<f64>, length_m: f64, w_n_m: f64, lifts: &[(f64, f64)], segments: usize) -> Result<CableShape> {
    let span = bottom - top;
    let horizontal = Vector3::new(span.x, span.y, 0.0);
    let h_dist = horizontal.norm();
    if span.norm() >= length_m {
        return Err(Error::Simulation(format!(
            "the hose ({length_m} m) cannot reach its lower end {:.1} m from the buffer",
            span.norm()
        )));
    }
    let e_h = if h_dist > 1e-9 { horizontal / h_dist } else { Vector3::x() };
    let rise = -span.z; // the top is this far above the bottom
    let steps = 4 * segments.max(50);
    let ds = length_m / steps as f64;
    // Integrate from the bottom (s = 0) up: dT/ds = w (vertical), T jumps by -lift at a module.
    let shoot = |h: f64, v: f64, record: bool| {
        let mut tension = (h, v);
        let mut pos = (0.0f64, 0.0f64);
        let mut path = if record { vec![(0.0, 0.0, h.hypot(v))] } else { Vec::new() };
        let mut lifts_from_bottom: Vec<(f64, f64)> = lifts.iter().map(|(a, f)| (length_m - a, *f)).collect();
        lifts_from_bottom.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut next = 0;
        for k in 0..steps {
            let s0 = k as f64 * ds;
            while next < lifts_from_bottom.len() && lifts_from_bottom[next].0 < s0 + 0.5 * ds {
                tension.1 -= lifts_from_bottom[next].1;
                next += 1;
            }
            let mid_tz = tension.1 + 0.5 * w_n_m * ds;
            let norm = tension.0.hypot(mid_tz).max(1e-9);
            pos.0 += ds * tension.0 / norm;
            pos.1 += ds * mid_tz / norm;
            tension.1 += w_n_m * ds;
            if record {
                path.push((pos.0, pos.1, tension.0.hypot(tension.1)));
            }
        }
        (pos, path)
    };
    let miss = |h: f64, v: f64| {
        let (p, _) = shoot(h, v, false);
        (p.0 - h_dist, p.1 - rise)
    };
    // Coarse search, then Newton on (H, V).
    let weight = w_n_m.abs().max(1.0) * length_m;
    let mut best = (0.01 * weight, 0.0, f64::INFINITY);
    for hi in 0..40 {
        let h = weight * 1e-4 * (1e4f64).powf(hi as f64 / 39.0);
        for vi in 0..41 {
            let v = weight * (-1.0 + 3.0 * vi as f64 / 40.0);
            let (ex, ez) = miss(h, v);
            let e = ex.hypot(ez);
            if e < best.2 {
                best = (h, v, e);
            }
        }
    }
    let (mut h, mut v) = (best.0, best.1);
    for _ in 0..100 {
        let (ex, ez) = miss(h, v);
        if ex.hypot(ez) < 1e-6 * length_m {
            break;
        }
        let dh = 1e-6 * h.max(1.0);
        let dv = 1e-6 * weight;
        let (exh, ezh) = miss(h + dh, v);
        let (exv, ezv) = miss(h, v + dv);
        let (a, b, c, d) = ((exh - ex) / dh, (exv - ex) / dv, (ezh - ez) / dh, (ezv - ez) / dv);
        let det = a * d - b * c;
        if det.abs() < 1e-300 {
            break;
        }
        let mut step_h = -(d * ex - b * ez) / det;
        let step_v = -(-c * ex + a * ez) / det;
        // Keep the horizontal tension positive.
        if h + step_h <= 0.0 {
            step_h = -0.5 * h;
        }
        let mut fraction = 1.0;
        let e0 = ex.hypot(ez);
        loop {
            let (nh, nv) = (h + fraction * step_h, v + fraction * step_v);
            let (fx, fz) = miss(nh, nv);
            if fx.hypot(fz) < e0 || fraction < 1e-4 {
                h = nh;
                v = nv;
                break;
            }
            fraction *= 0.5;
        }
    }
    let (end, path) = shoot(h, v, true);
    let path: Vec<(f64, f64, f64)> = path;
    let miss_m = (end.0 - h_dist).hypot(end.1 - rise);
    if miss_m > 1e-3 * length_m {
        return Err(Error::Simulation(format!("the hose's starting shape did not converge (misses its top by {miss_m:.2} m)")));
    }
    // Points at arc lengths from the top; the path runs from the bottom towards the top, along -e_h.
    let points = (0..=segments)
        .map(|k| {
            let s_from_bottom = length_m * (1.0 - k as f64 / segments as f64);
            let (x, z, _) = path[((s_from_bottom / ds).round() as usize).min(steps)];
            bottom - e_h * x + Vector3::z() * z
        })
        .collect();
    let top_direction = {
        let (x0, z0, _) = path[steps - 1];
        let (x1, z1, _) = path[steps];
        (-e_h * (x1 - x0) + Vector3::z() * (z1 - z0)).normalize()
    };
    let top_tension_n = top_direction * -path[steps].2;
    Ok(CableShape { points, top_tension_n })
}

/// A cable's static shape: points from the top at equal arc lengths, and the force the cable puts on its
/// top support.
#[derive(Debug, Clone)]
pub struct CableShape {
    pub points: Vec<Vector3<f64>>,
    pub top_tension_n: Vector3<f64>,
}

/// Straight vertical drop of bodies `0..count` from the top joint, each connector (and the top joint)
/// stretched by the weight it carries plus `extra_n` hanging below body `count - 1`.
pub fn prestretch_hanging(chain: &mut Chain, count: usize, extra_n: f64) {
    let q = hanging_orientation();
    let mut carried = extra_n;
    let mut loads = vec![0.0; count];
    for i in (0..count).rev() {
        let b = &chain.bodies[i];
        carried += b.net_weight_n - b.attachments.iter().map(|a| a.net_buoyancy_n).sum::<f64>();
        loads[i] = carried;
    }
    let mut joint = chain.top.point_m - Vector3::z() * (loads[0] / chain.top.stiffness_n_m);
    for i in 0..count {
        let l = chain.bodies[i].length_m;
        chain.state.orientation[i] = q;
        chain.state.position_m[i] = joint - Vector3::z() * (0.5 * l);
        joint -= Vector3::z() * l;
        if i + 1 < count && i < chain.connectors.len() {
            joint -= Vector3::z() * (loads[i + 1] / chain.connectors[i].stiffness[0]);
        }
    }
    chain.invalidate_jacobian();
}

/// Lays the hose from the buffer's bottom joint towards `anchor_m` along the static cable shape (with
/// its buoyancy arch) and holds its lower end by a joint like the ship's, placed for now where the laid
/// hose ends (a little short of the anchor); [`solve_static_to_anchor`] then moves it to the anchor.
///
/// Not yet enough: from this start Newton's method does not converge on the default hose (the
/// bending-free shape kinks sharply at the modules), nor does a damped explicit relaxation settle within
/// 60 s of simulated time. The hose is therefore not offered to scenarios yet.
pub fn attach_hose_end(chain: &mut Chain, layout: &PipelineLayout, config: &SystemConfig, anchor_m: Vector3<f64>) -> Result<()> {
    let (n, l) = element_layout(&config.hose);
    let first = layout.buffer_index + 1;
    let weight_per_m = chain.bodies[first..first + n]
        .iter()
        .filter(|b| b.attachments.is_empty())
        .map(|b| b.net_weight_n / b.length_m)
        .next()
        .unwrap_or(chain.bodies[first].net_weight_n / l);
    let lifts: Vec<(f64, f64)> = config.hose.buoyancy_modules.iter().map(|m| (m.arc_length_m, m.net_buoyancy_n)).collect();
    let top = chain.bottom_point(layout.buffer_index);
    let shape = cable_shape(top, anchor_m, config.hose.length_m, weight_per_m, &lifts, n)?;
    let points = &shape.points;
    // Re-hang the lift pipe and buffer with the hose's pull at the buffer, so their springs start stretched.
    prestretch_hanging(chain, layout.buffer_index + 1, shape.top_tension_n.z.min(0.0).abs());
    let top = chain.bottom_point(layout.buffer_index);
    let offset = top - points[0];
    let connector = pipe_connector(&config.hose, l);
    // Walk the shape: each element starts where the last one ended and points at the next shape point,
    // so no joint starts open (at the modules' kinks, chords would leave metres of gap in 3.5e6 N/m
    // springs). Its frame is parallel-transported down the hose, so the start carries no torsion. The
    // walk ends a little short of the anchor; [`solve_static_to_anchor`] closes that gap.
    let mut previous = chain.state.orientation[layout.buffer_index];
    let mut joint = points[0] + offset;
    for k in 0..n {
        let direction = (points[k + 1] + offset - joint).normalize();
        let turn = UnitQuaternion::rotation_between(&axis(&previous), &direction).unwrap_or_else(UnitQuaternion::identity);
        let q = turn * previous;
        chain.state.orientation[first + k] = q;
        chain.state.position_m[first + k] = joint + direction * (0.5 * l);
        joint += direction * l;
        previous = q;
    }
    chain.bottom = Some(EndJoint {
        stiffness_n_m: connector.stiffness[0],
        damping_n_s_m: connector.damping[0],
        torsion_n_m_rad: connector.stiffness[3],
        torsion_damping: connector.damping[3],
        bending_n_m_rad: 0.0,
        reference: previous,
        point_m: joint,
        velocity_m_s: Vector3::zeros(),
    });
    chain.invalidate_jacobian();
    Ok(())
}

/// The pipeline of `config` in its static shape, hanging from `ship_point` in `current`; with `hose_end`
/// the hose is laid out and its lower end held there, else the buffer hangs free.
pub fn static_pipeline(
    config: &SystemConfig,
    ship_point: Vector3<f64>,
    current: CurrentProfile,
    hose_end: Option<Vector3<f64>>,
) -> Result<(Chain, PipelineLayout)> {
    // The in-plane problem first: the shape in the vertical plane through ship and hose end under the
    // current's components along that plane, solved with the end put exactly in the plane of world x
    // (Newton's method keeps an exactly planar shape planar), then turned into place. The current's
    // part across the plane then moves the shape out of it, solved in 3D by pseudo-transient
    // continuation: the in-plane shape is an equilibrium but not a stable one (a lateral swing of the
    // hose's arch grows at 0.12 1/s; rust_core/tests/static_3d.rs), so plain Newton from it wanders.
    let (azimuth_rad, anchor_in_plane) = match hose_end {
        Some(end) => {
            let d = end - ship_point;
            let horizontal = d.x.hypot(d.y);
            let azimuth = if horizontal > 1e-9 { d.y.atan2(d.x) } else { 0.0 };
            (azimuth, Some(ship_point + Vector3::new(horizontal, 0.0, d.z)))
        }
        None => (0.0, None),
    };
    let in_plane = current.turned(-azimuth_rad);
    let crosses = in_plane.crosses_xz();
    let (mut chain, layout) = build_pipeline(config, ship_point, in_plane.projected_xz(), hose_end.is_some());
    match (hose_end, anchor_in_plane) {
        (Some(end), Some(anchor)) => {
            attach_hose_end(&mut chain, &layout, config, anchor)?;
            solve_static_to_anchor(&mut chain, anchor, 4, 80)?;
            if azimuth_rad != 0.0 {
                chain.turn_about_vertical(ship_point, azimuth_rad);
                // The end where it was asked to be (the turn leaves it a rounding error away).
                if let Some(b) = chain.bottom.as_mut() {
                    b.point_m = end;
                }
            }
            // The current as given (the turn gives back the in-plane one, up to rounding).
            chain.ocean.current = current;
            if crosses {
                let contact = chain.contact;
                chain.contact.stiffness_n_m2 = 0.0;
                // The lift pipe and buffer are stable under any current; the pseudo-transient shift
                // goes on the hose alone, where the unstable directions are, so the lift pipe's slow
                // pendulum swing out to the current is solved at Newton's rate.
                let outcome = chain.solve_static_pseudo_transient(STATIC_3D_ITERATIONS, layout.buffer_index + 1);
                chain.contact = contact;
                outcome?;
            }
        }
        _ => {
            chain.ocean.current = current;
            prestretch_hanging(&mut chain, layout.buffer_index + 1, 0.0);
            chain.solve_static(50)?;
        }
    }
    Ok((chain, layout))
}

/// Iterations allowed to each stage of the 3D static solve from the in-plane shape.
const STATIC_3D_ITERATIONS: usize = 1500;

/// Static shape with the bottom joint moved from where the laid-out hose ends to `anchor_m` in `steps`
/// equal moves, Newton's method after each (seafloor contact off meanwhile). Returns the iterations used.
pub fn solve_static_to_anchor(chain: &mut Chain, anchor_m: Vector3<f64>, steps: usize, max_iterations: usize) -> Result<usize> {
    let start = chain.bottom.as_ref().map(|b| b.point_m).ok_or_else(|| Error::Simulation("pipe: no bottom joint".into()))?;
    let contact = chain.contact;
    chain.contact.stiffness_n_m2 = 0.0;
    let mut total = 0;
    let mut outcome = Ok(());
    for k in 1..=steps.max(1) {
        let f = k as f64 / steps.max(1) as f64;
        if let Some(b) = chain.bottom.as_mut() {
            b.point_m = start + (anchor_m - start) * f;
        }
        let before = chain.state.clone();
        // Newton's method fails on some in-plane shapes that are not stable in the plane either (a
        // slack hose near the ship); the pseudo-transient solve, which moves downhill off them,
        // takes over from the stage's start.
        let stage = chain.solve_static(max_iterations).or_else(|_| {
            chain.state = before;
            chain.solve_static_pseudo_transient(STATIC_3D_ITERATIONS, 0)
        });
        match stage {
            Ok(i) => total += i,
            Err(e) => {
                outcome = Err(e);
                break;
            }
        }
    }
    chain.contact = contact;
    outcome.map(|_| total)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Five 10 m elements of the paper's hose (anisotropic connectors: torsion 1.56e4, bending
    /// 2.3e4 N m/rad) with a 5 kN module on the third, hanging from a top joint, the bottom held by a
    /// joint with torsion and (to exercise it too) bending springs, in still water.
    fn short_hose() -> Chain {
        let mut config = crate::test_support::paper_config();
        config.hose.length_m = 50.0;
        config.hose.buoyancy_modules.truncate(1);
        config.hose.buoyancy_modules[0].arc_length_m = 23.0;
        config.hose.buoyancy_modules[0].net_buoyancy_n = 5e3;
        let ocean = Ocean { density_kg_m3: 1025.0, gravity_m_s2: 9.81, depth_m: 1e4, current: CurrentProfile::still() };
        let bodies = pipe_bodies(&config.hose, Part::Hose, 1200.0, &ocean);
        let (n, l) = element_layout(&config.hose);
        let c = pipe_connector(&config.hose, l);
        assert!(c.stiffness[3] != c.stiffness[4], "the test needs anisotropic rotational springs");
        let top = EndJoint {
            stiffness_n_m: c.stiffness[0],
            damping_n_s_m: 0.0,
            torsion_n_m_rad: c.stiffness[3],
            torsion_damping: 0.0,
            bending_n_m_rad: 0.0,
            reference: hanging_orientation(),
            point_m: Vector3::zeros(),
            velocity_m_s: Vector3::zeros(),
        };
        let contact = ContactModel { stiffness_n_m2: 0.0, friction_coefficient: 0.0, friction_speed_scale_m_s: 0.01 };
        let mut chain = Chain::hanging(bodies, vec![c; n - 1], top, ocean, contact);
        let mut bottom = top;
        bottom.bending_n_m_rad = 0.3 * c.stiffness[4];
        bottom.point_m = chain.bottom_point(n - 1);
        chain.bottom = Some(bottom);
        chain
    }

    /// The chain's potential energy, written independently of `assemble`: weight and module buoyancy,
    /// the connectors' six springs (translations in body i's frame, ½ φᵀ K φ of the relative rotation),
    /// the end joints' ½ k |gap|² and ½ φᵀ diag(k_t, k_b, k_b) φ.
    fn potential_energy(chain: &Chain, s: &ChainState) -> f64 {
        let n = chain.len();
        let ax = |i: usize| s.orientation[i] * Vector3::x();
        let half = |i: usize| 0.5 * chain.bodies[i].length_m;
        let quadratic = |k: &[f64], v: &Vector3<f64>| 0.5 * (k[0] * v.x * v.x + k[1] * v.y * v.y + k[2] * v.z * v.z);
        let mut e = 0.0;
        for i in 0..n {
            e += chain.bodies[i].net_weight_n * s.position_m[i].z;
            for a in &chain.bodies[i].attachments {
                e -= a.net_buoyancy_n * (s.position_m[i] + ax(i) * a.offset_m).z;
            }
        }
        for (i, c) in chain.connectors.iter().enumerate() {
            let j = i + 1;
            let gap = (s.position_m[j] - ax(j) * half(j)) - (s.position_m[i] + ax(i) * half(i));
            e += quadratic(&c.stiffness[0..3], &(s.orientation[i].inverse() * gap));
            e += quadratic(&c.stiffness[3..6], &rotation_vector(&(s.orientation[i].inverse() * s.orientation[j])));
        }
        let joint = |j: &EndJoint, i: usize, sign: f64| {
            let gap = s.position_m[i] + ax(i) * (sign * half(i)) - j.point_m;
            let phi = rotation_vector(&(j.reference.inverse() * s.orientation[i]));
            0.5 * j.stiffness_n_m * gap.norm_squared() + quadratic(&[j.torsion_n_m_rad, j.bending_n_m_rad, j.bending_n_m_rad], &phi)
        };
        e += joint(&chain.top, 0, -1.0);
        if let Some(b) = &chain.bottom {
            e += joint(b, n - 1, 1.0);
        }
        e
    }

    /// The loads at rest are minus the gradient of the potential energy (central differences of the
    /// energy in the same generalized coordinates: world translations, body-frame rotations) at a bent,
    /// twisted 3D state: relative rotations of ~30° about skew axes, joints opened by centimetres.
    /// Before the conservative rotational springs the moments missed it by ~ (k_b − k_t) |φ|² ≈ 1e3 N m.
    #[test]
    fn loads_are_the_energy_gradient() {
        let mut chain = short_hose();
        let n = chain.len();
        let mut q = hanging_orientation();
        let mut joint = Vector3::new(0.01, -0.02, 0.0);
        for i in 0..n {
            let turn = Vector3::new(0.3 + 0.05 * i as f64, -0.25, 0.3 - 0.1 * i as f64);
            if i > 0 {
                q *= UnitQuaternion::from_scaled_axis(turn);
            }
            let a = q * Vector3::x();
            let l = chain.bodies[i].length_m;
            chain.state.orientation[i] = q;
            chain.state.position_m[i] = joint + a * (0.5 * l);
            joint += a * l + Vector3::new(0.004 * i as f64, -0.01, 0.007);
        }
        let b = chain.bottom.as_mut().unwrap();
        b.point_m = joint;
        b.reference = q * UnitQuaternion::from_scaled_axis(Vector3::new(0.4, -0.3, 0.2));
        chain.top.reference = hanging_orientation() * UnitQuaternion::from_scaled_axis(Vector3::new(-0.5, 0.2, 0.1));
        let mut f = vec![Vector6::zeros(); n];
        chain.assemble(&chain.state, &mut f);
        // Central differences with h = 1e-6: truncation ~ h² × (third derivative, ≲ 1e8 N/m × 1 m) ≈ 1e-4,
        // round-off ~ 1e-16 |E| / h with |E| < 1e5 J ≈ 1e-5 (N or N m); the tolerance sits above both and
        // far below the old moment's error.
        let h = 1e-6;
        for i in 0..n {
            for dof in 0..6 {
                let (mut up, mut down) = (chain.state.clone(), chain.state.clone());
                perturb(&mut up, i, dof, h, false);
                perturb(&mut down, i, dof, -h, false);
                let numeric = -(potential_energy(&chain, &up) - potential_energy(&chain, &down)) / (2.0 * h);
                assert!((numeric - f[i][dof]).abs() < 1e-2, "body {i} dof {dof}: -dE = {numeric:.6e}, load {:.6e}", f[i][dof]);
            }
        }
    }

    /// For an isotropic K, or a rotation about one of K's axes, the conservative moment is K φ: the old
    /// per-axis moment, so the in-plane, torsion-free shapes are unchanged (to rounding).
    #[test]
    fn conservative_moment_is_k_phi_when_isotropic_or_about_an_axis() {
        let skew = Vector3::new(0.3, -0.4, 0.25);
        let iso = rotational_spring_moment(&skew, [2.0e4; 3]);
        assert!((iso - skew * 2.0e4).norm() < 1e-12 * iso.norm(), "{iso:?}");
        for axis in 0..3 {
            let mut phi = Vector3::zeros();
            phi[axis] = 0.5;
            let k = [1.56e4, 2.3e4, 2.7e4];
            let m = rotational_spring_moment(&phi, k);
            assert!((m - phi * k[axis]).norm() < 1e-12 * m.norm(), "axis {axis}: {m:?}");
        }
        // Anisotropic about a skew axis it is not: at first order it differs by ½ φ × Kφ.
        let k = [1.56e4, 2.3e4, 2.3e4];
        let old = Vector3::new(k[0] * skew.x, k[1] * skew.y, k[2] * skew.z);
        let m = rotational_spring_moment(&skew, k);
        assert!((m - old).norm() > 0.5 * (0.5 * skew.cross(&old)).norm());
    }

    /// The static stiffness is symmetric at a bent, twisted 3D equilibrium, as a conservative model's
    /// Hessian is (in body-frame rotation coordinates it is not symmetric away from equilibrium, by terms
    /// proportional to the unbalanced load). The bottom end is moved 3 m along, 6 m sideways, 0.6 m up (the hose still taut, 0.1 m slack),
    /// and its torsion reference turned by 0.6 rad about the hose's axis.
    #[test]
    fn static_stiffness_is_symmetric_at_a_3d_equilibrium() {
        let mut chain = short_hose();
        let n = chain.len();
        let b = chain.bottom.as_mut().unwrap();
        let target = b.point_m + Vector3::new(3.0, 6.0, 0.6);
        b.reference *= UnitQuaternion::from_scaled_axis(Vector3::new(0.6, 0.0, 0.0));
        solve_static_to_anchor(&mut chain, target, 6, 60).unwrap();
        let k = chain.stiffness_matrix();
        let entry = |r: usize, c: usize| {
            let (bi, bj) = (r / 6, c / 6);
            let m = if bi == bj {
                &k.diag[bi]
            } else if bj == bi + 1 {
                &k.upper[bi]
            } else if bi == bj + 1 {
                &k.lower[bi]
            } else {
                return 0.0;
            };
            m[(r % 6, c % 6)]
        };
        // Central differences of loads (steps 1e-4 m, 1e-5 rad) with 1e8 N/m springs at coordinates of
        // ~50 m: round-off ~ 1e8 × 1e-14 m / 2e-5 ≈ 0.05 per entry, truncation below that; the old
        // moment's asymmetry is ~ (k_b − k_t) |φ| ≈ 1e3 N m/rad here.
        let mut worst = (0.0, 0, 0);
        for r in 0..6 * n {
            for c in r + 1..(6 * n).min(6 * (r / 6 + 2)) {
                let a = (entry(r, c) - entry(c, r)).abs();
                if a > worst.0 {
                    worst = (a, r, c);
                }
            }
        }
        assert!(worst.0 < 1.0, "K - K^T = {:.3e} at (b{} d{}, b{} d{})", worst.0, worst.1 / 6, worst.1 % 6, worst.2 / 6, worst.2 % 6);
    }

    /// The implicit step's matrix M − dt C − dt² K equals the Jacobian of its residual
    /// G(u) = M (u − u₀) − dt F(x₀ + dt u, u), checked by finite differences on a short pipe whose
    /// hang-off has just been pulled aside.
    #[test]
    fn implicit_matrix_is_the_residual_jacobian() {
        let mut config = crate::test_support::paper_config();
        config.lift_pipe.length_m = 30.0;
        let (mut chain, layout) = build_pipeline(&config, Vector3::zeros(), CurrentProfile::still(), false);
        prestretch_hanging(&mut chain, layout.buffer_index + 1, 0.0);
        chain.solve_static(30).unwrap();
        chain.top.point_m.x += 0.01;
        chain.top.velocity_m_s.x = 0.1;
        // At u₀ = 0 the residual's positions are those the Jacobian was taken at. (With the chain already
        // moving, x₀ + dt u₀ tilts the stiff axial springs within the step, and the two differ by
        // k_axial × tilt: the nonlinearity that limits this linearly implicit step.)
        let dt = 0.1;
        let n = chain.len();
        let k = chain.finite_difference_jacobian(false);
        let c = chain.finite_difference_jacobian(true);
        let start = chain.state.clone();
        let u0: Vec<Vector6<f64>> = (0..n)
            .map(|i| {
                let (v, w) = (start.velocity_m_s[i], start.angular_velocity_rad_s[i]);
                Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z)
            })
            .collect();
        let masses: Vec<Matrix6<f64>> = (0..n).map(|i| chain.mass_block(i)).collect();
        let residual = |u: &[Vector6<f64>]| {
            let mut trial = start.clone();
            for i in 0..n {
                let v: Vector3<f64> = u[i].fixed_rows::<3>(0).into_owned();
                let w: Vector3<f64> = u[i].fixed_rows::<3>(3).into_owned();
                trial.velocity_m_s[i] = v;
                trial.angular_velocity_rad_s[i] = w;
                trial.position_m[i] = start.position_m[i] + v * dt;
                trial.orientation[i] = start.orientation[i] * UnitQuaternion::from_scaled_axis(w * dt);
            }
            let mut f = vec![Vector6::zeros(); n];
            chain.assemble(&trial, &mut f);
            (0..n).map(|i| masses[i] * (u[i] - u0[i]) - f[i] * dt).collect::<Vec<_>>()
        };
        let g0 = residual(&u0);
        for body in 0..n {
            for dof in 0..6 {
                let h = 1e-5;
                let mut u = u0.clone();
                u[body][dof] += h;
                let g1 = residual(&u);
                for row in body.saturating_sub(1)..(body + 2).min(n) {
                    let numeric = (g1[row] - g0[row]) / h;
                    let block = |m: &BlockTridiagonal| {
                        if row == body { m.diag[row] } else if row + 1 == body { m.upper[row] } else { m.lower[row] }
                    };
                    let mut a = -block(&c).column(dof) * dt - block(&k).column(dof) * (dt * dt);
                    if row == body {
                        a += masses[row].column(dof);
                    }
                    let scale = numeric.amax().max(a.amax()).max(1.0);
                    assert!((numeric - a).amax() < 1e-3 * scale, "row {row} body {body} dof {dof}: numeric {numeric:?} vs {a:?}");
                }
            }
        }
    }
}
