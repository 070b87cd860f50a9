//! Static shapes: Newton on the loads, the pseudo-transient continuation for 3-D starts, and the
//! catenary that gives the hose its first shape.

use super::*;

/// The largest pseudo time step τ (s²) of the 3D static solve: past it M/τ is below 1e-3 of the softest
/// stiffness and the pseudo step is Newton's (Newton proper is taken once the stiffness is definite).
pub(super) const PTC_MAX_TAU_S2: f64 = 1e6;

/// Shape of an inextensible, bending-free cable of weight `w_n_m` per metre (positive down) with point
/// forces `lifts` = (arc length from the top, upward force) hanging from `top` to `bottom`: the starting
/// guess for the hose's static solve. Returns its points at the element joints `joints`, from the top.
pub fn cable_shape(
    top: Vector3<f64>,
    bottom: Vector3<f64>,
    length_m: f64,
    w_n_m: f64,
    lifts: &[(f64, f64)],
    joints: CableJoints,
) -> Result<CableShape> {
    let segments = match joints {
        CableJoints::Equal { segments } => segments,
        CableJoints::At(arcs_m) => arcs_m.len().saturating_sub(1),
    };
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
        return Err(Error::Simulation(format!(
            "the hose's starting shape did not converge (misses its top by {miss_m:.2} m)"
        )));
    }
    // Points at arc lengths from the top; the path runs from the bottom towards the top, along -e_h.
    let point = |x: f64, z: f64| bottom - e_h * x + Vector3::z() * z;
    let points = match joints {
        // Equal elements: each joint at the grid point nearest its arc length.
        CableJoints::Equal { segments } => (0..=segments)
            .map(|k| {
                let s_from_bottom = length_m * (1.0 - k as f64 / segments as f64);
                let (x, z, _) = path[((s_from_bottom / ds).round() as usize).min(steps)];
                point(x, z)
            })
            .collect(),
        // Joints cut at the modules fall between grid points: each on the chord between the two around it.
        CableJoints::At(arcs_m) => arcs_m
            .iter()
            .map(|&arc_m| {
                let t = ((length_m - arc_m) / ds).clamp(0.0, steps as f64);
                let (k, f) = (t.floor() as usize, t - t.floor());
                let ((x0, z0, _), (x1, z1, _)) = (path[k], path[(k + 1).min(steps)]);
                point(x0 + f * (x1 - x0), z0 + f * (z1 - z0))
            })
            .collect(),
    };
    let top_direction = {
        let (x0, z0, _) = path[steps - 1];
        let (x1, z1, _) = path[steps];
        (-e_h * (x1 - x0) + Vector3::z() * (z1 - z0)).normalize()
    };
    let top_tension_n = top_direction * -path[steps].2;
    Ok(CableShape { points, top_tension_n })
}

/// Where [`cable_shape`] gives its points: at `segments` equal elements' joints, or at the arc lengths
/// from the top of elements of any lengths (0 to L).
#[derive(Debug, Clone, Copy)]
pub enum CableJoints<'a> {
    Equal { segments: usize },
    At(&'a [f64]),
}

/// A cable's static shape: points from the top at its joints, and the force the cable puts on its top
/// support.
#[derive(Debug, Clone)]
pub struct CableShape {
    pub points: Vec<Vector3<f64>>,
    pub top_tension_n: Vector3<f64>,
}

/// The pipeline of `config` in its static shape, hanging from `ship_point` in `current`; with `hose_end`
/// the hose is laid out and its lower end held there, else the buffer hangs free.
pub fn static_pipeline(
    config: &SystemConfig,
    ship_point: Vector3<f64>,
    current: CurrentProfile,
    hose_end: Option<Vector3<f64>>,
) -> Result<(Chain, PipelineLayout)> {
    static_pipeline_reusing(config, ship_point, current, hose_end, &mut StaticStarts::default())
}

/// As [`static_pipeline`], taking the in-plane shape from `starts` when it holds one for the same inputs,
/// and keeping a new one there.
pub fn static_pipeline_reusing(
    config: &SystemConfig,
    ship_point: Vector3<f64>,
    current: CurrentProfile,
    hose_end: Option<Vector3<f64>>,
    starts: &mut StaticStarts,
) -> Result<(Chain, PipelineLayout)> {
    // Formatted only on failure: every reset of a randomised env comes through here.
    static_pipeline_unnamed(config, ship_point, current.clone(), hose_end, starts).map_err(|e| match e {
        Error::Simulation(message) => {
            Error::Simulation(format!("{message}; with {}", static_inputs(config, ship_point, &current, hose_end)))
        }
        other => other,
    })
}

