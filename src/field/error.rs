//! Errors of the field module: bad layouts, bad patterns, bad evaluation points.

use thiserror::Error;

/// Everything that can go wrong when building or evaluating a field.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum FieldError {
    #[error("electrode {label}: {reason}")]
    BadElectrode { label: String, reason: String },
    #[error("electrodes {a} and {b} overlap")]
    Overlap { a: String, b: String },
    #[error("layout has no electrodes")]
    EmptyLayout,
    #[error("conductivity must be positive and finite, got {} S/mm", crate::num::num(*.0))]
    BadConductivity(f64),
    #[error("bad discretisation: {0}")]
    BadDiscretisation(String),
    #[error("bad image planes: {0}")]
    BadImagePlanes(String),
    #[error("voltage pattern has {got} entries but the layout has {expected} electrodes")]
    PatternLength { expected: usize, got: usize },
    #[error("voltage of electrode {label} is not finite ({value})")]
    BadVoltage { label: String, value: f64 },
    #[error("point ({x}, {y}, {z}) mm is inside electrode {label}")]
    PointInsideElectrode {
        label: String,
        x: f64,
        y: f64,
        z: f64,
    },
    #[error("point ({x}, {y}, {z}) has a non-finite coordinate")]
    NonFinitePoint { x: f64, y: f64, z: f64 },
    #[error("singular system: {0}")]
    Singular(String),
    #[error("bad uniform field: {0}")]
    BadUniform(String),
    #[error("{0}")]
    Design(String),
}
