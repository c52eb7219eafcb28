//! Joint calibration: several positive design numbers fitted together to observations of
//! several scenes (`gelcad calibrate` with more than one `--param` or `--observe`).
//!
//! One gel is observed in different experiments — a voltage-driven swing, a galvanostatic bend —
//! and each observation pins a different combination of its numbers: the swing's speed goes
//! with σ·a (docs/physics.md §2.5), the galvanostatic bend with a alone (§2.1). Fitting them
//! together separates what one observation cannot. The fit is least squares on the relative
//! residuals (model − observed)/|observed| (or over a stated tolerance), by Levenberg–Marquardt
//! on ln p (`fit::least_squares`): parameters stay positive and steps are relative. Every
//! evaluation is a set of whole simulations, one per scene, so the Jacobian's columns and the
//! scenes run in parallel (rayon) and are collected in a fixed order: same inputs, same bytes.
//!
//! An observation is a label, its scene (a loader of the design with extra overrides), a
//! measurement of a finished run, the observed value and a tolerance, so anything that can be
//! read off a `SimResult` can be a target; `NAME@T=V` (a series at a time) is one such
//! measurement. A parameter may carry tied paths that move in proportion to it: the book's
//! cantilevers measure E/ρ (docs/physics.md §3.4), so E and ρ move together along that line.

use std::collections::BTreeMap;
use std::sync::Arc;

use rayon::prelude::*;
use serde::Serialize;

use super::calibrate::{CalibrationError, Target, current_value};
use super::least_squares::{self, Failure, Options, Outcome, Point};
use crate::design::{DesignError, LoadedDesign, Override};
use crate::field::FieldCache;
use crate::num::num;
use crate::sim::{self, Silent, SimError, SimResult};

mod result;
mod syntax;

pub use result::{
    Basis, Fitted, JointCalibration, Measured, Residual, Run, Step, Stopped, TiedValue, Uncertainty,
};
pub use syntax::ObservationSpec;

/// Loads a scene's design with extra overrides (the parameters' values, a shorter duration).
pub type Loader = dyn Fn(&[Override]) -> Result<LoadedDesign, DesignError> + Send + Sync;
/// Reads an observed quantity off a finished run.
pub type Measure = dyn Fn(&SimResult) -> Result<f64, String> + Send + Sync;

/// A design the observations are made on. Observations sharing one `Arc<Scene>` share its runs.
pub struct Scene {
    /// How messages and `calibration.json` name it (the design path).
    pub label: String,
    pub load: Box<Loader>,
}

/// The standard deviation an observation is weighted by.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Tolerance {
    /// In the observable's unit.
    Absolute(f64),
    /// A fraction of the observed value.
    Relative(f64),
}

/// One observed number of one scene.
pub struct Observation {
    /// How messages and results name it (`designs/tip-swing.toml:tip_y@20=6.1`).
    pub label: String,
    pub scene: Arc<Scene>,
    pub measure: Box<Measure>,
    pub observed: f64,
    /// None: the residual is relative, (model − observed)/|observed|.
    pub tolerance: Option<Tolerance>,
    /// The latest simulated time the measurement reads, s: a scene whose observations all give
    /// one is run only that far. None: the design's whole program.
    pub until: Option<f64>,
}

impl Observation {
    /// The series `target.observable` at `target.time` (linear between samples).
    pub fn series_at(
        label: String,
        scene: Arc<Scene>,
        target: Target,
        tolerance: Option<Tolerance>,
    ) -> Observation {
        Observation {
            label,
            scene,
            observed: target.value,
            tolerance,
            until: Some(target.time),
            measure: Box::new(move |r| target.measure(r)),
        }
    }

    /// The residual's scale: the tolerance, or |observed|.
    fn scale(&self) -> Result<f64, String> {
        let o = self.observed.abs();
        let s = match self.tolerance {
            Some(Tolerance::Absolute(t)) => t,
            Some(Tolerance::Relative(f)) => f * o,
            None => o,
        };
        if s.is_finite() && s > 0.0 {
            Ok(s)
        } else if o == 0.0 {
            Err(format!(
                "{}: an observed 0 has no relative residual; give a tolerance in the \
                 observable's unit, e.g. `{}±0.1`",
                self.label, self.label
            ))
        } else {
            Err(format!("{}: the tolerance must be > 0", self.label))
        }
    }
}

