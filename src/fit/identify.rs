//! Parameter identification (docs/physics.md §2.4, the book's section 3.2): the adsorption a and
//! dissociation d of the law [2.7] from an observed tip time series of a fixed-ended strip
//! under a known field schedule, and the one-point calibration of a alone.
//!
//! The method follows the book, then refines:
//! 1. *d from the relaxation.* With the field off every α decays as e^(−d t) and the kinematic
//!    model's joint angles are linear in α, so the tip angle decays exactly as e^(−d t): a
//!    straight-line fit of ln θ against t over the field-off samples gives d. (From tip x, y
//!    the angle is estimated as twice the chord angle, exact for a circular arc.)
//! 2. *a from the rise.* With d fixed, a is the value whose simulated rise (the kinematic
//!    model on the design's strip and schedule) best matches the samples taken while the
//!    field is on (golden-section search on log a).
//! 3. *Both together.* Gauss–Newton on (a, d) over all samples, started from 1–2; the
//!    uncertainties are the standard errors s·√diag((JᵀJ)⁻¹), s² = SSE/(N − 2).
//!
//! One-point calibration: with d fixed, the map a → coordinate at one time is computed on a
//! grid and inverted (the book's precomputed map; the tip x at 30 s separates values of a best).

use std::path::Path;

use serde::Serialize;

use crate::control::ProgramRunner;
use crate::design::validate::MAX_DURATION;
use crate::design::{LoadedDesign, ModelChoice};
use crate::num::num;
use crate::sim::{Silent, SimError, SimResult};

/// What was observed at each time.
#[derive(Debug, Clone, PartialEq)]
pub enum Observed {
    /// Tip tangent angle, rad (0 at rest, positive toward the anode side).
    TipAngle(Vec<f64>),
    /// Tip position in the bending plane's world coordinates, mm (x along the strip at rest,
    /// y toward the anode side; for designs bending in x–z, the column tip_y is world z is
    /// *not* assumed — give the coordinates the design's `tip_x`, `tip_y` observables use).
    TipXY(Vec<f64>, Vec<f64>),
}

/// A time series read from OBS.csv.
#[derive(Debug, Clone, PartialEq)]
pub struct Observations {
    /// Sample times, s, strictly increasing.
    pub t: Vec<f64>,
    pub observed: Observed,
    /// Where the series came from, for messages and the snippet.
    pub source: String,
}

/// Why a fit could not be made.
#[derive(Debug, thiserror::Error)]
pub enum FitError {
    #[error("{file}:{line}: {message}")]
    Csv {
        file: String,
        line: usize,
        message: String,
    },
    #[error("cannot read {path}: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("--one-point {0}")]
    OnePoint(String),
    #[error("the design cannot be simulated for fitting: {0}")]
    Sim(#[from] SimError),
    #[error("{0}")]
    Data(String),
    #[error(transparent)]
    Design(#[from] crate::design::DesignError),
    /// The fit ran but the observations do not determine the parameters (message: which and
    /// why).
    #[error("the fit did not succeed: {0}")]
    NotIdentifiable(String),
}

impl Observations {
    /// Reads OBS.csv: a header `t,tip_angle` or `t,tip_x,tip_y`, then one sample per line.
    /// Blank lines and lines starting with `#` are skipped.
    pub fn read(path: &Path) -> Result<Observations, FitError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| FitError::Io {
            path: name.clone(),
            source,
        })?;
        Observations::parse(&name, &text)
    }

