//! A study's criterion: an expression over a run's observables (`--score`), evaluated by the
//! `evalexpr` crate on each finished cell.
//!
//! Names an expression may use, for every observable X the model records (docs/result-format.md):
//! `X` its final value, `X_max` and `X_min` its extremes over the run, `X_tmax` and `X_tmin` the
//! times they are first reached; `t_end` the run's end; and the function `at("X", t)`, X at time
//! t (linear between samples). A comparison (`turned_over > 0.5 && center_height_max < 8`) makes
//! each cell pass or fail; a number is a value to map.

use std::collections::BTreeMap;
use std::sync::Arc;

use evalexpr::{
    Context, ContextWithMutableFunctions, ContextWithMutableVariables, DefaultNumericTypes,
    EvalexprError, Function, HashMapContext, Node, Value,
};

use crate::design::validate::UNTIL_OBSERVABLES;

/// The suffixes that turn an observable's name into one of its derived numbers.
const SUFFIXES: &[&str] = &["", "_max", "_min", "_tmax", "_tmin"];

/// A compiled `--score`.
#[derive(Debug, Clone)]
pub struct Score {
    pub text: String,
    tree: Node<DefaultNumericTypes>,
}

/// One cell's score.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ScoreValue {
    Pass(bool),
    Number(f64),
}

impl ScoreValue {
    /// The score as a number (a pass is 1, a fail 0).
    pub fn number(self) -> f64 {
        match self {
            ScoreValue::Pass(b) => f64::from(u8::from(b)),
            ScoreValue::Number(x) => x,
        }
    }

    /// The CSV text: `true`/`false` or the number.
    pub fn text(self) -> String {
        match self {
            ScoreValue::Pass(b) => b.to_string(),
            ScoreValue::Number(x) => x.to_string(),
        }
    }
}

/// The series of one run a score reads: what a cell keeps on disk.
#[derive(Debug, Clone, PartialEq)]
pub struct Observed<'a> {
    pub times: &'a [f64],
    pub series: &'a BTreeMap<String, Vec<f64>>,
}

impl Score {
    /// Compiles `text` and checks that every name it uses is one of the observables' numbers
    /// (or `t_end`), and every function it calls exists.
    pub fn parse(text: &str) -> Result<Score, String> {
        let tree = evalexpr::build_operator_tree::<DefaultNumericTypes>(text)
            .map_err(|e| format!("--score {text}: {e}"))?;
        for name in tree.iter_variable_identifiers() {
            if !known_name(name) {
                let suggestion = UNTIL_OBSERVABLES
                    .iter()
                    .flat_map(|o| SUFFIXES.iter().map(move |s| format!("{o}{s}")))
                    .min_by(|a, b| {
                        strsim::levenshtein(a, name)
                            .cmp(&strsim::levenshtein(b, name))
                            .then(a.cmp(b))
                    })
                    .unwrap_or_default();
                return Err(format!(
                    "--score {text}: unknown name `{name}` (did you mean `{suggestion}`?); \
                     a score reads X, X_max, X_min, X_tmax, X_tmin for an observable X \
                     ({}), t_end, and at(\"X\", t)",
                    UNTIL_OBSERVABLES.join(", ")
                ));
            }
        }
        // A dry run on ones catches what the parser lets through (`a >`, a string result).
        let mut ctx = HashMapContext::<DefaultNumericTypes>::new();
        let dry = |e: EvalexprError<DefaultNumericTypes>| format!("--score {text}: {e}");
        for name in tree.iter_variable_identifiers() {
            ctx.set_value(name.into(), Value::Float(1.0)).map_err(dry)?;
        }
        ctx.set_function("at".into(), Function::new(|_| Ok(Value::Float(1.0))))
            .map_err(dry)?;
        match tree.eval_with_context(&ctx).map_err(dry)? {
            Value::Boolean(_) | Value::Float(_) | Value::Int(_) => {}
            other => {
                return Err(format!(
                    "--score {text}: gives {other}, not a number or a comparison"
                ));
            }
        }
        Ok(Score {
            text: text.to_string(),
            tree,
        })
    }

    /// The observables the score reads (for the model check: a kinematic scene has six).
    pub fn observables(&self) -> Vec<String> {
        let mut names: Vec<String> = self
            .tree
            .iter_variable_identifiers()
            .filter_map(|n| {
                SUFFIXES[1..]
                    .iter()
                    .find_map(|s| n.strip_suffix(s).filter(|b| UNTIL_OBSERVABLES.contains(b)))
                    .or(Some(n))
                    .filter(|b| UNTIL_OBSERVABLES.contains(b))
                    .map(str::to_string)
            })
            .collect();
        names.sort();
        names.dedup();
        names
    }

