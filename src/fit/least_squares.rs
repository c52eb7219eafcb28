//! Levenberg–Marquardt for small least-squares problems whose residuals are expensive — each
//! evaluation is a set of simulations — and what the Jacobian at the solution says about it:
//! the parameters' covariance and correlation, and which of them the residuals do not
//! determine. Pure numerics: `fit::joint` gives it the residuals of designs and observations.
//!
//! The method is Madsen, Nielsen & Tingleff's (*Methods for non-linear least squares problems*,
//! 2004, algorithm 3.16) with Marquardt's scaling: the step solves (JᵀJ + μD) h = −Jᵀr, D the
//! largest diag(JᵀJ) seen, the damping μ follows the gain ratio, the Jacobian is a forward
//! difference. Points are handed to the caller in batches (the
//! Jacobian's columns together) so that it can run them in parallel; an evaluation that fails
//! at a trial point counts as a step that did not reduce the cost.

use nalgebra::{DMatrix, DVector, SymmetricEigen};
use serde::Serialize;

/// When to stop, and the difference step; all stated in `calibration.json`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Options {
    /// Stop when every component of the step is below this. On ln p it is a relative change of
    /// each parameter.
    pub relative_step: f64,
    /// Stop when every component of the gradient Jᵀr is below this.
    pub gradient: f64,
    /// Stop after this many steps, accepted or not (not converged).
    pub max_iterations: usize,
    /// Forward-difference step of the Jacobian (on ln p: a relative change).
    pub difference_step: f64,
    /// The first damping μ₀: the step solves (JᵀJ + μD) h = −Jᵀr, D the largest diag(JᵀJ)
    /// seen (Marquardt's scaling).
    pub initial_damping: f64,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            // 1e-5 relative is far below what an observation pins (a percent or so) and two or
            // three steps from a good start.
            relative_step: 1e-5,
            gradient: 1e-10,
            max_iterations: 30,
            // Large against the simulations' rounding (~1e-14 relative, so ~1e-10 in a column)
            // and small against the curvature (the column is off by ~1e-4 relative).
            difference_step: 1e-4,
            initial_damping: 1e-3,
        }
    }
}

/// Why a point is evaluated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Purpose {
    /// The starting point.
    Start,
    /// A step's trial point.
    Trial,
    /// One column of the Jacobian: `parameter` moved by the difference step (backward when the
    /// forward point failed).
    Jacobian { parameter: usize, backward: bool },
}

/// A point to evaluate: `x`, why, and in which iteration (0: before the first step).
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    pub x: Vec<f64>,
    pub purpose: Purpose,
    pub iteration: usize,
}

/// One step of the iteration, as reported while it runs and kept in the result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Iteration {
    /// From 1.
    pub iteration: usize,
    /// μ the step was solved with.
    pub damping: f64,
    /// h, the change of x the step proposed.
    pub step: Vec<f64>,
    /// Σr² at the trial point (None: its evaluation failed, or the step was too small to try).
    pub trial_sum_of_squares: Option<f64>,
    pub outcome: Outcome,
    /// Σr² at x after the step.
    pub sum_of_squares: f64,
    /// x after the step.
    pub x: Vec<f64>,
}

/// What became of a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// The starting point and its Jacobian, evaluated (reported to `on_iteration` as
    /// iteration 0, not kept among the steps).
    Start,
    /// x moved to the trial point.
    Accepted,
    /// The trial point did not reduce Σr²: more damping.
    Rejected,
    /// The trial point's evaluation failed: more damping.
    Failed,
    /// The step was below `Options::relative_step` and not tried: the iteration stops.
    Small,
}

/// Why the iteration stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Stop {
    /// Every component of Jᵀr is below `Options::gradient`.
    Gradient,
    /// The step fell below `Options::relative_step`.
    Step,
    /// `Options::max_iterations` steps were taken.
    MaxIterations,
    /// The step fell below `Options::relative_step` only because the trial points' evaluations
    /// kept failing and the damping grew: not a minimum.
    FailedTrials,
}

impl Stop {
    pub fn converged(self) -> bool {
        matches!(self, Stop::Gradient | Stop::Step)
    }

