//! Every conversion from text to typed values, once: TOML reading and dotted overrides, the system and
//! env configs, the lookup of named systems and paths, scenario files, and the output columns.

pub mod env;
pub mod scenario;
