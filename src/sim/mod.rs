//! The one time loop: picks the model a scene requires (docs/physics.md §3.3), builds its field once,
//! steps the model through the design's program, and collects observables and snapshots into a
//! [`SimResult`]. Program stepping, `until` events, snapshots, progress and the checks for
//! non-finite values live here once; a model (`body::Model`) only advances its state.

use std::collections::BTreeMap;

use nalgebra::Vector3;
use serde::Serialize;

pub use crate::body::Snapshot;
use crate::body::{self, BodyError, Excitation, Model};
use crate::control::tip::Plant;
use crate::control::{Drive, ProgramError, ProgramRunner};
use crate::design::{Design, Electrodes, Fixture, LoadedDesign, ModelChoice, Placement};
use crate::field::{DesignField, FieldCache, FieldError, FieldSolver};
use crate::geometry::mesh::SurfaceFace;

mod preflight;
pub mod seeds;

pub use preflight::{check_links, preflight};

/// The mechanical models gelcad has (names fixed: they appear in design files and results).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ModelKind {
    /// The book's multi-link model: fixed-ended strips, shape only (docs/physics.md §3.1).
    Kinematic,
    /// The 3-D mass-spring body in a rapier world: forces, gravity, contact (docs/physics.md §3.2). The
    /// gel's elasticity is gelcad's own solver; rapier keeps the world — floor, obstacles and
    /// electrode plates as rigid bodies — and finds the contacts (`body::lattice::world`).
    Lattice,
}

impl ModelKind {
    pub fn name(self) -> &'static str {
        match self {
            ModelKind::Kinematic => "kinematic",
            ModelKind::Lattice => "lattice",
        }
    }

    /// Time step used when the design gives none, s.
    pub fn default_dt(self) -> f64 {
        match self {
            ModelKind::Kinematic => body::kinematic::DEFAULT_DT,
            ModelKind::Lattice => body::lattice::DEFAULT_DT,
        }
    }
}

