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
//!
//! Absorption (`material.absorption_capacity` = q_cap, off by default): in long runs surfactant
//! is absorbed into the gel and the response slows (docs/physics.md §2.2). Each element then
//! also carries q, the charge density that has passed through it (mC/mm² = mA·s/mm²), and
//!
//! ```text
//!     a_eff = a · max(0, 1 − q / q_cap),     dq/dt = |i · n|
//! ```
//!
//! Over a step with i·n held, q grows linearly, so a_eff is piecewise linear in time; the step
//! uses the exact mean of a_eff over it (the ramp's midpoint, or the area of its positive part
//! on the step where it reaches 0) in place of a — exact for d = 0, and otherwise off only by
//! how the source changes within the step (docs/VALIDATION.md "Adsorption law"). The state
//! advances with [`AdsorptionStep::apply_absorbing`]; [`AdsorptionStep::apply`] is the law
//! without absorption.
//!
//! One-sided occupancy (`material.desorption_ratio` = r, off by default): α is the fraction of
//! an element's sites that hold a surfactant molecule, so it cannot go negative, and the book
//! finds adsorption much faster than desorption (docs/physics.md §2.2). The current entering an
//! element adsorbs as in [2.7]; the current leaving it pulls its surfactant off r times as fast,
//! until none is left:
//!
//! ```text
//!     dα/dt = −a_r (i · n) − d α,   a_r = a for i·n < 0, r·a for i·n > 0,   α ≥ 0
//! ```
//!
//! Over a step with i·n held the solution is monotone between α and its limit, so stopping it at
//! 0 keeps the exact integrator exact. The signed state of the book's one-dimensional models is
//! the difference of a strip's two faces ([`AdsorptionStep::apply_faces`]): at r = 1 it follows
//! the signed law exactly.

pub use crate::design::Integrator;

/// The parameters of [2.7]: `adsorption` a (per s per mA/mm², in the curvature units of
/// docs/physics.md §2.3) and `dissociation` d (1/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdsorptionLaw {
    pub adsorption: f64,
    pub dissociation: f64,
    /// α_max of the saturating law; None: the book's linear law.
    pub saturation: Option<f64>,
    /// q_cap of the absorption slow-down, mC/mm²; None: no absorption.
    pub absorption_capacity: Option<f64>,
    /// r of the one-sided occupancy law (α ≥ 0, desorption r times as fast as adsorption);
    /// None: the book's signed law.
    pub desorption_ratio: Option<f64>,
}

