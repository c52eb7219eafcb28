//! `gelcad compare`'s table: the observables that matter for the scenes compared, one row
//! each, one column per design, the design that deformed most on each row marked; as aligned
//! text for the terminal, CSV and Markdown.
//!
//! A row is kept when its observable changes in at least one of the runs (a clamped strip's
//! centre height, a floor gel's tip z when it never lifts, would be noise). "Deformed most" is
//! the largest change from the start (the greatest height for heights, the earliest time for
//! times); the table says so in its notes. With seed studies each cell adds the spread over
//! the seeds (±1 standard deviation of the final value) and the turned-over row its rate. The
//! last row is the charge each design drew from its electrodes ([`charge_drawn`]).

use std::fmt::Write as _;

use super::page::number;
use super::units::unit_of;
use crate::sim::SimResult;
use crate::sim::seeds::SeedStudy;

/// What a row reads from a run.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Reading {
    /// The last value.
    Final,
    /// The greatest value.
    Greatest,
    /// When the greatest value is first reached, s.
    TimeOfGreatest,
    /// When the observable first becomes non-zero, s (`None`: never).
    FirstNonZero,
}

/// One row of the table.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub observable: String,
    /// What the number is ("at the end", "greatest", …).
    pub reading: &'static str,
    pub unit: &'static str,
    /// One value per design (`None`: not computed by its model, or never happened).
    pub values: Vec<Option<f64>>,
    /// The seeds' spread of the final value, per design, when seed studies were run.
    pub spread: Vec<Option<f64>>,
    /// The design that deformed most on this row (none on a tie).
    pub most: Option<usize>,
}

/// The rows: (observable, reading) in this order, where the observable changes in some run.
const ROWS: &[(&str, Reading)] = &[
    ("center_height", Reading::Final),
    ("center_height", Reading::Greatest),
    ("center_height", Reading::TimeOfGreatest),
    ("tip_x", Reading::Final),
    ("tip_y", Reading::Final),
    ("tip_z", Reading::Final),
    ("tip_angle", Reading::Final),
    ("end_to_end", Reading::Final),
    ("curvature_max", Reading::Final),
    ("curvature_min", Reading::Final),
    ("wrap_angle", Reading::Final),
    ("center_x", Reading::Final),
    ("center_y", Reading::Final),
    ("orientation", Reading::Final),
    ("turned_over", Reading::FirstNonZero),
];

fn reading_name(r: Reading, observable: &str) -> &'static str {
    match (r, observable) {
        (Reading::Final, _) => "at the end",
        (Reading::Greatest, _) => "greatest",
        (Reading::TimeOfGreatest, _) => "time to the greatest",
        (Reading::FirstNonZero, "turned_over") => "turned over at",
        (Reading::FirstNonZero, _) => "first at",
    }
}

fn read(r: &SimResult, name: &str, how: Reading) -> Option<f64> {
    let s = r.series.get(name)?;
    match how {
        Reading::Final => s.last().copied(),
        Reading::Greatest => s.iter().copied().reduce(f64::max),
        Reading::TimeOfGreatest => {
            let g = s.iter().copied().reduce(f64::max)?;
            s.iter().position(|v| *v == g).map(|k| r.times[k])
        }
        Reading::FirstNonZero => s.iter().position(|v| *v != 0.0).map(|k| r.times[k]),
    }
}

/// The design with the greatest amount; none with fewer than two designs or a tie at the top
/// (to a relative 1e-9).
fn most_of(amounts: &[Option<f64>]) -> Option<usize> {
    let mut ranked: Vec<(usize, f64)> = amounts
        .iter()
        .enumerate()
        .filter_map(|(k, a)| a.map(|a| (k, a)))
        .collect();
    if amounts.len() < 2 || ranked.is_empty() {
        return None;
    }
    ranked.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    match ranked.get(1) {
        Some(second) if (ranked[0].1 - second.1).abs() <= 1e-9 * ranked[0].1.abs().max(1e-300) => {
            None
        }
        _ => Some(ranked[0].0),
    }
}

fn changes(r: &SimResult, name: &str) -> bool {
    r.series.get(name).is_some_and(|s| {
        let (lo, hi) = super::min_max(s.iter().copied());
        hi - lo > 1e-6
    })
}

