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
use std::fmt::Write as _;
use std::sync::Arc;

use rayon::prelude::*;
use serde::Serialize;

use super::calibrate::{CalibrationError, Target, current_value, design_tables, split_observation};
use super::least_squares::{self, Determination, Failure, Options, Outcome, Point, Purpose, Stop};
use crate::design::{DesignError, LoadedDesign, Override};
use crate::num::num;
use crate::sim::{self, Silent, SimError, SimResult};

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

/// `--observe` as written: `[DESIGN:]NAME@T=V[±TOL[%]]`.
#[derive(Debug, Clone, PartialEq)]
pub struct ObservationSpec {
    /// The design path before the `:`, if any.
    pub design: Option<String>,
    pub target: Target,
    pub tolerance: Option<Tolerance>,
}

const EXAMPLE: &str = "designs/tip-swing.toml:tip_y@20=6.1 (or tip_y@20=6.1±0.2, ±3%)";

impl ObservationSpec {
    /// Parses `[DESIGN:]NAME@T=V[±TOL[%]]` (`+-` for `±`).
    pub fn parse(s: &str) -> Result<ObservationSpec, String> {
        let (head, tail) = s
            .rsplit_once('@')
            .ok_or_else(|| format!("{s}: missing `@`; expected e.g. {EXAMPLE}"))?;
        let (design, name) = match head.rsplit_once(':') {
            Some((d, n)) if d.trim().is_empty() => {
                return Err(format!(
                    "{s}: no design before `:`{n}; expected e.g. {EXAMPLE}"
                ));
            }
            Some((d, n)) => (Some(d.trim().to_string()), n),
            None => (None, head),
        };
        let (point, tolerance) = match tail.split_once('±').or_else(|| tail.split_once("+-")) {
            Some((p, t)) => (p, Some(parse_tolerance(s, t)?)),
            None => (tail, None),
        };
        let short = format!("{name}@{point}");
        let (name, time, value) = split_observation(&short, EXAMPLE).map_err(|e| {
            let why = e.strip_prefix(&format!("{short}: ")).unwrap_or(&e);
            format!("{s}: {why}")
        })?;
        if name.is_empty() {
            return Err(format!(
                "{s}: no observable before `@`; expected e.g. {EXAMPLE}"
            ));
        }
        Ok(ObservationSpec {
            design,
            target: Target {
                observable: name.to_string(),
                time,
                value,
            },
            tolerance,
        })
    }
}

