//! The system configuration as typed values with their allowed ranges ([`SystemConfig::validate`]).
//! Reading it from TOML with dotted-key overrides is [`crate::io::system`]'s job.

use serde::{Deserialize, Serialize};

use crate::error::Problem;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SystemConfig {
    pub water: WaterConfig,
    pub solver: SolverConfig,
    pub miner: MinerConfig,
    pub sediment: SedimentConfig,
    pub contents: ContentsConfig,
    pub lift_pipe: PipeConfig,
    pub hose: PipeConfig,
    pub buffer: BufferConfig,
    pub ship: ShipConfig,
    pub pipe_contact: PipeContactConfig,
    pub coupling: CouplingConfig,
    pub controller: ControllerConfig,
    pub limits: LimitsConfig,
}

/// Where the hose's lower end joins the miner (docs/model.md#coupled-system).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CouplingConfig {
    /// The attachment point in the miner's body frame from its mass centre (x forward, y left, z up), m.
    pub attachment_body_m: [f64; 3],
}

/// Gains of the baseline controller: the miner follows the path on its track speeds, the ship keeps the
/// buffer trailing the miner at a set horizontal distance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerConfig {
    /// Mean track speed on straights, m/s.
    pub cruise_speed_m_s: f64,
    /// Mean track speed on arcs and within `turn_preview_m` before one, m/s.
    pub turn_speed_m_s: f64,
    pub turn_preview_m: f64,
    /// Heading correction towards the path: atan(gain x cross-track error), capped, per metre.
    pub cross_track_gain_per_m: f64,
    pub max_intercept_angle_deg: f64,
    /// The miner aims at the path's heading this far ahead of its projection, m.
    pub heading_lead_m: f64,
    /// Heading error within which the tracks run equal, degrees.
    pub heading_deadband_deg: f64,
    /// Outer minus inner track speed while turning, m/s.
    pub turn_track_difference_m_s: f64,
    /// The mean track speed ramps up from rest over this time, s.
    pub start_ramp_s: f64,
    /// The path is done when the miner is within this arc length of its end, m ...
    pub completion_tolerance_m: f64,
    /// ... and within this distance of the path, m.
    pub completion_cross_track_m: f64,
    /// Horizontal distance the buffer trails the miner by, m.
    pub buffer_trail_distance_m: f64,
    /// Ship velocity asked per metre of buffer position error, 1/s.
    pub ship_position_gain_per_s: f64,
    /// The command is recomputed this often and held in between, s: a whole number of pipeline steps.
    pub update_interval_s: f64,
    /// The most each track's command may change per second, m/s²: the relay's switches become ramps.
    /// 0 (the default when the key is absent) switches at once.
    #[serde(default)]
    pub track_rate_limit_m_s2: f64,
    /// Mean track speed on the straights from the first turn on, m/s, and the most on its later turns (the
    /// lesser of it and `turn_speed_m_s`): with the ship's law, the tow speed after the first turn. 0 (the
    /// default when the key is absent) keeps `cruise_speed_m_s`.
    #[serde(default)]
    pub cruise_speed_after_first_turn_m_s: f64,
}

/// Operating limits: checked every pipeline step; breaking one ends a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsConfig {
    pub lift_deflection_max_deg: f64,
    /// Largest connector tension anywhere in the hose, N.
    pub hose_tension_rating_n: f64,
    /// The hose counts as fully stretched when its end-to-end distance reaches this fraction of its length.
    pub hose_stretch_max_fraction: f64,
    /// The miner is stuck when both tracks' slip stays above this while driving ...
    pub stuck_slip: f64,
    /// ... for this long, s.
    pub stuck_time_s: f64,
    /// Smallest height of the buffer's lower joint above the seafloor, m.
    pub buffer_clearance_min_m: f64,
    /// A run stops here whatever happens, s of simulated time.
    pub time_cap_s: f64,
    /// The miner has left the path beyond this cross-track distance, m.
    pub cross_track_max_m: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContentsConfig {
    /// Density of what fills the pipes (slurry while lifting, seawater when not), kg/m³.
    pub density_kg_m3: f64,
}

/// One pipe: a chain of rigid elements joined by six-spring connectors (docs/model.md#pipeline-structure, the
/// paper's (14)).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PipeConfig {
    pub length_m: f64,
    pub outer_diameter_m: f64,
    pub inner_diameter_m: f64,
    /// Wall material density, kg/m³.
    pub density_kg_m3: f64,
    pub youngs_modulus_pa: f64,
    pub shear_modulus_pa: f64,
    /// Nominal element length: the pipe, or each span between the joints `element_layout` asks for, is cut
    /// into round(span / element_length) equal elements ([`PipeConfig::element_runs`]).
    pub element_length_m: f64,
    pub cd_normal: f64,
    /// Tangential drag coefficient, on the wetted perimeter π D.
    pub cd_tangential: f64,
    pub ca_normal: f64,
    /// Stiffness-proportional structural damping: connector damping = this × connector stiffness, s.
    pub structural_damping_s: f64,
    /// Connector shear springs: "beam" is the paper's 12 EI / L³; "pinned" makes them as stiff as the
    /// axial spring, so joints do not part.
    pub connector_shear: ConnectorShear,
    #[serde(default)]
    pub buoyancy_modules: Vec<BuoyancyModuleConfig>,
    /// The joints the buoyancy modules sit on: "continuous" (the default) bends through them as through
    /// any joint; "hinged" carries no bending moment across them, as where two MoorDyn lines meet at a point.
    #[serde(default)]
    pub module_joints: ModuleJoints,
    /// Where the elements' joints are: "uniform" (the default) cuts the pipe into equal elements and the
    /// modules ride wherever they fall; "joint_at_each_module" puts a joint at every module, as MoorDyn and
    /// OrcaFlex put a node at each attachment.
    #[serde(default)]
    pub element_layout: ElementLayout,
}

