//! Prints the field solver's convergence tables for docs/VALIDATION.md:
//! `cargo run --release --example field_convergence`. The 3-D rows are the edge-wrap patches
//! over their discretisation numbers, against the finest of them (self-convergence; the
//! converged reference is `field_reference matrix`).

#[path = "../tests/support/cases.rs"]
mod cases;

use std::time::Instant;

use gelcad::field::*;
use nalgebra::{Point3, Vector3};

fn strip(label: &str, x: f64, z: f64, w: f64, len: f64) -> Electrode {
    Electrode::plate(
        label,
        Plate::axis_aligned(Point3::new(x, 0.0, z), [w, len], 2),
    )
}

fn main() {
    two_d();
    println!(
        "\n### 3-D: 4 × 4 matrix at z = 15 mm, checkerboard ±10 V, current density on the floor plane z = 0 (21 × 21 points, ±35 mm)\n"
    );
    let layout = cases::matrix_4x4(15.0);
    let pattern = cases::checkerboard();
    let (pts, pts5) = cases::gel_points();
    let run = |d: &Discretisation| {
        let t = Instant::now();
        let sys = Csm3d::plates(layout.clone(), d, ImagePlanes::none()).unwrap();
        let el = t.elapsed().as_secs_f64() * 1e3;
        let f = sys.with_pattern(&pattern).unwrap();
        let a: Vec<_> = pts
            .iter()
            .map(|p| f.try_current_density(p).unwrap())
            .collect();
        let b: Vec<_> = pts5
            .iter()
            .map(|p| f.try_current_density(p).unwrap())
            .collect();
        (sys.unknowns(), el, a, b)
    };
    let reference = Discretisation {
        patch_size: 2.5,
        edge_levels: 2,
        rim_layers: 2,
        far_ratio: 8.0,
        ..Default::default()
    };
    let (nr, tr, ra, rb) = run(&reference);
    println!(
        "Reference: edge wrap, patch 2.5 mm, edge levels 2, two-layer rims, far ratio 8: {nr} unknowns, set-up {tr:.0} ms.\n"
    );
    println!(
        "| rim layers | patch mm | edge levels | far ratio | unknowns | set-up ms (wall) | max Δi / max i at z = 0 | at z = 10 mm (5 mm below) |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for (rim, ps, lv, far) in [
        (0, 5.0, 0, 4.0),
        (1, 5.0, 0, 4.0),
        (1, 5.0, 0, 8.0),
        (2, 5.0, 0, 4.0),
        (1, 4.0, 0, 4.0),
        (1, 3.34, 0, 4.0),
        (1, 2.5, 0, 4.0),
        (1, 5.0, 1, 4.0),
        (2, 5.0, 1, 4.0),
        (1, 3.34, 1, 4.0),
        (2, 5.0, 2, 4.0),
    ] {
        let d = Discretisation {
            patch_size: ps,
            edge_levels: lv,
            rim_layers: rim,
            far_ratio: far,
            ..Default::default()
        };
        let (n, el, a, b) = run(&d);
        println!(
            "| {rim} | {ps} | {lv} | {far} | {n} | {el:.0} | {:.4} | {:.4} |",
            cases::max_relative_difference(&a, &ra),
            cases::max_relative_difference(&b, &rb)
        );
    }

    speed(
        &layout,
        &Discretisation::default(),
        "the default discretisation (edge wrap)",
    );
}

/// On-CPU time of this thread, ns, from /proc/thread-self/schedstat (first field): unlike wall
/// time it does not count waiting for a core on a shared machine.
fn cpu_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}

fn speed(layout: &Layout, disc: &Discretisation, what: &str) {
    let disc = *disc;
    let reps = 40;
    let (w0, c0) = (Instant::now(), cpu_ns());
    for _ in 0..reps {
        std::hint::black_box(Csm3d::plates(layout.clone(), &disc, ImagePlanes::none()).unwrap());
    }
    let (w1, c1) = (w0.elapsed().as_secs_f64() * 1e3 / reps as f64, cpu_ns());
    let sys = Csm3d::plates(layout.clone(), &disc, ImagePlanes::none()).unwrap();
    let points: Vec<Point3<f64>> = (0..40)
        .flat_map(|i| {
            (0..25).map(move |j| Point3::new(-30.0 + 1.5 * i as f64, -18.0 + 1.5 * j as f64, 1.0))
        })
        .collect();
    let (w2, c2) = (Instant::now(), cpu_ns());
    for k in 0..reps {
        let pattern: Vec<Potential> = (0..16)
            .map(|e| Potential::Fixed(if (e / 4 + k) % 2 == 0 { 10.0 } else { -10.0 }))
            .collect();
        let f = sys.with_pattern(&pattern).unwrap();
        std::hint::black_box(f.try_sample_many(&points).unwrap());
    }
    let (w3, c3) = (w2.elapsed().as_secs_f64() * 1e3 / reps as f64, cpu_ns());
    let ms = |a: Option<u64>, b: Option<u64>| match (a, b) {
        (Some(a), Some(b)) => format!("{:.2}", (b - a) as f64 / 1e6 / reps as f64),
        _ => "n/a".into(),
    };
    println!("\n### Speed at {what} ({} unknowns)\n", sys.unknowns());
    println!("| operation | wall ms | on-CPU ms |");
    println!("|---|---|---|");
    println!("| factorise the 4 × 4 matrix | {w1:.2} | {} |", ms(c0, c1));
    println!("| new pattern + 1,000 points | {w3:.2} | {} |", ms(c2, c3));
}

/// The 2-D tables: the book's accuracy case and the strip array.
fn two_d() {
    println!("### 2-D: book accuracy case (30 mm plates facing at 30 mm, 5 V / 0 V)\n");
    println!(
        "| spacing mm | set-back ratio | corner levels | unknowns | max boundary error V | % of 5 V | i at centre mA/mm² |"
    );
    println!("|---|---|---|---|---|---|---|");
    let book = Layout::new(vec![
        strip("1", 0.0, 15.0, 30.0, 100.0),
        strip("2", 0.0, -15.0, 30.0, 100.0),
    ]);
    for (sp, sb, cl) in [
        (0.1, 1.2, 0),
        (0.1, 1.2, 1),
        (0.1, 1.2, 2),
        (0.1, 1.2, 3),
        (0.1, 1.2, 4),
        (0.1, 1.2, 5),
        (0.1, 0.8, 3),
        (0.05, 1.2, 3),
        (0.16, 1.2, 3),
    ] {
        let d = Discretisation {
            spacing: sp,
            setback_ratio: sb,
            corner_levels: cl,
            ..Default::default()
        };
        let sys = Csm2d::strips(book.clone(), Vector3::y(), &d, ImagePlanes::none()).unwrap();
        let f = sys
            .with_pattern(&[Potential::Fixed(5.0), Potential::Fixed(0.0)])
            .unwrap();
        let err = sys
            .discretised()
            .test_points
            .iter()
            .map(|(e, p)| (f.try_potential(p).unwrap() - f.electrode_potentials()[*e]).abs())
            .fold(0.0, f64::max);
        let i = f.try_current_density(&Point3::origin()).unwrap();
        println!(
            "| {sp} | {sb} | {cl} | {} | {err:.4} | {:.2} | {:.5} |",
            sys.unknowns(),
            err / 5.0 * 100.0,
            -i.z
        );
    }
}