/// The table of `runs` (label, result), with each design's seed study when run.
pub fn rows(
    runs: &[(&str, &SimResult)],
    seeds: Option<&[SeedStudy]>,
    charges: &[Option<(f64, &'static str)>],
) -> Vec<Row> {
    let mut out = Vec::new();
    for &(name, how) in ROWS {
        if !runs.iter().any(|(_, r)| changes(r, name)) {
            continue;
        }
        let values: Vec<Option<f64>> = runs.iter().map(|(_, r)| read(r, name, how)).collect();
        let start: Vec<Option<f64>> = runs
            .iter()
            .map(|(_, r)| r.series.get(name).and_then(|s| s.first().copied()))
            .collect();
        // How much each design deformed on this row (larger: more).
        let amount = |k: usize| -> Option<f64> {
            let v = values[k]?;
            match how {
                Reading::Final => Some((v - start[k]?).abs()),
                Reading::Greatest => Some(v),
                Reading::TimeOfGreatest | Reading::FirstNonZero => Some(-v),
            }
        };
        let most = most_of(&(0..runs.len()).map(amount).collect::<Vec<_>>());
        let spread = match (seeds, how) {
            (Some(studies), Reading::Final) => studies
                .iter()
                .map(|s| s.spread.get(name).map(|sp| sp.std))
                .collect(),
            (Some(studies), Reading::FirstNonZero) if name == "turned_over" => {
                studies.iter().map(|s| s.turned_over_rate).collect()
            }
            _ => vec![None; runs.len()],
        };
        let unit = match how {
            Reading::TimeOfGreatest | Reading::FirstNonZero => "s",
            _ => unit_of(name),
        };
        out.push(Row {
            observable: name.to_string(),
            reading: reading_name(how, name),
            unit,
            values,
            spread,
            most,
        });
    }
    // The charge drawn: less is better here (the same deformation for less current), but the
    // row marks like the others — the design that drew most — and says so in its name.
    if let Some(unit) = charges.iter().flatten().map(|c| c.1).next() {
        let values: Vec<Option<f64>> = charges
            .iter()
            .map(|c| c.filter(|c| c.1 == unit).map(|c| c.0))
            .collect();
        let most = most_of(&values);
        out.push(Row {
            observable: "charge_drawn".into(),
            reading: "over the run",
            unit,
            spread: vec![None; values.len()],
            values,
            most,
        });
    }
    out
}

fn cell(row: &Row, k: usize) -> String {
    let v = match row.values[k] {
        Some(v) => number(v),
        None if row.reading == "turned over at" => "no".into(),
        None => "—".into(),
    };
    let spread = match row.spread[k] {
        Some(s) if row.reading == "turned over at" => format!(" ({:.0} % of seeds)", 100.0 * s),
        Some(s) => format!(" ± {}", number(s)),
        None => String::new(),
    };
    format!("{v}{spread}")
}

/// The cell with its mark, padded the same when unmarked so numbers stay aligned.
fn marked(row: &Row, k: usize) -> String {
    let mark = if row.most == Some(k) { " ★" } else { "  " };
    format!("{}{mark}", cell(row, k))
}

/// The notes under every form of the table.
pub const NOTE: &str = "★ marks the design that deformed most on the row: the largest change \
from the start (for \"greatest\", the greatest value; for times, the earliest); on \
charge_drawn, the design that drew the most charge.";

/// Aligned text: the observable and unit, then one column per design.
pub fn text(labels: &[&str], rows: &[Row]) -> String {
    let head: Vec<String> = std::iter::once("observable".to_string())
        .chain(std::iter::once("unit".to_string()))
        .chain(labels.iter().map(|l| format!("{l}  ")))
        .collect();
    let body: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            std::iter::once(format!("{} {}", r.observable, r.reading))
                .chain(std::iter::once(r.unit.to_string()))
                .chain((0..labels.len()).map(|k| marked(r, k)))
                .collect()
        })
        .collect();
    let width = |c: usize| {
        std::iter::once(&head)
            .chain(&body)
            .map(|r| r[c].chars().count())
            .max()
            .unwrap_or(0)
    };
    let widths: Vec<usize> = (0..head.len()).map(width).collect();
    let mut out = String::new();
    for line in std::iter::once(&head).chain(&body) {
        let cells: Vec<String> = line
            .iter()
            .enumerate()
            .map(|(c, s)| {
                let pad = widths[c] - s.chars().count();
                // Names left, numbers right.
                if c < 2 {
                    format!("{s}{}", " ".repeat(pad))
                } else {
                    format!("{}{s}", " ".repeat(pad))
                }
            })
            .collect();
        let _ = writeln!(out, "{}", cells.join("  ").trim_end());
    }
    let _ = writeln!(out, "{NOTE}");
    out
}

