//! Level 1 of `deepsea validate`: the model against closed forms (docs/model.md#miner-closed-forms,
//! docs/model.md#pipeline-closed-forms), one function per case, each returning rows of (quantity,
//! reference, ours, error, tolerance, source) and, where a curve says more than a number, the curves to
//! plot. The Rust tests assert on these same rows, so each closed form and each tolerance is written once,
//! here.
//!
//! The closed forms take the paper's table values by hand (the `PAPER_*` constants), not from the
//! configuration: a reference read through the code it checks would not be independent. One exception,
//! said beside it: the pipe in current takes the pipe's section, drag and weight from the configuration
//! and the built bodies, as its closed form checks the balance of those loads, not their values. The
//! cases run the model from `configs/system/paper.toml` (the caller passes it in) through public APIs
//! only.
//!
//! Every tolerance is fixed here, before any run, as a bound on the reference's own uncertainty (the
//! closed form's idealisation, the discretisation, a quoted value's significant figures); the comment
//! beside it says which. Several bounds are generous against the errors measured (the report shows both).

use std::f64::consts::{E, PI};
use std::time::Instant;

use nalgebra::{DMatrix, UnitQuaternion, Vector3};
use serde::Serialize;

use crate::config::SystemConfig;
use crate::error::Result;
use crate::physics::CoupledSystem;
use crate::physics::{
    build_pipeline, hanging_orientation, prestretch_hanging, static_pipeline, Attachment, Body, Chain, Connector,
    ContactModel, Drag, EndJoint, Integrator, Part,
};
use crate::physics::{CurrentPoint, CurrentProfile, Ocean};
use crate::physics::{Miner, LEFT, RIGHT};
use crate::physics::{Seafloor, Sediment};
use ErrorKind::{Absolute, Relative};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ErrorKind {
    /// ours / reference − 1.
    Relative,
    /// ours − reference, in the row's unit.
    Absolute,
}

/// One compared quantity. Field names are the report's row keys (the Python side adds `level` and `plot`).
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    pub case: String,
    pub quantity: String,
    pub unit: String,
    pub reference: f64,
    pub ours: f64,
    pub error: f64,
    pub error_kind: ErrorKind,
    pub tolerance: f64,
    pub passed: bool,
    pub reference_source: String,
    pub note: String,
}

/// One line of a plot: `points` are drawn as markers (the model's discrete values), lines as lines.
#[derive(Debug, Clone, Serialize)]
pub struct Series {
    pub label: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub points: bool,
}

#[derive(Debug, Clone, Serialize)]
pub struct Curve {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub log_x: bool,
    pub series: Vec<Series>,
}

/// A case's rows and curves, and how long it took.
#[derive(Debug, Clone, Serialize)]
pub struct Case {
    pub case: String,
    pub title: String,
    pub rows: Vec<Row>,
    pub curves: Vec<Curve>,
    pub wall_s: f64,
}

impl Case {
    fn new(case: &str, title: &str) -> Self {
        Case { case: case.into(), title: title.into(), rows: Vec::new(), curves: Vec::new(), wall_s: 0.0 }
    }

    /// A row of `kind` (relative: ours / reference − 1; absolute: ours − reference, in `unit`), passed
    /// when its error is within `tolerance`.
    fn row(
        &mut self,
        kind: ErrorKind,
        quantity: &str,
        unit: &str,
        reference: f64,
        ours: f64,
        tolerance: f64,
        source: &str,
        note: &str,
    ) {
        let error = match kind {
            ErrorKind::Relative => ours / reference - 1.0,
            ErrorKind::Absolute => ours - reference,
        };
        self.rows.push(Row {
            case: self.case.clone(),
            quantity: quantity.into(),
            unit: unit.into(),
            reference,
            ours,
            error,
            error_kind: kind,
            tolerance,
            // A NaN error fails.
            passed: error.abs() <= tolerance,
            reference_source: source.into(),
            note: note.into(),
        });
    }

    /// For the Rust tests: prints every row and panics naming those outside their tolerance.
    pub fn assert_passed(&self) {
        for r in &self.rows {
            println!(
                "{} | {}: ours {:.6e} vs {:.6e} {} ({:?} error {:+.3e}, tolerance {:.1e}) {}",
                r.case,
                r.quantity,
                r.ours,
                r.reference,
                r.unit,
                r.error_kind,
                r.error,
                r.tolerance,
                if r.passed { "ok" } else { "FAILED" }
            );
        }
        let failed: Vec<&str> = self.rows.iter().filter(|r| !r.passed).map(|r| r.quantity.as_str()).collect();
        assert!(!self.rows.is_empty(), "{}: no rows", self.case);
        assert!(failed.is_empty(), "{}: outside tolerance: {failed:?}", self.case);
    }
}

pub type CaseFn = fn(&SystemConfig) -> Result<Case>;

/// The quick subset, in report order: every case but the 1800 s coupled tow.
pub const QUICK_CASES: [CaseFn; 11] = [
    static_sinkage,
    pitch_trim,
    thrust_slip,
    resistance_terms,
    steady_straight_run,
    hanging_chain_modes,
    cantilever,
    axial_stretch,
    catenary,
    pipe_in_current,
    seabed_contact_creep,
];
/// What the full report adds.
pub const FULL_ONLY_CASES: [CaseFn; 1] = [steady_tow_vs_static];

/// Runs the cases (all, or the quick subset), each timed. A case whose run fails is an error, not a row.
pub fn run(config: &SystemConfig, quick: bool) -> Result<Vec<Case>> {
    let mut out = Vec::new();
    let extra: &[CaseFn] = if quick { &[] } else { &FULL_ONLY_CASES };
    for run_case in QUICK_CASES.iter().chain(extra) {
        let start = Instant::now();
        let mut case = run_case(config)?;
        case.wall_s = start.elapsed().as_secs_f64();
        out.push(case);
    }
    Ok(out)
}

/// The cases as JSON text (what the Python binding returns).
pub fn run_json(config: &SystemConfig, quick: bool) -> Result<String> {
    Ok(serde_json::to_string(&run(config, quick)?).expect("rows and curves always serialise"))
}

// ---------------------------------------------------------------------------------------------------
// Closed forms (docs/model.md#miner-closed-forms), with the paper's table values by hand.

