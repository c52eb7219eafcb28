//! The kinematic multi-link model (SPEC 3.1) — placeholder until issue [kinematic] lands.

use crate::design::LoadedDesign;
use crate::sim::{Progress, SimError, SimResult};

/// Runs a clamped strip with the multi-link model.
pub fn simulate(
    _loaded: &LoadedDesign,
    reason: String,
    _progress: &dyn Progress,
) -> Result<SimResult, SimError> {
    Err(SimError::Missing("kinematic multi-link model", reason))
}