    /// In words, for messages.
    pub fn describe(self, options: &Options) -> String {
        match self {
            Stop::Gradient => format!(
                "converged: every component of the gradient below {:e}",
                options.gradient
            ),
            Stop::Step => format!(
                "converged: the last step below {:e} in every parameter",
                options.relative_step
            ),
            Stop::MaxIterations => format!(
                "not converged: stopped after {} steps",
                options.max_iterations
            ),
            Stop::FailedTrials => "not converged: the runs of every trial step failed until \
                                   the step vanished"
                .to_string(),
        }
    }
}

/// The solution and how it was reached.
#[derive(Debug, Clone)]
pub struct Solution {
    /// Σr² at `x0`.
    pub start_sum_of_squares: f64,
    pub x: Vec<f64>,
    pub residuals: Vec<f64>,
    /// ∂r/∂x at `x`, rows the residuals, columns the parameters.
    pub jacobian: DMatrix<f64>,
    pub iterations: Vec<Iteration>,
    pub stop: Stop,
    /// Points evaluated.
    pub evaluations: usize,
}

/// An evaluation the iteration cannot do without.
#[derive(Debug)]
pub enum Failure<E> {
    /// The starting point.
    Start(E),
    /// A column of the Jacobian, forward and backward.
    Jacobian {
        parameter: usize,
        iteration: usize,
        error: E,
    },
}

/// Evaluates a batch of points, returning each point's residuals (or why not) in order.
pub type Evaluate<'a, E> = dyn FnMut(&[Point]) -> Vec<Result<Vec<f64>, E>> + 'a;

fn sum_of_squares(r: &DVector<f64>) -> f64 {
    r.dot(r)
}

fn max_abs(v: &DVector<f64>) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// Minimises Σr(x)² from `x0`. `evaluate` is called with batches of points (one, or the
/// Jacobian's columns) and must return as many results, in order; `on_iteration` hears the
/// start (iteration 0) and each step.
pub fn minimise<E>(
    x0: &[f64],
    options: &Options,
    evaluate: &mut Evaluate<'_, E>,
    on_iteration: &mut dyn FnMut(&Iteration),
) -> Result<Solution, Failure<E>> {
    let mut evaluations = 0;
    let mut eval = |points: Vec<Point>, evaluations: &mut usize| {
        *evaluations += points.len();
        let n = points.len();
        let out = evaluate(&points);
        assert_eq!(out.len(), n, "an evaluation for every point");
        out
    };
    let start = Point {
        x: x0.to_vec(),
        purpose: Purpose::Start,
        iteration: 0,
    };
    let r0 = eval(vec![start], &mut evaluations)
        .pop()
        .expect("one result")
        .map_err(Failure::Start)?;
    let mut x = DVector::from_column_slice(x0);
    let mut r = DVector::from_vec(r0);
    let mut jac = jacobian(&x, &r, 0, options, &mut |p| eval(p, &mut evaluations))?;
    let mut normal = jac.transpose() * &jac;
    let mut g = jac.transpose() * &r;
    let mut scale = DVector::zeros(x.len());
    widen(&mut scale, &normal);
    let mut mu = options.initial_damping;
    let mut nu = 2.0;
    let mut iterations = Vec::new();
    let mut failed_in_a_row = 0;
    let mut k = 0;
    let mut stop = (max_abs(&g) <= options.gradient).then_some(Stop::Gradient);
    on_iteration(&Iteration {
        iteration: 0,
        damping: mu,
        step: vec![0.0; x.len()],
        trial_sum_of_squares: None,
        outcome: Outcome::Start,
        sum_of_squares: sum_of_squares(&r),
        x: x0.to_vec(),
    });
    let start_sum_of_squares = sum_of_squares(&r);
    while stop.is_none() {
        if k >= options.max_iterations {
            stop = Some(Stop::MaxIterations);
            break;
        }
        k += 1;
        let damped = &normal + DMatrix::from_diagonal(&(&scale * mu));
        // μ > 0 makes the damped matrix positive definite; rounding could still defeat
        // Cholesky when JᵀJ is huge against μ, and then more damping is the remedy.
        let Some(chol) = damped.cholesky() else {
            mu *= nu;
            nu *= 2.0;
            continue;
        };
        let h = chol.solve(&(-&g));
        let mut record = Iteration {
            iteration: k,
            damping: mu,
            step: h.iter().copied().collect(),
            trial_sum_of_squares: None,
            outcome: Outcome::Small,
            sum_of_squares: sum_of_squares(&r),
            x: x.iter().copied().collect(),
        };
        if max_abs(&h) <= options.relative_step {
            stop = Some(if failed_in_a_row > 0 {
                Stop::FailedTrials
            } else {
                Stop::Step
            });
            iterations.push(record.clone());
            on_iteration(&record);
            break;
        }
        let trial = &x + &h;
        let point = Point {
            x: trial.iter().copied().collect(),
            purpose: Purpose::Trial,
            iteration: k,
        };
        let result = eval(vec![point], &mut evaluations)
            .pop()
            .expect("one result");
        record.outcome = Outcome::Rejected;
        let gain = match result {
            Ok(rt) => {
                failed_in_a_row = 0;
                let rt = DVector::from_vec(rt);
                let f_trial = sum_of_squares(&rt);
                record.trial_sum_of_squares = Some(f_trial);
                // Actual over predicted decrease of ½Σr²; the model's is ½hᵀ(μDh − g).
                let predicted = 0.5 * h.dot(&(h.component_mul(&scale) * mu - &g));
                let gain = 0.5 * (sum_of_squares(&r) - f_trial) / predicted;
                (gain > 0.0 && gain.is_finite()).then_some((gain, rt))
            }
            Err(_) => {
                failed_in_a_row += 1;
                record.outcome = Outcome::Failed;
                None
            }
        };
        match gain {
            Some((gain, rt)) => {
                x = trial;
                r = rt;
                jac = jacobian(&x, &r, k, options, &mut |p| eval(p, &mut evaluations))?;
                normal = jac.transpose() * &jac;
                g = jac.transpose() * &r;
                widen(&mut scale, &normal);
                mu *= (1.0 - (2.0 * gain - 1.0).powi(3)).max(1.0 / 3.0);
                nu = 2.0;
                record.outcome = Outcome::Accepted;
                record.sum_of_squares = sum_of_squares(&r);
                record.x = x.iter().copied().collect();
                if max_abs(&g) <= options.gradient {
                    stop = Some(Stop::Gradient);
                }
            }
            None => {
                mu *= nu;
                nu *= 2.0;
            }
        }
        iterations.push(record.clone());
        on_iteration(&record);
    }
    Ok(Solution {
        start_sum_of_squares,
        x: x.iter().copied().collect(),
        residuals: r.iter().copied().collect(),
        jacobian: jac,
        iterations,
        stop: stop.unwrap_or(Stop::MaxIterations),
        evaluations,
    })
}