/// W = 11.7 t · 9.81 (the miner's mass in water), N.
pub const PAPER_WEIGHT_IN_WATER_N: f64 = 11_700.0 * 9.81;
/// Track width D and contact length L1, m.
pub const PAPER_TRACK_WIDTH_M: f64 = 1.7;
pub const PAPER_CONTACT_LENGTH_M: f64 = 6.2;
/// Bekker's exponent n and modulus k_c/D + k_φ (k_c = 1600 N/m^(n+1), k_φ = 77 000 N/m^(n+2)).
pub const PAPER_SINKAGE_EXPONENT: f64 = 0.56;
pub const PAPER_BEKKER_MODULUS: f64 = 1600.0 / 1.7 + 77_000.0;
/// Cohesion c (Pa), friction angle φ (deg), grouser height h (m), K_r, K_ω (m).
pub const PAPER_COHESION_PA: f64 = 4000.0;
pub const PAPER_PHI_DEG: f64 = 5.0;
pub const PAPER_GROUSER_HEIGHT_M: f64 = 0.13;
pub const PAPER_K_R: f64 = 0.28;
pub const PAPER_K_OMEGA_M: f64 = 0.035;

/// docs/model.md#miner-closed-forms: z0 = (W / (2 D L1 (k_c/D + k_phi)))^(1/n), about 8.6 mm.
pub fn closed_form_static_sinkage_m() -> f64 {
    (PAPER_WEIGHT_IN_WATER_N / (2.0 * PAPER_TRACK_WIDTH_M * PAPER_CONTACT_LENGTH_M * PAPER_BEKKER_MODULUS))
        .powf(1.0 / PAPER_SINKAGE_EXPONENT)
}

/// Pitch trim from the continuous moment balance: (pitch rad, mean sinkage m). Sinkage along the track is
/// h + s·sin θ (θ the pitch, positive nose down, s from the mass centre, rear at -3.0 m, front at 3.2 m);
/// vertical balance 2 D K ∫ (h + s sin θ)^n ds = W, moment balance ∫ (s cos θ - H2 sin θ)(…)^n ds = 0.
pub fn closed_form_pitch_trim() -> (f64, f64) {
    let (rear, front, h2) = (-3.0, 3.2, 0.9);
    let (d, k, n, w) = (PAPER_TRACK_WIDTH_M, PAPER_BEKKER_MODULUS, PAPER_SINKAGE_EXPONENT, PAPER_WEIGHT_IN_WATER_N);
    // ∫ (a + b s)^n ds and ∫ s (a + b s)^n ds in closed form.
    let force = |a: f64, b: f64| {
        let u = |s: f64| (a + b * s).powf(n + 1.0) / ((n + 1.0) * b);
        2.0 * d * k * (u(front) - u(rear))
    };
    let first_moment = |a: f64, b: f64| {
        let u = |s: f64| {
            let v = a + b * s;
            (v.powf(n + 2.0) / (n + 2.0) - a * v.powf(n + 1.0) / (n + 1.0)) / (b * b)
        };
        u(front) - u(rear)
    };
    let solve_h = |theta: f64| bisect(1e-6, 0.1, |h| force(h, theta.sin()) - w);
    let moment = |theta: f64| {
        let h = solve_h(theta);
        let b = theta.sin();
        theta.cos() * first_moment(h, b) - h2 * theta.sin() * force(h, b) / (2.0 * d * k)
    };
    // Mass centre 0.1 m behind the patch middle: the rear sinks more, θ < 0 (nose up).
    let theta = bisect(-0.01, -1e-7, moment);
    (theta, solve_h(theta) + 0.5 * (rear + front) * theta.sin())
}

/// docs/model.md#miner-closed-forms: F = [A c + W tan φ + 2 L1 h c + (2/π) W tan φ (h/b) arccot(h/b)] · s̄(i),
/// with s̄ = (K_r/U)[U - (1 - e^-U) + a e ((1 - e^-U) - (1 - e^-2U)/2)], U = i L1/K_ω,
/// a = 1/(K_r(1 - 1/e)) - 1.
pub fn closed_form_thrust_n(slip: f64, track_load_n: f64) -> f64 {
    let (c, tan_phi, h, k_r, k_w) =
        (PAPER_COHESION_PA, PAPER_PHI_DEG.to_radians().tan(), PAPER_GROUSER_HEIGHT_M, PAPER_K_R, PAPER_K_OMEGA_M);
    let (d, l1) = (PAPER_TRACK_WIDTH_M, PAPER_CONTACT_LENGTH_M);
    let a = 1.0 / (k_r * (1.0 - 1.0 / E)) - 1.0;
    let u = slip * l1 / k_w;
    let s_bar = (k_r / u) * (u - (1.0 - (-u).exp()) + a * E * ((1.0 - (-u).exp()) - (1.0 - (-2.0 * u).exp()) / 2.0));
    let ratio = h / d;
    let grouser = 2.0 * l1 * h * c + (2.0 / PI) * track_load_n * tan_phi * ratio * (1.0 / ratio).atan();
    (d * l1 * c + track_load_n * tan_phi + grouser) * s_bar
}

/// docs/model.md#motion-resistances (12): bulldozing per metre of blade, 0.67 c z K_c + ½ z² γ K_γ, with
/// K_c = 7.177572 and K_γ = 12.562497 worked on paper for φ = 5°, N_c = 7.32, N_γ = 0.51, γ = 175 · 9.81 N/m³.
pub fn closed_form_bulldozing_n_m(z_m: f64) -> f64 {
    0.67 * PAPER_COHESION_PA * z_m * 7.177_572 + 0.5 * z_m * z_m * 1716.75 * 12.562_497
}

/// docs/model.md#motion-resistances (11) at W/2 per track, 8 road wheels of 0.45 m at a 0.25 m pitch: worked
/// step by step in a separate calculator session, N.
pub const PAPER_COMPACTION_PER_TRACK_N: f64 = 145.769;

/// ½ ρ C_d A u² with the miner's 5.2 m × 3 m frontal area, C_d 1.2 and ρ 1025, N.
pub fn closed_form_miner_drag_n(speed_m_s: f64) -> f64 {
    0.5 * 1.2 * 1025.0 * 15.6 * speed_m_s * speed_m_s
}

/// The internal (running gear) resistance: 0.05 W (docs/model.md#motion-resistances), N. It stays in the
/// body's balance, as in the paper's (6), opposing the ground motion (the decision in paper.toml's
/// [miner]), so a steady forward run carries all of it.
pub fn closed_form_internal_resistance_n() -> f64 {
    0.05 * PAPER_WEIGHT_IN_WATER_N
}

/// ω_n = (α_n / 2) sqrt(g / L) of a uniform hanging chain, α_n the zeros of J0
/// (docs/model.md#pipeline-closed-forms), rad/s.
pub const BESSEL_J0_ZEROS: [f64; 3] = [2.404_826, 5.520_078, 8.653_728];

pub fn closed_form_hanging_chain_rad_s(mode: usize, gravity_m_s2: f64, length_m: f64) -> f64 {
    BESSEL_J0_ZEROS[mode] / 2.0 * (gravity_m_s2 / length_m).sqrt()
}