/// CSV: observable, reading, unit, a value column per design (and its spread with seeds), and
/// the design that deformed most.
pub fn csv(labels: &[&str], rows: &[Row]) -> String {
    let seeds = rows.iter().any(|r| r.spread.iter().any(Option::is_some));
    let mut out = String::from("observable,reading,unit");
    for l in labels {
        let l = super::csv_field(l);
        out.push_str(&format!(",{l}"));
        if seeds {
            out.push_str(&format!(",{l} spread"));
        }
    }
    out.push_str(",deformed_most\n");
    for r in rows {
        out.push_str(&format!(
            "{},{},{}",
            r.observable,
            super::csv_field(r.reading),
            r.unit
        ));
        for k in 0..labels.len() {
            out.push_str(&format!(
                ",{}",
                r.values[k].map_or(String::new(), |v| v.to_string())
            ));
            if seeds {
                out.push_str(&format!(
                    ",{}",
                    r.spread[k].map_or(String::new(), |v| v.to_string())
                ));
            }
        }
        let most = r
            .most
            .map_or(String::new(), |k| super::csv_field(labels[k]));
        out.push_str(&format!(",{most}\n"));
    }
    out
}

/// Markdown: the same table, the marked cells in bold.
pub fn markdown(labels: &[&str], rows: &[Row]) -> String {
    let mut out = String::from("| observable | unit |");
    for l in labels {
        out.push_str(&format!(" {} |", l.replace('|', "\\|")));
    }
    out.push_str("\n|---|---|");
    for _ in labels {
        out.push_str("---:|");
    }
    out.push('\n');
    for r in rows {
        out.push_str(&format!("| {} {} | {} |", r.observable, r.reading, r.unit));
        for k in 0..labels.len() {
            let c = cell(r, k);
            if r.most == Some(k) {
                out.push_str(&format!(" **{c}** |"));
            } else {
                out.push_str(&format!(" {c} |"));
            }
        }
        out.push('\n');
    }
    out.push_str(&format!("\n{}\n", NOTE.replace('★', "Bold")));
    out
}

/// HTML rows of the table for the comparison page.
pub fn html(labels: &[&str], rows: &[Row]) -> String {
    use super::page::escape;
    let mut out = String::from("<table><tr><th>observable</th><th>unit</th>");
    for l in labels {
        out.push_str(&format!("<th>{}</th>", escape(l)));
    }
    out.push_str("</tr>\n");
    for r in rows {
        out.push_str(&format!(
            "<tr><td>{} {}</td><td>{}</td>",
            escape(&r.observable),
            escape(r.reading),
            r.unit
        ));
        for k in 0..labels.len() {
            let class = if r.most == Some(k) { "n best" } else { "n" };
            out.push_str(&format!(
                "<td class=\"{class}\">{}</td>",
                escape(&cell(r, k))
            ));
        }
        out.push_str("</tr>\n");
    }
    out.push_str("</table>\n");
    out.push_str(&format!(
        "<p>{}</p>\n",
        escape(&NOTE.replace('★', "Shaded"))
    ));
    out
}

/// What a run drew from its electrodes: for electrodes, the charge passed from anodes to
/// cathodes, ∫ ½ Σ |I_e| dt over the program as it ran (`switches`), mC, each held pattern's
/// currents from the solved field (`field::electrode_currents`; the gel's own presence left
/// out, as in the field the body sees); for an ideal uniform field, which has no electrode
/// area, the charge density ∫ |i| dt, mC/mm². Waveforms enter by ∫ |factor| dt.
pub fn charge_drawn(
    design: &crate::design::Design,
    result: &SimResult,
    fields: &crate::field::FieldCache,
) -> Result<(f64, &'static str), String> {
    use crate::control::{Drive, program::waveform_value, schedule};
    let end = result.times.last().copied().unwrap_or(0.0);
    let rows = schedule(design, &result.switches, end).map_err(|e| e.to_string())?;
    // ∫ |waveform| dt over a held interval, by the midpoint rule on 0.01 s or finer.
    let held = |r: &crate::control::ScheduledStep| -> f64 {
        let span = r.end - r.start;
        match &r.waveform {
            None => span,
            Some(w) => {
                let n = ((span / 0.01).ceil() as usize).clamp(1, 1_000_000);
                let h = span / n as f64;
                (0..n)
                    .map(|k| waveform_value(w, (k as f64 + 0.5) * h).abs() * h)
                    .sum()
            }
        }
    };
    if crate::sim::is_uniform(design) {
        let q = rows
            .iter()
            .map(|r| match r.drive {
                Drive::CurrentDensity(i) => i.abs() * held(r),
                _ => 0.0,
            })
            .sum();
        return Ok((q, "mC/mm²"));
    }
    let field = fields.get(design).map_err(|e| e.to_string())?;
    let layout = field.layout().ok_or("the field has no electrodes")?;
    let mut q = 0.0;
    let mut known: Vec<(Vec<Option<f64>>, f64)> = Vec::new();
    for r in &rows {
        let Drive::Potentials(v) = &r.drive else {
            continue;
        };
        let delivered = match known.iter().find(|(p, _)| p == v) {
            Some((_, i)) => *i,
            None => {
                let solver = field.with_potentials(v).map_err(|e| e.to_string())?;
                let currents = crate::field::electrode_currents(solver.as_ref(), layout)
                    .map_err(|e| e.to_string())?;
                // What the anodes deliver and the cathodes take, averaged: the same for a
                // pattern and its reverse (the two agree to the quadrature, 1 %).
                let i: f64 = 0.5 * currents.iter().map(|c| c.abs()).sum::<f64>();
                known.push((v.clone(), i));
                i
            }
        };
        q += delivered * held(r);
    }
    Ok((q, "mC"))
}

