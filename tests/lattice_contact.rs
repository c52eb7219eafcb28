//! Self-contact of the lattice body (issue [lattice] item 2; docs/physics.md §3.2: "gelcad's 3-D body
//! collides with itself", where the book's 2-D model let the tips pass through each other).
//!
//! The check of non-intersection is independent of the contact code: every pair of surface
//! triangles that share no node is tested for intersection with parry3d's exact
//! triangle–triangle query (`parry3d::query::intersection_test`) at every snapshot. A closed
//! lattice surface at rest has no such intersections; a body folded through itself does (the
//! checker is shown to catch one below).
//!
//! Duration of the suite: the two folding scenes run as shipped up to the hairpin and a little
//! past it (free-b-minus 70 s, width-4 60 s at dt = 0.1 s); that is where the two legs press
//! together and where, without self-contact, free-b-minus went through itself (measured with
//! the model before self-contact: docs/VALIDATION.md).

mod support;

use std::path::Path;

use gelcad::body::lattice::Scene;
use gelcad::design::{LoadedDesign, Override};
use gelcad::geometry::mesh::Mesh;
use gelcad::pipeline::{load_bytes, load_file};
use gelcad::sim::simulate;
use gelcad::sim::{Silent, SimResult};
use nalgebra::Vector3;
use parry3d::math::{Pose, Vector};
use parry3d::query::intersection_test;
use parry3d::shape::Triangle;
use support::lattice;

fn shipped(name: &str, overrides: &[&str]) -> LoadedDesign {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("designs")
        .join(format!("{name}.toml"));
    let overrides: Vec<Override> = overrides
        .iter()
        .map(|o| Override::parse(o).expect("valid override"))
        .collect();
    load_file(&path, &overrides).expect("shipped design")
}

/// Surface triangles of a lattice (each quad split along one diagonal, as the body does).
fn triangles(mesh: &Mesh) -> Vec<[usize; 3]> {
    mesh.faces
        .iter()
        .flat_map(|f| {
            let [a, b, c, d] = f.nodes;
            [[a, b, c], [a, c, d]]
        })
        .collect()
}

/// Pairs of surface triangles sharing no node that intersect at positions `x` (parry3d's
/// exact test, after a bounding-box prune).
fn intersecting_pairs(tris: &[[usize; 3]], x: &[[f64; 3]]) -> Vec<(usize, usize)> {
    let v = |i: usize| Vector::new(x[i][0] as f32, x[i][1] as f32, x[i][2] as f32);
    let shapes: Vec<Triangle> = tris
        .iter()
        .map(|t| Triangle::new(v(t[0]), v(t[1]), v(t[2])))
        .collect();
    let boxes: Vec<([f64; 3], [f64; 3])> = tris
        .iter()
        .map(|t| {
            let mut lo = [f64::INFINITY; 3];
            let mut hi = [f64::NEG_INFINITY; 3];
            for &n in t {
                for k in 0..3 {
                    lo[k] = lo[k].min(x[n][k]);
                    hi[k] = hi[k].max(x[n][k]);
                }
            }
            (lo, hi)
        })
        .collect();
    let id = Pose::IDENTITY;
    let mut out = Vec::new();
    for i in 0..tris.len() {
        for j in i + 1..tris.len() {
            if tris[i].iter().any(|n| tris[j].contains(n)) {
                continue;
            }
            let (a, b) = (&boxes[i], &boxes[j]);
            if (0..3).any(|k| a.0[k] > b.1[k] || b.0[k] > a.1[k]) {
                continue;
            }
            let hit = intersection_test(&id, &shapes[i], &id, &shapes[j])
                .expect("triangle pairs are supported");
            if hit.intersecting {
                out.push((i, j));
            }
        }
    }
    out
}

