//! Program execution: which voltage pattern (or uniform current density) is applied at a given
//! time, following the design's `[[program.step]]` list, its `repeat`, each step's `waveform`
//! and `until` event, and `simulate.duration`.
//!
//! Every model steps time the same way:
//!
//! ```text
//! let mut runner = ProgramRunner::new(&design)?;
//! while let Some(t1) = runner.next_time(t, dt) {   // never straddles a scheduled step end
//!     let drive = runner.drive(t, t1);             // waveform averaged over [t, t1]
//!     model.step(&drive, t1 - t);
//!     t = t1;
//!     runner.advance(t, &|name| model.observable(name))?;   // `until` events, step ends
//! }
//! ```
//!
//! Steps end at their `duration` or, earlier, after the first model step at which the watched
//! observable has reached the `until` threshold. Observation therefore happens at the model's
//! time step: an event is late by at most one dt, as in the book's 1 s simulations.

use super::tip::{Plant, TipControl};
use crate::design::{Controller, Design, Electrodes, Step, WaveShape, Waveform};
use crate::num::num;

/// The drive applied over an interval.
#[derive(Debug, Clone, PartialEq)]
pub enum Drive {
    /// Nothing applied: the program has ended (or a step sets zero everywhere).
    Off,
    /// Ideal uniform field: signed current density along the field axis, mA/mm²; positive
    /// means the plate on the +axis side is the anode, so the current flows toward −axis.
    CurrentDensity(f64),
    /// Electrode potentials, V, by 0-based plate index (`Electrodes::plates` order);
    /// `None` is a floating (insulated) electrode.
    Potentials(Vec<Option<f64>>),
}

impl Drive {
    /// The drive times `factor` (a waveform's value, or −1 for the reversed polarity).
    pub fn scaled(&self, factor: f64) -> Drive {
        match self {
            Drive::Off => Drive::Off,
            Drive::CurrentDensity(i) => Drive::CurrentDensity(i * factor),
            Drive::Potentials(v) => {
                Drive::Potentials(v.iter().map(|x| x.map(|x| x * factor)).collect())
            }
        }
    }

    /// The current density vector of a uniform drive along `axis_unit`, mA/mm².
    pub fn uniform_current(&self, axis_unit: [f64; 3]) -> [f64; 3] {
        match self {
            Drive::CurrentDensity(i) => axis_unit.map(|c| -i * c),
            _ => [0.0; 3],
        }
    }
}

/// Why a program cannot be run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProgramError {
    #[error("program.step[{step}]: {message}")]
    Step { step: usize, message: String },
    #[error(
        "program.step[{step}].until watches `{observable}`, which the {model} model does not compute"
    )]
    UnknownObservable {
        step: usize,
        observable: String,
        model: String,
    },
}

/// One step resolved to numbers: its pattern at full amplitude and its timing.
#[derive(Debug, Clone)]
struct ResolvedStep {
    /// The pattern; for an operator that follows the gel, the one at the gel's placed centre
    /// (re-placed each time the step starts).
    pattern: Drive,
    /// The step's operator when it is placed at the gel (`at = "gel"`).
    follows_gel: Option<crate::design::Operator>,
    duration: f64,
    waveform: Option<Waveform>,
    until: Option<(String, Threshold)>,
    controller: Option<Controller>,
}

/// A step ending, as `result.json` lists it: when, which step came next, and why.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Switch {
    /// s.
    pub time: f64,
    /// The step that ended and the one that starts (0-based indices into `program.step`;
    /// `to` is `None` when the program ends).
    pub from: usize,
    pub to: Option<usize>,
    /// `"duration"`, or the `until` event: e.g. `tip_y ≥ 6 (6.031)`.
    pub cause: String,
    /// The electrode an operator following the gel was placed at for the next step.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub placed_at: Option<String>,
    /// A controller step's polarity from here on (+1: the step's pattern, −1: reversed); the
    /// controller's own switches have `to` = `from`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub polarity: Option<i8>,
}

#[derive(Debug, Clone, Copy)]
enum Threshold {
    Above(f64),
    Below(f64),
}