    /// Parses CSV text (see [`Observations::read`]); `file` names it in errors.
    pub fn parse(file: &str, text: &str) -> Result<Observations, FitError> {
        let err = |line: usize, message: String| FitError::Csv {
            file: file.to_string(),
            line,
            message,
        };
        let mut rows = text
            .lines()
            .enumerate()
            .map(|(k, l)| (k + 1, l.trim()))
            .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
        let (hline, header) = rows.next().ok_or_else(|| {
            err(
                1,
                "empty file: expected a header t,tip_angle or t,tip_x,tip_y".into(),
            )
        })?;
        let cols: Vec<String> = header.split(',').map(|c| c.trim().to_lowercase()).collect();
        let xy = match cols
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>()
            .as_slice()
        {
            ["t", "tip_angle"] => false,
            ["t", "tip_x", "tip_y"] => true,
            _ => {
                return Err(err(
                    hline,
                    format!("header `{header}`: expected `t,tip_angle` or `t,tip_x,tip_y`"),
                ));
            }
        };
        let width = cols.len();
        let (mut t, mut u, mut v) = (Vec::new(), Vec::new(), Vec::new());
        for (line, row) in rows {
            let cells: Vec<&str> = row.split(',').map(str::trim).collect();
            if cells.len() != width {
                return Err(err(
                    line,
                    format!("expected {width} values ({header}), got {}", cells.len()),
                ));
            }
            let mut vals = [0.0; 3];
            for (k, c) in cells.iter().enumerate() {
                let x: f64 = c.parse().map_err(|_| {
                    err(line, format!("`{c}` in column {} is not a number", cols[k]))
                })?;
                if !x.is_finite() {
                    return Err(err(line, format!("{} = {c} is not finite", cols[k])));
                }
                vals[k] = x;
            }
            if let Some(&last) = t.last() {
                if vals[0] <= last {
                    return Err(err(
                        line,
                        format!(
                            "times must increase: t = {} after t = {}",
                            num(vals[0]),
                            num(last)
                        ),
                    ));
                }
            } else if vals[0] < 0.0 {
                return Err(err(
                    line,
                    format!("t = {} s is before the program starts (0 s)", num(vals[0])),
                ));
            }
            if vals[0] > MAX_DURATION {
                return Err(err(
                    line,
                    format!(
                        "t = {} s is after the {MAX_DURATION} s gelcad simulates",
                        cells[0]
                    ),
                ));
            }
            t.push(vals[0]);
            u.push(vals[1]);
            v.push(vals[2]);
        }
        if t.len() < 3 {
            return Err(err(
                hline,
                format!(
                    "need at least 3 samples to fit two parameters, got {}",
                    t.len()
                ),
            ));
        }
        Ok(Observations {
            t,
            observed: if xy {
                Observed::TipXY(u, v)
            } else {
                Observed::TipAngle(u)
            },
            source: file.to_string(),
        })
    }

    fn len(&self) -> usize {
        self.t.len()
    }
}

/// Which coordinate a one-point observation gives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Coordinate {
    TipX,
    TipY,
    TipAngle,
}

impl Coordinate {
    fn series(self) -> &'static str {
        match self {
            Coordinate::TipX => "tip_x",
            Coordinate::TipY => "tip_y",
            Coordinate::TipAngle => "tip_angle",
        }
    }
}

/// One observed coordinate at one time, `x@30=12.3` on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct OnePoint {
    pub coordinate: Coordinate,
    pub time: f64,
    pub value: f64,
}

impl OnePoint {
    /// Parses `C@T=V` with C one of x, y, angle (or tip_x, tip_y, tip_angle), T in s, V in mm
    /// (rad for the angle).
    pub fn parse(s: &str) -> Result<OnePoint, FitError> {
        let example = "x@30=12.3";
        let (c, time, value) =
            super::calibrate::split_observation(s, example).map_err(FitError::OnePoint)?;
        let coordinate = match c {
            "x" | "tip_x" => Coordinate::TipX,
            "y" | "tip_y" => Coordinate::TipY,
            "angle" | "tip_angle" => Coordinate::TipAngle,
            other => {
                return Err(FitError::OnePoint(format!(
                    "{s}: unknown coordinate `{other}` (x, y or angle); expected e.g. {example}"
                )));
            }
        };
        Ok(OnePoint {
            coordinate,
            time,
            value,
        })
    }
}

/// Options of [`fit`].
#[derive(Debug, Clone, Default)]
pub struct FitOptions {
    /// Calibrate a alone from one observation, d held at the design's value.
    pub one_point: Option<OnePoint>,
}