/// Every file of a comparison but the runs' own: `comparison.csv`, `comparison.md`,
/// `overlay.png` (the observables against time, one line per design), `filmstrips-iso.png` and
/// `filmstrips-side.png` (the 3-D bodies at six common times on one scale; kinematic runs have
/// no surface and are left out of them) and `index.html`. Returns the files and the terminal
/// table. `fields` holds the runs' factorised fields (`pipeline::simulate_files_all`), which
/// the charge row reuses.
pub fn comparison_files(
    designs: &[&crate::design::LoadedDesign],
    runs: &[&SimResult],
    seeds: Option<&[SeedStudy]>,
    fields: &crate::field::FieldCache,
) -> Result<(crate::output::Artifacts, String), super::ReportError> {
    use super::render::{Colouring, Scene, View, comparison_png};
    let labels: Vec<&str> = designs.iter().map(|l| l.design.name.as_str()).collect();
    let pairs: Vec<(&str, &SimResult)> = labels.iter().copied().zip(runs.iter().copied()).collect();
    let charges: Vec<Option<(f64, &'static str)>> = designs
        .iter()
        .zip(runs)
        .map(|(l, r)| charge_drawn(&l.design, r, fields).ok())
        .collect();
    let table = rows(&pairs, seeds, &charges);
    let mut files = crate::output::Artifacts::new();
    files.add("comparison.csv", csv(&labels, &table).into_bytes());
    files.add("comparison.md", markdown(&labels, &table).into_bytes());
    let plot = |what| move |message| super::ReportError::Plot { what, message };
    let title = format!("{} — observables against time", labels.join(", "));
    let overlay = super::plot_overlay(
        &pairs,
        &[
            "center_height",
            "tip_x",
            "tip_y",
            "tip_z",
            "tip_angle",
            "end_to_end",
            "curvature_max",
        ],
        &title,
    )
    .map_err(plot("overlay.png"))?;
    let mut figures: Vec<(String, Vec<u8>, String)> = vec![(
        "overlay.png".into(),
        overlay,
        "The observables against time, one line per design".into(),
    )];
    // The bodies at common times: six, from 0 to the shortest run's end.
    let marks: Vec<(Vec<super::ElectrodeMark>, Vec<super::ObstacleMark>)> = designs
        .iter()
        .zip(runs)
        .map(|(l, r)| {
            (
                super::electrode_marks(&l.design, r),
                super::obstacle_marks(&l.design),
            )
        })
        .collect();
    let scenes: Vec<(&str, Scene<'_>)> = labels
        .iter()
        .zip(runs)
        .zip(&marks)
        .filter_map(|((label, r), (e, o))| {
            r.surface.as_deref().map(|faces| {
                (
                    *label,
                    Scene {
                        result: r,
                        faces,
                        electrodes: e,
                        obstacles: o,
                    },
                )
            })
        })
        .collect();
    if !scenes.is_empty() {
        let end = scenes
            .iter()
            .filter_map(|(_, s)| s.result.snapshots.last().map(|x| x.time))
            .fold(f64::INFINITY, f64::min);
        let times: Vec<f64> = (0..6).map(|k| end * f64::from(k) / 5.0).collect();
        for (view, name) in [
            (View::Iso, "filmstrips-iso.png"),
            (View::Side, "filmstrips-side.png"),
        ] {
            let title = format!(
                "{} at common times ({} view)",
                labels.join(", "),
                view.name()
            );
            let png = comparison_png(&scenes, &times, view, Colouring::Height, &title)
                .map_err(plot(name))?;
            let caption = format!(
                "The bodies at common times, {} view, one scale",
                view.name()
            );
            figures.push((name.into(), png, caption));
        }
    }
    let refs: Vec<(&str, &[u8], &str)> = figures
        .iter()
        .map(|(n, b, c)| (n.as_str(), b.as_slice(), c.as_str()))
        .collect();
    files.add(
        "index.html",
        super::page::compare_page(designs, &html(&labels, &table), &refs),
    );
    for (n, b, _) in figures {
        files.add(n, b);
    }
    Ok((files, text(&labels, &table)))
}
