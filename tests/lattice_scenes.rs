//! Free-gel behaviour of the lattice model on the tank floor (issue [lattice] item 5).
//!
//! The book's free-gel scenes run under electrode arrays, whose field waits for `src/field`;
//! until then these check the same mechanics — contact, friction, gravity less buoyancy and
//! adsorption on the faces that see the current — in a uniform vertical current, which the
//! sign rules of SPEC 4.3 decide as well: current flowing up (surfactant pulled up, as under
//! a central cathode) loads the lower face and the strip arches convex; current flowing down
//! loads the upper face and its ends rise (concave).

use gelcad::body::lattice::simulate;
use gelcad::design::{LoadedDesign, load_bytes};
use gelcad::sim::{Silent, SimResult};

/// A free 16 × 4 × 1 mm strip on the floor (the book's free gel) in a uniform current along z,
/// `current` mA/mm² (positive: the upper plate is the anode, the current flows down).
pub fn free_strip(current: f64, duration: f64) -> LoadedDesign {
    let text = format!(
        r#"name = "free-strip-uniform"
[gel]
outline = {{ kind = "rectangle", length = 16.0, width = 4.0 }}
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
    load_bytes("free-strip.toml", text.as_bytes(), &[]).expect("valid design")
}

fn last(r: &SimResult, name: &str) -> f64 {
    *r.series[name].last().unwrap()
}

#[test]
fn upward_current_arches_a_free_strip_convex() {
    // 0.02 mA/mm² for 70 s: α ≈ 0.027 on the lower face, κ = 2α/h ≈ 0.05 /mm unloaded, an arch
    // of L²κ/8 ≈ 1.7 mm if nothing held it; gravity less buoyancy (1.1 vs 1.0 mg/mm³) is weak
    // against E = 35 kPa, so the centre must rise by more than 1 mm while the ends stay on the
    // floor (their mid-plane at z < 0.6 mm, 0.5 mm at rest).
    let r = simulate(&free_strip(-0.02, 70.0), "test".into(), &Silent).unwrap();
    let (centre, tip) = (last(&r, "center_height"), last(&r, "tip_z"));
    assert!(centre > 1.0, "centre height {centre:.3} mm");
    assert!(tip < 0.6, "end mid-plane at {tip:.3} mm");
    assert!(last(&r, "floor_contacts") >= 2.0);
    // Symmetric: the two ends stay at the same distance, the strip shortens end to end.
    assert!(last(&r, "end_to_end") < 16.0);
}

#[test]
fn downward_current_lifts_the_ends_concave() {
    let r = simulate(&free_strip(0.02, 70.0), "test".into(), &Silent).unwrap();
    let (centre, tip) = (last(&r, "center_height"), last(&r, "tip_z"));
    assert!(
        centre < 0.05,
        "centre height {centre:.3} mm should stay on the floor"
    );
    assert!(tip > 1.0, "end mid-plane at {tip:.3} mm should rise");
}

#[test]
fn same_design_same_result() {
    let a = simulate(&free_strip(-0.02, 5.0), "test".into(), &Silent).unwrap();
    let b = simulate(&free_strip(-0.02, 5.0), "test".into(), &Silent).unwrap();
    assert_eq!(a.series, b.series);
    assert_eq!(a.snapshots, b.snapshots);
}

#[test]
fn a_step_that_blows_up_is_a_numerical_error() {
    // A gel 1e6 times softer than PAMPS on the floor under gravity collapses; the run must stop
    // with SimError::Numerical naming the setting to change, not write NaN.
    let mut loaded = free_strip(0.0, 5.0);
    loaded.material.youngs_modulus = 1e-3;
    loaded.material.density = 100.0;
    match simulate(&loaded, "test".into(), &Silent) {
        Err(gelcad::sim::SimError::Numerical { message, .. }) => {
            assert!(
                message.contains("simulate.dt") || message.contains("simulate.resolution"),
                "{message}"
            );
        }
        other => panic!(
            "expected a numerical error, got {:?}",
            other.map(|r| r.final_values)
        ),
    }
}

#[test]
fn unsupported_fields_are_a_clear_error() {
    let text = r#"name = "array"
[gel]
outline = { kind = "rectangle", length = 16.0, width = 4.0 }
thickness = { kind = "uniform", value = 1.0 }
placement = { on = "floor" }
[electrodes]
kind = "array"
count = 16
strip = [4.0, 20.0]
gap = 2.0
height = 10.0
[[program.step]]
voltages = { 8 = -10.0 }
duration = 1.0
"#;
    let loaded = load_bytes("array.toml", text.as_bytes(), &[]).unwrap();
    let err = simulate(&loaded, "test".into(), &Silent).unwrap_err();
    assert!(err.to_string().contains("field solver"), "{err}");
}

#[test]
fn mesh_files_are_written() {
    let dir = tempfile::tempdir().unwrap();
    let files = gelcad::body::lattice::write_mesh(&free_strip(0.0, 1.0), dir.path()).unwrap();
    assert_eq!(files.len(), 2);
    let surface = std::fs::read_to_string(&files[1]).unwrap();
    // 17 × 5 columns × 2 layers; 64 top + 64 bottom + 40 side quads.
    assert!(surface.contains("POINTS 170 double"), "{}", &surface[..200]);
    assert!(surface.contains("POLYGONS 168 840"));
}
