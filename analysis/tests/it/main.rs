//! The analysis crate's integration tests, one test binary (issue 37): every file of this
//! directory is a module of it, so that `cargo test --release` links one binary here instead
//! of one per file (each link is a thin-LTO link of the crate and its dependencies). A file's
//! tests alone: `cargo test --release -p waverider-analysis --test it certify::`. A new test
//! file goes here as a module.

mod certify;
mod closed_loop;
mod closed_loop_modes;
mod integral_law;
mod integral_region;
mod linearize;
mod lyapunov_flight;
mod schedule;
mod sensitivity;
mod tune;
mod verify_flight;
mod verify_region;
