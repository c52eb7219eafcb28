//! 3-D boundary error on the plates, by surface kind, and the collocation matrix's condition
//! number, for the edge-wrap patches at a discretisation given on the command line
//! (docs/VALIDATION.md, 3-D table):
//! `cargo run --release --example field_probe3d -- PATCH_MM EDGE_LEVELS RIM_LAYERS`.
//! Check points at the corners and mid-sides of every patch, and a second row at the thirds of
//! every patch; those at a collocation point (the patch centre) are skipped.

#[path = "../tests/support/cases.rs"]
mod cases;

use std::time::Instant;

use gelcad::field::*;
use nalgebra::DMatrix;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let num = |i: usize| args[i].parse::<f64>().expect("numeric argument");
    let d = Discretisation {
        patch_size: num(0),
        edge_levels: num(1) as u32,
        rim_layers: num(2) as u32,
        ..Discretisation::default()
    };
    let layout = cases::matrix_4x4(15.0);
    let t = Instant::now();
    let sys = Csm3d::plates(layout, &d, ImagePlanes::none()).unwrap();
    let setup = t.elapsed().as_secs_f64() * 1e3;
    let pattern: Vec<Potential> = (0..16)
        .map(|i| {
            Potential::Fixed(if (i / 4 + i % 4) % 2 == 0 {
                10.0
            } else {
                -10.0
            })
        })
        .collect();
    let f = sys.with_pattern(&pattern).unwrap();
    eprintln!(
        "{} unknowns, {} sources evaluated for the checkerboard",
        sys.unknowns(),
        f.sources_evaluated()
    );
    let v = f.electrode_potentials().to_vec();
    let disc = sys.discretised();
    let fit = &disc.collocation;
    let check = |fractions: &[f64]| -> [f64; 4] {
        let (mut face_int, mut face_edge, mut corner, mut rim) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for (j, s) in disc.sources.iter().enumerate() {
            let e = disc.owner[j];
            let plate = sys.layout().electrodes[e].as_plate().expect("a plate");
            for &su in fractions {
                for &sv in fractions {
                    let p = s.center + s.e1 * (su * s.a) + s.e2 * (sv * s.b);
                    let near = fit
                        .iter()
                        .map(|q| (q - p).norm())
                        .fold(f64::INFINITY, f64::min);
                    if near < 1e-9 {
                        continue; // a collocation point
                    }
                    let signed = (f.try_potential(&p).unwrap() - v[e]) * v[e].signum() / 10.0;
                    let err = signed.abs();
                    if std::env::var("PROBE_VERBOSE").is_ok()
                        && err
                            > std::env::var("PROBE_VERBOSE")
                                .ok()
                                .and_then(|v| v.parse::<f64>().ok())
                                .unwrap_or(0.03)
                    {
                        let dd = p - plate.center;
                        eprintln!(
                            "{e} local ({:.3}, {:.3}, {:.3}) err {:+.2} %",
                            dd.x,
                            dd.y,
                            dd.z,
                            100.0 * signed
                        );
                    }
                    let dd = p - plate.center;
                    let ex = (dd.x.abs() - 5.0).abs() < 1e-9;
                    let ey = (dd.y.abs() - 5.0).abs() < 1e-9;
                    if ex && ey {
                        corner = corner.max(err);
                    } else if s.e2.z.abs() > 0.5 {
                        rim = rim.max(err);
                    } else if ex || ey {
                        face_edge = face_edge.max(err);
                    } else {
                        face_int = face_int.max(err);
                    }
                }
            }
        }
        [face_int, face_edge, rim, corner]
    };
    let [face_int, face_edge, rim, corner] = check(&[-1.0, 0.0, 1.0]);
    let third = 1.0 / 3.0;
    let dense = check(&[-1.0, -2.0 * third, -third, 0.0, third, 2.0 * third, 1.0]);
    // 2-norm condition number of the free-space collocation matrix P (without the border).
    let n = disc.sources.len();
    let k = sys.kernel();
    let p = DMatrix::from_fn(n, n, |i, j| k.potential(&disc.sources[j], &fit[i]));
    let sv = p.singular_values();
    let cond = sv.max() / sv.min();
    println!(
        "| edge-wrap patches | {} | {} | {} | – | {} | {:.0} | {:.1} | {:.1} | {:.1} | {:.1} | {:.2e} |",
        d.patch_size,
        d.edge_levels,
        d.rim_layers,
        n,
        setup,
        100.0 * face_int,
        100.0 * face_edge,
        100.0 * rim,
        100.0 * corner,
        cond
    );
    println!(
        "  check points at thirds of every patch: {:.1} / {:.1} / {:.1} / {:.1} %",
        100.0 * dense[0],
        100.0 * dense[1],
        100.0 * dense[2],
        100.0 * dense[3]
    );
}