fn parse_tolerance(s: &str, t: &str) -> Result<Tolerance, String> {
    let t = t.trim();
    let (number, relative) = match t.strip_suffix('%') {
        Some(n) => (n.trim(), true),
        None => (t, false),
    };
    match number.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(if relative {
            Tolerance::Relative(v / 100.0)
        } else {
            Tolerance::Absolute(v)
        }),
        _ => Err(format!(
            "{s}: the tolerance `{t}` must be a number > 0 (the observable's unit, or % of the \
             value); expected e.g. {EXAMPLE}"
        )),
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

impl Parameter {
    /// The parameters of `--param P` (repeatable) and `--tie A/B`: A/B stays at the start's
    /// ratio, and whichever of A and B is a `--param` carries the other.
    pub fn from_args(params: &[String], ties: &[String]) -> Result<Vec<Parameter>, String> {
        let mut out: Vec<Parameter> = Vec::new();
        for p in params {
            let path = p.trim();
            check_path(path).map_err(|e| format!("--param {p}: {e}"))?;
            if out.iter().any(|q| q.path == path) {
                return Err(format!("--param {path} is given twice"));
            }
            out.push(Parameter {
                path: path.to_string(),
                tied: Vec::new(),
            });
        }
        for t in ties {
            let bad = |m: &str| {
                format!(
                    "--tie {t}: {m}; expected e.g. --param material.youngs_modulus --tie \
                     material.youngs_modulus/material.density (E/ρ held)"
                )
            };
            let (a, b) = t.split_once('/').ok_or_else(|| bad("missing `/`"))?;
            let (a, b) = (a.trim(), b.trim());
            if a.is_empty() || b.is_empty() || a == b {
                return Err(bad("two different paths are needed"));
            }
            for path in [a, b] {
                check_path(path).map_err(|e| format!("--tie {t}: {e}"))?;
            }
            let lead = |x: &str| out.iter().position(|q| q.path == x);
            let (leader, follower) = match (lead(a), lead(b)) {
                (Some(k), None) => (k, b),
                (None, Some(k)) => (k, a),
                (Some(_), Some(_)) => {
                    return Err(bad(
                        "both are --param: a tie makes one follow the other, so give only one \
                         as --param",
                    ));
                }
                (None, None) => {
                    return Err(bad(
                        "neither is a --param: give the one to fit as --param, the other \
                         follows it",
                    ));
                }
            };
            if out.iter().any(|q| q.tied.iter().any(|x| x == follower)) {
                return Err(bad(&format!("{follower} is tied twice")));
            }
            out[leader].tied.push(follower.to_string());
        }
        Ok(out)
    }
}

/// A `--set` path's syntax, with `Override::parse`'s reason.
fn check_path(path: &str) -> Result<(), String> {
    let probe = format!("{path}=1");
    Override::parse(&probe).map(|_| ()).map_err(|e| {
        e.strip_prefix(&format!("--set {probe}: "))
            .unwrap_or(&e)
            .to_string()
    })
}

/// A fitted parameter in the result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fitted {
    pub path: String,
    /// The value in the first observation's design.
    pub start: f64,
    pub value: f64,
    /// Standard error (see `Uncertainty::basis`); None when not determined.
    pub uncertainty: Option<f64>,
    /// The same as a fraction of the value (the standard error of ln p).
    pub relative_uncertainty: Option<f64>,
    pub determined: bool,
    pub tied: Vec<TiedValue>,
}

/// A path moved in proportion to a parameter.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TiedValue {
    pub path: String,
    pub start: f64,
    pub value: f64,
}

/// One observation at the solution.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Residual {
    pub observation: String,
    pub scene: String,
    pub observed: f64,
    pub tolerance: Option<Tolerance>,
    pub model: f64,
    /// (model − observed)/|observed|; None for an observed 0.
    pub relative: Option<f64>,
    /// (model − observed)/scale: what the fit squares and sums.
    pub weighted: f64,
}

/// How the uncertainties were estimated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Basis {
    /// More observations than parameters: s² = Σr²/(n − p), covariance ≈ s²(JᵀJ)⁻¹.
    Residuals,
    /// No more observations than parameters, every one with a tolerance: (JᵀJ)⁻¹, the
    /// tolerances taken as standard deviations.
    Tolerances,
    /// No more observations than parameters, not every one with a tolerance: the scatter is
    /// not estimable; the figures are each parameter's change for errors of 1 % of every
    /// observed value (of its tolerance where one is given).
    PerPercent,
}

/// The parameters' uncertainty from the Jacobian at the solution.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Uncertainty {
    pub basis: Basis,
    /// In words.
    pub explanation: String,
    /// n − p (0 when there are no more observations than parameters).
    pub degrees_of_freedom: usize,
    /// s² = Σr²/(n − p), the residual variance (basis `residuals` only).
    pub s2: Option<f64>,
    /// Correlation of the parameters (order of `parameters`); None for those not determined.
    pub correlation: Vec<Vec<Option<f64>>>,
    /// What the observations do not determine, in words (empty: every parameter is).
    pub not_determined: Vec<String>,
    /// The undetermined directions of ln p, as `fit::least_squares` found them.
    pub degeneracies: Vec<least_squares::Degeneracy>,
}

