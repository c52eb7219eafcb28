//! The electric field in the solution: potential φ and current density i = σE at arbitrary
//! points, for a given electrode layout and voltage pattern (docs/physics.md §2.1, §4.2).
//!
//! Four solvers share one contract, [`FieldSolver`]:
//! - [`UniformField`]: a galvanostatic current density, or a voltage over a gap;
//! - [`Csm2d`]: the book's 2-D charge simulation method, line charges for long strips;
//! - [`Csm3d`]: 3-D charge simulation on rectangular patches shaped toward the plate edges
//!   (the edge-wrap basis), and point charges on cylinder electrodes;
//! - [`Macro3d`]: 3-D charge simulation of plates on macro basis functions.
//!
//! The charge simulations run on one generic core ([`csm::ChargeSystem`]) parametrised by a
//! [`csm::Kernel`]; insulating planes ([`ImagePlanes`]) are applied generically by mirroring
//! sources. The field is linear in the electrode voltages: a [`csm::ChargeSystem`] is factorised
//! once per layout and keeps one unit solution per electrode; [`csm::ChargeSystem::with_pattern`]
//! superposes them for any voltage pattern without refactorising.

mod assembly;
mod collocation;
pub mod csm;
pub mod csm2d;
pub mod csm3d;
pub mod currents;
pub mod design;
mod error;
pub mod images;
pub mod layout;
pub mod macro_basis;
mod preflight;
pub mod reference;
pub mod uniform;

pub use csm::{ChargeSystem, Kernel, PatternField};
pub use csm2d::{Csm2d, LineKernel};
pub use csm3d::{Csm3d, PatchKernel};
pub use currents::{electrode_current, electrode_currents};
pub use design::{DesignField, FieldCache, layout_from_design, pattern_from_step};
pub use error::FieldError;
pub use images::ImagePlanes;
pub use layout::{Discretisation, Electrode, Layout, Plate, PlateBasis, Potential};
pub use macro_basis::{Macro3d, MacroKernel};
pub use preflight::preflight;
pub use uniform::UniformField;

use nalgebra::{Point3, Vector3};

/// Converts σE (S/mm × V/mm = A/mm²) to the mA/mm² used everywhere in gelcad.
pub const MILLIAMPS_PER_AMP: f64 = 1000.0;

/// φ and i at one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Potential, V, relative to the solver's reference.
    pub phi: f64,
    /// Current density, mA/mm².
    pub current_density: Vector3<f64>,
}

/// A solved field: potential and current density anywhere in the solution.
///
/// The `try_` methods fail for points inside an electrode or non-finite coordinates. The
/// infallible ones never return NaN: inside a conductor they return the conductor's own
/// potential and zero current, which is the physical answer.
pub trait FieldSolver: Sync {
    /// φ and i at `p` (mm), or why not.
    fn try_sample(&self, p: &Point3<f64>) -> Result<Sample, FieldError>;

    /// The value used inside an electrode by the infallible methods.
    fn fallback(&self, p: &Point3<f64>) -> Sample;

    /// Potential at `p`, V, relative to the solver's reference (the book's φ0).
    fn try_potential(&self, p: &Point3<f64>) -> Result<f64, FieldError> {
        self.try_sample(p).map(|s| s.phi)
    }

    /// Current density at `p`, mA/mm².
    fn try_current_density(&self, p: &Point3<f64>) -> Result<Vector3<f64>, FieldError> {
        self.try_sample(p).map(|s| s.current_density)
    }

    /// Potential at `p`; inside an electrode, that electrode's potential.
    fn potential(&self, p: &Point3<f64>) -> f64 {
        self.try_sample(p).unwrap_or_else(|_| self.fallback(p)).phi
    }

    /// Current density at `p`; zero inside an electrode.
    fn current_density(&self, p: &Point3<f64>) -> Vector3<f64> {
        self.try_sample(p)
            .unwrap_or_else(|_| self.fallback(p))
            .current_density
    }

    /// Samples many points; fails on the first bad one.
    fn try_sample_many(&self, points: &[Point3<f64>]) -> Result<Vec<Sample>, FieldError> {
        points.iter().map(|p| self.try_sample(p)).collect()
    }
}

pub(crate) fn check_point(p: &Point3<f64>) -> Result<(), FieldError> {
    if p.coords.iter().all(|c| c.is_finite()) {
        Ok(())
    } else {
        Err(FieldError::NonFinitePoint {
            x: p.x,
            y: p.y,
            z: p.z,
        })
    }
}
