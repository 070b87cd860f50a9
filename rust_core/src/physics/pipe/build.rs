//! Building the pipeline from its config: the bodies and connectors of each part, the buoyancy modules,
//! the chain hanging from the ship, and the hose's end joints.

use super::*;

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

/// With `module_joints = "hinged"`, drops the bending springs and dampers of the joints the pipe's modules
/// sit on. `inner` holds the pipe's connectors between its own elements: `inner[k]` joins elements k and
/// k + 1, joint k + 1. The config check has put every module on one.
fn hinge_module_joints(p: &PipeConfig, inner: &mut [Connector]) {
    if p.module_joints != crate::config::ModuleJoints::Hinged {
        return;
    }
    for m in &p.buoyancy_modules {
        if let Some(c) = p.joint_at(m.arc_length_m).and_then(|joint| inner.get_mut(joint - 1)) {
            for k in [4, 5] {
                c.stiffness[k] = 0.0;
                c.damping[k] = 0.0;
            }
        }
    }
}

/// The connector of (14) between elements of lengths `above_m` and `below_m`: its springs span the distance
/// between the two elements' centres, (above + below) / 2 (the element's own length between equal
/// elements, as the paper's (14) has it).
fn connector_between(p: &PipeConfig, above_m: f64, below_m: f64) -> Connector {
    pipe_connector(p, 0.5 * (above_m + below_m))
}

/// The pipe's connectors between its own elements (`inner[k]` joins elements k and k + 1), from the
/// layout's element lengths, modules' joints hinged where the config asks.
fn inner_connectors(p: &PipeConfig, lengths_m: &[f64]) -> Vec<Connector> {
    let mut inner: Vec<Connector> = lengths_m.windows(2).map(|w| connector_between(p, w[0], w[1])).collect();
    hinge_module_joints(p, &mut inner);
    inner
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
    let stiffness = [axial, shear, shear, g * s.polar_moment_m4 / l_m, ei / l_m, ei / l_m];
    let damping = stiffness.map(|k| k * p.structural_damping_s);
    Connector { stiffness, damping }
}

/// The elements of a pipe, top to bottom ([`PipeConfig::element_runs`]), with its buoyancy modules attached
/// where they sit ([`PipeConfig::module_element`]).
pub fn pipe_bodies(p: &PipeConfig, part: Part, contents_density: f64, water: &Ocean) -> Vec<Body> {
    let s = PipeSection::new(p);
    let rho_w = water.density_kg_m3;
    let element = |l: f64| {
        let mass = (p.density_kg_m3 * s.wall_area_m2 + contents_density * s.bore_area_m2) * l;
        let displaced = rho_w * s.outer_area_m2 * l;
        let added_normal = p.ca_normal * rho_w * s.outer_area_m2 * l;
        // Torsion: wall and contents turn together (assumption; only the torsional modes' speed depends on it).
        let inertia_axial = (p.density_kg_m3 * s.polar_moment_m4
            + contents_density * s.bore_area_m2 * p.inner_diameter_m.powi(2) / 8.0)
            * l;
        let inertia_transverse = (mass + added_normal) * l * l / 12.0 + 0.5 * inertia_axial;
        Body {
            part,
            length_m: l,
            mass_kg: mass,
            added_mass_normal_kg: added_normal,
            added_mass_axial_kg: 0.0,
            inertia_axial_kg_m2: inertia_axial,
            inertia_transverse_kg_m2: inertia_transverse,
            net_weight_n: (mass - displaced) * water.gravity_m_s2,
            drag: Drag::Cylinder {
                diameter_m: p.outer_diameter_m,
                cd_normal: p.cd_normal,
                cd_tangential: p.cd_tangential,
            },
            attachments: Vec::new(),
            contact_radius_m: 0.5 * p.outer_diameter_m,
        }
    };
    let mut bodies: Vec<Body> = p.element_lengths_m().into_iter().map(element).collect();
    for m in &p.buoyancy_modules {
        let (index, offset) = p.module_element(m.arc_length_m);
        let b = &mut bodies[index];
        // The module's mass rides with the element; its weight is inside its net buoyancy.
        b.mass_kg += m.mass_kg;
        b.added_mass_normal_kg += m.added_mass_kg;
        b.added_mass_axial_kg += m.added_mass_kg;
        b.inertia_transverse_kg_m2 += (m.mass_kg + m.added_mass_kg) * offset * offset;
        b.attachments.push(Attachment {
            offset_m: offset,
            net_buoyancy_n: m.net_buoyancy_n,
            cd_area_m2: m.cd * m.drag_area_m2,
        });
    }
    bodies
}

