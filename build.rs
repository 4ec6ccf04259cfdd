//! Nothing to build: the package has a build script only so that its build-dependency
//! (`syn`, see Cargo.toml) unifies the proc macros' features with the Python package's.

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
}
