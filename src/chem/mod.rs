//! Activeness: the adsorption law [2.7] turning the local current density into the local
//! adsorption state α of a surface element, and its two time integrators (docs/physics.md §2.2). Its
//! parameters are identified from observed tip motion in `fit::identify` (docs/physics.md §2.4).
//!
//! The law, per surface element with outward normal n:
//!
//! ```text
//!     dα/dt = −a · (i · n) − d · α
//! ```
//!
//! α is signed (docs/physics.md §2.2: the face toward the anode adsorbs and shrinks, the one toward the
//! cathode gets negative α and expands). Over one time step the current density through the
//! element is held constant, which makes the law a linear ODE with a constant source. Two
//! updates are offered:
//!
//! - [`Integrator::Explicit`], the book's map [2.23] at its own time step:
//!   α ← α (1 − d·dt) − a·dt·(i·n). First order; its decay factor 1 − d·dt turns negative for
//!   d·dt > 1 and diverges for d·dt > 2.
//! - [`Integrator::Exact`]: α ← α e^(−d·dt) − (a/d)(1 − e^(−d·dt))·(i·n), exact for a constant
//!   source, so the only error left is how the source changes within a step; stable for any dt.
//!   For d → 0 the gain tends to a·dt (computed with `exp_m1`, no cancellation).
//!
//! Saturation (`material.saturation` = α_max, off by default): [2.7] is the linearisation near
//! α = 0 of a law whose adsorption slows as the sites fill (docs/physics.md §2.2). With
//! s = −a (i·n) the saturating law is
//!
//! ```text
//!     dα/dt = s (1 − α sgn(s) / α_max) − d α  =  s − (d + |s| / α_max) α
//! ```
//!
//! — the linear law with the extra decay |s|/α_max, so under a held current α tends to
//! s / (d + |s|/α_max), below α_max in magnitude whatever the current and the time, and both
//! integrators apply unchanged with d replaced by d + |s|/α_max (the exact one stays exact).

pub use crate::design::Integrator;

/// The parameters of [2.7]: `adsorption` a (per s per mA/mm², in the curvature units of
/// docs/physics.md §2.3) and `dissociation` d (1/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdsorptionLaw {
    pub adsorption: f64,
    pub dissociation: f64,
    /// α_max of the saturating law; None: the book's linear law.
    pub saturation: Option<f64>,
}

/// One time step of the law: α ← `decay`·α − `gain`·(i·n) for the linear law; with
/// saturation the decay and gain depend on |i·n| and are formed per element.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdsorptionStep {
    pub decay: f64,
    pub gain: f64,
    pub dt: f64,
    saturating: Option<Saturating>,
}

/// What a saturating step needs to form its decay and gain per element.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Saturating {
    law: AdsorptionLaw,
    integrator: Integrator,
}

impl AdsorptionLaw {
    pub fn new(adsorption: f64, dissociation: f64) -> AdsorptionLaw {
        AdsorptionLaw {
            adsorption,
            dissociation,
            saturation: None,
        }
    }

    /// The same law saturating at |α| = `saturation` (None: linear).
    pub fn saturating(self, saturation: Option<f64>) -> AdsorptionLaw {
        AdsorptionLaw { saturation, ..self }
    }

    /// The decay rate at normal current density `i_n`, 1/s: d, plus a|i_n|/α_max when saturating.
    fn decay_rate(&self, i_n: f64) -> f64 {
        match self.saturation {
            Some(max) => self.dissociation + self.adsorption * i_n.abs() / max,
            None => self.dissociation,
        }
    }

    /// dα/dt at state `alpha` with normal current density `i_n` = i·n (mA/mm²).
    pub fn rate(&self, alpha: f64, i_n: f64) -> f64 {
        -self.adsorption * i_n - self.decay_rate(i_n) * alpha
    }

    /// The value α tends to under a constant `i_n` (None when the decay rate is 0: it grows
    /// without bound).
    pub fn equilibrium(&self, i_n: f64) -> Option<f64> {
        let rate = self.decay_rate(i_n);
        (rate > 0.0).then(|| -self.adsorption * i_n / rate)
    }

