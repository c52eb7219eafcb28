//! Program search (`gelcad search`, docs/physics.md §6.2): every polarity string of a length at
//! every interval of a list, run as a [`Study`](super::Study) (in parallel, resumable), ranked
//! by one of the book's performance functions f1, f2, f3, f01, f10 of the strip's final shape or
//! by an expression over the observables, and the best written back as a runnable design.
//!
//! A string and its complement are run once: the complement drives the mirror image (the
//! kinematic strip in a uniform field has no gravity, so reversing every polarity negates every
//! tangent angle), so a performance function scores the complement on the negated shape. An
//! expression over observables has no such mirror and runs every string.

use crate::control::shape::Letter;
use crate::design::Design;

use super::cells::CellRecord;
use super::grid::Grid;
use super::score::{Observed, Score};

/// What a search ranks by.
#[derive(Debug, Clone)]
pub enum Objective {
    /// A performance function of the final tangent angles (`f1` … `f10`).
    Shape(Letter),
    /// An expression over the observables (`study::score`).
    Expression(Score),
}

impl Objective {
    pub fn parse(text: &str) -> Result<Objective, String> {
        Ok(match text.trim() {
            "f1" => Objective::Shape(Letter::C),
            "f2" => Objective::Shape(Letter::S),
            "f3" => Objective::Shape(Letter::E),
            "f01" => Objective::Shape(Letter::J),
            "f10" => Objective::Shape(Letter::L),
            other => Objective::Expression(Score::parse(other)?),
        })
    }

    /// The name a ranking shows: `f3 (E)` or the expression.
    pub fn name(&self) -> String {
        match self {
            Objective::Shape(l) => format!("{} ({})", function_name(*l), l.name()),
            Objective::Expression(s) => s.text.clone(),
        }
    }

    /// Whether complements are scored on the mirrored shape instead of being run.
    pub fn mirrors(&self) -> bool {
        matches!(self, Objective::Shape(_))
    }
}

/// The book's name of a letter's performance function.
pub fn function_name(l: Letter) -> &'static str {
    match l {
        Letter::C => "f1",
        Letter::S => "f2",
        Letter::E => "f3",
        Letter::J => "f01",
        Letter::L => "f10",
    }
}

/// Largest string length a search enumerates (2^20 strings is already a cluster's job).
pub const MAX_LENGTH: u32 = 20;

/// The strings a search runs: every one of `len` symbols, or with `mirror` those starting with
/// 0 (each stands for its complement too), in order of their binary value.
pub fn strings(len: u32, mirror: bool) -> Result<Vec<String>, String> {
    if !(1..=MAX_LENGTH).contains(&len) {
        return Err(format!(
            "--length {len}: expected 1 to {MAX_LENGTH} symbols"
        ));
    }
    let count = if mirror {
        1u32 << (len - 1)
    } else {
        1u32 << len
    };
    Ok((0..count)
        .map(|code| {
            (0..len)
                .map(|k| {
                    if (code >> (len - 1 - k)) & 1 == 0 {
                        '0'
                    } else {
                        '1'
                    }
                })
                .collect()
        })
        .collect())
}

/// `0110` → `1001`.
pub fn complement(s: &str) -> String {
    s.chars()
        .map(|c| if c == '0' { '1' } else { '0' })
        .collect()
}

/// One ranked program.
#[derive(Debug, Clone, PartialEq)]
pub struct Ranked {
    pub symbols: String,
    /// The interval as swept (text) and as a number, s.
    pub interval: String,
    pub seconds: f64,
    pub score: f64,
    /// Scored on the mirror image of the cell that ran its complement.
    pub mirrored: bool,
    pub cell: usize,
}

