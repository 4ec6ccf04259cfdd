//! The command-line front end's integration tests, one test binary (issue 37): every file of
//! this directory is a module of it, so that `cargo test --release` links one binary here
//! instead of one per file (each is a thin-LTO link of most of the workspace: one to several
//! minutes of CPU on 2 cores). A file's tests alone: `cargo test --release -p waverider
//! --test it golden::` (every crate's integration binary is called `it`: `-p` picks one). A
//! new test file goes here as a module, not in `tests/` beside this directory.
//!
//! The CLI's own modules are compiled in too, at the root where their `crate::cli` paths
//! point: `corpus` walks the clap tree they define.

#[allow(dead_code, unused_imports)]
#[path = "../../src/cli/mod.rs"]
mod cli;

mod commands;
mod corpus;
mod examples;
mod fuzz;
mod golden;
mod interrupt;
mod report;
mod repository;
