//! Mechanical models turning adsorption into shape: the kinematic multi-link chain
//! (fixed-ended strips, docs/physics.md §3.1) and the 3-D mass-spring lattice (§3.2).
//!
//! Both implement [`Model`], the interface of the one time loop in `sim`: the loop owns the
//! program, the field, snapshots, progress and the checks for non-finite values; a model only
//! advances its state over a step under the current density it is given, and reports what it
//! observes.

pub mod kinematic;
pub mod lattice;

use std::collections::BTreeMap;

use nalgebra::Vector3;
use serde::Serialize;

use crate::control::Drive;
use crate::field::{FieldError, FieldSolver};
use crate::geometry::GeometryError;
use crate::geometry::mesh::{MeshError, SurfaceFace};

/// The current density that drives a body over one step, held over the step (each held pattern
/// is quasi-static, docs/physics.md §2.2).
#[derive(Clone, Copy)]
pub enum Excitation<'a> {
    /// The same current density everywhere, mA/mm²: the ideal uniform field, or zero when the
    /// program is off.
    Uniform(Vector3<f64>),
    /// A solved electrode field. `changed` when it is not the field of the previous step, so
    /// that a model caching the field at its surface evaluates it everywhere again.
    Field {
        solver: &'a dyn FieldSolver,
        changed: bool,
    },
}

/// One shape of the body at one time: points along its centre line (kinematic) or surface.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Snapshot {
    pub time: f64,
    /// World positions, mm.
    pub points: Vec<[f64; 3]>,
    /// Per-point values (e.g. adsorption, curvature), named.
    pub values: BTreeMap<String, Vec<f64>>,
}

/// What a model says when its run ends: warnings for the result (set-up notes first), and the
/// totals it adds to `final` (solver effort, peaks).
#[derive(Debug, Clone, Default)]
pub struct Closing {
    pub warnings: Vec<String>,
    pub totals: Vec<(&'static str, serde_json::Value)>,
}

/// Why a model cannot be built for a scene or cannot take a step.
#[derive(Debug, thiserror::Error)]
pub enum BodyError {
    #[error("gel geometry: {0}")]
    Geometry(#[from] GeometryError),
    #[error("lattice: {0}")]
    Mesh(#[from] MeshError),
    /// The scene cannot be run by this model; the message names the fix.
    #[error("{0}")]
    Unsupported(String),
    /// The field could not be evaluated where the body is (it reached an electrode).
    #[error("the body reached an electrode: {0}")]
    ReachedElectrode(#[source] FieldError),
    /// The numbers went bad; the message says what to change.
    #[error("{0}")]
    Numerical(String),
}

/// A mechanical model stepped by `sim`'s time loop.
pub trait Model {
    /// The model's name, as in results and messages.
    fn name(&self) -> &'static str;

    /// Advances the body by `h` seconds, to time `t`, under `excitation`.
    fn step(&mut self, t: f64, h: f64, excitation: &Excitation<'_>) -> Result<(), BodyError>;

    /// Every observable now, in recording order; `drive` is the program's drive in force.
    fn observables(&self, drive: &Drive) -> Vec<(&'static str, f64)>;

    /// The body's shape now.
    fn snapshot(&self, time: f64) -> Snapshot;

    /// The surface quads over the snapshots' points, for a body that has a surface (the
    /// lattice; the kinematic chain is a centre line).
    fn surface(&self) -> Option<&[SurfaceFace]> {
        None
    }

    /// What to change when `observable` became the non-finite `value`.
    fn advice(&self, observable: &str, value: f64) -> String {
        format!(
            "observable {observable} became {value}; reduce simulate.dt or check the material values"
        )
    }

    /// Whether a run that ends off the snapshot grid takes one more snapshot at its end. The
    /// lattice's results have never held that closing shape; giving it one changes six shipped
    /// results (the runs that end on an `until` event), so it waits for the report's redesign.
    fn closing_snapshot(&self) -> bool {
        true
    }

    /// A copy of the model in its present state, for a controller's predictions; `None` for a
    /// model that cannot be copied (the lattice's rapier world and factorisations).
    fn fork(&self) -> Option<Box<dyn Model>> {
        None
    }

    /// Ends the run: warnings and totals for the result.
    fn finish(&mut self) -> Closing;
}