/// Every program of the search's `cells` with its score, best first; ties keep the shorter
/// interval, then the lower binary value of the string (the book's enumeration order), so the
/// ranking is deterministic. Failed cells are left out and returned as errors beside it.
pub fn rank(
    grid: &Grid,
    cells: &[CellRecord],
    objective: &Objective,
) -> (Vec<Ranked>, Vec<String>) {
    let mut out = Vec::new();
    let mut errors = Vec::new();
    let at = grid.cells();
    for c in cells {
        let k = &at[c.index].at;
        let symbols = grid.axes[0].values[k[0]].trim_matches('"').to_string();
        let interval = grid.axes[1].values[k[1]].clone();
        let seconds = interval.parse::<f64>().unwrap_or(f64::NAN);
        if let Some(e) = &c.error {
            errors.push(format!("{symbols} at {interval} s: {e}"));
            continue;
        }
        let mut push = |symbols: String, score: f64, mirrored: bool| {
            out.push(Ranked {
                symbols,
                interval: interval.clone(),
                seconds,
                score,
                mirrored,
                cell: c.index,
            })
        };
        match objective {
            Objective::Shape(letter) => {
                if c.shape.is_empty() {
                    errors.push(format!(
                        "{symbols} at {interval} s: no final shape (a performance function \
                         needs the kinematic model's tangent angles)"
                    ));
                    continue;
                }
                let mirror: Vec<f64> = c.shape.iter().map(|t| -t).collect();
                push(symbols.clone(), letter.score(&c.shape), false);
                push(complement(&symbols), letter.score(&mirror), true);
            }
            Objective::Expression(score) => match score.evaluate(&Observed {
                times: &c.times,
                series: &c.series,
            }) {
                Ok(v) => push(symbols, v.number(), false),
                Err(e) => errors.push(format!("{symbols} at {interval} s: {e}")),
            },
        }
    }
    out.sort_by(|a, b| {
        b.score
            .total_cmp(&a.score)
            .then(a.seconds.total_cmp(&b.seconds))
            .then(a.symbols.cmp(&b.symbols))
    });
    (out, errors)
}

/// `ranking.csv`: `rank,symbols,interval,score,mirrored`.
pub fn ranking_csv(ranked: &[Ranked]) -> String {
    let mut out = String::from("rank,symbols,interval,score,mirrored\n");
    for (k, r) in ranked.iter().enumerate() {
        out.push_str(&format!(
            "{},{},{},{},{}\n",
            k + 1,
            r.symbols,
            r.interval,
            r.score,
            r.mirrored
        ));
    }
    out
}

/// The magnitude a search's strings are driven at: the base design's symbol magnitude, or its
/// first step's current density or voltage (as `program.current_density` / `program.voltage`,
/// with the value). A search needs a uniform field.
pub fn magnitude(design: &Design) -> Result<(&'static str, f64), String> {
    if !matches!(design.electrodes, crate::design::Electrodes::Uniform(_)) {
        return Err(
            "a search switches a uniform field's polarity (electrodes.kind = \"uniform\"), as \
             the book's letters did"
                .into(),
        );
    }
    let p = &design.program;
    let first = p.step.first();
    match (
        p.current_density.or(first.and_then(|s| s.current_density)),
        p.voltage.or(first.and_then(|s| s.voltage)),
    ) {
        (Some(i), _) if i != 0.0 => Ok(("current_density", i.abs())),
        (_, Some(v)) if v != 0.0 => Ok(("voltage", v.abs())),
        _ => Err(
            "the base design's first step sets no current density or voltage to drive the \
             strings at: set one, e.g. --set 'program.step[0].current_density=0.1'"
                .into(),
        ),
    }
}

/// The program a search found, as [`design_text`] writes it.
#[derive(Debug, Clone, Copy)]
pub struct Best<'a> {
    pub symbols: &'a str,
    /// Seconds per symbol, as swept.
    pub interval: &'a str,
    /// `("current_density", 0.1)` or `("voltage", …)`.
    pub magnitude: (&'a str, f64),
    /// The design's new `name` and `about`.
    pub name: &'a str,
    pub about: &'a str,
    /// Comment lines put first: how it was found.
    pub provenance: &'a str,
}