/// The catenary parameter a of a chain of length L over a level span S: L = 2 a sinh(S / (2a)).
pub fn catenary_parameter_m(length_m: f64, span_m: f64) -> f64 {
    bisect(1.0, 1e4, |a| length_m - 2.0 * a * (span_m / (2.0 * a)).sinh())
}

/// The creep speed v of a pipe on the floor where the regularised friction μ w v / sqrt(v² + s²) balances
/// the normal drag ½ ρ C_d D (U − v)², m/s.
pub fn closed_form_creep_m_s(
    current_m_s: f64,
    mu: f64,
    w_n_m: f64,
    speed_scale_m_s: f64,
    rho: f64,
    cd: f64,
    d_m: f64,
) -> f64 {
    bisect(0.0, current_m_s, |v| {
        mu * w_n_m * v / (v * v + speed_scale_m_s * speed_scale_m_s).sqrt()
            - 0.5 * rho * cd * d_m * (current_m_s - v).powi(2)
    })
}

/// The root of `f` in [lo, hi] (f changes sign there) by bisection to machine precision.
fn bisect(mut lo: f64, mut hi: f64, f: impl Fn(f64) -> f64) -> f64 {
    let f_lo = f(lo);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if (f(mid) > 0.0) == (f_lo > 0.0) {
            lo = mid
        } else {
            hi = mid
        }
    }
    0.5 * (lo + hi)
}

// ---------------------------------------------------------------------------------------------------
// The miner (docs/model.md#miner-closed-forms).

const MODEL_1: &str = "docs/model.md#miner-closed-forms (paper eqs. 5-12), table values by hand";

fn config_with_elements(config: &SystemConfig, n: u32) -> SystemConfig {
    let mut c = config.clone();
    c.miner.elements_per_track = n;
    c
}

fn run_miner(miner: &mut Miner, floor: &Seafloor, command: [f64; 2], seconds: f64, dt: f64) -> Result<()> {
    for _ in 0..(seconds / dt).round() as usize {
        miner.step(floor, command, dt)?;
    }
    Ok(())
}

pub fn static_sinkage(config: &SystemConfig) -> Result<Case> {
    let mut case = Case::new("static_sinkage", "Static sinkage of the miner at rest (Bekker)");
    let z0 = closed_form_static_sinkage_m();
    // docs/model.md#miner-closed-forms quotes "about 8.6 mm": two significant figures, so half the last
    // digit.
    case.row(
        Absolute,
        "closed form z0 against the quoted 8.6 mm",
        "m",
        0.0086,
        z0,
        0.000_05,
        "docs/model.md#miner-closed-forms",
        "checks the hand table values",
    );
    for n in [8, 400] {
        let c = config_with_elements(config, n);
        let floor = Seafloor::flat_at_depth(c.water.depth_m);
        let mut miner = Miner::new(&c);
        // Start 5 mm high so the miner really has to settle onto the soil.
        miner.state.position_m.z += 0.005;
        run_miner(&mut miner, &floor, [0.0, 0.0], 20.0, c.solver.dt_s)?;
        let loads = miner.loads();
        // 1 %: the closed form is for a level track; the miner trims nose up by 0.03° (its mass centre is
        // 0.1 m behind the patch middle), which moves the mean sinkage by well under that.
        case.row(
            Relative,
            &format!("mean sinkage, {n} elements per track"),
            "m",
            z0,
            loads.mean_sinkage_m,
            0.01,
            MODEL_1,
            "after 20 s settling from 5 mm above",
        );
        let total: f64 = loads.tracks.iter().map(|t| t.load_n).sum();
        // At rest the soil carries the weight exactly; 1e-4 is the settling transient's residue.
        case.row(
            Relative,
            &format!("soil reaction / weight, {n} elements"),
            "N",
            PAPER_WEIGHT_IN_WATER_N,
            total,
            1e-4,
            "vertical balance",
            "",
        );
        // Settled: the residual speed of the damped settling after 20 s.
        case.row(
            Absolute,
            &format!("residual speed at rest, {n} elements"),
            "m/s",
            0.0,
            miner.state.velocity_m_s.norm(),
            1e-5,
            "at rest",
            "",
        );
    }
    Ok(case)
}

pub fn pitch_trim(config: &SystemConfig) -> Result<Case> {
    let mut case = Case::new("pitch_trim", "Pitch trim of the rear-heavy miner at rest");
    let (theta_ref, mean_sinkage_ref) = closed_form_pitch_trim();
    // The element patch integrates (h + s sin θ)^n by the midpoint rule: 400 elements to 1 %, 8 to 2 %.
    for (n, tolerance) in [(400, 0.01), (8, 0.02)] {
        let c = config_with_elements(config, n);
        let floor = Seafloor::flat_at_depth(c.water.depth_m);
        let mut miner = Miner::new(&c);
        run_miner(&mut miner, &floor, [0.0, 0.0], 20.0, c.solver.dt_s)?;
        let (_, pitch, _) = miner.state.orientation.euler_angles();
        case.row(
            Relative,
            &format!("pitch, {n} elements per track"),
            "rad",
            theta_ref,
            pitch,
            tolerance,
            "moment balance of the continuous patch (docs/model.md#miner-closed-forms)",
            "negative: nose up",
        );
        // The normal forces' moment about the mass centre vanishes: Σ x_i F_i = 0 with x_i the world
        // horizontal lever, relative to the weight's scale W·L1.
        let rotation = miner.state.orientation.to_rotation_matrix();
        let mut moment = 0.0;
        for (k, e) in miner.loads().elements.iter().enumerate() {
            let y = miner.params.track_y_m[k / n as usize];
            let lever = rotation * Vector3::new(e.s_m, y, miner.params.track_bottom_z_m);
            moment += lever.x * e.normal_n;
        }
        let scale = PAPER_WEIGHT_IN_WATER_N * PAPER_CONTACT_LENGTH_M;
        // The settled state's residue, at round-off of the contact sum.
        case.row(
            Absolute,
            &format!("residual pitch moment / (W L1), {n} elements"),
            "-",
            0.0,
            moment / scale,
            1e-6,
            "moment balance",
            "",
        );
        case.row(
            Relative,
            &format!("mean sinkage, trimmed, {n} elements"),
            "m",
            mean_sinkage_ref,
            miner.loads().mean_sinkage_m,
            0.01,
            "moment balance of the continuous patch",
            "",
        );
    }
    Ok(case)
}

/// The left track's thrust and load at a given slip, the miner level at rest on flat ground.
fn thrust_at_slip(miner: &mut Miner, floor: &Seafloor, slip: f64, track_speed_m_s: f64) -> (f64, f64) {
    miner.place_at_rest(floor, 0.0, 0.0, 0.0);
    miner.state.track_speed_m_s = [track_speed_m_s; 2];
    miner.state.velocity_m_s = Vector3::new((1.0 - slip) * track_speed_m_s, 0.0, 0.0);
    let loads = miner.evaluate(floor);
    (loads.tracks[LEFT].thrust_n, loads.tracks[LEFT].load_n)
}