/// The identified parameters, serialisable as `fit.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FitReport {
    /// "relaxation+rise" or "one-point".
    pub method: String,
    pub design: String,
    pub observations: String,
    pub samples: usize,
    /// a, per s per mA/mm².
    pub adsorption: f64,
    /// Standard error of a (one-point: the change of a per 1 % of the observed value).
    pub adsorption_uncertainty: f64,
    /// d, 1/s.
    pub dissociation: f64,
    /// Standard error of d (0 when d was held fixed).
    pub dissociation_uncertainty: f64,
    /// ln 2 / d, s.
    pub half_life: f64,
    /// Root-mean-square residual of the final fit (rad or mm).
    pub residual_rms: f64,
    /// The step estimates before the joint refinement: d from the relaxation, a from the rise.
    pub initial_dissociation: Option<f64>,
    pub initial_adsorption: Option<f64>,
    /// A `[material]` table to paste into a design.
    pub material_snippet: String,
    pub notes: Vec<String>,
}

/// d = ln 2 / T½ (docs/physics.md §2.2).
pub fn dissociation_from_half_life(half_life: f64) -> f64 {
    std::f64::consts::LN_2 / half_life
}

/// The embedded identification scene, used when `fit` is given no design.
pub fn default_design() -> Result<LoadedDesign, FitError> {
    crate::design::load_bytes(
        "<embedded beam-identify.toml>",
        include_str!("../../designs/beam-identify.toml").as_bytes(),
        &[],
    )
    .map_err(FitError::from)
}

/// Runs the design's kinematic scene with a and d replaced, to at least `until` s.
fn simulate_with(base: &LoadedDesign, a: f64, d: f64, until: f64) -> Result<SimResult, FitError> {
    let mut loaded = base.clone();
    loaded.material.adsorption = a;
    loaded.material.dissociation = d;
    let runner = ProgramRunner::new(&loaded.design)
        .map_err(|e| FitError::Data(format!("design program: {e}")))?;
    if runner.end_time() < until {
        loaded.design.simulate.duration = Some(until);
    }
    // The identification is the multi-link model's, whatever the scene would choose.
    loaded.design.simulate.model = ModelChoice::Kinematic;
    Ok(crate::sim::simulate(&loaded, None, &Silent)?)
}

/// Linear interpolation of `series` (sampled at `times`) at `t`.
fn sample(times: &[f64], series: &[f64], t: f64) -> f64 {
    let k = times.partition_point(|x| *x < t);
    if k == 0 {
        return series[0];
    }
    if k >= times.len() {
        return series[series.len() - 1];
    }
    let (t0, t1) = (times[k - 1], times[k]);
    let f = if t1 > t0 { (t - t0) / (t1 - t0) } else { 1.0 };
    series[k - 1] * (1.0 - f) + series[k] * f
}

/// Model minus observation at every sample (angles, or x then y).
fn residuals(obs: &Observations, r: &SimResult) -> Vec<f64> {
    let pick = |name: &str, t: f64| sample(&r.times, &r.series[name], t);
    match &obs.observed {
        Observed::TipAngle(th) => obs
            .t
            .iter()
            .zip(th)
            .map(|(t, v)| pick("tip_angle", *t) - v)
            .collect(),
        Observed::TipXY(x, y) => {
            let mut out: Vec<f64> = obs
                .t
                .iter()
                .zip(x)
                .map(|(t, v)| pick("tip_x", *t) - v)
                .collect();
            out.extend(obs.t.iter().zip(y).map(|(t, v)| pick("tip_y", *t) - v));
            out
        }
    }
}

fn sse(r: &[f64]) -> f64 {
    r.iter().map(|x| x * x).sum()
}

