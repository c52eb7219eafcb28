//! Helpers the integration tests share (each test file includes this module with `mod
//! support;`, so some go unused in some files).
#![allow(dead_code)]

use gelcad::design::{LoadedDesign, ModelChoice};

/// `loaded` run by the 3-D lattice whatever its scene would choose (tests of the lattice on
/// clamped strips that the auto choice gives the kinematic model).
pub fn lattice(loaded: &LoadedDesign) -> LoadedDesign {
    let mut l = loaded.clone();
    l.design.simulate.model = ModelChoice::Lattice;
    l
}

/// The gelcad binary run with `args` in `cwd`.
pub fn gelcad(args: &[&str], cwd: &std::path::Path) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_gelcad"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("gelcad runs")
}

/// The path of `designs/NAME` in this checkout, as text.
pub fn design(name: &str) -> String {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("designs")
        .join(name)
        .display()
        .to_string()
}

/// A finished command's stderr.
pub fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}
