//! The kinematic multi-link model against analytic solutions and the book's reported results
//! (docs/physics.md §3.1, §6.1, §6.2, §7). Each test names its reference and tolerance.

use gelcad::control::shape;

use std::path::Path;

use gelcad::body::kinematic::{KinematicModel, KinematicParams, StripGeometry};
use gelcad::chem::{AdsorptionLaw, Integrator};
use gelcad::design::{LoadedDesign, Override};
use gelcad::pipeline::load_file;
use gelcad::sim::{Silent, SimError, SimResult, simulate};

fn design(name: &str, sets: &[&str]) -> LoadedDesign {
    let sets: Vec<Override> = sets.iter().map(|s| Override::parse(s).unwrap()).collect();
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("designs")
        .join(format!("{name}.toml"));
    load_file(&path, &sets).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// The design error of `name` with `sets`: a design the chosen model refuses, as it loads.
fn load_error(name: &str, sets: &[&str]) -> String {
    let sets: Vec<Override> = sets.iter().map(|s| Override::parse(s).unwrap()).collect();
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("designs")
        .join(format!("{name}.toml"));
    match load_file(&path, &sets) {
        Ok(_) => panic!("{name} with {sets:?} loads"),
        Err(e) => e.to_string(),
    }
}

fn run(name: &str, sets: &[&str]) -> SimResult {
    simulate(&design(name, sets), None, &Silent).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn at(r: &SimResult, series: &str, t: f64) -> f64 {
    let k = r
        .times
        .iter()
        .position(|x| (x - t).abs() < 1e-9)
        .unwrap_or_else(|| panic!("no sample at t = {t}"));
    r.series[series][k]
}

fn params(a: f64, d: f64, integrator: Integrator) -> KinematicParams {
    KinematicParams {
        law: AdsorptionLaw::new(a, d),
        integrator,
        curvature_normalisation: 1.0,
    }
}

/// Analytic: with the strip barely bent (ν·i ≈ −i on every link), each link's adsorption is
/// the linear law's solution α(t) = (a·i/d)(1 − e^(−d t)). a = 1e-6 keeps the tip within
/// 2e-3 rad, so cos θ differs from 1 by < 2e-6: relative tolerance 1e-5.
#[test]
fn barely_bent_adsorption_follows_the_linear_law() {
    let (a, d, i) = (1e-6, 2.0e-3, 0.1);
    let mut m = KinematicModel::new(
        StripGeometry::straight(16, 1.0, 1.0),
        params(a, d, Integrator::Exact),
    )
    .unwrap();
    for step in 1..=600 {
        m.step_uniform([0.0, -i, 0.0], 1.0);
        if step % 100 == 0 {
            let t = step as f64;
            let expected = a * i / d * (1.0 - (-d * t).exp());
            for (j, alpha) in m.adsorption().iter().enumerate() {
                assert!(
                    ((alpha - expected) / expected).abs() < 1e-5,
                    "t = {t}, link {j}: {alpha} vs {expected}"
                );
            }
        }
    }
    assert!(m.tip_angle() < 2e-3);
}

/// Analytic: with the field off every α decays as e^(−d t) and the joint angles are linear in
/// α, so the tip angle halves in T½ = ln 2 / d. d = ln 2 / 350 makes T½ = 350 steps of 1 s.
/// Exact integrator: tolerance 1e-9. Explicit map: its relative error is d²·t·dt/2 to leading
/// order (chem::tests), 6.9e-4 here; tolerance 1e-3.
#[test]
fn field_off_tip_angle_halves_in_ln2_over_d() {
    let d = std::f64::consts::LN_2 / 350.0;
    for (integrator, tol) in [(Integrator::Exact, 1e-9), (Integrator::Explicit, 1e-3)] {
        let mut m = KinematicModel::new(
            StripGeometry::straight(16, 1.0, 1.0),
            params(2.19e-2, d, integrator),
        )
        .unwrap();
        for _ in 0..30 {
            m.step_uniform([0.0, -0.1, 0.0], 1.0);
        }
        let start = m.tip_angle();
        assert!(
            start > 1.0,
            "the pulse should bend the strip well, got {start}"
        );
        for _ in 0..350 {
            m.step_uniform([0.0; 3], 1.0);
        }
        let ratio = m.tip_angle() / start;
        assert!((ratio - 0.5).abs() < tol, "{integrator:?}: ratio {ratio}");
    }
}

/// Analytic ([2.9], docs/physics.md §2.3): curvature goes as 1/h, so while the strip is barely bent a
/// strip twice as thick turns its tip half as far. Run through the design file, with the
/// thickness changed by --set, at a = 1e-5 (tip < 0.01 rad): tolerance 1e-3 on the ratio.
#[test]
fn thicker_strip_bends_proportionally_less() {
    let thin = run("beam-uniform", &["material.adsorption=1e-5"]);
    let thick = run(
        "beam-uniform",
        &["material.adsorption=1e-5", "gel.thickness.value=2.0"],
    );
    let ratio = at(&thin, "tip_angle", 60.0) / at(&thick, "tip_angle", 60.0);
    assert!((ratio - 2.0).abs() < 2e-3, "ratio {ratio}");
}

/// docs/physics.md §2.3, [2.9]: the active term is a surface stress, so the curvature scales
/// as 1/(E h): doubling E halves the small-bend tip angle (a = 1e-5, tip < 0.01 rad; tolerance
/// 1e-3 on the ratio, as for the thickness), and the strain form (`material.active =
/// "strain"`) does not depend on E at all.
#[test]
fn stiffer_strip_bends_proportionally_less_under_the_stress_term() {
    let soft = run("beam-uniform", &["material.adsorption=1e-5"]);
    let stiff = run(
        "beam-uniform",
        &["material.adsorption=1e-5", "material.youngs_modulus=7e4"],
    );
    let ratio = at(&soft, "tip_angle", 60.0) / at(&stiff, "tip_angle", 60.0);
    assert!((ratio - 2.0).abs() < 2e-3, "ratio {ratio}");
    let strain = run(
        "beam-uniform",
        &[
            "material.adsorption=1e-5",
            "material.youngs_modulus=7e4",
            "material.active=\"strain\"",
        ],
    );
    assert_eq!(at(&strain, "tip_angle", 60.0), at(&soft, "tip_angle", 60.0));
}

/// docs/physics.md §2.2, saturation: with `material.saturation` = α_max a held current drives
/// every link's α to s / (d + |s|/α_max), below α_max, where the linear law would go on to
/// a·i/d = 1.09 (beam-uniform, 0.1 mA/mm², held 3000 s). Criteria: |α| < α_max on every link
/// of every snapshot, the tip angle still within 1e-3 (relative) over the last 500 s — bent to
/// a limit and stopped (docs/physics.md §3.4: "bends to a uniform curvature and stops") — and
/// the linear law past α = 0.5 on the same run.
#[test]
fn saturating_adsorption_bends_to_a_limit_and_stops() {
    let sets = [
        "material.saturation=0.1",
        "program.step[0].duration=3000.0",
        "simulate.snapshot_interval=500.0",
    ];
    let r = run("beam-uniform", &sets);
    let peak = r
        .snapshots
        .iter()
        .flat_map(|s| s.values["adsorption"].iter())
        .fold(0.0f64, |m, a| m.max(a.abs()));
    assert!(peak < 0.1, "α reached {peak}");
    let (late, end) = (at(&r, "tip_angle", 2500.0), at(&r, "tip_angle", 3000.0));
    assert!(
        (end - late).abs() < 1e-3 * end.abs(),
        "still bending: {late} → {end} rad"
    );
    let linear = run("beam-uniform", &sets[1..]);
    let linear_peak = linear
        .snapshots
        .iter()
        .flat_map(|s| s.values["adsorption"].iter())
        .fold(0.0f64, |m, a| m.max(a.abs()));
    assert!(linear_peak > 0.5, "linear law α {linear_peak}");
}

/// docs/physics.md §2.2, absorption: with `material.absorption_capacity` = q_cap and d = 0 a
/// link gains dα = a (1 − q/q_cap) dq whatever its tilt (dq = |i·ν| dt), so once q_cap has
/// passed through it its α is a·q_cap/2 and stays. beam-uniform (a = 2e-2, 0.1 mA/mm²) with
/// q_cap = 3 mC/mm², held 200 s: every link's charge past q_cap and its α = 0.03 to 1e-12
/// (relative), the tip still to the last bit over the last 50 s; without the key no `charge`
/// in the snapshots and the tip still turning by more than 0.1 rad over those 50 s.
#[test]
fn absorbing_strip_stops_at_half_the_capacity_times_a() {
    let sets = [
        "material.absorption_capacity=3.0",
        "material.dissociation=0.0",
        "program.step[0].duration=200.0",
        "simulate.snapshot_interval=50.0",
    ];
    let r = run("beam-uniform", &sets);
    let end = r.snapshots.last().unwrap();
    let (charge, alpha) = (&end.values["charge"], &end.values["adsorption"]);
    assert_eq!(charge.len(), 16);
    for (q, a) in charge.iter().zip(alpha) {
        assert!(*q > 3.0, "charge {q}");
        assert!((a / 0.03 - 1.0).abs() < 1e-12, "α {a}");
    }
    assert_eq!(at(&r, "tip_angle", 150.0), at(&r, "tip_angle", 200.0));
    let linear = run("beam-uniform", &sets[1..]);
    assert!(!linear.snapshots[0].values.contains_key("charge"));
    let (l150, l200) = (
        at(&linear, "tip_angle", 150.0),
        at(&linear, "tip_angle", 200.0),
    );
    assert!((l200 - l150).abs() > 0.1, "linear law {l150} → {l200} rad");
}

/// The thickness profile along the length is read from the design: a table thickness going
/// from 2 mm at the clamp edge to 1 mm at the tip gives links thinning linearly (the harmonic
/// mean over each link: within 1e-3 mm of the midpoint value here).
#[test]
fn thickness_profile_is_taken_per_link() {
    let loaded = design(
        "beam-uniform",
        &["gel.thickness={ kind = \"table\", axis = \"x\", points = [[-5.5, 2.0], [10.5, 1.0]] }"],
    );
    let scene = gelcad::body::kinematic::KinematicScene::from_design(&loaded).unwrap();
    let h = &scene.geometry.thickness;
    assert_eq!(h.len(), 16);
    for (j, hj) in h.iter().enumerate() {
        let mid = 2.0 - (j as f64 + 0.5) / 16.0;
        assert!((hj - mid).abs() < 1e-3, "link {j}: {hj} vs {mid}");
    }
    assert!((scene.geometry.root_thickness - 2.0).abs() < 0.04);
}

/// docs/physics.md §7 (temporal resolution): for small a only the speed changes. With d = 0 the
/// continuous model depends on a and t only through a·t; holding a·duration fixed, the final
/// tips agree to O(a·dt). a = 1e-3 for 3000 s against a = 2e-3 for 1500 s at 0.1 mA/mm²
/// (tip angle ≈ 0.96 rad): tolerance 0.01 mm and 1e-3 rad.
#[test]
fn small_a_changes_only_the_speed() {
    let slow = run(
        "beam-uniform",
        &[
            "material.adsorption=1e-3",
            "material.dissociation=0.0",
            "program.step[0].duration=3000.0",
        ],
    );
    let fast = run(
        "beam-uniform",
        &[
            "material.adsorption=2e-3",
            "material.dissociation=0.0",
            "program.step[0].duration=1500.0",
        ],
    );
    for (name, tol) in [("tip_x", 0.01), ("tip_y", 0.01), ("tip_angle", 1e-3)] {
        let (s, f) = (at(&slow, name, 3000.0), at(&fast, name, 1500.0));
        assert!((s - f).abs() < tol, "{name}: {s} vs {f}");
    }
    assert!(at(&slow, "tip_angle", 3000.0) > 0.5);
}

/// docs/physics.md §3.1 (the book's sensitivity figure, chapter 3): a from 1.5e-2 to 2.5e-2 at 0.1 mA/mm²
/// for 30 s moves the 16 mm tip about 4.7 mm in x and 2.6 mm in y (the text of docs/physics.md §2.4 rounds
/// this to 4 and 2 mm). Tolerance ±0.2 mm, half a unit of the figure's last digit... plus the
/// reading of "about".
#[test]
fn sensitivity_to_a_matches_the_book() {
    let low = run("beam-uniform", &["material.adsorption=1.5e-2"]);
    let high = run("beam-uniform", &["material.adsorption=2.5e-2"]);
    let dx = at(&low, "tip_x", 30.0) - at(&high, "tip_x", 30.0);
    let dy = at(&high, "tip_y", 30.0) - at(&low, "tip_y", 30.0);
    assert!((dx - 4.7).abs() < 0.2, "dx = {dx}");
    assert!((dy - 2.6).abs() < 0.2, "dy = {dy}");
}

/// docs/physics.md §4.3 / 6.1: the strip bends toward the anode. beam-uniform has the +y plate anodic.
#[test]
fn beam_uniform_bends_toward_the_anode() {
    let r = run("beam-uniform", &[]);
    let y = &r.series["tip_y"];
    assert!(
        y.windows(2).all(|w| w[1] >= w[0]),
        "tip_y must rise monotonically"
    );
    assert!(at(&r, "tip_y", 60.0) > 10.0);
    assert!(at(&r, "tip_angle", 60.0) > 1.5);
    assert_eq!(r.times.len(), 61);
    // Snapshots every 10 s (docs/physics.md §7: snapshots at 10 s intervals), 0..60.
    let snaps: Vec<f64> = r.snapshots.iter().map(|s| s.time).collect();
    assert_eq!(snaps, vec![0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0]);
    assert_eq!(r.snapshots[3].points.len(), 17);
    assert_eq!(r.snapshots[3].values["adsorption"].len(), 16);
}

/// docs/physics.md §7 / book section 3.3.2: with the polarity reversed at 60 s the strip turns back and
/// bends the other way by 150 s. By the linear law it takes as long to undo the bend as to
/// make it, so the tip crosses y = 0 near 60 + 60 s (the shape is not symmetric in time, so
/// within 15 s).
#[test]
fn beam_alternating_reverses_direction() {
    let r = run("beam-alternating", &[]);
    let y = &r.series["tip_y"];
    let k60 = r.times.iter().position(|t| *t == 60.0).unwrap();
    assert!(y[..=k60].windows(2).all(|w| w[1] >= w[0] - 1e-12));
    // The tip angle falls from the first step after the switch.
    let ang = &r.series["tip_angle"];
    assert!(ang[k60 + 1] < ang[k60]);
    let cross = r
        .times
        .iter()
        .zip(y)
        .skip(k60)
        .find(|(_, y)| **y < 0.0)
        .map(|(t, _)| *t)
        .expect("tip never crossed y = 0");
    assert!((cross - 120.0).abs() < 15.0, "crossed at {cross} s");
    assert!(at(&r, "tip_y", 150.0) < -10.0);
}

/// docs/physics.md §6.2 / book section 7.3: under a constant field the tip swings back and forth with
/// decreasing amplitude while extrema of curvature multiply, appearing at the tip and moving
/// toward the root.
#[test]
fn wave_formation_swings_and_multiplies_waves_from_the_tip() {
    let r = run("wave-formation", &[]);
    // Bending first toward the anode, the upper plate (+z): counter-clockwise.
    assert!(at(&r, "tip_z", 10.0) > 0.0);
    // Tip-angle extrema (turning points of the swing) with decreasing amplitude about the
    // final value.
    let a = &r.series["tip_angle"];
    let last = *a.last().unwrap();
    let turns: Vec<f64> = (1..a.len() - 1)
        .filter(|&k| (a[k] - a[k - 1]) * (a[k + 1] - a[k]) < 0.0)
        .map(|k| (a[k] - last).abs())
        .collect();
    assert!(turns.len() >= 4, "only {} turning points", turns.len());
    assert!(
        turns.windows(2).all(|w| w[1] < w[0]),
        "amplitudes do not decrease: {turns:?}"
    );
    // Interior extrema of the curvature profile along the strip.
    let extrema = |k: &[f64]| -> Vec<usize> {
        (1..k.len() - 1)
            .filter(|&j| (k[j] - k[j - 1]) * (k[j + 1] - k[j]) < 0.0)
            .collect()
    };
    let mut count = 0;
    let mut births = Vec::new();
    for s in &r.snapshots {
        let e = extrema(&s.values["curvature"]);
        if e.len() > count {
            births.push((s.time, *e.last().unwrap()));
        }
        count = count.max(e.len());
    }
    assert!(count >= 3, "only {count} curvature extrema by 600 s");
    for (t, j) in &births {
        assert!(
            *j >= 8,
            "extremum born at link {j} (t = {t}), not in the tip half"
        );
    }
}

/// docs/physics.md §6.1 (tip-swing, book section 7.2): reversing at tip y = ±6 mm gives a stable symmetric
/// swing. The book reports +6 mm at 15 s, −6 mm at 30 s, +6 mm at 45 s; the design's solution
/// (0.881 S/m) is calibrated on the first of these, and the linear law then needs 30 s per half
/// swing (undoing a bend takes as long as making it), see docs/VALIDATION.md. Asserted here:
/// the first reversal at the calibrated 15 s, the events alternate, half periods are equal to
/// within one step, and the excursions stay within one step's travel (0.32 mm) of ±6 mm.
#[test]
fn tip_swing_is_stable_and_symmetric() {
    let r = run("tip-swing", &["simulate.duration=400.0"]);
    let y = &r.series["tip_y"];
    let i = &r.series["current_density"];
    let switches: Vec<usize> = (1..i.len() - 1).filter(|&k| i[k + 1] != i[k]).collect();
    assert!(switches.len() >= 6, "only {} reversals", switches.len());
    for (n, &k) in switches.iter().enumerate() {
        let expected = if n % 2 == 0 { 6.0 } else { -6.0 };
        assert!(
            (y[k] - expected).abs() < 0.32,
            "reversal {n} at t = {}: tip_y = {}",
            r.times[k],
            y[k]
        );
    }
    let t: Vec<f64> = switches.iter().map(|&k| r.times[k]).collect();
    assert!((t[0] - 15.0).abs() <= 1.0, "first reversal at {} s", t[0]);
    let halves: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    for h in &halves {
        assert!((h - halves[0]).abs() <= 1.0, "half periods {halves:?}");
    }
}

/// Item 6 of the issue: for a in [1e-5, 10], d in [0, 1], dt in [0.01, 10] s and both
/// integrators the model either runs with finite values everywhere or stops with a
/// SimError that names the setting to change; it never panics and never returns NaN.
#[test]
fn stability_sweep_runs_or_fails_clearly() {
    let mut ran = 0;
    let mut refused = 0;
    for a in [1e-5, 1e-3, 2.19e-2, 0.1, 1.0, 10.0] {
        for d in [0.0, 2.0e-3, 0.1, 1.0] {
            for dt in [0.01, 0.3, 1.0, 3.0, 10.0] {
                for integrator in ["exact", "explicit"] {
                    let sets = [
                        format!("material.adsorption={a}"),
                        format!("material.dissociation={d}"),
                        format!("simulate.dt={dt}"),
                        format!("simulate.integrator=\"{integrator}\""),
                        "program.step[0].duration=100.0".to_string(),
                    ];
                    let sets: Vec<&str> = sets.iter().map(String::as_str).collect();
                    let loaded = {
                        let ov: Vec<Override> =
                            sets.iter().map(|s| Override::parse(s).unwrap()).collect();
                        let path =
                            Path::new(env!("CARGO_MANIFEST_DIR")).join("designs/beam-uniform.toml");
                        load_file(&path, &ov)
                    };
                    // An unstable explicit map is refused as the design loads, at simulate.dt.
                    let outcome = loaded
                        .map_err(|e| SimError::Numerical {
                            time: 0.0,
                            message: e.to_string(),
                        })
                        .and_then(|l| simulate(&l, None, &Silent));
                    match outcome {
                        Ok(r) => {
                            ran += 1;
                            assert!((r.times.last().unwrap() - 100.0).abs() < 1e-9);
                            for (name, s) in &r.series {
                                assert_eq!(s.len(), r.times.len());
                                assert!(s.iter().all(|v| v.is_finite()), "{name} {sets:?}");
                            }
                            for snap in &r.snapshots {
                                for v in snap.values.values().flatten() {
                                    assert!(v.is_finite(), "snapshot {sets:?}");
                                }
                            }
                        }
                        Err(SimError::Numerical { message, .. }) => {
                            refused += 1;
                            assert!(
                                message.contains("simulate.dt"),
                                "unclear message: {message}"
                            );
                            assert_eq!(integrator, "explicit", "exact must always run");
                            assert!(d * dt >= 2.0, "refused a stable map: {sets:?}");
                        }
                        Err(e) => panic!("{sets:?}: unexpected error {e}"),
                    }
                }
            }
        }
    }
    assert!(ran > 0 && refused > 0);
}

/// The explicit map at d·dt ≥ 2 is refused before it runs, naming the limit 2/d.
#[test]
fn unstable_explicit_map_is_refused_with_the_limit() {
    let msg = load_error(
        "beam-uniform",
        &[
            "material.dissociation=0.5",
            "simulate.dt=5.0",
            "simulate.integrator=\"explicit\"",
        ],
    );
    assert!(msg.contains("`simulate.dt`: "), "{msg}");
    assert!(msg.contains("below 4.0000 s"), "{msg}");
}

/// Determinism: the same design gives the same numbers, bit for bit.
#[test]
fn runs_are_deterministic() {
    let a = run("wave-formation", &[]);
    let b = run("wave-formation", &[]);
    assert_eq!(a.series, b.series);
    assert_eq!(a.snapshots, b.snapshots);
}

/// docs/physics.md §6.2: each letter design (the best of 256 strings × 12 intervals found by
/// `gelcad search`, tests/search.rs) scores higher on its own letter's performance function than every
/// other letter design does, and reproduces the score written in its comment to 1e-4.
#[test]
fn letter_designs_score_best_on_their_own_letter() {
    use shape::Letter;
    let names = ["letter-c", "letter-s", "letter-e", "letter-j", "letter-l"];
    let finals: Vec<Vec<f64>> = names
        .iter()
        .map(|n| run(n, &[]).snapshots.last().unwrap().values["tangent_angle"].clone())
        .collect();
    for (k, letter) in Letter::ALL.iter().enumerate() {
        let own = letter.score(&finals[k]);
        for (j, other) in finals.iter().enumerate() {
            if j != k {
                assert!(
                    own > letter.score(other),
                    "{} beaten by {}",
                    names[k],
                    names[j]
                );
            }
        }
        let text = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("designs/{}.toml", names[k])),
        )
        .unwrap();
        let written: f64 = text
            .split(", score ")
            .nth(1)
            .and_then(|s| s.split(';').next())
            .and_then(|s| s.trim().parse().ok())
            .expect("score in the comment");
        assert!(
            (own - written).abs() < 1e-4,
            "{}: {own} vs {written}",
            names[k]
        );
    }
}