/// Identifies a and d from `obs` under the field schedule of `design` (default: the embedded
/// beam-identify scene), or a alone with `options.one_point`.
pub fn fit(
    obs: &Observations,
    design: Option<&LoadedDesign>,
    options: &FitOptions,
) -> Result<FitReport, FitError> {
    let default;
    let design = match design {
        Some(d) => d,
        None => {
            default = default_design()?;
            &default
        }
    };
    if let Some(point) = options.one_point {
        return fit_one_point(point, design);
    }
    let end = *obs.t.last().unwrap_or(&0.0);
    let mut notes = Vec::new();

    // The schedule: when is the field on? Read from a reference run of the design.
    let reference = simulate_with(
        design,
        design.material.adsorption,
        design.material.dissociation,
        end,
    )?;
    let drive = &reference.series["current_density"];
    let last_on = reference
        .times
        .iter()
        .zip(drive)
        .filter(|(_, i)| **i != 0.0)
        .map(|(t, _)| *t)
        .fold(f64::NEG_INFINITY, f64::max);

    // 1. d from the relaxation: ln θ linear in t after the field is off.
    let angle_of = |k: usize| match &obs.observed {
        Observed::TipAngle(th) => th[k],
        Observed::TipXY(x, y) => {
            let r = design_root_offset(&reference);
            2.0 * (y[k] - r[1]).atan2(x[k] - r[0])
        }
    };
    let peak = (0..obs.len())
        .map(|k| angle_of(k).abs())
        .fold(0.0, f64::max);
    let relax: Vec<(f64, f64)> = (0..obs.len())
        .filter(|&k| obs.t[k] > last_on)
        .map(|k| (obs.t[k], angle_of(k)))
        .filter(|(_, th)| th.abs() > 0.1 * peak && th.abs() > 0.0)
        .map(|(t, th)| (t, th.abs().ln()))
        .collect();
    let initial_d = if relax.len() >= 3 {
        let slope = regression_slope(&relax);
        (-slope > 0.0).then_some(-slope)
    } else {
        None
    };
    let d0 = match initial_d {
        Some(d) => d,
        None => {
            notes.push(format!(
                "no usable relaxation with the field off (samples after t = {last_on} s above 10 % \
                 of the peak): d started from the design's {:.3e} /s",
                design.material.dissociation
            ));
            design.material.dissociation
        }
    };

    // 2. a from the rise, d fixed at d0.
    let rise_idx: Vec<usize> = (0..obs.len()).filter(|&k| obs.t[k] <= last_on).collect();
    let subset = |idx: &[usize]| subset_of(obs, idx);
    let rise_obs = if rise_idx.len() >= 2 {
        subset(&rise_idx)
    } else {
        obs.clone()
    };
    let cost_a = |log_a: f64| -> f64 {
        match simulate_with(design, log_a.exp(), d0, end) {
            Ok(r) => sse(&residuals(&rise_obs, &r)),
            Err(_) => f64::INFINITY,
        }
    };
    let log_a0 = golden_section(cost_a, 1e-4f64.ln(), 1.0f64.ln(), 40);
    let a0 = log_a0.exp();

    // 3. Gauss–Newton on (a, d) over all samples, in relative coordinates.
    let mut p = [a0, d0.max(1e-7)];
    let mut cost = sse(&residuals(obs, &simulate_with(design, p[0], p[1], end)?));
    let mut jac = Vec::new();
    for _ in 0..30 {
        let r0 = residuals(obs, &simulate_with(design, p[0], p[1], end)?);
        jac.clear();
        for k in 0..2 {
            let mut q = p;
            let h = 1e-4 * p[k];
            q[k] += h;
            let rk = residuals(obs, &simulate_with(design, q[0], q[1], end)?);
            jac.push(
                rk.iter()
                    .zip(&r0)
                    .map(|(a, b)| (a - b) / h)
                    .collect::<Vec<f64>>(),
            );
        }
        let (jtj, jtr) = normal_equations(&jac, &r0);
        let Some(step) = solve2(jtj, jtr) else { break };
        // Damped: halve the step until the cost falls and d stays ≥ 0.
        let mut lambda = 1.0;
        let mut improved = false;
        for _ in 0..20 {
            let q = [p[0] - lambda * step[0], p[1] - lambda * step[1]];
            if q[0] > 0.0 && q[1] >= 0.0 {
                let c = sse(&residuals(obs, &simulate_with(design, q[0], q[1], end)?));
                if c < cost {
                    p = q;
                    cost = c;
                    improved = true;
                    break;
                }
            }
            lambda *= 0.5;
        }
        let rel = (lambda * step[0] / p[0])
            .abs()
            .max((lambda * step[1] / p[1].max(1e-12)).abs());
        if !improved || rel < 1e-7 {
            break;
        }
    }
    let n = residuals(obs, &simulate_with(design, p[0], p[1], end)?).len();
    let dof = (n as f64 - 2.0).max(1.0);
    let s2 = cost / dof;
    let (jtj, _) = normal_equations(&jac, &vec![0.0; n]);
    if let Some(why) = unidentifiable(&jac, p, n) {
        return Err(FitError::NotIdentifiable(why));
    }
    let (sa, sd) = match invert2(jtj) {
        Some(inv) => ((s2 * inv[0][0]).sqrt(), (s2 * inv[1][1]).sqrt()),
        None => {
            return Err(FitError::NotIdentifiable(
                "the observations do not determine a and d separately (the fit's normal \
                 matrix is singular); observe the rise with the field on and the relaxation \
                 after it, or fit a alone with --one-point"
                    .into(),
            ));
        }
    };
    let (sa, sd) = (finite_or(sa, 0.0), finite_or(sd, 0.0));
    Ok(FitReport {
        method: "relaxation+rise".into(),
        design: design.design.name.clone(),
        observations: obs.source.clone(),
        samples: obs.len(),
        adsorption: p[0],
        adsorption_uncertainty: sa,
        dissociation: p[1],
        dissociation_uncertainty: sd,
        half_life: std::f64::consts::LN_2 / p[1],
        residual_rms: (cost / n as f64).sqrt(),
        initial_dissociation: initial_d,
        initial_adsorption: Some(a0),
        material_snippet: snippet(p[0], sa, p[1], Some(sd), &obs.source),
        notes,
    })
}

