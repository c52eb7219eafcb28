//! Prints the field solver's convergence tables for docs/VALIDATION.md:
//! `cargo run --release --example field_convergence`.

use std::time::Instant;

use gelcad::field::*;
use nalgebra::{Point3, Vector3};

fn strip(label: &str, x: f64, z: f64, w: f64, len: f64) -> Electrode {
    Electrode::plate(
        label,
        Plate::axis_aligned(Point3::new(x, 0.0, z), [w, len], 2),
    )
}

fn matrix_4x4(height: f64) -> Layout {
    let mut els = Vec::new();
    for r in 0..4 {
        for c in 0..4 {
            let (x, y) = (-22.5 + 15.0 * c as f64, 22.5 - 15.0 * r as f64);
            els.push(Electrode::plate(
                format!("E{}{}", r + 1, c + 1),
                Plate::axis_aligned(Point3::new(x, y, height), [10.0, 10.0], 2),
            ));
        }
    }
    Layout::new(els)
}

fn max_rel(a: &[Vector3<f64>], b: &[Vector3<f64>]) -> f64 {
    let scale = b.iter().map(|v| v.norm()).fold(0.0, f64::max);
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).norm())
        .fold(0.0, f64::max)
        / scale
}

fn main() {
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

    println!(
        "\n### 3-D: 4 × 4 matrix at z = 15 mm, checkerboard ±10 V, current density on the floor plane z = 0 (21 × 21 points, ±35 mm)\n"
    );
    let layout = matrix_4x4(15.0);
    let pattern: Vec<Potential> = (0..16)
        .map(|i| {
            Potential::Fixed(if (i / 4 + i % 4) % 2 == 0 {
                10.0
            } else {
                -10.0
            })
        })
        .collect();
    let pts: Vec<Point3<f64>> = (0..21)
        .flat_map(|ix| {
            (0..21)
                .map(move |iy| Point3::new(-35.0 + 3.5 * ix as f64, -35.0 + 3.5 * iy as f64, 0.0))
        })
        .collect();
    let pts5: Vec<Point3<f64>> = pts.iter().map(|p| Point3::new(p.x, p.y, 10.0)).collect();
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
        box_faces: true,
        ..Default::default()
    };
    let (nr, tr, ra, rb) = run(&reference);
    println!(
        "Reference: patch 2.5 mm, edge levels 2, both faces and two-layer rims: {nr} unknowns, set-up {tr:.0} ms.\n"
    );
    println!(
        "| faces | rim | patch mm | edge levels | unknowns | set-up ms | max Δi / max i at z = 0 | at z = 10 mm (5 mm below) |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for (bx, rim, ps, lv) in [
        (false, false, 5.0, 1),
        (false, false, 2.0, 1),
        (false, true, 5.0, 1),
        (false, true, 3.4, 1),
        (false, true, 2.0, 1),
        (true, true, 10.0, 1),
        (true, true, 5.0, 1),
        (true, true, 5.0, 0),
        (true, true, 3.4, 1),
        (true, true, 5.0, 2),
    ] {
        let d = Discretisation {
            patch_size: ps,
            edge_levels: lv,
            rim,
            box_faces: bx,
            ..Default::default()
        };
        let (n, el, a, b) = run(&d);
        println!(
            "| {} | {} | {ps} | {lv} | {n} | {el:.0} | {:.4} | {:.4} |",
            if bx { "both" } else { "mid" },
            rim,
            max_rel(&a, &ra),
            max_rel(&b, &rb)
        );
    }
}