/// The inputs that make a static shape hard to find, for the error when it is not found: the current at
/// the surface and at the seafloor, the lengths, the buffer, where the hose's end is held.
fn static_inputs(
    config: &SystemConfig,
    ship_point: Vector3<f64>,
    current: &CurrentProfile,
    hose_end: Option<Vector3<f64>>,
) -> String {
    let speed = |z: f64| current.at(z).xy().norm();
    let mut text = format!(
        "current {:.2} m/s at the surface and {:.2} m/s at the seafloor, lift_pipe.length_m = {}, hose.length_m = {}, \
         buffer.mass_kg = {} (volume_m3 = {})",
        speed(ship_point.z),
        speed(-config.water.depth_m),
        config.lift_pipe.length_m,
        config.hose.length_m,
        config.buffer.mass_kg,
        config.buffer.volume_m3,
    );
    if let Some(end) = hose_end {
        let d = end - ship_point;
        text +=
            &format!(", the hose's end {:.0} m from the ship horizontally and {:.0} m below it", d.x.hypot(d.y), -d.z);
    }
    text
}

/// The grid, m, that the in-plane problem's span (the hose end's distance from the ship and its drop) is
/// rounded to before it is solved: the same start turned to another heading differs in the last bits of
/// its span, and rounded it is one problem, solved once ([`StaticStarts`]). A nanometre is far below
/// anything the static shape or the joints' springs resolve.
const IN_PLANE_SPAN_GRID_M: f64 = 1e-9;

/// How many in-plane shapes [`StaticStarts`] keeps: an env in still water needs one. A randomised env's
/// draws (sediment, heave, current) change the problem at every reset, so more would seldom be used.
const MAX_STATIC_STARTS: usize = 4;

/// The inputs that fix an in-plane static shape, which is solved with the ship at the origin.
#[derive(Debug, Clone)]
struct InPlaneProblem {
    config: SystemConfig,
    ship_z_m: f64,
    span_m: f64,
    drop_m: f64,
    /// The current's components along the plane (what the solve reads).
    current: CurrentProfile,
}

impl InPlaneProblem {
    /// The same problem: the numbers to the bit, so that a kept shape is what this problem's solve gives
    /// (the config by its values: one env's config is one value).
    fn is(&self, other: &Self) -> bool {
        [self.ship_z_m, self.span_m, self.drop_m].map(f64::to_bits)
            == [other.ship_z_m, other.span_m, other.drop_m].map(f64::to_bits)
            && self.current.same_bits(&other.current)
            && self.config == other.config
    }
}

/// In-plane static shapes already solved, by the inputs that fix them. Every reset of an env in still
/// water on a new lane pattern solves the same shape turned to the path's heading; kept here, it is solved
/// once. The shape is always solved from the problem alone (at the origin, from the rounded span), so a
/// shape taken from here has the bits that solving it again would give: results never depend on what was
/// solved before.
#[derive(Debug, Clone, Default)]
pub struct StaticStarts {
    solved: std::collections::VecDeque<(InPlaneProblem, Chain, PipelineLayout)>,
}

impl StaticStarts {
    /// How many shapes are kept.
    pub fn len(&self) -> usize {
        self.solved.len()
    }

    pub fn is_empty(&self) -> bool {
        self.solved.is_empty()
    }

    fn solved(&self, problem: &InPlaneProblem) -> Option<(Chain, PipelineLayout)> {
        self.solved.iter().find(|(p, _, _)| p.is(problem)).map(|(_, c, l)| (c.clone(), *l))
    }

    fn keep(&mut self, problem: InPlaneProblem, chain: &Chain, layout: PipelineLayout) {
        if self.solved.len() == MAX_STATIC_STARTS {
            self.solved.pop_front();
        }
        self.solved.push_back((problem, chain.clone(), layout));
    }
}

/// The in-plane static shape: the pipeline hanging from `ship_point` with the hose's end held at `anchor`,
/// in the plane of world x through the ship, under `along_plane` (a current with no component across it).
fn solve_in_plane(
    config: &SystemConfig,
    ship_point: Vector3<f64>,
    anchor: Vector3<f64>,
    along_plane: CurrentProfile,
) -> Result<(Chain, PipelineLayout)> {
    let (mut chain, layout) = build_pipeline(config, ship_point, along_plane, true);
    attach_hose_end(&mut chain, &layout, config, anchor)?;
    solve_static_to_anchor(&mut chain, anchor, 4, 80)?;
    Ok((chain, layout))
}