/// Steps through a design's program in time.
#[derive(Debug, Clone)]
pub struct ProgramRunner {
    steps: Vec<ResolvedStep>,
    repeat: u32,
    /// Index into the flattened sequence steps × repeat; `None` once the program has ended.
    active: Option<usize>,
    step_start: f64,
    /// When the run ends, s.
    end_time: f64,
    /// Whether the run ends with the program (no `simulate.duration`).
    ends_with_program: bool,
    /// The active step's pattern as placed when it started.
    current: Drive,
    electrodes: crate::design::Electrodes,
    /// Every step end so far.
    pub switches: Vec<Switch>,
    /// The active step's controller, when it has one.
    control: Option<TipControl>,
    /// Where the active step's operator was placed, when it follows the gel.
    placed: Option<String>,
    /// What the run should say about its program (a controller that missed its goal).
    pub warnings: Vec<String>,
}

/// Times closer than this (relative to the time) are equal: guards step ends against rounding.
const TIME_EPS: f64 = 1e-9;

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= TIME_EPS * a.abs().max(b.abs()).max(1.0)
}

impl ProgramRunner {
    /// Resolves every step of `design.program` (electrode keys, voltages to current density for
    /// uniform fields) and the run's end time.
    pub fn new(design: &Design) -> Result<ProgramRunner, ProgramError> {
        let mut steps = Vec::with_capacity(design.program.step.len());
        for (k, step) in design.program.step.iter().enumerate() {
            let pattern = resolve_pattern(design, step)
                .map_err(|message| ProgramError::Step { step: k, message })?;
            let until = step.until.as_ref().and_then(|u| {
                let th = match (u.above, u.below) {
                    (Some(v), _) => Threshold::Above(v),
                    (None, Some(v)) => Threshold::Below(v),
                    (None, None) => return None,
                };
                Some((u.observable.clone(), th))
            });
            if !(step.duration.is_finite() && step.duration > 0.0) {
                return Err(ProgramError::Step {
                    step: k,
                    message: format!(
                        "duration must be > 0 s, got {}",
                        crate::num::num(step.duration)
                    ),
                });
            }
            let follows_gel = step.operator.clone().filter(|o| o.at.is_gel());
            steps.push(ResolvedStep {
                pattern,
                follows_gel,
                duration: step.duration,
                waveform: step.waveform.clone(),
                until,
                controller: step.controller.clone(),
            });
        }
        if steps.is_empty() {
            return Err(ProgramError::Step {
                step: 0,
                message: "the program needs at least one [[program.step]]".into(),
            });
        }
        let repeat = design.program.repeat.max(1);
        let program_time: f64 = steps.iter().map(|s| s.duration).sum::<f64>() * repeat as f64;
        let (end_time, ends_with_program) = match design.simulate.duration {
            Some(d) => (d, false),
            None => (program_time, true),
        };
        let control = steps[0]
            .controller
            .clone()
            .map(|c| TipControl::new(c, steps[0].pattern.clone()));
        Ok(ProgramRunner {
            current: steps[0].pattern.clone(),
            control,
            placed: None,
            warnings: Vec::new(),
            steps,
            repeat,
            active: Some(0),
            step_start: 0.0,
            end_time,
            ends_with_program,
            electrodes: design.electrodes.clone(),
            switches: Vec::new(),
        })
    }

    /// The latest time the run can reach, s (earlier if `until` events end the program first
    /// and the design gives no `simulate.duration`).
    pub fn end_time(&self) -> f64 {
        self.end_time
    }

    /// The 0-based index into `program.step` of the active step, and the repetition.
    pub fn active_step(&self) -> Option<(usize, u32)> {
        self.active
            .map(|k| (k % self.steps.len(), (k / self.steps.len()) as u32))
    }

    /// The scheduled end of the active step (before any `until` event), s.
    pub fn step_end(&self) -> f64 {
        match self.active {
            Some(k) => self.step_start + self.steps[k % self.steps.len()].duration,
            None => f64::INFINITY,
        }
    }

    /// The end of the next model step starting at `t` with nominal length `dt`, shortened so
    /// it lands exactly on a scheduled step end or the run's end; `None` when the run is over.
    pub fn next_time(&self, t: f64, dt: f64) -> Option<f64> {
        if self.finished(t) {
            return None;
        }
        let mut t1 = t + dt;
        for limit in [self.step_end(), self.end_time] {
            if t1 > limit || close(t1, limit) {
                t1 = t1.min(limit);
            }
        }
        // A remainder shorter than a millionth of dt is rounding, not a step.
        if t1 - t <= 1e-6 * dt {
            return None;
        }
        Some(t1)
    }