/// Checks every snapshot of `r` for intersecting surface triangles and returns how many
/// snapshots were checked.
fn assert_no_self_intersection(r: &SimResult, mesh: &Mesh) -> usize {
    let tris = triangles(mesh);
    for s in &r.snapshots {
        let bad = intersecting_pairs(&tris, &s.points);
        assert!(
            bad.is_empty(),
            "{}: {} intersecting surface triangle pairs at t = {} s (first {:?})",
            r.design,
            bad.len(),
            s.time,
            bad.first()
        );
    }
    r.snapshots.len()
}

fn series<'a>(r: &'a SimResult, name: &str) -> &'a [f64] {
    &r.series[name]
}

#[test]
fn the_checker_catches_a_strip_folded_through_itself() {
    // Reference: geometry. A flat 16 × 4 × 1 mm strip has no intersecting non-adjacent
    // triangles; its right half turned by 200° about a hinge across the mid-plane at x = 0
    // lies 20° past flat on the left half, i.e. through it.
    let loaded = shipped("free-a-minus", &[]);
    let scene = Scene::new(&loaded).unwrap();
    let tris = triangles(&scene.mesh);
    let rest: Vec<[f64; 3]> = scene.body.x.iter().map(|p| [p.x, p.y, p.z]).collect();
    assert!(intersecting_pairs(&tris, &rest).is_empty());
    let (s, c) = 200f64.to_radians().sin_cos();
    let folded: Vec<[f64; 3]> = rest
        .iter()
        .map(|&[x, y, z]| {
            if x > 0.0 {
                let (u, w) = (x, z - 0.5);
                [c * u - s * w, y, 0.5 + s * u + c * w]
            } else {
                [x, y, z]
            }
        })
        .collect();
    assert!(!intersecting_pairs(&tris, &folded).is_empty());
}

#[test]
fn free_b_minus_folds_without_passing_through_itself() {
    // free-b-minus as shipped (three central cathodes, 70 s): the strip folds into a hairpin
    // whose legs press together from ~45 s. Without self-contact the legs passed through each
    // other (docs/VALIDATION.md). Criteria: no intersecting surface triangles at any of the
    // 1 s snapshots, and contact did engage (else the scene would not test anything).
    let loaded = shipped("free-b-minus", &["simulate.snapshot_interval=1"]);
    let r = simulate(&lattice(&loaded), None, &Silent).unwrap();
    let mesh = Scene::new(&loaded).unwrap().mesh;
    let checked = assert_no_self_intersection(&r, &mesh);
    assert!(checked >= 70, "{checked} snapshots");
    let most = series(&r, "self_contacts")
        .iter()
        .cloned()
        .fold(0.0, f64::max);
    assert!(most >= 2.0, "self-contact never engaged ({most} nodes)");
}

#[test]
fn width_4_folds_into_a_hairpin_without_passing_through_itself() {
    // docs/physics.md §5.1 (book section 6.1): a 4 mm wide beam under three cathodes folds into a hairpin.
    // A hairpin, numerically: the two halves stand up facing each other, so at some instant the
    // centre is higher than 0.35 L (a half-circle arch of length L reaches only L/π = 0.32 L)
    // while the ends are closer than L/4 (the arch's ends are 2L/π = 0.64 L apart); L = 16 mm.
    // 60 s covers the fold (the legs meet at ~45 s in the shipped 120 s run).
    let loaded = shipped(
        "width-4",
        &[
            "program.step[0].duration=60",
            "simulate.snapshot_interval=1",
        ],
    );
    let r = simulate(&lattice(&loaded), None, &Silent).unwrap();
    let length = 16.0;
    let (h, e) = (series(&r, "center_height"), series(&r, "end_to_end"));
    let hairpin = h
        .iter()
        .zip(e)
        .position(|(&h, &e)| h > 0.35 * length && e < 0.25 * length);
    assert!(
        hairpin.is_some(),
        "no hairpin: max centre height {:.2} mm, min end distance {:.2} mm",
        h.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
        e.iter().cloned().fold(f64::INFINITY, f64::min)
    );
    let mesh = Scene::new(&loaded).unwrap().mesh;
    assert!(assert_no_self_intersection(&r, &mesh) >= 60);
}

