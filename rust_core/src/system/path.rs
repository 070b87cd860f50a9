//! Mining paths (docs/model.md#operation-modes-and-paths): straight lanes joined by circular turns, from
//! waypoints with a turn radius at each corner; projection (arc length reached, cross-track error, path
//! heading, curvature) for the controller and the reward; and a seeded generator of random lane patterns for
//! training.

use serde::{Deserialize, Serialize};

use crate::error::{ConfigError, Problem};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathSpec {
    pub name: String,
    pub waypoints: Vec<Waypoint>,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Waypoint {
    pub x_m: f64,
    pub y_m: f64,
    /// Radius of the turn that rounds this corner (ignored at the first and last waypoint), m.
    #[serde(default)]
    pub turn_radius_m: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Segment {
    Line {
        start: [f64; 2],
        end: [f64; 2],
    },
    /// Counter-clockwise positive `sweep_rad` from `start_angle_rad` around `centre`.
    Arc {
        centre: [f64; 2],
        radius_m: f64,
        start_angle_rad: f64,
        sweep_rad: f64,
    },
}

impl Segment {
    fn length(&self) -> f64 {
        match *self {
            Segment::Line { start, end } => (end[0] - start[0]).hypot(end[1] - start[1]),
            Segment::Arc { radius_m, sweep_rad, .. } => radius_m * sweep_rad.abs(),
        }
    }

    /// Closest point: (arc length from the segment's start, distance squared, point, heading).
    fn closest(&self, p: [f64; 2]) -> (f64, f64, [f64; 2], f64) {
        match *self {
            Segment::Line { start, end } => {
                let d = [end[0] - start[0], end[1] - start[1]];
                let len2 = d[0] * d[0] + d[1] * d[1];
                let f = (((p[0] - start[0]) * d[0] + (p[1] - start[1]) * d[1]) / len2).clamp(0.0, 1.0);
                let q = [start[0] + f * d[0], start[1] + f * d[1]];
                let dist2 = (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2);
                (f * len2.sqrt(), dist2, q, d[1].atan2(d[0]))
            }
            Segment::Arc { centre, radius_m, start_angle_rad, sweep_rad } => {
                let angle = (p[1] - centre[1]).atan2(p[0] - centre[0]);
                // Angle travelled from the start in the sweep's sense, wrapped to [0, 2π).
                let raw = (angle - start_angle_rad) * sweep_rad.signum();
                let travelled = raw.rem_euclid(std::f64::consts::TAU);
                // Beyond the arc's end: clamp to whichever end is nearer in angle.
                let t = if travelled <= sweep_rad.abs() {
                    travelled
                } else if travelled - sweep_rad.abs() < std::f64::consts::TAU - travelled {
                    sweep_rad.abs()
                } else {
                    0.0
                };
                let a = start_angle_rad + t * sweep_rad.signum();
                let q = [centre[0] + radius_m * a.cos(), centre[1] + radius_m * a.sin()];
                let dist2 = (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2);
                let heading = a + sweep_rad.signum() * std::f64::consts::FRAC_PI_2;
                (t * radius_m, dist2, q, heading)
            }
        }
    }
}

/// Where a point is relative to the path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection {
    /// Arc length of the closest path point from the start, m.
    pub s_m: f64,
    /// Signed distance, positive to the left of the direction of travel, m.
    pub cross_track_m: f64,
    /// Path heading at the closest point, rad from world +x, counter-clockwise.
    pub heading_rad: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct MiningPath {
    pub name: String,
    segments: Vec<Segment>,
    starts_m: Vec<f64>,
    pub length_m: f64,
}

impl MiningPath {
    /// Straight legs between waypoints, each interior corner rounded by an arc of its turn radius.
    pub fn new(spec: &PathSpec, source: &str) -> Result<Self, ConfigError> {
        let w = &spec.waypoints;
        let mut problems = Vec::new();
        if w.len() < 2 {
            problems.push(Problem {
                key: "waypoints".into(),
                value: w.len().to_string(),
                allowed: "need at least 2 waypoints".into(),
            });
        }
        for (i, p) in w.iter().enumerate() {
            if !(p.x_m.is_finite() && p.y_m.is_finite()) {
                problems.push(Problem {
                    key: format!("waypoints[{i}]"),
                    value: format!("({}, {})", p.x_m, p.y_m),
                    allowed: "must be finite".into(),
                });
            }
            if !(p.turn_radius_m >= 0.0 && p.turn_radius_m.is_finite()) {
                problems.push(Problem {
                    key: format!("waypoints[{i}].turn_radius_m"),
                    value: p.turn_radius_m.to_string(),
                    allowed: "must be a finite radius >= 0".into(),
                });
            }
        }
        if !problems.is_empty() {
            return Err(ConfigError { source_name: source.to_string(), problems });
        }
        // Tangent distance of each corner's fillet: r tan(θ/2), θ the turn angle.
        let n = w.len();
        let mut cut = vec![0.0; n];
        let mut turn = vec![0.0; n];
        for i in 1..n - 1 {
            let a = (w[i].y_m - w[i - 1].y_m).atan2(w[i].x_m - w[i - 1].x_m);
            let b = (w[i + 1].y_m - w[i].y_m).atan2(w[i + 1].x_m - w[i].x_m);
            let theta = crate::math::wrap_angle_rad(b - a);
            if theta.abs() > std::f64::consts::PI - 1e-6 {
                problems.push(Problem {
                    key: format!("waypoints[{i}]"),
                    value: "".into(),
                    allowed: "reverses the path; split a U-turn into two corners".into(),
                });
                continue;
            }
            turn[i] = theta;
            cut[i] = w[i].turn_radius_m * (theta.abs() / 2.0).tan();
        }
        for i in 0..n - 1 {
            let leg = (w[i + 1].x_m - w[i].x_m).hypot(w[i + 1].y_m - w[i].y_m);
            if cut[i] + cut[i + 1] > leg * (1.0 + 1e-9) {
                problems.push(Problem {
                    key: format!("waypoints[{}]", i + 1),
                    value: format!("leg of {leg:.2} m"),
                    allowed: format!(
                        "the turns at its ends need {:.2} m; make the leg longer or the radii smaller",
                        cut[i] + cut[i + 1]
                    ),
                });
            }
        }
        if !problems.is_empty() {
            return Err(ConfigError { source_name: source.to_string(), problems });
        }
        let mut segments = Vec::new();
        let mut position = [w[0].x_m, w[0].y_m];
        for i in 1..n {
            let (from, to) = ([w[i - 1].x_m, w[i - 1].y_m], [w[i].x_m, w[i].y_m]);
            let leg = (to[0] - from[0]).hypot(to[1] - from[1]);
            let dir = [(to[0] - from[0]) / leg, (to[1] - from[1]) / leg];
            let line_end = [to[0] - dir[0] * cut[i], to[1] - dir[1] * cut[i]];
            if (line_end[0] - position[0]).hypot(line_end[1] - position[1]) > 1e-9 {
                segments.push(Segment::Line { start: position, end: line_end });
            }
            position = line_end;
            if i < n - 1 && cut[i] > 0.0 {
                let r = w[i].turn_radius_m;
                let sign = turn[i].signum();
                // The centre is to the left (right) of the incoming leg for a left (right) turn.
                let centre = [line_end[0] - sign * dir[1] * r, line_end[1] + sign * dir[0] * r];
                let start_angle = (line_end[1] - centre[1]).atan2(line_end[0] - centre[0]);
                segments.push(Segment::Arc { centre, radius_m: r, start_angle_rad: start_angle, sweep_rad: turn[i] });
                let a = start_angle + turn[i];
                position = [centre[0] + r * a.cos(), centre[1] + r * a.sin()];
            }
        }
        let mut starts_m = Vec::with_capacity(segments.len());
        let mut total = 0.0;
        for s in &segments {
            starts_m.push(total);
            total += s.length();
        }
        Ok(MiningPath { name: spec.name.clone(), segments, starts_m, length_m: total })
    }

    /// The path point and heading at arc length `s_m` (clamped to the path).
    /// The path at `intervals` + 1 evenly spaced arc lengths from start to end, (x, y) in m: what a
    /// frame or a replay draws.
    pub fn sampled_xy(&self, intervals: usize) -> Vec<[f64; 2]> {
        let n = intervals.max(1);
        (0..=n).map(|k| self.point_at(self.length_m * k as f64 / n as f64).0).collect()
    }

    pub fn point_at(&self, s_m: f64) -> ([f64; 2], f64) {
        let s_m = s_m.clamp(0.0, self.length_m);
        let k = self.starts_m.partition_point(|start| *start <= s_m).saturating_sub(1);
        let local = s_m - self.starts_m[k];
        match self.segments[k] {
            Segment::Line { start, end } => {
                let len = (end[0] - start[0]).hypot(end[1] - start[1]);
                let f = if len > 0.0 { (local / len).min(1.0) } else { 0.0 };
                (
                    [start[0] + f * (end[0] - start[0]), start[1] + f * (end[1] - start[1])],
                    (end[1] - start[1]).atan2(end[0] - start[0]),
                )
            }
            Segment::Arc { centre, radius_m, start_angle_rad, sweep_rad } => {
                let a = start_angle_rad + sweep_rad.signum() * (local / radius_m).min(sweep_rad.abs());
                (
                    [centre[0] + radius_m * a.cos(), centre[1] + radius_m * a.sin()],
                    a + sweep_rad.signum() * std::f64::consts::FRAC_PI_2,
                )
            }
        }
    }

    /// Signed curvature at arc length `s_m` (positive turning left), 1/m.
    pub fn curvature_at(&self, s_m: f64) -> f64 {
        let s_m = s_m.clamp(0.0, self.length_m);
        let k = self.starts_m.partition_point(|start| *start <= s_m).saturating_sub(1);
        match self.segments[k] {
            Segment::Line { .. } => 0.0,
            Segment::Arc { radius_m, sweep_rad, .. } => sweep_rad.signum() / radius_m,
        }
    }

    /// Arc length at which the first turn begins (infinite for a path without turns), m.
    pub fn first_turn_start_m(&self) -> f64 {
        self.segments
            .iter()
            .zip(&self.starts_m)
            .find(|(seg, _)| matches!(seg, Segment::Arc { .. }))
            .map_or(f64::INFINITY, |(_, start)| *start)
    }

    /// The turn the miner is in or comes to next from arc length `s_m`: (arc length at which it starts,
    /// its signed sweep, rad, positive turning left); None when no turn is left.
    pub fn next_turn(&self, s_m: f64) -> Option<(f64, f64)> {
        self.segments.iter().zip(&self.starts_m).find_map(|(seg, start)| match *seg {
            Segment::Arc { sweep_rad, .. } if start + seg.length() > s_m => Some((*start, sweep_rad)),
            _ => None,
        })
    }

    /// The largest |curvature| on [from_m, to_m], 1/m.
    pub fn max_abs_curvature_between(&self, from_m: f64, to_m: f64) -> f64 {
        self.segments
            .iter()
            .zip(&self.starts_m)
            .filter(|(seg, start)| **start <= to_m && **start + seg.length() >= from_m)
            .map(|(seg, _)| match *seg {
                Segment::Line { .. } => 0.0,
                Segment::Arc { radius_m, .. } => 1.0 / radius_m,
            })
            .fold(0.0, f64::max)
    }

    /// The closest path point to `p` (x, y), the earliest one on ties.
    pub fn project(&self, p: [f64; 2]) -> Projection {
        self.project_within(p, f64::NEG_INFINITY, f64::INFINITY)
    }

    /// The closest point among the segments that overlap [from_m, to_m] of arc length: a follower that
    /// remembers where it was does not jump to a neighbouring lane or a crossing.
    pub fn project_within(&self, p: [f64; 2], from_m: f64, to_m: f64) -> Projection {
        let mut best: Option<(f64, f64, [f64; 2], f64)> = None;
        for (seg, start) in self.segments.iter().zip(&self.starts_m) {
            if *start > to_m || start + seg.length() < from_m {
                continue;
            }
            let (s, d2, q, h) = seg.closest(p);
            if best.is_none_or(|b| d2 < b.1 - 1e-12) {
                best = Some((start + s, d2, q, h));
            }
        }
        let (s, _, q, heading) = match best {
            Some(b) => b,
            None => return self.project(p),
        };
        let left = [-heading.sin(), heading.cos()];
        let cross = (p[0] - q[0]) * left[0] + (p[1] - q[1]) * left[1];
        Projection { s_m: s, cross_track_m: cross, heading_rad: heading }
    }
}

/// Ranges of the random lane generator (`configs/paths/random.toml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LaneGeneratorSpec {
    /// Number of lanes, inclusive range; one lane ends in a single 90° turn onto a cross lane (mode I's
    /// pattern), more are joined by U-turns (mode II's).
    pub lanes: [u32; 2],
    pub lane_length_m: [f64; 2],
    pub lane_spacing_m: [f64; 2],
    /// Drawn up to half the lane spacing, which a U-turn of two corners needs.
    pub turn_radius_m: [f64; 2],
    /// Heading of the first lane, degrees from world +x.
    pub heading_deg: [f64; 2],
    /// Length of the cross lane after a one-lane pattern's turn, m.
    pub cross_lane_length_m: [f64; 2],
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LaneGeneratorFile {
    pub name: String,
    pub random: LaneGeneratorSpec,
}

/// One pattern's values drawn from a [`LaneGeneratorSpec`]'s ranges (the sweep's table shows them).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LaneDraws {
    pub lanes: u32,
    pub lane_length_m: f64,
    pub lane_spacing_m: f64,
    pub turn_radius_m: f64,
    pub heading_deg: f64,
    pub cross_lane_length_m: f64,
    /// The lanes step to the left of the first (else to its right).
    pub left: bool,
}

impl LaneGeneratorSpec {
    /// `spec` with its ranges checked; `source` names where it came from in errors.
    pub fn checked(spec: LaneGeneratorSpec, source: &str) -> Result<Self, ConfigError> {
        let mut problems = Vec::new();
        let mut range = |key: &str, r: [f64; 2], lo: f64| {
            if !(r[0] >= lo && r[1] >= r[0] && r[1].is_finite()) {
                problems.push(Problem {
                    key: format!("random.{key}"),
                    value: format!("{r:?}"),
                    allowed: format!("must be [min, max] with {lo} <= min <= max, finite"),
                });
            }
        };
        range("lane_length_m", spec.lane_length_m, 1.0);
        range("lane_spacing_m", spec.lane_spacing_m, 1.0);
        range("turn_radius_m", spec.turn_radius_m, 0.5);
        range("heading_deg", spec.heading_deg, -360.0);
        range("cross_lane_length_m", spec.cross_lane_length_m, 1.0);
        if !(spec.lanes[0] >= 1 && spec.lanes[1] >= spec.lanes[0] && spec.lanes[1] <= 50) {
            problems.push(Problem {
                key: "random.lanes".into(),
                value: format!("{:?}", spec.lanes),
                allowed: "must be [min, max] with 1 <= min <= max <= 50".into(),
            });
        }
        if problems.is_empty() && spec.turn_radius_m[0] > spec.lane_spacing_m[0] / 2.0 {
            problems.push(Problem {
                key: "random.turn_radius_m".into(),
                value: format!("{:?}", spec.turn_radius_m),
                allowed: format!(
                    "the smallest radius must be at most half the smallest lane spacing ({})",
                    spec.lane_spacing_m[0] / 2.0
                ),
            });
        }
        if problems.is_empty() && spec.turn_radius_m[1] * 2.0 > spec.lane_length_m[0].min(spec.cross_lane_length_m[0]) {
            problems.push(Problem {
                key: "random.turn_radius_m".into(),
                value: format!("{:?}", spec.turn_radius_m),
                allowed: "the largest radius must leave the shortest lane at least two radii long".into(),
            });
        }
        if !problems.is_empty() {
            return Err(ConfigError { source_name: source.to_string(), problems });
        }
        Ok(spec)
    }

    /// What the pattern of `seed` draws from the ranges, the values [`Self::generate`] lays it out from.
    pub fn draws(&self, seed: u64) -> LaneDraws {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut draw = |r: [f64; 2]| if r[1] > r[0] { rng.random_range(r[0]..r[1]) } else { r[0] };
        let heading_deg = draw(self.heading_deg);
        let lane_length_m = draw(self.lane_length_m);
        let lane_spacing_m = draw(self.lane_spacing_m);
        let turn_radius_m = draw([self.turn_radius_m[0], self.turn_radius_m[1].min(lane_spacing_m / 2.0)]);
        let cross_lane_length_m = draw(self.cross_lane_length_m);
        let lanes = rng.random_range(self.lanes[0]..=self.lanes[1]);
        let left = rng.random_bool(0.5);
        LaneDraws { lanes, lane_length_m, lane_spacing_m, turn_radius_m, heading_deg, cross_lane_length_m, left }
    }

    /// The pattern for `seed`, starting at `start_xy_m`: the same seed gives the same path on every machine
    /// (ChaCha8 is specified bit for bit).
    pub fn generate(&self, seed: u64, start_xy_m: [f64; 2]) -> MiningPath {
        let d = self.draws(seed);
        let (heading, lane, spacing, radius, cross, lanes) = (
            d.heading_deg.to_radians(),
            d.lane_length_m,
            d.lane_spacing_m,
            d.turn_radius_m,
            d.cross_lane_length_m,
            d.lanes,
        );
        let side = if d.left { 1.0 } else { -1.0 };
        // In the pattern's own frame: lanes along +x, stepping sideways to `side` (+y is left).
        let mut local = vec![[0.0, 0.0]];
        if lanes == 1 {
            local.push([lane, 0.0]);
            local.push([lane, side * cross]);
        } else {
            for k in 0..lanes {
                let y = side * spacing * k as f64;
                let (from, to) = if k % 2 == 0 { (0.0, lane) } else { (lane, 0.0) };
                if k > 0 {
                    local.push([from, y]);
                }
                local.push([to, y]);
            }
        }
        let (c, s) = (heading.cos(), heading.sin());
        let last = local.len() - 1;
        let waypoints = local
            .iter()
            .enumerate()
            .map(|(i, p)| Waypoint {
                x_m: start_xy_m[0] + c * p[0] - s * p[1],
                y_m: start_xy_m[1] + s * p[0] + c * p[1],
                turn_radius_m: if i == 0 || i == last { 0.0 } else { radius },
            })
            .collect();
        let spec = PathSpec { name: format!("random-{seed}"), waypoints };
        MiningPath::new(&spec, &spec.name).expect("the generator's ranges were checked to give valid paths")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mode(name: &str) -> MiningPath {
        let p = crate::test_support::configs_dir().join("paths").join(format!("{name}.toml"));
        MiningPath::from_file(&p).unwrap()
    }

    #[test]
    fn mode_i_length_is_its_legs_less_the_cut_corner_plus_the_arc() {
        // Two 300 m legs with a 90° corner of radius 20 m: 600 − 2·20 + 20·π/2.
        let p = mode("mode_I");
        let expected = 600.0 - 40.0 + 20.0 * std::f64::consts::FRAC_PI_2;
        assert!((p.length_m - expected).abs() < 1e-9, "{} vs {expected}", p.length_m);
    }

    #[test]
    fn projection_gives_arc_length_cross_track_and_heading() {
        let p = mode("mode_I");
        let on_first = p.project([100.0, 2.0]);
        assert!((on_first.s_m - 100.0).abs() < 1e-9 && (on_first.cross_track_m - 2.0).abs() < 1e-9);
        assert!(on_first.heading_rad.abs() < 1e-12);
        // Middle of the turn: the arc's centre is (280, 20); a point 1 m outside it, at 45°.
        let a = -std::f64::consts::FRAC_PI_4;
        let outside = [280.0 + 21.0 * a.cos(), 20.0 + 21.0 * a.sin()];
        let mid = p.project(outside);
        assert!((mid.s_m - (280.0 + 20.0 * std::f64::consts::FRAC_PI_4)).abs() < 1e-9, "{mid:?}");
        assert!((mid.cross_track_m + 1.0).abs() < 1e-9, "outside a left turn is to the right: {mid:?}");
        assert!((mid.heading_rad - std::f64::consts::FRAC_PI_4).abs() < 1e-9);
        let on_last = p.project([299.0, 200.0]);
        assert!(
            (on_last.heading_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-12
                && (on_last.cross_track_m - 1.0).abs() < 1e-9
        );
    }

    #[test]
    fn mode_ii_turns_back_onto_a_parallel_lane() {
        let p = mode("mode_II");
        let back = p.project([150.0, 31.0]);
        assert!((back.heading_rad.abs() - std::f64::consts::PI).abs() < 1e-9, "second lane runs back: {back:?}");
        assert!((back.cross_track_m + 1.0).abs() < 1e-9, "running west, +y is to the right: {back:?}");
    }

    #[test]
    fn point_at_walks_the_path_and_projects_back() {
        let p = mode("mode_II");
        for k in 0..=40 {
            let s = p.length_m * k as f64 / 40.0;
            let (q, h) = p.point_at(s);
            let back = p.project(q);
            assert!((back.s_m - s).abs() < 1e-6 && back.cross_track_m.abs() < 1e-6, "s {s}: {back:?}");
            let dh =
                (back.heading_rad - h + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
            assert!(dh.abs() < 1e-9);
        }
    }

    #[test]
    fn random_patterns_are_seeded_and_follow_their_ranges() {
        let file = crate::test_support::configs_dir().join("paths").join("random.toml");
        let g = LaneGeneratorSpec::from_file(&file).unwrap();
        let mut lanes_seen = std::collections::BTreeSet::new();
        for seed in 0..40 {
            let a = g.generate(seed, [0.0, 0.0]);
            assert_eq!(a, g.generate(seed, [0.0, 0.0]), "seed {seed} repeats");
            let arcs = a.segments.iter().filter(|s| matches!(s, Segment::Arc { .. })).count();
            lanes_seen.insert(arcs);
            for seg in &a.segments {
                if let Segment::Arc { radius_m, sweep_rad, .. } = *seg {
                    assert!(radius_m >= g.turn_radius_m[0] && radius_m <= g.turn_radius_m[1], "{radius_m}");
                    assert!((sweep_rad.abs() - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
                }
            }
            let (start, _) = a.point_at(0.0);
            assert!(start[0].hypot(start[1]) < 1e-9);
        }
        assert_ne!(g.generate(1, [0.0, 0.0]), g.generate(2, [0.0, 0.0]));
        assert!(lanes_seen.len() >= 2, "both patterns appear: {lanes_seen:?}");
    }

    #[test]
    fn projection_within_a_window_stays_on_its_lane() {
        let p = mode("mode_II");
        // Midway between the first and second lanes, on the first lane's side of the window.
        let near_start = p.project_within([150.0, 14.0], 0.0, 200.0);
        assert!((near_start.s_m - 150.0).abs() < 1e-9 && (near_start.cross_track_m - 14.0).abs() < 1e-9);
        let global = p.project([150.0, 16.0]);
        assert!((global.heading_rad.abs() - std::f64::consts::PI).abs() < 1e-9, "globally the second lane is nearer");
        assert!((p.curvature_at(300.0) - 1.0 / 15.0).abs() < 1e-12 && p.curvature_at(100.0) == 0.0);
        assert!(
            (p.first_turn_start_m() - 285.0).abs() < 1e-9,
            "the first corner's fillet starts r tan 45° = 15 m early"
        );
        assert!((p.max_abs_curvature_between(250.0, 290.0) - 1.0 / 15.0).abs() < 1e-12);
        assert_eq!(p.max_abs_curvature_between(10.0, 200.0), 0.0);
    }

    #[test]
    fn next_turn_is_the_one_the_miner_is_in_or_comes_to() {
        use std::f64::consts::FRAC_PI_2;
        // Mode I: the 90° left corner at (300, 0), radius 20 m, starts 20 m early and sweeps 20π/2 m.
        let p = mode("mode_I");
        let arc_end = 280.0 + 20.0 * FRAC_PI_2;
        for s in [0.0, 150.0, 279.9, 280.0, arc_end - 0.1] {
            let (start, sweep) = p.next_turn(s).expect("the corner is ahead or under the miner");
            assert!((start - 280.0).abs() < 1e-9 && (sweep - FRAC_PI_2).abs() < 1e-12, "s {s}: {start} {sweep}");
        }
        assert_eq!(p.next_turn(arc_end + 0.1), None);
        // Mode II's second corner turns the same way as its first (a U-turn of two left corners).
        let q = mode("mode_II");
        let (first, a) = q.next_turn(0.0).unwrap();
        let (second, b) = q.next_turn(first + 15.0 * FRAC_PI_2 + 0.1).unwrap();
        assert!(second > first && a == b, "{first} {a} {second} {b}");
    }

    #[test]
    fn bad_paths_name_their_waypoint() {
        let spec = PathSpec {
            name: "bad".into(),
            waypoints: vec![
                Waypoint { x_m: 0.0, y_m: 0.0, turn_radius_m: 0.0 },
                Waypoint { x_m: 10.0, y_m: 0.0, turn_radius_m: 50.0 },
                Waypoint { x_m: 10.0, y_m: 10.0, turn_radius_m: 0.0 },
            ],
        };
        let message = MiningPath::new(&spec, "bad.toml").unwrap_err().to_string();
        assert!(
            message.contains("bad.toml") && message.contains("waypoints[1]") && message.contains("need 50.00 m"),
            "{message}"
        );
    }
}