/// Marquardt's scaling D, the largest diag(JᵀJ) seen so far (Moré 1978), so that the damping
/// acts on each parameter in proportion to its own sensitivity: an observation weighted 100×
/// does not freeze the parameters it does not see. A column without influence keeps a floor
/// (1e-12 of the largest), so the damped matrix stays definite.
fn widen(scale: &mut DVector<f64>, normal: &DMatrix<f64>) {
    let largest = normal.diagonal().max().max(scale.max());
    let floor = if largest > 0.0 { 1e-12 * largest } else { 1.0 };
    for (d, a) in scale.iter_mut().zip(normal.diagonal().iter()) {
        *d = d.max(*a).max(floor);
    }
}

/// The forward-difference Jacobian at `x` (residuals `r`): all columns in one batch, then a
/// backward difference for each column whose forward point failed.
fn jacobian<E>(
    x: &DVector<f64>,
    r: &DVector<f64>,
    iteration: usize,
    options: &Options,
    eval: &mut dyn FnMut(Vec<Point>) -> Vec<Result<Vec<f64>, E>>,
) -> Result<DMatrix<f64>, Failure<E>> {
    let h = options.difference_step;
    let moved = |k: usize, backward: bool| {
        let mut p: Vec<f64> = x.iter().copied().collect();
        p[k] += if backward { -h } else { h };
        Point {
            x: p,
            purpose: Purpose::Jacobian {
                parameter: k,
                backward,
            },
            iteration,
        }
    };
    let mut jac = DMatrix::zeros(r.len(), x.len());
    let forward = eval((0..x.len()).map(|k| moved(k, false)).collect());
    let mut retry = Vec::new();
    for (k, result) in forward.into_iter().enumerate() {
        match result {
            Ok(rk) => jac.set_column(k, &((DVector::from_vec(rk) - r) / h)),
            Err(_) => retry.push(k),
        }
    }
    if retry.is_empty() {
        return Ok(jac);
    }
    let backward = eval(retry.iter().map(|&k| moved(k, true)).collect());
    for (&k, result) in retry.iter().zip(backward) {
        match result {
            Ok(rk) => jac.set_column(k, &((r - DVector::from_vec(rk)) / h)),
            Err(error) => {
                return Err(Failure::Jacobian {
                    parameter: k,
                    iteration,
                    error,
                });
            }
        }
    }
    Ok(jac)
}