#[test]
fn a_flat_strip_on_the_floor_has_no_self_contact() {
    // Reference: geometry. On a flat 1 mm lattice the nearest surface a node does not share a
    // cell with is one cell (1 mm) away, ten margins (0.1 mm): the broad phase must leave no
    // candidate pair at all, and a strip lying on the floor under its weight and a weak
    // current for 20 s (a mild arch, centre < 1 mm) must never report a contact.
    let text = r#"name = "flat-strip"
[gel]
outline = { kind = "rectangle", length = 16.0, width = 4.0 }
thickness = { kind = "uniform", value = 1.0 }
placement = { on = "floor" }
[electrodes]
kind = "uniform"
axis = "z"
[[program.step]]
current_density = -0.005
duration = 20.0
[simulate]
model = "lattice"
"#;
    let loaded = load_bytes("flat-strip.toml", text.as_bytes(), &[]).unwrap();
    let scene = Scene::new(&loaded).unwrap();
    let contact = scene.body.self_contact.as_ref().expect("self-contact on");
    assert_eq!(contact.candidates(), 0);
    assert!(
        (contact.margin - 0.1).abs() < 1e-9,
        "margin {}",
        contact.margin
    );
    let r = simulate(&lattice(&loaded), None, &Silent).unwrap();
    assert!(series(&r, "self_contacts").iter().all(|&c| c == 0.0));
    let top = r.series["center_height"]
        .iter()
        .cloned()
        .fold(0.0, f64::max);
    assert!(
        top < 1.0,
        "the strip was meant to stay nearly flat ({top:.2} mm)"
    );
}

#[test]
fn folding_with_self_contact_is_deterministic() {
    // Same input, same output: the candidate pairs are sorted, the BVH is built on one thread,
    // the renumbering depends only on the graph. free-b-minus to 50 s (contact engages at
    // ~45 s) run twice must give identical series and snapshots.
    let loaded = shipped("free-b-minus", &["program.step[0].duration=50"]);
    let a = simulate(&lattice(&loaded), None, &Silent).unwrap();
    let b = simulate(&lattice(&loaded), None, &Silent).unwrap();
    let most = series(&a, "self_contacts")
        .iter()
        .cloned()
        .fold(0.0, f64::max);
    assert!(most >= 1.0, "self-contact never engaged ({most} nodes)");
    assert_eq!(a.series, b.series);
    assert_eq!(a.snapshots, b.snapshots);
}

/// Moves the body rigidly so that its lowest particle is at height `z`, mm.
fn lay_bottom_at(scene: &mut Scene, z: f64) {
    let lowest = scene
        .body
        .x
        .iter()
        .map(|p| p.z)
        .fold(f64::INFINITY, f64::min);
    for p in scene.body.x.iter_mut() {
        p.z += z - lowest;
    }
}

/// A 12 × 4 × 1 mm strip without current (uniform electrodes, 0 A/m²), `placement` and
/// `environment` as given, for the floor and obstacle contact tests below.
fn resting_strip(placement: &str, environment: &str) -> LoadedDesign {
    let text = format!(
        r#"name = "resting"
[gel]
outline = {{ kind = "rectangle", length = 12.0, width = 4.0 }}
thickness = {{ kind = "uniform", value = 1.0 }}
placement = {placement}
[electrodes]
kind = "uniform"
axis = "z"
[[program.step]]
current_density = 0.0
duration = 3.0
[simulate]
model = "lattice"
[environment]
{environment}
"#
    );
    load_bytes("resting.toml", text.as_bytes(), &[]).expect("valid design")
}

