//! Numbers in messages, readable at every magnitude: `{}` spells 1e300 out in 301 digits.

use std::fmt;

/// A number as messages print it: `{}` for moderate magnitudes (0.25, 1500, -3), `{:e}` for
/// |x| ≥ 1e6 or 0 < |x| < 1e-4 (1e300, -2.5e-9). Zero, infinities and NaN print as `{}` does.
/// A precision applies to either form: `{:.3}` gives 0.300 or 1.000e300.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Num(pub f64);

/// [`Num`] of `x`: `format!("got {}", num(x))`.
pub fn num(x: f64) -> Num {
    Num(x)
}

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        let a = x.abs();
        let extreme = x.is_finite() && x != 0.0 && !(1e-4..1e6).contains(&a);
        match (extreme, f.precision()) {
            (true, Some(p)) => write!(f, "{x:.p$e}"),
            (true, None) => write!(f, "{x:e}"),
            (false, Some(p)) => write!(f, "{x:.p$}"),
            (false, None) => write!(f, "{x}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::num;

    #[test]
    fn moderate_numbers_as_written_extreme_ones_in_exponent_form() {
        let shown: Vec<String> = [
            0.25, 1500.0, -3.0, 0.0, 1e-4, 999_999.0, 1e6, 1e300, -1e300, 1e-300, 2.5e-9,
        ]
        .iter()
        .map(|x| num(*x).to_string())
        .collect();
        assert_eq!(
            shown,
            [
                "0.25", "1500", "-3", "0", "0.0001", "999999", "1e6", "1e300", "-1e300", "1e-300",
                "2.5e-9"
            ]
        );
        assert_eq!(
            format!("{:.3} {:.3}", num(0.1 + 0.2), num(1e300)),
            "0.300 1.000e300"
        );
        assert_eq!(num(f64::INFINITY).to_string(), "inf");
        assert_eq!(num(f64::NAN).to_string(), "NaN");
    }
}
