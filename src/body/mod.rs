//! Mechanical models turning adsorption into shape: the kinematic multi-link chain
//! (fixed-ended strips, SPEC 3.1) and the 3-D mass-spring lattice (SPEC 3.2).

pub mod kinematic;
pub mod lattice;
