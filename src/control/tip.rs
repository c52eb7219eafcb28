//! Tip position control of a fixed-ended strip (docs/physics.md §6.1): a controller step that
//! chooses the polarity of its pattern from the observed tip position.
//!
//! When the step starts, the controller predicts, on copies of the running model, the path each
//! polarity drives and the first `crossings` times it crosses the goal height. From each
//! crossing it predicts the adjustment — polarity reversals chosen on the observed tip — and so
//! the total time J to the goal; it takes the crossing with the least J (the book's
//! J = min(J1, J2, J3)). Running, it holds that polarity until it has *observed* that many
//! crossings, then reverses whenever the other polarity's predicted path comes closer to the goal
//! within `lookahead` seconds. The step ends when the tip is within `tolerance` of the goal.
//!
//! The book does not give its adjustment rule beyond "oscillation, switched on the observed tip
//! position"; the closest-approach rule here is gelcad's (one decision per model step).

use super::Drive;
use crate::design::Controller;
use crate::num::num;

/// A copy of the running model that the controller predicts on.
pub trait Plant<'a> {
    /// Another copy, in this state.
    fn fork(&self) -> Result<Box<dyn Plant<'a> + 'a>, String>;
    /// One model step of `h` seconds under `drive`.
    fn advance(&mut self, drive: &Drive, h: f64) -> Result<(), String>;
    /// The tip position [tip_x, tip_y], mm.
    fn tip(&self) -> Result<[f64; 2], String>;
}

/// The tip [tip_x, tip_y] a controller reads, from observables by name; the name that is
/// missing otherwise.
pub fn observed_tip(observe: &dyn Fn(&str) -> Option<f64>) -> Result<[f64; 2], &'static str> {
    let get = |name: &'static str| observe(name).ok_or(name);
    Ok([get("tip_x")?, get("tip_y")?])
}

/// One way to the goal the plan considered: the polarity, the crossing of the goal height the
/// adjustment starts from (or, `on_the_way`, the crossings passed before the path itself comes
/// within the tolerance), and the predicted total time J.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    pub polarity: i8,
    pub crossing: u32,
    pub on_the_way: bool,
    /// s from the step's start to the goal; `None` when the goal is not reached in the step.
    pub j: Option<f64>,
    /// The closest the predicted tip comes to the goal, mm.
    pub closest: f64,
}

#[derive(Debug, Clone, PartialEq)]
enum Phase {
    /// The step has just started.
    Plan,
    /// Holding the polarity until `remaining` more crossings of the goal height have been
    /// observed; `above` is which side of it the tip was last seen.
    Approach { remaining: u32, above: bool },
    /// Reversing on the observed tip.
    Adjust,
}

/// A change of polarity the controller made, and why (for the switch log).
#[derive(Debug, Clone, PartialEq)]
pub struct Decision {
    pub polarity: i8,
    pub cause: String,
}

/// The controller of one step while it runs.
#[derive(Debug, Clone)]
pub struct TipControl {
    spec: Controller,
    /// The step's pattern at polarity +1.
    pattern: Drive,
    phase: Phase,
    polarity: i8,
    /// The closest observed distance to the goal so far, mm.
    pub closest: f64,
}

fn side(tip: [f64; 2], goal: [f64; 2]) -> bool {
    tip[1] >= goal[1]
}

fn polarity_name(p: i8) -> &'static str {
    if p > 0 { "+" } else { "−" }
}

impl TipControl {
    pub fn new(spec: Controller, pattern: Drive) -> TipControl {
        TipControl {
            spec,
            pattern,
            phase: Phase::Plan,
            polarity: 1,
            closest: f64::INFINITY,
        }
    }

    /// The step's drive at the polarity in force.
    pub fn drive(&self) -> Drive {
        self.pattern.scaled(f64::from(self.polarity))
    }

    pub fn polarity(&self) -> i8 {
        self.polarity
    }

    /// The distance from `tip` to the goal, mm.
    pub fn distance(&self, tip: [f64; 2]) -> f64 {
        (tip[0] - self.spec.goal[0]).hypot(tip[1] - self.spec.goal[1])
    }

