//! The physical parts, one private module per thing modelled, their items re-exported here so a call
//! site says `physics::Miner`, not where it is kept (rapier's `dynamics/mod.rs` pattern): the water
//! (`ocean.rs`: currents and waves), the seafloor (`terrain.rs`: ground and sediment mechanics), the
//! tracked miner (`miner/`), the ship (`ship.rs`) and the irregular seas it heaves in (`sea.rs`), the pipeline (`pipe/`: lift pipe, buffer, hose) and
//! their coupling (`coupling.rs`). Physics takes typed parameters ([`crate::config`]) and parses no
//! strings; it knows nothing of paths, controllers, rewards or files.

mod coupling;
mod miner;
mod ocean;
mod pipe;
mod sea;
mod ship;
mod terrain;

pub use self::coupling::*;
pub use self::miner::*;
pub use self::ocean::*;
pub use self::pipe::*;
pub use self::sea::*;
pub use self::ship::*;
pub use self::terrain::*;
