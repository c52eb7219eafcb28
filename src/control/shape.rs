//! The book's performance functions for shaping a fixed-ended strip (docs/physics.md §6.2): scores of the
//! final tangent-angle profile θ(s) that are large for the letters C, S, E, J and L, and the
//! polarity symbol strings that drive the search for them.

use serde::Serialize;

/// A target shape of docs/physics.md §6.2.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Letter {
    /// f1 = θ_0 − θ_1: one half-wave.
    C,
    /// f2 = 2 θ_½ − θ_0 − θ_1: two half-waves.
    S,
    /// f3 = θ_0 − 2 θ_⅓ + 2 θ_⅔ − θ_1: three half-waves.
    E,
    /// f01 = (θ_½ − θ_1) − (θ_½ − θ_0)²: straight root, curved tip.
    J,
    /// f10 = (θ_0 − θ_½) − (θ_½ − θ_1)²: curved root, straight tip.
    L,
}

impl Letter {
    pub const ALL: [Letter; 5] = [Letter::C, Letter::S, Letter::E, Letter::J, Letter::L];

    pub fn name(self) -> &'static str {
        match self {
            Letter::C => "C",
            Letter::S => "S",
            Letter::E => "E",
            Letter::J => "J",
            Letter::L => "L",
        }
    }

    /// The performance function of this letter for the tangent-angle profile `theta`
    /// (see [`angle_at`] for how the profile is read at normalised arc length s).
    pub fn score(self, theta: &[f64]) -> f64 {
        let t = |s: f64| angle_at(theta, s);
        match self {
            Letter::C => t(0.0) - t(1.0),
            Letter::S => 2.0 * t(0.5) - t(0.0) - t(1.0),
            Letter::E => t(0.0) - 2.0 * t(1.0 / 3.0) + 2.0 * t(2.0 / 3.0) - t(1.0),
            Letter::J => (t(0.5) - t(1.0)) - (t(0.5) - t(0.0)).powi(2),
            Letter::L => (t(0.0) - t(0.5)) - (t(0.5) - t(1.0)).powi(2),
        }
    }
}

/// The tangent angle at normalised arc length `s` ∈ [0, 1] of a chain whose links have
/// tangent angles `theta` (root first). Each link's angle belongs to its midpoint, at
/// s = (j + ½)/n; between midpoints the angle is interpolated linearly, beyond the first and
/// last midpoint it is that link's angle — so θ_0 is the first free link's angle (the root
/// joint at the clamp included) and θ_1 the tip link's, the tip angle.
pub fn angle_at(theta: &[f64], s: f64) -> f64 {
    let n = theta.len();
    if n == 0 {
        return 0.0;
    }
    let x = s * n as f64 - 0.5;
    if x <= 0.0 {
        return theta[0];
    }
    if x >= (n - 1) as f64 {
        return theta[n - 1];
    }
    let j = x.floor() as usize;
    let f = x - j as f64;
    theta[j] * (1.0 - f) + theta[j + 1] * f
}

/// The symbols of an `len`-symbol polarity string coded in the bits of `code`, first symbol
/// in the most significant bit: 0 = upper plate anodic (the strip bends up, θ grows),
/// 1 = the other polarity (gelcad's convention, docs/physics.md §6.2).
pub fn symbols(code: u32, len: u32) -> Vec<u8> {
    (0..len)
        .map(|k| ((code >> (len - 1 - k)) & 1) as u8)
        .collect()
}

/// A symbol string as text, e.g. "00101101".
pub fn symbol_string(symbols: &[u8]) -> String {
    symbols
        .iter()
        .map(|s| if *s == 0 { '0' } else { '1' })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_uniform_arc_scores_as_c_only() {
        // θ falling linearly from 0 to −π along the strip: a C curled clockwise.
        let n = 16;
        let theta: Vec<f64> = (0..n)
            .map(|j| -std::f64::consts::PI * (j as f64 + 0.5) / n as f64)
            .collect();
        let c = Letter::C.score(&theta);
        assert!((c - std::f64::consts::PI * 15.0 / 16.0).abs() < 1e-12);
        // Linear θ: θ_½ is the mean of θ_0 and θ_1, so S scores zero.
        assert!(Letter::S.score(&theta).abs() < 1e-12);
    }

    #[test]
    fn symbols_read_most_significant_first() {
        assert_eq!(symbols(0b1000_0001, 8), vec![1, 0, 0, 0, 0, 0, 0, 1]);
        assert_eq!(symbol_string(&symbols(5, 4)), "0101");
    }
}
