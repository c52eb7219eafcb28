//! Parameter studies (`gelcad sweep --grid`): a design run over the cells of one or two of its
//! numbers, in parallel, each cell kept on disk as it finishes so that an interrupted study
//! resumes where it stopped, then scored by an expression over the observables, tabulated
//! (`sweep.csv`) and mapped (`heatmap.png`, with the criterion's boundary).
//!
//! The table and the map are made from the cells as read back from their files, in cell order,
//! so they are the same bytes whatever the thread count and whether a cell ran now or before.

pub mod cells;
pub mod grid;
pub mod score;
pub mod search;

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::design::LoadedDesign;
use crate::output::Artifacts;
use crate::report::csv_field;
use cells::CellRecord;
use grid::Grid;
use score::{Observed, Score, ScoreValue};

/// A study ready to run: the grid, one loaded design per cell (in `Grid::cells` order) and
/// what makes each cell what it is.
pub struct Study {
    pub grid: Grid,
    pub designs: Vec<LoadedDesign>,
    pub fingerprints: Vec<String>,
    /// The fingerprint of the base design and the study's fixed `--set` arguments.
    pub base_fingerprint: String,
    pub score: Option<Score>,
    /// Cells scoring at least this pass (a numeric score's criterion).
    pub boundary: Option<f64>,
}

/// `DIR/sweep.json`: which study the cells in DIR belong to.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    pub design: String,
    pub fingerprint: String,
    pub axes: Vec<ManifestAxis>,
    pub cells: usize,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ManifestAxis {
    pub path: String,
    pub values: Vec<String>,
}

/// How a study run went.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// Every cell, in cell order.
    pub cells: Vec<CellRecord>,
    /// Cells run now (the others were on disk already).
    pub ran: usize,
}

/// Each cell's score, in cell order: `None` without a `--score`, an error for a failed run or
/// score.
pub type Scores = Vec<Option<Result<ScoreValue, String>>>;

/// Called as each cell finishes: (cells finished so far this run, cells to run, the cell).
pub type Finished<'a> = dyn Fn(usize, usize, &CellRecord) + Sync + 'a;

impl Study {
    pub fn manifest(&self) -> Manifest {
        Manifest {
            design: self
                .designs
                .first()
                .map(|d| d.source.clone())
                .unwrap_or_default(),
            fingerprint: self.base_fingerprint.clone(),
            axes: self
                .grid
                .axes
                .iter()
                .map(|a| ManifestAxis {
                    path: a.path.clone(),
                    values: a.values.clone(),
                })
                .collect(),
            cells: self.grid.len(),
        }
    }

    /// Refuses a score that reads an observable the cells' model does not record (the
    /// kinematic model has six), before anything runs.
    pub fn check_score(&self) -> Result<(), String> {
        let Some(score) = &self.score else {
            return Ok(());
        };
        for d in &self.designs {
            let (model, _) = crate::sim::choose_model(&d.design);
            if model == crate::sim::ModelKind::Kinematic {
                if let Some(name) = score
                    .observables()
                    .into_iter()
                    .find(|n| !crate::body::kinematic::OBSERVABLES.contains(&n.as_str()))
                {
                    return Err(format!(
                        "--score {}: `{name}` is not computed by the kinematic model this \
                         scene runs on (it records {})",
                        score.text,
                        crate::body::kinematic::OBSERVABLES.join(", ")
                    ));
                }
            }
        }
        Ok(())
    }

    /// Refuses a folder that holds another study's cells (its `sweep.json` names another
    /// design, `--set` or grid): mixing them would tabulate cells this study never ran.
    pub fn check_dir(&self, dir: &Path) -> Result<(), String> {
        let Ok(bytes) = std::fs::read(dir.join("sweep.json")) else {
            return Ok(());
        };
        // The design is named by its fingerprint (its bytes), not by the path it was given as:
        // a rerun from another folder is the same study.
        let now = self.manifest();
        match serde_json::from_slice::<Manifest>(&bytes) {
            Ok(old)
                if (&old.fingerprint, &old.axes, old.cells)
                    == (&now.fingerprint, &now.axes, now.cells) =>
            {
                Ok(())
            }
            _ => Err(format!(
                "{} holds the cells of another sweep (its design, --set or grid differ): give \
                 another --out, or remove {} and {} to start again",
                dir.display(),
                dir.join("sweep.json").display(),
                dir.join("cells").display()
            )),
        }
    }

