//! The book's scorecard: every observation of the book that gelcad can simulate, run on the
//! shipped designs and judged on one table — observation, section, the book's value or
//! outcome, gelcad's, the tolerance or numeric criterion, pass or fail, wall time
//! (`gelcad scorecard`, docs/VALIDATION.md "Scorecard").
//!
//! A [`Check`] names the scenes it needs and judges their results. Scenes shared by several
//! checks (free-a-minus is the control of three) run once; all run in parallel (rayon) and the
//! table comes out in the checks' order, so it is the same whatever the thread count, except
//! the wall-time column. `--quick` runs only the checks marked quick (the kinematic ones and
//! the cheapest lattice scenes), for the test suite.

mod book;
pub mod measure;

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;
use serde::Serialize;

use crate::design::{LoadedDesign, Override, shipped};
use crate::field::FieldCache;
use crate::sim::{self, Silent, SimResult};

pub use book::{
    ABSORPTION_CALIBRATION_POINT, ABSORPTION_PERIODS, CANTILEVER, absorption_ratios,
    cantilever_design, checks,
};

/// A simulation a check needs: a shipped design with `--set` overrides, or a design written
/// for the check (the cantilever of the book's table).
#[derive(Debug, Clone, PartialEq)]
pub enum Scene {
    Shipped {
        design: &'static str,
        sets: Vec<String>,
    },
    Written {
        name: String,
        text: String,
    },
}

impl Scene {
    /// A shipped design with overrides (`--set` syntax).
    pub fn shipped(design: &'static str, sets: &[&str]) -> Scene {
        Scene::Shipped {
            design,
            sets: sets.iter().map(|s| s.to_string()).collect(),
        }
    }

    /// How the scene is named in the table and in progress lines.
    pub fn label(&self) -> String {
        match self {
            Scene::Shipped { design, sets } if sets.is_empty() => design.to_string(),
            Scene::Shipped { design, sets } => format!("{design} --set {}", sets.join(" --set ")),
            Scene::Written { name, .. } => name.clone(),
        }
    }

    /// The design with every pipeline check, as `gelcad simulate` would load it, with the
    /// card's own overrides `extra` applied after the scene's.
    pub fn load(&self, extra: &[Override]) -> Result<LoadedDesign, String> {
        let (name, text, sets): (String, &str, &[String]) = match self {
            Scene::Shipped { design, sets } => (
                design.to_string(),
                shipped(design).ok_or_else(|| format!("no shipped design {design}"))?,
                sets,
            ),
            Scene::Written { name, text } => (name.clone(), text, &[]),
        };
        let mut overrides = sets
            .iter()
            .map(|s| Override::parse(s))
            .collect::<Result<Vec<_>, _>>()?;
        overrides.extend_from_slice(extra);
        crate::pipeline::load_bytes(&format!("{name}.toml"), text.as_bytes(), &overrides)
            .map_err(|e| e.to_string())
    }
}

/// What a check concludes from its scenes' results.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    /// The number the check is decided on (its unit is in `shown`).
    pub value: f64,
    /// gelcad's result in words and numbers, for the table.
    pub shown: String,
    /// None: measured but not judged (the book's outcome needs what gelcad lacks; `shown` says
    /// what).
    pub pass: Option<bool>,
}

/// A judge: the check's scenes' results, in the order of `Check::scenes`.
pub type Judge = Box<dyn Fn(&[&SimResult]) -> Result<Verdict, String> + Send + Sync>;

/// One observation of the book.
pub struct Check {
    /// Stable identifier (the table's first column; tests and docs refer to it).
    pub id: &'static str,
    /// Where docs/physics.md states it.
    pub section: &'static str,
    pub observation: &'static str,
    /// The book's value or outcome.
    pub book: &'static str,
    /// The tolerance of a quantitative observation, the numeric criterion of a qualitative one.
    pub criterion: String,
    /// Run by `--quick`.
    pub quick: bool,
    pub scenes: Vec<Scene>,
    pub judge: Judge,
}

/// A row of the table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    pub id: &'static str,
    pub section: &'static str,
    pub observation: &'static str,
    pub book: &'static str,
    pub gelcad: String,
    /// The decided number (NaN when a scene failed).
    pub value: f64,
    pub criterion: String,
    pub status: Status,
    /// The scenes it ran on.
    pub scenes: Vec<String>,
    /// Wall time of its scenes, s (a shared scene counts in every row that uses it): the one
    /// column that differs between identical runs.
    pub wall_seconds: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Status {
    Pass,
    Fail,
    /// Measured, not judged (see the row's gelcad column).
    NotJudged,
    /// A scene failed to load or run, or the judge could not read its result.
    Error,
}

impl Status {
    pub fn word(self) -> &'static str {
        match self {
            Status::Pass => "pass",
            Status::Fail => "FAIL",
            Status::NotJudged => "not judged",
            Status::Error => "ERROR",
        }
    }
}

/// The table, in the checks' order.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Scorecard {
    pub quick: bool,
    /// The `--set` overrides applied to every scene.
    pub overrides: Vec<String>,
    pub rows: Vec<Row>,
}

