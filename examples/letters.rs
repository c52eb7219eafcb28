//! The letter search of docs/physics.md §6.2 (book section 7.3): every 8-symbol polarity string at every
//! symbol interval of a grid (10 to 120 s in 10 s steps by default), run with the kinematic
//! model on the wave-formation strip at 0.10 mA/mm², scored by the performance functions
//! f1, f2, f3, f01, f10 on the final shape; the best string per letter is printed and, with
//! `--write`, written to designs/letter-<x>.toml.
//!
//! Run: `cargo run --release --example letters [-- --write] [--intervals 10,20,...]`
//!
//! Symbols: 0 = upper plate anodic (the strip bends up, θ grows), 1 = the other polarity.

use gelcad::control::shape;

use std::path::Path;

use gelcad::design::{LoadedDesign, Step};
use gelcad::pipeline::load_file;
use gelcad::sim::{Silent, simulate};
use shape::{Letter, symbol_string, symbols};

const CURRENT: f64 = 0.10;
const SYMBOLS: u32 = 8;

fn program(base: &LoadedDesign, code: u32, interval: f64) -> LoadedDesign {
    let mut l = base.clone();
    let template = l.design.program.step[0].clone();
    l.design.program.step = symbols(code, SYMBOLS)
        .into_iter()
        .map(|s| Step {
            current_density: Some(if s == 0 { CURRENT } else { -CURRENT }),
            duration: interval,
            label: None,
            ..template.clone()
        })
        .collect();
    l.design.program.repeat = 1;
    l.design.simulate.duration = None;
    l
}

/// Final tangent angles of every link after running `code` at `interval`.
fn final_angles(base: &LoadedDesign, code: u32, interval: f64) -> Vec<f64> {
    let l = program(base, code, interval);
    let r = simulate(&l, None, &Silent).expect("letter run");
    r.snapshots.last().expect("snapshot").values["tangent_angle"].clone()
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let write = args.iter().any(|a| a == "--write");
    let intervals: Vec<f64> = match args.iter().position(|a| a == "--intervals") {
        Some(k) => args[k + 1]
            .split(',')
            .map(|s| s.parse().expect("interval"))
            .collect(),
        None => (1..=12).map(|k| 10.0 * k as f64).collect(),
    };
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let base = load_file(&root.join("designs/wave-formation.toml"), &[]).expect("wave-formation");
    let mut best: Vec<(f64, u32, f64)> = vec![(f64::NEG_INFINITY, 0, 0.0); Letter::ALL.len()];
    for &interval in &intervals {
        for code in 0..(1u32 << SYMBOLS) {
            let theta = final_angles(&base, code, interval);
            for (k, letter) in Letter::ALL.iter().enumerate() {
                let f = letter.score(&theta);
                // Strictly greater: ties keep the first found (shortest interval, lowest code),
                // so the search is deterministic.
                if f > best[k].0 {
                    best[k] = (f, code, interval);
                }
            }
        }
    }
    println!(
        "letter  score     string    interval  runs={}",
        intervals.len() * 256
    );
    for (k, letter) in Letter::ALL.iter().enumerate() {
        let (f, code, interval) = best[k];
        let s = symbol_string(&symbols(code, SYMBOLS));
        println!("{:6}  {f:8.4}  {s}  {interval:6.0} s", letter.name());
        if write {
            let theta = final_angles(&base, code, interval);
            let text = design_text(*letter, &s, interval, f, &theta, &intervals);
            let path = root.join(format!(
                "designs/letter-{}.toml",
                letter.name().to_lowercase()
            ));
            std::fs::write(&path, text).expect("write design");
            println!("        wrote {}", path.display());
        }
    }
}

fn design_text(
    letter: Letter,
    string: &str,
    interval: f64,
    score: f64,
    theta: &[f64],
    intervals: &[f64],
) -> String {
    let f = match letter {
        Letter::C => "f1 = θ_0 − θ_1 (one half-wave)",
        Letter::S => "f2 = 2θ_½ − θ_0 − θ_1 (two half-waves)",
        Letter::E => "f3 = θ_0 − 2θ_⅓ + 2θ_⅔ − θ_1 (three half-waves)",
        Letter::J => "f01 = (θ_½ − θ_1) − (θ_½ − θ_0)² (straight root, curved tip)",
        Letter::L => "f10 = (θ_0 − θ_½) − (θ_½ − θ_1)² (curved root, straight tip)",
    };
    let lo = intervals.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = intervals.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let name = letter.name().to_lowercase();
    let mut out = format!(
        "# letter-{name}: shaping the strip into the letter {L} by switching the polarity of a uniform field.\n\
         #\n\
         # Source: book section 7.3 (docs/physics.md §6.2): the wave-formation strip and plates (21 × 4 × 1 mm,\n\
         # clamped over 5 mm, 16 mm free, held midway between horizontal plates at ±20 mm), a uniform\n\
         # 0.10 mA/mm² field, an 8-symbol polarity string at a fixed interval chosen by enumerating all\n\
         # 256 strings at intervals of {lo:.0} to {hi:.0} s and keeping the one maximising\n\
         # {f}, evaluated on the final shape.\n\
         # Found by `cargo run --release --example letters -- --write` (kinematic model, a = 2.19e-2,\n\
         # d = 2.01e-3, 1 mm links, dt 1 s): string {string} at {interval:.0} s per symbol, score {score:.4};\n\
         # final tangent angles root→tip θ_0 = {t0:.3}, θ_½ = {th:.3}, θ_1 = {t1:.3} rad.\n\
         # Symbols: 0 = upper (+z) plate anodic (current_density > 0: the strip bends up, θ grows),\n\
         # 1 = the lower plate anodic (gelcad's convention; the book does not say which).\n\
         # {book}\n\
         name = \"letter-{name}\"\n\
         about = \"Wave-formation strip shaped into {L}: polarity string {string} at {interval:.0} s per symbol, 0.10 mA/mm² (book sec. 7.3)\"\n\
         \n\
         [material]\n\
         preset = \"pamps\"\n\
         \n\
         [gel]\n\
         outline = {{ kind = \"rectangle\", length = 21.0, width = 4.0 }}   # 16 mm free + 5 mm clamp\n\
         thickness = {{ kind = \"uniform\", value = 1.0 }}\n\
         fixture = {{ kind = \"clamp\", end = \"-x\", length = 5.0 }}\n\
         placement = {{ on = \"held\", origin = [5.5, 0.0, 0.0], x_axis = \"+x\", normal = \"+z\" }}\n\
         \n\
         [electrodes]\n\
         kind = \"uniform\"\n\
         axis = \"z\"\n\
         gap = 40.0\n",
        L = letter.name(),
        t0 = shape::angle_at(theta, 0.0),
        th = shape::angle_at(theta, 0.5),
        t1 = shape::angle_at(theta, 1.0),
        book = match letter {
            Letter::C | Letter::S | Letter::E => {
                "The book formed this letter on real 16 mm gels, switching on the tip angle."
            }
            _ => "The book shows this letter in simulation only.",
        },
    );
    for (k, ch) in string.chars().enumerate() {
        let i = if ch == '0' { CURRENT } else { -CURRENT };
        out.push_str(&format!(
            "\n[[program.step]]\nlabel = \"symbol {} = {ch}\"\ncurrent_density = {i:.2}\nduration = {interval:.1}\n",
            k + 1
        ));
    }
    out.push_str("\n[simulate]\nmodel = \"auto\"\ndt = 1.0\nsnapshot_interval = 10.0\n");
    out
}
