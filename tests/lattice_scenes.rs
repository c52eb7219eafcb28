//! Free-gel behaviour of the lattice model on the tank floor (issue [lattice] item 5).
//!
//! The book's free-gel scenes (`designs/free-*.toml`) run under the 16-ch array with the
//! charge-simulation field; the uniform-current strips below check the same mechanics — contact, friction, gravity less buoyancy and
//! adsorption on the faces that see the current — in a uniform vertical current, which the
//! sign rules of docs/physics.md §4.3 decide as well: current flowing up (surfactant pulled up, as under
//! a central cathode) loads the lower face and the strip arches convex; current flowing down
//! loads the upper face and its ends rise (concave).

mod support;

use gelcad::design::LoadedDesign;
use gelcad::pipeline::load_bytes;
use gelcad::sim::simulate;
use gelcad::sim::{Silent, SimResult};
use support::lattice;

/// A free 16 × 4 × 1 mm strip on the floor (the book's free gel) in a uniform current along z,
/// `current` mA/mm² (positive: the upper plate is the anode, the current flows down).
pub fn free_strip(current: f64, duration: f64) -> LoadedDesign {
    free_strip_with(current, duration, &[])
}

/// [`free_strip`] with `--set` overrides.
fn free_strip_with(current: f64, duration: f64, sets: &[&str]) -> LoadedDesign {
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
    let sets: Vec<gelcad::design::Override> = sets
        .iter()
        .map(|s| gelcad::design::Override::parse(s).unwrap())
        .collect();
    load_bytes("free-strip.toml", text.as_bytes(), &sets).expect("valid design")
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
    let r = simulate(&lattice(&free_strip(-0.02, 70.0)), None, &Silent).unwrap();
    let (centre, tip) = (last(&r, "center_height"), last(&r, "tip_z"));
    assert!(centre > 1.0, "centre height {centre:.3} mm");
    assert!(tip < 0.6, "end mid-plane at {tip:.3} mm");
    assert!(last(&r, "floor_contacts") >= 2.0);
    // Symmetric: the two ends stay at the same distance, the strip shortens end to end.
    assert!(last(&r, "end_to_end") < 16.0);
}

#[test]
fn downward_current_lifts_the_ends_concave() {
    let r = simulate(&lattice(&free_strip(0.02, 70.0)), None, &Silent).unwrap();
    let (centre, tip) = (last(&r, "center_height"), last(&r, "tip_z"));
    assert!(
        centre < 0.05,
        "centre height {centre:.3} mm should stay on the floor"
    );
    assert!(tip > 1.0, "end mid-plane at {tip:.3} mm should rise");
}