/// Why the fitted (a, d) are not determined by the observations, if they are not: the RMS
/// change of the observed series per 1 % change of each parameter (the Jacobian's columns at
/// the fit, `jac[k]` per unit of parameter `k`, over `n` samples), and the angle between them.
fn unidentifiable(jac: &[Vec<f64>], p: [f64; 2], n: usize) -> Option<String> {
    const NAMES: [&str; 2] = ["a (material.adsorption)", "d (material.dissociation)"];
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let per_percent: Vec<f64> = (0..2)
        .map(|k| {
            jac.get(k).map_or(0.0, |c| {
                0.01 * p[k].abs() * norm(c) / (n.max(1) as f64).sqrt()
            })
        })
        .collect();
    let largest = per_percent[0].max(per_percent[1]);
    let moves = |k: usize| {
        format!(
            "a 1 % change of {} moves the observed series by {:.1e} RMS",
            NAMES[k].split(' ').next().unwrap_or(""),
            per_percent[k]
        )
    };
    // Below 1e-12 (rad or mm) nothing depends on the parameter: the observations end before
    // the field acts, or the field never acts.
    if largest.is_nan() || largest <= 1e-12 {
        return Some(format!(
            "neither a nor d is determined: the observed series does not depend on them ({}; \
             {}). Are the observations taken while the design's program drives the gel (the \
             field on before the last sample)?",
            moves(0),
            moves(1)
        ));
    }
    for k in 0..2 {
        if per_percent[k].is_nan() || per_percent[k] <= 1e-8 * largest {
            let hint = if k == 1 {
                "observe the relaxation after the field is switched off, or fit a alone with \
                 --one-point (d held at the design's value)"
            } else {
                "observe the rise while the field is on"
            };
            return Some(format!(
                "{} is not determined: the observed series does not depend on it ({}, against \
                 {:.1e} for the other); {hint}",
                NAMES[k],
                moves(k),
                largest
            ));
        }
    }
    let (a, d) = (&jac[0], &jac[1]);
    let cos = a.iter().zip(d).map(|(x, y)| x * y).sum::<f64>() / (norm(a) * norm(d));
    if 1.0 - cos.abs() < 1e-10 {
        return Some(format!(
            "a and d are not determined separately: they change the observed series the same \
             way (correlation {cos:.12}), so only a combination of them is; observe both the \
             rise with the field on and the relaxation after it, or fit a alone with --one-point"
        ));
    }
    None
}

fn finite_or(x: f64, y: f64) -> f64 {
    if x.is_finite() { x } else { y }
}

/// The clamp edge (root) of the reference run's strip, from its first snapshot.
fn design_root_offset(r: &SimResult) -> [f64; 3] {
    r.snapshots
        .first()
        .and_then(|s| s.points.first().copied())
        .unwrap_or([0.0; 3])
}

