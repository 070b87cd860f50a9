//! The physical parts, each a module named after what it models (MODEL.md §1–§4): the water
//! ([`ocean`]: currents and waves), the seafloor ([`terrain`]: ground and sediment mechanics), the
//! tracked [`miner`], the [`ship`], the [`pipe`]line (lift pipe, buffer, hose) and their [`coupling`].
//! Physics takes typed parameters ([`crate::config`]) and parses no strings; it knows nothing of paths,
//! controllers, rewards or files.

pub mod coupling;
pub mod miner;
pub mod ocean;
pub mod pipe;
pub mod ship;
pub mod terrain;