    /// Whether `tip` is within the tolerance (and records the closest approach).
    pub fn reached(&mut self, tip: [f64; 2]) -> Option<f64> {
        let d = self.distance(tip);
        self.closest = self.closest.min(d);
        (d <= self.spec.tolerance).then_some(d)
    }

    pub fn tolerance(&self) -> f64 {
        self.spec.tolerance
    }

    /// Chooses the polarity for the next model step of `dt` s, the tip now at `tip`, the step
    /// having `budget` s left; `live` copies the running model. Returns the change, if any.
    pub fn decide<'a>(
        &mut self,
        tip: [f64; 2],
        dt: f64,
        budget: f64,
        live: &dyn Fn() -> Result<Box<dyn Plant<'a> + 'a>, String>,
    ) -> Result<Option<Decision>, String> {
        match self.phase.clone() {
            Phase::Plan => {
                let plant = live()?;
                let candidates = self.plan(plant.as_ref(), dt, budget)?;
                let best = best(&candidates);
                // Held until the goal is reached on the way, or until the chosen crossing;
                // a path that neither crosses nor reaches is adjusted from the start.
                let polarity = best.map_or(1, |c| c.polarity);
                self.polarity = polarity;
                self.phase = match best {
                    Some(c) if c.on_the_way && c.j.is_none() => Phase::Adjust,
                    Some(c) => Phase::Approach {
                        remaining: if c.on_the_way { u32::MAX } else { c.crossing },
                        above: side(tip, self.spec.goal),
                    },
                    None => Phase::Adjust,
                };
                Ok(Some(Decision {
                    polarity,
                    cause: plan_cause(&candidates, best, self.spec.tolerance),
                }))
            }
            Phase::Approach { remaining, above } => {
                let now = side(tip, self.spec.goal);
                let remaining = if now != above {
                    remaining.saturating_sub(1)
                } else {
                    remaining
                };
                if remaining > 0 {
                    self.phase = Phase::Approach {
                        remaining,
                        above: now,
                    };
                    return Ok(None);
                }
                self.phase = Phase::Adjust;
                self.reverse_if_closer(live()?.as_ref(), dt)
            }
            Phase::Adjust => self.reverse_if_closer(live()?.as_ref(), dt),
        }
    }

    /// Reverses when the other polarity's path comes closer to the goal within the lookahead.
    fn reverse_if_closer(
        &mut self,
        plant: &dyn Plant<'_>,
        dt: f64,
    ) -> Result<Option<Decision>, String> {
        let keep = self.approach(plant, self.polarity, dt)?;
        let other = self.approach(plant, -self.polarity, dt)?;
        if other < keep {
            self.polarity = -self.polarity;
            Ok(Some(Decision {
                polarity: self.polarity,
                cause: format!(
                    "reverse to {}: its path comes within {other:.3} mm of the goal in {} s, the \
                     other's {keep:.3} mm",
                    polarity_name(self.polarity),
                    num(self.spec.lookahead)
                ),
            }))
        } else {
            Ok(None)
        }
    }

    /// The closest a copy of `plant` comes to the goal within the lookahead at `polarity`.
    fn approach(&self, plant: &dyn Plant<'_>, polarity: i8, dt: f64) -> Result<f64, String> {
        let mut copy = plant.fork()?;
        let drive = self.pattern.scaled(f64::from(polarity));
        let steps = (self.spec.lookahead / dt - 1e-9).ceil().max(1.0) as usize;
        let mut closest = f64::INFINITY;
        for _ in 0..steps {
            copy.advance(&drive, dt)?;
            closest = closest.min(self.distance(copy.tip()?));
        }
        Ok(closest)
    }

    /// The candidates: along each polarity's path, the first crossings of the goal height and
    /// the total time to the goal from each, predicted with the adjustment rule.
    pub fn plan(
        &self,
        plant: &dyn Plant<'_>,
        dt: f64,
        budget: f64,
    ) -> Result<Vec<Candidate>, String> {
        let steps = (budget / dt - 1e-9).ceil().max(0.0) as usize;
        let mut out = Vec::new();
        for polarity in [1i8, -1] {
            let mut path = plant.fork()?;
            let drive = self.pattern.scaled(f64::from(polarity));
            let mut above = side(path.tip()?, self.spec.goal);
            let mut crossing = 0;
            let mut closest = self.distance(path.tip()?);
            // The least J found on this path: a crossing after it cannot do better.
            let mut first_j = f64::INFINITY;
            for n in 1..=steps {
                let t = n as f64 * dt;
                if t >= first_j {
                    break;
                }
                path.advance(&drive, dt)?;
                let tip = path.tip()?;
                let d = self.distance(tip);
                closest = closest.min(d);
                if side(tip, self.spec.goal) == above {
                    if d <= self.spec.tolerance {
                        out.push(Candidate {
                            polarity,
                            crossing,
                            on_the_way: true,
                            j: Some(t),
                            closest,
                        });
                        break;
                    }
                    continue;
                }
                above = !above;
                crossing += 1;
                let (reach, near) = self.adjust(path.as_ref(), polarity, dt, budget - t)?;
                out.push(Candidate {
                    polarity,
                    crossing,
                    on_the_way: false,
                    j: reach.map(|r| t + r),
                    closest: near.min(closest),
                });
                if let Some(r) = reach {
                    first_j = first_j.min(t + r);
                }
                if crossing >= self.spec.crossings {
                    break;
                }
            }
            if !out.iter().any(|c| c.polarity == polarity) {
                out.push(Candidate {
                    polarity,
                    crossing,
                    on_the_way: true,
                    j: None,
                    closest,
                });
            }
        }
        Ok(out)
    }

    /// From a copy of `plant` at a crossing, the adjustment's time to the goal (`None` beyond
    /// `budget`) and its closest approach.
    fn adjust(
        &self,
        plant: &dyn Plant<'_>,
        polarity: i8,
        dt: f64,
        budget: f64,
    ) -> Result<(Option<f64>, f64), String> {
        let mut run = TipControl {
            phase: Phase::Adjust,
            polarity,
            ..self.clone()
        };
        let mut copy = plant.fork()?;
        let steps = (budget / dt - 1e-9).ceil().max(0.0) as usize;
        let mut closest = f64::INFINITY;
        for n in 0..=steps {
            let tip = copy.tip()?;
            let d = run.distance(tip);
            closest = closest.min(d);
            if d <= self.spec.tolerance {
                return Ok((Some(n as f64 * dt), closest));
            }
            if n == steps {
                break;
            }
            run.reverse_if_closer(copy.as_ref(), dt)?;
            copy.advance(&run.drive(), dt)?;
        }
        Ok((None, closest))
    }
}

