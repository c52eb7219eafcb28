//! The converged reference of `gelcad::field::reference` (docs/VALIDATION.md, "3-D converged
//! reference"): `cargo run --release --example field_reference -- WHAT [N…] [p=P]`.
//! - `cube N…`: capacitance of the unit cube against 0.66067813 (Read 1997; Hwang & Douglas).
//! - `sheet N…`: capacitance of the thin unit square plate against 0.3667892 (Read 2004).
//! - `plate N…`: the isolated 10 × 10 × 0.2 mm plate: capacitance and boundary error by class.
//! - `matrix N… [thirds]`: the 4 × 4 checkerboard (±10 V): boundary error by class (with
//!   `thirds` also at the thirds of every panel, ~6× the time), the field at the gel
//!   points of `field_convergence` (floor z = 0, 5 mm below the plates z = 10 mm), and the
//!   default discretisation's error against it.
//!
//! - `shapes N [isolated]`: the default basis (edge wrap at 5 / 3.34 / 2.5 mm cells) with every
//!   profiled patch's sub-strip charges taken from the reference instead (the checkerboard's
//!   own reference at N, an oracle; or with `isolated` the isolated plate's at 1 V, which a
//!   set-up could afford): boundary error by class and the field at the gel.
//!
//! N is the number of graded cells per half side (rim cells per half thickness: `rim=M`,
//! default N/4 rounded up); `p=P` the grading power (default 4).

#[path = "../tests/support/cases.rs"]
mod cases;

use std::time::Instant;

use gelcad::field::csm::Discretised;
use gelcad::field::csm3d::{Patch, SUB};
use gelcad::field::reference::*;
use gelcad::field::*;
use nalgebra::{Point3, Vector3};

const CUBE: f64 = 0.660_678_13;
const SQUARE: f64 = 0.366_789_2;

fn pct(x: f64) -> String {
    format!("{:.2}", 100.0 * x)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let what = args.first().map(String::as_str).unwrap_or("cube");
    let mut power = 4.0;
    let mut rim: Option<usize> = None;
    let mut ns: Vec<usize> = Vec::new();
    for a in args.iter().skip(1) {
        if let Some(v) = a.strip_prefix("p=") {
            power = v.parse().expect("p=P");
        } else if a == "isolated" || a == "thirds" {
        } else if let Some(v) = a.strip_prefix("rim=") {
            rim = Some(v.parse().expect("rim=M"));
        } else {
            ns.push(a.parse().expect("cells per half side"));
        }
    }
    let thirds = [-1.0, -2.0 / 3.0, -1.0 / 3.0, 0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0];
    let corners_mids = [-1.0, 0.0, 1.0];
    match what {
        "cube" | "sheet" => {
            let (b, lit) = if what == "cube" {
                (
                    BoxElectrode {
                        center: Point3::origin(),
                        half: [0.5; 3],
                    },
                    CUBE,
                )
            } else {
                (
                    BoxElectrode {
                        center: Point3::origin(),
                        half: [0.5, 0.5, 0.0],
                    },
                    SQUARE,
                )
            };
            println!(
                "| cells per half side | power | panels (all) | unknowns | C / 4πε·side | error vs {lit} | max |φ − V| corners + mid-sides | thirds | s |"
            );
            println!("|---|---|---|---|---|---|---|---|---|");
            for &n in &ns {
                let g = Grading {
                    cells: [n, n, if what == "cube" { n } else { 0 }],
                    power,
                };
                let t = Instant::now();
                let r = isolated(&b, &g).expect("solve");
                let c = r.total_charge();
                let e1 = boundary_error(&r, &[b], &[1.0], &corners_mids, 1.0, |_| true);
                let e3 = boundary_error(&r, &[b], &[1.0], &thirds, 1.0, |_| true);
                let worst = |e: [f64; 4]| e.iter().copied().fold(0.0, f64::max);
                println!(
                    "| {n} | {power} | {} | {} | {c:.7} | {:+.4} % | {} % | {} % | {:.1} |",
                    box_panels(&b, &g, 0).len(),
                    r.panels.len(),
                    100.0 * (c / lit - 1.0),
                    pct(worst(e1)),
                    pct(worst(e3)),
                    t.elapsed().as_secs_f64()
                );
            }
        }
        "plate" => {
            let b = BoxElectrode {
                center: Point3::origin(),
                half: [5.0, 5.0, 0.1],
            };
            println!(
                "| cells per half side | rim cells per half thickness | power | unknowns | C / 4πε·mm | corners + mid-sides: interior / edge lines / rim / corners % | thirds % | s |"
            );
            println!("|---|---|---|---|---|---|---|---|");
            for &n in &ns {
                let m = rim.unwrap_or(n.div_ceil(4));
                let g = Grading {
                    cells: [n, n, m],
                    power,
                };
                let t = Instant::now();
                let r = isolated(&b, &g).expect("solve");
                eprintln!("N = {n}: solve {:.1} ms", t.elapsed().as_secs_f64() * 1e3);
                let e1 = boundary_error(&r, &[b], &[1.0], &corners_mids, 1.0, |_| true);
                let e3 = boundary_error(&r, &[b], &[1.0], &thirds, 1.0, |_| true);
                let f = |e: [f64; 4]| e.map(pct).join(" / ");
                println!(
                    "| {n} | {m} | {power} | {} | {:.5} | {} | {} | {:.1} |",
                    r.panels.len(),
                    r.total_charge(),
                    f(e1),
                    f(e3),
                    t.elapsed().as_secs_f64()
                );
            }
        }
        "matrix" => matrix(&ns, rim, power, args.iter().any(|a| a == "thirds")),
        "shapes" => shapes(&ns, rim, power, args.iter().any(|a| a == "isolated")),
        _ => eprintln!("unknown case {what}: cube, sheet, plate, matrix or shapes"),
    }
}

