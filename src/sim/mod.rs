//! Scene assembly and stepping: picks the model a scene requires (SPEC 3.3), runs it, and
//! collects observables into a [`SimResult`].

use std::collections::BTreeMap;
use std::rc::Rc;

use serde::Serialize;

use crate::design::{Design, Electrodes, Fixture, LoadedDesign, ModelChoice, Placement};
use crate::field::DesignField;

pub mod calibrate;

/// The mechanical models gelcad has (names fixed: they appear in design files and results).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Model {
    /// The book's multi-link model: fixed-ended strips, shape only (SPEC 3.1).
    Kinematic,
    /// The 3-D mass-spring body in a rapier world: forces, gravity, contact (SPEC 3.2). The
    /// gel's elasticity is gelcad's own solver; rapier keeps the world — floor, obstacles and
    /// electrode plates as rigid bodies — and finds the contacts (`body::lattice::world`).
    Lattice,
}

impl Model {
    pub fn name(self) -> &'static str {
        match self {
            Model::Kinematic => "kinematic",
            Model::Lattice => "lattice",
        }
    }

    /// Time step used when the design gives none, s.
    pub fn default_dt(self) -> f64 {
        match self {
            Model::Kinematic => 1.0,
            Model::Lattice => crate::body::lattice::DEFAULT_DT,
        }
    }
}

/// Applies SPEC 3.3: a gel fixed at one end and touching nothing needs only its shape
/// (kinematic); a free gel, or one on the floor or near an obstacle, needs forces (lattice).
/// Returns the model and the reason, in words for the result file.
pub fn choose_model(design: &Design) -> (Model, String) {
    let clamped = matches!(design.gel.fixture, Fixture::Clamp(_));
    let on_floor = matches!(design.gel.placement, Placement::Floor(_));
    let obstacles = !design.environment.obstacles.is_empty();
    match design.simulate.model {
        ModelChoice::Kinematic => (
            Model::Kinematic,
            "simulate.model = \"kinematic\" set in the design".into(),
        ),
        ModelChoice::Lattice => (
            Model::Lattice,
            "simulate.model = \"lattice\" set in the design".into(),
        ),
        ModelChoice::Auto => {
            if clamped && !on_floor && !obstacles {
                (
                    Model::Kinematic,
                    "auto: the gel is clamped at one end and touches nothing, so only its shape \
                     is needed (SPEC 3.3) — the kinematic multi-link model"
                        .into(),
                )
            } else {
                let why = if !clamped {
                    "the gel is free"
                } else if on_floor {
                    "the gel lies on the floor"
                } else {
                    "the gel can touch an obstacle"
                };
                (
                    Model::Lattice,
                    format!(
                        "auto: {why}, so forces, gravity and contact matter (SPEC 3.3) — the 3-D \
                         mass-spring lattice"
                    ),
                )
            }
        }
    }
}

/// Why a simulation did not produce a result.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// The model the scene needs is not part of gelcad yet.
    #[error("the {0} is not implemented yet; {1}")]
    Missing(&'static str, String),
    /// The numbers went bad; the message says what to change.
    #[error("numerical trouble at t = {time:.3} s: {message}")]
    Numerical { time: f64, message: String },
    /// The scene cannot be run by the chosen model (message names the fix).
    #[error("{0}")]
    Unsupported(String),
    #[error("field: {0}")]
    Field(String),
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

/// A finished run, as written to `result.json` (schema: docs/result-format.md).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimResult {
    pub design: String,
    pub model: Model,
    pub model_reason: String,
    pub dt: f64,
    pub overrides: Vec<String>,
    pub times: Vec<f64>,
    pub series: BTreeMap<String, Vec<f64>>,
    #[serde(rename = "final")]
    pub final_values: BTreeMap<String, serde_json::Value>,
    pub snapshots: Vec<Snapshot>,
    pub warnings: Vec<String>,
    /// Wall-clock time of the simulation, s: the one field that differs between identical runs.
    pub wall_seconds: f64,
}

impl SimResult {
    /// An empty result for `loaded` run by `model`; steppers push into it.
    pub fn new(loaded: &LoadedDesign, model: Model, reason: String, dt: f64) -> SimResult {
        SimResult {
            design: loaded.design.name.clone(),
            model,
            model_reason: reason,
            dt,
            overrides: loaded.overrides.clone(),
            times: Vec::new(),
            series: BTreeMap::new(),
            final_values: BTreeMap::new(),
            snapshots: Vec::new(),
            warnings: Vec::new(),
            wall_seconds: 0.0,
        }
    }

    /// Appends one sample of every observable; all series stay as long as `times`.
    pub fn push(&mut self, time: f64, observables: &[(&str, f64)]) -> Result<(), SimError> {
        for (name, v) in observables {
            if !v.is_finite() {
                return Err(SimError::Numerical {
                    time,
                    message: format!(
                        "observable {name} became {v}; reduce simulate.dt or check the material values"
                    ),
                });
            }
        }
        self.times.push(time);
        for (name, v) in observables {
            self.series.entry(name.to_string()).or_default().push(*v);
        }
        Ok(())
    }

    /// Fills `final` with the last value of every series (scene outcomes are added by steppers).
    pub fn finish(&mut self) {
        for (name, s) in &self.series {
            if let Some(v) = s.last() {
                self.final_values
                    .insert(name.clone(), serde_json::Value::from(*v));
            }
        }
    }
}

/// Reports progress of long runs (a bar on a terminal, nothing otherwise).
pub trait Progress {
    fn start(&self, total_steps: u64, what: &str);
    fn advance(&self, steps: u64);
    fn finish(&self);
}

/// No progress display (tests, `--quiet`, non-terminals).
pub struct Silent;

impl Progress for Silent {
    fn start(&self, _: u64, _: &str) {}
    fn advance(&self, _: u64) {}
    fn finish(&self) {}
}

/// Runs the design with the model its scene requires.
pub fn simulate(loaded: &LoadedDesign, progress: &dyn Progress) -> Result<SimResult, SimError> {
    simulate_with_field(loaded, progress, None)
}

/// [`simulate`] reusing the design's field when the caller has solved it already (`gelcad run`
/// draws it first; a 16-strip array's set-up is ~0.4 s, not worth paying twice).
pub fn simulate_with_field(
    loaded: &LoadedDesign,
    progress: &dyn Progress,
    field: Option<Rc<DesignField>>,
) -> Result<SimResult, SimError> {
    let (model, reason) = choose_model(&loaded.design);
    let started = std::time::Instant::now();
    let mut result = match model {
        Model::Kinematic => {
            crate::body::kinematic::simulate_with_field(loaded, reason, progress, field)?
        }
        Model::Lattice => {
            crate::body::lattice::simulate_with_field(loaded, reason, progress, field)?
        }
    };
    result.wall_seconds = started.elapsed().as_secs_f64();
    Ok(result)
}

/// Whether the scene's field is an ideal uniform one (no solver needed).
pub fn is_uniform(design: &Design) -> bool {
    matches!(design.electrodes, Electrodes::Uniform(_))
}
