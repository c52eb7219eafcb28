//! The converged reference for plate electrodes (`gelcad::field::reference`): its convergence
//! to published capacitances, its boundary error shrinking under refinement, and the default
//! solver's field at the gel measured against it (docs/VALIDATION.md, "3-D converged
//! reference"). Every test names its reference and tolerance.

#[path = "support/cases.rs"]
mod cases;

use gelcad::field::reference::*;
use gelcad::field::*;
use nalgebra::{Point3, Vector3};

fn cube() -> BoxElectrode {
    BoxElectrode {
        center: Point3::origin(),
        half: [0.5; 3],
    }
}

/// Relative capacitance errors of an isolated box at the given cells per half side (the same
/// count across every extent; a zero extent stays a sheet), grading power 4.
fn capacitance_errors(b: &BoxElectrode, ns: &[usize], published: f64) -> Vec<f64> {
    ns.iter()
        .map(|&n| {
            let cells = b.half.map(|h| if h > 0.0 { n } else { 0 });
            let r = isolated(b, &Grading { cells, power: 4.0 }).unwrap();
            (r.total_charge() / published - 1.0).abs()
        })
        .collect()
}

/// Unit cube: C = 0.66067813 · 4πε·side (Read's extrapolated boundary elements; Hwang &
/// Douglas). Measured: −0.087 / −0.011 / −0.0033 % at 4 / 8 / 12
/// cells per half side (`field_reference cube 4 8 12`). Asserted: each refinement cuts the
/// error by ≥ 3×, and 12 cells are within 0.01 %.
#[test]
fn reference_cube_capacitance_converges() {
    let e = capacitance_errors(&cube(), &[4, 8, 12], 0.660_678_13);
    assert!(e[1] < e[0] / 3.0 && e[2] < e[1] / 3.0, "{e:?}");
    assert!(e[2] < 1e-4, "cube capacitance off by {:.4} %", 100.0 * e[2]);
}

/// Thin unit square plate: C = 0.3667892 · 4πε·side (Read, COMPEL 23, 2004, ±1.1e-6).
/// Measured: −0.071 / −0.010 / −0.0015 % at 8 / 16 / 32 cells per half side
/// (`field_reference sheet 8 16 32`); the increments extrapolate to 0.366789, so the 0.36738
/// sometimes quoted is 0.16 % high. Asserted: ≥ 4× per doubling and within 0.01 % at 32.
#[test]
fn reference_square_plate_capacitance_converges() {
    let sheet = BoxElectrode {
        center: Point3::origin(),
        half: [0.5, 0.5, 0.0],
    };
    let e = capacitance_errors(&sheet, &[8, 16, 32], 0.366_789_2);
    assert!(e[1] < e[0] / 4.0 && e[2] < e[1] / 4.0, "{e:?}");
    assert!(
        e[2] < 1e-4,
        "square plate capacitance off by {:.4} %",
        100.0 * e[2]
    );
}

/// The isolated 10 × 10 × 0.2 mm plate at 1 V: the worst |φ − V| at the thirds of every panel
/// (corners, mid-sides and the points between: never a collocation point), by class (face
/// interior, face edge lines, rim, plate corners). Measured at 4 / 8 / 16 cells per half side
/// (rim cells N/4): worst 3.5 / 1.0 / 0.29 %, every class shrinking by 3–4× (`field_reference
/// plate 4 8 16`). Asserted: every class at least 2.5× smaller per doubling, all ≤ 0.5 % at 16.
#[test]
fn reference_plate_boundary_error_shrinks() {
    let b = BoxElectrode {
        center: Point3::origin(),
        half: [5.0, 5.0, 0.1],
    };
    let t = 1.0 / 3.0;
    let thirds = [-1.0, -2.0 * t, -t, 0.0, t, 2.0 * t, 1.0];
    let errors: Vec<[f64; 4]> = [(4, 1), (8, 2), (16, 4)]
        .iter()
        .map(|&(n, m)| {
            let r = isolated(
                &b,
                &Grading {
                    cells: [n, n, m],
                    power: 4.0,
                },
            )
            .unwrap();
            boundary_error(&r, &[b], &[1.0], &thirds, 1.0, |_| true)
        })
        .collect();
    for w in errors.windows(2) {
        for (k, (fine, coarse)) in w[1].iter().zip(&w[0]).enumerate() {
            assert!(*fine < coarse / 2.5, "class {k}: {errors:?}");
        }
    }
    assert!(errors[2].iter().all(|&e| e <= 0.005), "{errors:?}");
}