fn static_pipeline_unnamed(
    config: &SystemConfig,
    ship_point: Vector3<f64>,
    current: CurrentProfile,
    hose_end: Option<Vector3<f64>>,
    starts: &mut StaticStarts,
) -> Result<(Chain, PipelineLayout)> {
    // The in-plane problem first: the shape in the vertical plane through ship and hose end under the
    // current's components along that plane, solved with the end put exactly in the plane of world x
    // (Newton's method keeps an exactly planar shape planar), then turned into place. The current's
    // part across the plane then moves the shape out of it, solved in 3D by pseudo-transient
    // continuation: the in-plane shape is an equilibrium but not a stable one (a lateral swing of the
    // hose's arch grows at 0.12 1/s: the in_plane_stability study of rust_core/examples/
    // static_3d_studies.rs), so plain Newton from it wanders.
    match hose_end {
        Some(end) => {
            let d = end - ship_point;
            let horizontal = d.x.hypot(d.y);
            let azimuth_rad = if horizontal > 1e-9 { d.y.atan2(d.x) } else { 0.0 };
            let in_plane = current.turned(-azimuth_rad);
            let crosses = in_plane.crosses_xz();
            let (mut chain, layout) = if crosses {
                // The 3D solve that follows starts from this shape, and near the ship it can depend on
                // the shape's last bits (the hard starts of tests/static_3d.rs): solved where it stands,
                // as before, and not kept.
                let anchor = ship_point + Vector3::new(horizontal, 0.0, d.z);
                let (mut chain, layout) = solve_in_plane(config, ship_point, anchor, in_plane.projected_xz())?;
                if azimuth_rad != 0.0 {
                    chain.turn_about_vertical(ship_point, azimuth_rad);
                    // The end where it was asked to be (the turn leaves it a rounding error away).
                    if let Some(b) = chain.bottom.as_mut() {
                        b.point_m = end;
                    }
                }
                (chain, layout)
            } else {
                let on_grid = |x: f64| (x / IN_PLANE_SPAN_GRID_M).round() * IN_PLANE_SPAN_GRID_M;
                let problem = InPlaneProblem {
                    config: config.clone(),
                    ship_z_m: ship_point.z,
                    span_m: on_grid(horizontal),
                    drop_m: on_grid(-d.z),
                    current: in_plane.projected_xz(),
                };
                let origin = Vector3::new(0.0, 0.0, ship_point.z);
                let (mut chain, layout) = match starts.solved(&problem) {
                    Some(solved) => solved,
                    None => {
                        let anchor = origin + Vector3::new(problem.span_m, 0.0, -problem.drop_m);
                        let solved = solve_in_plane(config, origin, anchor, problem.current.clone())?;
                        starts.keep(problem, &solved.0, solved.1);
                        solved
                    }
                };
                if azimuth_rad != 0.0 {
                    chain.turn_about_vertical(origin, azimuth_rad);
                }
                chain.shift_horizontally(ship_point - origin);
                // The ends where they were asked to be (the turn, the shift and the span's grid leave them
                // a rounding error away).
                chain.top.point_m = ship_point;
                if let Some(b) = chain.bottom.as_mut() {
                    b.point_m = end;
                }
                (chain, layout)
            };
            // The current as given (the turn gives back the in-plane one, up to rounding).
            chain.ocean.current = current.clone();
            if crosses {
                let contact = chain.contact;
                chain.contact.stiffness_n_m2 = 0.0;
                // The lift pipe and buffer are stable under any current; the pseudo-transient shift
                // goes on the hose alone, where the unstable directions are, so the lift pipe's slow
                // pendulum swing out to the current is solved at Newton's rate.
                let from_plane = chain.state.clone();
                let solve = |chain: &mut Chain| {
                    chain.solve_static_pseudo_transient(STATIC_3D_ITERATIONS, layout.buffer_index + 1)
                };
                let outcome = solve(&mut chain).or_else(|first| {
                    // A rare start near the ship finds no step that lowers the merit (docs/performance.md).
                    // Continuation in the current: the shape under half of it, then under all of it from
                    // there; the first error, so marked, if that fails too.
                    chain.state = from_plane;
                    chain.ocean.current = current.scaled(0.5);
                    let half = solve(&mut chain);
                    chain.ocean.current = current.clone();
                    half.and_then(|_| solve(&mut chain)).map_err(|_| match first {
                        Error::Simulation(m) => Error::Simulation(format!("{m} (and from half the current)")),
                        other => other,
                    })
                });
                chain.contact = contact;
                outcome?;
            }
            Ok((chain, layout))
        }
        None => {
            // The current given to the build is replaced below (the bodies read only the water's density
            // and gravity).
            let (mut chain, layout) = build_pipeline(config, ship_point, current.projected_xz(), false);
            chain.ocean.current = current;
            prestretch_hanging(&mut chain, layout.buffer_index + 1, 0.0);
            chain.solve_static(50)?;
            Ok((chain, layout))
        }
    }
}

