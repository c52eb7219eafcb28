//! The command line's forms of a joint calibration: `--observe [DESIGN:]NAME@T=V[±TOL[%]]`
//! and `--param P` with `--tie A/B`.

use super::{Parameter, Tolerance};
use crate::design::Override;
use crate::fit::calibrate::{Target, split_observation};

/// `--observe` as written: `[DESIGN:]NAME@T=V[±TOL[%]]`.
#[derive(Debug, Clone, PartialEq)]
pub struct ObservationSpec {
    /// The design path before the `:`, if any.
    pub design: Option<String>,
    pub target: Target,
    pub tolerance: Option<Tolerance>,
}

const EXAMPLE: &str = "designs/tip-swing.toml:tip_y@20=6.1 (or tip_y@20=6.1±0.2, ±3%)";

impl ObservationSpec {
    /// Parses `[DESIGN:]NAME@T=V[±TOL[%]]` (`+-` for `±`).
    pub fn parse(s: &str) -> Result<ObservationSpec, String> {
        let (head, tail) = s
            .rsplit_once('@')
            .ok_or_else(|| format!("{s}: missing `@`; expected e.g. {EXAMPLE}"))?;
        let (design, name) = match head.rsplit_once(':') {
            Some((d, _)) if d.trim().is_empty() => {
                return Err(format!(
                    "{s}: no design before the `:`; expected e.g. {EXAMPLE}"
                ));
            }
            Some((d, n)) => (Some(d.trim().to_string()), n),
            None => (None, head),
        };
        let (point, tolerance) = match tail.split_once('±').or_else(|| tail.split_once("+-")) {
            Some((p, t)) => (p, Some(parse_tolerance(s, t)?)),
            None => (tail, None),
        };
        let short = format!("{name}@{point}");
        let (name, time, value) = split_observation(&short, EXAMPLE).map_err(|e| {
            let why = e.strip_prefix(&format!("{short}: ")).unwrap_or(&e);
            format!("{s}: {why}")
        })?;
        if name.is_empty() {
            return Err(format!(
                "{s}: no observable before `@`; expected e.g. {EXAMPLE}"
            ));
        }
        Ok(ObservationSpec {
            design,
            target: Target {
                observable: name.to_string(),
                time,
                value,
            },
            tolerance,
        })
    }
}

fn parse_tolerance(s: &str, t: &str) -> Result<Tolerance, String> {
    let t = t.trim();
    let (number, relative) = match t.strip_suffix('%') {
        Some(n) => (n.trim(), true),
        None => (t, false),
    };
    match number.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(if relative {
            Tolerance::Relative(v / 100.0)
        } else {
            Tolerance::Absolute(v)
        }),
        _ => Err(format!(
            "{s}: the tolerance `{t}` must be a number > 0 (the observable's unit, or % of the \
             value); expected e.g. {EXAMPLE}"
        )),
    }
}

impl Parameter {
    /// The parameters of `--param P` (repeatable) and `--tie A/B`: A/B stays at the start's
    /// ratio, and whichever of A and B is a `--param` carries the other.
    pub fn from_args(params: &[String], ties: &[String]) -> Result<Vec<Parameter>, String> {
        let mut out: Vec<Parameter> = Vec::new();
        for p in params {
            let path = p.trim();
            check_path(path).map_err(|e| format!("--param {p}: {e}"))?;
            if out.iter().any(|q| q.path == path) {
                return Err(format!("--param {path} is given twice"));
            }
            out.push(Parameter {
                path: path.to_string(),
                tied: Vec::new(),
            });
        }
        for t in ties {
            let bad = |m: &str| {
                format!(
                    "--tie {t}: {m}; expected e.g. --param material.youngs_modulus --tie \
                     material.youngs_modulus/material.density (E/ρ held)"
                )
            };
            let (a, b) = t.split_once('/').ok_or_else(|| bad("missing `/`"))?;
            let (a, b) = (a.trim(), b.trim());
            if a.is_empty() || b.is_empty() || a == b {
                return Err(bad("two different paths are needed"));
            }
            for path in [a, b] {
                check_path(path).map_err(|e| format!("--tie {t}: {e}"))?;
            }
            let lead = |x: &str| out.iter().position(|q| q.path == x);
            let (leader, follower) = match (lead(a), lead(b)) {
                (Some(k), None) => (k, b),
                (None, Some(k)) => (k, a),
                (Some(_), Some(_)) => {
                    return Err(bad(
                        "both are --param: a tie makes one follow the other, so give only one \
                         as --param",
                    ));
                }
                (None, None) => {
                    return Err(bad(
                        "neither is a --param: give the one to fit as --param, the other \
                         follows it",
                    ));
                }
            };
            if out.iter().any(|q| q.tied.iter().any(|x| x == follower)) {
                return Err(bad(&format!("{follower} is tied twice")));
            }
            out[leader].tied.push(follower.to_string());
        }
        Ok(out)
    }
}

/// A `--set` path's syntax, with `Override::parse`'s reason.
fn check_path(path: &str) -> Result<(), String> {
    let probe = format!("{path}=1");
    Override::parse(&probe).map(|_| ()).map_err(|e| {
        e.strip_prefix(&format!("--set {probe}: "))
            .unwrap_or(&e)
            .to_string()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn observations_parse_with_design_and_tolerance() {
        let o = ObservationSpec::parse("designs/tip-swing.toml:tip_y@20=6.1").unwrap();
        assert_eq!(o.design.as_deref(), Some("designs/tip-swing.toml"));
        assert_eq!(o.target.observable, "tip_y");
        assert_eq!((o.target.time, o.target.value), (20.0, 6.1));
        assert_eq!(o.tolerance, None);
        let o = ObservationSpec::parse("tip_x@30=12.5±0.2").unwrap();
        assert_eq!(o.design, None);
        assert_eq!(o.tolerance, Some(Tolerance::Absolute(0.2)));
        let o = ObservationSpec::parse("a/b.toml:tip_x@30=12.5+-3%").unwrap();
        assert_eq!(o.tolerance, Some(Tolerance::Relative(0.03)));
        for (bad, why) in [
            ("tip_x=3", "missing `@`"),
            (":tip_x@3=1", "no design"),
            ("d.toml:@3=1", "no observable"),
            ("tip_x@3=1±0", "tolerance"),
            ("tip_x@3=1±x%", "tolerance"),
            ("tip_x@-3=1", "> 0 s"),
        ] {
            let e = ObservationSpec::parse(bad).unwrap_err();
            assert!(e.contains(why) && e.starts_with(bad), "{bad}: {e}");
        }
    }

    #[test]
    fn ties_follow_the_parameter_whichever_side_it_is() {
        let args = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        let p = Parameter::from_args(
            &args(&["material.youngs_modulus", "solution.conductivity"]),
            &args(&["material.density/material.youngs_modulus"]),
        )
        .unwrap();
        assert_eq!(p[0].tied, vec!["material.density".to_string()]);
        assert!(p[1].tied.is_empty());
        for (params, ties, why) in [
            (&["a.b"][..], &["a.b/c.d", "c.d/a.b"][..], "tied twice"),
            (&["a.b", "c.d"], &["a.b/c.d"], "both are --param"),
            (&["a.b"], &["x.y/c.d"], "neither is a --param"),
            (&["a.b"], &["a.b"], "missing `/`"),
            (&["a.b", "a.b"], &[], "given twice"),
            (&["a..b"], &[], "--param a..b"),
        ] {
            let e = Parameter::from_args(&args(params), &args(ties)).unwrap_err();
            assert!(e.contains(why), "{params:?} {ties:?}: {e}");
        }
    }
}
