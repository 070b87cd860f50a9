//! The runners behind the `deepsea` commands: scripted scenarios ([`scenario`]), a path driven to its
//! end ([`evaluate`]), a sweep's episodes ([`sweep`]), the speed benchmarks ([`bench`]) and the
//! closed-form validation rows ([`validation`], `deepsea validate`'s level 1).

pub mod bench;
pub mod evaluate;
pub mod scenario;
pub mod sweep;
pub mod validation;

/// Each pipe's element lengths as the builder lays them out (`PipeConfig::element_runs`), for a run's
/// resolved config, so no reader repeats the layout rule.
pub(crate) fn element_lengths_json(system: &crate::config::SystemConfig) -> serde_json::Value {
    serde_json::json!({
        "lift_pipe": system.lift_pipe.element_lengths_m(),
        "hose": system.hose.element_lengths_m(),
    })
}
