//! The cells of a parameter study: one or two axes, each a design path and its values, and
//! their Cartesian product in a fixed order (the first axis varying slowest), so a cell's index
//! names the same parameter values on every run, machine and shard.

use crate::design::Override;

/// One swept design number: its dotted path and its values as TOML text (what `--set` takes).
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    pub path: String,
    pub values: Vec<String>,
    /// The values as numbers when every one is a number (a heatmap's axis), else `None`.
    pub numbers: Option<Vec<f64>>,
}

/// Largest number of values one axis may hold (a 1000 × 1000 diagram is a cluster's job, and a
/// typo such as `0:100:0.001` should not start a million runs).
pub const MAX_VALUES: usize = 1000;

impl Axis {
    /// Parses `path=lo:hi:step` (lo, lo + step, … up to hi within rounding) or
    /// `path=v1,v2,…` (TOML values; commas inside `[..]`, `{..}` or quotes belong to the value).
    pub fn parse(argument: &str) -> Result<Axis, String> {
        let (path, spec) = argument.split_once('=').ok_or_else(|| {
            format!("--grid {argument}: expected path=lo:hi:step or path=v1,v2,…")
        })?;
        let path = path.trim().to_string();
        // The path is checked like a --set key, with a placeholder value.
        Override::parse(&format!("{path}=0")).map_err(|e| format!("--grid {argument}: {e}"))?;
        let spec = spec.trim();
        let values = if is_range(spec) {
            range(spec).map_err(|e| format!("--grid {argument}: {e}"))?
        } else {
            split_values(spec)
        };
        if values.iter().any(String::is_empty) {
            return Err(format!("--grid {argument}: an empty value"));
        }
        if values.len() > MAX_VALUES {
            return Err(format!(
                "--grid {argument}: {} values, more than the {MAX_VALUES} one axis may hold",
                values.len()
            ));
        }
        Ok(Axis::new(path, values))
    }

    /// An axis of `values` (TOML text) for `path`.
    pub fn new(path: String, values: Vec<String>) -> Axis {
        let numbers: Option<Vec<f64>> = values.iter().map(|v| v.parse::<f64>().ok()).collect();
        Axis {
            path,
            values,
            numbers,
        }
    }
}

fn is_range(spec: &str) -> bool {
    spec.split(':').count() == 3
        && spec
            .split(':')
            .all(|p| p.trim().parse::<f64>().is_ok_and(f64::is_finite))
}

/// `lo:hi:step` → the values, printed with as many decimals as the three numbers carry, so
/// `0:1:0.1` gives `0.3`, not `0.30000000000000004`.
fn range(spec: &str) -> Result<Vec<String>, String> {
    let parts: Vec<&str> = spec.split(':').map(str::trim).collect();
    let num = |s: &str| s.parse::<f64>().unwrap_or(f64::NAN);
    let (lo, hi, step) = (num(parts[0]), num(parts[1]), num(parts[2]));
    if step.is_nan() || step <= 0.0 {
        return Err(format!("the step must be > 0, got {}", parts[2]));
    }
    if hi < lo {
        return Err(format!("hi ({}) is below lo ({})", parts[1], parts[0]));
    }
    let decimals = parts
        .iter()
        .map(|p| {
            let mantissa = p.split(['e', 'E']).next().unwrap_or("");
            mantissa.split_once('.').map_or(0, |(_, d)| d.len())
        })
        .max()
        .unwrap_or(0);
    let n = ((hi - lo) / step * (1.0 + 1e-12) + 1e-9).floor();
    if n + 1.0 > MAX_VALUES as f64 {
        return Err(format!(
            "{} values, more than the {MAX_VALUES} one axis may hold",
            n + 1.0
        ));
    }
    Ok((0..=n as usize)
        .map(|k| trim_zeros(format!("{:.*}", decimals, lo + k as f64 * step)))
        .collect())
}

/// `12.50` → `12.5`, `3.0` → `3`, `-0` → `0`.
fn trim_zeros(s: String) -> String {
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" { "0".into() } else { s }
}

/// Splits `a,b,[c,d]` at the top-level commas (TOML arrays, tables and strings kept whole).
pub fn split_values(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let (mut depth, mut quote, mut start) = (0i32, None, 0);
    for (k, c) in text.char_indices() {
        match (quote, c) {
            (Some(q), _) if c == q => quote = None,
            (Some(_), _) => {}
            (None, '"' | '\'') => quote = Some(c),
            (None, '[' | '{') => depth += 1,
            (None, ']' | '}') => depth -= 1,
            (None, ',') if depth == 0 => {
                out.push(text[start..k].trim().to_string());
                start = k + 1;
            }
            _ => {}
        }
    }
    out.push(text[start..].trim().to_string());
    out
}