/// The base design's text with the search's `--set` arguments written in (those outside
/// `[program]`; an indexed one such as `environment.obstacles[0].radius` is refused), its program
/// replaced by the string `symbols` at `interval` s and `key = value` (the magnitude), its
/// `simulate.duration` dropped (the string's length sets the run), and a provenance comment
/// first. Keeps every other key and comment.
pub fn design_text(
    base: &str,
    overrides: &[crate::design::Override],
    best: &Best<'_>,
) -> Result<String, String> {
    let Best {
        symbols,
        interval,
        magnitude,
        provenance,
        ..
    } = *best;
    let mut doc: toml_edit::DocumentMut =
        base.parse().map_err(|e| format!("the base design: {e}"))?;
    for o in overrides
        .iter()
        .filter(|o| o.path.first().is_some_and(|p| p != "program"))
    {
        let indexed = o.path.iter().any(|s| s.chars().all(|c| c.is_ascii_digit()));
        let (last, parents) = o.path.split_last().ok_or("empty --set path")?;
        if indexed {
            return Err(format!(
                "--set {}: best.toml cannot carry an indexed override; set it in the base design",
                o.argument
            ));
        }
        let value: toml_edit::Value = o
            .value
            .to_string()
            .parse()
            .map_err(|e| format!("--set {}: {e}", o.argument))?;
        let mut table = doc.as_table_mut() as &mut dyn toml_edit::TableLike;
        for seg in parents {
            table = table
                .entry(seg)
                .or_insert(toml_edit::table())
                .as_table_like_mut()
                .ok_or_else(|| format!("--set {}: `{seg}` is not a table", o.argument))?;
        }
        table.insert(last, toml_edit::Item::Value(value));
    }
    let mut program = toml_edit::Table::new();
    program.insert("symbols", toml_edit::value(symbols));
    let seconds: f64 = interval
        .parse()
        .map_err(|_| format!("interval `{interval}` is not a number"))?;
    program.insert("interval", toml_edit::value(seconds));
    program.insert(magnitude.0, toml_edit::value(magnitude.1));
    doc.insert("program", toml_edit::Item::Table(program));
    // In place, so that the comments before the key (the design's header) stay.
    for (key, text) in [("name", best.name), ("about", best.about)] {
        match doc.get_mut(key).and_then(|i| i.as_value_mut()) {
            Some(v) => {
                let decor = v.decor().clone();
                *v = toml_edit::Value::from(text);
                *v.decor_mut() = decor;
            }
            None => {
                doc.insert(key, toml_edit::value(text));
            }
        }
    }
    if let Some(sim) = doc.get_mut("simulate").and_then(|s| s.as_table_like_mut()) {
        sim.remove("duration");
    }
    let comment: String = provenance
        .lines()
        .map(|l| format!("# {l}\n"))
        .collect::<String>();
    Ok(format!("{comment}{doc}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strings_and_complements() {
        assert_eq!(strings(3, true).unwrap(), ["000", "001", "010", "011"]);
        assert_eq!(strings(2, false).unwrap(), ["00", "01", "10", "11"]);
        assert!(strings(0, true).is_err());
        assert!(strings(21, true).is_err());
        assert_eq!(complement("0110"), "1001");
    }

    #[test]
    fn a_program_replaced_keeps_the_rest_of_the_design() {
        let base = "# the strip\nname = \"w\"\n[electrodes]\nkind = \"uniform\" # plates\n\
                    [[program.step]]\ncurrent_density = 0.15\nduration = 600.0\n\
                    [simulate]\ndt = 1.0\nduration = 600.0\n";
        let ov = [
            crate::design::Override::parse("program.step[0].current_density=0.1").unwrap(),
            crate::design::Override::parse("material.adsorption=0.03").unwrap(),
        ];
        let best = Best {
            symbols: "0011",
            interval: "110",
            magnitude: ("current_density", 0.1),
            name: "w-best",
            about: "the best",
            provenance: "found by x",
        };
        let t = design_text(base, &ov, &best).unwrap();
        assert!(t.contains("name = \"w-best\""), "{t}");
        assert!(t.contains("[material]\nadsorption = 0.03"), "{t}");
        assert!(t.starts_with("# found by x\n# the strip\n"), "{t}");
        assert!(t.contains("kind = \"uniform\" # plates"), "{t}");
        assert!(t.contains("symbols = \"0011\""), "{t}");
        assert!(t.contains("interval = 110.0"), "{t}");
        assert!(!t.contains("[[program.step]]"), "{t}");
        assert!(!t.contains("duration"), "{t}");
    }
}