    /// The exact solution after time `t` from `alpha0` under a constant `i_n`.
    pub fn solution(&self, alpha0: f64, i_n: f64, t: f64) -> f64 {
        let s = self.step(Integrator::Exact, t);
        s.apply(alpha0, i_n)
    }

    /// Half-life of the relaxation with the field off, s (infinite for d = 0).
    pub fn half_life(&self) -> f64 {
        std::f64::consts::LN_2 / self.dissociation
    }

    /// The update over `dt` seconds with the chosen integrator.
    pub fn step(&self, integrator: Integrator, dt: f64) -> AdsorptionStep {
        let (decay, gain) = linear_step(integrator, self.adsorption, self.dissociation, dt);
        AdsorptionStep {
            decay,
            gain,
            dt,
            saturating: self.saturation.map(|_| Saturating {
                law: *self,
                integrator,
            }),
        }
    }

    /// The largest time step the explicit map tolerates: beyond 2/d its decay factor exceeds 1
    /// in magnitude and α grows without bound (infinite for d = 0).
    pub fn explicit_stability_limit(&self) -> f64 {
        if self.dissociation > 0.0 {
            2.0 / self.dissociation
        } else {
            f64::INFINITY
        }
    }
}

/// (decay, gain) of one step of dα/dt = −a i_n − d α over `dt`.
fn linear_step(integrator: Integrator, a: f64, d: f64, dt: f64) -> (f64, f64) {
    match integrator {
        Integrator::Explicit => (1.0 - d * dt, a * dt),
        Integrator::Exact => {
            let x = d * dt;
            // (1 − e^(−x)) / x → 1 as x → 0; exp_m1 keeps it accurate for small x.
            let phi = if x > 1e-300 { -(-x).exp_m1() / x } else { 1.0 };
            ((-x).exp(), a * dt * phi)
        }
    }
}

impl AdsorptionStep {
    /// α after one step, with `i_n` = i·n held over the step.
    #[inline]
    pub fn apply(&self, alpha: f64, i_n: f64) -> f64 {
        match &self.saturating {
            None => self.decay * alpha - self.gain * i_n,
            Some(s) => {
                let (decay, gain) = linear_step(
                    s.integrator,
                    s.law.adsorption,
                    s.law.decay_rate(i_n),
                    self.dt,
                );
                decay * alpha - gain * i_n
            }
        }
    }

    /// Whether repeated application stays bounded (|decay| < 1, or = 1 for d = 0).
    pub fn is_stable(&self) -> bool {
        self.decay.abs() <= 1.0
    }

    /// Whether the decay factor is negative: α then flips sign every step with the field off,
    /// which the continuous law never does.
    pub fn oscillates(&self) -> bool {
        self.decay < 0.0
    }
}

/// Relative error of an integrator against the exact solution of a constant-source rise from
/// α = 0, evaluated at time `t` (a multiple of `dt`): |α_num − α_exact| / |α_exact|.
/// Used for the accuracy table in docs/VALIDATION.md.
pub fn rise_error(law: &AdsorptionLaw, integrator: Integrator, dt: f64, t: f64) -> f64 {
    let steps = (t / dt).round() as u64;
    let s = law.step(integrator, dt);
    let mut alpha = 0.0;
    for _ in 0..steps {
        alpha = s.apply(alpha, -1.0);
    }
    let exact = law.solution(0.0, -1.0, steps as f64 * dt);
    ((alpha - exact) / exact).abs()
}