/// docs/physics.md §6.1 (book section 7.2.5): the tip-goal controller plans, of the crossings of
/// y = 6 mm, the first (the book's J_min = J1) and ends with the tip within its 0.3 mm tolerance
/// of the goal (9.5, 6.0) mm, listing the plan and the step end as switches.
#[test]
fn tip_goal_ends_near_the_goal() {
    let r = run("tip-goal", &[]);
    let (x, y) = (
        r.final_values["tip_x"].as_f64().unwrap(),
        r.final_values["tip_y"].as_f64().unwrap(),
    );
    let miss = ((x - 9.5).powi(2) + (y - 6.0).powi(2)).sqrt();
    assert!(
        miss < 0.3,
        "tip ends at ({x:.3}, {y:.3}), {miss:.3} mm from the goal"
    );
    let plan = &r.switches[0];
    assert_eq!((plan.time, plan.to, plan.polarity), (0.0, Some(0), Some(1)));
    assert!(
        plan.cause.starts_with("plan: + crossing 1 "),
        "{}",
        plan.cause
    );
    let end = r.switches.last().unwrap();
    assert_eq!(end.to, None);
    assert!(
        end.cause.starts_with("tip within 0.3 mm of the goal"),
        "{}",
        end.cause
    );
    assert_eq!(*r.times.last().unwrap(), end.time);
    assert!(r.warnings.is_empty(), "{:?}", r.warnings);
}

