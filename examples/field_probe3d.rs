//! 3-D boundary error on the plates, by surface kind, and the collocation matrix's condition
//! number, for a discretisation given on the command line (docs/VALIDATION.md, 3-D table):
//! `cargo run --release --example field_probe3d -- PATCH_MM EDGE_LEVELS RIM_LAYERS [points SETBACK | profile | wrap [lsq]]`.
//! `lsq` turns on least-squares collocation; a second row then checks a denser set of points
//! (thirds of every patch), and the smallest distance of any check point from a fit point is
//! printed (it must not be 0: a check at a fit point would be satisfied by construction).
//! `order=P` sets `patch_order` (P-refinement: (P + 1)² unknowns per face patch), `cut=C` and
//! `rimreach=R` the corner cut-off and rim reach. Check points at a collocation or fit point
//! (the patch centre at order 0) are skipped.

#[path = "../tests/support/cases.rs"]
mod cases;

use std::time::Instant;

use gelcad::field::*;
use nalgebra::DMatrix;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let num = |i: usize| args[i].parse::<f64>().expect("numeric argument");
    let points = args.get(3).map(|s| s == "points").unwrap_or(false);
    // With no basis argument: uniform patches (the original probe's meaning).
    let wrap = args.get(3).map(|s| s == "wrap").unwrap_or(false);
    let profile = wrap || args.get(3).map(|s| s == "profile").unwrap_or(false);
    let mut d = Discretisation {
        patch_size: num(0),
        edge_levels: num(1) as u32,
        rim_layers: num(2) as u32,
        point_charges: points,
        edge_profile: profile,
        edge_wrap: wrap,
        least_squares: args.iter().skip(4).any(|s| s == "lsq"),
        ..Discretisation::default()
    };
    // Optional `cut=C` (corner_cutoff, plate thicknesses) and `rimreach=R` (rim_corner_reach,
    // plate sides) after the basis.
    for a in args.iter().skip(4) {
        if let Some(v) = a.strip_prefix("cut=") {
            d.corner_cutoff = v.parse().expect("cut=C");
        } else if let Some(v) = a.strip_prefix("rimreach=") {
            d.rim_corner_reach = v.parse().expect("rimreach=R");
        } else if let Some(v) = a.strip_prefix("order=") {
            d.patch_order = v.parse().expect("order=P");
        }
    }
    if points {
        d.setback_ratio = num(4);
    }
    let layout = cases::matrix_4x4(15.0);
    let t = Instant::now();
    let sys = Csm3d::plates(layout.clone(), &d, ImagePlanes::none()).unwrap();
    let setup = t.elapsed().as_secs_f64() * 1e3;
    // Test points: corners and mid-edges of every patch of the patch model (faces and rims).
    let cells = Csm3d::plates(
        layout,
        &Discretisation {
            point_charges: false,
            patch_order: 0,
            ..d
        },
        ImagePlanes::none(),
    )
    .unwrap();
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
    let disc = cells.discretised();
    let (fit, _) = sys.discretised().rows();
    let mut nearest_fit = f64::INFINITY;
    let mut check = |fractions: &[f64]| -> [f64; 4] {
        let (mut face_int, mut face_edge, mut corner, mut rim) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for (j, s) in disc.sources.iter().enumerate() {
            let e = disc.owner[j];
            let plate = cells.layout().electrodes[e].as_plate().expect("a plate");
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
                    nearest_fit = nearest_fit.min(near);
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
    let sd = sys.discretised();
    let n = sd.sources.len();
    let k = sys.kernel();
    // With least squares: the m × n matrix of every fit row (its singular values).
    let p = DMatrix::from_fn(fit.len(), n, |i, j| k.potential(&sd.sources[j], &fit[i]));
    let sv = p.singular_values();
    let cond = sv.max() / sv.min();
    println!(
        "| {} | {} | {} | {} | {} | {} | {:.0} | {:.1} | {:.1} | {:.1} | {:.1} | {:.2e} |",
        if points {
            "set-back points"
        } else if wrap {
            "edge-wrap patches"
        } else if profile {
            "edge-profile patches"
        } else {
            "uniform patches"
        },
        d.patch_size,
        d.edge_levels,
        d.rim_layers,
        if points {
            format!("{}", d.setback_ratio)
        } else {
            "–".into()
        },
        n,
        setup,
        100.0 * face_int,
        100.0 * face_edge,
        100.0 * rim,
        100.0 * corner,
        cond
    );
    if !sd.fit.is_empty() {
        println!(
            "  least squares: {} fit rows; check points at thirds of every patch: {:.1} / {:.1} / {:.1} / {:.1} %; nearest fit point {:.0} µm",
            fit.len(),
            100.0 * dense[0],
            100.0 * dense[1],
            100.0 * dense[2],
            100.0 * dense[3],
            1e3 * nearest_fit
        );
    } else {
        println!(
            "  square: check points at thirds of every patch: {:.1} / {:.1} / {:.1} / {:.1} %",
            100.0 * dense[0],
            100.0 * dense[1],
            100.0 * dense[2],
            100.0 * dense[3]
        );
    }
}