/// The study's cells: the product of one or two axes.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    pub axes: Vec<Axis>,
}

/// One cell: its index and the value index on each axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    pub index: usize,
    pub at: Vec<usize>,
}

impl Grid {
    /// A grid of one or two axes with distinct paths.
    pub fn new(axes: Vec<Axis>) -> Result<Grid, String> {
        match axes.len() {
            1 | 2 => {}
            0 => return Err("a sweep needs one --grid (or --param with --values)".into()),
            n => {
                return Err(format!(
                    "{n} --grid axes: a sweep maps one or two parameters (a heatmap); \
                     run one sweep per pair, or fix the others with --set"
                ));
            }
        }
        if axes.len() == 2 && axes[0].path == axes[1].path {
            return Err(format!("--grid {} is given twice", axes[0].path));
        }
        Ok(Grid { axes })
    }

    pub fn len(&self) -> usize {
        self.axes.iter().map(|a| a.values.len()).product()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Every cell, the last axis varying fastest.
    pub fn cells(&self) -> Vec<Cell> {
        (0..self.len())
            .map(|index| {
                let mut at = vec![0; self.axes.len()];
                let mut rest = index;
                for (k, axis) in self.axes.iter().enumerate().rev() {
                    at[k] = rest % axis.values.len();
                    rest /= axis.values.len();
                }
                Cell { index, at }
            })
            .collect()
    }

    /// The `--set` arguments that make cell `cell` from the base design.
    pub fn overrides(&self, cell: &Cell) -> Vec<String> {
        self.axes
            .iter()
            .zip(&cell.at)
            .map(|(a, &k)| format!("{}={}", a.path, a.values[k]))
            .collect()
    }

    /// A cell's label, e.g. `program.step[0].duration=40 program.step[1].duration=30`.
    pub fn label(&self, cell: &Cell) -> String {
        self.overrides(cell).join(" ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_range_prints_as_many_decimals_as_it_was_given() {
        let a = Axis::parse("material.adsorption=0.01:0.03:0.005").unwrap();
        assert_eq!(a.values, ["0.01", "0.015", "0.02", "0.025", "0.03"]);
        let a = Axis::parse("program.step[0].duration=10:100:10").unwrap();
        assert_eq!(a.values.len(), 10);
        assert_eq!(a.values[9], "100");
        assert_eq!(a.numbers.as_ref().unwrap()[2], 30.0);
        let a = Axis::parse("x.y=0:1:0.1").unwrap();
        assert_eq!(a.values[3], "0.3");
    }

    #[test]
    fn a_list_keeps_toml_arrays_whole() {
        let a = Axis::parse("material.swelling=[1,1,1],[1.2,1.2,1]").unwrap();
        assert_eq!(a.values, ["[1,1,1]", "[1.2,1.2,1]"]);
        assert_eq!(a.numbers, None);
    }

    #[test]
    fn bad_axes_say_what_was_expected() {
        assert!(
            Axis::parse("simulate.dt")
                .unwrap_err()
                .contains("path=lo:hi:step")
        );
        assert!(Axis::parse("a=1:0:1").unwrap_err().contains("below lo"));
        assert!(
            Axis::parse("a=0:1:0")
                .unwrap_err()
                .contains("step must be > 0")
        );
        assert!(Axis::parse("a=0:1e6:1").unwrap_err().contains("more than"));
        assert!(Axis::parse("a=1,,2").unwrap_err().contains("empty"));
        let two = || Axis::parse("a=1,2").unwrap();
        assert!(Grid::new(vec![two(), two()]).unwrap_err().contains("twice"));
        let three = vec![
            two(),
            Axis::parse("b=1").unwrap(),
            Axis::parse("c=1").unwrap(),
        ];
        assert!(Grid::new(three).unwrap_err().contains("one or two"));
    }

    #[test]
    fn cells_run_the_last_axis_fastest() {
        let g = Grid::new(vec![
            Axis::parse("a=1,2").unwrap(),
            Axis::parse("b=10,20,30").unwrap(),
        ])
        .unwrap();
        let cells = g.cells();
        assert_eq!(cells.len(), 6);
        assert_eq!(g.overrides(&cells[4]), ["a=2", "b=20"]);
        assert_eq!(cells[4].at, [1, 1]);
    }
}
