//! What a joint calibration found, as `calibration.json`, a terminal summary and a
//! `material.toml` to paste: the values, the residuals, the uncertainty and correlation, what
//! the observations do not determine, every step and run.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use serde::Serialize;

use super::{Parameter, Setup, Tolerance};
use crate::fit::calibrate::design_tables;
use crate::fit::least_squares::{self, Determination, Options, Outcome, Purpose, Stop};
use crate::num::num;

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

impl Setup<'_> {
    /// The result at the solution: values, residuals, uncertainty and what is not determined.
    pub(super) fn report(
        &self,
        solution: &least_squares::Solution,
        model: &[f64],
        options: &Options,
        steps: Vec<Step>,
        runs: Vec<Run>,
    ) -> JointCalibration {
        let (parameters, observations, starts) = (self.parameters, self.observations, &self.starts);
        let (scenes, scene_of) = (&self.scenes, &self.scene_of);
        let mut notes = self.notes.clone();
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
            runs_total: runs.len(),
            failed_runs,
            runs,
            notes,
        }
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
    fn percentages_keep_two_digits() {
        let shown: Vec<String> = [0.253, 0.0114, 1.23e-4, 3.1e-7, 0.0]
            .iter()
            .map(|r| percent(*r))
            .collect();
        assert_eq!(shown, ["25 %", "1.1 %", "0.012 %", "3.1e-5 %", "0 %"]);
    }
}
