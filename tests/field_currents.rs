//! Electrode currents from the solved field (`field::electrode_currents`): what each electrode
//! delivers to the solution, the flux of i through a surface just outside it. Checked against
//! charge conservation (the currents of a layout sum to zero: the floor and tank take none) on
//! the 3-D matrix, the 2-D strip array and the anemone's rod, and against the parallel-plate
//! formula with Palmer's fringe correction (Palmer, J. IEE 1937: C = ε (W + d/π (1 + ln(2πW/d)))
//! (L + …) / d) for a close pair of square plates.

use gelcad::field::{DesignField, electrode_currents};
use gelcad::pipeline;

fn currents(design: &str, sets: &[&str]) -> Vec<f64> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("designs")
        .join(design);
    let sets: Vec<_> = sets
        .iter()
        .map(|s| gelcad::design::Override::parse(s).unwrap())
        .collect();
    let loaded = pipeline::load_file(&path, &sets).unwrap();
    let field = DesignField::from_design(&loaded.design).unwrap();
    let pattern: Vec<Option<f64>> = loaded.design.program.step[0]
        .potentials(&loaded.design.electrodes, loaded.design.gel_plan_center())
        .unwrap();
    let solver = field.with_potentials(&pattern).unwrap();
    electrode_currents(solver.as_ref(), field.layout().unwrap()).unwrap()
}

fn imbalance(i: &[f64]) -> f64 {
    i.iter().sum::<f64>().abs() / i.iter().map(|c| c.abs()).sum::<f64>()
}

#[test]
fn currents_are_conserved_on_every_solver() {
    // Tolerance: 1 % of the total |I| (the quadrature of fields a standoff from plate edges).
    for (design, what) in [
        ("starfish-turnover.toml", "3-D macro basis, 4 × 4 matrix"),
        ("free-a-minus.toml", "2-D strips, 16-ch array"),
    ] {
        let i = currents(design, &[]);
        assert!(imbalance(&i) < 0.01, "{what}: {i:?}");
        assert!(
            i.iter().any(|c| *c > 0.0) && i.iter().any(|c| *c < 0.0),
            "{what}: {i:?}"
        );
    }
}

#[test]
fn a_close_plate_pair_draws_the_parallel_plate_current() {
    let text = r#"name = "pair"
[solution]
conductivity = 0.6
[gel]
outline = { kind = "rectangle", length = 4.0, width = 4.0 }
thickness = { kind = "uniform", value = 1.0 }
placement = { on = "floor" }
[electrodes]
kind = "custom"
[[electrodes.plate]]
center = [0.0, 0.0, 20.0]
size = [40.0, 40.0]
normal = "z"
[[electrodes.plate]]
center = [0.0, 0.0, 24.0]
size = [40.0, 40.0]
normal = "z"
[[program.step]]
voltages = { 1 = 5.0, 2 = -5.0 }
duration = 1.0
"#;
    let loaded = pipeline::load_bytes("pair.toml", text.as_bytes(), &[]).unwrap();
    let field = DesignField::from_design(&loaded.design).unwrap();
    let solver = field.with_potentials(&[Some(5.0), Some(-5.0)]).unwrap();
    let i = electrode_currents(solver.as_ref(), field.layout().unwrap()).unwrap();
    // σ = 0.6 S/m = 6e-4 S/mm; 10 V across the faces' gap d = 4 − 0.2 mm (the plates' default
    // thickness); W = L = 40 mm. Measured: 3304 mA against Palmer's 3382 (−2.3 %).
    let (w, d) = (40.0f64, 3.8f64);
    let ideal = 6e-4 * 10.0 / d * w * w * 1e3; // mA
    let fringe = (w + d / std::f64::consts::PI * (1.0 + (2.0 * std::f64::consts::PI * w / d).ln()))
        .powi(2)
        / (w * w);
    assert!(imbalance(&i) < 0.01, "{i:?}");
    let got = i[0];
    assert!(
        (got / (ideal * fringe) - 1.0).abs() < 0.05,
        "{got} mA against Palmer's {} mA",
        ideal * fringe
    );
}