#[test]
fn same_design_same_result() {
    let a = simulate(&lattice(&free_strip(-0.02, 5.0)), None, &Silent).unwrap();
    let b = simulate(&lattice(&free_strip(-0.02, 5.0)), None, &Silent).unwrap();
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
    match simulate(&lattice(&loaded), None, &Silent) {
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

/// The book's scenes as shipped in designs/ (docs/physics.md §8).
fn shipped(name: &str) -> LoadedDesign {
    shipped_with(name, &[])
}

/// The final shape's world points.
fn final_points(r: &SimResult) -> &[[f64; 3]] {
    &r.snapshots.last().expect("a final snapshot").points
}

/// Lowest z among points with x in [lo, hi], mm (the bottom face there).
fn lowest_between(points: &[[f64; 3]], lo: f64, hi: f64) -> f64 {
    points
        .iter()
        .filter(|p| (lo..=hi).contains(&p[0].abs()))
        .map(|p| p[2])
        .fold(f64::INFINITY, f64::min)
}

/// Mean height of the particles within 0.5 mm of the −x end and of the +x end, mm.
fn end_heights(points: &[[f64; 3]]) -> (f64, f64) {
    let xs = points.iter().map(|p| p[0]);
    let (lo, hi) = (
        xs.clone().fold(f64::INFINITY, f64::min),
        xs.fold(f64::NEG_INFINITY, f64::max),
    );
    let mean = |pred: &dyn Fn(f64) -> bool| {
        let z: Vec<f64> = points.iter().filter(|p| pred(p[0])).map(|p| p[2]).collect();
        z.iter().sum::<f64>() / z.len() as f64
    };
    (mean(&|x| x < lo + 0.5), mean(&|x| x > hi - 0.5))
}

/// free-a-minus is run once and shared by the tests that compare against it.
fn free_a_minus() -> &'static SimResult {
    static RUN: std::sync::OnceLock<SimResult> = std::sync::OnceLock::new();
    RUN.get_or_init(|| simulate(&lattice(&shipped("free-a-minus")), None, &Silent).unwrap())
}

#[test]
fn free_a_minus_central_cathode_is_convex() {
    // Book section 5.5.2, docs/physics.md §4.3: a central cathode pulls the surfactant up onto the lower
    // face, the centre rises and the strip is convex there. Measured (this lattice, 70 s): the
    // centre's bottom at 0.85 mm, the bottom at |x| = 4–5.5 mm at 0.22 mm (the ends, under the
    // anodes, curl up again to ~1 mm: the book's simulation figures show the same wings).
    let r = free_a_minus();
    let centre = last(r, "center_height");
    let flank = lowest_between(final_points(r), 3.5, 5.5);
    assert!(centre > 0.5, "centre bottom at {centre:.3} mm");
    assert!(
        centre - flank > 0.3,
        "centre {centre:.3} mm vs flanks {flank:.3} mm"
    );
    // Centred under the array: symmetric to well under a tenth of a millimetre.
    let (left, right) = end_heights(final_points(r));
    assert!(
        (left - right).abs() < 0.05,
        "ends at {left:.3} and {right:.3} mm"
    );
}

#[test]
fn free_a_plus_central_anode_is_concave() {
    // Book section 5.5.2, docs/physics.md §4.3: a central anode loads the upper face; the centre stays on
    // the floor and the ends rise. The sign rule only: how far they rise is the scorecard's row
    // free-a-plus (ends above 0.65 mm), which the springs' ν = 1/4 misses (docs/VALIDATION.md).
    // Measured: centre −0.001 mm, end mid-plane 0.560 mm (0.5 at rest; 0.586 at 0.5 mm).
    let r = simulate(&lattice(&shipped("free-a-plus")), None, &Silent).unwrap();
    let (centre, tip) = (last(&r, "center_height"), last(&r, "tip_z"));
    assert!(centre < 0.05, "centre at {centre:.3} mm");
    assert!(tip > 0.53, "end mid-plane at {tip:.3} mm");
}

#[test]
fn one_millimetre_free_strips_are_within_five_percent_of_half_a_millimetre() {
    // Issue [fidelity] item 6: the default resolution within 5 % of a converged run on the
    // free-gel scenes. Reference: 0.5 mm with three layers, itself within 0.6 % of 1/3 mm with
    // four (docs/VALIDATION.md "Stable ranges", `sh benches/convergence.sh`). Measured: centre
    // 0.805 / 0.770 mm (+4.6 %), end 0.560 / 0.586 mm (−4.5 %). The plate scales decide it: with
    // one scale on all in-plane springs two layers bent as a plate of ν 1/2 (+19 %, +39 %).
    for (scene, series) in [("free-a-minus", "center_height"), ("free-a-plus", "tip_z")] {
        let run = |sets: &[&str]| {
            let r = simulate(&lattice(&shipped_with(scene, sets)), None, &Silent).unwrap();
            last(&r, series)
        };
        let (coarse, fine) = (run(&[]), run(&["simulate.resolution=0.5"]));
        assert!(
            (coarse / fine - 1.0).abs() < 0.05,
            "{scene} {series}: {coarse:.3} mm at 1 mm against {fine:.3} at 0.5 mm"
        );
    }
}

#[test]
fn runs_under_one_array_share_one_field_and_give_the_same_result() {
    // Issue [speed] item 3: a study's runs under the same electrodes factorise the field once
    // (`field::FieldCache`). free-a-minus and free-a-plus differ only in the voltage pattern,
    // which the field's unit solutions superpose; the shared run must be the unshared one.
    let fields = gelcad::field::FieldCache::new();
    let minus = lattice(&shipped("free-a-minus"));
    let shared = gelcad::sim::simulate_shared(&minus, &fields, &Silent).unwrap();
    gelcad::sim::simulate_shared(&lattice(&shipped("free-a-plus")), &fields, &Silent).unwrap();
    assert_eq!(fields.builds(), 1);
    let alone = simulate(&minus, None, &Silent).unwrap();
    assert_eq!(shared.series, alone.series);
    assert_eq!(shared.final_values, alone.final_values);
}

/// Largest distance from a point of `a`, mirrored by `mirror`, to the nearest point of `b`, mm.
fn mismatch(a: &[[f64; 3]], b: &[[f64; 3]], mirror: impl Fn([f64; 3]) -> [f64; 3]) -> f64 {
    a.iter()
        .map(|&p| {
            let m = mirror(p);
            b.iter()
                .map(|q| {
                    ((m[0] - q[0]).powi(2) + (m[1] - q[1]).powi(2) + (m[2] - q[2]).powi(2)).sqrt()
                })
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max)
}

#[test]
fn free_a_plus_lopsidedness_is_the_arrays_not_the_models() {
    // free-a-plus's ends rise unequally (VALIDATION.md "Free strip on the floor"): the 16-ch
    // array has 7 strips on one side of the central anode and 8 on the other, a 0.1–0.2 %
    // asymmetry of the current at the gel's ends, which the lift-off (one end first) amplifies.
    // Reference: the symmetry of the problem itself. The mirror-image scene (the array shifted
    // so that strip 9 is central, the pattern moved with it: 8 strips on the left, 7 on the
    // right) must give the mirror-image shape, and the gel turned by 180° the same shape, both
    // to 1e-4 mm, so neither the mesh, the solver nor the world prefers a side. Measured: 2.2e-6
    // and 1.2e-6 mm (Newton's tolerance: the mirrored sums round differently), against
    // 0.28 mm between the two ends' highest points.
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("designs/free-a-plus.toml"),
    )
    .unwrap();
    let variant = |from: &[(&str, &str)]| {
        let t = from.iter().fold(text.clone(), |t, (a, b)| {
            assert!(t.contains(a), "free-a-plus.toml no longer has {a}");
            t.replace(a, b)
        });
        let d = load_bytes("free-a-plus-variant.toml", t.as_bytes(), &[]).expect("valid design");
        simulate(&lattice(&d), None, &Silent).unwrap()
    };
    let original = variant(&[]);
    let mirrored = variant(&[
        ("center = [3.0, 0.0]", "center = [-3.0, 0.0]"),
        (
            "{ 7 = -10.0, 8 = 10.0, 9 = -10.0 }",
            "{ 8 = -10.0, 9 = 10.0, 10 = -10.0 }",
        ),
    ]);
    let turned = variant(&[(
        "center = [0.0, 0.0] }",
        "center = [0.0, 0.0], angle = 180.0 }",
    )]);
    let (a, m, t) = (
        final_points(&original),
        final_points(&mirrored),
        final_points(&turned),
    );
    let off_mirror = mismatch(a, m, |p| [-p[0], p[1], p[2]]);
    let off_turned = mismatch(a, t, |p| p);
    let (left, right) = end_heights(a);
    eprintln!(
        "ends {left:.3} / {right:.3} mm; mirror off by {off_mirror:.1e}, turned {off_turned:.1e} mm"
    );
    assert!(
        off_mirror < 1e-4,
        "mirrored scene off by {off_mirror:.2e} mm"
    );
    assert!(off_turned < 1e-4, "turned gel off by {off_turned:.2e} mm");
}

#[test]
fn free_d_minus_offset_gel_bends_asymmetrically() {
    // Book section 5.5.2, docs/physics.md §4.3: a gel offset by 2 mm from the electrode centre takes an
    // asymmetric shape. Measured: the end nearer the anode side at 2.4 mm, the other 0.25 mm.
    let r = simulate(&lattice(&shipped("free-d-minus")), None, &Silent).unwrap();
    let (left, right) = end_heights(final_points(&r));
    assert!(
        (left - right).abs() > 1.0,
        "ends at {left:.3} and {right:.3} mm"
    );
}

#[test]
fn free_b_minus_three_cathodes_bend_the_centre_more() {
    // docs/physics.md §4.3 (book simulation only): three central cathodes give a larger central curvature
    // than one. Measured: end-to-end 1.6 mm against 15.6 mm, centre 1.41 against 0.95 mm. The
    // strip folds — the book's own simulation let the tips pass through each other here, and
    // so does this lattice until self-contact lands (docs/VALIDATION.md).
    let a = free_a_minus();
    let b = simulate(&lattice(&shipped("free-b-minus")), None, &Silent).unwrap();
    assert!(
        last(&b, "end_to_end") < last(a, "end_to_end") - 5.0,
        "end to end {:.3} vs {:.3} mm",
        last(&b, "end_to_end"),
        last(a, "end_to_end")
    );
    assert!(last(&b, "center_height") > last(a, "center_height") + 0.2);
}

#[test]
fn mesh_files_are_written() {
    let files = gelcad::report::mesh_files(&free_strip(0.0, 1.0)).unwrap();
    assert_eq!(
        files.names().collect::<Vec<_>>(),
        ["lattice.vtk", "surface.vtk"]
    );
    let surface = String::from_utf8(files.get("surface.vtk").unwrap().to_vec()).unwrap();
    // 17 × 5 columns × 2 layers; 64 top + 64 bottom + 40 side quads.
    assert!(surface.contains("POINTS 170 double"), "{}", &surface[..200]);
    assert!(surface.contains("POLYGONS 168 840"));
}

/// The Newton warning of a run, if any (`lattice::newton_warning`).
fn newton_warning(r: &SimResult) -> Option<&String> {
    r.warnings.iter().find(|w| w.contains("Newton"))
}

#[test]
fn default_design_converges_at_every_step() {
    // Issue #5: starfish-turnover (then the embedded default job) warned
    // that Newton missed its tolerance in 12 of 600 steps (40 iterations per solve: the
    // turnover at 39.7–40.7 s and a fold at 25 s). Criterion: every step ends with no particle
    // moving more than `Body::tolerance` = 1e-5 mm in Newton's last iteration, i.e. no warning.
    let r = simulate(&lattice(&shipped("starfish-turnover")), None, &Silent).unwrap();
    assert_eq!(newton_warning(&r), None, "warnings: {:?}", r.warnings);
}

#[test]
fn beam_turnover_converges_after_halving_steps() {
    // beam-turnover at dt = 0.1 s with the kept factor's own direction (krylov_iterations 0):
    // through the fold and the turnover some steps miss the tolerance in Newton's 200
    // iterations, and converge as halves (`elastic::Body::step`).
    // Criterion: no Newton warning (every part of every step within 1e-5 mm), and at least one
    // step was halved — the path that made it so. At the default (conjugate gradients on the
    // current Hessian between factorisations) every step converges whole.
    let mut modified = lattice(&shipped("beam-turnover"));
    modified.design.simulate.krylov_iterations = 0;
    let r = simulate(&modified, None, &Silent).unwrap();
    assert_eq!(newton_warning(&r), None, "warnings: {:?}", r.warnings);
    assert!(r.final_values["step_halvings"].as_u64().unwrap() >= 1);
    let r = simulate(&lattice(&shipped("beam-turnover")), None, &Silent).unwrap();
    assert_eq!(newton_warning(&r), None, "warnings: {:?}", r.warnings);
    assert!(r.final_values["krylov_iterations"].as_u64().unwrap() > 0);
}

#[test]
fn curl_scenes_wrap_the_spacer() {
    // docs/physics.md §6.3 ("Curling around an object"): a fixed-ended strip under the array, left operator
    // with its boundary above the object, moved on with the point about to touch, touched points
    // kept touched; the book's M2 and M3 spacers were wrapped in about 180 s. The shipped designs
    // at full length (180 s, default dt and resolution; ~1 s each in release): the upright
    // strip bends onto the spacer and over its top. Measured (docs/VALIDATION.md "Curling around
    // a spacer"): contact arc 90° first at 57.6 s (M2) / 35.4 s (M3), 100° / 101° at 180 s, the
    // tip turned 114° toward the spacer, peak surface strain 0.27 / 0.17. Criterion: at 180 s
    // the strip touches the spacer over more than 1.5 rad (86°) of its arc with at least 8
    // particles (the contact runs along both edges of the strip), the median arc over 60–180 s
    // is above 1.5 rad too (held, not a passing touch), the tip has turned past the spacer's
    // top (> 90°), and the run stayed in the law's small-α range (no strain warning). With the
    // field off the strip stays upright (arc 0): the operator does the wrapping.
    for name in ["curl-m2", "curl-m3"] {
        let r = simulate(&lattice(&shipped(name)), None, &Silent)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let (contacts, wrap, tip) = (
            last(&r, "obstacle_contacts"),
            last(&r, "wrap_angle"),
            last(&r, "tip_angle"),
        );
        assert!(
            contacts >= 8.0,
            "{name}: {contacts} particles on the spacer"
        );
        assert!(wrap > 1.5, "{name}: contact arc {:.1}°", wrap.to_degrees());
        let mut held: Vec<f64> = r
            .times
            .iter()
            .zip(&r.series["wrap_angle"])
            .filter(|(t, _)| **t >= 60.0)
            .map(|(_, w)| *w)
            .collect();
        held.sort_by(f64::total_cmp);
        let median = held[held.len() / 2];
        assert!(
            median > 1.5,
            "{name}: median arc over 60–180 s {:.1}°",
            median.to_degrees()
        );
        assert!(
            tip > std::f64::consts::FRAC_PI_2,
            "{name}: tip angle {:.1}°",
            tip.to_degrees()
        );
        let peak = r.final_values["surface_strain_peak"].as_f64().unwrap();
        assert!(
            peak < gelcad::body::lattice::SMALL_ALPHA_STRAIN,
            "{name}: surface strain {peak:.2}; warnings {:?}",
            r.warnings
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Sea anemone (docs/physics.md §5.1 "Thickness distribution"): the central rod against two plates.

/// A shipped design with `--set`-style overrides.
fn shipped_with(name: &str, sets: &[&str]) -> LoadedDesign {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("designs/{name}.toml"));
    let ov: Vec<gelcad::design::Override> = sets
        .iter()
        .map(|s| gelcad::design::Override::parse(s).expect("valid override"))
        .collect();
    gelcad::pipeline::load_file(&path, &ov).expect("shipped design loads")
}

/// How far the anemone's tentacles swing at the tips (particles 23–26 mm from the centre) and
/// at mid-length (13–17 mm), mm: the range of the mean particle height there over the
/// snapshots from 0.5 s on (the first 0.5 s the body settles onto the floor from its
/// as-built shape).
fn anemone_swings(r: &SimResult) -> (f64, f64) {
    let band = |pts: &[[f64; 3]], lo: f64, hi: f64| {
        let z: Vec<f64> = pts
            .iter()
            .filter(|p| (lo..hi).contains(&p[0].hypot(p[1])))
            .map(|p| p[2])
            .collect();
        z.iter().sum::<f64>() / z.len() as f64
    };
    let range = |lo: f64, hi: f64| {
        let zs: Vec<f64> = r
            .snapshots
            .iter()
            .filter(|s| s.time >= 0.5 - 1e-9)
            .map(|s| band(&s.points, lo, hi))
            .collect();
        let max = zs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let min = zs.iter().copied().fold(f64::INFINITY, f64::min);
        max - min
    };
    (range(23.0, 26.1), range(13.0, 17.0))
}

/// The two drives of the book's anemone, each over its first period's rising half and the
/// start of the next: 4 V at 0.5 Hz for 2 s, 10 V at 0.1 Hz for 6 s, snapshots every 0.5 s.
fn anemone_runs() -> &'static (SimResult, SimResult) {
    static RUNS: std::sync::OnceLock<(SimResult, SimResult)> = std::sync::OnceLock::new();
    RUNS.get_or_init(|| {
        let sets = |d: &'static str| [d, "simulate.snapshot_interval=0.5"];
        let run = |name: &str, s: [&str; 2]| {
            simulate(&lattice(&shipped_with(name, &s)), None, &Silent).unwrap()
        };
        (
            run("sea-anemone", sets("simulate.duration=2")),
            run("sea-anemone-10v", sets("simulate.duration=6")),
        )
    })
}

#[test]
fn anemone_10v_bends_the_whole_tentacle_and_4v_does_not() {
    // Reference: docs/physics.md §5.1 — "10 V 0.1 Hz bends the whole tentacle". The anemone lies on the
    // floor; while the rod is the anode the tentacles curl up off it. Criterion: at 10 V the
    // tips swing by more than 1 mm (measured 1.94) and the mid-length by more than a third of
    // that (measured 1.09, 0.56 of the tips'): the whole tentacle moves, not the tips alone.
    // At 4 V, 0.5 Hz the mid-length swings less than a tenth of what it does at 10 V
    // (measured 0.020 mm).
    // Caveat (VALIDATION.md, "Sea anemone"): the shipped designs solve the field in free
    // space (their plates stand on the floor, which an insulating floor rejects), so current
    // crosses the plane z = 0 below the rod and has a vertical part under the tentacles. With
    // the plates raised 0.1 mm and `field.insulating_floor = true` the 10 V bending vanishes
    // (tips 0.0002 mm, mid-length 0.014 mm): the agreement at 10 V rests on that current.
    let (low, high) = anemone_runs();
    let (tip_hi, mid_hi) = anemone_swings(high);
    let (tip_lo, mid_lo) = anemone_swings(low);
    eprintln!(
        "10 V: tips {tip_hi:.3} mid {mid_hi:.3} mm; 4 V: tips {tip_lo:.4} mid {mid_lo:.4} mm"
    );
    assert!(tip_hi > 1.0, "10 V tips swing {tip_hi:.3} mm");
    assert!(
        mid_hi > tip_hi / 3.0,
        "10 V mid-length {mid_hi:.3} vs tips {tip_hi:.3} mm"
    );
    assert!(
        mid_lo < 0.1 * mid_hi,
        "4 V mid-length {mid_lo:.4} vs 10 V {mid_hi:.3} mm"
    );
}

#[test]
#[ignore = "does not match the book: at 4 V, 0.5 Hz the model's tips do not swing (VALIDATION.md)"]
fn anemone_4v_swings_the_thin_tips() {
    // Reference: docs/physics.md §5.1 — "4 V 0.5 Hz swings only the thin tips". Criterion: the tips swing
    // by more than 0.2 mm, and by more than their mid-length. Measured: the tips' mean height
    // does not move (range 0.0002 mm, the mid-length's 0.020 mm); the tentacles lie on the
    // floor, and 1 s of 4 V does not adsorb enough on the 0.5 mm tips to lift them against
    // their weight.
    let (low, _) = anemone_runs();
    let (tip, mid) = anemone_swings(low);
    assert!(tip > 0.2, "4 V tips swing {tip:.4} mm");
    assert!(tip > mid, "4 V tips {tip:.4} vs mid-length {mid:.4} mm");
}

#[test]
fn scatter_is_seeded_reproducible_and_off_at_zero() {
    // simulate.scatter (docs/design-format.md): the same seed gives the same gel bit for bit,
    // another seed another one, and zero sizes the perfect gel exactly. Free strip under an
    // upward current for 5 s.
    let with = |sc: &str| {
        let d = free_strip_with(-0.02, 5.0, &[&format!("simulate.scatter={sc}")]);
        simulate(&lattice(&d), None, &Silent).unwrap()
    };
    let perfect = simulate(&lattice(&free_strip(-0.02, 5.0)), None, &Silent).unwrap();
    let a = with("{ thickness = 0.05, modulus = 0.05, seed = 7 }");
    let b = with("{ thickness = 0.05, modulus = 0.05, seed = 7 }");
    let c = with("{ thickness = 0.05, modulus = 0.05, seed = 8 }");
    let zero = with("{ thickness = 0.0, modulus = 0.0, seed = 7 }");
    assert_eq!(a.series, b.series);
    assert_ne!(a.series["center_height"], c.series["center_height"]);
    assert_eq!(zero.series, perfect.series);
    // 5 % imperfections of a 1 mm strip move its centre by hundredths of a millimetre in 5 s,
    // not by the strip's size: the bottom face stays flat on the floor.
    let (h, hp) = (last(&a, "center_height"), last(&perfect, "center_height"));
    assert!((h - hp).abs() < 0.05, "{h} vs perfect {hp}");
}

#[test]
fn starfish_checkerboard_moves_toward_v32_with_no_switching() {
    // docs/physics.md §6.3: a constant ±10 V checkerboard (E11 = +10 V) moved the 25 mm starfish
    // from under V23 to under V32 with no switching — its own deformation carried it across the
    // fixed field. The shipped design (400 s, the chapter's 0.3505 S/m): the centre rises to
    // 7.1 mm by 280 s, then the body tips over toward the south-west and its centre ends at
    // (−3.77, −2.52) mm (docs/VALIDATION.md "Checkerboard"). Criterion: one step, no switch;
    // the centre ends nearer V32 (−7.5, −7.5) than V23 (7.5, 7.5), having moved more than
    // 10 mm. Its surface strain passes 0.3 from 227 s, which the result warns of.
    let r = simulate(&shipped("starfish-checkerboard"), None, &Silent).unwrap();
    assert_eq!(r.switches.len(), 1, "{:?}", r.switches);
    let (x0, y0) = (r.series["center_x"][0], r.series["center_y"][0]);
    let (x, y) = (last(&r, "center_x"), last(&r, "center_y"));
    let (to32, to23) = ((x + 7.5).hypot(y + 7.5), (x - 7.5).hypot(y - 7.5));
    assert!(
        to32 < to23 && (x - x0).hypot(y - y0) > 10.0,
        "centre ({x0:.2}, {y0:.2}) → ({x:.2}, {y:.2}): {to32:.1} mm from V32, {to23:.1} from V23"
    );
    assert!(
        r.warnings.iter().any(|w| w.contains("surface strain")),
        "{:?}",
        r.warnings
    );
}