    /// Runs every cell not yet finished in `dir` (on `jobs` threads, or all cores), writing
    /// each as it finishes, and returns all cells. Fails only when a cell cannot be written or
    /// `dir` holds another study's cells; a failed run is a cell with its error.
    pub fn run(
        &self,
        dir: &Path,
        jobs: Option<usize>,
        finished: &Finished<'_>,
    ) -> Result<Outcome, String> {
        use rayon::prelude::*;
        self.check_dir(dir)?;
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
        let mut bytes = serde_json::to_vec_pretty(&self.manifest()).map_err(|e| e.to_string())?;
        bytes.push(b'\n');
        crate::output::write_atomic(&dir.join("sweep.json"), &bytes).map_err(|e| e.to_string())?;
        let cells = self.grid.cells();
        let mut done: Vec<Option<CellRecord>> = cells
            .iter()
            .map(|c| {
                cells::read_cell(dir, c.index, &self.fingerprints[c.index])
                    .filter(|r| r.error.is_none())
            })
            .collect();
        let pending: Vec<usize> = (0..cells.len()).filter(|&k| done[k].is_none()).collect();
        let total = pending.len();
        let count = std::sync::atomic::AtomicUsize::new(0);
        let fields = crate::field::FieldCache::new();
        let run_one = |k: usize| -> Result<CellRecord, String> {
            let set = self.grid.overrides(&cells[k]);
            let fp = self.fingerprints[k].clone();
            let record =
                match crate::sim::simulate_shared(&self.designs[k], &fields, &crate::sim::Silent) {
                    Ok(r) => CellRecord::from_result(k, set, fp, &r),
                    Err(e) => CellRecord::failed(k, set, fp, e.to_string()),
                };
            let record = cells::write_cell(dir, &record)?;
            let n = count.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            finished(n, total, &record);
            Ok(record)
        };
        let fresh: Vec<Result<CellRecord, String>> = match jobs {
            Some(j) => rayon::ThreadPoolBuilder::new()
                .num_threads(j)
                .build()
                .map_err(|e| format!("--jobs {j}: {e}"))?
                .install(|| pending.par_iter().map(|&k| run_one(k)).collect()),
            None => pending.par_iter().map(|&k| run_one(k)).collect(),
        };
        for (k, r) in pending.iter().zip(fresh) {
            done[*k] = Some(r?);
        }
        Ok(Outcome {
            cells: done.into_iter().flatten().collect(),
            ran: total,
        })
    }

    /// Each cell's score (`None` without a score; an error for a failed run or score): computed
    /// once, and read by [`table`](Self::table), [`summary`](Self::summary) and
    /// [`files`](Self::files).
    pub fn scores(&self, cells: &[CellRecord]) -> Scores {
        cells
            .iter()
            .map(|c| {
                let score = self.score.as_ref()?;
                Some(match &c.error {
                    Some(e) => Err(format!("run failed: {e}")),
                    None => score.evaluate(&Observed {
                        times: &c.times,
                        series: &c.series,
                    }),
                })
            })
            .collect()
    }

    /// Which side of the criterion a score is on: a comparison's own verdict, or a number
    /// against `boundary`.
    pub fn passes(&self, s: ScoreValue) -> Option<bool> {
        match (s, self.boundary) {
            (ScoreValue::Pass(b), _) => Some(b),
            (ScoreValue::Number(x), Some(b)) => Some(x >= b),
            (ScoreValue::Number(_), None) => None,
        }
    }

