//! The observations on the scorecard, in the order of docs/physics.md: what the book measured
//! or saw, on which shipped scene, and the tolerance or numeric criterion that decides it.
//!
//! Criteria come from the book's own words; where it gives no number, the criterion is the
//! one the lattice tests used to decide the same behaviour against a control (a flat face, a
//! centred gel, the other polarity), stated in the row.

use super::measure::*;
use super::{Check, Judge, Scene, Verdict};
use crate::control::shape::Letter;
use crate::sim::SimResult;

/// Tolerance of a quantitative observation.
#[derive(Debug, Clone, Copy)]
enum Tol {
    /// Absolute, in the observation's unit.
    Abs(f64),
    /// Relative to the book's value.
    Rel(f64),
}

impl Tol {
    fn holds(self, value: f64, book: f64) -> bool {
        match self {
            Tol::Abs(t) => (value - book).abs() <= t,
            Tol::Rel(t) => (value / book - 1.0).abs() <= t,
        }
    }

    fn words(self, book: f64, unit: &str) -> String {
        match self {
            Tol::Abs(t) => format!("{book} ± {t} {unit}"),
            Tol::Rel(t) => format!("{book} {unit} ± {} %", 100.0 * t),
        }
    }
}

fn quantitative(value: f64, book: f64, tol: Tol, unit: &str) -> Verdict {
    let off = if book != 0.0 {
        format!(" ({:+.1} %)", 100.0 * (value / book - 1.0))
    } else {
        String::new()
    };
    Verdict {
        value,
        shown: format!("{} {unit}{off}", sig(value)),
        pass: Some(value.is_finite() && tol.holds(value, book)),
    }
}

/// Four significant figures, in plain notation where that is readable.
fn sig(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-2..1e4).contains(&v.abs()) {
        let digits = if v.abs() >= 1.0 || v == 0.0 {
            3usize.saturating_sub(v.abs().log10().floor().max(0.0) as usize)
        } else {
            3
        };
        format!("{v:.digits$}")
    } else {
        format!("{v:.3e}")
    }
}

fn judged(value: f64, pass: bool, shown: String) -> Result<Verdict, String> {
    Ok(Verdict {
        value,
        shown,
        pass: Some(pass),
    })
}

#[allow(clippy::too_many_arguments)]
fn check(
    id: &'static str,
    section: &'static str,
    observation: &'static str,
    book: &'static str,
    criterion: impl Into<String>,
    quick: bool,
    scenes: Vec<Scene>,
    judge: impl Fn(&[&SimResult]) -> Result<Verdict, String> + Send + Sync + 'static,
) -> Check {
    let judge: Judge = Box::new(judge);
    Check {
        id,
        section,
        observation,
        book,
        criterion: criterion.into(),
        quick,
        scenes,
        judge,
    }
}