/// docs/physics.md §4.1 / 4.3 (book section 5.5.1): under the 4-channel array with [10, 0, 0, −10] V the
/// fixed-ended strip bends toward the anodes: the anode (electrode 1, above the root side at
/// x = −9 mm) repels surfactant onto the face looking at the array, so the strip curls up
/// toward the electrode plane and back toward the anode. With every electrode at 0 V nothing
/// happens. The field comes from the 2-D charge simulation at the link midpoints.
#[test]
fn array_fixed_bends_toward_the_anodes() {
    let r = simulate(&design("array-fixed", &[]), None, &Silent).unwrap();
    let (x0, z0) = (r.series["tip_x"][0], r.series["tip_z"][0]);
    let x = *r.series["tip_x"].last().unwrap();
    let z = *r.series["tip_z"].last().unwrap();
    assert!(
        (x0 - 8.0).abs() < 1e-9 && z0.abs() < 1e-9,
        "starts straight at x = 8"
    );
    assert!(z > 5.0, "tip rose to z = {z:.2} mm only (array at 15 mm)");
    assert!(
        x < x0 - 5.0,
        "tip moved from x = {x0} to {x:.2} mm, not back toward the anode"
    );
    assert!(r.series["tip_angle"].last().unwrap() > &1.0);
    let off = simulate(
        &design(
            "array-fixed",
            &["program.step[0].voltages={ 1 = 0.0, 2 = 0.0, 3 = 0.0, 4 = 0.0 }"],
        ),
        None,
        &Silent,
    )
    .unwrap();
    let z_off = off.series["tip_z"].last().unwrap().abs();
    assert!(z_off < 1e-12, "no voltage, yet the tip moved {z_off} mm");
}