/// The current density at the floor points and at the points 5 mm below the plates.
type Currents = (Vec<Vector3<f64>>, Vec<Vector3<f64>>);

/// The 4 × 4 matrix of `field_convergence` (10 mm squares, 15 mm pitch, 0.2 mm thick at
/// z = 15 mm) and its checkerboard.
fn matrix(ns: &[usize], rim: Option<usize>, power: f64, with_thirds: bool) {
    let (layout, volts, mirrors) = checkerboard();
    let boxes = BoxElectrode::of_layout(&layout).unwrap();
    let (floor, below) = cases::gel_points();
    let sigma = layout.conductivity * MILLIAMPS_PER_AMP;
    let pattern = cases::checkerboard();
    // The solver's discretisations to compare: the default, and the finer meshes of the
    // VALIDATION.md tables.
    let solvers: Vec<(&str, Discretisation)> = vec![
        ("default (edge wrap, 5 mm)", Discretisation::default()),
        (
            "edge wrap, 3.34 mm",
            Discretisation {
                patch_size: 3.34,
                ..Default::default()
            },
        ),
        (
            "edge wrap, 2.5 mm",
            Discretisation {
                patch_size: 2.5,
                ..Default::default()
            },
        ),
        (
            "field_convergence reference (edge wrap, 2.5 mm, 2 levels, 2 rim layers)",
            Discretisation {
                patch_size: 2.5,
                edge_levels: 2,
                rim_layers: 2,
                far_ratio: 8.0,
                ..Default::default()
            },
        ),
    ];
    let solved: Vec<(String, Currents)> = solvers
        .iter()
        .map(|(name, d)| {
            let sys = Csm3d::plates(layout.clone(), d, ImagePlanes::none()).expect("solver");
            let f = sys.with_pattern(&pattern).expect("pattern");
            let a = floor
                .iter()
                .map(|p| f.try_current_density(p).unwrap())
                .collect();
            let b = below
                .iter()
                .map(|p| f.try_current_density(p).unwrap())
                .collect();
            (format!("{name}, {} unknowns", sys.unknowns()), (a, b))
        })
        .collect();
    let mut prev: Option<Currents> = None;
    for &n in ns {
        let m = rim.unwrap_or(n.div_ceil(4));
        let g = Grading {
            cells: [n, n, m],
            power,
        };
        let all: Vec<Panel> = boxes
            .iter()
            .enumerate()
            .flat_map(|(e, b)| box_panels(b, &g, e))
            .collect();
        let t = Instant::now();
        let r = Reference::solve(&all, &mirrors, &volts).expect("reference");
        let ts = t.elapsed().as_secs_f64();
        let ra: Vec<Vector3<f64>> = floor.iter().map(|p| r.field(p) * sigma).collect();
        let rb: Vec<Vector3<f64>> = below.iter().map(|p| r.field(p) * sigma).collect();
        let t2 = Instant::now();
        // The fundamental domain holds the upper halves of the quadrant's four plates; by
        // symmetry their errors are the whole matrix's.
        let e1 = boundary_error(&r, &boxes, &volts, &[-1.0, 0.0, 1.0], 10.0, |_| true);
        println!(
            "\nreference N = {n}, rim {m}, power {power}: {} panels, {} unknowns, solve {ts:.1} s, boundary check {:.1} s",
            all.len(),
            r.panels.len(),
            t2.elapsed().as_secs_f64()
        );
        println!(
            "  boundary error, % of 10 V, corners + mid-sides (interior / edge lines / rim / corners): {}",
            e1.map(pct).join(" / ")
        );
        if with_thirds {
            let t3 = 1.0 / 3.0;
            let thirds = [-1.0, -2.0 * t3, -t3, 0.0, t3, 2.0 * t3, 1.0];
            let e3 = boundary_error(&r, &boxes, &volts, &thirds, 10.0, |_| true);
            println!("  at the thirds: {}", e3.map(pct).join(" / "));
        }
        if let Some((pa, pb)) = &prev {
            println!(
                "  change of the field at the gel from the previous N: {:.5} (z = 0) / {:.5} (z = 10 mm)",
                cases::max_relative_difference(&ra, pa),
                cases::max_relative_difference(&rb, pb)
            );
        }
        println!(
            "  |i| max on the floor {:.6e}, 5 mm below {:.6e} mA/mm²",
            ra.iter().map(|v| v.norm()).fold(0.0, f64::max),
            rb.iter().map(|v| v.norm()).fold(0.0, f64::max)
        );
        for (name, (a, b)) in &solved {
            println!(
                "  {name}: max |Δi| / max |i| {:.4} (z = 0) / {:.4} (z = 10 mm)",
                cases::max_relative_difference(a, &ra),
                cases::max_relative_difference(b, &rb)
            );
        }
        prev = Some((ra, rb));
    }
}