/// One time step of the law: α ← `decay`·α − `gain`·(i·n) for the linear law; with
/// saturation the decay and gain depend on |i·n| and are formed per element; with absorption
/// the gain is scaled by the element's mean activity over the step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdsorptionStep {
    pub decay: f64,
    pub gain: f64,
    pub dt: f64,
    saturating: Option<Saturating>,
    /// q_cap, mC/mm², when the law absorbs.
    capacity: Option<f64>,
    /// r, when the law is one-sided.
    desorption_ratio: Option<f64>,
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
            absorption_capacity: None,
            desorption_ratio: None,
        }
    }

    /// The same law saturating at |α| = `saturation` (None: linear).
    pub fn saturating(self, saturation: Option<f64>) -> AdsorptionLaw {
        AdsorptionLaw { saturation, ..self }
    }

    /// The same law slowed by absorption with capacity q_cap = `capacity`, mC/mm² (None: no
    /// absorption).
    pub fn absorbing(self, capacity: Option<f64>) -> AdsorptionLaw {
        AdsorptionLaw {
            absorption_capacity: capacity,
            ..self
        }
    }

    /// The same law with one-sided occupancy and desorption ratio r = `ratio` (None: signed).
    pub fn one_sided(self, ratio: Option<f64>) -> AdsorptionLaw {
        AdsorptionLaw {
            desorption_ratio: ratio,
            ..self
        }
    }

    /// Whether α is an occupancy (≥ 0, one state per face) rather than the signed state.
    pub fn is_one_sided(&self) -> bool {
        self.desorption_ratio.is_some()
    }

    /// The uptake coefficient for normal current density `i_n`: a, or r·a where the current
    /// leaves the element under the one-sided law.
    fn uptake(&self, i_n: f64) -> f64 {
        stripping_factor(self.desorption_ratio, i_n) * self.adsorption
    }

    /// Whether the elements need their passed charge q (an absorption capacity is set).
    pub fn absorbs(&self) -> bool {
        self.absorption_capacity.is_some()
    }

    /// a_eff = a · max(0, 1 − q / q_cap) after the charge density `charge` (mC/mm²) has passed;
    /// a without absorption.
    pub fn effective_adsorption(&self, charge: f64) -> f64 {
        match self.absorption_capacity {
            Some(cap) => self.adsorption * (1.0 - charge / cap).max(0.0),
            None => self.adsorption,
        }
    }

    /// The decay rate at normal current density `i_n`, 1/s: d, plus a|i_n|/α_max when saturating.
    fn decay_rate(&self, i_n: f64) -> f64 {
        self.decay_rate_at(self.uptake(i_n), i_n)
    }

    /// [`Self::decay_rate`] with the adsorption coefficient `a` in place of the law's own.
    fn decay_rate_at(&self, a: f64, i_n: f64) -> f64 {
        match self.saturation {
            Some(max) => self.dissociation + a * i_n.abs() / max,
            None => self.dissociation,
        }
    }

    /// dα/dt at state `alpha` with normal current density `i_n` = i·n (mA/mm²), for a fresh
    /// gel (no charge passed yet when the law absorbs).
    pub fn rate(&self, alpha: f64, i_n: f64) -> f64 {
        let rate = -self.uptake(i_n) * i_n - self.decay_rate(i_n) * alpha;
        if self.is_one_sided() && alpha <= 0.0 {
            rate.max(0.0)
        } else {
            rate
        }
    }

    /// The value α tends to under a constant `i_n` (None when the decay rate is 0: it grows
    /// without bound), without absorption.
    pub fn equilibrium(&self, i_n: f64) -> Option<f64> {
        let rate = self.decay_rate(i_n);
        let limit = (rate > 0.0).then(|| -self.uptake(i_n) * i_n / rate);
        match self.desorption_ratio {
            Some(_) => limit.map(|a| a.max(0.0)),
            None => limit,
        }
    }

    /// The exact solution after time `t` from `alpha0` under a constant `i_n` (without
    /// absorption).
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
            capacity: self.absorption_capacity,
            desorption_ratio: self.desorption_ratio,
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