pub fn thrust_slip(config: &SystemConfig) -> Result<Case> {
    let mut case = Case::new("thrust_slip", "Thrust against slip (Janosi-Hanamoto with Wong's hump curve)");
    let c = config_with_elements(config, 400);
    let floor = Seafloor::flat_at_depth(c.water.depth_m);
    let mut miner = Miner::new(&c);
    // 0.1 % to 50 % slip on a log grid.
    let slips: Vec<f64> = (0..=60).map(|k| 0.001 * 500.0f64.powf(k as f64 / 60.0)).collect();
    let (mut ours, mut reference) = (Vec::new(), Vec::new());
    let mut worst: f64 = 0.0;
    let mut peak = (0.0, 0.0);
    for &slip in &slips {
        let (thrust, load) = thrust_at_slip(&mut miner, &floor, slip, 0.5);
        let r = closed_form_thrust_n(slip, load);
        worst = worst.max((thrust / r - 1.0).abs());
        if thrust > peak.1 {
            peak = (slip, thrust);
        }
        ours.push(thrust);
        reference.push(r);
    }
    // 1 %: 400 elements sample the shear displacement along the track (midpoint rule) where the closed
    // form integrates it exactly.
    case.row(
        Absolute,
        "worst |thrust / closed form - 1| over 0.1-50 % slip, 400 elements",
        "-",
        0.0,
        worst,
        0.01,
        MODEL_1,
        "61 slips on a log grid",
    );
    // docs/model.md#miner-closed-forms: "near 0.8 % slip" (one significant figure; the grid's spacing is
    // 11 %).
    case.row(
        Absolute,
        "slip at the thrust peak",
        "-",
        0.008,
        peak.0,
        0.002,
        "docs/model.md#miner-closed-forms",
        "on the 61-point grid",
    );
    let (_, load) = thrust_at_slip(&mut miner, &floor, peak.0, 0.5);
    let s_bar = closed_form_thrust_n(peak.0, load) / closed_form_thrust_n(1e6, load) * PAPER_K_R;
    // docs/model.md#miner-closed-forms: s̄ at the peak "about 0.85".
    case.row(
        Absolute,
        "mean shear factor s̄ at the peak",
        "-",
        0.85,
        s_bar,
        0.02,
        "docs/model.md#miner-closed-forms",
        "",
    );
    let to_percent: Vec<f64> = slips.iter().map(|s| 100.0 * s).collect();
    let kn = |v: &[f64]| v.iter().map(|x| 1e-3 * x).collect::<Vec<f64>>();
    case.curves.push(Curve {
        title: "Thrust of one track against slip, 400 elements".into(),
        x_label: "slip i [%]".into(),
        y_label: "thrust [kN]".into(),
        log_x: true,
        series: vec![
            Series {
                label: "closed form (docs/model.md#miner-closed-forms)".into(),
                x: to_percent.clone(),
                y: kn(&reference),
                points: false,
            },
            Series { label: "ours".into(), x: to_percent, y: kn(&ours), points: true },
        ],
    });
    Ok(case)
}

pub fn resistance_terms(config: &SystemConfig) -> Result<Case> {
    let mut case = Case::new("resistance_terms", "Sediment resistance terms and earth-pressure coefficients");
    let s = Sediment::new(&config.sediment, &config.water);
    let phi = PAPER_PHI_DEG.to_radians();
    // Worked on paper from the formulas of docs/model.md#motion-resistances; the rows check the code's
    // evaluation to round-off.
    let by_hand = "docs/model.md#motion-resistances, worked on paper";
    case.row(
        Absolute,
        "buoyant unit weight (ρ_s - ρ_w) g",
        "N/m³",
        175.0 * 9.81,
        s.unit_weight_n_m3,
        1e-9,
        by_hand,
        "",
    );
    case.row(
        Absolute,
        "K_c = (N_c - tan φ) cos²φ",
        "-",
        (7.32 - phi.tan()) * phi.cos().powi(2),
        s.earth_k_c,
        1e-12,
        by_hand,
        "",
    );
    case.row(Relative, "K_c, hand value", "-", 7.177_572, s.earth_k_c, 1e-6, by_hand, "");
    case.row(
        Absolute,
        "K_γ = (2 N_γ / tan φ + 1) cos²φ, hand value",
        "-",
        12.562_497,
        s.earth_k_gamma,
        1e-5,
        by_hand,
        "",
    );
    case.row(
        Relative,
        "bulldozing (12) on a 1.7 m blade at z = 1 cm",
        "N",
        1.7 * closed_form_bulldozing_n_m(0.01),
        1.7 * s.bulldozing_per_width_n_m(0.01),
        1e-5,
        by_hand,
        "",
    );
    case.row(
        Relative,
        "bulldozing (12), hand value 328.843 N",
        "N",
        328.843,
        1.7 * s.bulldozing_per_width_n_m(0.01),
        1e-5,
        by_hand,
        "",
    );
    let compaction = s.compaction_resistance_n(1.7, 57_388.5, 8, 0.25, 0.45);
    // (11) for a 57.4 kN track: b/((n+1)(k_c/b+k_phi)^(1/n)) (1.26 W/(2 n_w b sqrt(p d)))^((n+1)/n), the
    // Bekker modulus 77941.18 worked on paper.
    let lead = 1.7 / (1.56 * 77_941.176_f64.powf(1.0 / 0.56));
    let term = 1.26 * 57_388.5 / (2.0 * 8.0 * 1.7 * (0.25f64 * 0.45).sqrt());
    case.row(
        Relative,
        "compaction (11) of a 57.4 kN track, formula",
        "N",
        lead * term.powf(1.56 / 0.56),
        compaction,
        1e-6,
        by_hand,
        "",
    );
    case.row(
        Relative,
        "compaction (11) of a 57.4 kN track",
        "N",
        PAPER_COMPACTION_PER_TRACK_N,
        compaction,
        1e-5,
        by_hand,
        "",
    );
    case.row(Absolute, "hump curve τ/τ_max at j = 0", "-", 0.0, s.shear_curve(0.0).0, 0.0, "Wong's hump curve (8)", "");
    let (at_k, _) = s.shear_curve(s.k_omega_m);
    case.row(Absolute, "hump curve τ/τ_max at j = K_ω", "-", 1.0, at_k, 1e-12, "Wong's hump curve (8)", "");
    // As written, (8) is not stationary at K_ω: its maximum, 1.0303 at j = 0.02714 m for K_r = 0.28, comes a
    // little earlier (worked by a fine scan, and by hand from (8)'s derivative).
    let scan_max = (1..20_000).map(|i| s.shear_curve(i as f64 * 1e-5).0).fold(0.0, f64::max);
    case.row(
        Absolute,
        "hump curve maximum τ/τ_max",
        "-",
        1.030_323,
        scan_max,
        1e-5,
        "Wong's hump curve (8)",
        "scan in 10 µm steps",
    );
    case.row(
        Absolute,
        "hump curve τ/τ_max far past the peak",
        "-",
        PAPER_K_R,
        s.shear_curve(100.0 * s.k_omega_m).0,
        1e-12,
        "Wong's hump curve (8): tends to K_r",
        "",
    );
    Ok(case)
}

