//! The mining pipeline (docs/model.md#pipeline-structure, the paper's §3): lift pipe, buffer and hose as one
//! chain of rigid bodies (6 DOF each) joined by six-spring connectors with the stiffnesses of (14) and
//! stiffness-proportional structural damping. Loads: weight, buoyancy and contents, Morison drag split into
//! normal and tangential parts with normal added mass (15), current from a depth profile, buoyancy modules,
//! and seafloor contact with friction. The top hangs from the ship through a joint that passes force and
//! torsion but no bending moment; the bottom either hangs free or is held at a kinematic point by the same
//! kind of joint.
//!
//! The files: [`build`] makes the bodies and connectors from the config (lift pipe, buffer, hose,
//! buoyancy modules) and the pipeline from the ship down; [`loads`] evaluates the loads on every body
//! (connectors, end joints, weight, buoyancy, Morison, contact); [`jacobian`] differentiates them in
//! closed form; [`integrator`] steps the chain in time; [`statics`] finds static shapes (Newton, pseudo-transient, and the catenary that starts the hose).
//!
//! Integration (the decision that makes the project fast): the connectors' axial springs are so stiff
//! (EA/L ≈ 2e8 N/m on ~1 t elements) that an explicit step must stay under ~2 ms, while the motions that
//! matter last seconds. Each step is linearly implicit (Baraff–Witkin backward Euler):
//! (M − dt C − dt² K) Δu = dt F + dt² K u, with K = ∂F/∂x and C = ∂F/∂u block-tridiagonal (every body's
//! load depends only on its neighbours). K and C are closed-form derivatives of the loads (tested against
//! central differences over a 3-colouring of the chain, which the static solvers still use), and the
//! matrix is remade every `solver.pipe_jacobian_refresh_s`, and from the rows of bodies that turned too
//! far in between; otherwise each step costs one load evaluation, one block-tridiagonal product and one
//! solve with the stored factors. Using a Jacobian from a slightly
//! different state keeps the method consistent (a W-method) and, as the stiff part is the nearly
//! constant material stiffness, stable.

use nalgebra::{Matrix3, Matrix6, UnitQuaternion, Vector3, Vector6};

use crate::config::{PipeConfig, SystemConfig};
use crate::error::{Error, Result};
use crate::math::{tilt_from_vertical_deg, BlockFactorization, BlockTridiagonal};
use crate::physics::{CurrentProfile, Ocean};

mod build;
mod integrator;
mod jacobian;
mod loads;
mod statics;
#[cfg(test)]
mod tests;

pub use self::build::{
    attach_hose_end, build_pipeline, hanging_orientation, pipe_bodies, pipe_connector, prestretch_hanging, PipeSection,
    PipelineLayout,
};
pub use self::loads::rotational_spring_moment;
pub use self::statics::{
    cable_shape, solve_static_to_anchor, static_pipeline, static_pipeline_reusing, CableJoints, CableShape,
    StaticStarts,
};
pub use crate::math::rotation_vector;

/// A body's axis, its local x, in the world frame: from its top joint towards its bottom.
fn axis(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    q * Vector3::x()
}

/// What a body of the chain is, for outputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    LiftPipe,
    Buffer,
    Hose,
}

impl Part {
    /// The system file's tables (and the commands) that set a part's motion, for an error that has to say
    /// where to look when the part's state leaves the model's domain.
    pub fn inputs(self) -> String {
        let own = match self {
            Part::LiftPipe => "[lift_pipe], [contents]",
            Part::Buffer => "[buffer], [lift_pipe]",
            Part::Hose => "[hose] and its buoyancy modules, [coupling], the miner's motion",
        };
        format!("{own}, solver.pipe_dt_s, [water], [pipe_contact], [ship] (its heave) and the ship's commands")
    }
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

#[derive(Debug)]
pub struct ChainState {
    pub position_m: Vec<Vector3<f64>>,
    pub orientation: Vec<UnitQuaternion<f64>>,
    pub velocity_m_s: Vec<Vector3<f64>>,
    /// Body-frame angular velocities, rad/s.
    pub angular_velocity_rad_s: Vec<Vector3<f64>>,
}

impl ChainState {
    /// Every coordinate the same to the bit: whether loads cached at `other` hold at `self`. As bytes, one
    /// comparison per field, cheaper than float by float where it counts: the cache is checked at every
    /// step's start, where the state nearly always is the cached one
    /// (docs/performance.md#pipeline-buffers-and-the-load-cache).
    pub(crate) fn same_bits(&self, other: &ChainState) -> bool {
        fn bytes<T: bytemuck::Pod>(v: &[T]) -> &[u8] {
            bytemuck::cast_slice(v)
        }
        bytes(&self.position_m) == bytes(&other.position_m)
            && bytes(&self.orientation) == bytes(&other.orientation)
            && bytes(&self.velocity_m_s) == bytes(&other.velocity_m_s)
            && bytes(&self.angular_velocity_rad_s) == bytes(&other.angular_velocity_rad_s)
    }
}

impl Clone for ChainState {
    fn clone(&self) -> Self {
        ChainState {
            position_m: self.position_m.clone(),
            orientation: self.orientation.clone(),
            velocity_m_s: self.velocity_m_s.clone(),
            angular_velocity_rad_s: self.angular_velocity_rad_s.clone(),
        }
    }