/// The matrix layout, its checkerboard (±10 V) and the checkerboard's mirrors: odd in x and y
/// about the matrix centre, even in z about the plates' mid-plane.
fn checkerboard() -> (Layout, Vec<f64>, [Mirror; 3]) {
    let m = |axis, at, odd| Mirror { axis, at, odd };
    (
        cases::matrix_4x4(15.0),
        cases::checkerboard_volts(),
        [m(0, 0.0, true), m(1, 0.0, true), m(2, 15.0, false)],
    )
}

/// Worst |φ − V| / 10 V by class (interior / edge lines / rim / corners) at `fractions` of
/// every patch, as `field_probe3d` checks them.
fn classes(sys: &Csm3d, pattern: &[Potential], fractions: &[f64]) -> [f64; 4] {
    let f = sys.with_pattern(pattern).unwrap();
    let v = f.electrode_potentials().to_vec();
    let d = sys.discretised();
    let mut out = [0.0f64; 4];
    for (j, s) in d.sources.iter().enumerate() {
        let e = d.owner[j];
        let plate = sys.layout().electrodes[e].as_plate().unwrap();
        for &su in fractions {
            for &sv in fractions {
                if su == 0.0 && sv == 0.0 {
                    continue;
                }
                let p = s.center + s.e1 * (su * s.a) + s.e2 * (sv * s.b);
                let err = (f.try_potential(&p).unwrap() - v[e]).abs() / 10.0;
                let dd = p - plate.center;
                let ex = (dd.x.abs() - 5.0).abs() < 1e-9;
                let ey = (dd.y.abs() - 5.0).abs() < 1e-9;
                let k = if ex && ey {
                    3
                } else if s.e2.z.abs() > 0.5 {
                    2
                } else if ex || ey {
                    1
                } else {
                    0
                };
                out[k] = out[k].max(err);
            }
        }
    }
    out
}

/// Overlap of [a0, a1] and [b0, b1].
fn overlap(a0: f64, a1: f64, b0: f64, b1: f64) -> f64 {
    (a1.min(b1) - a0.max(b0)).max(0.0)
}

/// `disc` with every profiled patch's sub-strip charges replaced by the reference charge in
/// each sub-strip cell; `local(e)` gives the reference panels of electrode e's plate, in the
/// plate's frame (centre at the origin).
fn reshaped(
    disc: &Discretised<Patch>,
    layout: &Layout,
    local: &dyn Fn(usize) -> Vec<(Panel, f64)>,
) -> Discretised<Patch> {
    let mut out = disc.clone();
    let mut cache: Vec<Option<Vec<(Panel, f64)>>> = vec![None; layout.electrodes.len()];
    for (j, s) in out.sources.iter_mut().enumerate() {
        if s.sing == [0, 0] {
            continue;
        }
        let e = disc.owner[j];
        let c0 = layout.electrodes[e].as_plate().unwrap().center;
        let panels = cache[e].get_or_insert_with(|| local(e));
        let n = s.e1.cross(&s.e2);
        let (iu, iv, k) = (s.e1.iamax(), s.e2.iamax(), n.iamax());
        let (su, sv) = s.sub_strips();
        let centre = s.center - c0;
        let mut g = [[0.0; SUB]; SUB];
        let mut total = 0.0;
        for (p, q) in panels.iter() {
            if p.normal != k || (p.center[k] - centre[k]).abs() > 1e-9 {
                continue;
            }
            let (pu, _) = p.axes();
            let half = |ax: usize| if ax == pu { p.half[0] } else { p.half[1] };
            let (hu, hv) = (half(iu), half(iv));
            for (a, u) in su.iter().enumerate() {
                let cu = centre[iu] + s.e1[iu] * u[0];
                let ou = overlap(cu - u[1], cu + u[1], p.center[iu] - hu, p.center[iu] + hu);
                if ou == 0.0 {
                    continue;
                }
                for (b, v) in sv.iter().enumerate() {
                    let cv = centre[iv] + s.e2[iv] * v[0];
                    let ov = overlap(cv - v[1], cv + v[1], p.center[iv] - hv, p.center[iv] + hv);
                    let w = q * ou * ov / (4.0 * hu * hv);
                    g[a][b] += w;
                    total += w;
                }
            }
        }
        for row in g.iter_mut() {
            for x in row.iter_mut() {
                *x /= total;
            }
        }
        s.grid = Some(g);
    }
    out
}

