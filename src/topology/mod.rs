//! Zeroth persistent homology of point clouds, as Ripser computes it, and the
//! clusters (connected components) it picks for a push.
//!
//! The filtration value of an edge is the Euclidean distance between its two
//! points; `CC(X, r)` is single linkage with edges of length ≤ r.

mod components;
mod h0;
mod radii;

pub use components::{Components, crccc};
pub use h0::{Bar, h0_bars, h0_deaths, spanning_edges};
pub use radii::{candidate_radii, persistent_radii};