/// Relative error of an integrator for the relaxation α(0) = 1, field off, at time `t`.
pub fn relaxation_error(law: &AdsorptionLaw, integrator: Integrator, dt: f64, t: f64) -> f64 {
    let steps = (t / dt).round() as u64;
    let s = law.step(integrator, dt);
    let mut alpha = 1.0;
    for _ in 0..steps {
        alpha = s.apply(alpha, 0.0);
    }
    let exact = (-law.dissociation * steps as f64 * dt).exp();
    ((alpha - exact) / exact).abs()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_step_composes_to_the_closed_form() {
        // Analytic: α(t) = (a·i/d)(1 − e^(−d t)) for α(0) = 0, i·n = −i.
        let law = AdsorptionLaw::new(2.0e-2, 2.0e-3);
        let s = law.step(Integrator::Exact, 7.0);
        let mut alpha = 0.0;
        for _ in 0..100 {
            alpha = s.apply(alpha, -0.1);
        }
        let expected = 2.0e-2 * 0.1 / 2.0e-3 * (1.0 - (-2.0e-3 * 700.0f64).exp());
        assert!((alpha - expected).abs() < 1e-12 * expected);
    }

    #[test]
    fn zero_dissociation_gain_is_a_dt() {
        let law = AdsorptionLaw::new(0.5, 0.0);
        let s = law.step(Integrator::Exact, 3.0);
        assert_eq!(s.decay, 1.0);
        assert!((s.gain - 1.5).abs() < 1e-15);
        let tiny = AdsorptionLaw::new(0.5, 1e-20).step(Integrator::Exact, 3.0);
        assert!((tiny.gain - 1.5).abs() < 1e-12);
    }

    #[test]
    fn explicit_error_is_first_order_in_dt() {
        // Analytic: the explicit decay factor (1 − d dt)^(t/dt) differs from e^(−d t) by a
        // relative d² t dt / 2 to leading order, so halving dt halves the error.
        let law = AdsorptionLaw::new(2.0e-2, 2.0e-3);
        let e1 = relaxation_error(&law, Integrator::Explicit, 2.0, 400.0);
        let e2 = relaxation_error(&law, Integrator::Explicit, 1.0, 400.0);
        assert!((e1 / e2 - 2.0).abs() < 0.01, "ratio {}", e1 / e2);
        let predicted = 2.0e-3f64.powi(2) * 400.0 * 1.0 / 2.0;
        assert!((e2 - predicted).abs() < 0.01 * predicted);
        assert!(relaxation_error(&law, Integrator::Exact, 10.0, 400.0) < 1e-12);
    }

    #[test]
    fn saturating_law_is_exact_and_bounded() {
        // Analytic: with s = −a i_n held, dα/dt = s − (d + |s|/α_max) α has the solution
        // α(t) = α∞ (1 − e^(−k t)), k = d + |s|/α_max, α∞ = s/k. At a = 2e-2, d = 2e-3,
        // i_n = −0.1 (s = 2e-3) and α_max = 0.5: k = 6e-3, α∞ = 1/3; the linear law's α∞ = 1.
        let law = AdsorptionLaw::new(2.0e-2, 2.0e-3).saturating(Some(0.5));
        let step = law.step(Integrator::Exact, 0.1);
        let mut alpha = 0.0;
        for _ in 0..10_000 {
            alpha = step.apply(alpha, -0.1);
        }
        let expected = (2.0e-3 / 6.0e-3) * (1.0 - (-6.0e-3 * 1000.0f64).exp());
        assert!((alpha - expected).abs() < 1e-12, "{alpha} vs {expected}");
        assert!((law.equilibrium(-0.1).unwrap() - 1.0 / 3.0).abs() < 1e-15);
        // Whatever the current, the equilibrium stays below α_max, both signs.
        for i_n in [-1e3, -1.0, 1.0, 1e3] {
            assert!(law.equilibrium(i_n).unwrap().abs() < 0.5);
        }
        // Far below saturation the law is the linear one: α ≪ α_max gives the same rise.
        let weak = AdsorptionLaw::new(2.0e-2, 2.0e-3).saturating(Some(1e6));
        let (w, l) = (
            weak.solution(0.0, -0.1, 30.0),
            AdsorptionLaw::new(2.0e-2, 2.0e-3).solution(0.0, -0.1, 30.0),
        );
        assert!((w / l - 1.0).abs() < 1e-5);
    }

    #[test]
    fn explicit_limit_is_two_over_d() {
        let law = AdsorptionLaw::new(1.0, 0.5);
        assert_eq!(law.explicit_stability_limit(), 4.0);
        assert!(law.step(Integrator::Explicit, 3.9).is_stable());
        assert!(!law.step(Integrator::Explicit, 4.1).is_stable());
        assert!(law.step(Integrator::Explicit, 3.0).oscillates());
        assert!(law.step(Integrator::Exact, 1e3).is_stable());
    }
}