/// A direction of x the residuals do not determine.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Degeneracy {
    /// No residual depends on this parameter.
    Insensitive { parameter: usize },
    /// The residuals stay the same when x moves along `direction` (unit length, its first
    /// non-zero component positive; zero for the parameters not involved).
    Combination { direction: Vec<f64> },
}

impl Degeneracy {
    /// The parameters involved.
    pub fn parameters(&self) -> Vec<usize> {
        match self {
            Degeneracy::Insensitive { parameter } => vec![*parameter],
            Degeneracy::Combination { direction } => (0..direction.len())
                .filter(|&k| direction[k] != 0.0)
                .collect(),
        }
    }
}

/// A column whose norm is below this fraction of the largest (or below `ABSOLUTE`) carries no
/// information; a direction whose singular value of the column-normalised Jacobian is below
/// `RANK` times the largest is not determined. Difference noise is ~1e-10; a correlation of
/// 1 − 1e-12 is the weakest this calls determined.
const INSENSITIVE: f64 = 1e-6;
const ABSOLUTE: f64 = 1e-12;
const RANK: f64 = 1e-6;
/// Components of a null direction below this are the rounding of the others, not part of it.
const COMPONENT: f64 = 1e-6;

/// What the Jacobian at a solution determines: the directions it does not, and (JᵀJ)⁻¹ on the
/// rest.
#[derive(Debug, Clone)]
pub struct Determination {
    /// Parameters without influence first, then combinations, weakest first.
    pub degeneracies: Vec<Degeneracy>,
    /// The pseudo-inverse of JᵀJ without its null directions (computed on the normalised
    /// columns): for a parameter outside every degeneracy, its marginal (JᵀJ)⁻¹.
    inverse: DMatrix<f64>,
}

/// The covariance of x for the parameters the residuals determine: the standard error of each
/// (None when it is involved in a degeneracy) and their correlation matrix (None in the rows
/// and columns of those not determined).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Covariance {
    pub standard_errors: Vec<Option<f64>>,
    pub correlation: Vec<Vec<Option<f64>>>,
}

impl Determination {
    /// Analyses the Jacobian (rows the residuals, columns the parameters).
    pub fn of(jac: &DMatrix<f64>) -> Determination {
        let p = jac.ncols();
        let norms: Vec<f64> = (0..p).map(|k| jac.column(k).norm()).collect();
        let largest = norms.iter().fold(0.0f64, |m, n| m.max(*n));
        let sensitive: Vec<usize> = (0..p)
            .filter(|&k| norms[k] > ABSOLUTE && norms[k] > INSENSITIVE * largest)
            .collect();
        let mut degeneracies: Vec<Degeneracy> = (0..p)
            .filter(|k| !sensitive.contains(k))
            .map(|parameter| Degeneracy::Insensitive { parameter })
            .collect();
        let mut inverse = DMatrix::<f64>::zeros(p, p);
        if sensitive.is_empty() {
            return Determination {
                degeneracies,
                inverse,
            };
        }
        // Normalised columns: the rank test does not depend on the parameters' units.
        let scaled = DMatrix::from_fn(jac.nrows(), sensitive.len(), |i, j| {
            jac[(i, sensitive[j])] / norms[sensitive[j]]
        });
        let eigen = SymmetricEigen::new(scaled.transpose() * &scaled);
        let top = eigen.eigenvalues.max().max(0.0).sqrt();
        let mut order: Vec<usize> = (0..sensitive.len()).collect();
        order.sort_by(|&a, &b| eigen.eigenvalues[a].total_cmp(&eigen.eigenvalues[b]));
        for j in order {
            let v = eigen.eigenvectors.column(j);
            let lambda = eigen.eigenvalues[j];
            if lambda.max(0.0).sqrt() > RANK * top {
                for (a, &ka) in sensitive.iter().enumerate() {
                    for (b, &kb) in sensitive.iter().enumerate() {
                        inverse[(ka, kb)] += v[a] * v[b] / lambda / (norms[ka] * norms[kb]);
                    }
                }
                continue;
            }
            let mut direction = vec![0.0; p];
            for (i, &k) in sensitive.iter().enumerate() {
                direction[k] = v[i] / norms[k];
            }
            let length = direction.iter().map(|d| d * d).sum::<f64>().sqrt();
            for d in &mut direction {
                *d /= length;
                if d.abs() < COMPONENT {
                    *d = 0.0;
                }
            }
            // An eigenvector's sign is arbitrary: the first parameter involved goes up.
            if direction
                .iter()
                .find(|d| **d != 0.0)
                .is_some_and(|d| *d < 0.0)
            {
                direction.iter_mut().for_each(|d| *d = -*d);
            }
            degeneracies.push(Degeneracy::Combination { direction });
        }
        Determination {
            degeneracies,
            inverse,
        }
    }

