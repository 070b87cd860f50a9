//! Numerics that know nothing of the mining system: the block-tridiagonal solver of the pipeline's
//! implicit step, angles, and rotations to and from rotation vectors.

mod angle;
mod block_tridiagonal;
mod rotation;

pub use angle::{tilt_from_vertical_deg, unwrap_rad, wrap_angle_rad};
pub use block_tridiagonal::{BlockFactorization, BlockTridiagonal};
pub use rotation::{quaternion_from_rotation_vector, rotation_vector, turned_by};
