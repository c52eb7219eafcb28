//! The macro basis on the 4 × 4 checkerboard (docs/VALIDATION.md, "3-D macro basis"): set-up
//! time, boundary error by class at dense points on the quadrant's plates, the field at the
//! gel against the converged reference, and the time of a new pattern at 1,000 points.
//!
//! cargo run --release --example field_macro [-- cells=12 rim=3 degree=5] [noref] [speed]
//! (`noref` skips the reference, `speed` the boundary check and times set-up best of 10)

use std::time::Instant;

use gelcad::field::macro_basis::{MacroMesh, PlateResponse};
use gelcad::field::reference::{BoxElectrode, Grading, Mirror, Panel, Reference, box_panels};
use gelcad::field::{FieldSolver, ImagePlanes, MILLIAMPS_PER_AMP, Macro3d, cases};
use nalgebra::{Point3, Vector3};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let noref = args.iter().any(|a| a == "noref");
    let speed = args.iter().any(|a| a == "speed");
    let mut mesh = MacroMesh::default();
    for a in &args {
        if let Some(v) = a.strip_prefix("cells=") {
            mesh.cells = v.parse().expect("cells=N");
        } else if let Some(v) = a.strip_prefix("rim=") {
            mesh.rim_cells = v.parse().expect("rim=N");
        } else if let Some(v) = a.strip_prefix("degree=") {
            mesh.degree = v.parse().expect("degree=N");
        }
    }
    let layout = cases::matrix_4x4(15.0);
    let volts = cases::checkerboard_volts();
    let t0 = Instant::now();
    let r = PlateResponse::solve([5.0, 5.0, 0.1], false, &mesh).unwrap();
    println!(
        "isolated plate: {:.1} ms, {} responses",
        t0.elapsed().as_secs_f64() * 1e3,
        r.exps.len()
    );
    let mut best = f64::INFINITY;
    let mut sys = None;
    for _ in 0..if speed { 10 } else { 1 } {
        let t0 = Instant::now();
        sys = Some(
            Macro3d::macro_plates_with(layout.clone(), ImagePlanes::none(), &mesh).expect("solve"),
        );
        best = best.min(t0.elapsed().as_secs_f64() * 1e3);
    }
    let sys = sys.unwrap();
    println!("set-up {best:.1} ms (best), {} unknowns", sys.unknowns());
    let f = sys.with_pattern(&cases::checkerboard()).unwrap();
    let t1 = Instant::now();
    let mut worst = [0.0f64; 4];
    for &k in if speed {
        &[][..]
    } else {
        &[0usize, 1, 4, 5][..]
    } {
        let c = layout.electrodes[k].as_plate().unwrap().center;
        for (p, class) in cases::plate_surface_points(c, [5.0, 5.0, 0.1], 12) {
            let e = (f.potential(&p) - volts[k]).abs() / 10.0;
            worst[class as usize] = worst[class as usize].max(e);
        }
    }
    println!(
        "boundary error % of 10 V (interior / edge lines / rim / corners): {} ({:.1} s)",
        worst
            .iter()
            .map(|w| format!("{:.3}", 100.0 * w))
            .collect::<Vec<_>>()
            .join(" / "),
        t1.elapsed().as_secs_f64()
    );
    let points: Vec<Point3<f64>> = (0..40)
        .flat_map(|i| {
            (0..25).map(move |j| Point3::new(-30.0 + 1.5 * i as f64, -18.0 + 1.5 * j as f64, 1.0))
        })
        .collect();
    let reps = if speed { 2000 } else { 50 };
    let t2 = Instant::now();
    for r in 0..reps {
        let pattern: Vec<_> = (0..16)
            .map(|e| {
                gelcad::field::Potential::Fixed(if (e / 4 + r) % 2 == 0 { 10.0 } else { -10.0 })
            })
            .collect();
        let g = sys.with_pattern(&pattern).unwrap();
        std::hint::black_box(g.try_sample_many(&points).unwrap());
    }
    println!(
        "new pattern + 1,000 points: {:.3} ms",
        t2.elapsed().as_secs_f64() * 1e3 / reps as f64
    );
    if noref {
        return;
    }
    let boxes = BoxElectrode::of_layout(&layout).unwrap();
    let gr = Grading {
        cells: [12, 12, 3],
        power: 4.0,
    };
    let all: Vec<Panel> = boxes
        .iter()
        .enumerate()
        .flat_map(|(e, b)| box_panels(b, &gr, e))
        .collect();
    let m = |axis, at, odd| Mirror { axis, at, odd };
    let rref = Reference::solve(
        &all,
        &[m(0, 0.0, true), m(1, 0.0, true), m(2, 15.0, false)],
        &volts,
    )
    .unwrap();
    let (floor, below) = cases::gel_points();
    let sigma = layout.conductivity * MILLIAMPS_PER_AMP;
    for (name, pts) in [("z = 0", &floor), ("z = 10 mm", &below)] {
        let rf: Vec<Vector3<f64>> = pts.iter().map(|p| rref.field(p) * sigma).collect();
        let mf: Vec<Vector3<f64>> = pts.iter().map(|p| f.current_density(p)).collect();
        println!(
            "field at the gel {name}: max |Δi| / max |i| against the N = 12 reference {:.5}",
            cases::max_relative_difference(&mf, &rf)
        );
    }
}
