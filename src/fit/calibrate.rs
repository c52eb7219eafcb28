//! One-point calibration of any positive scalar design parameter: the value of `parameter` for
//! which a scene's observable takes an observed value at an observed time.
//!
//! This is docs/physics.md §2.4's one-observation method (a read off one coordinate at one time through a
//! precomputed map), generalised to any parameter a `--set` path reaches and any model. Its
//! first use is the solution's conductivity, which the book never states (docs/physics.md §2.1): every
//! voltage-driven scene's speed scales with it, and the book's timings (the starfish's centre
//! ~6 mm high after its 40 s preparation, docs/physics.md §6.3) pin it. Each trial is a whole simulation,
//! so the search is a bracket on log(parameter) followed by bisection, ~10 runs; it assumes the
//! observable is monotone in the parameter over the bracket and reports every trial so a user
//! can see whether it was.

use serde::Serialize;

use crate::design::validate::MAX_DURATION;
use crate::design::{DesignError, LoadedDesign, Override};
use crate::field::FieldCache;
use crate::sim::{self, Progress, SeriesError, SimError, SimResult};

/// An observable's value at a time, `center_height@40=6` on the command line.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Target {
    /// A series name of the result (`center_height`, `tip_x`, …).
    pub observable: String,
    /// s.
    pub time: f64,
    pub value: f64,
}

impl Target {
    /// Parses `NAME@T=V`.
    pub fn parse(s: &str) -> Result<Target, String> {
        let (name, time, value) = split_observation(s, "center_height@40=6")?;
        if name.is_empty() {
            return Err(format!(
                "{s}: no observable before `@`; expected e.g. center_height@40=6"
            ));
        }
        Ok(Target {
            observable: name.to_string(),
            time,
            value,
        })
    }

    /// The observable at the target time in `r` (linear between samples).
    pub fn measure(&self, r: &SimResult) -> Result<f64, String> {
        value_at(r, self).map_err(|e| e.to_string())
    }
}

/// Splits an observation `NAME@T=V` into its trimmed name, a time > 0 and a finite value; the
/// errors quote `s` and end with `example`. Shared by `gelcad calibrate --observe` and
/// `gelcad fit --one-point`.
pub fn split_observation<'a>(s: &'a str, example: &str) -> Result<(&'a str, f64, f64), String> {
    let bad = |m: &str| format!("{s}: {m}; expected e.g. {example}");
    let (name, rest) = s.split_once('@').ok_or_else(|| bad("missing `@`"))?;
    let (t, v) = rest.split_once('=').ok_or_else(|| bad("missing `=`"))?;
    let time: f64 = t
        .trim()
        .parse()
        .map_err(|_| bad("the time is not a number"))?;
    let value: f64 = v
        .trim()
        .parse()
        .map_err(|_| bad("the value is not a number"))?;
    if !(time.is_finite() && time > 0.0) {
        return Err(bad("the time must be > 0 s"));
    }
    if time > MAX_DURATION {
        return Err(bad(&format!(
            "the time must be at most {MAX_DURATION} s, the longest run gelcad simulates"
        )));
    }
    if !value.is_finite() {
        return Err(bad("the value must be finite"));
    }
    Ok((name.trim(), time, value))
}

/// One simulation of the search.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Trial {
    pub parameter: f64,
    pub observed: f64,
}

/// The calibrated value and how it was found, serialisable as `calibration.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Calibration {
    pub design: String,
    pub parameter: String,
    pub target: Target,
    /// The design's value before calibration.
    pub start: f64,
    pub value: f64,
    /// The two trials that bracket the target, after bisection.
    pub bracket: [Trial; 2],
    /// d(observable)/d(ln parameter) across the final bracket (NaN if the bracket is one point).
    pub sensitivity: f64,
    /// Relative change of the parameter per 1 % change of the observed value.
    pub relative_change_per_percent: f64,
    /// How many intervals of the map cross the observation (more than one: the observation is
    /// ambiguous, and the crossing nearest the design's value was taken).
    pub crossings: usize,
    /// Crossings skipped because the observable jumps there.
    pub jumps: Vec<String>,
    /// Runs of the map that failed (their messages); such points bracket nothing.
    pub failed_runs: Vec<String>,
    /// Every simulation run, in order: the map, then the bisections.
    pub trials: Vec<Trial>,
    /// A line to paste into a design or give as `--set`.
    pub snippet: String,
}