/// One simulation of the calibration.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Run {
    /// Of the iteration (0: the start and its Jacobian).
    pub iteration: usize,
    pub purpose: Purpose,
    pub scene: String,
    /// Every value set, tied paths included.
    pub parameters: BTreeMap<String, f64>,
    /// The scene's observations measured in this run, in the order given.
    pub measured: Vec<Measured>,
    /// Why the run or a measurement failed.
    pub error: Option<String>,
}

/// One observation's value in a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Measured {
    pub observation: String,
    pub value: f64,
}

/// One step of the fit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Step {
    pub iteration: usize,
    pub damping: f64,
    pub outcome: Outcome,
    /// Σ of the squared weighted residuals after the step, and at its trial point.
    pub sum_of_squares: f64,
    pub trial_sum_of_squares: Option<f64>,
    /// The parameters' values after the step (order of `parameters`).
    pub values: Vec<f64>,
    /// The proposed relative change of each parameter (Δ ln p).
    pub relative_step: Vec<f64>,
    /// Simulations run so far.
    pub runs: usize,
}

/// How and why the iteration stopped.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Stopped {
    pub reason: Stop,
    pub converged: bool,
    pub message: String,
    pub iterations: usize,
    /// The stop criteria and the difference step (on ln p).
    pub options: Options,
}

