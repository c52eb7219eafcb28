//! The book's free-gel and plate scenes on the lattice model, each with a numeric criterion on
//! its observables (issue [lattice] item 5): free-c faster than free-a, the -plus variants of b
//! and d, wave beams b1a vs b1c, wave plates b and d, the cross plate, the width series under a
//! heavier gel.
//!
//! References: the behaviour docs/physics.md §4.3 and 5.1 report from the book, decided by comparison with a
//! control that differs only in the feature the book names (the gel's distance, a flat face, a
//! flat plate, the centred gel), so a criterion measures that feature and not the lattice.
//! Durations are shortened where the behaviour is decided earlier (each test says why); the
//! values quoted were measured with the shipped designs at the default resolution (1 mm, two
//! layers, dt 0.1 s) and are tabulated in docs/VALIDATION.md.

mod support;

use gelcad::design::{LoadedDesign, Override};
use gelcad::scorecard::measure;
use gelcad::sim::simulate;
use gelcad::sim::{Silent, SimError, SimResult};
use support::lattice;

/// A shipped scene from designs/, with `--set` overrides.
fn shipped(name: &str, overrides: &[&str]) -> LoadedDesign {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("designs/{name}.toml"));
    let overrides: Vec<Override> = overrides
        .iter()
        .map(|o| Override::parse(o).expect("valid override"))
        .collect();
    gelcad::pipeline::load_file(&path, &overrides).expect("shipped design loads")
}

fn run(name: &str, overrides: &[&str]) -> SimResult {
    simulate(&lattice(&shipped(name, overrides)), None, &Silent)
        .unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn last(r: &SimResult, name: &str) -> f64 {
    *r.series[name].last().unwrap()
}

/// The value of observable `name` at the first sample where `center_height` reaches `height`.
fn at_height(r: &SimResult, height: f64, name: &str) -> f64 {
    measure::at_height(r, height, name).unwrap_or_else(|e| panic!("{e}"))
}

/// The value of observable `name` at the sample nearest time `t`.
fn at_time(r: &SimResult, t: f64, name: &str) -> f64 {
    let i = r
        .times
        .iter()
        .enumerate()
        .min_by(|a, b| (a.1 - t).abs().total_cmp(&(b.1 - t).abs()))
        .map(|(i, _)| i)
        .unwrap();
    r.series[name][i]
}

/// Mean final height of the particles that started within 0.5 mm of the −x end and of the +x
/// end, mm (particles keep their order: snapshot points are the body's particles).
fn end_heights(r: &SimResult) -> (f64, f64) {
    measure::end_heights(r).unwrap()
}

/// Highest final point on each side of the world plane x = `x0`, mm.
fn highest_each_side(r: &SimResult, x0: f64) -> (f64, f64) {
    measure::highest_each_side(r, x0).unwrap()
}

/// free-a-plus (70 s, shipped) is the control of several tests.
fn free_a_plus() -> &'static SimResult {
    static RUN: std::sync::OnceLock<SimResult> = std::sync::OnceLock::new();
    RUN.get_or_init(|| run("free-a-plus", &[]))
}

#[test]
fn free_c_minus_rises_faster_than_free_a_minus() {
    // docs/physics.md §4.3: the gel 5 mm below the array instead of 10 moves faster. free-c-minus runs 10 s
    // (its design says why: past ~13 s the adsorption leaves the law's small-α range), free-a-
    // minus its 70 s; "faster" is decided by c's centre at 10 s standing higher than a's at
    // 70 s. Measured: 2.63 mm against 0.94 mm (a's centre at 10 s: 0.03 mm).
    let c = run("free-c-minus", &[]);
    let a = run("free-a-minus", &[]);
    let (hc, ha) = (last(&c, "center_height"), last(&a, "center_height"));
    assert!(c.times.last().unwrap() < &(a.times.last().unwrap() / 5.0));
    assert!(
        hc > 2.0 * ha,
        "c {hc:.3} mm in 10 s vs a {ha:.3} mm in 70 s"
    );
    // Still the convex rule of the minus case: both ends lower than the centre by 1 mm.
    let (left, right) = end_heights(&c);
    assert!(hc - left.max(right) > 1.0, "ends {left:.3}, {right:.3} mm");
    // And the scene as shipped stays inside the adsorption law's range (no warning).
    assert!(
        c.warnings.iter().all(|w| !w.contains("small-α")),
        "{:?}",
        c.warnings
    );
}