fn subset_of(obs: &Observations, idx: &[usize]) -> Observations {
    let pick = |v: &[f64]| idx.iter().map(|&k| v[k]).collect::<Vec<f64>>();
    Observations {
        t: pick(&obs.t),
        observed: match &obs.observed {
            Observed::TipAngle(th) => Observed::TipAngle(pick(th)),
            Observed::TipXY(x, y) => Observed::TipXY(pick(x), pick(y)),
        },
        source: obs.source.clone(),
    }
}

/// Least-squares slope of y against x.
fn regression_slope(pts: &[(f64, f64)]) -> f64 {
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    sxy / sxx
}

/// Minimiser of a unimodal `f` on [lo, hi] by golden-section search.
fn golden_section(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64, iterations: usize) -> f64 {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let mut x1 = hi - g * (hi - lo);
    let mut x2 = lo + g * (hi - lo);
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..iterations {
        if f1 < f2 {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - g * (hi - lo);
            f1 = f(x1);
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + g * (hi - lo);
            f2 = f(x2);
        }
    }
    0.5 * (lo + hi)
}

fn normal_equations(jac: &[Vec<f64>], r: &[f64]) -> ([[f64; 2]; 2], [f64; 2]) {
    let mut jtj = [[0.0; 2]; 2];
    let mut jtr = [0.0; 2];
    if jac.len() < 2 {
        return (jtj, jtr);
    }
    for i in 0..2 {
        for j in 0..2 {
            jtj[i][j] = jac[i].iter().zip(&jac[j]).map(|(a, b)| a * b).sum();
        }
        jtr[i] = jac[i].iter().zip(r).map(|(a, b)| a * b).sum();
    }
    (jtj, jtr)
}

fn invert2(m: [[f64; 2]; 2]) -> Option<[[f64; 2]; 2]> {
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    if !(det.is_finite() && det.abs() > 1e-300) {
        return None;
    }
    Some([
        [m[1][1] / det, -m[0][1] / det],
        [-m[1][0] / det, m[0][0] / det],
    ])
}

fn solve2(m: [[f64; 2]; 2], b: [f64; 2]) -> Option<[f64; 2]> {
    let inv = invert2(m)?;
    Some([
        inv[0][0] * b[0] + inv[0][1] * b[1],
        inv[1][0] * b[0] + inv[1][1] * b[1],
    ])
}

/// The `[material]` table for the estimates.
fn snippet(a: f64, sa: f64, d: f64, sd: Option<f64>, source: &str) -> String {
    let d_note = match sd {
        Some(sd) if sd > 0.0 => format!(
            "± {sd:.1e} /s; half-life {:.0} s",
            std::f64::consts::LN_2 / d
        ),
        _ => format!("held fixed; half-life {:.0} s", std::f64::consts::LN_2 / d),
    };
    format!(
        "[material]\n\
         adsorption = {a:.4e}     # ± {sa:.1e} per s per mA/mm² (gelcad fit of {source})\n\
         dissociation = {d:.4e}   # {d_note}\n"
    )
}