/// A joint calibration, serialisable as `calibration.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JointCalibration {
    pub method: String,
    /// The command line, for the provenance (set by the caller).
    pub command: Option<String>,
    pub parameters: Vec<Fitted>,
    pub observations: Vec<Residual>,
    /// Σ of the squared weighted residuals at the solution, and at the start.
    pub sum_of_squares: f64,
    pub start_sum_of_squares: f64,
    pub uncertainty: Uncertainty,
    pub stop: Stopped,
    pub steps: Vec<Step>,
    pub runs_total: usize,
    pub failed_runs: usize,
    /// Every simulation in order: per evaluation, its points, each point's scenes.
    pub runs: Vec<Run>,
    pub notes: Vec<String>,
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
/// Jacobian is run) and each step of the iteration, for a progress line. Input errors (a path the designs do not have, a non-positive value, an
/// observation that cannot be measured at the start) are `Input`/`Design`; a failed run at the
/// start is `Start`; a Jacobian that cannot be taken is `Run`.
pub fn calibrate_joint(
    parameters: &[Parameter],
    observations: &[Observation],
    options: &Options,
    on_step: &mut dyn FnMut(&Step),
) -> Result<JointCalibration, CalibrationError> {
    if parameters.is_empty() || observations.is_empty() {
        return Err(CalibrationError::Input(
            "a calibration needs at least one parameter and one observation".into(),
        ));
    }
    let input = CalibrationError::Input;
    let scales: Vec<f64> = observations
        .iter()
        .map(Observation::scale)
        .collect::<Result<_, _>>()
        .map_err(input)?;
    // The scenes in order of first appearance; observations sharing one share its runs.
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
    // Start values from the first observation's design; every scene must have every path.
    let mut notes = Vec::new();
    let mut starts: Vec<(f64, Vec<f64>)> = Vec::new();
    for (s, scene) in scenes.iter().enumerate() {
        let base = (scene.load)(&[])?;
        for (k, p) in parameters.iter().enumerate() {
            let paths = std::iter::once(&p.path).chain(&p.tied);
            let values: Vec<f64> = paths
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
            let first = std::iter::once(v0).chain(t0);
            let paths = std::iter::once(&p.path).chain(&p.tied);
            for ((path, here), there) in paths.zip(&values).zip(first) {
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
    // A scene runs to its latest observed time when every observation of it gives one.
    let durations: Vec<Option<f64>> = members
        .iter()
        .map(|m| {
            m.iter()
                .map(|&i| observations[i].until)
                .try_fold(0.0f64, |acc, t| t.map(|t| acc.max(t)))
        })
        .collect();
    // x = ln(p / p_start): 0 at the start, steps are relative changes.
    let values_at = |x: &[f64]| -> BTreeMap<String, f64> {
        let mut v = BTreeMap::new();
        for (k, p) in parameters.iter().enumerate() {
            let factor = x[k].exp();
            v.insert(p.path.clone(), starts[k].0 * factor);
            for (path, t0) in p.tied.iter().zip(&starts[k].1) {
                v.insert(path.clone(), t0 * factor);
            }
        }
        v
    };
    let run_scene = |s: usize, values: &BTreeMap<String, f64>| -> Result<Vec<f64>, RunFailure> {
        let mut set: Vec<Override> = Vec::new();
        let settings = values
            .iter()
            .map(|(path, v)| format!("{path}={v:e}"))
            .chain(durations[s].map(|t| format!("simulate.duration={t:e}")));
        for text in settings {
            set.push(Override::parse(&text).map_err(RunFailure::Override)?);
        }
        let loaded = (scenes[s].load)(&set).map_err(RunFailure::Design)?;
        let r = sim::simulate(&loaded, None, &Silent).map_err(RunFailure::Sim)?;
        members[s]
            .iter()
            .map(|&i| match (observations[i].measure)(&r) {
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
    };
    let mut runs: Vec<Run> = Vec::new();
    let run_count = std::cell::Cell::new(0);
    let mut evaluated: Vec<(Vec<f64>, Vec<f64>)> = Vec::new();
    let mut steps: Vec<Step> = Vec::new();
    let mut evaluate = |points: &[Point]| -> Vec<Result<Vec<f64>, PointFailure>> {
        let jobs: Vec<(usize, usize)> = (0..points.len())
            .flat_map(|p| (0..scenes.len()).map(move |s| (p, s)))
            .collect();
        let values: Vec<BTreeMap<String, f64>> = points.iter().map(|p| values_at(&p.x)).collect();
        // Indexed parallel map: the results come back in job order whatever the threads.
        let outcomes: Vec<Result<Vec<f64>, RunFailure>> = jobs
            .par_iter()
            .map(|&(p, s)| run_scene(s, &values[p]))
            .collect();
        run_count.set(run_count.get() + jobs.len());
        let mut per_point: Vec<Result<Vec<f64>, PointFailure>> = (0..points.len())
            .map(|_| Ok(vec![0.0; observations.len()]))
            .collect();
        for (&(p, s), outcome) in jobs.iter().zip(outcomes) {
            let mut run = Run {
                iteration: points[p].iteration,
                purpose: points[p].purpose,
                scene: scenes[s].label.clone(),
                parameters: values[p].clone(),
                measured: Vec::new(),
                error: None,
            };
            match outcome {
                Ok(measured) => {
                    for (&i, v) in members[s].iter().zip(&measured) {
                        run.measured.push(Measured {
                            observation: observations[i].label.clone(),
                            value: *v,
                        });
                        if let Ok(model) = &mut per_point[p] {
                            model[i] = *v;
                        }
                    }
                }
                Err(why) => {
                    run.error = Some(why.message(observations));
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
                let r = model
                    .iter()
                    .zip(observations)
                    .zip(&scales)
                    .map(|((m, o), s)| (m - o.observed) / s)
                    .collect();
                evaluated.push((point.x.clone(), model));
                Ok(r)
            })
            .collect()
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
                .map(|k| starts[k].0 * it.x[k].exp())
                .collect(),
            relative_step: it.step.clone(),
            runs: run_count.get(),
        };
        on_step(&step);
        if it.outcome != Outcome::Start {
            steps.push(step);
        }
    });
    let runs_total = runs.len();
    let solution = solution.map_err(|f| match f {
        Failure::Start(PointFailure { scene, why }) => match why {
            RunFailure::Override(m) => CalibrationError::Input(m),
            RunFailure::Design(e) => CalibrationError::Design(e),
            RunFailure::Measure {
                observation,
                message,
            } => CalibrationError::Input(format!("{}: {message}", observations[observation].label)),
            RunFailure::Sim(source) => CalibrationError::Start {
                scene: scenes[scene].label.clone(),
                observations: members[scene]
                    .iter()
                    .map(|&i| observations[i].label.as_str())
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
            "the Jacobian at step {iteration}: {} moved by ±{} (relative) fails both ways; in \
             {}: {}",
            parameters[parameter].path,
            num(options.difference_step),
            scenes[scene].label,
            why.message(observations)
        )),
    })?;
    let model = evaluated
        .iter()
        .rev()
        .find(|(x, _)| *x == solution.x)
        .map(|(_, m)| m.clone())
        .unwrap_or_else(|| {
            // Not reached (the solution is always an evaluated point); the residuals give it.
            (observations.iter().zip(&scales).zip(&solution.residuals))
                .map(|((o, s), r)| o.observed + s * r)
                .collect()
        });
    Ok(report(
        parameters,
        observations,
        &scenes,
        &scene_of,
        &starts,
        &solution,
        &model,
        options,
        steps,
        runs,
        runs_total,
        notes,
    ))
}

/// Gathers the result at the solution: values, residuals, uncertainty and what is not
/// determined.
#[allow(clippy::too_many_arguments)]
fn report(
    parameters: &[Parameter],
    observations: &[Observation],
    scenes: &[Arc<Scene>],
    scene_of: &[usize],
    starts: &[(f64, Vec<f64>)],
    solution: &least_squares::Solution,
    model: &[f64],
    options: &Options,
    steps: Vec<Step>,
    runs: Vec<Run>,
    runs_total: usize,
    mut notes: Vec<String>,
) -> JointCalibration {
    let (n, p) = (observations.len(), parameters.len());
    let sum_of_squares: f64 = solution.residuals.iter().map(|r| r * r).sum();
    let determination = Determination::of(&solution.jacobian);
    let all_tolerances = observations.iter().all(|o| o.tolerance.is_some());
    let (basis, variances, explanation) = if n > p {
        let s2 = sum_of_squares / (n - p) as f64;
        (
            Basis::Residuals,
            vec![s2; n],
            format!(
                "from the residuals: s² = Σr²/(n − p) = {:.3e} ({n} observations, {p} \
                 parameters); covariance of ln p ≈ s²(JᵀJ)⁻¹",
                s2
            ),
        )
    } else if all_tolerances {
        (
            Basis::Tolerances,
            vec![1.0; n],
            format!(
                "{n} observations for {p} parameters leave no scatter to estimate: each \
                 observation's tolerance is taken as its standard deviation, covariance of ln p \
                 ≈ (JᵀJ)⁻¹"
            ),
        )
    } else {
        // A weighted residual of 0.01 is 1 % of an observed value without tolerance; one with
        // a tolerance counts its tolerance.
        let variances = observations
            .iter()
            .map(|o| if o.tolerance.is_some() { 1.0 } else { 1e-4 })
            .collect();
        (
            Basis::PerPercent,
            variances,
            format!(
                "not estimable from the residuals: {n} observations for {p} parameters leave no \
                 scatter; the figures are each parameter's change for an error of 1 % in every \
                 observed value (of its tolerance where one is given)"
            ),
        )
    };
    let covariance = determination.covariance(&solution.jacobian, &variances);
    let fitted: Vec<Fitted> = parameters
        .iter()
        .enumerate()
        .map(|(k, par)| {
            let factor = solution.x[k].exp();
            let value = starts[k].0 * factor;
            let rel = covariance.standard_errors[k];
            Fitted {
                path: par.path.clone(),
                start: starts[k].0,
                value,
                uncertainty: rel.map(|s| s * value),
                relative_uncertainty: rel,
                determined: determination.determined(k),
                tied: par
                    .tied
                    .iter()
                    .zip(&starts[k].1)
                    .map(|(path, t0)| TiedValue {
                        path: path.clone(),
                        start: *t0,
                        value: t0 * factor,
                    })
                    .collect(),
            }
        })
        .collect();
    let not_determined: Vec<String> = determination
        .degeneracies
        .iter()
        .map(|d| describe(d, parameters))
        .collect();
    for a in 0..p {
        for b in a + 1..p {
            if let Some(c) = covariance.correlation[a][b]
                && c.abs() > 0.99
            {
                notes.push(format!(
                    "{} and {} are strongly correlated ({c:+.4}): the observations pin mainly \
                     a combination of them",
                    parameters[a].path, parameters[b].path
                ));
            }
        }
    }
    let residuals = observations
        .iter()
        .zip(model)
        .zip(&solution.residuals)
        .enumerate()
        .map(|(i, ((o, m), r))| Residual {
            observation: o.label.clone(),
            scene: scenes[scene_of[i]].label.clone(),
            observed: o.observed,
            tolerance: o.tolerance,
            model: *m,
            relative: (o.observed != 0.0).then(|| (m - o.observed) / o.observed.abs()),
            weighted: *r,
        })
        .collect();
    let failed_runs = runs.iter().filter(|r| r.error.is_some()).count();
    JointCalibration {
        method: "Levenberg–Marquardt on ln(parameter) (Madsen, Nielsen & Tingleff 2004, \
                 algorithm 3.16), forward-difference Jacobian"
            .into(),
        command: None,
        parameters: fitted,
        observations: residuals,
        sum_of_squares,
        start_sum_of_squares: solution.start_sum_of_squares,
        uncertainty: Uncertainty {
            basis,
            explanation,
            degrees_of_freedom: n.saturating_sub(p),
            s2: (basis == Basis::Residuals).then(|| sum_of_squares / (n - p) as f64),
            correlation: covariance.correlation,
            not_determined,
            degeneracies: determination.degeneracies,
        },
        stop: Stopped {
            reason: solution.stop,
            converged: solution.stop.converged(),
            message: solution.stop.describe(options),
            iterations: solution.iterations.len(),
            options: *options,
        },
        steps,
        runs_total,
        failed_runs,
        runs,
        notes,
    }
}

/// A degeneracy in words, by the parameters' paths.
fn describe(d: &least_squares::Degeneracy, parameters: &[Parameter]) -> String {
    let name = |k: usize| {
        let p = &parameters[k];
        if p.tied.is_empty() {
            p.path.clone()
        } else {
            format!("{} (with {})", p.path, p.tied.join(", "))
        }
    };
    match d {
        least_squares::Degeneracy::Insensitive { parameter } => format!(
            "{} is not determined: no observation depends on it",
            name(*parameter)
        ),
        least_squares::Degeneracy::Combination { direction } => {
            let involved = d.parameters();
            let names: Vec<String> = involved.iter().map(|&k| name(k)).collect();
            let list = match names.split_last() {
                Some((last, rest)) if !rest.is_empty() => format!("{} and {last}", rest.join(", ")),
                _ => names.join(""),
            };
            if let [a, b] = involved[..] {
                let (da, db) = (direction[a], direction[b]);
                if (da.abs() / db.abs() - 1.0).abs() < 1e-3 {
                    let which = if da * db < 0.0 { "product" } else { "ratio" };
                    return format!(
                        "{list} are not determined separately: only their {which} is (the \
                         observations stay the same when {} changes by a factor and {} by the \
                         {} factor)",
                        parameters[a].path,
                        parameters[b].path,
                        if da * db < 0.0 { "inverse" } else { "same" }
                    );
                }
            }
            let along: Vec<String> = involved
                .iter()
                .map(|&k| format!("{:+.3} ln {}", direction[k], parameters[k].path))
                .collect();
            format!(
                "{list} are not determined separately: the observations stay the same along {}",
                along.join(" ")
            )
        }
    }
}

impl JointCalibration {
    /// Whether every parameter is determined and the iteration converged: then `material.toml`
    /// is worth pasting.
    pub fn usable(&self) -> bool {
        self.stop.converged && self.uncertainty.not_determined.is_empty()
    }

    /// The result for a terminal: parameters, residuals, uncertainty, correlation.
    pub fn summary(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "calibrated {} parameter(s) against {} observation(s) in {} runs ({} steps); {}",
            self.parameters.len(),
            self.observations.len(),
            self.runs_total,
            self.stop.iterations,
            self.stop.message
        );
        let width = self
            .parameters
            .iter()
            .map(|p| p.path.len())
            .chain(self.observations.iter().map(|o| o.observation.len()))
            .max()
            .unwrap_or(0);
        for p in &self.parameters {
            let _ = writeln!(
                s,
                "  {:width$}  {}   (start {})",
                p.path,
                value_with_error(p),
                num(p.start)
            );
            for t in &p.tied {
                let _ = writeln!(
                    s,
                    "  {:width$}  {:.6}   (start {}, tied to {})",
                    t.path,
                    num(t.value),
                    num(t.start),
                    p.path
                );
            }
        }
        let _ = writeln!(
            s,
            "  {:width$}  {:>12}  {:>12}  {:>10}",
            "observation", "model", "observed", "relative"
        );
        for o in &self.observations {
            let rel = o
                .relative
                .map_or_else(|| "—".to_string(), |r| format!("{r:+.2e}"));
            let _ = writeln!(
                s,
                "  {:width$}  {:>12.6}  {:>12}  {:>10}",
                o.observation,
                num(o.model),
                num(o.observed).to_string(),
                rel
            );
        }
        let _ = writeln!(s, "  uncertainty: {}", self.uncertainty.explanation);
        if self.parameters.len() > 1 {
            let _ = writeln!(s, "  correlation:");
            for (p, row) in self.parameters.iter().zip(&self.uncertainty.correlation) {
                let cells: Vec<String> = row
                    .iter()
                    .map(|c| c.map_or_else(|| format!("{:>7}", "—"), |c| format!("{c:>+7.3}")))
                    .collect();
                let _ = writeln!(s, "    {:width$}  {}", p.path, cells.join(" "));
            }
        }
        for m in &self.uncertainty.not_determined {
            let _ = writeln!(s, "  warning: {m}");
        }
        for n in &self.notes {
            let _ = writeln!(s, "  note: {n}");
        }
        s
    }

    /// The fitted values as design tables to paste (`material.toml`), with their provenance as
    /// comments: the observations and their residuals, the command, the uncertainty.
    pub fn material_toml(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "# gelcad calibrate: {} parameter(s) fitted to {} observation(s), {} runs ({}).",
            self.parameters.len(),
            self.observations.len(),
            self.runs_total,
            self.stop.message
        );
        if let Some(c) = &self.command {
            let _ = writeln!(s, "# command: {c}");
        }
        let _ = writeln!(s, "# observations (model / observed, relative residual):");
        for o in &self.observations {
            let rel = o
                .relative
                .map_or_else(|| "—".to_string(), |r| format!("{r:+.2e}"));
            let _ = writeln!(
                s,
                "#   {}: {} / {}, {rel}",
                o.observation,
                num(o.model),
                num(o.observed)
            );
        }
        let _ = writeln!(s, "# uncertainty: {}", self.uncertainty.explanation);
        for m in &self.uncertainty.not_determined {
            let _ = writeln!(s, "# WARNING: {m}");
        }
        let _ = writeln!(
            s,
            "# Replace these keys in a design's tables; a design without the table takes it as \
             it is."
        );
        let mut entries: Vec<(String, f64, String)> = Vec::new();
        for p in &self.parameters {
            let err = match (p.uncertainty, p.relative_uncertainty) {
                (Some(u), Some(r)) => format!("± {:.2e} ({})", u, percent(r)),
                _ => "NOT DETERMINED by the observations".to_string(),
            };
            entries.push((
                p.path.clone(),
                p.value,
                format!("{err}; start {}", num(p.start)),
            ));
            for t in &p.tied {
                entries.push((
                    t.path.clone(),
                    t.value,
                    format!("tied to {}: start {} × its factor", p.path, num(t.start)),
                ));
            }
        }
        s.push_str(&design_tables(&entries));
        s
    }
}

fn value_with_error(p: &Fitted) -> String {
    match (p.uncertainty, p.relative_uncertainty) {
        (Some(u), Some(r)) => format!("{:.6} ± {:.2e} ({})", num(p.value), u, percent(r)),
        _ => format!("{:.6} (not determined)", num(p.value)),
    }
}

/// A fraction as a percentage with two significant digits (25 %, 1.1 %, 0.012 %, 3.1e-5 %).
fn percent(r: f64) -> String {
    let p = 100.0 * r;
    if p == 0.0 || !p.is_finite() {
        return format!("{p} %");
    }
    if p.abs() < 1e-3 {
        return format!("{p:.1e} %");
    }
    let decimals = (1.0 - p.abs().log10().floor()).max(0.0) as usize;
    format!("{p:.decimals$} %")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn observations_parse_with_design_and_tolerance() {
        let o = ObservationSpec::parse("designs/tip-swing.toml:tip_y@20=6.1").unwrap();
        assert_eq!(o.design.as_deref(), Some("designs/tip-swing.toml"));
        assert_eq!(o.target.observable, "tip_y");
        assert_eq!((o.target.time, o.target.value), (20.0, 6.1));
        assert_eq!(o.tolerance, None);
        let o = ObservationSpec::parse("tip_x@30=12.5±0.2").unwrap();
        assert_eq!(o.design, None);
        assert_eq!(o.tolerance, Some(Tolerance::Absolute(0.2)));
        let o = ObservationSpec::parse("a/b.toml:tip_x@30=12.5+-3%").unwrap();
        assert_eq!(o.tolerance, Some(Tolerance::Relative(0.03)));
        for (bad, why) in [
            ("tip_x=3", "missing `@`"),
            (":tip_x@3=1", "no design"),
            ("d.toml:@3=1", "no observable"),
            ("tip_x@3=1±0", "tolerance"),
            ("tip_x@3=1±x%", "tolerance"),
            ("tip_x@-3=1", "> 0 s"),
        ] {
            let e = ObservationSpec::parse(bad).unwrap_err();
            assert!(e.contains(why) && e.starts_with(bad), "{bad}: {e}");
        }
    }

    #[test]
    fn ties_follow_the_parameter_whichever_side_it_is() {
        let args = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        let p = Parameter::from_args(
            &args(&["material.youngs_modulus", "solution.conductivity"]),
            &args(&["material.density/material.youngs_modulus"]),
        )
        .unwrap();
        assert_eq!(p[0].tied, vec!["material.density".to_string()]);
        assert!(p[1].tied.is_empty());
        for (params, ties, why) in [
            (&["a.b"][..], &["a.b/c.d", "c.d/a.b"][..], "tied twice"),
            (&["a.b", "c.d"], &["a.b/c.d"], "both are --param"),
            (&["a.b"], &["x.y/c.d"], "neither is a --param"),
            (&["a.b"], &["a.b"], "missing `/`"),
            (&["a.b", "a.b"], &[], "given twice"),
            (&["a..b"], &[], "--param a..b"),
        ] {
            let e = Parameter::from_args(&args(params), &args(ties)).unwrap_err();
            assert!(e.contains(why), "{params:?} {ties:?}: {e}");
        }
    }

    #[test]
    fn percentages_keep_two_digits() {
        let shown: Vec<String> = [0.253, 0.0114, 1.23e-4, 3.1e-7, 0.0]
            .iter()
            .map(|r| percent(*r))
            .collect();
        assert_eq!(shown, ["25 %", "1.1 %", "0.012 %", "3.1e-5 %", "0 %"]);
    }
}
