//! The mining system as it is operated, one private module per concept, their items re-exported here: a
//! mining path to follow (`path.rs`), the baseline controller (`controller.rs`), the operating limits
//! (`limits.rs`), one episode (`episode.rs`: a coupled system driven along a path until it is done) and
//! the batch that steps many episodes on one worker pool (`batch.rs`).

mod batch;
mod controller;
mod episode;
mod limits;
mod path;

pub use self::batch::*;
pub use self::controller::*;
pub use self::episode::*;
pub use self::limits::*;
pub use self::path::*;