/// Applies docs/physics.md §3.3: a gel fixed at one end and touching nothing needs only its shape
/// (kinematic); a free gel, or one on the floor or near an obstacle, needs forces (lattice).
/// Returns the model and the reason, in words for the result file.
pub fn choose_model(design: &Design) -> (ModelKind, String) {
    let clamped = matches!(design.gel.fixture, Fixture::Clamp(_));
    let on_floor = matches!(design.gel.placement, Placement::Floor(_));
    let obstacles = !design.environment.obstacles.is_empty();
    match design.simulate.model {
        ModelChoice::Kinematic => (
            ModelKind::Kinematic,
            "simulate.model = \"kinematic\" set in the design".into(),
        ),
        ModelChoice::Lattice => (
            ModelKind::Lattice,
            "simulate.model = \"lattice\" set in the design".into(),
        ),
        ModelChoice::Auto => {
            if clamped && !on_floor && !obstacles {
                (
                    ModelKind::Kinematic,
                    "auto: the gel is clamped at one end and touches nothing, so only its shape \
                     is needed (docs/physics.md §3.3) — the kinematic multi-link model"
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
                    ModelKind::Lattice,
                    format!(
                        "auto: {why}, so forces, gravity and contact matter (docs/physics.md §3.3) — the 3-D \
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
    /// The numbers went bad; the message says what to change.
    #[error("numerical trouble at t = {time:.3} s: {message}")]
    Numerical { time: f64, message: String },
    /// The model cannot be built for the scene, or failed at a step.
    #[error(transparent)]
    Body(#[from] BodyError),
    #[error("field: {0}")]
    Field(#[from] FieldError),
    #[error(transparent)]
    Program(#[from] ProgramError),
    /// A step the model could not take.
    #[error("at t = {time:.3} s: {source}")]
    Step {
        time: f64,
        #[source]
        source: BodyError,
    },
}

impl SimError {
    /// A model's error at time `t`: its numerical trouble reads as numerical trouble then.
    fn at(time: f64, e: BodyError) -> SimError {
        match e {
            BodyError::Numerical(message) => SimError::Numerical { time, message },
            source => SimError::Step { time, source },
        }
    }
}

/// A finished run, as written to `result.json` (schema: docs/result-format.md).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimResult {
    pub design: String,
    pub model: ModelKind,
    pub model_reason: String,
    pub dt: f64,
    pub overrides: Vec<String>,
    pub times: Vec<f64>,
    pub series: BTreeMap<String, Vec<f64>>,
    #[serde(rename = "final")]
    pub final_values: BTreeMap<String, serde_json::Value>,
    pub snapshots: Vec<Snapshot>,
    /// Every step end: its time, the next step and what ended it (`control::Switch`).
    pub switches: Vec<crate::control::Switch>,
    /// The body's surface quads over each snapshot's points (lattice runs), for the VTK series;
    /// not part of `result.json`.
    #[serde(skip)]
    pub surface: Option<Vec<SurfaceFace>>,
    pub warnings: Vec<String>,
    /// Wall-clock time of the simulation, s: the one field that differs between identical runs.
    pub wall_seconds: f64,
    /// The series being recorded, in the order the model gives them, until [`Self::finish`]
    /// files them into `series` (a map lookup per sample would cost as much as a kinematic
    /// step).
    #[serde(skip)]
    pub(crate) recording: Vec<(String, Vec<f64>)>,
}

/// Why [`SimResult::value_at`] has no value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SeriesError {
    #[error("no observable `{name}` in a {model} run (it has: {have})")]
    NoSeries {
        name: String,
        model: &'static str,
        have: String,
    },
    #[error("the run ended at {last} s, before the target time {time} s")]
    Ended { last: f64, time: f64 },
}

/// A series sampled at `times`, at time `t`: linear between samples, the first sample before
/// the start; `None` after the last sample (beyond rounding).
pub fn series_at(times: &[f64], series: &[f64], t: f64) -> Option<f64> {
    let k = times.partition_point(|x| *x < t);
    if k == 0 || k >= times.len() {
        let last = times.last().copied().unwrap_or(0.0);
        if k >= times.len() && (t - last).abs() > 1e-9 * t.max(1.0) {
            return None;
        }
        return series.get(k.min(series.len().saturating_sub(1))).copied();
    }
    let f = (t - times[k - 1]) / (times[k] - times[k - 1]);
    Some(series[k - 1] * (1.0 - f) + series[k] * f)
}

impl SimResult {
    /// The series `name` at time `t`, linear between samples (the first sample before the
    /// run's start); an error when there is no such series or the run ended before `t`
    /// (beyond a relative 1e-9, the rounding of summed time steps).
    pub fn value_at(&self, name: &str, t: f64) -> Result<f64, SeriesError> {
        let series = self.series.get(name).ok_or_else(|| SeriesError::NoSeries {
            name: name.to_string(),
            model: self.model.name(),
            have: self.series.keys().cloned().collect::<Vec<_>>().join(", "),
        })?;
        series_at(&self.times, series, t).ok_or_else(|| SeriesError::Ended {
            last: self.times.last().copied().unwrap_or(0.0),
            time: t,
        })
    }

    /// An empty result for `loaded` run by `model`; steppers push into it.
    pub fn new(loaded: &LoadedDesign, model: ModelKind, reason: String, dt: f64) -> SimResult {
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
            switches: Vec::new(),
            surface: None,
            warnings: Vec::new(),
            wall_seconds: 0.0,
            recording: Vec::new(),
        }
    }

    /// Appends one sample of every observable; all series stay as long as `times` (they are
    /// in `series` once [`Self::finish`] has run).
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
        let samples = self.times.len();
        self.times.push(time);
        for (k, (name, v)) in observables.iter().enumerate() {
            // The model names its observables in the same order every step.
            match self.recording.get_mut(k) {
                Some((n, s)) if n == name => s.push(*v),
                _ => match self.recording.iter_mut().find(|(n, _)| n == name) {
                    Some((_, s)) => s.push(*v),
                    None => {
                        let mut s = Vec::with_capacity(samples + 1);
                        s.push(*v);
                        self.recording.push((name.to_string(), s));
                    }
                },
            }
        }
        Ok(())
    }

    /// Files the recorded series into `series` and fills `final` with the last value of every
    /// series (scene outcomes are added by steppers).
    pub fn finish(&mut self) {
        for (name, s) in std::mem::take(&mut self.recording) {
            self.series.entry(name).or_default().extend(s);
        }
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

/// Runs the design with the model its scene requires, driven by its program
/// (`control::ProgramRunner`: step ends, waveforms averaged over each step, `until` events).
/// `field` is the design's solved field when the caller has it already (`gelcad run` draws it
/// first); otherwise it is built here, once for the run.
pub fn simulate(
    loaded: &LoadedDesign,
    field: Option<&DesignField>,
    progress: &dyn Progress,
) -> Result<SimResult, SimError> {
    let design = &loaded.design;
    let (kind, reason) = choose_model(design);
    let started = std::time::Instant::now();
    let built;
    let field = match (&design.electrodes, field) {
        (Electrodes::Uniform(_), _) => None,
        (_, Some(f)) => Some(f),
        (_, None) => {
            built = DesignField::from_design(design)?;
            Some(&built)
        }
    };
    let runner = ProgramRunner::new(design)?;
    let mut model: Box<dyn Model> = match kind {
        ModelKind::Kinematic => Box::new(body::kinematic::Kinematic::new(loaded)?),
        ModelKind::Lattice => Box::new(body::lattice::Lattice::new(loaded)?),
    };
    let dt = design.simulate.dt.unwrap_or(kind.default_dt());
    let mut result = SimResult::new(loaded, kind, reason, dt);
    run(
        model.as_mut(),
        runner,
        &Fields::new(design, field),
        dt,
        design.simulate.snapshot_interval,
        &mut result,
        progress,
    )?;
    result.wall_seconds = started.elapsed().as_secs_f64();
    Ok(result)
}

/// [`simulate`] with the field taken from (or built into) a study's `fields`, so runs sharing
/// an electrode layout factorise it once. The result is the same as unshared; its
/// `wall_seconds` leaves out a field another run built.
pub fn simulate_shared(
    loaded: &LoadedDesign,
    fields: &FieldCache,
    progress: &dyn Progress,
) -> Result<SimResult, SimError> {
    let field = match loaded.design.electrodes {
        Electrodes::Uniform(_) => None,
        _ => Some(fields.get(&loaded.design)?),
    };
    simulate(loaded, field.as_deref(), progress)
}

/// The loop: steps `model` through `runner`'s program at `dt` (shortened to land on step
/// ends), recording every observable after every step and a snapshot every `interval` s.
fn run(
    model: &mut dyn Model,
    mut runner: ProgramRunner,
    fields: &Fields<'_>,
    dt: f64,
    interval: f64,
    result: &mut SimResult,
    progress: &dyn Progress,
) -> Result<(), SimError> {
    let steps = (runner.end_time() / dt - 1e-9).ceil().max(0.0) as u64;
    progress.start(steps, model.name());
    let mut t = 0.0;
    let first = runner.drive(0.0, dt.min(runner.step_end()));
    let mut observed = record(result, model, t, &first)?;
    result.snapshots.push(model.snapshot(t));
    let every = interval.max(dt);
    let mut next_snapshot = every;
    let mut held = Held::default();
    while let Some(t1) = runner.next_time(t, dt) {
        if runner.controls() {
            let live = || Lookahead::of(&*model, fields, t);
            runner.decide(
                t,
                dt,
                &|name| observed.iter().find(|(n, _)| *n == name).map(|(_, v)| *v),
                model.name(),
                &live,
            )?;
        }
        let drive = runner.drive(t, t1);
        let excitation = held.excitation(fields, &drive)?;
        model
            .step(t1, t1 - t, &excitation)
            .map_err(|e| SimError::at(t1, e))?;
        t = t1;
        observed = record(result, model, t, &drive)?;
        if t >= next_snapshot - 1e-9 * next_snapshot.max(1.0) {
            result.snapshots.push(model.snapshot(t));
            while next_snapshot <= t + 1e-9 * t.max(1.0) {
                next_snapshot += every;
            }
        }
        runner.advance(
            t,
            &|name| observed.iter().find(|(n, _)| *n == name).map(|(_, v)| *v),
            model.name(),
        )?;
        progress.advance(1);
    }
    progress.finish();
    if model.closing_snapshot() && result.snapshots.last().map(|s| s.time) != Some(t) {
        result.snapshots.push(model.snapshot(t));
    }
    result.surface = model.surface().map(<[_]>::to_vec);
    result.switches = std::mem::take(&mut runner.switches);
    let closing = model.finish();
    result.warnings = closing.warnings;
    result.warnings.append(&mut runner.warnings);
    result.finish();
    for (name, value) in closing.totals {
        result.final_values.insert(name.into(), value);
    }
    Ok(())
}

/// Records the model's observables at `t`; a non-finite one stops the run with the model's
/// advice on what to change.
fn record(
    result: &mut SimResult,
    model: &dyn Model,
    t: f64,
    drive: &Drive,
) -> Result<Vec<(&'static str, f64)>, SimError> {
    let observed = model.observables(drive);
    if let Some((name, v)) = observed.iter().find(|(_, v)| !v.is_finite()) {
        return Err(SimError::Numerical {
            time: t,
            message: model.advice(name, *v),
        });
    }
    result.push(t, &observed)?;
    Ok(observed)
}

/// Where a run's current density comes from: the uniform field's axis, or the solved field of
/// the design's electrodes.
struct Fields<'a> {
    /// Unit vector of an ideal uniform field (`electrodes.kind = "uniform"`).
    axis: Option<[f64; 3]>,
    solved: Option<&'a DesignField>,
}

impl<'a> Fields<'a> {
    fn new(design: &Design, solved: Option<&'a DesignField>) -> Fields<'a> {
        let axis = match &design.electrodes {
            Electrodes::Uniform(u) => Some(u.axis.unit()),
            _ => None,
        };
        Fields { axis, solved }
    }
}

type Solved<'a> = Box<dyn FieldSolver + 'a>;

/// The solved field of the drive in force, rebuilt (a superposition, no refactorisation) only
/// when the electrode potentials change.
#[derive(Default)]
struct Held<'a> {
    /// The potentials in force and their solved field.
    field: Option<(Vec<Option<f64>>, Solved<'a>)>,
    /// Whether the previous step was driven by `field` (not by a uniform current).
    in_force: bool,
}

impl<'a> Held<'a> {
    fn excitation(
        &mut self,
        fields: &Fields<'a>,
        drive: &Drive,
    ) -> Result<Excitation<'_>, SimError> {
        let uniform = |c: Vector3<f64>| Ok(Excitation::Uniform(c));
        match drive {
            Drive::Off => {
                self.in_force = false;
                uniform(Vector3::zeros())
            }
            Drive::CurrentDensity(_) => {
                self.in_force = false;
                let axis = fields.axis.ok_or_else(|| {
                    BodyError::Unsupported(
                        "a current density needs electrodes.kind = \"uniform\"".into(),
                    )
                })?;
                uniform(Vector3::from(drive.uniform_current(axis)))
            }
            Drive::Potentials(v) => {
                let mut changed = !self.in_force;
                if self.field.as_ref().is_none_or(|(held, _)| held != v) {
                    let solved = fields.solved.ok_or(FieldError::EmptyLayout)?;
                    self.field = Some((v.clone(), solved.with_potentials(v)?));
                    changed = true;
                }
                self.in_force = true;
                let solver = self
                    .field
                    .as_ref()
                    .map(|(_, s)| s.as_ref())
                    .ok_or(FieldError::EmptyLayout)?;
                Ok(Excitation::Field { solver, changed })
            }
        }
    }
}

/// A copy of the running model that a controller predicts on (`control::tip::Plant`), driven
/// through the same fields as the run.
struct Lookahead<'f> {
    model: Box<dyn Model>,
    fields: &'f Fields<'f>,
    held: Held<'f>,
    t: f64,
}

impl<'f> Lookahead<'f> {
    fn of(
        model: &dyn Model,
        fields: &'f Fields<'f>,
        t: f64,
    ) -> Result<Box<dyn Plant<'f> + 'f>, String> {
        let model = model.fork().ok_or_else(|| {
            format!(
                "the {} model cannot be copied for the controller's predictions",
                model.name()
            )
        })?;
        Ok(Box::new(Lookahead {
            model,
            fields,
            held: Held::default(),
            t,
        }))
    }
}

impl<'f> Plant<'f> for Lookahead<'f> {
    fn fork(&self) -> Result<Box<dyn Plant<'f> + 'f>, String> {
        Lookahead::of(self.model.as_ref(), self.fields, self.t)
    }

    fn advance(&mut self, drive: &Drive, h: f64) -> Result<(), String> {
        let excitation = self
            .held
            .excitation(self.fields, drive)
            .map_err(|e| e.to_string())?;
        self.t += h;
        self.model
            .step(self.t, h, &excitation)
            .map_err(|e| e.to_string())
    }

    fn tip(&self) -> Result<[f64; 2], String> {
        let o = self.model.observables(&Drive::Off);
        crate::control::tip::observed_tip(&|name| {
            o.iter().find(|(n, _)| *n == name).map(|(_, v)| *v)
        })
        .map_err(|name| format!("the {} model has no {name}", self.model.name()))
    }
}

/// Whether the scene's field is an ideal uniform one (no solver needed).
pub fn is_uniform(design: &Design) -> bool {
    matches!(design.electrodes, Electrodes::Uniform(_))
}
