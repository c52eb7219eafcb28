//! Solver effort of the lattice model on the benchmark bodies: Newton iterations,
//! factorisations, unknowns, factor size and wall time, one line per run. The numbers in
//! docs/PERFORMANCE.md (`## Lattice model`) come from
//! `cargo run --release --example lattice_effort [dt]`; criterion's `benches/lattice.rs`
//! measures the same runs' wall time properly.

use gelcad::body::lattice::Scene;
use gelcad::design::LoadedDesign;
use gelcad::pipeline::load_bytes;
use gelcad::sim::Silent;
use gelcad::sim::simulate;

/// A uniform-current stand-in for a benchmark scene (the array/matrix field is not needed to
/// measure the body's solver).
fn design(outline: &str, current: f64, duration: f64, dt: f64) -> LoadedDesign {
    let text = format!(
        r#"name = "effort"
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
dt = {dt}
"#
    );
    load_bytes("effort.toml", text.as_bytes(), &[]).expect("valid design")
}

fn main() {
    let dt: f64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(gelcad::body::lattice::DEFAULT_DT);
    let runs = [
        (
            "free strip 16x4x1, 70 s",
            r#"{ kind = "rectangle", length = 16.0, width = 4.0 }"#,
            70.0,
        ),
        (
            "starfish 25 mm, 60 s",
            r#"{ kind = "star", rays = 5, outer_radius = 12.5, inner_radius = 2.5, root_width = 5.0, tip_width = 1.0 }"#,
            60.0,
        ),
    ];
    for (label, outline, duration) in runs {
        let loaded = design(outline, -0.02, duration, dt);
        let scene = Scene::new(&loaded).expect("scene");
        let start = std::time::Instant::now();
        let r = simulate(&loaded, None, &Silent).expect("run");
        let wall = start.elapsed().as_secs_f64();
        println!(
            "{label}: dt {dt} s, {} particles, {} unknowns, {} factor entries, {} Newton \
             iterations, {} factorisations, centre {:.4} mm, tip_z {:.4} mm, {wall:.3} s",
            scene.body.x.len(),
            scene.body.unknowns(),
            scene.body.factor_entries(),
            r.final_values
                .get("newton_iterations")
                .cloned()
                .unwrap_or_default(),
            r.final_values
                .get("factorizations")
                .cloned()
                .unwrap_or_default(),
            r.final_values["center_height"].as_f64().unwrap(),
            r.final_values["tip_z"].as_f64().unwrap(),
        );
    }
}