/// A layout, its voltages, and the points on the floor and 5 mm below the plates.
type Matrix = (Layout, Vec<f64>, Vec<Point3<f64>>, Vec<Point3<f64>>);

/// The 4 × 4 checkerboard at 15 mm and the gel points of `field_convergence` (21 × 21 over
/// ±35 mm) on the floor (z = 0) and 5 mm below the plates (z = 10 mm).
fn matrix() -> Matrix {
    let (floor, below) = cases::gel_points();
    (
        cases::matrix_4x4(15.0),
        cases::checkerboard_volts(),
        floor,
        below,
    )
}

/// The checkerboard is odd in x and y about the matrix centre and even in z about the plates'
/// mid-plane: the reference solves an eighth of the matrix.
fn checkerboard_reference(layout: &Layout, volts: &[f64], n: usize, m: usize) -> Reference {
    let boxes = BoxElectrode::of_layout(layout).unwrap();
    let mirrors = [
        Mirror {
            axis: 0,
            at: 0.0,
            odd: true,
        },
        Mirror {
            axis: 1,
            at: 0.0,
            odd: true,
        },
        Mirror {
            axis: 2,
            at: 15.0,
            odd: false,
        },
    ];
    let g = Grading {
        cells: [n, n, m],
        power: 4.0,
    };
    Reference::solve(&mesh(&boxes, &g), &mirrors, volts).unwrap()
}

/// The current density at the gel from the reference at 8 and 12 cells per half side (1,536
/// and 3,456 unknowns) differs by 1.3e-4 / 2.9e-4 of max |i| (floor / 5 mm below): the
/// reference is converged there to a few 1e-4. Against it the default discretisation (edge
/// wrap, 256 unknowns) is off by 0.86 / 0.90 % (`field_reference matrix 8 12`). Asserted: the
/// references agree within 5e-4, the symmetric solve is charge neutral and odd (φ = 0 on the
/// mirror planes), and the default is within 1 % of the finer reference at both planes.
#[test]
fn default_field_at_the_gel_against_the_reference() {
    let (layout, volts, floor, below) = matrix();
    let sigma = layout.conductivity * MILLIAMPS_PER_AMP;
    let coarse = checkerboard_reference(&layout, &volts, 8, 2);
    let fine = checkerboard_reference(&layout, &volts, 12, 3);
    assert!(fine.total_charge().abs() < 1e-12);
    assert!(fine.potential(&Point3::new(0.0, 7.3, 15.0)).abs() < 1e-12);
    let i = |r: &Reference, pts: &[Point3<f64>]| -> Vec<Vector3<f64>> {
        pts.iter().map(|p| r.field(p) * sigma).collect()
    };
    let (ra, rb) = (i(&fine, &floor), i(&fine, &below));
    let (ca, cb) = (i(&coarse, &floor), i(&coarse, &below));
    let (da, db) = (
        cases::max_relative_difference(&ca, &ra),
        cases::max_relative_difference(&cb, &rb),
    );
    assert!(da < 5e-4 && db < 5e-4, "reference not converged: {da} {db}");
    let sys = Csm3d::plates(
        layout.clone(),
        &Discretisation::default(),
        ImagePlanes::none(),
    )
    .unwrap();
    let pattern: Vec<Potential> = volts.iter().map(|&v| Potential::Fixed(v)).collect();
    // max |Δi| / max |i| of a solved field against the reference, on the floor and 5 mm below.
    let against = |f: &dyn FieldSolver| {
        let j = |pts: &[Point3<f64>]| -> Vec<Vector3<f64>> {
            pts.iter()
                .map(|p| f.try_current_density(p).unwrap())
                .collect()
        };
        (
            cases::max_relative_difference(&j(&floor), &ra),
            cases::max_relative_difference(&j(&below), &rb),
        )
    };
    let (ea, eb) = against(&sys.with_pattern(&pattern).unwrap());
    assert!(
        ea < 0.01 && eb < 0.01,
        "default at the gel: {ea:.4} (z = 0) / {eb:.4} (z = 10 mm)"
    );
    // The macro basis, the design default for layouts of plates: measured 0.09 / 0.12 % against the
    // N = 12 reference (VALIDATION.md, "3-D macro basis"); bound 0.3 %, within the reference's
    // own 5e-4 and the far form's TOL.
    let sys = Macro3d::macro_plates(layout, ImagePlanes::none()).unwrap();
    let (ma, mb) = against(&sys.with_pattern(&pattern).unwrap());
    assert!(
        ma < 3e-3 && mb < 3e-3,
        "macro basis at the gel: {ma:.5} (z = 0) / {mb:.5} (z = 10 mm)"
    );
}