/// Asserts the contacts' vertical reaction carries the net weight to within k·τ, the balance
/// Newton leaves on a contact of stiffness k when it stops at τ (`Body::tolerance`); returns
/// (k, k·τ) for the test's further checks.
fn carries_weight_to_newton_tolerance(
    scene: &Scene,
    weight: f64,
    reaction: &Vector3<f64>,
) -> (f64, f64) {
    let k = scene.world.contact_stiffness;
    let tol = k * scene.body.tolerance;
    assert!(
        (reaction.z - weight).abs() < tol,
        "reaction {reaction:?} vs weight {weight} (tolerance {tol})"
    );
    (k, tol)
}

/// Steps a scene's body through `seconds` at dt = 0.1 s (no adsorption: the rest lengths
/// stay as built), then returns the net weight (gravity less buoyancy, the body's constant
/// force, summed; positive down), the sum of the contact forces k·depth·n of rapier's planes
/// at the end, and the deepest penetration rapier's point test finds there.
fn settle(scene: &mut Scene, seconds: f64) -> (f64, Vector3<f64>, f64) {
    let h = 0.1;
    for _ in 0..(seconds / h).round() as usize {
        scene.body.step(h, &scene.world).expect("step");
    }
    let body = &scene.body;
    let weight = -body.force.iter().map(|f| f.z).sum::<f64>();
    let k = scene.world.contact_stiffness;
    let planes = scene
        .world
        .contact_planes(&body.x, &body.surface, |_| body.contact_margin);
    let reaction = planes
        .iter()
        .map(|c| k * (-c.distance(&body.x[c.node])).max(0.0) * c.normal)
        .sum::<Vector3<f64>>();
    let free: Vec<usize> = (0..body.x.len()).filter(|&i| !body.pinned[i]).collect();
    let deepest = scene
        .world
        .penetrations(&body.x, &free)
        .iter()
        .fold(0.0f64, |m, p| m.max(p.depth));
    (weight, reaction, deepest)
}