    /// Whether the run is over at time `t`.
    pub fn finished(&self, t: f64) -> bool {
        t >= self.end_time
            || close(t, self.end_time)
            || (self.ends_with_program && self.active.is_none())
    }

    /// The drive over [t0, t1]: the active step's pattern times the waveform's mean over the
    /// interval (exact for the adsorption law's linear source term when d·dt ≪ 1).
    pub fn drive(&self, t0: f64, t1: f64) -> Drive {
        let Some(k) = self.active else {
            return Drive::Off;
        };
        let step = &self.steps[k % self.steps.len()];
        let factor = match &step.waveform {
            None => 1.0,
            Some(w) => waveform_mean(w, t0 - self.step_start, t1 - self.step_start),
        };
        self.current.scaled(factor)
    }

    /// Moves the program on after a model step ending at `t`: ends the active step when its
    /// duration is over or its `until` event has happened (observables read through `observe`).
    pub fn advance(
        &mut self,
        t: f64,
        observe: &dyn Fn(&str) -> Option<f64>,
        model: &str,
    ) -> Result<(), ProgramError> {
        let Some(k) = self.active else {
            return Ok(());
        };
        let index = k % self.steps.len();
        let step = &self.steps[index];
        let timed_out = t >= self.step_end() || close(t, self.step_end());
        let mut cause = timed_out.then(|| "duration".to_string());
        if let Some(control) = &mut self.control {
            let tip = tip(observe, index, model)?;
            if let Some(d) = control.reached(tip) {
                cause = Some(format!(
                    "tip within {} mm of the goal ({d:.3} mm)",
                    num(control.tolerance())
                ));
            } else if timed_out {
                self.warnings.push(format!(
                    "program.step[{index}]'s controller did not reach its goal within {} mm in \
                     {} s: the tip came no closer than {:.3} mm (lengthen the step, or choose a \
                     goal nearer the strip's reach)",
                    num(control.tolerance()),
                    num(step.duration),
                    control.closest
                ));
            }
        }
        if let Some((name, th)) = &step.until {
            let v = observe(name).ok_or_else(|| ProgramError::UnknownObservable {
                step: index,
                observable: name.clone(),
                model: model.to_string(),
            })?;
            // Formatted only when it fires: this runs after every model step.
            let (hit, sign, x) = match th {
                Threshold::Above(x) => (v >= *x, '≥', *x),
                Threshold::Below(x) => (v <= *x, '≤', *x),
            };
            if hit {
                cause = Some(format!("{name} {sign} {} ({v:.4})", num(x)));
            }
        }
        let Some(cause) = cause else {
            return Ok(());
        };
        let next = k + 1;
        self.active = (next < self.steps.len() * self.repeat as usize).then_some(next);
        self.step_start = t;
        let mut placed_at = None;
        if let Some(n) = self.active {
            let n = n % self.steps.len();
            self.current = match &self.steps[n].follows_gel {
                None => self.steps[n].pattern.clone(),
                Some(op) => {
                    let xy = ["center_x", "center_y"].map(observe);
                    let [Some(x), Some(y)] = xy else {
                        return Err(ProgramError::UnknownObservable {
                            step: n,
                            observable: "center_x".into(),
                            model: model.to_string(),
                        });
                    };
                    let fail = |message| ProgramError::Step { step: n, message };
                    let (anchor, clip) = self
                        .electrodes
                        .place(op, [x, y])
                        .map_err(|(_, e)| fail(e))?;
                    let v = self
                        .electrodes
                        .operator_potentials(op, anchor, clip)
                        .map_err(fail)?;
                    placed_at = self
                        .electrodes
                        .plates()
                        .get(anchor)
                        .map(|p| p.label.clone());
                    Drive::Potentials(v.into_iter().map(Some).collect())
                }
            };
        }
        self.control = self.active.and_then(|n| {
            let step = &self.steps[n % self.steps.len()];
            step.controller
                .clone()
                .map(|c| TipControl::new(c, self.current.clone()))
        });
        self.placed.clone_from(&placed_at);
        self.switches.push(Switch {
            time: t,
            from: index,
            to: self.active.map(|n| n % self.steps.len()),
            cause,
            placed_at,
            polarity: None,
        });
        Ok(())
    }

    /// Whether the active step has a controller (which [`Self::decide`] must consult before
    /// each model step).
    pub fn controls(&self) -> bool {
        self.control.is_some()
    }

