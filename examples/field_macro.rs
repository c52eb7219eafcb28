//! The macro basis on the 4 × 4 checkerboard (docs/VALIDATION.md, "3-D macro basis"): set-up
//! time, boundary error by class at dense points on the quadrant's plates, the field at the
//! gel against the converged reference, and the time of a new pattern at 1,000 points.
//!
//! cargo run --release --example field_macro [-- cells=12 rim=3 degree=5] [noref] [speed]
//! (`noref` skips the reference, `speed` the boundary check and times set-up best of 10);
//! `-- pair`: the sea butterfly's facing pair instead (boundary error, macro against patches);
//! `-- array`: the 16-strip array in 3-D, likewise

#[path = "../tests/support/cases.rs"]
mod cases;

use std::time::Instant;

use gelcad::field::macro_basis::{MacroMesh, PlateResponse};
use gelcad::field::reference::{BoxElectrode, Grading, Mirror, Panel, Reference, box_panels};
use gelcad::field::{Csm3d, Discretisation, Electrode, Layout, Plate, Potential};
use gelcad::field::{FieldSolver, ImagePlanes, MILLIAMPS_PER_AMP, Macro3d};
use nalgebra::{Point3, Vector3};

/// The sea butterfly's facing pair turned to face along z (40 × 25 mm plates, 0.2 mm thick,
/// 65 mm apart, 10 V / 0 V): the boundary error by class on one plate (the other mirrors
/// it), macro basis against the edge-wrap patches.
fn pair() {
    let plate = |l: &str, z: f64| {
        Electrode::plate(
            l,
            Plate::axis_aligned(Point3::new(0.0, 0.0, z), [40.0, 25.0], 2),
        )
    };
    let layout = Layout::new(vec![plate("a", 32.5), plate("b", -32.5)]);
    compare(layout, &[10.0, 0.0], &[0], [20.0, 12.5, 0.1]);
}

/// The 16-strip array in 3-D (4 × 20 mm strips, 2 mm gaps, 10 mm up), strip 8 at −10 V and
/// the rest at 0 V (the free gels' pattern): the boundary error by class over strips 7–9
/// (the driven one and its neighbours) and 0 (an end), macro basis against the patches.
fn array() {
    let strips: Vec<Electrode> = (0..16)
        .map(|k| {
            let x = (k as f64 - 7.5) * 6.0;
            Electrode::plate(
                format!("{k}"),
                Plate::axis_aligned(Point3::new(x, 0.0, 10.0), [4.0, 20.0], 2),
            )
        })
        .collect();
    let volts: Vec<f64> = (0..16).map(|k| if k == 8 { -10.0 } else { 0.0 }).collect();
    compare(Layout::new(strips), &volts, &[0, 7, 8, 9], [2.0, 10.0, 0.1]);
}

/// The macro set-up time, and the worst |φ − V| / 10 V by class over the plates `checked`
/// (all of half extents `half`), with the edge-wrap patches and the macro basis.
fn compare(layout: Layout, volts: &[f64], checked: &[usize], half: [f64; 3]) {
    let pattern: Vec<Potential> = volts.iter().map(|&v| Potential::Fixed(v)).collect();
    let patches = Csm3d::plates(
        layout.clone(),
        &Discretisation::default(),
        ImagePlanes::none(),
    )
    .unwrap();
    let t = Instant::now();
    let macro_basis = Macro3d::macro_plates(layout.clone(), ImagePlanes::none()).unwrap();
    println!("macro set-up {:.1} ms", t.elapsed().as_secs_f64() * 1e3);
    let report = |name: &str, f: &dyn FieldSolver, v: &[f64]| {
        let worst = cases::plate_boundary_error(f, &layout, v, checked, half, 10.0);
        println!(
            "{name}: boundary error % of 10 V (interior / edge lines / rim / corners): {}",
            percent(&worst)
        );
    };
    let f = patches.with_pattern(&pattern).unwrap();
    report("edge-wrap patches", &f, f.electrode_potentials());
    let g = macro_basis.with_pattern(&pattern).unwrap();
    report("macro basis", &g, g.electrode_potentials());
}

/// Boundary errors by class as "a / b / c / d" in %.
fn percent(worst: &[f64; 4]) -> String {
    worst
        .iter()
        .map(|w| format!("{:.3}", 100.0 * w))
        .collect::<Vec<_>>()
        .join(" / ")
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.iter().any(|a| a == "pair") {
        pair();
        return;
    }
    if args.iter().any(|a| a == "array") {
        array();
        return;
    }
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
    let checked: &[usize] = if speed { &[] } else { &[0, 1, 4, 5] };
    let worst = cases::plate_boundary_error(&f, &layout, &volts, checked, [5.0, 5.0, 0.1], 10.0);
    println!(
        "boundary error % of 10 V (interior / edge lines / rim / corners): {} ({:.1} s)",
        percent(&worst),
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