/// Rotation taking body x onto world -z (a pipe hanging straight down).
pub fn hanging_orientation() -> UnitQuaternion<f64> {
    UnitQuaternion::rotation_between(&Vector3::x(), &(-Vector3::z())).expect("not antiparallel")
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
pub fn build_pipeline(
    config: &SystemConfig,
    ship_point: Vector3<f64>,
    current: CurrentProfile,
    hose: bool,
) -> (Chain, PipelineLayout) {
    let ocean = Ocean {
        density_kg_m3: config.water.density_kg_m3,
        gravity_m_s2: config.water.gravity_m_s2,
        depth_m: config.water.depth_m,
        current,
    };
    let contents = config.contents.density_kg_m3;
    let mut bodies = pipe_bodies(&config.lift_pipe, Part::LiftPipe, contents, &ocean);
    let lift_lengths_m = config.lift_pipe.element_lengths_m();
    let lift_n = lift_lengths_m.len();
    let lift_connector = pipe_connector(&config.lift_pipe, lift_lengths_m[0]);
    let mut connectors = inner_connectors(&config.lift_pipe, &lift_lengths_m);
    // To the buffer: the lift pipe's last element's own.
    connectors.push(pipe_connector(&config.lift_pipe, lift_lengths_m[lift_n - 1]));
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
        let lengths_m = config.hose.element_lengths_m();
        hose_n = lengths_m.len();
        let mut buffer_joint = pipe_connector(&config.hose, lengths_m[0]);
        if config.buffer.hose_joint == crate::config::HoseJoint::Pinned {
            for k in [4, 5] {
                buffer_joint.stiffness[k] = 0.0;
                buffer_joint.damping[k] = 0.0;
            }
        }
        connectors.push(buffer_joint);
        bodies.extend(pipe_bodies(&config.hose, Part::Hose, contents, &ocean));
        connectors.extend(inner_connectors(&config.hose, &lengths_m));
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
/// Newton from this start alone does not converge on the default hose (the bending-free shape kinks
/// sharply at the modules), which is why the move to the anchor is a continuation of static solves.
pub fn attach_hose_end(
    chain: &mut Chain,
    layout: &PipelineLayout,
    config: &SystemConfig,
    anchor_m: Vector3<f64>,
) -> Result<()> {
    let lengths_m = config.hose.element_lengths_m();
    let n = lengths_m.len();
    let first = layout.buffer_index + 1;
    let weight_per_m = chain.bodies[first..first + n]
        .iter()
        .filter(|b| b.attachments.is_empty())
        .map(|b| b.net_weight_n / b.length_m)
        .next()
        .unwrap_or(chain.bodies[first].net_weight_n / lengths_m[0]);
    let lifts: Vec<(f64, f64)> =
        config.hose.buoyancy_modules.iter().map(|m| (m.arc_length_m, m.net_buoyancy_n)).collect();
    let top = chain.bottom_point(layout.buffer_index);
    let joint_arcs_m = config.hose.joint_arcs_m();
    let joints = match config.hose.element_layout {
        crate::config::ElementLayout::Uniform => CableJoints::Equal { segments: n },
        crate::config::ElementLayout::JointAtEachModule => CableJoints::At(&joint_arcs_m),
    };
    let shape = cable_shape(top, anchor_m, config.hose.length_m, weight_per_m, &lifts, joints)?;
    let points = &shape.points;
    // Re-hang the lift pipe and buffer with the hose's pull at the buffer, so their springs start stretched.
    prestretch_hanging(chain, layout.buffer_index + 1, shape.top_tension_n.z.min(0.0).abs());
    let top = chain.bottom_point(layout.buffer_index);
    let offset = top - points[0];
    // The end joint's springs: the last element's own, as the buffer's are the first's.
    let connector = pipe_connector(&config.hose, lengths_m[n - 1]);
    // Walk the shape: each element starts where the last one ended and points at the next shape point,
    // so no joint starts open (at the modules' kinks, chords would leave metres of gap in 3.5e6 N/m
    // springs). Its frame is parallel-transported down the hose, so the start carries no torsion. The
    // walk ends a little short of the anchor; [`solve_static_to_anchor`] closes that gap.
    let mut previous = chain.state.orientation[layout.buffer_index];
    let mut joint = points[0] + offset;
    for k in 0..n {
        let direction = (points[k + 1] + offset - joint).normalize();
        let turn =
            UnitQuaternion::rotation_between(&axis(&previous), &direction).unwrap_or_else(UnitQuaternion::identity);
        let q = turn * previous;
        chain.state.orientation[first + k] = q;
        chain.state.position_m[first + k] = joint + direction * (0.5 * lengths_m[k]);
        joint += direction * lengths_m[k];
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
            implicit_scratch: ImplicitScratch::default(),
            jacobian_scratch: JacobianScratch::default(),
            start_angular_velocities: Vec::new(),
            jacobian: None,
            forces: vec![Vector6::zeros(); n],
        }
    }
}
