//! phpush: persistent-homology push planning for reaching through shelf clutter.
//!
//! The pipeline follows Vieira et al., ICRA 2022: the path region Π(X)
//! ([`region`], Algorithm 1), the H0 persistence of the obstacles in it
//! ([`topology`]), the circumscribed rectangle of the closest cluster and the
//! sweep that pushes it ([`push`], Algorithms 2 and 3).
#![warn(missing_docs)]

pub mod analysis;
pub mod backend;
pub mod error;
pub mod execute;
pub mod export;
pub mod frame;
pub mod generate;
pub mod hash;
pub mod log;
pub mod plan_file;
pub mod planner;
pub mod points;
pub mod push;
pub mod reach;
pub mod region;
pub mod render;
pub mod scene;
pub mod sim;
pub mod topology;
pub mod uncertainty;
pub mod walls;

pub use error::{Error, Result};