/// A fitted number, with the paths that move in proportion to it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Parameter {
    /// A `--set` path to a positive number.
    pub path: String,
    /// Paths held in proportion to `path` (their ratio to it stays at the start's).
    pub tied: Vec<String>,
}

/// Why one scene's run at one point gave no values.
enum RunFailure {
    /// A value that does not make an override (not reached: the paths were read at the start).
    Override(String),
    Design(DesignError),
    Sim(SimError),
    Measure {
        observation: usize,
        message: String,
    },
}

impl RunFailure {
    fn message(&self, observations: &[Observation]) -> String {
        match self {
            RunFailure::Override(m) => m.clone(),
            RunFailure::Design(e) => e.to_string(),
            RunFailure::Sim(e) => e.to_string(),
            RunFailure::Measure {
                observation,
                message,
            } => format!("{}: {message}", observations[*observation].label),
        }
    }
}

/// A point's failure: the scene, and why.
struct PointFailure {
    scene: usize,
    why: RunFailure,
}

/// Fits `parameters` to `observations`. `on_step` hears the start (iteration 0, once its
/// Jacobian is run) and each step of the iteration, for a progress line. Input errors (a path
/// the designs do not have, a non-positive value, an observation that cannot be measured at
/// the start) are `Input` or `Design`; a failed run at the start is `Start`; a Jacobian that
/// cannot be taken is `Run`.
pub fn calibrate_joint(
    parameters: &[Parameter],
    observations: &[Observation],
    options: &Options,
    on_step: &mut dyn FnMut(&Step),
) -> Result<JointCalibration, CalibrationError> {
    let setup = Setup::new(parameters, observations)?;
    let mut runs: Vec<Run> = Vec::new();
    let run_count = std::cell::Cell::new(0);
    let mut evaluated: Vec<(Vec<f64>, Vec<f64>)> = Vec::new();
    let mut steps: Vec<Step> = Vec::new();
    let mut evaluate = |points: &[Point]| {
        let out = setup.evaluate(points, &mut runs, &mut evaluated);
        run_count.set(runs.len());
        out
    };
    let x0 = vec![0.0; parameters.len()];
    let solution = least_squares::minimise(&x0, options, &mut evaluate, &mut |it| {
        let step = Step {
            iteration: it.iteration,
            damping: it.damping,
            outcome: it.outcome,
            sum_of_squares: it.sum_of_squares,
            trial_sum_of_squares: it.trial_sum_of_squares,
            values: (0..parameters.len())
                .map(|k| setup.starts[k].0 * it.x[k].exp())
                .collect(),
            relative_step: it.step.clone(),
            runs: run_count.get(),
        };
        on_step(&step);
        if it.outcome != Outcome::Start {
            steps.push(step);
        }
    })
    .map_err(|f| setup.failure(f, options))?;
    let model = evaluated
        .iter()
        .rev()
        .find(|(x, _)| *x == solution.x)
        .map(|(_, m)| m.clone())
        .unwrap_or_else(|| {
            // Not reached (the solution is always an evaluated point); the residuals give it.
            (observations.iter().zip(&setup.scales))
                .zip(&solution.residuals)
                .map(|((o, s), r)| o.observed + s * r)
                .collect()
        });
    Ok(setup.report(&solution, &model, options, steps, runs))
}

/// What a fit holds fixed: the scenes and the observations of each, the parameters' start
/// values, how far each scene runs, each residual's scale.
struct Setup<'a> {
    parameters: &'a [Parameter],
    observations: &'a [Observation],
    /// In order of first appearance; observations sharing one share its runs.
    scenes: Vec<Arc<Scene>>,
    /// Each observation's scene, and each scene's observations.
    scene_of: Vec<usize>,
    members: Vec<Vec<usize>>,
    /// Each parameter's start value and its tied paths', from the first observation's design.
    starts: Vec<Start>,
    /// A scene runs to its latest observed time when every observation of it gives one.
    durations: Vec<Option<f64>>,
    scales: Vec<f64>,
    notes: Vec<String>,
    /// The scenes' fields, shared by every trial (a parameter that moves the electrodes or σ
    /// gets a field of its own).
    fields: FieldCache,
}