/// Why a calibration could not be done.
#[derive(Debug, thiserror::Error)]
pub enum CalibrationError {
    /// The design, or a trial's overrides of it, is bad (exit 2).
    #[error(transparent)]
    Design(#[from] DesignError),
    /// The parameter path or the observation does not fit the design (exit 2).
    #[error("{0}")]
    Input(String),
    /// One trial run failed (exit 1).
    #[error("with {parameter} = {value:.4}: {source}")]
    Trial {
        parameter: String,
        value: f64,
        #[source]
        source: SimError,
    },
    /// The run of a scene at the starting values failed (exit 1): nothing to calibrate from.
    #[error("the run of {scene} at the starting values (for {observations}) failed: {source}")]
    Start {
        scene: String,
        observations: String,
        #[source]
        source: SimError,
    },
    /// The runs together did not give a calibration (exit 1).
    #[error("{0}")]
    Run(String),
    /// No value in the search range reproduces the observation.
    #[error("{0}")]
    OutOfReach(String),
}

/// The map: the design's value × 2^(k/2), k = −GRID..=GRID (÷4 … ×4 for GRID = 4), widened
/// to ÷32 … ×32 when no grid interval brackets the observation.
const GRID: i32 = 4;
const WIDE_GRID: i32 = 10;
/// Bisection stops when the bracket is this narrow, relative.
const RELATIVE_WIDTH: f64 = 2e-3;
/// A final bracket whose two observations differ by more than this fraction of the observed
/// value straddles a jump (an event such as a collapse), not a smooth crossing.
const JUMP: f64 = 0.05;

/// Finds `parameter` (a `--set` path to a positive number) such that `target.observable` at
/// `target.time` equals `target.value`. `load` turns extra overrides into a design (the caller
/// adds its own `--set` values and the design file).
///
/// As in docs/physics.md §2.4 a map parameter → observable is computed first (here on a √2 grid around the
/// design's value, since every point is a simulation); each interval where it crosses the
/// observation is refined by bisection on ln p, nearest the design's value first. A crossing
/// that turns out to be a jump is skipped, and the crossings found are listed in the result.
pub fn calibrate(
    load: &dyn Fn(&[Override]) -> Result<LoadedDesign, DesignError>,
    parameter: &str,
    target: &Target,
    progress: &dyn Progress,
) -> Result<Calibration, CalibrationError> {
    let base = load(&[])?;
    let start = current_value(&base, parameter)?;
    let mut trials: Vec<Trial> = Vec::new();
    // Every trial under the same electrodes uses one field (σ as the parameter makes one each).
    let fields = FieldCache::new();
    let mut observe = |p: f64| -> Result<f64, CalibrationError> {
        let r = run(load, parameter, p, target, &fields, progress)?;
        let obs = value_at(&r, target)?;
        trials.push(Trial {
            parameter: p,
            observed: obs,
        });
        Ok(obs - target.value)
    };
    let at = |k: i32| start * 2f64.powf(k as f64 / 2.0);
    // A point of the map whose run fails (e.g. it leaves the adsorption law's range) is kept
    // as NaN — no interval through it brackets anything — and named in the result; a failure
    // inside the chosen bracket stops the calibration.
    let mut failed: Vec<String> = Vec::new();
    let mut point = |p: f64, failed: &mut Vec<String>| -> Result<(f64, f64), CalibrationError> {
        match observe(p) {
            Ok(f) => Ok((p, f)),
            Err(e @ (CalibrationError::Trial { .. } | CalibrationError::Run(_))) => {
                failed.push(e.to_string());
                Ok((p, f64::NAN))
            }
            Err(e) => Err(e),
        }
    };
    let mut map: Vec<(f64, f64)> = Vec::new();
    for k in -GRID..=GRID {
        map.push(point(at(k), &mut failed)?);
    }
    if crossings(&map).is_empty() {
        for k in GRID + 1..=WIDE_GRID {
            map.insert(0, point(at(-k), &mut failed)?);
            map.push(point(at(k), &mut failed)?);
            if !crossings(&map).is_empty() {
                break;
            }
        }
    }
    let mut observe = |p: f64| {
        let mut why = Vec::new();
        let (_, f) = point(p, &mut why)?;
        if f.is_nan() {
            return Err(CalibrationError::Run(format!(
                "inside the bracket: {}",
                why.join("; ")
            )));
        }
        Ok(f)
    };
    let mut brackets = crossings(&map);
    if map.iter().all(|m| m.1.is_nan()) {
        return Err(CalibrationError::Run(format!(
            "every run of the map failed ({parameter} from {:.3e} to {:.3e}); the first: {}",
            map[0].0,
            map[map.len() - 1].0,
            failed[0]
        )));
    }
    if brackets.is_empty() {
        let (lo, hi) = map
            .iter()
            .filter(|m| !m.1.is_nan())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), m| {
                (l.min(m.1), h.max(m.1))
            });
        let failures = if failed.is_empty() {
            String::new()
        } else {
            format!("; {} runs failed, the first: {}", failed.len(), failed[0])
        };
        return Err(CalibrationError::OutOfReach(format!(
            "{} = {} at {} s is out of reach: for {parameter} from {:.3e} to {:.3e} the model \
             gives {:.4} … {:.4}{failures}",
            target.observable,
            crate::num::num(target.value),
            crate::num::num(target.time),
            map[0].0,
            map[map.len() - 1].0,
            lo + target.value,
            hi + target.value
        )));
    }
    // Nearest the design's value first: the calibration is a correction, not a new regime.
    brackets.sort_by(|&i, &j| {
        let d = |k: usize| (map[k].0 * map[k + 1].0).sqrt().ln() - start.ln();
        d(i).abs().total_cmp(&d(j).abs())
    });
    let mut jumps = Vec::new();
    for &k in &brackets {
        let ((mut lo, mut flo), (mut hi, mut fhi)) = (map[k], map[k + 1]);
        while hi / lo - 1.0 > RELATIVE_WIDTH && flo != 0.0 && fhi != 0.0 {
            let mid = (lo * hi).sqrt();
            let f = observe(mid)?;
            if f * flo <= 0.0 {
                (hi, fhi) = (mid, f);
            } else {
                (lo, flo) = (mid, f);
            }
        }
        if (fhi - flo).abs() > JUMP * target.value.abs().max(f64::MIN_POSITIVE) {
            jumps.push(format!(
                "{lo:.4}…{hi:.4} ({:.4} → {:.4})",
                flo + target.value,
                fhi + target.value
            ));
            continue;
        }
        let mut c = finish(
            &base,
            parameter,
            target,
            start,
            (lo, flo),
            (hi, fhi),
            trials,
        );
        c.crossings = brackets.len();
        c.jumps = jumps;
        c.failed_runs = failed;
        return Ok(c);
    }
    Err(CalibrationError::OutOfReach(format!(
        "{} = {} at {} s is crossed only by jumps of the observable (events such as a \
         collapse), not smoothly: {}",
        target.observable,
        crate::num::num(target.value),
        crate::num::num(target.time),
        jumps.join(", ")
    )))
}