#[test]
fn a_lattice_only_observable_in_a_kinematic_scene_is_a_design_error() {
    // `until` may watch the lattice model's observables (`wrap_angle` of curl-m2/m3); the
    // kinematic model does not compute them, and a run that asks for one is refused with the
    // step and the model named — an error, not a panic and not a silent never-ending step.
    let text = load_error(
        "tip-swing",
        &["program.step[0].until.observable=wrap_angle"],
    );
    // Refused as the design loads, at the observable (it ran and failed with exit 1).
    assert!(
        text.contains("`program.step[0].until.observable`: `wrap_angle`")
            && text.contains("kinematic"),
        "{text}"
    );
}

/// docs/physics.md §2.2, one-sided occupancy: each link keeps its two faces' occupancies,
/// never negative, and bends by their difference. Without desorption (r = 0) that difference
/// obeys the signed law exactly (the analytic argument in `chem`), so beam-alternating's tip is
/// the signed law's to 1e-9 mm at every sample; at r = 1 a current leaving a loaded face also
/// strips it, so the strip is the signed law's only while every link faces the way it started
/// (its tip link short of the vertical: nothing to strip yet) and ends past it by more than 1 mm
/// at 150 s, after the reversal at 60 s.
#[test]
fn one_sided_occupancy_keeps_the_signed_law_without_desorption() {
    let signed = run("beam-alternating", &[]);
    let none = run("beam-alternating", &["material.desorption_ratio=0.0"]);
    let full = run("beam-alternating", &["material.desorption_ratio=1.0"]);
    for (a, b) in signed.series["tip_y"].iter().zip(&none.series["tip_y"]) {
        assert!((a - b).abs() < 1e-9, "{a} vs {b}");
    }
    // Until the tip link turns past the vertical every face keeps the sign of its current.
    let upright = signed.series["tip_angle"]
        .iter()
        .take_while(|a| a.abs() < std::f64::consts::FRAC_PI_2)
        .count();
    assert!(upright > 10, "{upright} samples");
    for k in 0..upright {
        let (a, b) = (signed.series["tip_y"][k], full.series["tip_y"][k]);
        assert!((a - b).abs() < 1e-9, "t {}: {a} vs {b}", signed.times[k]);
    }
    let after = at(&signed, "tip_y", 150.0);
    let stripped = at(&full, "tip_y", 150.0);
    assert!(stripped < after - 1.0, "{stripped} vs {after} mm");
}