    /// `sweep.csv`: one row per cell — its values, score, verdict, model, every final value
    /// and the error of a failed run or score.
    pub fn table(&self, cells: &[CellRecord], scores: &Scores) -> String {
        let mut keys: Vec<&String> = cells.iter().flat_map(|c| c.final_values.keys()).collect();
        keys.sort();
        keys.dedup();
        let mut out = String::from("cell");
        for a in &self.grid.axes {
            out.push(',');
            out.push_str(&csv_field(&a.path));
        }
        if self.score.is_some() {
            out.push_str(",score,pass");
        }
        out.push_str(",model");
        for k in &keys {
            out.push(',');
            out.push_str(k);
        }
        out.push_str(",error\n");
        let grid_cells = self.grid.cells();
        for (c, s) in cells.iter().zip(scores) {
            out.push_str(&c.index.to_string());
            for (a, &k) in self.grid.axes.iter().zip(&grid_cells[c.index].at) {
                out.push(',');
                out.push_str(&csv_field(&a.values[k]));
            }
            let mut error = c.error.clone();
            if let Some(s) = s {
                match s {
                    Ok(v) => {
                        let pass = self.passes(*v).map(|b| b.to_string()).unwrap_or_default();
                        out.push_str(&format!(",{},{pass}", v.text()));
                    }
                    Err(e) => {
                        out.push_str(",,");
                        error.get_or_insert_with(|| e.clone());
                    }
                }
            }
            out.push(',');
            out.push_str(&c.model);
            for k in &keys {
                out.push(',');
                if let Some(v) = c.final_values.get(*k) {
                    out.push_str(&v.to_string());
                }
            }
            out.push(',');
            out.push_str(&csv_field(error.as_deref().unwrap_or("")));
            out.push('\n');
        }
        out
    }

    /// The score on the terminal: a matrix (first axis down, second across) or a column.
    pub fn summary(&self, scores: &Scores) -> Option<String> {
        let score = self.score.as_ref()?;
        let text = |k: usize| match &scores[k] {
            Some(Ok(v)) => match v {
                ScoreValue::Pass(b) => if *b { "pass" } else { "-" }.to_string(),
                ScoreValue::Number(x) => format!("{:.3}", crate::num::num(*x)),
            },
            _ => "error".into(),
        };
        let axes = &self.grid.axes;
        let mut out = format!("score: {}\n", score.text);
        if axes.len() == 1 {
            let w = axes[0].values.iter().map(String::len).max().unwrap_or(0);
            for (k, v) in axes[0].values.iter().enumerate() {
                out.push_str(&format!("  {} = {v:>w$}  {}\n", axes[0].path, text(k)));
            }
            return Some(out);
        }
        let ny = axes[1].values.len();
        let wl = axes[0].values.iter().map(String::len).max().unwrap_or(0);
        let cols: Vec<usize> = (0..ny)
            .map(|j| {
                (0..axes[0].values.len())
                    .map(|i| text(i * ny + j).len())
                    .chain([axes[1].values[j].len()])
                    .max()
                    .unwrap_or(1)
            })
            .collect();
        out.push_str(&format!(
            "  rows: {}, columns: {}\n  {:wl$}",
            axes[0].path, axes[1].path, ""
        ));
        for (j, v) in axes[1].values.iter().enumerate() {
            out.push_str(&format!(" {v:>w$}", w = cols[j]));
        }
        out.push('\n');
        for (i, v) in axes[0].values.iter().enumerate() {
            out.push_str(&format!("  {v:>wl$}"));
            for (j, w) in cols.iter().enumerate() {
                out.push_str(&format!(" {:>w$}", text(i * ny + j)));
            }
            out.push('\n');
        }
        Some(out)
    }

    /// `sweep.csv`, and with a score `heatmap.png`.
    pub fn files(&self, cells: &[CellRecord], scores: &Scores) -> Result<Artifacts, String> {
        let mut files = Artifacts::new();
        files.add("sweep.csv", self.table(cells, scores).into_bytes());
        if let Some(score) = &self.score {
            let values: Vec<Option<f64>> = scores
                .iter()
                .map(|s| s.as_ref().and_then(|s| s.as_ref().ok()).map(|v| v.number()))
                .collect();
            let side: Vec<Option<bool>> = scores
                .iter()
                .map(|s| {
                    s.as_ref()
                        .and_then(|s| s.as_ref().ok())
                        .and_then(|v| self.passes(*v))
                })
                .collect();
            let axes = &self.grid.axes;
            let title = match self.boundary {
                Some(b) => format!("{}  (boundary at {})", score.text, crate::num::num(b)),
                None => score.text.clone(),
            };
            let png = crate::report::plot_heatmap(&crate::report::Heatmap {
                title: &title,
                x_label: &axes[0].path,
                x_ticks: &axes[0].values,
                y_label: axes.get(1).map(|a| a.path.as_str()),
                y_ticks: axes.get(1).map_or(&[][..], |a| &a.values[..]),
                values: &values,
                side: &side,
                pass_fail: scores
                    .iter()
                    .flatten()
                    .flatten()
                    .all(|v| matches!(v, ScoreValue::Pass(_))),
            })?;
            files.add("heatmap.png", png);
        }
        Ok(files)
    }
}
