//! phpush's integration tests, one module per file, in one test binary so
//! that the crate and its dependencies are linked once rather than once per
//! file (that linking was most of the test build). Run one file's tests with
//! `cargo test --release --test integration jams::`.

mod common;

mod bad_inputs;
mod cli;
mod export;
mod fidelity;
mod fuzz;
mod gpu;
mod jams;
mod library;
mod model_noise;
mod noise;
mod options;
mod page;
mod phim;
mod physics;
mod physics3d;
mod picks;
mod planners;
mod push;
mod region;
mod reliability;
mod render;
mod robust;
mod robustness;
mod scene_errors;
mod spin;
mod suite;
mod topology;
mod verify;
