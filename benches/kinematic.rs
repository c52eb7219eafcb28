//! Speed of the kinematic multi-link model on the book's wave-formation run (docs/physics.md §6.2: 16 links
//! of 1 mm, 600 steps of 1 s, 0.15 mA/mm²). Target (issue [kinematic] item 5): at least 1e7
//! link-steps per second on one core, i.e. the whole run in under 1 ms. Results go in
//! docs/PERFORMANCE.md.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use gelcad::body::kinematic::{KinematicModel, KinematicParams, StripGeometry};
use gelcad::chem::{AdsorptionLaw, Integrator};
use gelcad::sim::{Silent, simulate};

const LINKS: usize = 16;
const STEPS: usize = 600;

fn model_only(c: &mut Criterion) {
    let params = KinematicParams {
        law: AdsorptionLaw::new(2.19e-2, 2.01e-3),
        integrator: Integrator::Exact,
        curvature_normalisation: 1.0,
    };
    let mut group = c.benchmark_group("kinematic");
    group.throughput(Throughput::Elements((LINKS * STEPS) as u64));
    // The model's stepping plus the observables a run records each step.
    group.bench_function("wave-formation 16 links x 600 steps (model)", |b| {
        b.iter(|| {
            let mut m = KinematicModel::new(StripGeometry::straight(LINKS, 1.0, 1.0), params)
                .expect("valid strip");
            let mut acc = 0.0;
            for _ in 0..STEPS {
                m.step_uniform(black_box([0.0, -0.15, 0.0]), 1.0);
                acc += m.observables()[3];
            }
            black_box((acc, m.tip()))
        })
    });
    // The full `simulate` of designs/wave-formation.toml: program runner, result series and
    // snapshots included (what `gelcad simulate` spends outside file writing).
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("designs/wave-formation.toml");
    let loaded = gelcad::pipeline::load_file(&path, &[]).expect("wave-formation loads");
    group.bench_function("wave-formation design (simulate)", |b| {
        b.iter(|| black_box(simulate(black_box(&loaded), None, &Silent).expect("runs")))
    });
    group.finish();
}

criterion_group!(benches, model_only);
criterion_main!(benches);