/// Indices k where the map changes sign between k and k + 1.
fn crossings(map: &[(f64, f64)]) -> Vec<usize> {
    (0..map.len().saturating_sub(1))
        .filter(|&k| map[k].1 * map[k + 1].1 <= 0.0) // false when either is NaN
        .collect()
}

/// The root of the linear interpolation in ln p across the final bracket.
fn finish(
    base: &LoadedDesign,
    parameter: &str,
    target: &Target,
    start: f64,
    (lo, flo): (f64, f64),
    (hi, fhi): (f64, f64),
    trials: Vec<Trial>,
) -> Calibration {
    let (value, sensitivity) = if hi > lo && fhi != flo {
        let s = (fhi - flo) / (hi / lo).ln();
        ((lo.ln() - flo / s).exp(), s)
    } else {
        (if flo == 0.0 { lo } else { hi }, f64::NAN)
    };
    Calibration {
        design: base.design.name.clone(),
        parameter: parameter.to_string(),
        target: target.clone(),
        start,
        value,
        bracket: [
            Trial {
                parameter: lo,
                observed: target.value + flo,
            },
            Trial {
                parameter: hi,
                observed: target.value + fhi,
            },
        ],
        sensitivity,
        relative_change_per_percent: (0.01 * target.value / sensitivity).abs(),
        crossings: 0,
        jumps: Vec::new(),
        failed_runs: Vec::new(),
        trials,
        snippet: format!("--set {parameter}={value:.4}"),
    }
}

/// Design tables holding `(path, value, comment)` entries, for a `material.toml` to paste:
/// `material.adsorption` goes in `[material]`, tables in the order the entries name them; a
/// path that is no plain table key (an array element) becomes a commented `--set`.
pub(crate) fn design_tables(entries: &[(String, f64, String)]) -> String {
    let mut tables: Vec<(&str, Vec<String>)> = Vec::new();
    let mut loose: Vec<String> = Vec::new();
    for (path, value, comment) in entries {
        let plain = path.split('.').all(|seg| {
            !seg.is_empty() && seg.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        });
        match path.rsplit_once('.') {
            Some((table, key)) if plain => {
                // Seven digits, in a form TOML reads as a float (4.500000e-1).
                let line = format!("{key} = {value:.6e}   # {comment}");
                match tables.iter_mut().find(|(t, _)| *t == table) {
                    Some((_, lines)) => lines.push(line),
                    None => tables.push((table, vec![line])),
                }
            }
            _ => loose.push(format!("# --set {path}={value:.6e}   ({comment})")),
        }
    }
    let mut s = String::new();
    for (table, lines) in tables {
        s.push_str(&format!("\n[{table}]\n"));
        for l in lines {
            s.push_str(&l);
            s.push('\n');
        }
    }
    if !loose.is_empty() {
        s.push_str("\n# Not a table key; give it on the command line:\n");
        for l in loose {
            s.push_str(&l);
            s.push('\n');
        }
    }
    s
}

