//! The range check the env config's sections share, so that each section validates itself without
//! depending on the config that holds it.

use crate::error::Problem;

/// A `[min, max]` range inside `[lo, hi]`.
pub(super) fn check_range(problems: &mut Vec<Problem>, key: &str, r: [f64; 2], lo: f64, hi: f64) {
    if !(r[0] >= lo && r[1] >= r[0] && r[1] <= hi) {
        problems.push(Problem {
            key: key.into(),
            value: format!("{r:?}"),
            allowed: format!("must be [min, max] with {lo} <= min <= max <= {hi}"),
        });
    }
}
