//! Every conversion from text to typed values, once: TOML reading and dotted overrides, the system and
//! env configs, the lookup of named systems and paths (with the defaults packaged in the build), scenario
//! and sweep files, and the output columns.

pub mod columns;
pub mod env;
pub mod lookup;
pub mod packaged;
pub mod path_file;
pub mod scenario;
pub mod sweep;
pub mod system;
pub mod toml;

pub use self::lookup::{find_config_dir, resolve_system_path, system_file, working_dir};
pub use self::system::load_system;
pub use self::toml::{flatten_dotted, overrides_from_table, Override};
