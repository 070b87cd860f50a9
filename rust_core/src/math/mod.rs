//! Numerics that know nothing of the mining system: the block-tridiagonal solver of the pipeline's
//! implicit step, and angles.

mod angle;
mod block_tridiagonal;

pub use angle::{tilt_from_vertical_deg, unwrap_rad, wrap_angle_rad};
pub use block_tridiagonal::{BlockFactorization, BlockTridiagonal};