/// The candidate with the least J; when none reaches the goal, the one that comes closest.
fn best(candidates: &[Candidate]) -> Option<&Candidate> {
    let reached = candidates
        .iter()
        .filter(|c| c.j.is_some())
        .min_by(|a, b| a.j.partial_cmp(&b.j).unwrap_or(std::cmp::Ordering::Equal));
    reached.or_else(|| {
        candidates
            .iter()
            .min_by(|a, b| a.closest.total_cmp(&b.closest))
    })
}

fn plan_cause(candidates: &[Candidate], best: Option<&Candidate>, tolerance: f64) -> String {
    let list: Vec<String> = candidates
        .iter()
        .map(|c| {
            let which = if c.on_the_way && c.j.is_none() {
                format!("{} without crossing", polarity_name(c.polarity))
            } else if c.on_the_way {
                match c.crossing {
                    0 => format!("{} on the way", polarity_name(c.polarity)),
                    n => format!(
                        "{} on the way after crossing {n}",
                        polarity_name(c.polarity)
                    ),
                }
            } else {
                format!("{} crossing {}", polarity_name(c.polarity), c.crossing)
            };
            match c.j {
                Some(j) => format!("{which}: J = {} s", num(j)),
                None => format!("{which}: not reached (closest {:.3} mm)", c.closest),
            }
        })
        .collect();
    let list = if list.is_empty() {
        "no path crosses the goal height".to_string()
    } else {
        list.join("; ")
    };
    match best {
        Some(c) if c.j.is_some() => format!(
            "plan: {} {} (J = {} s); candidates: {list}",
            polarity_name(c.polarity),
            if c.on_the_way {
                "on the way".to_string()
            } else {
                format!("crossing {}", c.crossing)
            },
            num(c.j.unwrap_or(0.0))
        ),
        _ => format!("plan: no candidate comes within {tolerance} mm of the goal; {list}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::ControllerKind;

    /// A point moving at unit angular speed on a circle of radius 1 about the origin, counter-
    /// clockwise at polarity +1 (the drive's current density), clockwise at −1: it crosses any
    /// height in (−1, 1) twice per turn.
    #[derive(Clone)]
    struct Circle {
        angle: f64,
    }

    impl<'a> Plant<'a> for Circle {
        fn fork(&self) -> Result<Box<dyn Plant<'a> + 'a>, String> {
            Ok(Box::new(self.clone()))
        }
        fn advance(&mut self, drive: &Drive, h: f64) -> Result<(), String> {
            let Drive::CurrentDensity(w) = drive else {
                return Err("not a current density".into());
            };
            self.angle += w * h;
            Ok(())
        }
        fn tip(&self) -> Result<[f64; 2], String> {
            Ok([self.angle.cos(), self.angle.sin()])
        }
    }

    fn control(goal: [f64; 2], crossings: u32) -> TipControl {
        TipControl::new(
            Controller {
                kind: ControllerKind::TipPosition,
                goal,
                tolerance: 0.05,
                crossings,
                lookahead: 0.5,
            },
            Drive::CurrentDensity(1.0),
        )
    }

    #[test]
    fn the_plan_takes_the_crossing_of_least_total_time() {
        // Start at angle 0; the goal on the circle at 100°. Counter-clockwise passes it after
        // 100° of turning, clockwise after 260°: the plan takes counter-clockwise.
        let goal = [100f64.to_radians().cos(), 100f64.to_radians().sin()];
        let ctl = control(goal, 3);
        let plant = Circle { angle: 0.0 };
        let dt = 0.01;
        let c = ctl.plan(&plant, dt, 20.0).unwrap();
        let b = best(&c).unwrap();
        assert_eq!(b.polarity, 1);
        // The analytic time: 100° at 1 rad/s, less the tolerance's arc (0.05 rad), to one dt.
        let analytic = 100f64.to_radians() - 0.05;
        assert!((b.j.unwrap() - analytic).abs() <= 2.0 * dt, "{c:?}");
        // Clockwise reaches it too, after 260° of turning less the tolerance.
        let cw = c.iter().filter(|c| c.polarity == -1 && c.j.is_some());
        let j = cw.map(|c| c.j.unwrap()).fold(f64::INFINITY, f64::min);
        assert!(
            (j - (260f64.to_radians() - 0.05)).abs() <= 3.0 * dt,
            "{c:?}"
        );
    }

    #[test]
    fn a_goal_off_the_path_is_approached_and_reported_unreached() {
        // A goal at radius 1.5: the circle comes no closer than 0.5.
        let ctl = control([0.0, 1.5], 2);
        let c = ctl.plan(&Circle { angle: 0.0 }, 0.01, 10.0).unwrap();
        assert!(c.iter().all(|c| c.j.is_none()), "{c:?}");
        let closest = best(&c).unwrap().closest;
        assert!((closest - 0.5).abs() < 1e-3, "{closest}");
        assert!(plan_cause(&c, best(&c), 0.05).contains("no candidate comes within"));
    }

    #[test]
    fn adjusting_reverses_toward_the_goal() {
        // Past the goal (at 100°, the point at 130°), counter-clockwise: the controller reverses.
        let goal = [100f64.to_radians().cos(), 100f64.to_radians().sin()];
        let mut ctl = control(goal, 1);
        ctl.phase = Phase::Adjust;
        let plant = Circle {
            angle: 130f64.to_radians(),
        };
        let live = || -> Result<Box<dyn Plant<'static>>, String> { Ok(Box::new(plant.clone())) };
        let d = ctl.decide(plant.tip().unwrap(), 0.01, 10.0, &live).unwrap();
        assert_eq!(d.map(|d| d.polarity), Some(-1));
        assert_eq!(ctl.drive(), Drive::CurrentDensity(-1.0));
    }
}