    /// Lets the active step's controller choose the polarity of the model step from `t` of
    /// nominal length `dt`, from the observables now (`observe`) and copies of the running
    /// model (`live`); a change is logged as a switch within the step.
    pub fn decide<'a>(
        &mut self,
        t: f64,
        dt: f64,
        observe: &dyn Fn(&str) -> Option<f64>,
        model: &str,
        live: &dyn Fn() -> Result<Box<dyn Plant<'a> + 'a>, String>,
    ) -> Result<(), ProgramError> {
        let Some(k) = self.active else {
            return Ok(());
        };
        let index = k % self.steps.len();
        let budget = self.step_end().min(self.end_time) - t;
        let Some(control) = &mut self.control else {
            return Ok(());
        };
        let tip = tip(observe, index, model)?;
        let decision =
            control
                .decide(tip, dt, budget, live)
                .map_err(|message| ProgramError::Step {
                    step: index,
                    message: format!("the controller's prediction failed: {message}"),
                })?;
        if let Some(d) = decision {
            self.current = control.drive();
            self.switches.push(Switch {
                time: t,
                from: index,
                to: Some(index),
                cause: d.cause,
                placed_at: self.placed.clone(),
                polarity: Some(d.polarity),
            });
        }
        Ok(())
    }
}

/// The observed tip [tip_x, tip_y] a controller of step `step` needs.
fn tip(
    observe: &dyn Fn(&str) -> Option<f64>,
    step: usize,
    model: &str,
) -> Result<[f64; 2], ProgramError> {
    super::tip::observed_tip(observe).map_err(|name| ProgramError::UnknownObservable {
        step,
        observable: name.to_string(),
        model: model.to_string(),
    })
}

/// One held interval of a run's program, as hardware would play it.
#[derive(Debug, Clone, PartialEq)]
pub struct ScheduledStep {
    pub start: f64,
    pub end: f64,
    /// 0-based index into `program.step`.
    pub step: usize,
    pub label: String,
    /// What ended it (`"duration"`, an `until` event, or `"end of run"`).
    pub cause: String,
    /// The pattern at full amplitude (potentials by plate, or a uniform current density).
    pub drive: Drive,
    pub waveform: Option<Waveform>,
}

/// The open-loop schedule a run followed: its step ends (`switches`, from the run) turned back
/// into held intervals with the pattern each applied — an operator that followed the gel as it
/// was placed (`Switch::placed_at`) — up to `end`, the run's last time.
pub fn schedule(
    design: &Design,
    switches: &[Switch],
    end: f64,
) -> Result<Vec<ScheduledStep>, ProgramError> {
    let mut out = Vec::new();
    let (mut start, mut step, mut placed, mut polarity) = (0.0, Some(0usize), None::<String>, 1);
    let mut ends = switches.to_vec();
    if switches
        .last()
        .is_none_or(|s| s.to.is_some() && s.time < end)
    {
        ends.push(Switch {
            time: end,
            from: 0,
            to: None,
            cause: "end of run".into(),
            placed_at: None,
            polarity: None,
        });
    }
    for Switch {
        time,
        cause,
        to,
        placed_at,
        polarity: next_polarity,
        ..
    } in ends
    {
        let Some(k) = step else { break };
        let s = &design.program.step[k];
        let fail = |message| ProgramError::Step { step: k, message };
        let drive = match (&placed, &s.operator) {
            (Some(label), Some(op)) => {
                let anchor = design.electrodes.index_of(label).map_err(fail)?;
                let v = design
                    .electrodes
                    .operator_potentials(op, anchor, true)
                    .map_err(fail)?;
                Drive::Potentials(v.into_iter().map(Some).collect())
            }
            _ => resolve_pattern(design, s).map_err(fail)?,
        }
        .scaled(f64::from(polarity));
        if time > start {
            out.push(ScheduledStep {
                start,
                end: time,
                step: k,
                label: s.label.clone().unwrap_or_default(),
                cause,
                drive,
                waveform: s.waveform.clone(),
            });
        }
        start = time;
        step = to;
        placed = placed_at;
        polarity = next_polarity.unwrap_or(1);
    }
    Ok(out)
}