pub fn steady_straight_run(config: &SystemConfig) -> Result<Case> {
    let mut case = Case::new("steady_straight_run", "Steady straight run: thrust against resistance and the slip");
    let floor = Seafloor::flat_at_depth(config.water.depth_m);
    let mut miner = Miner::new(config);
    run_miner(&mut miner, &floor, [0.5, 0.5], 60.0, config.solver.dt_s)?;
    let loads = miner.loads().clone();
    let thrust = loads.tracks[LEFT].thrust_n + loads.tracks[RIGHT].thrust_n;
    let u = miner.state.velocity_m_s.x;
    // Kinematics: the ground speed is the track speed times (1 - slip), to the solver's round-off.
    case.row(
        Absolute,
        "ground speed - track speed (1 - slip)",
        "m/s",
        0.0,
        u - 0.5 * (1.0 - loads.tracks[LEFT].slip),
        1e-6,
        "definition of slip",
        "",
    );
    // Steady: the remaining acceleration after 60 s is below 1e-4 of the balance.
    case.row(
        Relative,
        "thrust / total resistance",
        "N",
        loads.resistance_total_n,
        thrust,
        1e-4,
        "steady force balance",
        "",
    );
    // Resistances by hand: drag, internal 0.05·W, compaction (11) per track at W/2, bulldozing (12) on the
    // 1.7 m front at each leading element's sinkage (thrust below the mass centre trims the running miner
    // differently from the static one, so the sinkage is read from the run).
    let n = miner.params.elements_per_track;
    let bulldozing: f64 = [n - 1, 2 * n - 1]
        .iter()
        .map(|&i| PAPER_TRACK_WIDTH_M * closed_form_bulldozing_n_m(loads.elements[i].sinkage_m))
        .sum();
    let hand = closed_form_miner_drag_n(u)
        + closed_form_internal_resistance_n()
        + 2.0 * PAPER_COMPACTION_PER_TRACK_N
        + bulldozing;
    // 0.1 %: the compaction's hand value is at exactly W/2 per track; the running miner's track loads
    // differ from W/2 by its pitch trim.
    case.row(
        Relative,
        "total resistance against the hand sum (drag + internal + compaction + bulldozing)",
        "N",
        hand,
        loads.resistance_total_n,
        0.001,
        MODEL_1,
        "",
    );
    let target = loads.resistance_total_n;
    let w = 0.5 * PAPER_WEIGHT_IN_WATER_N;
    let slip_ref = bisect(1e-7, 0.008, |s| 2.0 * closed_form_thrust_n(s, w) - target);
    let slip = 0.5 * (loads.tracks[LEFT].slip + loads.tracks[RIGHT].slip);
    // 3 %: the closed form assumes W/2 on each track and uniform pressure; the running miner's trim moves
    // load between its rear and front, which the thrust integral weighs by shear displacement.
    case.row(
        Relative,
        "steady slip against the closed-form thrust = resistance",
        "-",
        slip_ref,
        slip,
        0.03,
        MODEL_1,
        "8 elements per track",
    );
    Ok(case)
}

// ---------------------------------------------------------------------------------------------------
// The discrete-element pipe (docs/model.md#pipeline-closed-forms).

const MODEL_2: &str = "docs/model.md#pipeline-closed-forms, closed form";

fn vacuum(g: f64) -> Ocean {
    Ocean { density_kg_m3: 0.0, gravity_m_s2: g, depth_m: 1e6, current: CurrentProfile::still() }
}

fn no_contact() -> ContactModel {
    ContactModel { stiffness_n_m2: 0.0, friction_coefficient: 0.0, friction_speed_scale_m_s: 0.01 }
}

/// A uniform rod element: mass m, length l, weight m g.
fn rod(length_m: f64, mass_kg: f64, g: f64) -> Body {
    Body {
        part: Part::Hose,
        length_m,
        mass_kg,
        added_mass_normal_kg: 0.0,
        added_mass_axial_kg: 0.0,
        inertia_axial_kg_m2: mass_kg * 0.01,
        inertia_transverse_kg_m2: mass_kg * length_m * length_m / 12.0,
        net_weight_n: mass_kg * g,
        drag: Drag::Cylinder { diameter_m: 0.2, cd_normal: 0.0, cd_tangential: 0.0 },
        attachments: Vec::new(),
        contact_radius_m: 0.1,
    }
}

fn joint(k: f64, torsion: f64, bending: f64, point: Vector3<f64>, reference: UnitQuaternion<f64>) -> EndJoint {
    EndJoint {
        stiffness_n_m: k,
        damping_n_s_m: 0.0,
        torsion_n_m_rad: torsion,
        torsion_damping: 0.0,
        bending_n_m_rad: bending,
        reference,
        point_m: point,
        velocity_m_s: Vector3::zeros(),
    }
}

/// Pin-jointed chain connector: stiff axial and shear springs, torsion, no bending.
fn pin(k: f64, torsion: f64) -> Connector {
    Connector { stiffness: [k, k, k, torsion, 0.0, 0.0], damping: [0.0; 6] }
}

