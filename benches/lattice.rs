//! Lattice model speed (issue [lattice] item 6): whole runs at default settings, one core:
//! uniform-current stand-ins for the body alone, then the shipped scenes with their field; and
//! the linear solver's unit of work (assemble and factor the Hessian of a step) with each of the
//! two solvers on shipped bodies at two resolutions (issue [speed] item 1), with the entries
//! each factor stores printed once. Numbers and machine in docs/PERFORMANCE.md.
//! Run: `cargo bench --bench lattice` (`-- solver` for the solver group alone).

use criterion::{Criterion, criterion_group, criterion_main};
use gelcad::design::LoadedDesign;
use gelcad::pipeline::load_bytes;
use gelcad::sim::Silent;
use gelcad::sim::simulate;

fn design(outline: &str, current: f64, duration: f64) -> LoadedDesign {
    let text = format!(
        r#"name = "bench"
[gel]
outline = {outline}
thickness = {{ kind = "uniform", value = 1.0 }}
placement = {{ on = "floor" }}
[electrodes]
kind = "uniform"
axis = "z"
[[program.step]]
current_density = {current}
duration = {duration}
[simulate]
model = "lattice"
"#
    );
    load_bytes("bench.toml", text.as_bytes(), &[]).expect("valid design")
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("lattice");
    g.sample_size(10);
    // Stand-in for free-a-minus (70 s, 16 x 4 x 1 mm on the floor) in a uniform upward
    // current until the array field lands.
    let strip = design(
        r#"{ kind = "rectangle", length = 16.0, width = 4.0 }"#,
        -0.02,
        70.0,
    );
    g.bench_function("free-strip-70s", |b| {
        b.iter(|| simulate(&strip, None, &Silent).unwrap())
    });
    // Stand-in for starfish-turnover (60 s): the 25 mm starfish (10 mm rays, 5 mm at the root).
    let star = design(
        r#"{ kind = "star", rays = 5, outer_radius = 12.5, inner_radius = 2.5, root_width = 5.0, tip_width = 1.0 }"#,
        -0.02,
        60.0,
    );
    g.bench_function("starfish-25mm-60s", |b| {
        b.iter(|| simulate(&star, None, &Silent).unwrap())
    });
    // The shipped scenes themselves, with their charge-simulation field, the field's
    // factorisation part of each run. Targets (issue [speed], one core): free-a-minus ≤ 0.15 s,
    // starfish-turnover ≤ 1 s, beam-turnover ≤ 1 s, width-10 ≤ 4 s; docs/PERFORMANCE.md states
    // where each stands and what stands in the way.
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("designs");
    for name in [
        "free-a-minus",
        "starfish-turnover",
        "beam-turnover",
        "width-10",
    ] {
        let loaded = gelcad::pipeline::load_file(&root.join(format!("{name}.toml")), &[])
            .expect("shipped design");
        g.bench_function(name, |b| {
            b.iter(|| simulate(&loaded, None, &Silent).unwrap())
        });
    }
    g.finish();
}

fn solver(c: &mut Criterion) {
    use gelcad::body::lattice::Scene;
    use gelcad::design::LinearSolverChoice;
    use gelcad::design::Override;
    let mut g = c.benchmark_group("solver");
    g.sample_size(10);
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("designs");
    for (name, resolution) in [
        ("free-a-minus", 1.0),
        ("free-a-minus", 0.5),
        ("starfish-turnover", 1.0),
        ("starfish-turnover", 0.5),
        ("square-plate", 1.0),
        ("square-plate", 0.5),
        ("width-10", 1.0),
    ] {
        let set = Override::parse(&format!("simulate.resolution={resolution}")).unwrap();
        let loaded = gelcad::pipeline::load_file(&root.join(format!("{name}.toml")), &[set])
            .expect("shipped design");
        let mut scene = Scene::new(&loaded).expect("scene");
        eprintln!(
            "{name} {resolution} mm auto: {:?}",
            scene.body.linear_solver()
        );
        for solver in [LinearSolverChoice::Envelope, LinearSolverChoice::Sparse] {
            scene.body.set_linear_solver(solver);
            scene
                .body
                .factor_hessian(0.1)
                .expect("positive definite at rest");
            eprintln!(
                "{name} {resolution} mm {solver:?}: {} unknowns, factor {} entries",
                scene.body.unknowns(),
                scene.body.factor_entries()
            );
            let label = format!("{name} {resolution} mm {solver:?}");
            g.bench_function(label, |b| {
                b.iter(|| scene.body.factor_hessian(0.1).unwrap())
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench, solver);
criterion_main!(benches);