    /// Into the buffers already held (the derived `clone_from` would allocate four new ones): the load
    /// cache copies the state once a step.
    fn clone_from(&mut self, source: &Self) {
        self.position_m.clone_from(&source.position_m);
        self.orientation.clone_from(&source.orientation);
        self.velocity_m_s.clone_from(&source.velocity_m_s);
        self.angular_velocity_rad_s.clone_from(&source.angular_velocity_rad_s);
    }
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
    /// The implicit step's per-body buffers, kept so a step allocates nothing (scratch).
    implicit_scratch: ImplicitScratch,
    /// The matrices a Jacobian remake fills (scratch; empty until the first).
    jacobian_scratch: JacobianScratch,
}

/// Buffers of `refresh_jacobian`: the closed-form ∂F/∂x and ∂F/∂u, and the step's matrix made of them.
#[derive(Debug, Clone, Default)]
pub(crate) struct JacobianScratch {
    stiffness: BlockTridiagonal,
    damping: BlockTridiagonal,
    system: BlockTridiagonal,
}

/// Buffers of `implicit_velocities`: each body's turn since the matrix was made, the velocities and the
/// right-hand side in the matrix's frames, and the stiffness's product.
#[derive(Debug, Clone, Default)]
pub(crate) struct ImplicitScratch {
    turns: Vec<Matrix3<f64>>,
    u_local: Vec<Vector6<f64>>,
    ku: Vec<Vector6<f64>>,
    delta: Vec<Vector6<f64>>,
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

impl Chain {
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

    /// The lift pipe's deflection: its chord (top joint to the buffer's top) from the vertical, degrees.
    pub fn lift_deflection_deg(&self, layout: &PipelineLayout) -> f64 {
        tilt_from_vertical_deg(self.bottom_point(layout.lift_elements - 1) - self.top_point(0))
    }

    /// Where the bodies' attachments (the buoyancy modules) are, from the top down.
    pub fn attachment_points(&self) -> impl Iterator<Item = Vector3<f64>> + '_ {
        self.bodies.iter().enumerate().flat_map(move |(i, b)| {
            let (centre, along) = (self.state.position_m[i], axis(&self.state.orientation[i]));
            b.attachments.iter().map(move |a| centre + along * a.offset_m)
        })
    }

    /// The joint points from the top down: every body's top, then the last body's bottom (the shape the
    /// outputs, the render and the limits read).
    pub fn joint_points(&self) -> impl Iterator<Item = Vector3<f64>> + '_ {
        (0..self.len())
            .map(|i| self.top_point(i))
            .chain(self.bodies.len().checked_sub(1).map(|last| self.bottom_point(last)))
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

    /// Moves the whole chain, its end joints with it, by the horizontal `shift_m` (its z is ignored): the
    /// loads depend on height (the current, the seafloor) but not on where in the plane the chain is.
    pub fn shift_horizontally(&mut self, shift_m: Vector3<f64>) {
        let shift = Vector3::new(shift_m.x, shift_m.y, 0.0);
        self.state.position_m.iter_mut().for_each(|p| *p += shift);
        for joint in std::iter::once(&mut self.top).chain(self.bottom.as_mut()) {
            joint.point_m += shift;
        }
        self.invalidate_jacobian();
    }

    /// Forgets the stored Jacobian (after the state or the model was changed by hand).
    pub fn invalidate_jacobian(&mut self) {
        self.jacobian = None;
        self.joint_starts = (None, None);
        self.loads_now = None;
    }
}
