//! Mold generation speed: the 40 mm starfish at 0.1 mm surface resolution (spacer frame, its
//! automatic kind, and a two-part mold forced), and the 13 mm wave plates (b)–(d) of docs/physics.md §5.1,
//! whose STL sizes are printed once (they must stay under 5 MB each).
//!
//!     cargo bench --bench mold

use criterion::{Criterion, criterion_group, criterion_main};
use gelcad::design::{LoadedDesign, MoldKind};
use gelcad::mold::{self, MoldBuildOptions};

const STARFISH: &str = r#"
name = "starfish-40"
[gel]
outline = { kind = "star", rays = 5, outer_radius = 20.0, inner_radius = 5.0, root_width = 10.0 }
thickness = { kind = "uniform", value = 1.0 }
placement = { on = "floor", center = [0.0, 0.0] }
[mold]
surface_resolution = 0.1
[electrodes]
kind = "uniform"
axis = "y"
gap = 30.0
[[program.step]]
current_density = 0.1
duration = 1.0
"#;

fn starfish(thickness: &str) -> LoadedDesign {
    let text = STARFISH.replace(r#"{ kind = "uniform", value = 1.0 }"#, thickness);
    gelcad::pipeline::load_bytes("<starfish>", text.as_bytes(), &[]).expect("starfish design")
}

fn full(l: &LoadedDesign, kind: Option<MoldKind>) -> usize {
    let set = mold::build(
        l,
        &MoldBuildOptions {
            kind,
            ..Default::default()
        },
    )
    .expect("mold");
    let (files, _) = mold::artifacts(&set, false);
    files
        .names()
        .map(|n| files.get(n).map_or(0, <[u8]>::len))
        .sum()
}

fn bench(c: &mut Criterion) {
    let flat = starfish(r#"{ kind = "uniform", value = 1.0 }"#);
    // A radial taper forces a lattice over the whole star (the costly case).
    let tapered = starfish(r#"{ kind = "taper", axis = "radial", from = 1.5, to = 0.5 }"#);
    c.bench_function("starfish 0.1 mm spacer (auto)", |b| {
        b.iter(|| full(&flat, None))
    });
    c.bench_function("starfish 0.1 mm two-part", |b| {
        b.iter(|| full(&flat, Some(MoldKind::TwoPart)))
    });
    c.bench_function("starfish 0.1 mm two-part, radial taper", |b| {
        b.iter(|| full(&tapered, None))
    });
    for name in ["wave-plate-b", "wave-plate-c", "wave-plate-d"] {
        let l =
            gelcad::pipeline::load_file(std::path::Path::new(&format!("designs/{name}.toml")), &[])
                .expect("design");
        let set = mold::build(&l, &MoldBuildOptions::default()).expect("mold");
        let (files, _) = mold::artifacts(&set, false);
        for f in files.names() {
            eprintln!("{name}/{f}: {} bytes", files.get(f).map_or(0, <[u8]>::len));
        }
        c.bench_function(&format!("{name} mold (build + STL bytes)"), |b| {
            b.iter(|| full(&l, None))
        });
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = bench
}
criterion_main!(benches);
