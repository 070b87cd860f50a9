//! The runners behind the `deepsea` commands: scripted scenarios ([`scenario`]), a path driven to its
//! end ([`evaluate`]), a sweep's episodes ([`sweep`]), the speed benchmarks ([`bench`]) and the
//! closed-form validation rows ([`validation`], `deepsea validate`'s level 1).

pub mod bench;
pub mod evaluate;
pub mod scenario;
pub mod sweep;
pub mod validation;
