//! The main job, stage by stage: load and check the design, draw its field, simulate it, report
//! it, and emit its molds.
//!
//! Loading here adds every stage's pre-flight check to the design's own value checks
//! ([`preflight`]), so a design the geometry, the field solver, the model or the mold stage
//! would refuse fails when it loads, at its key, not part-way through a run. Each stage runs
//! for real or says why it was skipped or failed; nothing is faked. The files of all stages are
//! gathered in memory and written together by the caller.

use std::path::Path;

use serde::Serialize;

use crate::design::{self, Checker, Design, DesignError, LoadedDesign, Override};
use crate::field::DesignField;
use crate::output::Artifacts;
use crate::report::{self, ReportError};
use crate::sim::{self, Progress, SimError, SimResult};

/// Every later stage's check of a design whose values passed, in pipeline order: the gel's
/// geometry, the field, the links of a kinematic strip, then — on a design with no problem so
/// far, since a run would not get that far — the model and the mold.
pub fn preflight(design: &Design, c: &mut Checker) {
    let shape = crate::geometry::preflight(design, c);
    crate::field::preflight(design, c);
    if let Some(shape) = &shape {
        sim::check_links(design, shape, c);
        if c.is_clean() {
            sim::preflight(design, shape, c);
            crate::mold::preflight(design, c);
        }
    }
}

/// Reads the design file at `path` with every check ([`preflight`]).
pub fn load_file(path: &Path, overrides: &[Override]) -> Result<LoadedDesign, DesignError> {
    design::load_file_with(path, overrides, &preflight)
}

/// The embedded default design, with every check.
pub fn load_default(overrides: &[Override]) -> Result<LoadedDesign, DesignError> {
    design::load_default_with(overrides, &preflight)
}

/// A design from bytes (`name` in messages), with every check.
pub fn load_bytes(
    name: &str,
    bytes: &[u8],
    overrides: &[Override],
) -> Result<LoadedDesign, DesignError> {
    design::load_bytes_with(name, bytes, overrides, &preflight)
}