/// The shortest element `element_layout = "joint_at_each_module"` may cut, as a fraction of
/// `element_length_m`: a module nearer than this to an end of its pipe or to another module would leave an
/// element that short (stiff, and far from the length its connectors' springs are written for).
pub const MIN_ELEMENT_FRACTION: f64 = 0.5;

/// Equal elements between two joints the layout must have: `count` elements of `length_m` from `start_m`
/// along the pipe (from its top; the buffer, for the hose).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElementRun {
    pub start_m: f64,
    pub count: usize,
    pub length_m: f64,
}

impl PipeConfig {
    /// Whether `arc_length_m` is strictly inside the pipe: where a module needs a joint of its own (one at an
    /// end rides on the end joint).
    fn is_inside(&self, arc_length_m: f64) -> bool {
        arc_length_m > 0.0 && arc_length_m < self.length_m
    }

    /// The module arc lengths strictly inside the pipe, sorted, each once: the joints
    /// "joint_at_each_module" adds to the ends.
    fn module_arcs_inside_m(&self) -> Vec<f64> {
        let mut arcs: Vec<f64> =
            self.buoyancy_modules.iter().map(|m| m.arc_length_m).filter(|&s| self.is_inside(s)).collect();
        arcs.sort_by(f64::total_cmp);
        arcs.dedup();
        arcs
    }

    /// The spans between the joints the layout must have, top first, (start, end) m: the whole pipe
    /// (uniform), or cut at every module strictly inside it ("joint_at_each_module").
    fn spans_m(&self) -> Vec<(f64, f64)> {
        let cuts = match self.element_layout {
            ElementLayout::Uniform => Vec::new(),
            ElementLayout::JointAtEachModule => self.module_arcs_inside_m(),
        };
        let starts = std::iter::once(0.0).chain(cuts.iter().copied());
        starts.zip(cuts.iter().copied().chain([self.length_m])).collect()
    }

    /// The equal elements a span of `span_m` is cut into, round(span / element_length_m), at least one; a
    /// float, so a count past any allocation is refused by the checks before anything is laid out.
    fn elements_in(&self, span_m: f64) -> f64 {
        (span_m / self.element_length_m).round().max(1.0)
    }

    /// The layout's element count, without laying it out.
    pub fn element_count(&self) -> f64 {
        self.spans_m().iter().map(|&(start, end)| self.elements_in(end - start)).sum()
    }

    /// The pipe's elements, top first, in runs of equal elements between the joints its layout must have
    /// ([`Self::spans_m`], [`Self::elements_in`]): the one owner of the layout rule, which the builder, the
    /// config's checks and the outputs' `element_lengths_m` read.
    pub fn element_runs(&self) -> Vec<ElementRun> {
        self.spans_m()
            .into_iter()
            .map(|(start_m, end_m)| {
                let count = self.elements_in(end_m - start_m) as usize;
                ElementRun { start_m, count, length_m: (end_m - start_m) / count as f64 }
            })
            .collect()
    }

    /// The element lengths of [`PipeConfig::element_runs`], top first, m.
    pub fn element_lengths_m(&self) -> Vec<f64> {
        self.element_runs().iter().flat_map(|r| std::iter::repeat_n(r.length_m, r.count)).collect()
    }

    /// The joints' arc lengths from the top, the two ends included (0, ..., length), m.
    pub fn joint_arcs_m(&self) -> Vec<f64> {
        let mut arcs = vec![0.0];
        for run in self.element_runs() {
            arcs.extend((1..=run.count).map(|k| run.start_m + k as f64 * run.length_m));
        }
        arcs
    }

    /// The joint between two elements that `arc_length_m` sits on (joint k ends element k - 1), or None:
    /// off every joint (by more than a millionth of the shortest element) or at an end.
    pub fn joint_at(&self, arc_length_m: f64) -> Option<usize> {
        let arcs = self.joint_arcs_m();
        let shortest_m = self.element_runs().iter().map(|r| r.length_m).fold(f64::INFINITY, f64::min);
        let tolerance_m = 1e-6 * shortest_m;
        (1..arcs.len() - 1).find(|&k| (arcs[k] - arc_length_m).abs() <= tolerance_m)
    }

    /// The element a module at `arc_length_m` rides on and its offset from that element's centre, m: the
    /// element it falls in (uniform), or the one that starts at its joint (the last, at its far end, for a
    /// module at the bottom end).
    pub fn module_element(&self, arc_length_m: f64) -> (usize, f64) {
        let runs = self.element_runs();
        if self.element_layout == ElementLayout::Uniform {
            let (n, l) = (runs[0].count, runs[0].length_m);
            let index = ((arc_length_m / l).floor() as usize).min(n - 1);
            return (index, arc_length_m - (index as f64 + 0.5) * l);
        }
        let mut first = 0;
        for r in &runs {
            if arc_length_m <= r.start_m {
                return (first, -0.5 * r.length_m);
            }
            first += r.count;
        }
        let last = runs.last().expect("a pipe has at least one run");
        (first - 1, 0.5 * last.length_m)
    }
}

/// Where a pipe's element joints are (`element_layout`): "uniform" or "joint_at_each_module".
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ElementLayout {
    #[default]
    Uniform,
    JointAtEachModule,
}

/// How a pipe bends at the joints its buoyancy modules sit on. A clamp-on module leaves the hose continuous
/// ("continuous"); "hinged" drops the bending springs there, the model of a peer code that joins two lines
/// at the module's point (docs/validation.md#the-buoyed-hose-against-moordyn). "hinged" needs every module
/// on an element joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ModuleJoints {
    #[default]
    Continuous,
    Hinged,
}