pub fn hanging_chain_modes(_config: &SystemConfig) -> Result<Case> {
    let mut case = Case::new("hanging_chain_modes", "Natural frequencies of a hanging chain (60 pin-jointed links)");
    let (n, length, g) = (60, 100.0, 9.81);
    let l = length / n as f64;
    let bodies: Vec<Body> = (0..n).map(|_| rod(l, 10.0 * l, g)).collect();
    let k = 1e9;
    let top = joint(k, 1e3, 0.0, Vector3::zeros(), hanging_orientation());
    let mut chain = Chain::hanging(bodies, vec![pin(k, 1e3); n - 1], top, vacuum(g), no_contact());
    prestretch_hanging(&mut chain, n, 0.0);
    chain.solve_static(20)?;
    let stiffness = chain.stiffness_matrix();
    let mass = chain.mass_matrix();
    let dim = 6 * n;
    let mut kd = DMatrix::<f64>::zeros(dim, dim);
    let mut minv_sqrt = DMatrix::<f64>::zeros(dim, dim);
    for i in 0..n {
        for (j, block) in [
            (i as isize - 1, &stiffness.lower[i]),
            (i as isize, &stiffness.diag[i]),
            (i as isize + 1, &stiffness.upper[i]),
        ] {
            if j >= 0 && (j as usize) < n {
                kd.view_mut((6 * i, 6 * j as usize), (6, 6)).copy_from(block);
            }
        }
        // Rod mass blocks are diagonal here (no added mass).
        for d in 0..6 {
            minv_sqrt[(6 * i + d, 6 * i + d)] = 1.0 / mass[i][(d, d)].sqrt();
        }
    }
    let a = &minv_sqrt * (-(&kd + kd.transpose()) * 0.5) * &minv_sqrt;
    let mut omegas: Vec<f64> = a.symmetric_eigenvalues().iter().filter(|&&e| e > 0.0).map(|e| e.sqrt()).collect();
    omegas.sort_by(|x, y| x.total_cmp(y));
    // Each pendulum mode swings in two planes: take every other of the lowest six. (Higher up, the chain's
    // torsion modes interleave with the pendulum modes, so they would need sorting by mode shape.)
    let modes = 3;
    let measured: Vec<f64> = (0..modes).map(|m| omegas[2 * m]).collect();
    let mut worst_split: f64 = 0.0;
    for m in 0..modes {
        worst_split = worst_split.max((omegas[2 * m] - omegas[2 * m + 1]).abs() / omegas[2 * m]);
    }
    // The two swing planes are the same problem turned by 90°: equal to the eigen solver's round-off.
    case.row(
        Absolute,
        "largest split between the two swing planes' frequencies (relative)",
        "-",
        0.0,
        worst_split,
        1e-6,
        "symmetry",
        "",
    );
    let reference: Vec<f64> = (0..modes).map(|m| closed_form_hanging_chain_rad_s(m, g, length)).collect();
    // 3 %: 60 links resolve a mode of n half-waves with an error growing as (n/N)².
    for m in 0..modes {
        case.row(
            Relative,
            &format!("mode {} frequency", m + 1),
            "rad/s",
            reference[m],
            measured[m],
            0.03,
            MODEL_2,
            "ω_n = (α_n/2) sqrt(g/L), α_n zeros of J0",
        );
    }
    let index: Vec<f64> = (1..=modes).map(|m| m as f64).collect();
    case.curves.push(Curve {
        title: "Hanging chain, L = 100 m, 60 links: pendulum mode frequencies".into(),
        x_label: "mode n".into(),
        y_label: "ω_n [rad/s]".into(),
        log_x: false,
        series: vec![
            Series { label: "(α_n/2) sqrt(g/L)".into(), x: index.clone(), y: reference, points: false },
            Series { label: "ours (eigenvalues of K, M)".into(), x: index, y: measured, points: true },
        ],
    });
    Ok(case)
}

/// `n` rods of 1 kg and length `l_m` joined by `connector`, hanging from `top` in vacuum, with a
/// downward point load `force_n` (a negative "buoyancy") at the free end.
fn rods_with_tip_load(n: usize, l_m: f64, connector: Connector, top: EndJoint, g: f64, force_n: f64) -> Chain {
    let bodies: Vec<Body> = (0..n).map(|_| rod(l_m, 1.0, g)).collect();
    let mut chain = Chain::hanging(bodies, vec![connector; n - 1], top, vacuum(g), no_contact());
    chain.bodies[n - 1].attachments.push(Attachment { offset_m: 0.5 * l_m, net_buoyancy_n: -force_n, cd_area_m2: 0.0 });
    chain
}

pub fn cantilever(_config: &SystemConfig) -> Result<Case> {
    let mut case = Case::new("cantilever", "Cantilever tip deflection under an end load");
    // F L³ / (3 E I) with EI/l rotational and 12 EI/l³ shear springs; weightless, horizontal.
    let (n, length, ei, force) = (150, 30.0, 2.0e5, 1.0);
    let l = length / n as f64;
    let c = Connector {
        stiffness: [1e9, 12.0 * ei / l.powi(3), 12.0 * ei / l.powi(3), 1e5, ei / l, ei / l],
        damping: [0.0; 6],
    };
    let along_x = UnitQuaternion::identity();
    let mut chain = rods_with_tip_load(n, l, c, joint(1e9, 1e5, 1e9, Vector3::zeros(), along_x), 0.0, force);
    for i in 0..n {
        chain.state.orientation[i] = along_x;
        chain.state.position_m[i] = Vector3::new((i as f64 + 0.5) * l, 0.0, 0.0);
    }
    chain.solve_static(30)?;
    let tip = chain.bottom_point(n - 1);
    // 2 %: the rigid-body-spring beam converges as 1/N to Euler-Bernoulli; a small load keeps the closed
    // form linear (tip deflection 0.15 % of the length).
    case.row(
        Relative,
        "tip deflection, 150 elements",
        "m",
        force * length.powi(3) / (3.0 * ei),
        -tip.z,
        0.02,
        "F L³ / (3 EI)",
        "",
    );
    Ok(case)
}

pub fn axial_stretch(_config: &SystemConfig) -> Result<Case> {
    let mut case = Case::new("axial_stretch", "Axial stretch under an end load");
    let (n, length, ea, force) = (40, 200.0, 3.5e7, 5.0e4);
    let l = length / n as f64;
    let c = Connector { stiffness: [ea / l, 1e6, 1e6, 1e4, 1e4, 1e4], damping: [0.0; 6] };
    let top = joint(ea / l, 1e4, 0.0, Vector3::zeros(), hanging_orientation());
    // Weightless rods, so the end load alone stretches them, as F L / (EA) assumes.
    let mut chain = rods_with_tip_load(n, l, c, top, 0.0, force);
    chain.solve_static(30)?;
    // From the hang-off point: the top joint is the first element's spring (N springs for N elements).
    let stretch = (chain.top.point_m - chain.bottom_point(n - 1)).norm() - length;
    // 1 %: the static solve's tolerance and the joints' small rotations, far inside it.
    case.row(Relative, "stretch of 200 m under 50 kN", "m", force * length / ea, stretch, 0.01, "F L / (EA)", "");
    Ok(case)
}