    /// Whether parameter `k` is outside every degeneracy.
    pub fn determined(&self, k: usize) -> bool {
        !self
            .degeneracies
            .iter()
            .any(|d| d.parameters().contains(&k))
    }

    /// The covariance of x when residual i has variance `variances[i]`, (JᵀJ)⁻¹ Jᵀ V J (JᵀJ)⁻¹
    /// (s²(JᵀJ)⁻¹ when every variance is s²), as standard errors and correlations. `jac` is
    /// the Jacobian this was made of.
    pub fn covariance(&self, jac: &DMatrix<f64>, variances: &[f64]) -> Covariance {
        let p = self.inverse.nrows();
        let v = DMatrix::from_diagonal(&DVector::from_column_slice(variances));
        let inv = &self.inverse * jac.transpose() * v * jac * &self.inverse;
        let standard_errors = (0..p)
            .map(|k| self.determined(k).then(|| inv[(k, k)].sqrt()))
            .collect();
        let correlation = (0..p)
            .map(|a| {
                (0..p)
                    .map(|b| {
                        (self.determined(a) && self.determined(b)).then(|| {
                            if a == b {
                                1.0
                            } else {
                                inv[(a, b)] / (inv[(a, a)] * inv[(b, b)]).sqrt()
                            }
                        })
                    })
                    .collect()
            })
            .collect();
        Covariance {
            standard_errors,
            correlation,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    type Residuals<'a> = dyn Fn(&[f64]) -> Result<Vec<f64>, String> + 'a;

    /// Evaluates `f` at every point, recording them.
    fn batch<'a>(
        f: &'a Residuals<'a>,
        seen: &'a mut Vec<Point>,
    ) -> impl FnMut(&[Point]) -> Vec<Result<Vec<f64>, String>> + 'a {
        move |points: &[Point]| {
            seen.extend_from_slice(points);
            points.iter().map(|p| f(&p.x)).collect()
        }
    }

    #[test]
    fn a_straight_line_fit_has_the_textbook_covariance() {
        // y = b0 + b1 t at t = 0..4 with residuals that do not vanish: linear least squares,
        // so one Gauss–Newton step solves it and cov = s² (XᵀX)⁻¹ exactly (up to the
        // difference step, which is exact on a linear function to rounding).
        let t = [0.0, 1.0, 2.0, 3.0, 4.0];
        let y = [1.1, 2.9, 5.2, 6.8, 9.1];
        let f = |x: &[f64]| -> Result<Vec<f64>, String> {
            Ok(t.iter().zip(&y).map(|(t, y)| x[0] + x[1] * t - y).collect())
        };
        let mut seen = Vec::new();
        let sol = minimise(
            &[0.0, 0.0],
            &Options::default(),
            &mut batch(&f, &mut seen),
            &mut |_| {},
        )
        .unwrap();
        assert!(sol.stop.converged(), "{:?}", sol.stop);
        // Closed form: b1 = Sty/Stt, b0 = ȳ − b1 t̄.
        let tm = 2.0;
        let ym = y.iter().sum::<f64>() / 5.0;
        let stt: f64 = t.iter().map(|t| (t - tm) * (t - tm)).sum();
        let sty: f64 = t.iter().zip(&y).map(|(t, y)| (t - tm) * (y - ym)).sum();
        let b1 = sty / stt;
        let b0 = ym - b1 * tm;
        assert!((sol.x[0] - b0).abs() < 1e-6 && (sol.x[1] - b1).abs() < 1e-6);
        let s2 = sol.residuals.iter().map(|r| r * r).sum::<f64>() / 3.0;
        let cov = Determination::of(&sol.jacobian).covariance(&sol.jacobian, &[s2; 5]);
        let se_b1 = (s2 / stt).sqrt();
        let se_b0 = (s2 * (1.0 / 5.0 + tm * tm / stt)).sqrt();
        let rel = |a: Option<f64>, b: f64| (a.unwrap() / b - 1.0).abs();
        assert!(rel(cov.standard_errors[0], se_b0) < 1e-6, "{cov:?}");
        assert!(rel(cov.standard_errors[1], se_b1) < 1e-6, "{cov:?}");
        let corr = -tm / (stt / 5.0 + tm * tm).sqrt();
        assert!(
            (cov.correlation[0][1].unwrap() - corr).abs() < 1e-6,
            "{cov:?}"
        );
        // One point to start, two for each Jacobian: a linear problem needs one accepted step.
        assert_eq!(seen[0].purpose, Purpose::Start);
        assert!(sol.evaluations <= 12, "{}", sol.evaluations);
    }

