//! The interval crate's integration tests, one test binary (issue 37): every file of this
//! directory is a module of it (one link instead of one per file). A file's tests alone:
//! `cargo test --release -p waverider-interval --test it reference::`.

mod dual;
mod hessian;
mod proptests;
mod reference;