/// A step's pattern at full amplitude.
fn resolve_pattern(design: &Design, step: &Step) -> Result<Drive, String> {
    match &design.electrodes {
        Electrodes::Uniform(u) => match (step.current_density, step.voltage) {
            (Some(i), None) => Ok(Drive::CurrentDensity(i)),
            (None, Some(v)) => {
                let gap = u.gap.ok_or(
                    "a voltage needs the plate distance: set electrodes.gap (mm), or give current_density",
                )?;
                // σ [S/m] · 1e-3 → S/mm; · V/gap [V/mm] → A/mm²; · 1e3 → mA/mm².
                Ok(Drive::CurrentDensity(
                    design.solution.conductivity * 1e-3 * v / gap * 1e3,
                ))
            }
            (Some(_), Some(_)) => Err("give either current_density or voltage, not both".into()),
            (None, None) => Err(
                "a step in a uniform field needs current_density (mA/mm²) or voltage (V)".into(),
            ),
        },
        electrodes => Ok(Drive::Potentials(
            step.potentials(electrodes, design.gel_plan_center())?,
        )),
    }
}

/// The waveform's value at time `tau` after the step started.
pub fn waveform_value(w: &Waveform, tau: f64) -> f64 {
    let phase = (tau * w.frequency).rem_euclid(1.0);
    match w.shape {
        WaveShape::Square => {
            if phase < w.duty {
                1.0
            } else {
                -1.0
            }
        }
        WaveShape::Sine => (2.0 * std::f64::consts::PI * phase).sin(),
        WaveShape::Saw => {
            if phase < w.duty {
                phase / w.duty
            } else {
                (1.0 - phase) / (1.0 - w.duty)
            }
        }
    }
}

/// ∫₀^τ of the waveform over one period's phase φ ∈ [0, 1], in units of the period.
fn period_integral(w: &Waveform, phase: f64) -> f64 {
    let u = w.duty;
    match w.shape {
        WaveShape::Square => {
            if phase < u {
                phase
            } else {
                u - (phase - u)
            }
        }
        WaveShape::Sine => {
            (1.0 - (2.0 * std::f64::consts::PI * phase).cos()) / (2.0 * std::f64::consts::PI)
        }
        WaveShape::Saw => {
            if phase < u {
                phase * phase / (2.0 * u)
            } else {
                let r = phase - u;
                u / 2.0 + r - r * r / (2.0 * (1.0 - u))
            }
        }
    }
}

/// ∫₀^τ of the waveform, s.
fn waveform_integral(w: &Waveform, tau: f64) -> f64 {
    let cycles = tau * w.frequency;
    let whole = cycles.floor();
    let period = 1.0 / w.frequency;
    (whole * period_integral(w, 1.0) + period_integral(w, cycles - whole)) * period
}

/// Mean of the waveform over [τ0, τ1] (its value at τ0 when the interval is empty).
pub fn waveform_mean(w: &Waveform, tau0: f64, tau1: f64) -> f64 {
    if tau1 - tau0 <= 0.0 {
        return waveform_value(w, tau0);
    }
    (waveform_integral(w, tau1) - waveform_integral(w, tau0)) / (tau1 - tau0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wave(shape: WaveShape, duty: f64) -> Waveform {
        Waveform {
            shape,
            frequency: 0.5,
            duty,
        }
    }

    #[test]
    fn waveform_means_match_numeric_integration() {
        for (shape, duty) in [
            (WaveShape::Square, 0.3),
            (WaveShape::Sine, 0.5),
            (WaveShape::Saw, 0.8),
            (WaveShape::Saw, 0.2),
        ] {
            let w = wave(shape, duty);
            for (a, b) in [(0.0, 2.0), (0.3, 1.7), (1.1, 5.35), (0.0, 0.4)] {
                let n = 200_000;
                let h = (b - a) / n as f64;
                let numeric: f64 = (0..n)
                    .map(|k| waveform_value(&w, a + (k as f64 + 0.5) * h))
                    .sum::<f64>()
                    / n as f64;
                let exact = waveform_mean(&w, a, b);
                assert!(
                    (numeric - exact).abs() < 1e-4,
                    "{shape:?} [{a}, {b}]: {numeric} vs {exact}"
                );
            }
        }
    }

    #[test]
    fn saw_rises_over_duty_then_falls() {
        let w = wave(WaveShape::Saw, 0.75);
        assert_eq!(waveform_value(&w, 0.0), 0.0);
        assert!((waveform_value(&w, 0.75) - 0.5).abs() < 1e-12); // phase 0.375 of 0.75 rising
        assert!((waveform_value(&w, 1.5) - 1.0).abs() < 1e-12); // top at phase 0.75
        assert!((waveform_value(&w, 1.75) - 0.5).abs() < 1e-12); // halfway down
    }
}