#[test]
fn a_strip_on_the_floor_rests_on_its_weight() {
    // Reference: statics. At rest the floor's normal reaction (through rapier's planes, the
    // floor being the exact plane z = 0) carries the net weight, and each bottom particle sinks
    // by the load of its column over the penalty stiffness k = E × spacing.
    let loaded = resting_strip(r#"{ on = "floor" }"#, "");
    let mut scene = Scene::new(&loaded).unwrap();
    let (weight, reaction, deepest) = settle(&mut scene, 3.0);
    // After 3 s the strip is at rest; the floor's plane is exact and its penalty quadratic, so
    // the solve balances the particles on it to round-off (measured 1e-15 relative).
    assert!(
        (reaction.z - weight).abs() < 1e-9 * weight,
        "reaction {reaction:?} vs weight {weight}"
    );
    assert!(reaction.xy().norm() < 1e-9 * weight, "{reaction:?}");
    // Sag: the 13 × 5 bottom particles share the weight; interior columns carry a full cell,
    // edge and corner columns a half and a quarter, so the deepest sinks by more than the mean
    // share and by at most twice it (measured 1.4×).
    let bottom = scene.body.x.iter().filter(|p| p.z < 1e-3).count();
    assert_eq!(bottom, 13 * 5);
    let sag = weight / (bottom as f64 * scene.world.contact_stiffness);
    assert!(deepest > sag && deepest < 2.0 * sag, "{deepest} vs {sag}");
}

#[test]
fn a_strip_across_a_cylinder_rests_on_it_without_friction() {
    // Reference: statics. A free strip laid across a cylinder (radius 1.75 mm along y, the M2
    // spacer of curl-m2, on the floor) with friction 0 is held by the cylinder's normal
    // reactions alone: their vertical components sum to the net weight and their horizontal
    // ones cancel (the scene is symmetric about x = 10). The strip droops at its ends by
    // ~1.5 Δρ g L⁴ / (E t²) ≈ 0.05 mm over the 6 mm overhangs, far from the floor 3.5 mm below.
    let loaded = resting_strip(
        r#"{ on = "held", origin = [10.0, 0.0, 4.0], x_axis = "+x", normal = "+z" }"#,
        r#"friction = 0.0
obstacles = [ { kind = "cylinder", center = [10.0, 0.0], radius = 1.75, length = 5.0, axis = "y" } ]"#,
    );
    let mut scene = Scene::new(&loaded).unwrap();
    // Lay the strip's bottom 0.01 mm above the cylinder's top (z = 3.5).
    lay_bottom_at(&mut scene, 3.51);
    // 1 s: the strip has come to rest on the cylinder within 0.5 s; without friction the
    // symmetric rest is unstable and the strip has slid off onto the floor by 3 s (measured;
    // its centre had drifted 4e-5 mm along x by 1.2 s).
    let (weight, reaction, deepest) = settle(&mut scene, 1.0);
    // Newton stops when no particle moves more than τ = 1e-5 mm (`Body::tolerance`): a
    // contact of stiffness k is then balanced to k·τ (350 mg·mm/s², 0.7 % of the weight), the
    // tolerance. Measured: 9e-5 of the weight, alternating in sign from step to step.
    let (k, tol) = carries_weight_to_newton_tolerance(&scene, weight, &reaction);
    assert!(reaction.x.abs() < tol, "{reaction:?}");
    // Nothing touches the floor, and no particle sinks into the cylinder deeper than the whole
    // weight would push a single particle on the top line (k × depth ≤ weight; measured 0.46).
    assert!(scene.body.x.iter().all(|p| p.z > 3.0));
    assert!(
        deepest > 0.0 && deepest < weight / k,
        "{deepest} vs {}",
        weight / k
    );
}

#[test]
fn a_strip_on_a_sphere_rests_on_the_particle_over_its_top() {
    // Reference: statics and geometry. A sphere obstacle (a shape only the rapier world has:
    // `kind = "sphere"`, radius 2 mm resting on the floor at x = 10, top at z = 4) under the
    // centre of a free strip. The sphere's normal reactions carry the net weight (within k·τ,
    // as for the cylinder) with no net horizontal part. The contact is a point: the bottom
    // particle straight over the top carries the weight alone (k · depth = W within k·τ), its
    // neighbours 1 mm away being 1²/(2R) = 0.25 mm above the sphere. Friction 0.5 (the
    // default): without it the 4 mm wide strip slides off sideways within 1 s (measured);
    // with it, it rocks on the sphere without slipping, stable while its centre of mass
    // (0.5 mm up) is below the sphere's radius. Lagged friction vanishes at rest (no slip in
    // the step), so it does not enter the balance beyond the tolerance.
    let loaded = resting_strip(
        r#"{ on = "held", origin = [10.0, 0.0, 5.0], x_axis = "+x", normal = "+z" }"#,
        r#"friction = 0.5
obstacles = [ { kind = "sphere", center = [10.0, 0.0], radius = 2.0 } ]"#,
    );
    let mut scene = Scene::new(&loaded).unwrap();
    lay_bottom_at(&mut scene, 4.01);
    let top = (0..scene.body.x.len())
        .min_by(|&a, &b| {
            let d = |i: usize| (scene.body.x[i] - Vector3::new(10.0, 0.0, 4.0)).norm();
            d(a).total_cmp(&d(b))
        })
        .unwrap();
    let (weight, reaction, deepest) = settle(&mut scene, 1.0);
    let (k, tol) = carries_weight_to_newton_tolerance(&scene, weight, &reaction);
    assert!(reaction.xy().norm() < tol, "{reaction:?}");
    let body = &scene.body;
    let inside = scene.world.penetrations(&body.x, &body.surface);
    let first = inside
        .iter()
        .max_by(|a, b| a.depth.total_cmp(&b.depth))
        .expect("the strip presses on the sphere");
    assert_eq!(first.plane.node, top);
    assert_eq!(first.depth, deepest);
    assert!(
        (k * deepest - weight).abs() < tol,
        "k·depth {} vs weight {weight}",
        k * deepest
    );
    assert!(body.x.iter().all(|p| p.z > 3.0));
}

#[test]
fn a_strip_dropped_onto_the_floor_is_caught_by_the_re_solve() {
    // Reference: the contact set's own rule (`elastic::Body::step`) and statics. A strip let
    // go from rest 1.5 mm above the floor holds no floor plane at the start of its first steps
    // (the margin is one cell, 1 mm, plus twice its last motion); the step in which it reaches
    // the floor ends with particles inside it and is solved again with their planes. It must
    // then rest on the floor as the strip placed there does: no particle deeper than twice the
    // mean column's sag (as in `a_strip_on_the_floor_rests_on_its_weight`), reaction = weight.
    // The first step from rest, g·(Δρ/ρ)·h² = 9810 · (0.1/1.1) · 0.01 ≈ 9 mm less drag, goes
    // far past the 1 mm margin. Measured: one re-solve in the whole run; with a single solve
    // per step (`CONTACT_ROUNDS` = 1) the first step ends 6.6 mm inside the floor and the run
    // stops with `StepError::Penetration`.
    let loaded = resting_strip(
        r#"{ on = "held", origin = [0.0, 0.0, 3.0], x_axis = "+x", normal = "+z" }"#,
        "",
    );
    let mut scene = Scene::new(&loaded).unwrap();
    lay_bottom_at(&mut scene, 1.5);
    assert!(scene.world.floor);
    let mut resolved = 0;
    for _ in 0..30 {
        resolved += scene
            .body
            .step(0.1, &scene.world)
            .expect("step")
            .contact_rounds;
    }
    assert!(resolved > 0, "the landing should need a re-solve");
    let (weight, reaction, deepest) = settle(&mut scene, 3.0);
    assert!(
        (reaction.z - weight).abs() < 1e-9 * weight,
        "reaction {reaction:?} vs weight {weight}"
    );
    let sag = weight / (65.0 * scene.world.contact_stiffness);
    assert!(deepest < 2.0 * sag, "{deepest} vs {sag}");
}

#[test]
fn a_strip_rests_on_the_top_of_a_cylinder_electrode() {
    // Reference: statics. An upright cylinder electrode (the anemone's carbon rod, docs/physics.md §5.1;
    // here radius 2.5 mm, 3 mm high, on the floor) is a solid body of the lattice world, as
    // the plates are. A free strip laid on its flat top with friction 0 is held by the rod's
    // normal reactions alone: they sum to the net weight (within Newton's k·τ, as above) with
    // no horizontal part, nothing falls past the top, and no particle sinks deeper than the
    // whole weight would push one particle. Without the rod's collider the strip falls to the
    // floor 3 mm below (the test can fail). No voltage: the field is zero.
    let text = r#"name = "on-rod"
[gel]
outline = { kind = "rectangle", length = 12.0, width = 4.0 }
thickness = { kind = "uniform", value = 1.0 }
placement = { on = "held", origin = [0.0, 0.0, 3.5], x_axis = "+x", normal = "+z" }
[electrodes]
kind = "custom"
[[electrodes.plate]]
center = [-32.0, 0.0, 12.5]
size = [40.0, 25.0]
normal = "x"
[[electrodes.cylinder]]
base = [0.0, 0.0, 0.0]
radius = 2.5
height = 3.0
[[program.step]]
default = 0.0
duration = 3.0
[simulate]
model = "lattice"
[environment]
friction = 0.0
"#;
    let loaded = load_bytes("on-rod.toml", text.as_bytes(), &[]).expect("valid design");
    let mut scene = Scene::new(&loaded).unwrap();
    lay_bottom_at(&mut scene, 3.01);
    let (weight, reaction, deepest) = settle(&mut scene, 1.0);
    let (k, tol) = carries_weight_to_newton_tolerance(&scene, weight, &reaction);
    assert!(reaction.xy().norm() < tol, "{reaction:?}");
    assert!(scene.body.x.iter().all(|p| p.z > 2.9));
    assert!(
        deepest > 0.0 && deepest < weight / k,
        "{deepest} vs {}",
        weight / k
    );
}