/// Iterations allowed to each stage of the 3D static solve from the in-plane shape: near-still water with
/// the miner under the ship walks slowly off the in-plane saddle (docs/performance.md).
pub(super) const STATIC_3D_ITERATIONS: usize = 6000;

/// Static shape with the bottom joint moved from where the laid-out hose ends to `anchor_m` in `steps`
/// equal moves, Newton's method after each (seafloor contact off meanwhile). Returns the iterations used.
pub fn solve_static_to_anchor(
    chain: &mut Chain,
    anchor_m: Vector3<f64>,
    steps: usize,
    max_iterations: usize,
) -> Result<usize> {
    let start =
        chain.bottom.as_ref().map(|b| b.point_m).ok_or_else(|| Error::Simulation("pipe: no bottom joint".into()))?;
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

impl Chain {
    /// Stops every body, and gives the body lengths and the size of a displacement the static solves
    /// measure steps with: translations in m, rotations as the displacement they give at the body's ends.
    pub(super) fn at_rest_for_static(&mut self) -> (Vec<f64>, impl Fn(&[Vector6<f64>]) -> f64) {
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
        // Kept across the iterations: fresh matrices each time cost their zeroing (docs/performance.md).
        let mut k = BlockTridiagonal::zeros(n);
        for iteration in 1..=max_iterations {
            self.assemble(&self.state, &mut f);
            // The closed-form ∂F/∂x the time step factors (tested against central differences), in place
            // of a difference Jacobian's 36 load evaluations (docs/performance.md#the-static-solves-stiffness).
            self.analytic_jacobians_into(&self.state, 0, &mut k, None);
            let factors =
                k.factor().ok_or_else(|| Error::Simulation("pipe: the static stiffness matrix is singular".into()))?;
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
    /// model: the hose's arch swings sideways at 0.12 1/s; rust_core/examples/static_3d_studies.rs) τ (s²) is kept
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
        // rejected step returns to the same state. The closed-form ∂F/∂x, as in solve_static.
        let mut at_state: Option<bool> = None;
        let (mut stiffness, mut a) = (BlockTridiagonal::zeros(n), BlockTridiagonal::zeros(n));
        for iteration in 1..=max_iterations {
            if at_state.is_none() {
                self.analytic_jacobians_into(&self.state, 0, &mut stiffness, None);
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
                at_state = Some(definite);
            }
            let definite = at_state.expect("made above");
            let factors = loop {
                a.diag.copy_from_slice(&stiffness.diag);
                a.lower.copy_from_slice(&stiffness.lower);
                a.upper.copy_from_slice(&stiffness.upper);
                for i in shifted_from..n {
                    a.diag[i] += self.mass_block(i) / tau;
                }
                match a.factor_with_inertia() {
                    Some((factors, 0)) => break factors,
                    _ if tau > 1e-8 => tau *= 0.25,
                    _ => {
                        return Err(Error::Simulation(
                            "pipe: the 3D static solve found no positive-definite pseudo-transient step".into(),
                        ))
                    }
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
            // A step into non-finite loads (a joint torn apart) is refused like a growing one: the
            // comparison is written so that NaN fails it.
            let growth = if definite { 1.0 } else { 2.0 };
            if !(size(&solve(&factors, &trial)) <= growth * d_size) {
                self.state = start;
                tau *= 0.25;
                if tau < 1e-8 {
                    return Err(Error::Simulation(format!(
                        "pipe: the 3D static shape did not converge: no step reduces its merit (last Newton correction {last_size:.3e} m)"
                    )));
                }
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

    pub(super) fn apply_displacement(&mut self, dx: &[Vector6<f64>], fraction: f64) {
        for (i, d) in dx.iter().enumerate() {
            self.state.position_m[i] += d.fixed_rows::<3>(0) * fraction;
            let w: Vector3<f64> = d.fixed_rows::<3>(3) * fraction;
            self.state.orientation[i] *= UnitQuaternion::from_scaled_axis(w);
        }
    }
}
