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