/// Runs `checks` (those marked quick when `quick`), each distinct scene once, in parallel,
/// with `extra` overrides on every scene (a mechanism or a parameter tried on the whole card);
/// `progress` hears of every finished scene (label, wall s, done, total).
pub fn run(
    checks: &[Check],
    quick: bool,
    extra: &[Override],
    progress: &(dyn Fn(&str, f64, usize, usize) + Sync),
) -> Scorecard {
    let chosen: Vec<&Check> = checks.iter().filter(|c| c.quick || !quick).collect();
    let mut scenes: Vec<&Scene> = Vec::new();
    for s in chosen.iter().flat_map(|c| &c.scenes) {
        if !scenes.contains(&s) {
            scenes.push(s);
        }
    }
    let done = AtomicUsize::new(0);
    let total = scenes.len();
    // Scenes under the same electrodes (the free strips, the seeded casts) share one field.
    let fields = FieldCache::new();
    let results: Vec<Result<SimResult, String>> = scenes
        .par_iter()
        .map(|s| {
            let r = s.load(extra).and_then(|loaded| {
                sim::simulate_shared(&loaded, &fields, &Silent).map_err(|e| e.to_string())
            });
            let wall = r.as_ref().map(|r| r.wall_seconds).unwrap_or(f64::NAN);
            progress(
                &s.label(),
                wall,
                done.fetch_add(1, Ordering::Relaxed) + 1,
                total,
            );
            r
        })
        .collect();
    let by_scene: BTreeMap<String, &Result<SimResult, String>> = scenes
        .iter()
        .zip(&results)
        .map(|(s, r)| (s.label(), r))
        .collect();
    let rows = chosen
        .iter()
        .map(|c| {
            let mut ok = Vec::new();
            let mut failed = Vec::new();
            for s in &c.scenes {
                match by_scene[&s.label()] {
                    Ok(r) => ok.push(r),
                    Err(e) => failed.push(format!("{}: {e}", s.label())),
                }
            }
            let wall = ok.iter().map(|r| r.wall_seconds).sum();
            let (gelcad, value, status) = if !failed.is_empty() {
                (failed.join("; "), f64::NAN, Status::Error)
            } else {
                match (c.judge)(&ok) {
                    Ok(v) => (
                        v.shown,
                        v.value,
                        match v.pass {
                            Some(true) => Status::Pass,
                            Some(false) => Status::Fail,
                            None => Status::NotJudged,
                        },
                    ),
                    Err(e) => (e, f64::NAN, Status::Error),
                }
            };
            Row {
                id: c.id,
                section: c.section,
                observation: c.observation,
                book: c.book,
                gelcad,
                value,
                criterion: c.criterion.clone(),
                status,
                scenes: c.scenes.iter().map(Scene::label).collect(),
                wall_seconds: wall,
            }
        })
        .collect();
    Scorecard {
        quick,
        overrides: extra.iter().map(|o| o.argument.clone()).collect(),
        rows,
    }
}

impl Scorecard {
    pub fn count(&self, status: Status) -> usize {
        self.rows.iter().filter(|r| r.status == status).count()
    }

    /// One line: how many rows pass, fail, are not judged, failed to run.
    pub fn summary(&self) -> String {
        format!(
            "{} of {} observations pass, {} fail, {} not judged, {} errors",
            self.count(Status::Pass),
            self.rows.len(),
            self.count(Status::Fail),
            self.count(Status::NotJudged),
            self.count(Status::Error)
        )
    }

    /// The table as Markdown (docs/VALIDATION.md holds the full run's).
    pub fn markdown(&self) -> String {
        let cell = |s: &str| s.replace('|', "\\|").replace('\n', " ");
        let mut out = String::from(
            "| id | § | observation | book | gelcad | criterion | result | wall s |\n\
             |---|---|---|---|---|---|---|---|\n",
        );
        for r in &self.rows {
            out += &format!(
                "| {} | {} | {} | {} | {} | {} | {} | {:.2} |\n",
                r.id,
                r.section,
                cell(r.observation),
                cell(r.book),
                cell(&r.gelcad),
                cell(&r.criterion),
                r.status.word(),
                r.wall_seconds
            );
        }
        out
    }

    /// The table as CSV, one row per observation.
    pub fn csv(&self) -> String {
        let q = |s: &str| format!("\"{}\"", s.replace('"', "\"\""));
        let mut out =
            String::from("id,section,observation,book,gelcad,value,criterion,status,wall_s\n");
        for r in &self.rows {
            out += &format!(
                "{},{},{},{},{},{},{},{},{:.3}\n",
                r.id,
                q(r.section),
                q(r.observation),
                q(r.book),
                q(&r.gelcad),
                crate::num::num(r.value),
                q(&r.criterion),
                r.status.word(),
                r.wall_seconds
            );
        }
        out
    }
}

/// The markers around the scorecard table in docs/VALIDATION.md.
pub const DOC_BEGIN: &str =
    "<!-- scorecard: begin (gelcad scorecard --out DIR --doc docs/VALIDATION.md) -->";
pub const DOC_END: &str = "<!-- scorecard: end -->";

/// `doc` with the text between [`DOC_BEGIN`] and [`DOC_END`] replaced by `table`.
pub fn replace_in_doc(doc: &str, table: &str) -> Result<String, String> {
    let begin = doc
        .find(DOC_BEGIN)
        .ok_or_else(|| format!("no line `{DOC_BEGIN}` to put the table after"))?;
    let after = begin + DOC_BEGIN.len();
    let end = doc[after..]
        .find(DOC_END)
        .map(|k| after + k)
        .ok_or_else(|| format!("no line `{DOC_END}` after the begin marker"))?;
    Ok(format!("{}\n{}{}", &doc[..after], table, &doc[end..]))
}

/// The ids in the table between the markers of `doc`, in order.
pub fn ids_in_doc(doc: &str) -> Vec<String> {
    let Some(begin) = doc.find(DOC_BEGIN) else {
        return Vec::new();
    };
    let rest = &doc[begin + DOC_BEGIN.len()..];
    let rest = &rest[..rest.find(DOC_END).unwrap_or(rest.len())];
    rest.lines()
        .filter_map(|l| l.strip_prefix("| "))
        .filter_map(|l| l.split(" |").next())
        .filter(|id| *id != "id" && !id.starts_with('-'))
        .map(str::to_string)
        .collect()
}