/// Why a simulation's files could not be made.
#[derive(Debug, thiserror::Error)]
pub enum SimulateError {
    #[error(transparent)]
    Sim(#[from] SimError),
    #[error(transparent)]
    Report(#[from] ReportError),
}

/// A simulation and its result files (`report::result_files`): what `run`, `simulate`,
/// `compare` and `sweep` write. `field` as for [`sim::simulate`].
pub fn simulate_files(
    loaded: &LoadedDesign,
    field: Option<&DesignField>,
    progress: &dyn Progress,
) -> Result<(SimResult, Artifacts), SimulateError> {
    let result = sim::simulate(loaded, field, progress)?;
    let files = report::result_files(loaded, &result)?;
    Ok((result, files))
}

/// [`simulate_files`] for each of `designs` (a sweep's variants, a comparison's designs), in
/// parallel over the cores (rayon) and returned in the designs' order, so the files are the
/// same bytes whatever the thread count. Designs under the same electrodes share one field
/// (`fields`: the same factorisation, so the same results as run alone; the caller keeps it for
/// what it computes from the fields afterwards). `finished(k, wall_s)` is called as design k
/// completes, in completion order.
pub fn simulate_files_all(
    designs: &[LoadedDesign],
    fields: &crate::field::FieldCache,
    finished: &(dyn Fn(usize, f64) + Sync),
) -> Vec<Result<(SimResult, Artifacts), SimulateError>> {
    use rayon::prelude::*;
    designs
        .par_iter()
        .enumerate()
        .map(|(k, loaded)| {
            let run = sim::simulate_shared(loaded, fields, &sim::Silent)
                .map_err(SimulateError::from)
                .and_then(|result| {
                    let files = report::result_files(loaded, &result)?;
                    Ok((result, files))
                });
            finished(k, run.as_ref().map_or(f64::NAN, |(r, _)| r.wall_seconds));
            run
        })
        .collect()
}

/// What became of one stage of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Stage {
    pub name: &'static str,
    pub status: StageStatus,
    pub detail: String,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum StageStatus {
    Done,
    /// The stage is not needed by this scene.
    Skipped,
    Failed,
}

/// The outcome of `gelcad run`.
#[derive(Debug, Clone)]
pub struct RunOutput {
    pub stages: Vec<Stage>,
    pub artifacts: Artifacts,
    pub result: Option<SimResult>,
}

impl RunOutput {
    /// A run fails when any stage failed.
    pub fn succeeded(&self) -> bool {
        self.stages.iter().all(|s| s.status != StageStatus::Failed)
    }
}

/// Runs every stage for `loaded`.
pub fn run(loaded: &LoadedDesign, progress: &dyn Progress) -> RunOutput {
    let mut stages = vec![Stage {
        name: "check",
        status: StageStatus::Done,
        detail: format!("{} is valid", loaded.source),
    }];
    let mut artifacts = Artifacts::new();
    let mut result = None;
    let (stage, field) = field_stage(loaded, &mut artifacts);
    stages.push(stage);
    match simulate_files(loaded, field.as_ref(), progress) {
        Ok((r, files)) => {
            stages.push(Stage {
                name: "simulate",
                status: StageStatus::Done,
                detail: format!(
                    "{} model, {} steps of {} s; {}",
                    r.model.name(),
                    r.times.len().saturating_sub(1),
                    r.dt,
                    r.model_reason
                ),
            });
            for name in files.names() {
                artifacts.add(name, files.get(name).unwrap_or_default().to_vec());
            }
            result = Some(r);
        }
        Err(e) => stages.push(Stage {
            name: "simulate",
            status: StageStatus::Failed,
            detail: e.to_string(),
        }),
    }
    stages.push(if loaded.design.outputs.molds {
        // The molds go into mold/ of the run's folder; failed manufacturability checks are
        // reported there (mold/mold.json), they do not fail the run.
        match crate::mold::build(loaded, &crate::mold::MoldBuildOptions::default()) {
            Ok(set) => {
                let (files, report) = crate::mold::artifacts(&set, false);
                for name in files.names() {
                    artifacts.add(
                        format!("mold/{name}"),
                        files.get(name).unwrap_or_default().to_vec(),
                    );
                }
                Stage {
                    name: "mold",
                    status: StageStatus::Done,
                    detail: format!(
                        "{} mold, {} parts; {}",
                        report.kind,
                        report.parts.len() - 1,
                        if report.failed.is_empty() {
                            "all checks passed".to_string()
                        } else {
                            format!("checks failed: {}", report.failed.join(", "))
                        }
                    ),
                }
            }
            Err(e) => Stage {
                name: "mold",
                status: StageStatus::Failed,
                detail: e.to_string(),
            },
        }
    } else {
        Stage {
            name: "mold",
            status: StageStatus::Skipped,
            detail: "outputs.molds = false".into(),
        }
    });
    artifacts.add("run.json", run_json(loaded, &stages));
    let rows: Vec<crate::report::page::StageRow<'_>> = stages
        .iter()
        .map(|s| crate::report::page::StageRow {
            name: s.name,
            status: match s.status {
                StageStatus::Done => "done",
                StageStatus::Skipped => "skipped",
                StageStatus::Failed => "failed",
            },
            detail: &s.detail,
        })
        .collect();
    let page = crate::report::page::run_page(loaded, &rows, result.as_ref(), &artifacts);
    artifacts.add("index.html", page);
    RunOutput {
        stages,
        artifacts,
        result,
    }
}

/// Most program steps whose field `run` draws (each costs a grid of field evaluations).
const MAX_FIELD_FIGURES: usize = 8;

/// Draws the field of each program step, as the book's figures do (`field-stepN.png` and the
/// grid as CSV); an ideal uniform field needs no figure.
/// Returns the solved field too, for the simulation to reuse.
fn field_stage(loaded: &LoadedDesign, artifacts: &mut Artifacts) -> (Stage, Option<DesignField>) {
    let design = &loaded.design;
    if crate::sim::is_uniform(design) {
        let stage = Stage {
            name: "field",
            status: StageStatus::Skipped,
            detail: "ideal uniform field: the current density is the program's, nothing to solve"
                .into(),
        };
        return (stage, None);
    }
    let failed = |detail: String| Stage {
        name: "field",
        status: StageStatus::Failed,
        detail,
    };
    let field = match DesignField::from_design(design) {
        Ok(f) => f,
        Err(e) => return (failed(e.to_string()), None),
    };
    let steps = design.program.step.len().min(MAX_FIELD_FIGURES);
    for index in 0..steps {
        match report::field::step_figure(design, &field, index) {
            Ok((png, csv)) => {
                artifacts.add(format!("field-step{}.png", index + 1), png);
                artifacts.add(format!("field-step{}.csv", index + 1), csv.into_bytes());
            }
            Err(e) => return (failed(e.to_string()), Some(field)),
        }
    }
    let more = design.program.step.len() - steps;
    let stage = Stage {
        name: "field",
        status: StageStatus::Done,
        detail: format!(
            "{} solver, {steps} step figure(s){}",
            field.name(),
            if more > 0 {
                format!("; {more} more step(s) not drawn (gelcad field --step N)")
            } else {
                String::new()
            }
        ),
    };
    (stage, Some(field))
}

/// `run.json`: what the run was made from and what each stage did.
fn run_json(loaded: &LoadedDesign, stages: &[Stage]) -> Vec<u8> {
    #[derive(Serialize)]
    struct RunRecord<'a> {
        gelcad: &'static str,
        design: &'a str,
        source: &'a str,
        overrides: &'a [String],
        stages: &'a [Stage],
    }
    let mut bytes = serde_json::to_vec_pretty(&RunRecord {
        gelcad: env!("CARGO_PKG_VERSION"),
        design: &loaded.design.name,
        source: &loaded.source,
        overrides: &loaded.overrides,
        stages,
    })
    .unwrap_or_default();
    bytes.push(b'\n');
    bytes
}