pub fn catenary(_config: &SystemConfig) -> Result<Case> {
    let mut case = Case::new("catenary", "Inextensible catenary between level supports");
    // Both ends pinned at the same height, span S, length L: z = a cosh((x - S/2)/a) - a cosh(S/(2a)),
    // with L = 2 a sinh(S/(2a)).
    let (n, length, span, g, mass_per_m) = (80, 120.0, 80.0, 9.81, 20.0);
    let l = length / n as f64;
    let bodies: Vec<Body> = (0..n).map(|_| rod(l, mass_per_m * l, g)).collect();
    // Stiff enough to be inextensible (stretch ~1e-5 of the length), soft enough for Newton's steps.
    let k = 1e8;
    let start = Vector3::new(0.0, 0.0, 0.0);
    let end = Vector3::new(span, 0.0, 0.0);
    let mut chain = Chain::hanging(
        bodies,
        vec![pin(k, 1e3); n - 1],
        joint(k, 1e3, 0.0, start, hanging_orientation()),
        vacuum(g),
        no_contact(),
    );
    // Start from a parabola of the right length, not from the answer.
    let parabola_length = |sag: f64| {
        let m = 2000;
        (0..m)
            .map(|k| {
                let (x0, x1) = (span * k as f64 / m as f64, span * (k + 1) as f64 / m as f64);
                let z = |x: f64| -sag * (1.0 - (2.0 * x / span - 1.0).powi(2));
                (x1 - x0).hypot(z(x1) - z(x0))
            })
            .sum::<f64>()
    };
    let sag = bisect(0.0, span, |s| parabola_length(s) - length);
    let shape = |x: f64| -sag * (1.0 - (2.0 * x / span - 1.0).powi(2));
    let mut points = vec![start];
    let mut x = 0.0;
    // Joints 1e-4 apart beyond the element length: the chain starts in tension, so its out-of-plane sway
    // (no bending, no tension: no stiffness) is held from the first Newton step.
    let pitch = l * (1.0 + 1e-4);
    for _ in 0..n {
        // Walk the parabola by chord `pitch` (numerically).
        let mut step = pitch;
        for _ in 0..50 {
            let p = Vector3::new(x + step, 0.0, shape(x + step));
            step *= pitch / (p - points.last().unwrap()).norm();
        }
        x += step;
        points.push(Vector3::new(x, 0.0, shape(x)));
    }
    let mut previous = hanging_orientation();
    for i in 0..n {
        let dir = (points[i + 1] - points[i]).normalize();
        let q = UnitQuaternion::rotation_between(&(previous * Vector3::x()), &dir)
            .expect("the catenary never turns back on itself")
            * previous;
        chain.state.orientation[i] = q;
        chain.state.position_m[i] = 0.5 * (points[i] + points[i + 1]);
        previous = q;
    }
    chain.bottom = Some(joint(k, 1e3, 0.0, end, previous));
    chain.solve_static(100)?;
    let a = catenary_parameter_m(length, span);
    let z_ref = |x: f64| a * ((x - span / 2.0) / a).cosh() - a * (span / (2.0 * a)).cosh();
    let (mut xs, mut zs) = (vec![start.x], vec![start.z]);
    let mut worst: f64 = 0.0;
    for i in 0..n {
        let p = chain.bottom_point(i);
        worst = worst.max((p.z - z_ref(p.x)).abs());
        xs.push(p.x);
        zs.push(p.z);
    }
    // 1 % of the span: 80 straight links against the smooth curve (the chord's sag between nodes) and the
    // connectors' 1e-5 stretch.
    case.row(
        Absolute,
        "worst node height error / span",
        "-",
        0.0,
        worst / span,
        0.01,
        "z = a cosh((x - S/2)/a) - a cosh(S/(2a)), L = 2a sinh(S/(2a))",
        "80 links, 120 m over an 80 m span",
    );
    let fine: Vec<f64> = (0..=200).map(|k| span * k as f64 / 200.0).collect();
    case.curves.push(Curve {
        title: "Catenary, 120 m chain over an 80 m span".into(),
        x_label: "x [m]".into(),
        y_label: "z [m]".into(),
        log_x: false,
        series: vec![
            Series { label: "closed form".into(), y: fine.iter().map(|&x| z_ref(x)).collect(), x: fine, points: false },
            Series { label: "ours (joints)".into(), x: xs, y: zs, points: true },
        ],
    });
    Ok(case)
}

pub fn pipe_in_current(config: &SystemConfig) -> Result<Case> {
    let mut case = Case::new("pipe_in_current", "Lift pipe with the buffer in a uniform 0.5 m/s current");
    // tan θ_top = (F_b + q L) / (W_b + w L): global balance of a pipe with a bottom weight. Its loads are
    // read from the configuration and the built bodies (the module's one exception to hand values): the
    // row checks that the discrete pipe balances them, not that they are the paper's.
    let speed = 0.5;
    let current = CurrentProfile::new(&[CurrentPoint { depth_m: 0.0, speed_m_s: speed, direction_deg: 0.0 }]);
    let (mut chain, layout) = build_pipeline(config, Vector3::zeros(), current, false);
    prestretch_hanging(&mut chain, layout.buffer_index + 1, 0.0);
    chain.solve_static(50)?;
    let rho = config.water.density_kg_m3;
    let lift = &config.lift_pipe;
    let q = 0.5 * rho * lift.cd_normal * lift.outer_diameter_m * speed * speed;
    let f_b = 0.5 * rho * config.buffer.cd * config.buffer.drag_area_m2 * speed * speed;
    let w_total: f64 = chain.bodies.iter().map(|b| b.net_weight_n).sum();
    let reference = ((f_b + q * lift.length_m) / w_total).atan().to_degrees();
    let top = chain.joint_forces().top_on_ship_n;
    let axis = chain.bottom_point(0) - chain.top_point(0);
    let source = "global balance tan θ = (F_b + q L) / (W_b + w L)";
    // 2 %: the closed form takes the normal drag at the vertical pipe's full speed and no tangential drag;
    // the inclined pipe sees cos θ of it (θ ≈ 3°: 0.1 %) and a little tangential drag.
    case.row(
        Relative,
        "top force angle from vertical",
        "deg",
        reference,
        (top.x.hypot(top.y) / -top.z).atan().to_degrees(),
        0.02,
        source,
        "",
    );
    // The top element carries its own drag and weight on top of the joint's: 2 % as well.
    case.row(
        Relative,
        "top element angle from vertical",
        "deg",
        reference,
        (axis.x.hypot(axis.y) / -axis.z).atan().to_degrees(),
        0.02,
        source,
        "",
    );
    Ok(case)
}

