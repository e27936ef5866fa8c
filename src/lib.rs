//! phpush: persistent-homology push planning for reaching through shelf clutter.
//!
//! The pipeline follows Vieira et al., ICRA 2022: the path region Π(X)
//! ([`geometry::region`], Algorithm 1), the H0 persistence of the obstacles
//! in it ([`topology`]), the circumscribed rectangle of the closest cluster
//! and the sweep that pushes it ([`geometry::push`], Algorithms 2 and 3).
//!
//! Planning a scene and judging the plan on the 3D reference physics:
//!
//! ```
//! use phpush::execute::{ExecuteParams, execute};
//! use phpush::planner::{PlanSettings, Status, planner_by_name};
//! use phpush::sim::{Rapier3dSim, RapierSim};
//!
//! let scene = phpush::scene::load_scene("scenes/fig1/fig1.json".as_ref())?;
//! let planner = planner_by_name("phia+")?;
//! let plan = planner.plan(&scene, &RapierSim::default(), &PlanSettings::default())?;
//! assert_eq!(plan.status, Status::Solved);
//! let run = execute(&scene, &plan.actions, &Rapier3dSim::default(), &ExecuteParams::default());
//! println!("{} pushes, success: {}", plan.actions.len(), run.success);
//! # Ok::<(), phpush::Error>(())
//! ```
//!
//! The topology alone, as ripser computes it (finite H0 deaths, ascending):
//!
//! ```
//! use glam::DVec2;
//! let deaths = phpush::topology::h0_deaths(&[
//!     DVec2::new(0.0, 0.0),
//!     DVec2::new(1.0, 0.0),
//!     DVec2::new(3.0, 0.0),
//! ]);
//! assert_eq!(deaths, vec![1.0, 2.0]);
//! ```
#![warn(missing_docs)]

pub mod analysis;
pub mod backend;
pub mod bench;
pub mod error;
pub mod execute;
pub mod export;
pub mod generate;
pub mod geometry;
pub mod hash;
pub mod input;
pub mod log;
pub mod output;
pub mod plan_file;
pub mod planner;
pub mod points;
pub mod record;
#[cfg(feature = "render")]
pub mod render;
pub mod report;
pub mod rules;
pub mod scene;
pub mod sim;
pub mod topology;
pub mod uncertainty;

pub use error::{Error, Result};
// The geometry's modules where they have always been found.
pub use geometry::{frame, push, reach, region, walls};
