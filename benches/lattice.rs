//! Lattice model speed (issue [lattice] item 6): whole runs at default settings, one core:
//! uniform-current stand-ins for the body alone, then the shipped scenes with their field.
//! Numbers and machine in docs/PERFORMANCE.md. Run: `cargo bench --bench lattice`.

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
    // The shipped scenes themselves, with the charge-simulation field (issue targets: free-a-minus
    // ≤ 1 s, starfish-turnover ≤ 5 s). The field's factorisation is part of each run.
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("designs");
    for name in ["free-a-minus", "starfish-turnover"] {
        let loaded = gelcad::pipeline::load_file(&root.join(format!("{name}.toml")), &[])
            .expect("shipped design");
        g.bench_function(name, |b| {
            b.iter(|| simulate(&loaded, None, &Silent).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