fn shapes(ns: &[usize], rim: Option<usize>, power: f64, isolated_plate: bool) {
    let (layout, volts, mirrors) = checkerboard();
    let n = ns.first().copied().unwrap_or(12);
    let g = Grading {
        cells: [n, n, rim.unwrap_or(n.div_ceil(4))],
        power,
    };
    let boxes = BoxElectrode::of_layout(&layout).unwrap();
    let t = Instant::now();
    let reference = Reference::solve(&mesh(&boxes, &g), &mirrors, &volts).unwrap();
    let all = reference.expanded();
    let iso = if isolated_plate {
        let b = BoxElectrode {
            center: Point3::origin(),
            half: [5.0, 5.0, 0.1],
        };
        isolated(&b, &g).unwrap().expanded()
    } else {
        Vec::new()
    };
    println!(
        "reference N = {n}, power {power}: {} unknowns, {:.1} s; shapes from {}",
        reference.panels.len(),
        t.elapsed().as_secs_f64(),
        if isolated_plate {
            "the isolated plate at 1 V"
        } else {
            "the checkerboard reference itself (oracle)"
        }
    );
    let local = |e: usize| -> Vec<(Panel, f64)> {
        if isolated_plate {
            return iso.clone();
        }
        // Images keep their fundamental panel's electrode: select by position instead.
        let (c, h) = (boxes[e].center, boxes[e].half);
        all.iter()
            .filter(|(p, _)| (0..3).all(|k| (p.center[k] - c[k]).abs() <= h[k] + 1e-9))
            .map(|(p, q)| {
                (
                    Panel {
                        center: Point3::from(p.center - c),
                        ..*p
                    },
                    *q,
                )
            })
            .collect()
    };
    let sigma = layout.conductivity * MILLIAMPS_PER_AMP;
    let (floor, below) = cases::gel_points();
    let ra: Vec<Vector3<f64>> = floor.iter().map(|p| reference.field(p) * sigma).collect();
    let rb: Vec<Vector3<f64>> = below.iter().map(|p| reference.field(p) * sigma).collect();
    let pattern = cases::checkerboard();
    let third = 1.0 / 3.0;
    let thirds = [-1.0, -2.0 * third, -third, 0.0, third, 2.0 * third, 1.0];
    println!(
        "| patch mm | unknowns | shapes | corners + mid-sides % | thirds % | gel z = 0 / z = 10 mm |"
    );
    println!("|---|---|---|---|---|---|");
    for ps in [5.0, 3.34, 2.5] {
        let d = Discretisation {
            patch_size: ps,
            ..Default::default()
        };
        let sys = Csm3d::plates(layout.clone(), &d, ImagePlanes::none()).unwrap();
        let shaped = ChargeSystem::new(
            PatchKernel {
                far_ratio: d.far_ratio,
            },
            layout.clone(),
            ImagePlanes::none(),
            reshaped(sys.discretised(), &layout, &local),
        )
        .unwrap();
        for (name, s) in [("edge wrap", &sys), ("reference", &shaped)] {
            let f = s.with_pattern(&pattern).unwrap();
            let a: Vec<Vector3<f64>> = floor
                .iter()
                .map(|p| f.try_current_density(p).unwrap())
                .collect();
            let b: Vec<Vector3<f64>> = below
                .iter()
                .map(|p| f.try_current_density(p).unwrap())
                .collect();
            println!(
                "| {ps} | {} | {name} | {} | {} | {:.4} / {:.4} |",
                s.unknowns(),
                classes(s, &pattern, &[-1.0, 0.0, 1.0]).map(pct).join(" / "),
                classes(s, &pattern, &thirds).map(pct).join(" / "),
                cases::max_relative_difference(&a, &ra),
                cases::max_relative_difference(&b, &rb)
            );
        }
    }
}
