//! Identification and calibration: the adsorption law's parameters from an observed tip motion
//! ([`identify`], docs/physics.md §2.4), and any design number from one observation of a simulated scene
//! ([`calibrate`]). Both run the simulations of `sim` and compare them with what was observed.

pub mod calibrate;
pub mod identify;
pub mod joint;
pub mod least_squares;