/// The factor on a under the one-sided law with ratio `ratio`: r where the current leaves the
/// element (i·n > 0), else 1 (and 1 under the signed law, None).
fn stripping_factor(ratio: Option<f64>, i_n: f64) -> f64 {
    match ratio {
        Some(r) if i_n > 0.0 => r,
        _ => 1.0,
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

/// The mean of max(0, 1 − q / `capacity`) over a step in which q grows linearly from `q0` to
/// `q1` ≥ `q0`: the mean of a_eff / a over the step, exact.
pub fn mean_activity(capacity: f64, q0: f64, q1: f64) -> f64 {
    let (u0, u1) = (1.0 - q0 / capacity, 1.0 - q1 / capacity);
    if u1 >= 0.0 {
        0.5 * (u0 + u1)
    } else if u0 > 0.0 {
        // Positive over the fraction u0 / (u0 − u1) of the step, falling from u0 to 0.
        0.5 * u0 * u0 / (u0 - u1)
    } else {
        0.0
    }
}

impl AdsorptionStep {
    /// α after one step, with `i_n` = i·n held over the step: the law without absorption (an
    /// absorbing law's elements advance with [`Self::apply_absorbing`]).
    #[inline]
    pub fn apply(&self, alpha: f64, i_n: f64) -> f64 {
        self.advance(alpha, i_n, 1.0)
    }

    /// α after one step with the uptake coefficient scaled by `activity` (1 without
    /// absorption; a factor of 1 leaves every product bit for bit as it was).
    #[inline]
    fn advance(&self, alpha: f64, i_n: f64, activity: f64) -> f64 {
        let scale = stripping_factor(self.desorption_ratio, i_n) * activity;
        let next = match &self.saturating {
            // The gain is linear in a, the decay does not depend on it.
            None => self.decay * alpha - scale * self.gain * i_n,
            Some(s) => {
                let a = scale * s.law.adsorption;
                let (decay, gain) =
                    linear_step(s.integrator, a, s.law.decay_rate_at(a, i_n), self.dt);
                decay * alpha - gain * i_n
            }
        };
        // Monotone over a held step: where it would cross 0 the sites are empty, and stay so.
        match self.desorption_ratio {
            Some(_) => next.max(0.0),
            None => next,
        }
    }

    /// The occupancies of a strip's two faces after one step, `faces[0]` the face whose
    /// outward normal the signed `i_n` is taken along and `faces[1]` the opposite one, with
    /// the charge density `charge` both have passed; returns them and the charge after the
    /// step. The signed state of a one-dimensional model is `faces[0] − faces[1]`.
    #[inline]
    pub fn apply_faces(&self, faces: [f64; 2], charge: f64, i_n: f64) -> ([f64; 2], f64) {
        let (front, q) = self.apply_absorbing(faces[0], charge, i_n);
        let (back, _) = self.apply_absorbing(faces[1], charge, -i_n);
        ([front, back], q)
    }

    /// Whether the step reads and advances the passed charge ([`Self::apply_absorbing`]).
    pub fn absorbs(&self) -> bool {
        self.capacity.is_some()
    }

    /// (α, q) after one step from `alpha` and the passed charge density `charge` (mC/mm²),
    /// with `i_n` held: q grows by |i_n|·dt and a is replaced by the exact mean of a_eff over
    /// the step. Without absorption, α as [`Self::apply`] gives it (q still counts the charge).
    #[inline]
    pub fn apply_absorbing(&self, alpha: f64, charge: f64, i_n: f64) -> (f64, f64) {
        let q1 = charge + i_n.abs() * self.dt;
        let Some(cap) = self.capacity else {
            return (self.apply(alpha, i_n), q1);
        };
        let activity = mean_activity(cap, charge, q1);
        (self.advance(alpha, i_n, activity), q1)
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

    /// Steps `steps` of `dt` under a held `i_n` from α = q = 0; (α, q) at the end.
    fn absorbing_run(law: &AdsorptionLaw, dt: f64, steps: usize, i_n: f64) -> (f64, f64) {
        let s = law.step(Integrator::Exact, dt);
        (0..steps).fold((0.0, 0.0), |(a, q), _| s.apply_absorbing(a, q, i_n))
    }

    /// Analytic: with i_n = −I held from α = q = 0, q = I t and a_eff = a (1 − I t / q_cap)
    /// until t_cap = q_cap / I, so dα/dt = A − B t − d α with A = a I, B = a I² / q_cap:
    /// α(t) = (A/d + B/d²)(1 − e^(−d t)) − (B/d) t, then α(t_cap) e^(−d (t − t_cap)).
    fn absorbing_closed_form(a: f64, d: f64, i: f64, cap: f64, t: f64) -> f64 {
        let (big_a, big_b) = (a * i, a * i * i / cap);
        let rise = |t: f64| (big_a / d + big_b / (d * d)) * -(-d * t).exp_m1() - big_b / d * t;
        let t_cap = cap / i;
        if t <= t_cap {
            rise(t)
        } else {
            rise(t_cap) * (-d * (t - t_cap)).exp()
        }
    }

    #[test]
    fn without_capacity_absorption_changes_nothing_bit_for_bit() {
        // The option off is today's law: the same step, the same α to the last bit, for both
        // integrators, linear and saturating, whatever the charge already passed.
        for integrator in [Integrator::Exact, Integrator::Explicit] {
            for saturation in [None, Some(0.3)] {
                let law = AdsorptionLaw::new(2.19e-2, 2.01e-3).saturating(saturation);
                let off = law.absorbing(None);
                assert_eq!(law, off);
                let (s, t) = (law.step(integrator, 0.7), off.step(integrator, 0.7));
                assert_eq!(s, t);
                assert!(!t.absorbs());
                let (mut a, mut b, mut q) = (0.0f64, 0.0f64, 0.0);
                for k in 0..500 {
                    let i_n = 0.3 * (k as f64 * 0.05).sin();
                    a = s.apply(a, i_n);
                    (b, q) = t.apply_absorbing(b, q, i_n);
                    assert_eq!(a.to_bits(), b.to_bits());
                }
                assert!(q > 0.0);
            }
        }
    }

    #[test]
    fn held_current_activity_falls_linearly_with_charge_to_zero() {
        // a_eff = a (1 − q/q_cap) on [0, q_cap], 0 beyond.
        let law = AdsorptionLaw::new(2.0e-2, 0.0).absorbing(Some(600.0));
        assert!(law.absorbs());
        for q in [0.0, 150.0, 300.0, 450.0, 600.0, 900.0] {
            let want = 2.0e-2 * (1.0 - q / 600.0f64).max(0.0);
            assert!(
                (law.effective_adsorption(q) - want).abs() < 1e-18,
                "q = {q}"
            );
        }
        // Analytic, d = 0, i_n = −I: α(t) = a I (t − I t² / (2 q_cap)) up to t_cap = q_cap / I
        // = 2000 s, where it stops at a q_cap / 2 = 6.0 and stays. Steps of 0.7 s put t_cap
        // inside a step; the exact mean of a_eff makes every step exact to rounding.
        let i = 0.3;
        for (steps, t) in [
            (1000usize, 700.0),
            (2000, 1400.0),
            (3000, 2100.0),
            (6000, 4200.0),
        ] {
            let (alpha, q) = absorbing_run(&law, 0.7, steps, -i);
            let tc = f64::min(t, 2000.0);
            let want = 2.0e-2 * i * (tc - i * tc * tc / (2.0 * 600.0));
            assert!(
                (alpha - want).abs() < 1e-12 * want,
                "t = {t}: {alpha} vs {want}"
            );
            assert!((q - i * t).abs() < 1e-9 * q);
        }
        // Past q_cap the element neither adsorbs nor (d = 0) changes.
        let s = law.step(Integrator::Exact, 1.0);
        let (alpha, q) = s.apply_absorbing(6.0, 700.0, -i);
        assert_eq!((alpha, q), (6.0, 700.3));
        let saturating = law.saturating(Some(10.0)).step(Integrator::Exact, 1.0);
        assert_eq!(saturating.apply_absorbing(6.0, 700.0, -i), (6.0, 700.3));
        // The mean activity of a step that crosses q_cap is the area of its positive part.
        assert!((mean_activity(600.0, 594.0, 606.0) - 0.0025).abs() < 1e-15);
        assert_eq!(mean_activity(600.0, 600.0, 612.0), 0.0);
        assert_eq!(mean_activity(600.0, 300.0, 300.0), 0.5);
    }

    /// Tolerance of the absorbing exact step at dt = 1 s against the closed form (a = 2.19e-2,
    /// d = 2.01e-3, 0.3 mA/mm² held, q_cap = 1700 mC/mm², to 8000 s), relative to the peak α.
    /// The mean a_eff misses only the tilt of the source within a step, a local error
    /// ≈ a I² d dt³ / (12 q_cap), so the error is second order in dt.
    const ABSORBING_STEP_TOLERANCE: f64 = 1e-6;

    #[test]
    fn absorbing_step_is_second_order_against_the_closed_form_and_fine_steps() {
        let (a, d, i, cap) = (2.19e-2, 2.01e-3, 0.3, 1700.0);
        let law = AdsorptionLaw::new(a, d).absorbing(Some(cap));
        let peak = absorbing_closed_form(a, d, i, cap, cap / i);
        let worst = |dt: f64| {
            let s = law.step(Integrator::Exact, dt);
            let (mut alpha, mut q, mut worst) = (0.0, 0.0, 0.0f64);
            let steps = (8000.0 / dt).round() as usize;
            for k in 1..=steps {
                (alpha, q) = s.apply_absorbing(alpha, q, -i);
                let want = absorbing_closed_form(a, d, i, cap, k as f64 * dt);
                worst = worst.max((alpha - want).abs() / peak);
            }
            worst
        };
        let (e1, e2) = (worst(1.0), worst(0.5));
        assert!(e1 < ABSORBING_STEP_TOLERANCE, "dt 1 s: {e1:.3e}");
        assert!((e1 / e2 - 4.0).abs() < 0.5, "order: {e1:.3e} / {e2:.3e}");
        // A fine-step reference (dt = 1e-3 s) agrees with the closed form and with dt = 1 s.
        let fine = absorbing_run(&law, 1e-3, 6_000_000, -i).0;
        let coarse = absorbing_run(&law, 1.0, 6000, -i).0;
        let exact = absorbing_closed_form(a, d, i, cap, 6000.0);
        assert!((fine - exact).abs() < 1e-9 * peak, "{fine} vs {exact}");
        assert!((coarse - fine).abs() < ABSORBING_STEP_TOLERANCE * peak);
        eprintln!("absorbing step error: dt 1 s {e1:.3e}, dt 0.5 s {e2:.3e} of the peak");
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

    /// A flux history with reversals, pauses and a change of magnitude (mA/mm², per 1 s step).
    fn reversing_flux(k: usize) -> f64 {
        match (k / 40) % 4 {
            0 => -0.1,
            1 => 0.25,
            2 => 0.0,
            _ => -0.05 * (1.0 + (k % 7) as f64),
        }
    }

    #[test]
    fn one_sided_faces_without_desorption_follow_the_signed_law() {
        // Analytic: at r = 0 a face loses surfactant only by d, so the difference of a strip's
        // two faces obeys d(t − b)/dt = −a f − d (t − b), the signed law [2.7] itself, whatever
        // the flux history; neither face is ever stripped to 0, and both keep filling.
        for integrator in [Integrator::Exact, Integrator::Explicit] {
            for saturation in [None, Some(0.3)] {
                // Saturating, each face's decay is its own: only the bounds are the same.
                let base = AdsorptionLaw::new(2.19e-2, 2.01e-3).saturating(saturation);
                let signed = base.step(integrator, 1.0);
                let one_sided = base.one_sided(Some(0.0)).step(integrator, 1.0);
                let (mut alpha, mut faces) = (0.0, [0.0; 2]);
                for k in 0..400 {
                    let f = reversing_flux(k);
                    alpha = signed.apply(alpha, f);
                    faces = one_sided.apply_faces(faces, 0.0, f).0;
                    if saturation.is_none() {
                        assert!((faces[0] - faces[1] - alpha).abs() < 1e-12, "step {k}");
                    }
                    assert!(faces[0] >= 0.0 && faces[1] >= 0.0);
                    if let Some(max) = saturation {
                        assert!(faces[0] < max && faces[1] < max, "{faces:?}");
                    }
                }
                if saturation.is_none() {
                    assert!(faces[0] > 0.1 && faces[1] > 0.1, "{faces:?}");
                }
            }
        }
    }

    #[test]
    fn one_sided_desorption_stops_at_empty_sites() {
        // Analytic: with α0 on a face and the current leaving it (i·n = f > 0), r = 1,
        // α(t) = (α0 + a f / d) e^(−d t) − a f / d until it reaches 0 at
        // t0 = ln(1 + α0 d / (a f)) / d, then 0 for good. Stepped exactly at dt = 1 s it
        // matches to 1e-12 and is exactly 0 from the first step past t0.
        let (a, d, f, alpha0) = (2.19e-2, 2.01e-3, 0.1, 0.05);
        let law = AdsorptionLaw::new(a, d).one_sided(Some(1.0));
        let s = law.step(Integrator::Exact, 1.0);
        let t0 = (1.0 + alpha0 * d / (a * f)).ln() / d;
        let mut alpha = alpha0;
        for k in 1..=60 {
            alpha = s.apply(alpha, f);
            let t = k as f64;
            let want = ((alpha0 + a * f / d) * (-d * t).exp() - a * f / d).max(0.0);
            assert!((alpha - want).abs() < 1e-12, "t {t}: {alpha} vs {want}");
            if t > t0 {
                assert_eq!(alpha, 0.0, "t {t}");
            }
        }
        assert!(t0 > 20.0 && t0 < 25.0, "t0 {t0}");
        // The rate and the limit agree: nothing to remove from an empty face.
        assert_eq!(law.rate(0.0, f), 0.0);
        assert_eq!(law.equilibrium(f), Some(0.0));
        assert!((law.equilibrium(-f).unwrap() - a * f / d).abs() < 1e-12);
    }

    #[test]
    fn desorption_ratio_scales_the_stripping_and_not_the_uptake() {
        // At ratio r a leaving current strips a face at r·a·f (d = 0: exactly linear in time)
        // and an entering current adsorbs at a·f whatever r. So a strip reversed from α on
        // its front face changes its signed state at (1 + r)·a·f while the front still holds
        // surfactant: the signed law's rate at r = 0, twice it at r = 1.
        let (a, f, alpha0) = (2.0e-2, 0.1, 0.05);
        for r in [0.0, 0.25, 1.0] {
            let s = AdsorptionLaw::new(a, 0.0)
                .one_sided(Some(r))
                .step(Integrator::Exact, 1.0);
            assert!((s.apply(0.0, -f) - a * f).abs() < 1e-15);
            assert!((s.apply(alpha0, f) - (alpha0 - r * a * f)).abs() < 1e-15);
            let (faces, _) = s.apply_faces([alpha0, 0.0], 0.0, f);
            let change = alpha0 - (faces[0] - faces[1]);
            assert!(
                (change - (1.0 + r) * a * f).abs() < 1e-15,
                "r {r}: {change}"
            );
        }
    }
}