impl Calibration {
    /// The calibrated value as a design table to paste (`material.toml`), with its provenance
    /// as comments.
    pub fn material_toml(&self, command: Option<&str>) -> String {
        let mut s = format!(
            "# gelcad calibrate: {} from one observation (bracket and bisection on ln p, {} runs).\n",
            self.parameter,
            self.trials.len()
        );
        if let Some(c) = command {
            s.push_str(&format!("# command: {c}\n"));
        }
        s.push_str(&format!(
            "# observation: {} = {} at {} s in {}; a 1 % change of it moves {} by {:.2} %.\n",
            self.target.observable,
            crate::num::num(self.target.value),
            crate::num::num(self.target.time),
            self.design,
            self.parameter,
            100.0 * self.relative_change_per_percent
        ));
        s.push_str(
            "# Replace these keys in a design's tables; a design without the table takes it as \
             it is.\n",
        );
        s.push_str(&design_tables(&[(
            self.parameter.clone(),
            self.value,
            format!("start {}", crate::num::num(self.start)),
        )]));
        s
    }
}

/// The design's value at `parameter`, read from the resolved design.
pub(crate) fn current_value(
    loaded: &LoadedDesign,
    parameter: &str,
) -> Result<f64, CalibrationError> {
    let mut json = serde_json::to_value(&loaded.design)
        .map_err(|e| CalibrationError::Input(format!("cannot read the design: {e}")))?;
    // `[material]` holds only what the file overrides; the preset fills in the rest.
    if let Ok(material) = serde_json::to_value(loaded.material) {
        json["material"] = material;
    }
    let probe = Override::parse(&format!("{parameter}=1"))
        .map_err(|e| CalibrationError::Input(e.to_string()))?;
    let mut node = &json;
    for seg in &probe.path {
        node = match node {
            serde_json::Value::Array(a) => seg.parse::<usize>().ok().and_then(|k| a.get(k)),
            serde_json::Value::Object(o) => o.get(seg),
            _ => None,
        }
        .ok_or_else(|| {
            CalibrationError::Input(format!(
                "{parameter}: no such number in design `{}` (give a path that --set accepts, \
                 e.g. solution.conductivity)",
                loaded.design.name
            ))
        })?;
    }
    match node.as_f64() {
        Some(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(CalibrationError::Input(format!(
            "{parameter} = {node} in design `{}`: calibration needs a positive number",
            loaded.design.name
        ))),
    }
}

/// One trial: the design with `parameter = p`, simulated just past the target time.
fn run(
    load: &dyn Fn(&[Override]) -> Result<LoadedDesign, DesignError>,
    parameter: &str,
    p: f64,
    target: &Target,
    fields: &FieldCache,
    progress: &dyn Progress,
) -> Result<SimResult, CalibrationError> {
    let set = |s: String| Override::parse(&s).map_err(CalibrationError::Input);
    let overrides = [
        set(format!("{parameter}={p:e}"))?,
        set(format!("simulate.duration={:e}", target.time))?,
    ];
    let loaded = load(&overrides)?;
    sim::simulate_shared(&loaded, fields, progress).map_err(|source| CalibrationError::Trial {
        parameter: parameter.to_string(),
        value: p,
        source,
    })
}

/// The observable at the target time (linear between samples): a missing observable is bad
/// input, a run that ended early a failed run.
fn value_at(r: &SimResult, target: &Target) -> Result<f64, CalibrationError> {
    r.value_at(&target.observable, target.time)
        .map_err(|e| match e {
            SeriesError::NoSeries { .. } => CalibrationError::Input(e.to_string()),
            SeriesError::Ended { .. } => CalibrationError::Run(e.to_string()),
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn target_parses_and_rejects() {
        let t = Target::parse("center_height@40=6").unwrap();
        assert_eq!(t.observable, "center_height");
        assert_eq!((t.time, t.value), (40.0, 6.0));
        assert!(
            Target::parse("center_height=6")
                .unwrap_err()
                .contains("missing `@`")
        );
        assert!(Target::parse("h@-1=6").unwrap_err().contains("> 0 s"));
        assert!(Target::parse("@4=6").unwrap_err().contains("no observable"));
        assert!(Target::parse("h@4=x").unwrap_err().contains("not a number"));
    }
}
