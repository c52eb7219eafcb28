//! Field solver speed (issue "[field]", item 2): factorising the 4 × 4 matrix and the current
//! density at 1,000 points for a new voltage pattern (also reported as points/s for the
//! 16-electrode matrix), on the macro basis, the design default for layouts of plates
//! (`_macro`), and on the default patches (the edge-wrap basis); and the sea anemone's layout
//! (two plates and the cylinder electrode's point charges, 1,485 unknowns).
//! `cargo bench --bench field`; numbers in docs/PERFORMANCE.md.

#[path = "../tests/support/cases.rs"]
mod cases;

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use gelcad::field::*;
use nalgebra::Point3;

fn bench(c: &mut Criterion) {
    // The macro basis, the design default for layouts of plates (VALIDATION.md, "3-D macro
    // basis"): 21 responses per plate, 336 unknowns, its isolated plate solved in the set-up.
    bench_system(c, "_macro", |l| {
        Macro3d::macro_plates(l, ImagePlanes::none()).unwrap()
    });
    // The default patches (the edge-wrap basis), 256 unknowns.
    bench_discretisation(c, "", &Discretisation::default());
}

/// [`bench_system`] on the patches of `disc`.
fn bench_discretisation(c: &mut Criterion, suffix: &str, disc: &Discretisation) {
    bench_system(c, suffix, |l| {
        Csm3d::plates(l, disc, ImagePlanes::none()).unwrap()
    });
}

/// Set-up of the matrix, then a new pattern and the current density at 1,000 points.
fn bench_system<K: Kernel>(
    c: &mut Criterion,
    suffix: &str,
    setup: impl Fn(Layout) -> ChargeSystem<K>,
) {
    let layout = cases::matrix_4x4(15.0);
    c.bench_function(&format!("field/setup_4x4_matrix{suffix}"), |b| {
        b.iter(|| setup(black_box(layout.clone())))
    });

    let sys = setup(layout.clone());
    // A 40 × 25 grid on the gel plane 1 mm above the floor, 14 mm below the electrodes.
    let points: Vec<Point3<f64>> = (0..40)
        .flat_map(|i| {
            (0..25).map(move |j| Point3::new(-30.0 + 1.5 * i as f64, -18.0 + 1.5 * j as f64, 1.0))
        })
        .collect();
    let mut k = 0u32;
    // Throughput in points/s: the figure the lattice model pays per surface face evaluation.
    let mut group = c.benchmark_group("field");
    group.throughput(Throughput::Elements(points.len() as u64));
    group.bench_function(format!("pattern_1000_points{suffix}"), |b| {
        b.iter(|| {
            // A different pattern every iteration: the north operator shifted by k.
            k = k.wrapping_add(1);
            let pattern: Vec<Potential> = (0..16)
                .map(|e| {
                    Potential::Fixed(if (e / 4 + k as usize) % 2 == 0 {
                        10.0
                    } else {
                        -10.0
                    })
                })
                .collect();
            let f = sys.with_pattern(&pattern).unwrap();
            black_box(f.try_sample_many(&points).unwrap())
        })
    });
    group.finish();
}

/// designs/sea-anemone.toml's electrodes: plates 40 × 25 mm at x = ∓32 mm, the rod (r 2.5 mm,
/// 10 mm high) on the floor; set-up, and the current density at 1,000 points on the gel's
/// plane (z = 1 mm, 3–26 mm from the rod) for a new pattern.
fn bench_anemone(c: &mut Criterion) {
    let plate = |l: &str, x: f64| {
        Electrode::plate(
            l,
            Plate::axis_aligned(Point3::new(x, 0.0, 12.5), [40.0, 25.0], 0),
        )
    };
    let rod = layout::Cylinder {
        base: Point3::origin(),
        radius: 2.5,
        height: 10.0,
    };
    let layout = Layout::new(vec![
        plate("1", -32.0),
        plate("2", 32.0),
        Electrode::cylinder("3", rod),
    ]);
    let disc = Discretisation::default();
    c.bench_function("field/setup_anemone", |b| {
        b.iter(|| Csm3d::plates(black_box(layout.clone()), &disc, ImagePlanes::none()).unwrap())
    });
    let sys = Csm3d::plates(layout, &disc, ImagePlanes::none()).unwrap();
    let points: Vec<Point3<f64>> = (0..1000)
        .map(|i| {
            let (r, th) = (
                3.0 + 23.0 * (i % 40) as f64 / 39.0,
                0.2513 * (i / 40) as f64,
            );
            Point3::new(r * th.cos(), r * th.sin(), 1.0)
        })
        .collect();
    let mut group = c.benchmark_group("field");
    group.throughput(Throughput::Elements(points.len() as u64));
    let mut k = 0u32;
    group.bench_function("pattern_1000_points_anemone", |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            let v = 4.0 + f64::from(k % 2);
            let f = sys
                .with_pattern(&[0.0, 0.0, v].map(Potential::Fixed))
                .unwrap();
            black_box(f.try_sample_many(&points).unwrap())
        })
    });
    group.finish();
}

criterion_group!(benches, bench, bench_anemone);
criterion_main!(benches);