/// How the coupled miner's adaptive steps integrate (`solver.miner_integrator`): "backward_euler", first
/// order with its error estimated from the previous step's extrapolation, or "tr_bdf2", second order and
/// L-stable with an embedded estimate (physics/miner/tr_bdf2.rs), which the coupled miner then takes while
/// it cruises too. Fixed steps (`miner_step_tolerance_m_s = 0`) and the miner alone's `step` are backward Euler.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MinerIntegrator {
    #[default]
    BackwardEuler,
    TrBdf2,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ConnectorShear {
    Beam,
    Pinned,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BuoyancyModuleConfig {
    /// Along the pipe from its top (the buffer, for the hose), m.
    pub arc_length_m: f64,
    /// Buoyancy minus weight in water, N (positive lifts).
    pub net_buoyancy_n: f64,
    pub mass_kg: f64,
    pub added_mass_kg: f64,
    pub cd: f64,
    pub drag_area_m2: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BufferConfig {
    pub mass_kg: f64,
    pub volume_m3: f64,
    pub cd: f64,
    pub drag_area_m2: f64,
    pub added_mass_coefficient: f64,
    /// Distance between the lift-pipe joint on top and the hose joint below, m.
    pub height_m: f64,
    /// How the hose's top joins the buffer's bottom.
    pub hose_joint: HoseJoint,
}

/// The hose's joint at the buffer: "clamped" carries the hose's bending stiffness EI/ℓ across it, as
/// between its own elements; "pinned" carries no moment (a line end on a point, as in MoorDyn).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum HoseJoint {
    Clamped,
    Pinned,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShipConfig {
    pub heave_amplitude_m: f64,
    pub heave_period_s: f64,
    /// The heave's amplitude grows from 0 over this time (smoothly), s; 0 starts at full amplitude.
    pub heave_ramp_s: f64,
    pub dp_time_constant_s: f64,
    pub max_speed_m_s: f64,
    pub max_acceleration_m_s2: f64,
    /// The sea the ship heaves in: the regular sea of (16) above, or an irregular one.
    pub sea: SeaConfig,
    /// The heave per unit wave amplitude by wave period, for an irregular sea.
    pub heave_rao: HeaveRaoConfig,
}

/// Which sea heaves the ship: the paper's regular sea (16), with `ship.heave_amplitude_m` and
/// `ship.heave_period_s`, or an irregular sea of a spectrum with `hs_m`, `tp_s` (and `gamma`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SeaSpectrum {
    Regular,
    PiersonMoskowitz,
    Jonswap,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeaConfig {
    pub spectrum: SeaSpectrum,
    /// Significant wave height, m.
    pub hs_m: f64,
    /// Spectral peak period, s.
    pub tp_s: f64,
    /// JONSWAP's peak enhancement factor (Pierson–Moskowitz is 1).
    pub gamma: f64,
    /// Harmonic components of the realisation.
    pub components: usize,
    /// Seed of the components' frequencies and phases.
    pub seed: u64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeaveRaoConfig {
    pub period_s: Vec<f64>,
    pub amplitude_ratio: Vec<f64>,
    /// The heave's phase lead on the wave elevation, degrees.
    pub phase_deg: Vec<f64>,
}

/// The most components an irregular sea may have (each costs a sine per heave evaluation).
pub const MAX_SEA_COMPONENTS: usize = 4096;
/// The fewest: with fewer bands over 0.5-6 ωp the record's spectrum is too coarse to hold its Tp.
pub const MIN_SEA_COMPONENTS: usize = 16;
/// The significant heights and peak periods a system's irregular sea (and the env's draws of them) may
/// take, m and s: sea states 0-9 (20 m is beyond the largest recorded), wind seas and swell.
pub const SEA_HS_M: [f64; 2] = [0.0, 20.0];
pub const SEA_TP_S: [f64; 2] = [3.0, 30.0];

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PipeContactConfig {
    /// Normal contact stiffness per metre of pipe per metre of penetration, N/m².
    pub stiffness_n_m2: f64,
    pub friction_coefficient: f64,
    pub friction_speed_scale_m_s: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaterConfig {
    pub density_kg_m3: f64,
    pub depth_m: f64,
    pub gravity_m_s2: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverConfig {
    /// Miner step, s.
    pub dt_s: f64,
    /// Miner step while it cruises (both tracks commanded alike and at that speed), s: at least `dt_s`.
    /// Also the longest step the coupled miner takes when its steps adapt.
    pub miner_cruise_dt_s: f64,
    /// Local error per step that the coupled miner's steps keep under while it does not cruise, m/s: its
    /// steps then adapt from `miner_min_dt_s` to `miner_cruise_dt_s`. 0 (the default when the key is
    /// absent) takes fixed `dt_s` steps, as the miner alone always does.
    #[serde(default)]
    pub miner_step_tolerance_m_s: f64,
    /// The shortest adaptive miner step, s: at most `miner_cruise_dt_s` (absent: `dt_s`).
    #[serde(default)]
    pub miner_min_dt_s: Option<f64>,
    /// The method of the coupled miner's adaptive steps (absent: backward Euler).
    #[serde(default)]
    pub miner_integrator: MinerIntegrator,
    /// The longest adaptive miner step, s (absent: `miner_cruise_dt_s`): up to `MAX_DT_S`, or
    /// `MAX_TR_BDF2_DT_S` with `miner_integrator = "tr_bdf2"`.
    #[serde(default)]
    pub miner_max_dt_s: Option<f64>,
    /// Pipeline (ship, lift pipe, buffer, hose) step, s.
    pub pipe_dt_s: f64,
    /// How often the pipeline's Jacobian is recomputed and refactored, s of simulated time.
    pub pipe_jacobian_refresh_s: f64,
    /// θ of the pipeline's linearly implicit θ-method: 1 backward Euler, 1/2 the trapezoidal rule.
    pub pipe_theta: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MinerConfig {
    pub elements_per_track: u32,
    pub mass_air_kg: f64,
    pub mass_water_kg: f64,
    pub length_m: f64,
    pub width_m: f64,
    pub height_m: f64,
    pub track_width_m: f64,
    pub contact_length_m: f64,
    pub track_spacing_m: f64,
    pub grouser_height_m: f64,
    pub cg_from_contact_rear_m: f64,
    pub cg_from_side_m: f64,
    pub cg_above_track_bottom_m: f64,
    pub road_wheels_per_track: u32,
    pub track_pitch_m: f64,
    pub road_wheel_diameter_m: f64,
    pub internal_resistance_coefficient: f64,
    pub drag_coefficient: f64,
    pub added_mass_coefficient: f64,
    pub drive: DriveConfig,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriveConfig {
    pub time_constant_s: f64,
    pub max_speed_m_s: f64,
    pub max_acceleration_m_s2: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SedimentConfig {
    pub density_kg_m3: f64,
    pub k_c: f64,
    pub k_phi: f64,
    pub n: f64,
    pub cohesion_pa: f64,
    pub phi_deg: f64,
    pub k_omega_m: f64,
    pub k_r: f64,
    pub n_c: f64,
    pub n_gamma: f64,
    pub damping_pa_s_per_m: f64,
    pub shear_speed_floor_m_s: f64,
    pub resistance_speed_scale_m_s: f64,
}

/// Largest element count per track that is accepted: far past convergence, small enough to stay fast.
pub const MAX_ELEMENTS_PER_TRACK: u32 = 10_000;
/// Largest miner step accepted; the soil's heave/pitch modes (about 12 rad/s) are not resolved beyond it.
pub const MAX_DT_S: f64 = 0.05;

/// Largest adaptive TR-BDF2 miner step accepted: its embedded estimate covers the heave and pitch
/// velocities, so the longer step is taken only where they are resolved; one pipeline step.
pub const MAX_TR_BDF2_DT_S: f64 = 0.1;

/// Largest pipeline step accepted; beyond it the heave (8 s) and pendulum motions lose accuracy.
pub const MAX_PIPE_DT_S: f64 = 0.5;

fn check_pipe(c: &mut Checker, name: &str, p: &PipeConfig) {
    let key = |k: &str| format!("{name}.{k}");
    c.positive(&key("length_m"), p.length_m);
    c.positive(&key("outer_diameter_m"), p.outer_diameter_m);
    c.physical(&key("outer_diameter_m"), p.outer_diameter_m, 0.0, 2.0, "risers and hoses are under 2 m across");
    c.non_negative(&key("inner_diameter_m"), p.inner_diameter_m);
    if p.inner_diameter_m >= p.outer_diameter_m {
        c.fail(
            &key("inner_diameter_m"),
            p.inner_diameter_m,
            format!("must be below {name}.outer_diameter_m = {}", p.outer_diameter_m),
        );
    }
    c.positive(&key("density_kg_m3"), p.density_kg_m3);
    c.physical(&key("density_kg_m3"), p.density_kg_m3, 100.0, 20_000.0, "pipe materials, syntactic foam to tungsten");
    c.positive(&key("youngs_modulus_pa"), p.youngs_modulus_pa);
    c.physical(&key("youngs_modulus_pa"), p.youngs_modulus_pa, 1.0e6, 5.0e11, "rubber composites to steel's 206 GPa");
    c.positive(&key("shear_modulus_pa"), p.shear_modulus_pa);
    c.physical(&key("shear_modulus_pa"), p.shear_modulus_pa, 1.0e5, 2.0e11, "rubber composites to steel's 79 GPa");
    c.positive(&key("element_length_m"), p.element_length_m);
    if p.element_length_m > p.length_m {
        c.fail(
            &key("element_length_m"),
            p.element_length_m,
            format!("must not exceed {name}.length_m = {}", p.length_m),
        );
    }
    // Lengths in messages, to the micrometre: a joint's arc length is a sum of divided lengths.
    let metres = |x: f64| (x * 1e6).round() / 1e6;
    // The layout is only made from lengths that are themselves valid (modules off the pipe make no joint).
    let layout_valid = p.length_m > 0.0 && p.element_length_m > 0.0 && p.element_length_m <= p.length_m;
    // Counted without laying it out: a tiny element length must be refused, not allocated.
    let count_valid = layout_valid && p.element_count() <= MAX_PIPE_ELEMENTS as f64;
    if layout_valid {
        if !count_valid {
            c.fail(
                &key("element_length_m"),
                p.element_length_m,
                format!("gives more than {MAX_PIPE_ELEMENTS} elements"),
            );
        }
        if p.element_layout == ElementLayout::JointAtEachModule {
            let shortest_m = MIN_ELEMENT_FRACTION * p.element_length_m;
            for (i, m) in p.buoyancy_modules.iter().enumerate() {
                let s_m = m.arc_length_m;
                if !p.is_inside(s_m) {
                    continue;
                }
                // The nearest other joint: an end, or another module's (at another arc length).
                let ends = [(0.0, format!("the top of the {name}")), (p.length_m, format!("the bottom of the {name}"))];
                let others = p
                    .buoyancy_modules
                    .iter()
                    .enumerate()
                    .filter(|(j, o)| *j != i && o.arc_length_m != s_m && p.is_inside(o.arc_length_m));
                let nearest = ends
                    .into_iter()
                    .chain(
                        others.map(|(j, o)| (o.arc_length_m, format!("buoyancy_modules[{j}] at {} m", o.arc_length_m))),
                    )
                    .map(|(arc, what)| ((arc - s_m).abs(), what))
                    .min_by(|a, b| a.0.total_cmp(&b.0));
                if let Some((distance_m, what)) = nearest.filter(|(d, _)| *d < shortest_m) {
                    let hinged = p.module_joints == ModuleJoints::Hinged;
                    c.fail(
                        &format!("{name}.buoyancy_modules[{i}].arc_length_m"),
                        s_m,
                        format!(
                            "is {} m from {what}; with {name}.element_layout = \"joint_at_each_module\" each module \
                             has a joint of its own, and the elements between must be at least {} m \
                             ({MIN_ELEMENT_FRACTION} x {name}.element_length_m): move it{}, give a shorter \
                             {name}.element_length_m, or use element_layout = \"uniform\"",
                            metres(distance_m),
                            metres(shortest_m),
                            if hinged {
                                " (to another module's arc length, or that far away)"
                            } else {
                                " (to an end, to another module's arc length, or that far away)"
                            },
                        ),
                    );
                }
            }
        }
    }
    c.non_negative(&key("cd_normal"), p.cd_normal);
    c.non_negative(&key("cd_tangential"), p.cd_tangential);
    c.non_negative(&key("ca_normal"), p.ca_normal);
    c.non_negative(&key("structural_damping_s"), p.structural_damping_s);
    for (i, m) in p.buoyancy_modules.iter().enumerate() {
        let mk = |k: &str| format!("{name}.buoyancy_modules[{i}].{k}");
        c.within(&mk("arc_length_m"), m.arc_length_m, 0.0, true, p.length_m, true);
        if !m.net_buoyancy_n.is_finite() {
            c.fail(&mk("net_buoyancy_n"), m.net_buoyancy_n, "must be a finite force");
        }
        c.non_negative(&mk("mass_kg"), m.mass_kg);
        c.non_negative(&mk("added_mass_kg"), m.added_mass_kg);
        c.non_negative(&mk("cd"), m.cd);
        c.non_negative(&mk("drag_area_m2"), m.drag_area_m2);
        // Only a module within the pipe (checked above) can be on one of its joints, of a valid layout.
        let on_pipe = (0.0..=p.length_m).contains(&m.arc_length_m);
        if p.module_joints == ModuleJoints::Hinged && count_valid && on_pipe && p.joint_at(m.arc_length_m).is_none() {
            let arcs = p.joint_arcs_m();
            let inner = &arcs[1..arcs.len() - 1];
            let nearest = if inner.is_empty() {
                format!("{name} is one element, with no joint between its ends")
            } else {
                let below = inner.iter().copied().rfind(|&a| a < m.arc_length_m);
                let above = inner.iter().copied().find(|&a| a > m.arc_length_m);
                let around: Vec<String> = below.into_iter().chain(above).map(|a| format!("{} m", metres(a))).collect();
                let spacing = match p.element_layout {
                    ElementLayout::Uniform => format!("joints every {} m", metres(arcs[1])),
                    ElementLayout::JointAtEachModule => "joints at the modules and between them".to_string(),
                };
                format!("{spacing}; the nearest {}", around.join(" and "))
            };
            c.fail(
                &mk("arc_length_m"),
                m.arc_length_m,
                format!(
                    "must sit on an element joint between the ends when {name}.module_joints = \"hinged\" ({nearest})"
                ),
            );
        }
    }
}

/// Largest element count per pipe.
pub const MAX_PIPE_ELEMENTS: usize = 2000;

/// Collects range problems with their dotted keys so one error can report them all.
struct Checker {
    problems: Vec<Problem>,
}

impl Checker {
    fn fail(&mut self, key: &str, value: impl ToString, allowed: impl Into<String>) {
        self.problems.push(Problem { key: key.to_string(), value: value.to_string(), allowed: allowed.into() });
    }
    // Comparisons are written so that NaN fails every check.
    fn positive(&mut self, key: &str, v: f64) {
        if !(v > 0.0 && v.is_finite()) {
            self.fail(key, v, "must be a finite number > 0");
        }
    }
    fn non_negative(&mut self, key: &str, v: f64) {
        if !(v >= 0.0 && v.is_finite()) {
            self.fail(key, v, "must be a finite number >= 0");
        }
    }
    /// A value inside its physical range, `reason` saying where the bounds come from; not said twice for a
    /// key an earlier check of the same value refused.
    fn physical(&mut self, key: &str, v: f64, lo: f64, hi: f64, reason: &str) {
        let inside = (lo..=hi).contains(&v);
        if !inside && !self.problems.iter().any(|p| p.key == key) {
            self.fail(key, v, format!("must be in [{lo}, {hi}] ({reason})"));
        }
    }
    fn within(&mut self, key: &str, v: f64, lo: f64, lo_inclusive: bool, hi: f64, hi_inclusive: bool) {
        let above = if lo_inclusive { v >= lo } else { v > lo };
        let below = if hi_inclusive { v <= hi } else { v < hi };
        if !(above && below) {
            let open = if lo_inclusive { "[" } else { "(" };
            let close = if hi_inclusive { "]" } else { ")" };
            self.fail(key, v, format!("must be in {open}{lo}, {hi}{close}"));
        }
    }
}

impl SystemConfig {
    /// How far the buffer hangs above the seafloor with the lift pipe straight down, m: the drop the hose
    /// must span to the miner.
    pub fn buffer_above_seafloor_m(&self) -> f64 {
        self.water.depth_m - (self.lift_pipe.length_m + self.buffer.height_m)
    }

    /// Range checks of every value, and of the relations between values that geometry needs.
    pub fn validate(&self) -> Vec<Problem> {
        let mut c = Checker { problems: Vec::new() };
        let w = &self.water;
        c.positive("water.density_kg_m3", w.density_kg_m3);
        c.physical(
            "water.density_kg_m3",
            w.density_kg_m3,
            990.0,
            1100.0,
            "fresh water to dense brine; seawater about 1,025",
        );
        c.positive("water.depth_m", w.depth_m);
        c.physical("water.depth_m", w.depth_m, 10.0, 11_000.0, "the ocean's deepest is under 11 km");
        c.positive("water.gravity_m_s2", w.gravity_m_s2);
        c.physical("water.gravity_m_s2", w.gravity_m_s2, 9.7, 9.9, "Earth's, 9.78 at the equator to 9.83 at the poles");
        c.within("solver.dt_s", self.solver.dt_s, 0.0, false, MAX_DT_S, true);
        if !(self.solver.miner_cruise_dt_s >= self.solver.dt_s && self.solver.miner_cruise_dt_s <= MAX_DT_S) {
            c.fail(
                "solver.miner_cruise_dt_s",
                self.solver.miner_cruise_dt_s,
                format!("must be in [solver.dt_s = {}, {MAX_DT_S}] s", self.solver.dt_s),
            );
        }
        c.non_negative("solver.miner_step_tolerance_m_s", self.solver.miner_step_tolerance_m_s);
        if let Some(min) = self.solver.miner_min_dt_s {
            // Not tied to dt_s: a fixed-step reference may set dt_s below it (with the tolerance at 0).
            if !(min > 0.0 && min <= self.solver.miner_cruise_dt_s) {
                c.fail(
                    "solver.miner_min_dt_s",
                    min,
                    format!(
                        "must be in (0, solver.miner_cruise_dt_s = {}] s (the longest adaptive step)",
                        self.solver.miner_cruise_dt_s
                    ),
                );
            }
        }
        if let Some(max) = self.solver.miner_max_dt_s {
            let min = self.solver.miner_min_dt_s.unwrap_or(self.solver.dt_s);
            let (limit, why) = match self.solver.miner_integrator {
                MinerIntegrator::BackwardEuler => (MAX_DT_S, "with solver.miner_integrator = \"backward_euler\""),
                MinerIntegrator::TrBdf2 => (MAX_TR_BDF2_DT_S, "with solver.miner_integrator = \"tr_bdf2\""),
            };
            if !(max >= min && max <= limit) {
                c.fail(
                    "solver.miner_max_dt_s",
                    max,
                    format!("must be in [the shortest adaptive step {min}, {limit}] s {why}"),
                );
            }
        }
        c.within("solver.pipe_dt_s", self.solver.pipe_dt_s, 0.0, false, MAX_PIPE_DT_S, true);
        c.positive("solver.pipe_jacobian_refresh_s", self.solver.pipe_jacobian_refresh_s);
        // Below 1/2 the θ-method amplifies every stiff mode.
        c.within("solver.pipe_theta", self.solver.pipe_theta, 0.5, true, 1.0, true);

        let m = &self.miner;
        if !(1..=MAX_ELEMENTS_PER_TRACK).contains(&m.elements_per_track) {
            c.fail(
                "miner.elements_per_track",
                m.elements_per_track,
                format!("must be an integer in [1, {MAX_ELEMENTS_PER_TRACK}]"),
            );
        }
        c.positive("miner.mass_air_kg", m.mass_air_kg);
        c.physical(
            "miner.mass_air_kg",
            m.mass_air_kg,
            100.0,
            1.0e6,
            "a seafloor vehicle: the paper's 32 t, the largest built a few hundred t",
        );
        c.positive("miner.mass_water_kg", m.mass_water_kg);
        if m.mass_water_kg > m.mass_air_kg {
            c.fail(
                "miner.mass_water_kg",
                m.mass_water_kg,
                format!(
                    "must not exceed miner.mass_air_kg = {} (the displaced volume would be negative)",
                    m.mass_air_kg
                ),
            );
        }
        for (key, v) in [("miner.length_m", m.length_m), ("miner.width_m", m.width_m), ("miner.height_m", m.height_m)] {
            c.physical(key, v, 0.1, 50.0, "a seafloor vehicle's size, the paper's 9.2 x 5.2 x 3 m");
        }
        for (key, v) in [
            ("miner.length_m", m.length_m),
            ("miner.width_m", m.width_m),
            ("miner.height_m", m.height_m),
            ("miner.track_width_m", m.track_width_m),
            ("miner.contact_length_m", m.contact_length_m),
            ("miner.track_spacing_m", m.track_spacing_m),
            ("miner.cg_above_track_bottom_m", m.cg_above_track_bottom_m),
            ("miner.track_pitch_m", m.track_pitch_m),
            ("miner.road_wheel_diameter_m", m.road_wheel_diameter_m),
        ] {
            c.positive(key, v);
        }
        c.non_negative("miner.grouser_height_m", m.grouser_height_m);
        if m.contact_length_m > m.length_m {
            c.fail(
                "miner.contact_length_m",
                m.contact_length_m,
                format!("must not exceed miner.length_m = {}", m.length_m),
            );
        }
        if m.track_spacing_m < m.track_width_m {
            c.fail(
                "miner.track_spacing_m",
                m.track_spacing_m,
                format!("must be at least miner.track_width_m = {} (the tracks would overlap)", m.track_width_m),
            );
        }
        if m.track_spacing_m + m.track_width_m > m.width_m * (1.0 + 1e-9) {
            c.fail(
                "miner.track_spacing_m",
                m.track_spacing_m,
                format!("plus miner.track_width_m = {} must not exceed miner.width_m = {}", m.track_width_m, m.width_m),
            );
        }
        c.within("miner.cg_from_contact_rear_m", m.cg_from_contact_rear_m, 0.0, false, m.contact_length_m, false);
        c.within("miner.cg_from_side_m", m.cg_from_side_m, 0.0, false, m.width_m, false);
        if m.road_wheels_per_track == 0 {
            c.fail("miner.road_wheels_per_track", 0, "must be an integer >= 1");
        }
        c.within("miner.internal_resistance_coefficient", m.internal_resistance_coefficient, 0.0, true, 1.0, true);
        c.non_negative("miner.drag_coefficient", m.drag_coefficient);
        c.non_negative("miner.added_mass_coefficient", m.added_mass_coefficient);
        c.non_negative("miner.drive.time_constant_s", m.drive.time_constant_s);
        c.positive("miner.drive.max_speed_m_s", m.drive.max_speed_m_s);
        c.physical("miner.drive.max_speed_m_s", m.drive.max_speed_m_s, 0.0, 5.0, "a tracked vehicle on soft sediment");
        c.positive("miner.drive.max_acceleration_m_s2", m.drive.max_acceleration_m_s2);

        let s = &self.sediment;
        c.positive("sediment.density_kg_m3", s.density_kg_m3);
        c.physical("sediment.density_kg_m3", s.density_kg_m3, 0.0, 3000.0, "a soil's grains are about 2,650 kg/m^3");
        if s.density_kg_m3 < w.density_kg_m3 {
            c.fail(
                "sediment.density_kg_m3",
                s.density_kg_m3,
                format!("must be at least water.density_kg_m3 = {} (negative buoyant unit weight)", w.density_kg_m3),
            );
        }
        c.non_negative("sediment.k_c", s.k_c);
        c.non_negative("sediment.k_phi", s.k_phi);
        if s.k_c.is_finite() && s.k_phi.is_finite() && s.k_c + s.k_phi <= 0.0 {
            c.fail("sediment.k_phi", s.k_phi, "sediment.k_c and sediment.k_phi must not both be 0 (no bearing)");
        }
        c.within("sediment.n", s.n, 0.0, false, 2.0, true);
        c.non_negative("sediment.cohesion_pa", s.cohesion_pa);
        c.physical(
            "sediment.cohesion_pa",
            s.cohesion_pa,
            0.0,
            1.0e6,
            "up to a very stiff clay; seafloor sediments a few kPa",
        );
        c.within("sediment.phi_deg", s.phi_deg, 0.0, true, 45.0, false);
        c.positive("sediment.k_omega_m", s.k_omega_m);
        c.within("sediment.k_r", s.k_r, 0.0, false, 1.0, false);
        c.positive("sediment.n_c", s.n_c);
        c.non_negative("sediment.n_gamma", s.n_gamma);
        if s.phi_deg == 0.0 && s.n_gamma > 0.0 {
            c.fail(
                "sediment.n_gamma",
                s.n_gamma,
                "must be 0 when sediment.phi_deg = 0 (K_gamma = (2 N_gamma / tan(phi) + 1) cos^2(phi) diverges)",
            );
        }
        c.non_negative("sediment.damping_pa_s_per_m", s.damping_pa_s_per_m);
        c.positive("sediment.shear_speed_floor_m_s", s.shear_speed_floor_m_s);
        c.positive("sediment.resistance_speed_scale_m_s", s.resistance_speed_scale_m_s);

        c.positive("contents.density_kg_m3", self.contents.density_kg_m3);
        for (name, pipe) in [("lift_pipe", &self.lift_pipe), ("hose", &self.hose)] {
            check_pipe(&mut c, name, pipe);
        }
        // The buffer hangs from the lift pipe's lower end: it must stay above the seafloor.
        let hanging_m = self.lift_pipe.length_m + self.buffer.height_m;
        if hanging_m >= w.depth_m && !c.problems.iter().any(|p| p.key == "water.depth_m") {
            c.fail(
                "water.depth_m",
                w.depth_m,
                format!(
                    "must exceed lift_pipe.length_m + buffer.height_m = {hanging_m} m (the buffer would be in the seafloor)"
                ),
            );
        }
        // The hose hangs from the buffer to the miner on the seafloor: shorter than that drop, no start exists.
        let drop_m = self.buffer_above_seafloor_m();
        if drop_m > 0.0 && self.hose.length_m <= drop_m && !c.problems.iter().any(|p| p.key == "hose.length_m") {
            c.fail(
                "hose.length_m",
                self.hose.length_m,
                format!(
                    "must exceed water.depth_m - lift_pipe.length_m - buffer.height_m = {drop_m} m (the hose \
                     would not reach the seafloor from the buffer)"
                ),
            );
        }
        let b = &self.buffer;
        c.positive("buffer.mass_kg", b.mass_kg);
        c.physical("buffer.mass_kg", b.mass_kg, 0.0, 1.0e6, "a subsea buffer: the paper's 12 t");
        c.non_negative("buffer.volume_m3", b.volume_m3);
        c.non_negative("buffer.cd", b.cd);
        c.non_negative("buffer.drag_area_m2", b.drag_area_m2);
        c.non_negative("buffer.added_mass_coefficient", b.added_mass_coefficient);
        c.positive("buffer.height_m", b.height_m);
        let sh = &self.ship;
        c.non_negative("ship.heave_amplitude_m", sh.heave_amplitude_m);
        c.physical("ship.heave_amplitude_m", sh.heave_amplitude_m, 0.0, 15.0, "a ship's heave in the roughest seas");
        c.positive("ship.heave_period_s", sh.heave_period_s);
        let shortest = (10.0 * self.solver.pipe_dt_s).max(2.0);
        c.physical(
            "ship.heave_period_s",
            sh.heave_period_s,
            shortest,
            60.0,
            "ocean waves of 2-30 s; at least 10 pipeline steps (solver.pipe_dt_s) a period",
        );
        c.non_negative("ship.heave_ramp_s", sh.heave_ramp_s);
        let sea = &sh.sea;
        c.non_negative("ship.sea.hs_m", sea.hs_m);
        c.physical(
            "ship.sea.hs_m",
            sea.hs_m,
            SEA_HS_M[0],
            SEA_HS_M[1],
            "sea states 0-9; 20 m is beyond the largest recorded",
        );
        // 5 pipeline steps in the shortest component's period, where the regular sea asks 10 in its one: the
        // shortest components carry a sliver of the energy (0.1 % above 6 ωp), and the RAO takes most of
        // what is left (the default's 0 at 3 s).
        let shortest_tp = (30.0 * self.solver.pipe_dt_s).max(SEA_TP_S[0]);
        c.positive("ship.sea.tp_s", sea.tp_s);
        c.physical(
            "ship.sea.tp_s",
            sea.tp_s,
            shortest_tp,
            SEA_TP_S[1],
            "wind seas and swell of 3-30 s; at least 5 pipeline steps (solver.pipe_dt_s) in the period of the \
             shortest component, tp_s / 6",
        );
        c.physical("ship.sea.gamma", sea.gamma, 1.0, 7.0, "DNV-RP-C205's range for JONSWAP's peak enhancement");
        if !(MIN_SEA_COMPONENTS..=MAX_SEA_COMPONENTS).contains(&sea.components) {
            c.fail(
                "ship.sea.components",
                sea.components,
                format!("must be from {MIN_SEA_COMPONENTS} to {MAX_SEA_COMPONENTS}"),
            );
        }
        let rao = &sh.heave_rao;
        let n = rao.period_s.len();
        if n < 2 {
            c.fail("ship.heave_rao.period_s", format!("{n} periods"), "needs at least 2 periods");
        }
        for (key, len) in [
            ("ship.heave_rao.amplitude_ratio", rao.amplitude_ratio.len()),
            ("ship.heave_rao.phase_deg", rao.phase_deg.len()),
        ] {
            if len != n {
                c.fail(key, format!("{len} values"), format!("needs one value per ship.heave_rao.period_s ({n})"));
            }
        }
        for (i, p) in rao.period_s.iter().enumerate() {
            c.positive(&format!("ship.heave_rao.period_s[{i}]"), *p);
            if i > 0 && !(*p > rao.period_s[i - 1]) {
                c.fail(&format!("ship.heave_rao.period_s[{i}]"), p, "the periods must increase");
            }
        }
        for (i, r) in rao.amplitude_ratio.iter().enumerate() {
            c.non_negative(&format!("ship.heave_rao.amplitude_ratio[{i}]"), *r);
            c.physical(
                &format!("ship.heave_rao.amplitude_ratio[{i}]"),
                *r,
                0.0,
                5.0,
                "a ship's heave per unit wave amplitude",
            );
        }
        for (i, d) in rao.phase_deg.iter().enumerate() {
            c.physical(&format!("ship.heave_rao.phase_deg[{i}]"), *d, -360.0, 360.0, "a phase in degrees");
        }
        c.non_negative("ship.dp_time_constant_s", sh.dp_time_constant_s);
        c.positive("ship.max_speed_m_s", sh.max_speed_m_s);
        c.physical("ship.max_speed_m_s", sh.max_speed_m_s, 0.0, 10.0, "a ship towing a lift pipe");
        c.positive("ship.max_acceleration_m_s2", sh.max_acceleration_m_s2);
        let pc = &self.pipe_contact;
        c.non_negative("pipe_contact.stiffness_n_m2", pc.stiffness_n_m2);
        c.non_negative("pipe_contact.friction_coefficient", pc.friction_coefficient);
        c.positive("pipe_contact.friction_speed_scale_m_s", pc.friction_speed_scale_m_s);

        for (i, v) in self.coupling.attachment_body_m.iter().enumerate() {
            let half = [m.length_m, m.width_m, m.height_m][i];
            if !(v.is_finite() && v.abs() <= half) {
                c.fail(
                    &format!("coupling.attachment_body_m[{i}]"),
                    v,
                    format!(
                        "must be a finite coordinate within ±{half} m of the mass centre (the miner's {})",
                        ["length", "width", "height"][i]
                    ),
                );
            }
        }
        let k = &self.controller;
        c.within("controller.cruise_speed_m_s", k.cruise_speed_m_s, 0.0, false, m.drive.max_speed_m_s, true);
        c.within("controller.turn_speed_m_s", k.turn_speed_m_s, 0.0, false, m.drive.max_speed_m_s, true);
        c.non_negative("controller.turn_preview_m", k.turn_preview_m);
        c.non_negative("controller.cross_track_gain_per_m", k.cross_track_gain_per_m);
        c.within("controller.max_intercept_angle_deg", k.max_intercept_angle_deg, 0.0, true, 90.0, false);
        c.non_negative("controller.heading_lead_m", k.heading_lead_m);
        c.within("controller.heading_deadband_deg", k.heading_deadband_deg, 0.0, true, 90.0, false);
        c.within(
            "controller.turn_track_difference_m_s",
            k.turn_track_difference_m_s,
            0.0,
            false,
            2.0 * m.drive.max_speed_m_s,
            true,
        );
        c.non_negative("controller.start_ramp_s", k.start_ramp_s);
        c.within("controller.update_interval_s", k.update_interval_s, 0.0, false, 60.0, true);
        if !is_whole_number_of_steps(k.update_interval_s, self.solver.pipe_dt_s) {
            c.fail(
                "controller.update_interval_s",
                k.update_interval_s,
                format!("must be a whole number of pipeline steps (solver.pipe_dt_s = {} s)", self.solver.pipe_dt_s),
            );
        }
        c.non_negative("controller.track_rate_limit_m_s2", k.track_rate_limit_m_s2);
        c.within(
            "controller.cruise_speed_after_first_turn_m_s",
            k.cruise_speed_after_first_turn_m_s,
            0.0,
            true,
            m.drive.max_speed_m_s,
            true,
        );
        c.positive("controller.completion_tolerance_m", k.completion_tolerance_m);
        c.positive("controller.completion_cross_track_m", k.completion_cross_track_m);
        c.non_negative("controller.buffer_trail_distance_m", k.buffer_trail_distance_m);
        c.non_negative("controller.ship_position_gain_per_s", k.ship_position_gain_per_s);
        let l = &self.limits;
        c.within("limits.lift_deflection_max_deg", l.lift_deflection_max_deg, 0.0, false, 90.0, false);
        c.positive("limits.hose_tension_rating_n", l.hose_tension_rating_n);
        c.within("limits.hose_stretch_max_fraction", l.hose_stretch_max_fraction, 0.0, false, 1.0, true);
        c.within("limits.stuck_slip", l.stuck_slip, 0.0, false, 1.0, true);
        c.positive("limits.stuck_time_s", l.stuck_time_s);
        c.non_negative("limits.buffer_clearance_min_m", l.buffer_clearance_min_m);
        c.positive("limits.time_cap_s", l.time_cap_s);
        c.positive("limits.cross_track_max_m", l.cross_track_max_m);
        c.problems
    }
}

/// Whether `interval_s` is a whole number (>= 1) of steps of `step_s`, to 1e-6 of a step: the one rule for
/// the intervals that are taken as that many pipeline steps (the controller's update, the env's control
/// step). Not finite or not positive counts as whole, left to the value's own range check.
pub fn is_whole_number_of_steps(interval_s: f64, step_s: f64) -> bool {
    let steps = interval_s / step_s;
    if !(steps.is_finite() && steps > 0.0) {
        return true;
    }
    steps.round() >= 1.0 && (steps - steps.round()).abs() <= 1e-6 * steps.max(1.0)
}