#[test]
fn free_c_plus_lifts_its_ends_faster_than_free_a_plus() {
    // docs/physics.md §4.3, the concave (central anode) case 5 mm below: the centre stays on the floor and
    // the ends rise, faster than in case a. Measured: c's ends at 1.96 and 4.24 mm after 10 s,
    // a's at 0.54 and 0.81 mm after 70 s (mid-plane at rest: 0.5 mm); c's lower end must stand
    // above a's higher one.
    let c = run("free-c-plus", &[]);
    let (cl, cr) = end_heights(&c);
    let (al, ar) = end_heights(free_a_plus());
    assert!(
        last(&c, "center_height") < 0.05,
        "centre {:.3}",
        last(&c, "center_height")
    );
    assert!(
        cl.min(cr) > al.max(ar) + 0.5,
        "c ends {cl:.3}/{cr:.3} mm in 10 s, a ends {al:.3}/{ar:.3} mm in 70 s"
    );
}

#[test]
fn free_c_minus_past_the_small_alpha_range_is_reported_with_its_cause() {
    // Run 41 s instead of the shipped 10: the surface strain p_l·|α| passes 0.3 at ~13 s and a
    // cell turns inside out at 39.9 s (dt 0.1 s; 30.7 s at dt 0.05, 31.6 s at 0.02 before the
    // electrodes were obstacles: not a step-size effect). Either outcome must name the cause —
    // the adsorption, with what to change — never only "reduce simulate.dt".
    let loaded = shipped("free-c-minus", &["program.step[0].duration=41"]);
    match simulate(&lattice(&loaded), None, &Silent) {
        Err(SimError::Numerical { message, .. }) => {
            assert!(message.contains("small-α"), "{message}");
            assert!(message.contains("does not help"), "{message}");
        }
        Ok(r) => assert!(
            r.warnings.iter().any(|w| w.contains("small-α")),
            "{:?}",
            r.warnings
        ),
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn free_b_plus_three_anodes_lift_the_ends_further_than_one() {
    // docs/physics.md §4.3 (book simulation only): three central electrodes give a larger curvature than
    // one; in the plus case the centre stays down and the ends rise. 20 s suffice: by then the
    // ends stand at 5.9 and 4.9 mm, and later (~40 s) they fold over toward each other and pass
    // through one another until self-contact lands, as the book's simulation did. Control:
    // free-a-plus after 70 s, ends at 0.54 and 0.81 mm.
    let b = run("free-b-plus", &["program.step[0].duration=20"]);
    let (bl, br) = end_heights(&b);
    let (al, ar) = end_heights(free_a_plus());
    assert!(last(&b, "center_height") < 0.05);
    assert!(
        bl.min(br) > 2.0 * al.max(ar),
        "b ends {bl:.3}/{br:.3} mm in 20 s, a ends {al:.3}/{ar:.3} mm in 70 s"
    );
}

#[test]
fn free_d_plus_offset_gel_is_asymmetric() {
    // docs/physics.md §4.3: the gel offset by 2 mm from the central electrode takes an asymmetric shape
    // (the book's "6" for the concave case). The highest points on either side of the central
    // anode (world x = 0; the gel spans −6…10 mm) compared with those of the centred gel,
    // free-a-plus, whose own left/right ratio is the symmetric case's scatter (the lattice's;
    // its field is symmetric to 0.1 %). Measured: d 1.50 / 2.64 mm (ratio 1.76), a 1.83 /
    // 2.04 mm (ratio 1.11); the bound 1.4 lies between them.
    let d = run("free-d-plus", &[]);
    let ratio = |(l, r): (f64, f64)| l.max(r) / l.min(r);
    let (dl, dr) = highest_each_side(&d, 0.0);
    let (al, ar) = highest_each_side(free_a_plus(), 0.0);
    assert!(ratio((al, ar)) < 1.25, "centred gel {al:.3} / {ar:.3} mm");
    assert!(
        ratio((dl, dr)) > 1.4,
        "offset gel {dl:.3} / {dr:.3} mm, centred {al:.3} / {ar:.3} mm"
    );
    // The longer side (toward +x, under the right-hand cathode) rises.
    assert!(dr > dl);
}

#[test]
fn wave_beam_b1a_and_b1c_differ_where_a_flat_beam_cannot() {
    // docs/physics.md §5.1: beam b1 (15 mm cut from plate b across its ditches), wave face toward the anode
    // (b1a) or the cathode (b1c), uniform 10 V field for 20 s, compared by root-to-tip distance.
    // A beam with two flat faces is mirror-symmetric between the two setups, so any difference
    // comes from which face carries the waves (the kinematic model cannot tell them apart).
    // Measured: b1a 11.44 mm, b1c 11.73 mm (0.5 mm resolution: 11.30 / 11.61); the flat control
    // 11.611 / 11.611 mm.
    let flat = ["gel.thickness={ kind = \"uniform\", value = 0.8 }"];
    let (a, c) = (run("wave-beam-b1a", &[]), run("wave-beam-b1c", &[]));
    let (fa, fc) = (run("wave-beam-b1a", &flat), run("wave-beam-b1c", &flat));
    let d = |r: &SimResult| last(r, "end_to_end");
    assert!(
        (d(&fa) - d(&fc)).abs() < 0.01,
        "flat {:.4} / {:.4}",
        d(&fa),
        d(&fc)
    );
    assert!(
        d(&c) - d(&a) > 0.15,
        "b1a {:.3} mm, b1c {:.3} mm",
        d(&a),
        d(&c)
    );
    // Both bend toward the anode (docs/physics.md §4.3) — opposite world directions in the two setups.
    assert!(last(&a, "tip_y") * last(&c, "tip_y") < 0.0);
}

#[test]
fn wave_plate_d_bends_convex_then_concave_when_the_polarity_reverses() {
    // docs/physics.md §5.1: plate (d) bends convex under the central cathode and, with the polarity
    // reversed, concave. The shipped design as it is: its steps end at the book's observed
    // states (step 1 when the centre passes 5 mm, folded in two; step 2 when the smallest
    // curvature passes −0.5 /mm), not at the book's 360 s, past which this model's plate leaves
    // the small-α range and a cell inverts (VALIDATION.md "Wave plates"). Measured: step 1 ends
    // at 32.3 s, at 30 s centre 4.89 mm and largest curvature +0.99 /mm; the run ends at
    // 90.9 s with the centre 0.028 mm up and smallest curvature −0.50 /mm.
    let r = run("wave-plate-d", &[]);
    let end = *r.times.last().unwrap();
    assert!(
        end < 200.0,
        "the program should end at its events, well before 720 s; ended at {end:.1} s"
    );
    let (h1, k1) = (
        at_time(&r, 30.0, "center_height"),
        at_time(&r, 30.0, "curvature_max"),
    );
    let (h2, k2) = (last(&r, "center_height"), last(&r, "curvature_min"));
    assert!(
        h1 > 3.0 && k1 > 0.3,
        "step 1: centre {h1:.3} mm, κ {k1:.3} /mm"
    );
    assert!(
        h2 < 0.1 && k2 < -0.45,
        "step 2: centre {h2:.3} mm, κ {k2:.3} /mm"
    );
}

#[test]
fn cross_plate_domes_along_its_four_tentacles() {
    // docs/physics.md §5.1: a cross (four 6 × 4 mm tentacles) under a cathode deforms into a dome reliably.
    // The dome: the centre rises, the four tentacle tips stay together (equal heights within
    // 0.02 mm) and the mid-surface curves equally along both tentacle axes. Measured after the
    // shipped 20 s: centre 3.78 mm, tips 0.371–0.372 mm, κx = κy = 0.165 /mm.
    let r = run("cross-plate", &[]);
    let start = &r.snapshots.first().unwrap().points;
    let end = &r.snapshots.last().unwrap().points;
    let bound = |axis: usize, sign: f64| {
        start
            .iter()
            .map(|p| sign * p[axis])
            .fold(f64::NEG_INFINITY, f64::max)
    };
    // Tip particles: those that started within 0.5 mm of each tentacle's end.
    let tip = |axis: usize, sign: f64| {
        let z: Vec<f64> = start
            .iter()
            .zip(end)
            .filter(|(s, _)| sign * s[axis] > bound(axis, sign) - 0.5)
            .map(|(_, e)| e[2])
            .collect();
        z.iter().sum::<f64>() / z.len() as f64
    };
    let tips = [tip(0, -1.0), tip(0, 1.0), tip(1, -1.0), tip(1, 1.0)];
    let (lo, hi) = tips
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &t| {
            (l.min(t), h.max(t))
        });
    let centre = last(&r, "center_height");
    assert!(hi - lo < 0.02, "tips at {tips:?}");
    assert!(centre > hi + 2.0, "centre {centre:.3} mm, tips {tips:?}");
    let (kx, ky) = (last(&r, "curvature_x"), last(&r, "curvature_y"));
    assert!(
        kx > 0.05 && (kx - ky).abs() < 0.05 * kx,
        "κx {kx:.4}, κy {ky:.4}"
    );
}

#[test]
fn a_heavier_gel_splits_the_width_series_into_hairpin_and_no_fold() {
    // docs/physics.md §5.1 "Widths": narrow beams fold into hairpins, wide ones into domes. In the lattice the
    // mode is selected by the gel's net weight against its bending stiffness (the elastogravity
    // length ℓ = (E h² / (12 Δρ g))^(1/3), 14.4 mm at the placeholder density 1.1 and 7.2 mm at
    // 1.8): a beam wider than about ℓ bends across its width first and that locks it (docs/physics.md §5.1's
    // second-moment argument), a narrower one folds along its length. At the placeholder density
    // width-10 folds like width-4 (docs/VALIDATION.md "Width series", open); this test pins the
    // mechanism at density 1.8 (Δρ = 0.8 mg/mm³, inside docs/physics.md §3.4's range 0 … 1.2), where the series
    // splits between 8 and 10 mm (at 1.5 width-10 still folds). Criteria, L = 16 mm: width-10 never folds (ends > L/2 apart
    // throughout), rises (centre > 3 mm) and is doubly convex when its centre first reaches 3 mm
    // (both quadric curvatures > 0.02 /mm: a dome, not a cylinder); width-4 folds into the hairpin
    // of `width_4_folds_into_a_hairpin…` (centre more than 0.35 L with ends < L/4). 60 s. Measured:
    // width-10 ends at least 14.25 mm apart, centre up to 4.88 mm, κx 0.060, κy 0.155 /mm at
    // 20.6 s; width-4 centre 6.50 mm with ends 3.94 mm apart at 45.4 s (highest 6.66 mm, ends
    // down to 0.86 mm).
    let length = 16.0;
    let heavy = ["material.density=1.8", "program.step[0].duration=60"];
    let wide = run("width-10", &heavy);
    let (h, e) = (&wide.series["center_height"], &wide.series["end_to_end"]);
    let closest = e.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(
        closest > 0.5 * length,
        "width-10 folded: ends {closest:.2} mm apart"
    );
    let highest = h.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    assert!(
        highest > 3.0,
        "width-10 did not rise: centre {highest:.2} mm"
    );
    let (kx, ky) = (
        at_height(&wide, 3.0, "curvature_x"),
        at_height(&wide, 3.0, "curvature_y"),
    );
    assert!(
        kx > 0.02 && ky > 0.02,
        "width-10 at 3 mm is not doubly convex: κx {kx:.4}, κy {ky:.4} /mm"
    );
    let narrow = run("width-4", &heavy);
    let (h, e) = (
        &narrow.series["center_height"],
        &narrow.series["end_to_end"],
    );
    assert!(
        h.iter()
            .zip(e)
            .any(|(&h, &e)| h > 0.35 * length && e < 0.25 * length),
        "width-4 did not fold: centre up to {:.2} mm, ends down to {:.2} mm",
        h.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
        e.iter().cloned().fold(f64::INFINITY, f64::min)
    );
}