    /// The score of one run.
    pub fn evaluate(&self, run: &Observed<'_>) -> Result<ScoreValue, String> {
        let mut ctx = HashMapContext::<DefaultNumericTypes>::new();
        let fail = |e: EvalexprError<DefaultNumericTypes>| format!("--score {}: {e}", self.text);
        let t_end = run.times.last().copied().unwrap_or(0.0);
        ctx.set_value("t_end".into(), Value::Float(t_end))
            .map_err(fail)?;
        for (name, s) in run.series {
            let (mut kmax, mut kmin) = (0, 0);
            for (k, v) in s.iter().enumerate() {
                if *v > s[kmax] {
                    kmax = k;
                }
                if *v < s[kmin] {
                    kmin = k;
                }
            }
            let Some(&last) = s.last() else { continue };
            let time = |k: usize| run.times.get(k).copied().unwrap_or(f64::NAN);
            for (suffix, v) in [
                ("", last),
                ("_max", s[kmax]),
                ("_min", s[kmin]),
                ("_tmax", time(kmax)),
                ("_tmin", time(kmin)),
            ] {
                ctx.set_value(format!("{name}{suffix}"), Value::Float(v))
                    .map_err(fail)?;
            }
        }
        // `at` needs its own copy of the series (evalexpr's functions are 'static): made only
        // for an expression that calls it.
        if self.tree.iter_function_identifiers().any(|f| f == "at") {
            self.set_at(&mut ctx, run)?;
        }

        let missing: Vec<&str> = self
            .tree
            .iter_variable_identifiers()
            .filter(|n| ctx.get_value(n).is_none())
            .collect();
        if let Some(name) = missing.first() {
            return Err(format!(
                "--score {}: this run has no `{name}` (it records: {})",
                self.text,
                run.series.keys().cloned().collect::<Vec<_>>().join(", ")
            ));
        }
        match self.tree.eval_with_context(&ctx).map_err(fail)? {
            Value::Boolean(b) => Ok(ScoreValue::Pass(b)),
            Value::Float(x) => Ok(ScoreValue::Number(x)),
            Value::Int(i) => Ok(ScoreValue::Number(i as f64)),
            other => Err(format!(
                "--score {}: gives {other}, not a number or a comparison",
                self.text
            )),
        }
    }

    /// Adds `at("X", t)`, X at time t of `run`, to `ctx`.
    fn set_at(
        &self,
        ctx: &mut HashMapContext<DefaultNumericTypes>,
        run: &Observed<'_>,
    ) -> Result<(), String> {
        let fail = |e: EvalexprError<DefaultNumericTypes>| format!("--score {}: {e}", self.text);
        let times: Arc<Vec<f64>> = Arc::new(run.times.to_vec());
        let series: Arc<BTreeMap<String, Vec<f64>>> = Arc::new(run.series.clone());
        ctx.set_function(
            "at".into(),
            Function::new(move |arg: &Value<DefaultNumericTypes>| {
                let args = arg.as_fixed_len_tuple(2)?;
                let name = args[0].as_string()?;
                let t = args[1].as_number()?;
                let s = series.get(&name).ok_or_else(|| {
                    EvalexprError::CustomMessage(format!("at(\"{name}\", …): no such observable"))
                })?;
                crate::sim::series_at(&times, s, t)
                    .map(Value::Float)
                    .ok_or_else(|| {
                        EvalexprError::CustomMessage(format!(
                            "at(\"{name}\", {t}): the run ended before {t} s"
                        ))
                    })
            }),
        )
        .map_err(fail)?;
        Ok(())
    }
}

fn known_name(name: &str) -> bool {
    name == "t_end"
        || SUFFIXES.iter().any(|s| {
            name.strip_suffix(s)
                .is_some_and(|b| UNTIL_OBSERVABLES.contains(&b))
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run() -> (Vec<f64>, BTreeMap<String, Vec<f64>>) {
        let times = vec![0.0, 10.0, 20.0, 30.0];
        let mut series = BTreeMap::new();
        series.insert("center_height".to_string(), vec![0.5, 3.0, 6.0, 2.0]);
        series.insert("turned_over".to_string(), vec![0.0, 0.0, 1.0, 1.0]);
        (times, series)
    }

    #[test]
    fn a_score_reads_finals_extremes_their_times_and_samples() {
        let (times, series) = run();
        let o = Observed {
            times: &times,
            series: &series,
        };
        let eval = |t: &str| Score::parse(t).unwrap().evaluate(&o).unwrap();
        assert_eq!(eval("center_height"), ScoreValue::Number(2.0));
        assert_eq!(eval("center_height_max"), ScoreValue::Number(6.0));
        assert_eq!(eval("center_height_tmax"), ScoreValue::Number(20.0));
        assert_eq!(eval("at(\"center_height\", 15)"), ScoreValue::Number(4.5));
        assert_eq!(eval("t_end"), ScoreValue::Number(30.0));
        assert_eq!(
            eval("turned_over > 0.5 && center_height_max < 8"),
            ScoreValue::Pass(true)
        );
    }

    #[test]
    fn bad_scores_name_what_is_wrong() {
        let e = Score::parse("center_hieght > 1").unwrap_err();
        assert!(e.contains("unknown name `center_hieght`"), "{e}");
        assert!(e.contains("did you mean `center_height`"), "{e}");
        assert!(Score::parse("center_height >").is_err());
        let (times, series) = run();
        let o = Observed {
            times: &times,
            series: &series,
        };
        let e = Score::parse("at(\"center_height\", 40)")
            .unwrap()
            .evaluate(&o)
            .unwrap_err();
        assert!(e.contains("ended before 40"), "{e}");
        let e = Score::parse("tip_x").unwrap().evaluate(&o).unwrap_err();
        assert!(e.contains("no `tip_x`"), "{e}");
        assert_eq!(
            Score::parse("tip_x_max + center_height")
                .unwrap()
                .observables(),
            ["center_height", "tip_x"]
        );
    }
}