/// One-point calibration (docs/physics.md §2.4): a from one coordinate at one time, d fixed at the
/// design's value.
pub fn fit_one_point(point: OnePoint, design: &LoadedDesign) -> Result<FitReport, FitError> {
    let d = design.material.dissociation;
    let coord = |a: f64| -> Result<f64, FitError> {
        let r = simulate_with(design, a, d, point.time)?;
        Ok(sample(
            &r.times,
            &r.series[point.coordinate.series()],
            point.time,
        ))
    };
    // The precomputed map a → coordinate, log-spaced over 1e-3 … 0.3 (the book's range of
    // interest, docs/physics.md §7), then bisection inside the bracket nearest the design's a.
    let grid: Vec<f64> = (0..=60)
        .map(|k| 1e-3 * 300f64.powf(k as f64 / 60.0))
        .collect();
    let vals: Vec<f64> = grid.iter().map(|&a| coord(a)).collect::<Result<_, _>>()?;
    let mut brackets: Vec<usize> = (0..grid.len() - 1)
        .filter(|&k| (vals[k] - point.value) * (vals[k + 1] - point.value) <= 0.0)
        .collect();
    if brackets.is_empty() {
        let (lo, hi) = vals
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                (l.min(*v), h.max(*v))
            });
        return Err(FitError::OnePoint(format!(
            "{} = {} at {} s is out of reach: for a in 1e-3…0.3 the model gives {lo:.3}…{hi:.3}",
            point.coordinate.series(),
            num(point.value),
            num(point.time)
        )));
    }
    let preset = design.material.adsorption;
    brackets.sort_by(|&i, &j| {
        let di = (grid[i].ln() - preset.ln()).abs();
        let dj = (grid[j].ln() - preset.ln()).abs();
        di.total_cmp(&dj)
    });
    let k = brackets[0];
    let (mut lo, mut hi) = (grid[k], grid[k + 1]);
    let mut flo = vals[k] - point.value;
    for _ in 0..50 {
        let mid = (lo * hi).sqrt();
        let fm = coord(mid)? - point.value;
        if fm * flo <= 0.0 {
            hi = mid;
        } else {
            lo = mid;
            flo = fm;
        }
    }
    let a = (lo * hi).sqrt();
    // Sensitivity: how far a moves per 1 % change of the observed value.
    let h = 1e-3 * a;
    let slope = (coord(a + h)? - coord(a - h)?) / (2.0 * h);
    let per_percent = (0.01 * point.value / slope).abs();
    let mut notes = vec![format!(
        "d held at {d:.3e} /s (the design's); d{}/da = {slope:.3} at the solution",
        point.coordinate.series()
    )];
    if brackets.len() > 1 {
        notes.push(format!(
            "{} values of a reproduce this observation; the one nearest the design's a = {preset:.3e} was taken",
            brackets.len()
        ));
    }
    Ok(FitReport {
        method: "one-point".into(),
        design: design.design.name.clone(),
        observations: format!(
            "{}@{}={}",
            point.coordinate.series(),
            point.time,
            point.value
        ),
        samples: 1,
        adsorption: a,
        adsorption_uncertainty: per_percent,
        dissociation: d,
        dissociation_uncertainty: 0.0,
        half_life: std::f64::consts::LN_2 / d,
        residual_rms: (coord(a)? - point.value).abs(),
        initial_dissociation: None,
        initial_adsorption: None,
        material_snippet: snippet(a, per_percent, d, None, "one point"),
        notes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_errors_name_the_line() {
        let e = Observations::parse("o.csv", "t,tip_angle\n0,0\n1,0.1,3\n").unwrap_err();
        assert_eq!(
            e.to_string(),
            "o.csv:3: expected 2 values (t,tip_angle), got 3"
        );
        let e = Observations::parse("o.csv", "t,tip_angle\n0,0\n\n1,abc\n").unwrap_err();
        assert!(e.to_string().starts_with("o.csv:4: `abc`"), "{e}");
        let e = Observations::parse("o.csv", "time,angle\n").unwrap_err();
        assert!(e.to_string().contains("expected `t,tip_angle`"), "{e}");
        let e = Observations::parse("o.csv", "t,tip_x,tip_y\n0,1,2\n0,1,2\n").unwrap_err();
        assert!(
            e.to_string().contains("o.csv:3: times must increase"),
            "{e}"
        );
        let e = Observations::parse("o.csv", "t,tip_angle\n0,nan\n").unwrap_err();
        assert!(e.to_string().contains("not finite"), "{e}");
        let ok =
            Observations::parse("o.csv", "# c\nt, tip_x, tip_y\n0,16,0\n1,15,1\n2,14,2\n").unwrap();
        assert_eq!(ok.t, vec![0.0, 1.0, 2.0]);
    }

    #[test]
    fn one_point_parses() {
        let p = OnePoint::parse("x@30=12.3").unwrap();
        assert_eq!(p.coordinate, Coordinate::TipX);
        assert_eq!((p.time, p.value), (30.0, 12.3));
        assert!(OnePoint::parse("z@30=1").is_err());
        assert!(OnePoint::parse("x30=1").is_err());
        assert!(OnePoint::parse("x@-1=1").is_err());
    }
}
