//! The mining system as it is operated: a [`path`] to follow, the baseline [`controller`], the
//! operating [`limits`], one [`episode`] (a coupled system driven along a path until it is done) and the
//! [`batch`] that steps many episodes on one worker pool.

pub mod batch;
pub mod controller;
pub mod episode;
pub mod limits;
pub mod path;