/// A quantitative check on one number computed from the scenes.
#[allow(clippy::too_many_arguments)]
fn measured(
    id: &'static str,
    section: &'static str,
    observation: &'static str,
    book: &'static str,
    (value, tol, unit): (f64, Tol, &'static str),
    quick: bool,
    scenes: Vec<Scene>,
    number: impl Fn(&[&SimResult]) -> Result<f64, String> + Send + Sync + 'static,
) -> Check {
    check(
        id,
        section,
        observation,
        book,
        tol.words(value, unit),
        quick,
        scenes,
        move |r| Ok(quantitative(number(r)?, value, tol, unit)),
    )
}

/// The criterion of the rows on arching direction.
const ARCH_CRITERION: &str = "the casts arch both ways: one with κx > 2 κy and one with κy > 2 κx";

/// Six casts of a design with seeded imperfections: 5 % (one standard deviation) on the
/// thickness of each lattice column and the stiffness of each spring, seeds 1–6. The size is
/// our choice; the book only says thickness scatters even from one mold (docs/physics.md §5.2).
/// `extra` are further settings of every cast.
fn seeded(design: &'static str, extra: &[&str]) -> Vec<Scene> {
    (1..=6)
        .map(|k| {
            let mut sets = vec![format!(
                "simulate.scatter={{ thickness = 0.05, modulus = 0.05, seed = {k} }}"
            )];
            sets.extend(extra.iter().map(|s| s.to_string()));
            Scene::Shipped { design, sets }
        })
        .collect()
}

/// A row of a chapter whose designs carry their own calibrated solution — chapter 7's
/// simulations (docs/physics.md §6.1, 0.881 S/m from the swing's first 15 s) and chapter 8
/// (§6.3, 0.3505 S/m from starfish-centre-at-switch) — and its twin at the default solution the
/// calibration replaces for that chapter only, so that the card shows what it buys
/// (docs/VALIDATION.md "Solution conductivity and net weight"). Each runs `design` with
/// `sets`; `row` builds a check from its id, observation and scene.
fn at_both_solutions(
    c: &mut Vec<Check>,
    (design, sets): (&'static str, &[&str]),
    [id, twin]: [&'static str; 2],
    [observation, twin_observation]: [&'static str; 2],
    row: impl Fn(&'static str, &'static str, Vec<Scene>) -> Check,
) {
    let default = format!(
        "solution.conductivity={}",
        crate::design::Solution::default().conductivity
    );
    let mut twin_sets = sets.to_vec();
    twin_sets.push(&default);
    c.push(row(id, observation, vec![with(design, sets)]));
    c.push(row(twin, twin_observation, vec![with(design, &twin_sets)]));
}

/// How long the square's and the cross's casts run before their shape is judged. The shipped
/// designs stop at 20 s, where the book compares their heights; the square has not chosen its
/// arch by then (its casts still dome at centre 4.1 mm and choose at 30–40 s, 5.3–6.4 mm), and
/// it leaves the law's small-α range (p_l |α| > 0.3, docs/physics.md §2.2) at 41.7–42.0 s, the
/// cross at 45 s: 40 s is the longest run inside the law on both.
const CAST_SHAPE_RUN: &str = "program.step[0].duration=40";

/// Which way each cast arched: κx/κy at the end (or when the centre first reaches
/// `height`), and whether both directions occur.
fn arch_directions(r: &[&SimResult], height: Option<f64>) -> Result<Verdict, String> {
    let mut along = Vec::new();
    for r in r {
        let k = |name| match height {
            Some(h) => at_height(r, h, name),
            None => last(r, name),
        };
        let (kx, ky) = (k("curvature_x")?, k("curvature_y")?);
        along.push(if kx > 2.0 * ky {
            "x"
        } else if ky > 2.0 * kx {
            "y"
        } else {
            "dome"
        });
    }
    let both = along.contains(&"x") && along.contains(&"y");
    judged(
        both as u8 as f64,
        both,
        format!("arched along {}", along.join(", ")),
    )
}

/// A wave plate's bending direction at centre height 4 mm: across the ditches (x) when
/// κx > `ratio` |κy|.
fn bends_in_x(r: &SimResult, ratio: f64) -> Result<Verdict, String> {
    let (kx, ky) = (
        at_height(r, 4.0, "curvature_x")?,
        at_height(r, 4.0, "curvature_y")?,
    );
    judged(
        kx / ky.abs().max(1e-12),
        kx > ratio * ky.abs(),
        format!("κx {kx:.3}, κy {ky:.3} /mm"),
    )
}

/// How far the anemone's tentacles swing from 0.5 s on (after settling onto the floor), mm:
/// at the tips (23–26 mm from the centre) and at mid-length (13–17 mm).
fn tentacle_swings(r: &SimResult) -> Result<(f64, f64), String> {
    Ok((
        band_swing(r, 23.0, 26.1, 0.5)?,
        band_swing(r, 13.0, 17.0, 0.5)?,
    ))
}

/// The book's cycle periods of the long swing (docs/physics.md §2.2): (min, s).
pub const ABSORPTION_PERIODS: [(f64, f64); 6] = [
    (0.0, 10.0),
    (20.0, 12.0),
    (40.0, 16.0),
    (60.0, 23.0),
    (80.0, 69.0),
    (100.0, 710.0),
];

/// The period q_cap is calibrated on (min), the others being judged.
pub const ABSORPTION_CALIBRATION_POINT: f64 = 80.0;

/// q_cap as the absorption row sets it, calibrated on the 80 min period (docs/physics.md §2.2,
/// `cargo run --release --example absorption_capacity`).
pub const ABSORPTION_CAPACITY: &str = "material.absorption_capacity=1670";

/// Absolute tolerance on the slow-down 10 s / period, a tenth of the fresh gel's speed.
const ABSORPTION_TOLERANCE: f64 = 0.1;

/// The period of a swing's first complete cycle, s.
fn first_period(r: &SimResult) -> Result<f64, String> {
    match period_at(r, "current_density", 0.0)? {
        Period::Measured(p) => Ok(p),
        Period::AtLeast(_) => Err(format!("{}: no complete cycle", r.design)),
    }
}

/// The slow-down P(0) / P(t) of a swing at each of the book's times (min): the value, or for
/// a swing that slowed past the run's end the range (0, upper bound].
pub fn absorption_ratios(r: &SimResult) -> Result<Vec<(f64, Period)>, String> {
    let p0 = first_period(r)?;
    ABSORPTION_PERIODS
        .iter()
        .map(|&(min, _)| {
            Ok((
                min,
                match period_at(r, "current_density", 60.0 * min)? {
                    Period::Measured(p) => Period::Measured(p0 / p),
                    Period::AtLeast(p) => Period::AtLeast(p0 / p),
                },
            ))
        })
        .collect()
}

fn absorption_slowdown(r: &SimResult) -> Result<Verdict, String> {
    let ratios = absorption_ratios(r)?;
    let mut worst: f64 = 0.0;
    let mut shown = Vec::new();
    for (&(min, period), (_, ratio)) in ABSORPTION_PERIODS.iter().zip(&ratios) {
        let book = 10.0 / period;
        let (off, words) = match *ratio {
            Period::Measured(v) => ((v - book).abs(), format!("{v:.3}")),
            // Anywhere in (0, bound]: judged on both ends.
            Period::AtLeast(bound) => (book.max((bound - book).abs()), format!("< {bound:.3}")),
        };
        if min == ABSORPTION_CALIBRATION_POINT {
            shown.push(format!("{words} (calibrated)"));
        } else {
            if min > 0.0 {
                worst = worst.max(off);
            }
            shown.push(words);
        }
    }
    let p0 = first_period(r)?;
    judged(
        worst,
        worst <= ABSORPTION_TOLERANCE,
        format!(
            "10 s / period {} at 0–100 min; worst {worst:.3} off; its own period at 0 min {p0:.1} s",
            shown.join(", ")
        ),
    )
}

fn s(design: &'static str) -> Scene {
    Scene::shipped(design, &[])
}

fn with(design: &'static str, sets: &[&str]) -> Scene {
    Scene::shipped(design, sets)
}

/// The book's self-weight cantilever table (docs/physics.md §3.4): h, L, v_max (mm), E (Pa).
pub const CANTILEVER: [(f64, f64, f64, f64); 5] = [
    (1.31, 6.23, 0.80, 3.6e4),
    (1.34, 8.18, 2.51, 3.2e4),
    (1.36, 6.78, 1.02, 3.7e4),
    (1.36, 7.80, 1.76, 3.7e4),
    (1.15, 6.71, 1.58, 3.2e4),
];

/// The design of a table strip (thickness `h`, free length `l`, modulus `e`) held horizontally
/// in air, clamped over one of its `cells` cells along the free length, with `layers` particle
/// layers: the book's ρ = 2.2 mg/mm³ and 5 mm width (docs/physics.md §3.4); its tip sags under
/// its own weight. The lattice tests refine it; the scorecard runs it at 1 mm.
pub fn cantilever_design(h: f64, l: f64, e: f64, cells: usize, layers: u32) -> String {
    let cell = l / cells as f64;
    let total = l + cell;
    format!(
        r#"name = "cantilever-h{h}-L{l}"
[material]
youngs_modulus = {e}
density = 2.2
[solution]
density = 1.2e-3     # air
viscosity = 1.8e-5
[gel]
outline = {{ kind = "rectangle", length = {total}, width = 5.0 }}
thickness = {{ kind = "uniform", value = {h} }}
fixture = {{ kind = "clamp", end = "-x", length = {cell} }}
placement = {{ on = "held", origin = [{o}, 0.0, 20.0], x_axis = "+x", normal = "+z" }}
[electrodes]
kind = "uniform"
[[program.step]]
current_density = 0.0
duration = 2.0
[simulate]
model = "lattice"
dt = 0.5
resolution = {cell}
layers = {layers}
"#,
        o = 0.5 * total - cell,
    )
}

/// A table row's strip at the default 1 mm cells and two layers.
fn cantilever((h, l, _, e): (f64, f64, f64, f64)) -> Scene {
    Scene::Written {
        name: format!("cantilever-h{h}-L{l}"),
        text: cantilever_design(h, l, e, l.round().max(1.0) as usize, 2),
    }
}

/// Every observation gelcad can simulate, in the order of docs/physics.md.
pub fn checks() -> Vec<Check> {
    let mut c = Vec::new();
    adsorption_and_mechanics(&mut c);
    control_of_fixed_strips(&mut c);
    free_gels(&mut c);
    shapes(&mut c);
    turning_over_and_curling(&mut c);
    c
}

fn adsorption_and_mechanics(c: &mut Vec<Check>) {
    c.push(check(
        "cantilever-table",
        "§3.4",
        "self-weight sag of the five table strips in air (ρ 2.2, each row's E)",
        "v_max 0.80, 2.51, 1.02, 1.76, 1.58 mm",
        "every row within 10 %",
        true,
        CANTILEVER.iter().map(|&row| cantilever(row)).collect(),
        |r| {
            let errs: Vec<f64> = r
                .iter()
                .zip(CANTILEVER)
                .map(|(r, (_, _, v, _))| {
                    let z = series(r, "tip_z")?;
                    Ok((z[0] - last(r, "tip_z")?) / v - 1.0)
                })
                .collect::<Result<_, String>>()?;
            let worst = errs.iter().copied().fold(0.0, |w: f64, e| w.max(e.abs()));
            let list: Vec<String> = errs.iter().map(|e| format!("{:+.1}", 100.0 * e)).collect();
            judged(
                100.0 * worst,
                worst <= 0.10,
                format!("{} %", list.join(", ")),
            )
        },
    ));
    c.push(check(
        "absorption-slowdown",
        "§2.2",
        "16 × 1 mm strip swung ±2.75 mm by ±0.3 mA/mm² for 110 min (absorption-swing, q_cap 1670 mC/mm², calibrated on the 80 min period): slow-down 10 s / period",
        "periods 10, 12, 16, 23, 69, 710 s after 0, 20, 40, 60, 80, 100 min: 10 s / period 1, 0.83, 0.63, 0.43, 0.14, 0.014",
        format!(
            "at 20, 40, 60 and 100 min within ± {ABSORPTION_TOLERANCE} of the book's, gelcad's periods scaled to the book's 10 s at 0 min"
        ),
        true,
        vec![with("absorption-swing", &[ABSORPTION_CAPACITY])],
        |r| absorption_slowdown(r[0]),
    ));
    let low = with("beam-uniform", &["material.adsorption=1.5e-2"]);
    let high = with("beam-uniform", &["material.adsorption=2.5e-2"]);
    c.push(measured(
        "sensitivity-a-x",
        "§2.4",
        "tip x moved by a from 1.5e-2 to 2.5e-2 (0.1 mA/mm², 30 s)",
        "about 4.7 mm",
        (4.7, Tol::Abs(0.2), "mm"),
        true,
        vec![low.clone(), high.clone()],
        |r| Ok(at(r[0], "tip_x", 30.0)? - at(r[1], "tip_x", 30.0)?),
    ));
    c.push(measured(
        "sensitivity-a-y",
        "§2.4",
        "tip y moved by a from 1.5e-2 to 2.5e-2 (0.1 mA/mm², 30 s)",
        "about 2.6 mm",
        (2.6, Tol::Abs(0.2), "mm"),
        true,
        vec![low, high],
        |r| Ok(at(r[1], "tip_y", 30.0)? - at(r[0], "tip_y", 30.0)?),
    ));
    c.push(check(
        "half-life",
        "§2.4",
        "half-life of the tip angle after the 30 s pulse (beam-identify)",
        "T½ 324 s (table 3.1 average)",
        "324 s ± 7 % (the table's own d and T½ differ by 6 %)",
        true,
        vec![s("beam-identify")],
        |r| {
            let r = r[0];
            let a0 = at(r, "tip_angle", 30.0)?;
            let angle = series(r, "tip_angle")?;
            let t = r
                .times
                .iter()
                .zip(angle)
                .find(|(t, a)| **t > 30.0 && **a <= 0.5 * a0)
                .map(|(t, _)| *t)
                .ok_or("the tip angle never halved")?;
            let half = t - 30.0;
            Ok(quantitative(half, 324.0, Tol::Rel(0.07), "s"))
        },
    ));
    c.push(check(
        "speed-only-small-a",
        "§7",
        "below a = 1e-1 a smaller a changes only the speed (a 1e-3 for 3000 s vs 2e-3 for 1500 s, d = 0)",
        "results differ only in speed",
        "tip x, y within 0.01 mm, angle within 1e-3 rad",
        true,
        vec![
            with(
                "beam-uniform",
                &[
                    "material.adsorption=1e-3",
                    "material.dissociation=0.0",
                    "program.step[0].duration=3000.0",
                ],
            ),
            with(
                "beam-uniform",
                &[
                    "material.adsorption=2e-3",
                    "material.dissociation=0.0",
                    "program.step[0].duration=1500.0",
                ],
            ),
        ],
        |r| {
            let mut worst: f64 = 0.0;
            let mut ok = true;
            for (name, tol) in [("tip_x", 0.01), ("tip_y", 0.01), ("tip_angle", 1e-3)] {
                let d = (last(r[0], name)? - last(r[1], name)?).abs();
                worst = worst.max(d / tol);
                ok &= d < tol;
            }
            judged(worst, ok, format!("largest difference {worst:.3} of its bound"))
        },
    ));
    c.push(check(
        "beam-uniform",
        "§4.3",
        "fixed strip in a uniform 0.1 mA/mm² field for 60 s",
        "bends toward the anode",
        "tip y rises monotonically toward the anode (+y), past 10 mm by 60 s",
        true,
        vec![s("beam-uniform")],
        |r| {
            let y = series(r[0], "tip_y")?;
            let mono = y.windows(2).all(|w| w[1] >= w[0]);
            let end = at(r[0], "tip_y", 60.0)?;
            judged(
                end,
                mono && end > 10.0,
                format!("tip y {end:.2} mm at 60 s, monotone: {mono}"),
            )
        },
    ));
    c.push(check(
        "beam-alternating",
        "§7",
        "polarity reversed after 60 s",
        "turns back and bends the other way by 150 s",
        "tip y > 0 at 60 s and < 0 at 150 s",
        true,
        vec![s("beam-alternating")],
        |r| {
            let (y60, y150) = (at(r[0], "tip_y", 60.0)?, at(r[0], "tip_y", 150.0)?);
            judged(
                y150,
                y60 > 0.0 && y150 < 0.0,
                format!("tip y {y60:.2} mm at 60 s, {y150:.2} mm at 150 s"),
            )
        },
    ));
}

/// How long the swing rows run tip-swing.
const SWING_RUN: &str = "simulate.duration=400.0";

fn control_of_fixed_strips(c: &mut Vec<Check>) {
    let swing = with("tip-swing", &[SWING_RUN]);
    c.push(check(
        "tip-swing-stable",
        "§6.1",
        "reversing at tip y = ±6 mm",
        "a stable symmetric swing",
        "every reversal within 0.32 mm (one step's travel) of ±6 mm, half periods equal within 1 s",
        true,
        vec![swing.clone()],
        |r| {
            let sw = switch_times(r[0], "current_density")?;
            let y = series(r[0], "tip_y")?;
            if sw.len() < 6 {
                return judged(sw.len() as f64, false, format!("{} reversals", sw.len()));
            }
            let off = sw
                .iter()
                .enumerate()
                .map(|(n, &(_, k))| (y[k] - if n % 2 == 0 { 6.0 } else { -6.0 }).abs())
                .fold(0.0, f64::max);
            let halves: Vec<f64> = sw.windows(2).map(|w| w[1].0 - w[0].0).collect();
            let spread = halves
                .iter()
                .map(|h| (h - halves[0]).abs())
                .fold(0.0, f64::max);
            judged(
                off,
                off < 0.32 && spread <= 1.0,
                format!(
                    "{} reversals, worst {off:.2} mm off ±6, half periods within {spread:.1} s",
                    sw.len()
                ),
            )
        },
    ));
    at_both_solutions(
        c,
        ("tip-swing", &[SWING_RUN]),
        ["tip-swing-timing", "tip-swing-timing-default-solution"],
        [
            "half period of the ±6 mm swing (its first 15 s are what the chapter's solution is calibrated on)",
            "half period of the ±6 mm swing, at the default solution",
        ],
        |id, observation, scenes| {
            check(
                id,
                "§6.1",
                observation,
                "15 s (+6 mm at 15 s, −6 at 30 s, +6 at 45 s)",
                "15 s ± 20 %",
                true,
                scenes,
                |r| {
                    let sw = switch_times(r[0], "current_density")?;
                    if sw.len() < 3 {
                        return Err(format!("{} reversals only", sw.len()));
                    }
                    let half = (sw[sw.len() - 1].0 - sw[0].0) / (sw.len() - 1) as f64;
                    let mut v = quantitative(half, 15.0, Tol::Rel(0.2), "s");
                    v.shown += &format!(", first reversal at {:.0} s", sw[0].0);
                    Ok(v)
                },
            )
        },
    );
    at_both_solutions(
        c,
        (
            "tip-swing",
            &[
                "program.repeat=1",
                "program.step[0].until={ observable = \"tip_y\", above = 11.0 }",
                "program.step[1].until={ observable = \"tip_y\", below = 0.0 }",
                "program.step[1].duration=300.0",
            ],
        ),
        ["macro-change", "macro-change-default-solution"],
        [
            "+5 V until tip y = 11 mm, then −5 V until y = 0: tip x at the end",
            "+5 V until tip y = 11 mm, then −5 V until y = 0: tip x at the end, at the default solution",
        ],
        |id, observation, scenes| {
            measured(
                id,
                "§6.1",
                observation,
                "x = 11.3 mm",
                (11.3, Tol::Abs(0.3), "mm"),
                true,
                scenes,
                |r| last(r[0], "tip_x"),
            )
        },
    );
    c.push(check(
        "tip-goal",
        "§6.1",
        "tip position control to the goal (9.5, 6.0) mm",
        "reached on the first crossing, 10 oscillations",
        "the controller plans the first crossing and ends within 0.3 mm of the goal",
        true,
        vec![s("tip-goal")],
        |r| {
            let (x, y) = (last(r[0], "tip_x")?, last(r[0], "tip_y")?);
            let miss = (x - 9.5).hypot(y - 6.0);
            let plan = r[0]
                .switches
                .first()
                .map(|s| s.cause.as_str())
                .unwrap_or_default();
            let first = plan.starts_with("plan: + crossing 1 ");
            let rev = r[0]
                .switches
                .iter()
                .filter(|s| s.to == Some(s.from))
                .count()
                .saturating_sub(1);
            judged(
                miss,
                miss < 0.3 && first,
                format!(
                    "ends at ({x:.2}, {y:.2}), {miss:.3} mm off; {}, {rev} reversals",
                    if first {
                        "first crossing planned"
                    } else {
                        "another plan"
                    }
                ),
            )
        },
    ));
    c.push(measured(
        "tip-goal-time",
        "§6.1",
        "time to the goal (9.5, 6.0) mm",
        "J_min = 416 s (the book's controller, choosing among three crossings; its tolerance is not given)",
        (416.0, Tol::Rel(0.25), "s"),
        true,
        vec![s("tip-goal")],
        |r| {
            r[0].times
                .last()
                .copied()
                .ok_or_else(|| "no samples".into())
        },
    ));
    c.push(check(
        "wave-formation",
        "§6.2",
        "constant field on the strip parallel to the plates, 600 s",
        "tip swings with decreasing amplitude; waves multiply from the tip",
        "≥ 4 tip-angle turning points of decreasing amplitude; ≥ 3 curvature extrema, each born in the tip half",
        true,
        vec![s("wave-formation")],
        |r| {
            let r = r[0];
            let a = series(r, "tip_angle")?;
            let end = *a.last().ok_or("empty")?;
            let turns: Vec<f64> = (1..a.len() - 1)
                .filter(|&k| (a[k] - a[k - 1]) * (a[k + 1] - a[k]) < 0.0)
                .map(|k| (a[k] - end).abs())
                .collect();
            let decreasing = turns.windows(2).all(|w| w[1] < w[0]);
            let extrema = |k: &[f64]| -> Vec<usize> {
                (1..k.len().saturating_sub(1))
                    .filter(|&j| (k[j] - k[j - 1]) * (k[j + 1] - k[j]) < 0.0)
                    .collect()
            };
            let (mut count, mut tip_born) = (0, true);
            for snap in &r.snapshots {
                let k = snap.values.get("curvature").ok_or("no curvature profile")?;
                let e = extrema(k);
                if e.len() > count {
                    tip_born &= *e.last().unwrap_or(&0) >= k.len() / 2;
                }
                count = count.max(e.len());
            }
            judged(
                count as f64,
                turns.len() >= 4 && decreasing && count >= 3 && tip_born,
                format!(
                    "{} turning points (decreasing: {decreasing}), {count} curvature extrema (born in the tip half: {tip_born})",
                    turns.len()
                ),
            )
        },
    ));
    let letters = ["letter-c", "letter-s", "letter-e", "letter-j", "letter-l"];
    c.push(check(
        "letters",
        "§6.2",
        "the letter programs C, S, E, J, L on the wave-formation strip",
        "C, S, E formed on real gels; J, L in simulation",
        "each letter's design scores highest on its own performance function: 5 of 5",
        true,
        letters.iter().map(|&d| s(d)).collect(),
        |r| {
            let finals: Vec<&Vec<f64>> = r
                .iter()
                .map(|r| {
                    r.snapshots
                        .last()
                        .and_then(|s| s.values.get("tangent_angle"))
                        .ok_or_else(|| format!("{}: no tangent angles", r.design))
                })
                .collect::<Result<_, String>>()?;
            let own: Vec<&str> = Letter::ALL
                .iter()
                .enumerate()
                .filter(|(k, l)| {
                    let mine = l.score(finals[*k]);
                    finals
                        .iter()
                        .enumerate()
                        .all(|(j, f)| j == *k || mine > l.score(f))
                })
                .map(|(_, l)| l.name())
                .collect();
            judged(
                own.len() as f64,
                own.len() == 5,
                format!("{} of 5 ({})", own.len(), own.join(" ")),
            )
        },
    ));
    c.push(check(
        "array-fixed",
        "§4.3",
        "fixed strip under the 4-channel array, [10, 0, 0, −10] V",
        "bends toward the anodes",
        "tip rises above z = 5 mm and moves back toward the anode by more than 5 mm in x",
        true,
        vec![s("array-fixed")],
        |r| {
            let x0 = series(r[0], "tip_x")?[0];
            let (x, z) = (last(r[0], "tip_x")?, last(r[0], "tip_z")?);
            judged(
                z,
                z > 5.0 && x < x0 - 5.0,
                format!("tip z {z:.2} mm, x {x0:.1} → {x:.2} mm"),
            )
        },
    ));
}

fn free_gels(c: &mut Vec<Check>) {
    c.push(check(
        "free-a-minus",
        "§4.3",
        "free strip, central cathode (10 −10 10 V), 70 s",
        "convex: the centre rises, the ends stay down",
        "centre's bottom > 0.5 mm and > 0.3 mm above the flanks (|x| 3.5–5.5 mm)",
        true,
        vec![s("free-a-minus")],
        |r| {
            let centre = last(r[0], "center_height")?;
            let flank = lowest_between(r[0], 3.5, 5.5)?;
            judged(
                centre,
                centre > 0.5 && centre - flank > 0.3,
                format!("centre {centre:.3} mm, flanks {flank:.3} mm"),
            )
        },
    ));
    c.push(check(
        "free-a-plus",
        "§4.3",
        "free strip, central anode (−10 10 −10 V), 70 s",
        "concave: the ends rise, the centre stays down",
        "centre < 0.05 mm, end mid-plane > 0.65 mm (0.5 at rest)",
        true,
        vec![s("free-a-plus")],
        |r| {
            let (centre, tip) = (last(r[0], "center_height")?, last(r[0], "tip_z")?);
            judged(
                tip,
                centre < 0.05 && tip > 0.65,
                format!("centre {centre:.3} mm, end {tip:.3} mm"),
            )
        },
    ));
    c.push(check(
        "free-b-minus",
        "§4.3",
        "three central cathodes vs one (book simulation only)",
        "larger central curvature",
        "centre higher than free-a-minus's by more than 0.2 mm",
        false,
        vec![s("free-b-minus"), s("free-a-minus")],
        |r| {
            let (b, a) = (last(r[0], "center_height")?, last(r[1], "center_height")?);
            judged(b - a, b > a + 0.2, format!("centre {b:.3} vs {a:.3} mm"))
        },
    ));
    c.push(check(
        "free-b-plus",
        "§4.3",
        "three central anodes vs one, 20 s (book simulation only)",
        "larger curvature: the ends rise further",
        "the lower end after 20 s above twice free-a-plus's higher end after 70 s",
        false,
        vec![
            with("free-b-plus", &["program.step[0].duration=20"]),
            s("free-a-plus"),
        ],
        |r| {
            let (bl, br) = end_heights(r[0])?;
            let (al, ar) = end_heights(r[1])?;
            judged(
                bl.min(br),
                bl.min(br) > 2.0 * al.max(ar),
                format!("ends {bl:.2}/{br:.2} vs {al:.2}/{ar:.2} mm"),
            )
        },
    ));
    c.push(check(
        "free-c-minus",
        "§4.3",
        "gel 5 mm below instead of 10 (central cathode)",
        "faster and more local",
        "centre after 10 s above twice free-a-minus's after 70 s; ends > 1 mm below the centre",
        true,
        vec![s("free-c-minus"), s("free-a-minus")],
        |r| {
            let (hc, ha) = (last(r[0], "center_height")?, last(r[1], "center_height")?);
            let (l, rr) = end_heights(r[0])?;
            judged(
                hc / ha,
                hc > 2.0 * ha && hc - l.max(rr) > 1.0,
                format!("centre {hc:.2} mm in 10 s vs {ha:.2} mm in 70 s"),
            )
        },
    ));
    c.push(check(
        "free-c-plus",
        "§4.3",
        "gel 5 mm below instead of 10 (central anode)",
        "faster",
        "centre < 0.05 mm; lower end after 10 s 0.5 mm above free-a-plus's higher end after 70 s",
        true,
        vec![s("free-c-plus"), s("free-a-plus")],
        |r| {
            let (cl, cr) = end_heights(r[0])?;
            let (al, ar) = end_heights(r[1])?;
            let centre = last(r[0], "center_height")?;
            judged(
                cl.min(cr) - al.max(ar),
                centre < 0.05 && cl.min(cr) > al.max(ar) + 0.5,
                format!("ends {cl:.2}/{cr:.2} vs {al:.2}/{ar:.2} mm"),
            )
        },
    ));
    c.push(check(
        "free-d-minus",
        "§4.3",
        "gel offset 2 mm from the central cathode",
        "asymmetric shape",
        "end heights differ by more than 1 mm",
        true,
        vec![s("free-d-minus")],
        |r| {
            let (l, rr) = end_heights(r[0])?;
            judged(
                (l - rr).abs(),
                (l - rr).abs() > 1.0,
                format!("ends {l:.2} / {rr:.2} mm"),
            )
        },
    ));
    c.push(check(
        "free-d-plus",
        "§4.3",
        "gel offset 2 mm from the central anode",
        "asymmetric (\"6\" shape)",
        "highest points either side of the anode differ by a ratio > 1.4 (centred gel < 1.25)",
        true,
        vec![s("free-d-plus"), s("free-a-plus")],
        |r| {
            let ratio = |(l, r): (f64, f64)| l.max(r) / l.min(r);
            let (d, a) = (
                ratio(highest_each_side(r[0], 0.0)?),
                ratio(highest_each_side(r[1], 0.0)?),
            );
            judged(
                d,
                d > 1.4 && a < 1.25,
                format!("ratio {d:.2} (centred {a:.2})"),
            )
        },
    ));
}

fn shapes(c: &mut Vec<Check>) {
    c.push(check(
        "wave-beam",
        "§5.1",
        "beam b1, wave face toward the anode (b1a) or the cathode (b1c), 10 V 20 s",
        "b1c bends further (shorter root-to-tip) than b1a",
        "root-to-tip of b1a − b1c > 0",
        true,
        vec![s("wave-beam-b1a"), s("wave-beam-b1c")],
        |r| {
            let (a, b) = (last(r[0], "end_to_end")?, last(r[1], "end_to_end")?);
            judged(a - b, a > b, format!("b1a {a:.2} mm, b1c {b:.2} mm"))
        },
    ));
    c.push(check(
        "wave-plate-a",
        "§5.1",
        "flat plate (a) under the central cathode, six casts (5 % thickness and stiffness scatter)",
        "unstable: its bending direction unpredictable",
        ARCH_CRITERION,
        false,
        seeded("wave-plate-a", &[]),
        |r| arch_directions(r, Some(4.0)),
    ));
    c.push(check(
        "wave-plate-b",
        "§5.1",
        "plate (b), one wave face, under the central cathode",
        "bends along its ditches",
        "at centre height 4 mm, curvature across the ditches κx > 3 |κy|",
        false,
        vec![s("wave-plate-b")],
        |r| bends_in_x(r[0], 3.0),
    ));
    c.push(check(
        "wave-plate-c",
        "§5.1",
        "plate (c), orthogonal wave faces, central cathode",
        "bends along the ditches of the stretched (top) face",
        "at centre height 4 mm, κx (across the top's ditches) > 2 |κy|",
        false,
        vec![s("wave-plate-c")],
        |r| bends_in_x(r[0], 2.0),
    ));
    c.push(check(
        "wave-plate-d",
        "§5.1",
        "plate (d), parallel wave faces, polarity reversed",
        "convex one way, then concave the other way",
        "step 1: centre > 3 mm and κmax > 0.3 /mm at 30 s; then centre < 0.1 mm, κmin < −0.45 /mm",
        false,
        vec![s("wave-plate-d")],
        |r| {
            let (h1, k1) = (
                at(r[0], "center_height", 30.0)?,
                at(r[0], "curvature_max", 30.0)?,
            );
            let (h2, k2) = (last(r[0], "center_height")?, last(r[0], "curvature_min")?);
            judged(
                k2,
                h1 > 3.0 && k1 > 0.3 && h2 < 0.1 && k2 < -0.45,
                format!(
                    "30 s: centre {h1:.2} mm, κ {k1:.2}; end: centre {h2:.2} mm, κ {k2:.2} /mm"
                ),
            )
        },
    ));
    let widths = ["width-4", "width-6", "width-8", "width-10"];
    c.push(check(
        "width-modes",
        "§5.1",
        "beams 4, 6, 8, 10 mm wide under three cathodes, 120 s",
        "narrow ones fold into hairpins, wide ones into domes",
        "4 and 6 fold (ends < L/4 while the centre > 0.35 L); 8 and 10 never do (ends > L/2 throughout)",
        false,
        widths.iter().map(|&w| s(w)).collect(),
        |r| {
            let length = 16.0;
            let mut modes = Vec::new();
            let mut right = 0;
            for (k, r) in r.iter().enumerate() {
                let (h, e) = (series(r, "center_height")?, series(r, "end_to_end")?);
                let folds = h
                    .iter()
                    .zip(e)
                    .any(|(&h, &e)| h > 0.35 * length && e < 0.25 * length);
                let open = e.iter().all(|&e| e > 0.5 * length);
                let ok = if k < 2 { folds } else { open };
                right += ok as usize;
                modes.push(format!(
                    "{}: {}",
                    [4, 6, 8, 10][k],
                    if folds {
                        "hairpin"
                    } else if open {
                        "open"
                    } else {
                        "folded"
                    }
                ));
            }
            judged(right as f64, right == 4, modes.join(", "))
        },
    ));
    c.push(check(
        "width-timing",
        "§5.1",
        "time to the highest centre, 4 / 6 / 8 / 10 mm",
        "the wider reach their maximum height much sooner",
        "strictly decreasing with width, the 10 mm beam in at most half the 4 mm beam's time (our reading of \"much sooner\")",
        false,
        widths.iter().map(|&w| s(w)).collect(),
        |r| {
            let t: Vec<f64> = r
                .iter()
                .map(|r| peak(r, "center_height").map(|p| p.1))
                .collect::<Result<_, _>>()?;
            let ok = t.windows(2).all(|w| w[1] < w[0]) && t[3] <= 0.5 * t[0];
            judged(
                t[0] - t[3],
                ok,
                format!(
                    "{} s",
                    t.iter().map(|t| format!("{t:.0}")).collect::<Vec<_>>().join(" / ")
                ),
            )
        },
    ));
    c.push(check(
        "square-vs-cross",
        "§5.1",
        "16 mm square and the cross cut from it, under a cathode, 20 s",
        "the square rises higher than the cross",
        "square's centre above the cross's at 20 s",
        true,
        vec![s("square-plate"), s("cross-plate")],
        |r| {
            let (sq, cr) = (
                at(r[0], "center_height", 20.0)?,
                at(r[1], "center_height", 20.0)?,
            );
            judged(
                sq - cr,
                sq > cr,
                format!("square {sq:.2} mm, cross {cr:.2} mm"),
            )
        },
    ));
    c.push(check(
        "cross-dome",
        "§5.1",
        "the cross under a cathode",
        "deforms into a dome reliably",
        "κx and κy equal within 5 %, centre 2 mm above the tentacle tips",
        true,
        vec![s("cross-plate")],
        |r| {
            let (kx, ky) = (last(r[0], "curvature_x")?, last(r[0], "curvature_y")?);
            let centre = last(r[0], "center_height")?;
            let tips = last(r[0], "tip_z")?;
            judged(
                (kx - ky).abs() / kx.abs().max(1e-12),
                kx > 0.05 && (kx - ky).abs() < 0.05 * kx && centre > tips + 2.0,
                format!("κx {kx:.3}, κy {ky:.3} /mm, centre {centre:.2} mm, tip {tips:.2} mm"),
            )
        },
    ));
    c.push(check(
        "square-arch",
        "§5.1",
        "the square under a cathode, six casts (5 % thickness and stiffness scatter), 40 s",
        "arches in an unpredictable direction",
        ARCH_CRITERION,
        false,
        seeded("square-plate", &[CAST_SHAPE_RUN]),
        |r| arch_directions(r, None),
    ));
    c.push(check(
        "cross-stable",
        "§5.1",
        "the cross under a cathode, six casts (5 % thickness and stiffness scatter), 40 s",
        "domes reliably",
        "every cast a dome: κx and κy within 5 % of each other",
        false,
        seeded("cross-plate", &[CAST_SHAPE_RUN]),
        |r| {
            let worst = r
                .iter()
                .map(|r| {
                    let (kx, ky) = (last(r, "curvature_x")?, last(r, "curvature_y")?);
                    Ok((kx - ky).abs() / (0.5 * (kx + ky)).abs().max(1e-12))
                })
                .collect::<Result<Vec<f64>, String>>()?
                .into_iter()
                .fold(0.0, f64::max);
            judged(
                worst,
                worst < 0.05,
                format!("κx and κy differ by {:.1} % at most", 100.0 * worst),
            )
        },
    ));
    let anemone =
        |d: &'static str, t: &'static str| with(d, &[t, "simulate.snapshot_interval=0.5"]);
    c.push(check(
        "anemone-10v",
        "§5.1",
        "sea anemone, 10 V 0.1 Hz (first 6 s)",
        "bends the whole tentacle",
        "tips (23–26 mm out) swing > 1 mm, mid-length (13–17 mm) > a third of that",
        false,
        vec![anemone("sea-anemone-10v", "simulate.duration=6")],
        |r| {
            let (tip, mid) = tentacle_swings(r[0])?;
            judged(
                tip,
                tip > 1.0 && mid > tip / 3.0,
                format!("tips {tip:.2} mm, mid-length {mid:.2} mm"),
            )
        },
    ));
    c.push(check(
        "anemone-4v",
        "§5.1",
        "sea anemone, 4 V 0.5 Hz (first 2 s)",
        "swings only the thin tips",
        "tips swing > 0.2 mm and more than the mid-length",
        false,
        vec![anemone("sea-anemone", "simulate.duration=2")],
        |r| {
            let (tip, mid) = tentacle_swings(r[0])?;
            judged(
                tip,
                tip > 0.2 && tip > mid,
                format!("tips {tip:.3} mm, mid-length {mid:.3} mm"),
            )
        },
    ));
    c.push(check(
        "butterfly-swims",
        "§5.1",
        "sea butterfly, 0.5 Hz saw wave 0 → 10 V, 20 s",
        "swims toward the anode at about 1 mm/s",
        "mean speed toward the anode (+x) 1 mm/s ± 50 %",
        false,
        vec![s("sea-butterfly")],
        |r| {
            let span = r[0].times.last().copied().unwrap_or(0.0);
            let v = mean_x_travel(r[0])? / span.max(1e-9);
            Ok(quantitative(v, 1.0, Tol::Rel(0.5), "mm/s"))
        },
    ));
}

fn turning_over_and_curling(c: &mut Vec<Check>) {
    // The operator moves right (+x): the book's beam turns right, its +x end to the floor.
    let beam = |r: &SimResult| -> Result<(f64, String), String> {
        let now = last(r, "turned_over")?;
        let o = last(r, "orientation")?;
        let when = |v: f64| first_time(r, "turned_over", move |x| x == v);
        let words = match (when(1.0)?, when(-1.0)?) {
            (Some(t), _) if now == 1.0 => format!("turned right (+x) at {t:.1} s"),
            (_, Some(t)) if now == -1.0 => {
                format!("turned left (−x, away from the operator) at {t:.1} s")
            }
            _ => "not turned over".into(),
        };
        Ok((now, format!("{words}; orientation {o:.2}")))
    };
    at_both_solutions(
        c,
        ("beam-turnover", &[]),
        ["beam-turnover-70", "beam-turnover-70-default-solution"],
        [
            "beam, up operator 70 s then shifted right",
            "beam, up operator 70 s then shifted right, at the default solution",
        ],
        |id, observation, scenes| {
            check(
                id,
                "§6.3",
                observation,
                "turned over to the right (in 5 s)",
                "turned right at the end, first so after the switch at 70 s: its +x end on the floor facing it, the −x end off it",
                false,
                scenes,
                move |r| {
                    let (now, words) = beam(r[0])?;
                    // A beam that falls right before the operator moves has not been turned by it.
                    let right = first_time(r[0], "turned_over", |x| x == 1.0)?;
                    judged(now, now == 1.0 && right.is_some_and(|t| t >= 70.0), words)
                },
            )
        },
    );
    at_both_solutions(
        c,
        ("beam-turnover", &["program.step[0].duration=40"]),
        ["beam-turnover-40", "beam-turnover-40-default-solution"],
        [
            "beam, up operator 40 s then shifted right",
            "beam, up operator 40 s then shifted right, at the default solution",
        ],
        |id, observation, scenes| {
            check(
                id,
                "§6.3",
                observation,
                "does not turn over (an asymmetric convex shape)",
                "not turned right at the end",
                false,
                scenes,
                move |r| {
                    let (now, words) = beam(r[0])?;
                    judged(now, now != 1.0, words)
                },
            )
        },
    );
    let turned = |r: &SimResult| -> Result<(bool, Option<f64>), String> {
        Ok((
            last(r, "turned_over")? > 0.5,
            first_time(r, "turned_over", |v| v > 0.5)?,
        ))
    };
    c.push(check(
        "starfish-turnover",
        "§6.3",
        "starfish, diagonal up operator 40 s then shifted north-east",
        "turned over 5 of 5, three or four rays on the floor",
        "upside down at the centre with ≥ 3 ray tips on the floor at the end",
        true,
        vec![s("starfish-turnover")],
        move |r| {
            let (now, when) = turned(r[0])?;
            let rays = last(r[0], "tips_on_floor")?;
            let o = last(r[0], "orientation")?;
            judged(
                now as u8 as f64,
                now,
                format!(
                    "{}; {rays} ray tips on the floor; orientation {o:.2}",
                    match when {
                        Some(t) => format!("turned over at {t:.1} s"),
                        None => "not turned over".into(),
                    }
                ),
            )
        },
    ));
    at_both_solutions(
        c,
        ("starfish-turnover", &[]),
        [
            "starfish-centre-at-switch",
            "starfish-centre-at-switch-default-solution",
        ],
        [
            "starfish centre height at the switch (40 s): the observation the chapter's solution is calibrated on",
            "starfish centre height at the switch (40 s), at the default solution",
        ],
        |id, observation, scenes| {
            measured(
                id,
                "§6.3",
                observation,
                "about 6 mm",
                (6.0, Tol::Rel(0.2), "mm"),
                true,
                scenes,
                |r| at(r[0], "center_height", 40.0),
            )
        },
    );
    c.push(check(
        "starfish-checkerboard",
        "§6.3",
        "starfish under a constant ±10 V checkerboard, 400 s",
        "turned over with no switching",
        "upside down at the centre with ≥ 3 ray tips on the floor at the end",
        true,
        vec![s("starfish-checkerboard")],
        move |r| {
            let (now, _) = turned(r[0])?;
            let o = last(r[0], "orientation")?;
            judged(
                now as u8 as f64,
                now,
                format!(
                    "{}; orientation {o:.2}",
                    if now {
                        "turned over"
                    } else {
                        "not turned over"
                    }
                ),
            )
        },
    ));
    c.push(check(
        "starfish-checkerboard-moves",
        "§6.3",
        "starfish under a constant ±10 V checkerboard, 400 s: where its centre goes",
        "from under V23 to under V32, with no switching",
        "the centre ends nearer V32 (−7.5, −7.5) than V23 (7.5, 7.5)",
        true,
        vec![s("starfish-checkerboard")],
        |r| {
            let r = r[0];
            let (x0, y0) = (at(r, "center_x", 0.0)?, at(r, "center_y", 0.0)?);
            let (x, y) = (last(r, "center_x")?, last(r, "center_y")?);
            let to32 = (x + 7.5).hypot(y + 7.5);
            let to23 = (x - 7.5).hypot(y - 7.5);
            let strain = r
                .final_values
                .get("surface_strain_peak")
                .and_then(|v| v.as_f64())
                .unwrap_or(f64::NAN);
            judged(
                to23 - to32,
                to32 < to23,
                format!(
                    "centre ({x0:.2}, {y0:.2}) → ({x:.2}, {y:.2}) mm, {to32:.1} mm from V32, \
                     {to23:.1} from V23; peak surface strain {strain:.2}"
                ),
            )
        },
    ));
    c.push(check(
        "starfish-raise",
        "§6.3",
        "40 mm starfish: E23 anodic, E43 anodic, E33 cathodic, E33 anodic (30 s each)",
        "raises one ray, then the opposite ray; convex; concave",
        "at 30 s the north ray tip highest of north/south, at 60 s the south one; at 90 s centre above the ray tips, at 120 s below",
        false,
        vec![s("starfish-raise")],
        |r| {
            let r = r[0];
            let (n30, s30) = (
                extreme_height_at(r, [0.0, 1.0], 30.0)?,
                extreme_height_at(r, [0.0, -1.0], 30.0)?,
            );
            let (n60, s60) = (
                extreme_height_at(r, [0.0, 1.0], 60.0)?,
                extreme_height_at(r, [0.0, -1.0], 60.0)?,
            );
            let c90 = at(r, "center_height", 90.0)?;
            let c120 = at(r, "center_height", 120.0)?;
            let tips = |t: f64| -> Result<f64, String> {
                Ok(0.5
                    * (extreme_height_at(r, [0.0, 1.0], t)?
                        + extreme_height_at(r, [0.0, -1.0], t)?))
            };
            let (t90, t120) = (tips(90.0)?, tips(120.0)?);
            let ok = n30 > s30 && s60 > n60 && c90 > t90 && c120 < t120;
            judged(
                ok as u8 as f64,
                ok,
                format!(
                    "30 s N {n30:.1}/S {s30:.1}; 60 s N {n60:.1}/S {s60:.1}; centre−tips {:.1} at 90 s, {:.1} at 120 s (mm)",
                    c90 - t90,
                    c120 - t120
                ),
            )
        },
    ));
    for (id, design) in [("curl-m2", "curl-m2"), ("curl-m3", "curl-m3")] {
        c.push(check(
            id,
            "§6.3",
            if id == "curl-m2" {
                "fixed strip curled around the M2 spacer"
            } else {
                "fixed strip curled around the M3 spacer"
            },
            "wrapped in about 180 s",
            "contact arc > 1.5 rad (86°) at 180 s and its median over 60–180 s too",
            false,
            vec![s(design)],
            |r| {
                let r = r[0];
                let arc = last(r, "wrap_angle")?;
                let mut held: Vec<f64> = r
                    .times
                    .iter()
                    .zip(series(r, "wrap_angle")?)
                    .filter(|(t, _)| **t >= 60.0)
                    .map(|(_, w)| *w)
                    .collect();
                held.sort_by(f64::total_cmp);
                let median = held.get(held.len() / 2).copied().unwrap_or(0.0);
                judged(
                    arc.to_degrees(),
                    arc > 1.5 && median > 1.5,
                    format!(
                        "arc {:.0}° at the end, median {:.0}°",
                        arc.to_degrees(),
                        median.to_degrees()
                    ),
                )
            },
        ));
    }
}