pub fn seabed_contact_creep(_config: &SystemConfig) -> Result<Case> {
    let mut case =
        Case::new("seabed_contact_creep", "Pipe on the seafloor: contact penetration and creep in a current");
    // A 20 m pipe of 10 kg/m lying along y on the floor, a 0.3 m/s current along x. Closed forms: the
    // contact carries w per metre at penetration w/k; the regularised friction μ N v/sqrt(v² + s²) balances
    // the normal drag q = ½ ρ C_d D (U − v)² at the creep speed v.
    let (n, l, mass_per_m, g) = (10, 2.0, 10.0, 9.81);
    let (k, mu, s, speed, rho, cd, d) = (3.5e4, 0.3, 0.05, 0.3, 1025.0, 1.2, 0.2);
    let mut bodies: Vec<Body> = (0..n).map(|_| rod(l, mass_per_m * l, g)).collect();
    for b in &mut bodies {
        b.drag = Drag::Cylinder { diameter_m: d, cd_normal: cd, cd_tangential: 0.0 };
        b.contact_radius_m = 0.5 * d;
    }
    let ocean = Ocean {
        density_kg_m3: rho,
        gravity_m_s2: g,
        depth_m: 100.0,
        current: CurrentProfile::new(&[CurrentPoint { depth_m: 0.0, speed_m_s: speed, direction_deg: 0.0 }]),
    };
    let contact = ContactModel { stiffness_n_m2: k, friction_coefficient: mu, friction_speed_scale_m_s: s };
    let along_y = UnitQuaternion::rotation_between(&Vector3::x(), &Vector3::y()).expect("x and y are not opposite");
    // A free top end: the joint carries nothing.
    let top = joint(0.0, 0.0, 0.0, Vector3::zeros(), along_y);
    let mut chain = Chain::hanging(bodies, vec![pin(1e7, 1e3); n - 1], top, ocean, contact);
    let w = mass_per_m * g;
    let z_rest = -100.0 + 0.5 * d - w / k;
    for i in 0..n {
        chain.state.orientation[i] = along_y;
        chain.state.position_m[i] = Vector3::new(0.0, (i as f64 + 0.5) * l, z_rest + 0.001);
    }
    let dt = 2e-4;
    let (mut z_sum, mut v_sum, mut count) = (0.0, 0.0, 0);
    for step in 0..(30.0 / dt) as usize {
        chain.top.point_m = chain.top_point(0);
        chain.step(dt, Integrator::Explicit)?;
        if step as f64 * dt > 20.0 {
            z_sum += chain.state.position_m.iter().map(|p| p.z).sum::<f64>() / n as f64;
            v_sum += chain.state.velocity_m_s.iter().map(|v| v.x).sum::<f64>() / n as f64;
            count += 1;
        }
    }
    let penetration = -100.0 + 0.5 * d - z_sum / count as f64;
    let creep = v_sum / count as f64;
    // 1 %: averages over the last 10 s of an explicit run whose contact oscillation has decayed; the
    // closed forms are exact for the model's contact and friction laws.
    case.row(Relative, "penetration", "m", w / k, penetration, 0.01, "w / k (contact spring)", "");
    case.row(
        Relative,
        "creep speed",
        "m/s",
        closed_form_creep_m_s(speed, mu, w, s, rho, cd, d),
        creep,
        0.01,
        "μ w v / sqrt(v² + s²) = ½ ρ C_d D (U − v)²",
        "",
    );
    Ok(case)
}

// ---------------------------------------------------------------------------------------------------
// The coupled system (docs/model.md#coupled-system).

pub fn steady_tow_vs_static(config: &SystemConfig) -> Result<Case> {
    let mut case = Case::new(
        "steady_tow_vs_static",
        "Steady straight tow at 0.3 m/s against the static pipeline in the equivalent current",
    );
    // A steady straight tow at speed U in still water is, in the frame moving with it, the static pipeline
    // in a uniform current U the other way, with its ends where the tow holds them: the same hose force on
    // the miner. No heave, so the tow really is steady.
    let mut config = config.clone();
    config.ship.heave_amplitude_m = 0.0;
    let speed = 0.3;
    let mut s = CoupledSystem::new(&config, [50.0, 0.0], 0.0, [0.0, 0.0], CurrentProfile::still())?;
    let steps = (1800.0 / s.dt_s()) as usize;
    for _ in 0..steps {
        // The ship's speed matches the miner's once both have settled (the tracks slip about 1 %).
        let ship_speed = s.miner.state.velocity_m_s.x.max(0.0);
        s.step([speed, speed], [ship_speed, 0.0])?;
    }
    let v = s.miner.state.velocity_m_s.x;
    let dynamic = s.hose_force_world_n();
    let (top, _) = s.ship.hang_off(s.time_s);
    let (attachment, _) = s.attachment_world();
    let current = CurrentProfile::new(&[CurrentPoint { depth_m: 0.0, speed_m_s: v, direction_deg: 180.0 }]);
    // The static shape with the hang-off at the origin and the attachment where it is relative to it.
    let (chain, _) = static_pipeline(&config, Vector3::zeros(), current, Some(attachment - top))?;
    let fixed = chain.joint_forces().bottom_on_anchor_n;
    let source = "static solve of the same pipeline in a uniform current -U (Galilean equivalence)";
    // Steady: after 1800 s the ship and the miner move together to 1 mm/s.
    case.row(Absolute, "ship speed - miner speed", "m/s", 0.0, s.ship.velocity_m_s[0] - v, 1e-3, "steady tow", "");
    // 0.5 % of the force: what remains of the tow's slowest transient (the buffer's pendulum) after 1800 s.
    case.row(
        Absolute,
        "|hose force on the miner - static| / |static|",
        "-",
        0.0,
        (dynamic - fixed).norm() / fixed.norm(),
        0.005,
        source,
        "",
    );
    // 50 N on the longitudinal part, the one the tow sets (a few % of it).
    case.row(Absolute, "hose force on the miner, longitudinal (world x)", "N", fixed.x, dynamic.x, 50.0, source, "");
    Ok(case)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_compute_error_and_pass_by_kind() {
        let mut case = Case::new("t", "t");
        case.row(Relative, "r", "m", 2.0, 2.01, 0.01, "s", "");
        case.row(Absolute, "a", "m", 1.0, 1.5, 0.4, "s", "");
        case.row(Absolute, "nan", "m", 1.0, f64::NAN, 0.4, "s", "");
        assert!((case.rows[0].error - 0.005).abs() < 1e-12 && case.rows[0].passed);
        assert!((case.rows[1].error - 0.5).abs() < 1e-12 && !case.rows[1].passed);
        assert!(!case.rows[2].passed, "a NaN never passes");
        let json = serde_json::to_value(&case.rows[0]).unwrap();
        assert_eq!(json["error_kind"], "relative");
    }

    #[test]
    fn bisection_finds_a_root_either_way_round() {
        assert!((bisect(0.0, 2.0, |x| x * x - 2.0) - 2f64.sqrt()).abs() < 1e-12);
        assert!((bisect(0.0, 2.0, |x| 2.0 - x * x) - 2f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn resistance_terms_match_the_hand_values() {
        resistance_terms(&crate::test_support::paper_config()).unwrap().assert_passed();
    }
}