impl<'a> Setup<'a> {
    fn new(
        parameters: &'a [Parameter],
        observations: &'a [Observation],
    ) -> Result<Setup<'a>, CalibrationError> {
        if parameters.is_empty() || observations.is_empty() {
            return Err(CalibrationError::Input(
                "a calibration needs at least one parameter and one observation".into(),
            ));
        }
        let scales: Vec<f64> = observations
            .iter()
            .map(Observation::scale)
            .collect::<Result<_, _>>()
            .map_err(CalibrationError::Input)?;
        let mut scenes: Vec<Arc<Scene>> = Vec::new();
        let scene_of: Vec<usize> = observations
            .iter()
            .map(|o| {
                scenes
                    .iter()
                    .position(|s| Arc::ptr_eq(s, &o.scene))
                    .unwrap_or_else(|| {
                        scenes.push(o.scene.clone());
                        scenes.len() - 1
                    })
            })
            .collect();
        let members: Vec<Vec<usize>> = (0..scenes.len())
            .map(|s| {
                (0..observations.len())
                    .filter(|&i| scene_of[i] == s)
                    .collect()
            })
            .collect();
        let durations = members
            .iter()
            .map(|m| {
                m.iter()
                    .map(|&i| observations[i].until)
                    .try_fold(0.0f64, |acc, t| t.map(|t| acc.max(t)))
            })
            .collect();
        let (starts, notes) = start_values(parameters, &scenes)?;
        Ok(Setup {
            parameters,
            observations,
            scenes,
            scene_of,
            members,
            starts,
            durations,
            scales,
            notes,
            fields: FieldCache::new(),
        })
    }

    /// Every value a point sets, tied paths included; x = ln(p / p_start).
    fn values_at(&self, x: &[f64]) -> BTreeMap<String, f64> {
        let mut v = BTreeMap::new();
        for (k, p) in self.parameters.iter().enumerate() {
            let factor = x[k].exp();
            v.insert(p.path.clone(), self.starts[k].0 * factor);
            for (path, t0) in p.tied.iter().zip(&self.starts[k].1) {
                v.insert(path.clone(), t0 * factor);
            }
        }
        v
    }

    /// Scene `s` run with `values`: its observations' measurements.
    fn run_scene(&self, s: usize, values: &BTreeMap<String, f64>) -> Result<Vec<f64>, RunFailure> {
        let settings = values
            .iter()
            .map(|(path, v)| format!("{path}={v:e}"))
            .chain(self.durations[s].map(|t| format!("simulate.duration={t:e}")));
        let set = settings
            .map(|text| Override::parse(&text).map_err(RunFailure::Override))
            .collect::<Result<Vec<_>, _>>()?;
        let loaded = (self.scenes[s].load)(&set).map_err(RunFailure::Design)?;
        let r = sim::simulate_shared(&loaded, &self.fields, &Silent).map_err(RunFailure::Sim)?;
        self.members[s]
            .iter()
            .map(|&i| match (self.observations[i].measure)(&r) {
                Ok(v) if v.is_finite() => Ok(v),
                Ok(v) => Err(RunFailure::Measure {
                    observation: i,
                    message: format!("measured {v}"),
                }),
                Err(message) => Err(RunFailure::Measure {
                    observation: i,
                    message,
                }),
            })
            .collect()
    }

    /// A batch of points: every (point, scene) run in parallel, recorded in `runs` in a fixed
    /// order (points, then scenes); each point's residuals, or its first failure. `evaluated`
    /// keeps each successful point's measured values.
    fn evaluate(
        &self,
        points: &[Point],
        runs: &mut Vec<Run>,
        evaluated: &mut Vec<(Vec<f64>, Vec<f64>)>,
    ) -> Vec<Result<Vec<f64>, PointFailure>> {
        let jobs: Vec<(usize, usize)> = (0..points.len())
            .flat_map(|p| (0..self.scenes.len()).map(move |s| (p, s)))
            .collect();
        let values: Vec<BTreeMap<String, f64>> =
            points.iter().map(|p| self.values_at(&p.x)).collect();
        // An indexed parallel map: the results come back in job order whatever the threads.
        let outcomes: Vec<Result<Vec<f64>, RunFailure>> = jobs
            .par_iter()
            .map(|&(p, s)| self.run_scene(s, &values[p]))
            .collect();
        let mut per_point: Vec<Result<Vec<f64>, PointFailure>> = (0..points.len())
            .map(|_| Ok(vec![0.0; self.observations.len()]))
            .collect();
        for (&(p, s), outcome) in jobs.iter().zip(outcomes) {
            let mut run = Run {
                iteration: points[p].iteration,
                purpose: points[p].purpose,
                scene: self.scenes[s].label.clone(),
                parameters: values[p].clone(),
                measured: Vec::new(),
                error: None,
            };
            match outcome {
                Ok(measured) => {
                    for (&i, v) in self.members[s].iter().zip(&measured) {
                        run.measured.push(Measured {
                            observation: self.observations[i].label.clone(),
                            value: *v,
                        });
                        if let Ok(model) = &mut per_point[p] {
                            model[i] = *v;
                        }
                    }
                }
                Err(why) => {
                    run.error = Some(why.message(self.observations));
                    if per_point[p].is_ok() {
                        per_point[p] = Err(PointFailure { scene: s, why });
                    }
                }
            }
            runs.push(run);
        }
        per_point
            .into_iter()
            .zip(points)
            .map(|(model, point)| {
                let model = model?;
                let r = (model.iter().zip(self.observations))
                    .zip(&self.scales)
                    .map(|((m, o), s)| (m - o.observed) / s)
                    .collect();
                evaluated.push((point.x.clone(), model));
                Ok(r)
            })
            .collect()
    }

    /// An evaluation the iteration could not do without, as the calibration's error.
    fn failure(&self, f: Failure<PointFailure>, options: &Options) -> CalibrationError {
        match f {
            Failure::Start(PointFailure { scene, why }) => match why {
                RunFailure::Override(m) => CalibrationError::Input(m),
                RunFailure::Design(e) => CalibrationError::Design(e),
                RunFailure::Measure {
                    observation,
                    message,
                } => CalibrationError::Input(format!(
                    "{}: {message}",
                    self.observations[observation].label
                )),
                RunFailure::Sim(source) => CalibrationError::Start {
                    scene: self.scenes[scene].label.clone(),
                    observations: self.members[scene]
                        .iter()
                        .map(|&i| self.observations[i].label.as_str())
                        .collect::<Vec<_>>()
                        .join(", "),
                    source,
                },
            },
            Failure::Jacobian {
                parameter,
                iteration,
                error: PointFailure { scene, why },
            } => CalibrationError::Run(format!(
                "the Jacobian at step {iteration}: {} moved by ±{} (relative) fails both ways; \
                 in {}: {}",
                self.parameters[parameter].path,
                num(options.difference_step),
                self.scenes[scene].label,
                why.message(self.observations)
            )),
        }
    }
}

