//! The design crate's integration tests, one test binary (issue 37): every file of this
//! directory is a module of it (one link instead of one per file). A file's tests alone:
//! `cargo test --release -p waverider-design --test it lyapunov::`.

mod decomposition;
mod lyapunov;