    #[test]
    fn a_product_is_determined_and_its_factors_are_not() {
        // r = x0 + x1 − c: only the sum (on ln p: the product) is determined.
        let f = |x: &[f64]| -> Result<Vec<f64>, String> {
            Ok(vec![x[0] + x[1] - 1.0, 2.0 * (x[0] + x[1]) - 2.0])
        };
        let mut seen = Vec::new();
        let sol = minimise(
            &[0.3, 0.1],
            &Options::default(),
            &mut batch(&f, &mut seen),
            &mut |_| {},
        )
        .unwrap();
        // Stopped by the step (1e-5), which leaves the damped fraction μ/(λ + μ) of it.
        assert!((sol.x[0] + sol.x[1] - 1.0).abs() < 1e-6, "{:?}", sol.x);
        let det = Determination::of(&sol.jacobian);
        let d = &det.degeneracies;
        assert_eq!(d.len(), 1, "{d:?}");
        let Degeneracy::Combination { direction } = &d[0] else {
            panic!("{d:?}")
        };
        let h = std::f64::consts::FRAC_1_SQRT_2;
        assert!((direction[0] - h).abs() < 1e-6 && (direction[1] + h).abs() < 1e-6);
        let cov = det.covariance(&sol.jacobian, &[1.0, 1.0]);
        assert_eq!(cov.standard_errors, vec![None, None]);
        // A third parameter nothing depends on is named as such, and x0, x1 stay combined.
        let g = |x: &[f64]| f(&x[..2]);
        let mut seen = Vec::new();
        let sol = minimise(
            &[0.3, 0.1, 5.0],
            &Options::default(),
            &mut batch(&g, &mut seen),
            &mut |_| {},
        )
        .unwrap();
        assert_eq!(sol.x[2], 5.0);
        let d = Determination::of(&sol.jacobian).degeneracies;
        assert_eq!(d[0], Degeneracy::Insensitive { parameter: 2 });
        assert_eq!(d[1].parameters(), vec![0, 1]);
    }

    #[test]
    fn a_failed_trial_is_a_rejected_step_and_a_failed_start_an_error() {
        // Rosenbrock's valley, with evaluations failing for x0 > 1.2: the iteration must
        // step around the failures and still reach (1, 1).
        let f = |x: &[f64]| -> Result<Vec<f64>, String> {
            if x[0] > 1.2 {
                return Err(format!("x0 = {} out of range", x[0]));
            }
            Ok(vec![10.0 * (x[1] - x[0] * x[0]), 1.0 - x[0]])
        };
        let mut seen = Vec::new();
        let mut steps = Vec::new();
        let sol = minimise(
            &[-1.2, 1.0],
            &Options {
                max_iterations: 200,
                ..Options::default()
            },
            &mut batch(&f, &mut seen),
            &mut |i| steps.push(i.clone()),
        )
        .unwrap();
        assert!(sol.stop.converged(), "{:?}", sol.stop);
        assert!((sol.x[0] - 1.0).abs() < 1e-5 && (sol.x[1] - 1.0).abs() < 1e-5);
        assert_eq!(steps[0].outcome, Outcome::Start);
        assert_eq!(steps.len(), sol.iterations.len() + 1);
        let mut seen = Vec::new();
        let e = minimise(
            &[2.0, 1.0],
            &Options::default(),
            &mut batch(&f, &mut seen),
            &mut |_| {},
        )
        .unwrap_err();
        assert!(matches!(e, Failure::Start(m) if m.contains("out of range")));
    }
}