/// A parameter's start value and its tied paths'.
type Start = (f64, Vec<f64>);

/// Each parameter's start value and its tied paths', read from the first scene's design; every
/// scene must have every path. A scene whose value differs is noted (the fit sets one value in
/// all).
fn start_values(
    parameters: &[Parameter],
    scenes: &[Arc<Scene>],
) -> Result<(Vec<Start>, Vec<String>), CalibrationError> {
    let mut notes = Vec::new();
    let mut starts: Vec<Start> = Vec::new();
    for (s, scene) in scenes.iter().enumerate() {
        let base = (scene.load)(&[])?;
        for (k, p) in parameters.iter().enumerate() {
            let paths = || std::iter::once(&p.path).chain(&p.tied);
            let values: Vec<f64> = paths()
                .map(|path| {
                    current_value(&base, path).map_err(|e| match e {
                        CalibrationError::Input(m) => {
                            CalibrationError::Input(format!("{}: {m}", scene.label))
                        }
                        e => e,
                    })
                })
                .collect::<Result<_, _>>()?;
            if s == 0 {
                starts.push((values[0], values[1..].to_vec()));
                continue;
            }
            let (v0, t0) = &starts[k];
            for ((path, here), there) in paths().zip(&values).zip(std::iter::once(v0).chain(t0)) {
                if here != there {
                    notes.push(format!(
                        "{path} is {} in {} but {} in {}: the fit sets the one value in every \
                         scene, starting from {}",
                        num(*here),
                        scene.label,
                        num(*there),
                        scenes[0].label,
                        num(*there)
                    ));
                }
            }
        }
    }
    Ok((starts, notes))
}
