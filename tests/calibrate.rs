//! One-point calibration of a design parameter (`gelcad calibrate`, `fit::calibrate`): it must
//! recover a known value from a synthetic observation of the same model, refuse what it cannot
//! reach, and report bad input as input errors.
//!
//! Scene: `tip-swing` (a fixed-ended strip between plates 30 mm apart at 5 V, kinematic model),
//! whose current density is σ·V/d, so the tip's rise at a fixed time is monotone in σ.

use std::path::Path;
use std::process::{Command, Output};

use gelcad::design::{DesignError, LoadedDesign, Override};
use gelcad::fit::calibrate::{Target, calibrate};
use gelcad::sim::{Silent, simulate};

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The solution every scene starts from: the default 0.6 S/m, not tip-swing's own 0.881 (its
/// chapter's, docs/VALIDATION.md "Solution conductivity and net weight"). From 0.6 the
/// synthetic observations below, made at 0.45 S/m, stay before the swing's first reversal; from
/// 0.881 the swing reverses at 15 s and tip_y@20 lies across that event, where no fit can
/// follow a forward difference.
const START: &str = "solution.conductivity=0.6";

/// `extra` after the start, so that a fit's own value of σ wins.
fn with_start(extra: &[Override]) -> Vec<Override> {
    let mut all = vec![Override::parse(START).unwrap()];
    all.extend_from_slice(extra);
    all
}

/// A design's text without its `[solution]` table, for pasting a calibrated one in its place.
fn without_solution(design: &str) -> String {
    match design.find("[solution]\n") {
        Some(i) => {
            let end = design[i..].find("\n\n").map_or(design.len(), |j| i + j + 2);
            format!("{}{}", &design[..i], &design[end..])
        }
        None => design.to_string(),
    }
}

fn tip_swing(extra: &[Override]) -> Result<LoadedDesign, DesignError> {
    gelcad::pipeline::load_file(&repo().join("designs/tip-swing.toml"), &with_start(extra))
}

/// `--set START` unless the test sets the conductivity itself.
fn start_unless_set(args: &[&str]) -> &'static [&'static str] {
    if args.iter().any(|a| a.starts_with("solution.conductivity=")) {
        &[]
    } else {
        &["--set", START]
    }
}

fn gelcad(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gelcad"))
        .args(args)
        .args(start_unless_set(args))
        .current_dir(repo())
        .output()
        .expect("gelcad runs")
}

/// tip_y at `t` s of tip-swing run with conductivity `sigma`.
fn tip_y_at(sigma: f64, t: f64) -> f64 {
    let set = [
        Override::parse(&format!("solution.conductivity={sigma}")).unwrap(),
        Override::parse(&format!("simulate.duration={t}")).unwrap(),
    ];
    let r = simulate(&tip_swing(&set).unwrap(), None, &Silent).unwrap();
    let k = r.times.iter().position(|x| (x - t).abs() < 1e-9).unwrap();
    r.series["tip_y"][k]
}

#[test]
fn recovers_a_known_conductivity_from_one_observation() {
    // Reference: the model itself at σ = 0.45 S/m (synthetic observation, exact); the design
    // says 0.6. Tolerance 0.5 %: bisection stops at a bracket 0.2 % wide.
    let observed = tip_y_at(0.45, 20.0);
    assert!(
        observed > 0.5,
        "the tip must have moved by 20 s: {observed}"
    );
    let target = Target {
        observable: "tip_y".into(),
        time: 20.0,
        value: observed,
    };
    let c = calibrate(&tip_swing, "solution.conductivity", &target, &Silent).unwrap();
    assert_eq!(c.start, 0.6);
    assert!(
        (c.value / 0.45 - 1.0).abs() < 5e-3,
        "calibrated {} against 0.45",
        c.value
    );
    // The map crosses the observation twice: the second crossing is at σ ≈ 1 S/m, where the
    // strip is fast enough to reach y = 6 mm before 20 s and the program reverses it (its
    // `until`). The crossing nearest the design's value is the one taken.
    assert_eq!(c.crossings, 2);
    assert!(c.jumps.is_empty());
    // In the small-bend regime the tip's rise is ~ proportional to the current, hence to σ:
    // a 1 % change of the observation needs about a 1 % change of σ.
    assert!(
        (0.5..2.0).contains(&(100.0 * c.relative_change_per_percent)),
        "{}",
        c.relative_change_per_percent
    );
    assert!(c.trials.len() >= 9, "the map alone is 9 runs");
}

#[test]
fn one_point_calibration_writes_a_material_toml_that_loads() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cal");
    let observe = format!("tip_y@20={}", tip_y_at(0.45, 20.0));
    let o = gelcad(&[
        "calibrate",
        "designs/tip-swing.toml",
        "--param",
        "solution.conductivity",
        "--observe",
        &observe,
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let c: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("calibration.json")).unwrap()).unwrap();
    let value = c["value"].as_f64().unwrap();
    let toml = std::fs::read_to_string(out.join("material.toml")).unwrap();
    assert!(
        toml.contains("# command: gelcad calibrate designs/tip-swing.toml"),
        "{toml}"
    );
    // In place of tip-swing's own [solution] table, the snippet goes in as it is.
    let design =
        without_solution(&std::fs::read_to_string(repo().join("designs/tip-swing.toml")).unwrap());
    let pasted = format!("{design}\n{toml}");
    let loaded = gelcad::pipeline::load_bytes("pasted.toml", pasted.as_bytes(), &[]).unwrap();
    assert!((loaded.design.solution.conductivity / value - 1.0).abs() < 1e-6);
}

#[test]
fn an_observation_out_of_reach_is_a_failed_run_with_the_range_tried() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cal");
    // The tip of a 12 mm strip cannot be 50 mm up.
    let o = gelcad(&[
        "calibrate",
        "designs/tip-swing.toml",
        "--param",
        "solution.conductivity",
        "--observe",
        "tip_y@20=50",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("out of reach"), "{err}");
    assert!(err.contains("solution.conductivity from"), "{err}");
    assert!(!out.exists(), "nothing written on failure");
}

#[test]
fn bad_parameter_or_observation_is_an_input_error() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cal");
    let cases: [(&str, &str, &[&str], &str); 6] = [
        ("solution.nope", "tip_y@20=3", &[], "no such number"),
        (
            "solution.conductivity",
            "tip_y@1e300=3",
            &[],
            "at most 2600000 s",
        ),
        ("gel.outline.kind", "tip_y@20=3", &[], "positive number"),
        // Gravity moves nothing in this kinematic scene, so the map (÷32 … ×32 from 50) walks
        // out of the valid range (at most 100): a design error, prefixed once.
        (
            "environment.gravity_scale",
            "tip_y@20=3",
            &["--set", "environment.gravity_scale=50"],
            "must be at most 100",
        ),
        ("solution.conductivity", "tip_y=3", &[], "missing `@`"),
        (
            "solution.conductivity",
            "tip_q@20=3",
            &[],
            "no observable `tip_q`",
        ),
    ];
    for (param, observe, extra, expected) in cases {
        let mut args = vec![
            "calibrate",
            "designs/tip-swing.toml",
            "--param",
            param,
            "--observe",
            observe,
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ];
        args.extend_from_slice(extra);
        let o = gelcad(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{param} {observe}: {err}");
        assert!(err.contains(expected), "{param} {observe}: {err}");
        assert!(!err.contains("error: error:"), "{param} {observe}: {err}");
        assert!(!out.exists());
    }
}

#[test]
fn a_map_whose_every_run_fails_says_so_and_writes_nothing() {
    // free-c-minus (gel 5 mm under the array) at 64 S/m: every point of the map, 2 … 2048 S/m,
    // drives the surface strain past the adsorption law's range within seconds and the lattice
    // stops (docs/physics.md §2.2); the calibration must report those failures, not a range of values.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cal");
    let o = gelcad(&[
        "calibrate",
        "designs/free-c-minus.toml",
        "--set",
        "solution.conductivity=64",
        "--set",
        "program.step[0].duration=40",
        "--param",
        "solution.conductivity",
        "--observe",
        "center_height@40=3",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("every run of the map failed"), "{err}");
    assert!(err.contains("small-α range"), "{err}");
    assert!(!out.exists(), "nothing written on failure");
}

// ---- Joint calibration (`fit::joint`, several --param and --observe) ----
//
// Scenes: tip-swing (voltage-driven, i = σ·V/gap, so its tip moves with the product σ·a,
// docs/physics.md §2.5) and beam-uniform (galvanostatic 0.1 mA/mm², independent of σ, §2.1:
// its tip moves with a alone). Together they determine σ and a; tip-swing alone only σ·a.

use std::sync::{Arc, Mutex};

use gelcad::fit::calibrate::CalibrationError;
use gelcad::fit::joint::{JointCalibration, Observation, Parameter, Scene, calibrate_joint};
use gelcad::fit::least_squares::{Options, Outcome, Purpose};

/// The known values the synthetic observations are made at (the designs say 0.6 and 0.0219).
const SIGMA: f64 = 0.45;
const ADSORPTION: f64 = 0.025;

fn scene(design: &str) -> Arc<Scene> {
    let path = repo().join(design);
    Arc::new(Scene {
        label: design.to_string(),
        load: Box::new(move |extra: &[Override]| {
            gelcad::pipeline::load_file(&path, &with_start(extra))
        }),
    })
}

/// `name` at `t` s of `design` run with σ = SIGMA and a = ADSORPTION: an exact observation of
/// the model itself.
fn synthetic(design: &str, name: &str, t: f64) -> f64 {
    let set: Vec<Override> = [
        format!("solution.conductivity={SIGMA}"),
        format!("material.adsorption={ADSORPTION}"),
        format!("simulate.duration={t}"),
    ]
    .iter()
    .map(|s| Override::parse(s).unwrap())
    .collect();
    let loaded = gelcad::pipeline::load_file(&repo().join(design), &set).unwrap();
    let r = simulate(&loaded, None, &Silent).unwrap();
    let k = r.times.iter().position(|x| (x - t).abs() < 1e-9).unwrap();
    r.series[name][k]
}

fn observe(scene: &Arc<Scene>, name: &str, t: f64) -> Observation {
    Observation::series_at(
        format!("{}:{name}@{t}", scene.label),
        scene.clone(),
        Target {
            observable: name.into(),
            time: t,
            value: synthetic(&scene.label, name, t),
        },
        None,
    )
}

fn sigma_and_a() -> Vec<Parameter> {
    Parameter::from_args(
        &["solution.conductivity".into(), "material.adsorption".into()],
        &[],
    )
    .unwrap()
}

fn fit(parameters: &[Parameter], observations: &[Observation]) -> JointCalibration {
    calibrate_joint(parameters, observations, &Options::default(), &mut |_| {}).unwrap()
}

#[test]
fn recovers_conductivity_and_adsorption_from_two_scenes() {
    let (swing, beam) = (
        scene("designs/tip-swing.toml"),
        scene("designs/beam-uniform.toml"),
    );
    let observations = [
        observe(&swing, "tip_y", 20.0),
        observe(&beam, "tip_x", 30.0),
        observe(&beam, "tip_y", 30.0),
    ];
    let start = std::time::Instant::now();
    let c = fit(&sigma_and_a(), &observations);
    eprintln!(
        "{} runs, {} steps, {:.2} s",
        c.runs_total,
        c.stop.iterations,
        start.elapsed().as_secs_f64()
    );
    assert!(c.stop.converged, "{}", c.stop.message);
    // Tolerance 1e-4 relative: the iteration stops when a step is below 1e-5 in ln p, and the
    // error left is of the order of the step it did not take; ×10 for margin. The synthetic
    // observations are exact, so nothing else limits it.
    for (p, truth) in c.parameters.iter().zip([SIGMA, ADSORPTION]) {
        assert!(
            (p.value / truth - 1.0).abs() < 1e-4,
            "{} = {} against {truth}",
            p.path,
            p.value
        );
        assert!(p.determined, "{}", p.path);
    }
    assert!(c.uncertainty.not_determined.is_empty());
    assert!(c.usable());
    // The designs disagree on a (0.0219 in tip-swing, 0.02 in beam-uniform): said, and the
    // fit starts from the first observation's.
    assert_eq!(c.parameters[1].start, 2.19e-2);
    assert!(
        c.notes
            .iter()
            .any(|n| n.contains("material.adsorption is 0.02 in")),
        "{:?}",
        c.notes
    );
    // The three residuals are exact to the stop: s² from them is tiny, and so the errors.
    let s2 = c.uncertainty.s2.unwrap();
    assert!(s2 < 1e-8, "{s2}");
    // Two scenes per point: start 2 + Jacobian 4, then 6 per accepted step.
    assert_eq!(c.runs.len(), c.runs_total);
    assert!(c.runs_total <= 36, "{} runs", c.runs_total);
    assert_eq!(c.runs[0].purpose, Purpose::Start);
    assert_eq!(c.runs[0].scene, "designs/tip-swing.toml");
    assert_eq!(c.runs[1].scene, "designs/beam-uniform.toml");
}

#[test]
fn the_per_percent_uncertainty_is_what_a_one_percent_error_of_each_observation_does() {
    // As many observations as parameters: no scatter to estimate, so each parameter's figure
    // is its change for a 1 % error of every observation, √Σ_i (Δ ln p from observation i)².
    // Checked by refitting with each observation 1 % high in turn; 5 % agreement, the
    // linearisation of a 1 % change of a smooth response (its curvature term is ~1 % of it).
    let (swing, beam) = (
        scene("designs/tip-swing.toml"),
        scene("designs/beam-uniform.toml"),
    );
    let exact = [
        observe(&swing, "tip_y", 20.0),
        observe(&beam, "tip_x", 30.0),
    ];
    let c = fit(&sigma_and_a(), &exact);
    assert_eq!(
        c.uncertainty.basis,
        gelcad::fit::joint::Basis::PerPercent,
        "{}",
        c.uncertainty.explanation
    );
    let mut shifts2 = [0.0; 2];
    for i in 0..2 {
        let mut moved = [
            observe(&swing, "tip_y", 20.0),
            observe(&beam, "tip_x", 30.0),
        ];
        moved[i].observed *= 1.01;
        let m = fit(&sigma_and_a(), &moved);
        for (s2, (after, before)) in shifts2
            .iter_mut()
            .zip(m.parameters.iter().zip(&c.parameters))
        {
            *s2 += (after.value / before.value).ln().powi(2);
        }
    }
    for (k, s2) in shifts2.iter().enumerate() {
        let predicted = c.parameters[k].relative_uncertainty.unwrap();
        let measured = s2.sqrt();
        assert!(
            (predicted / measured - 1.0).abs() < 0.05,
            "{}: {predicted} predicted, {measured} by refitting",
            c.parameters[k].path
        );
    }
    // The galvanostatic beam fixes a; the swing then fixes σ, so a's error feeds σ's with the
    // opposite sign: a negative correlation, far from ±1.
    let r = c.uncertainty.correlation[0][1].unwrap();
    assert!(r < -0.3 && r > -0.99, "correlation {r}");
}

#[test]
fn a_product_is_not_separated_by_one_scene_and_is_by_a_second() {
    // Both tip-swing observations depend on σ·a only: only the product is determined.
    let swing = scene("designs/tip-swing.toml");
    let one = [
        observe(&swing, "tip_y", 10.0),
        observe(&swing, "tip_y", 20.0),
    ];
    let c = fit(&sigma_and_a(), &one);
    assert!(!c.usable());
    assert_eq!(c.uncertainty.not_determined.len(), 1, "{:?}", c.uncertainty);
    let why = &c.uncertainty.not_determined[0];
    assert!(
        why.contains("solution.conductivity and material.adsorption are not determined separately")
            && why.contains("only their product"),
        "{why}"
    );
    assert!(
        c.parameters
            .iter()
            .all(|p| !p.determined && p.uncertainty.is_none())
    );
    assert!(c.uncertainty.correlation[0][1].is_none());
    // The product itself is fitted: σ·a matches the truth.
    let product = c.parameters[0].value * c.parameters[1].value;
    assert!(
        (product / (SIGMA * ADSORPTION) - 1.0).abs() < 1e-4,
        "{product}"
    );
    // No NaN anywhere in what is written.
    let json = serde_json::to_string(&c).unwrap();
    assert!(!json.contains("NaN") && !json.contains("nan"), "{json}");
    // A galvanostatic observation of the same gel separates them.
    let beam = scene("designs/beam-uniform.toml");
    let two = [
        observe(&swing, "tip_y", 10.0),
        observe(&swing, "tip_y", 20.0),
        observe(&beam, "tip_x", 30.0),
    ];
    let c = fit(&sigma_and_a(), &two);
    assert!(c.usable(), "{:?}", c.uncertainty.not_determined);
    let r = c.uncertainty.correlation[0][1].unwrap();
    assert!(r.abs() < 0.99, "correlation {r}");
}

#[test]
fn a_tie_moves_density_with_the_modulus_in_every_run() {
    // Every design a run loads is recorded: its ρ/E must stay at the preset's 1.1/35000.
    let seen: Arc<Mutex<Vec<(f64, f64)>>> = Arc::default();
    let record = seen.clone();
    let path = repo().join("designs/tip-swing.toml");
    let swing = Arc::new(Scene {
        label: "designs/tip-swing.toml".into(),
        load: Box::new(move |extra: &[Override]| {
            let l = gelcad::pipeline::load_file(&path, &with_start(extra))?;
            let m = l.material;
            record.lock().unwrap().push((m.youngs_modulus, m.density));
            Ok(l)
        }),
    });
    let parameters = Parameter::from_args(
        &[
            "solution.conductivity".into(),
            "material.youngs_modulus".into(),
        ],
        &["material.youngs_modulus/material.density".into()],
    )
    .unwrap();
    let c = fit(&parameters, &[observe(&swing, "tip_y", 20.0)]);
    let seen = seen.lock().unwrap();
    assert!(seen.len() > 3);
    for (e, rho) in seen.iter() {
        assert!(
            ((rho / e) / (1.1 / 3.5e4) - 1.0).abs() < 1e-12,
            "E = {e}, ρ = {rho}"
        );
    }
    assert!(
        seen.iter().any(|(e, _)| *e != 3.5e4),
        "the Jacobian moves E"
    );
    let runs_with_density = c
        .runs
        .iter()
        .filter(|r| r.parameters.contains_key("material.density"))
        .count();
    assert_eq!(runs_with_density, c.runs.len());
    // The kinematic model has no forces, and under the surface-stress active term (the
    // default, docs/physics.md §2.3) its bend goes as σ·a/E: one swing fixes only σ/E. Said,
    // by name with what E carries; neither is reported as determined on its own.
    assert_eq!(
        c.uncertainty.not_determined,
        vec![
            "solution.conductivity and material.youngs_modulus (with material.density) are not \
             determined separately: only their ratio is (the observations stay the same when \
             solution.conductivity changes by a factor and material.youngs_modulus by the same \
             factor)"
                .to_string()
        ]
    );
    assert_eq!(c.parameters[1].tied[0].path, "material.density");
}

#[test]
fn a_failed_trial_run_is_a_rejected_step_and_the_fit_goes_on() {
    // A loader that refuses the first trial point (any σ that is neither the start nor its
    // difference step) as a design error: the step is rejected, recorded, and the damped
    // step that follows converges.
    let path = repo().join("designs/tip-swing.toml");
    let refused = Arc::new(Mutex::new(false));
    let flag = refused.clone();
    let swing = Arc::new(Scene {
        label: "designs/tip-swing.toml".into(),
        load: Box::new(move |extra: &[Override]| {
            let sigma = extra
                .iter()
                .find(|o| o.path == ["solution", "conductivity"])
                .and_then(|o| o.value.as_float());
            let trial = sigma.is_some_and(|s| s != 0.6 && (s / 0.6 - 1.0).abs() > 2e-4);
            let mut refuse = flag.lock().unwrap();
            if trial && !*refuse {
                *refuse = true;
                let bad = Override::parse("simulate.dt=-1").unwrap();
                return gelcad::pipeline::load_file(&path, &with_start(&[bad]));
            }
            gelcad::pipeline::load_file(&path, &with_start(extra))
        }),
    });
    let sigma = Parameter::from_args(&["solution.conductivity".into()], &[]).unwrap();
    let c = fit(&sigma, &[observe(&swing, "tip_y", 20.0)]);
    assert!(*refused.lock().unwrap());
    assert!(c.stop.converged, "{}", c.stop.message);
    assert_eq!(c.steps[0].outcome, Outcome::Failed);
    assert_eq!(c.steps[0].iteration, 1);
    assert_eq!(c.failed_runs, 1);
    let failed = c.runs.iter().find(|r| r.error.is_some()).unwrap();
    assert_eq!(failed.purpose, Purpose::Trial);
    assert!(
        failed.error.as_ref().unwrap().contains("simulate.dt"),
        "{failed:?}"
    );
    // a stays at tip-swing's 0.0219, so σ takes the product's value: 0.45 × 0.025 / 0.0219.
    let expected = SIGMA * ADSORPTION / 2.19e-2;
    assert!(
        (c.parameters[0].value / expected - 1.0).abs() < 1e-4,
        "{}",
        c.parameters[0].value
    );
}

#[test]
fn a_joint_fit_refuses_a_start_it_cannot_measure() {
    // An unknown observable is bad input, found at the start (before any step).
    let swing = scene("designs/tip-swing.toml");
    let mut o = observe(&swing, "tip_y", 20.0);
    o.measure = Box::new(|r| {
        Target {
            observable: "tip_q".into(),
            time: 20.0,
            value: 1.0,
        }
        .measure(r)
    });
    let e = calibrate_joint(&sigma_and_a(), &[o], &Options::default(), &mut |_| {}).unwrap_err();
    assert!(
        matches!(&e, CalibrationError::Input(m) if m.contains("no observable `tip_q`")),
        "{e}"
    );
}

/// `gelcad calibrate` with `args` and `--out out` on `threads` threads: its exit code and stderr.
fn joint_cli(args: &[&str], out: &Path, threads: &str) -> (Option<i32>, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_gelcad"))
        .arg("calibrate")
        .args(args)
        .args(start_unless_set(args))
        .args(["--out", out.to_str().unwrap()])
        .env("RAYON_NUM_THREADS", threads)
        .current_dir(repo())
        .output()
        .expect("gelcad runs");
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn joint_calibration_writes_its_files_the_same_whatever_the_threads() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cal");
    let swing = format!(
        "tip_y@20={}",
        synthetic("designs/tip-swing.toml", "tip_y", 20.0)
    );
    let beam_x = format!(
        "designs/beam-uniform.toml:tip_x@30={}",
        synthetic("designs/beam-uniform.toml", "tip_x", 30.0)
    );
    let beam_y = format!(
        "designs/beam-uniform.toml:tip_y@30={}±0.1",
        synthetic("designs/beam-uniform.toml", "tip_y", 30.0)
    );
    let args = [
        "designs/tip-swing.toml",
        "--param",
        "solution.conductivity",
        "--param",
        "material.adsorption",
        "--observe",
        &swing,
        "--observe",
        &beam_x,
        "--observe",
        &beam_y,
    ];
    let (code, err) = joint_cli(&args, &out, "1");
    assert_eq!(code, Some(0), "{err}");
    for expected in [
        "solution.conductivity",
        "± ",
        "correlation:",
        "uncertainty: from the residuals",
        "step 1: accepted",
    ] {
        assert!(err.contains(expected), "{expected}: {err}");
    }
    let json = std::fs::read(out.join("calibration.json")).unwrap();
    let toml = std::fs::read_to_string(out.join("material.toml")).unwrap();
    let c: serde_json::Value = serde_json::from_slice(&json).unwrap();
    assert_eq!(c["stop"]["converged"], true);
    assert_eq!(c["stop"]["options"]["relative_step"], 1e-5);
    assert_eq!(c["observations"].as_array().unwrap().len(), 3);
    assert_eq!(
        c["observations"][0]["observation"],
        format!("designs/tip-swing.toml:{swing}")
    );
    assert_eq!(c["observations"][2]["tolerance"]["absolute"], 0.1);
    let runs = c["runs"].as_array().unwrap();
    assert_eq!(runs.len(), c["runs_total"].as_u64().unwrap() as usize);
    assert!(
        runs.iter()
            .all(|r| !r["measured"].as_array().unwrap().is_empty())
    );
    assert!(
        c["command"]
            .as_str()
            .unwrap()
            .starts_with("gelcad calibrate designs/tip-swing.toml")
    );
    // The provenance is in the snippet.
    assert!(
        toml.contains("# command: gelcad calibrate") && toml.contains(&swing),
        "{toml}"
    );
    // Pasted in place of tip-swing's [material] table, the snippet loads with the fitted values.
    let design =
        without_solution(&std::fs::read_to_string(repo().join("designs/tip-swing.toml")).unwrap());
    let bare = design.replace("[material]\npreset = \"pamps\"\n", "");
    assert_ne!(
        bare, design,
        "tip-swing's [material] table is the preset alone"
    );
    let pasted = format!("{bare}\n{toml}");
    let loaded = gelcad::pipeline::load_bytes("pasted.toml", pasted.as_bytes(), &[]).unwrap();
    let fitted = |k: usize| c["parameters"][k]["value"].as_f64().unwrap();
    assert!((loaded.design.solution.conductivity / fitted(0) - 1.0).abs() < 1e-6);
    assert!((loaded.material.adsorption / fitted(1) - 1.0).abs() < 1e-6);
    assert!((fitted(0) / SIGMA - 1.0).abs() < 1e-4, "{}", fitted(0));
    // Same inputs, same bytes, with four threads instead of one.
    std::fs::remove_dir_all(&out).unwrap();
    let (code, err) = joint_cli(&args, &out, "4");
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(std::fs::read(out.join("calibration.json")).unwrap(), json);
    assert_eq!(
        std::fs::read_to_string(out.join("material.toml")).unwrap(),
        toml
    );
}

#[test]
fn a_joint_fit_that_does_not_determine_its_parameters_writes_only_calibration_json() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cal");
    let (code, err) = joint_cli(
        &[
            "designs/tip-swing.toml",
            "--param",
            "solution.conductivity",
            "--param",
            "material.adsorption",
            "--observe",
            "tip_y@20=4.9",
            "--quiet",
        ],
        &out,
        "2",
    );
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("only their product"), "{err}");
    assert!(err.contains("material.toml not written"), "{err}");
    assert!(out.join("calibration.json").exists());
    assert!(!out.join("material.toml").exists());
}

#[test]
fn a_joint_fit_whose_start_fails_names_the_scene_and_writes_nothing() {
    // array-fixed with the array lowered to 4 mm: the strip curls into it within 10 s
    // (tests/cli.rs, a_strip_reaching_an_electrode_fails_the_run_at_that_time).
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cal");
    let (code, err) = joint_cli(
        &[
            "designs/array-fixed.toml",
            "--set",
            "electrodes.height=4",
            "--param",
            "solution.conductivity",
            "--param",
            "material.adsorption",
            "--observe",
            "tip_y@20=3",
            "--quiet",
        ],
        &out,
        "2",
    );
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains(
            "the run of designs/array-fixed.toml at the starting values (for \
             designs/array-fixed.toml:tip_y@20=3) failed: at t = "
        ) && err.contains("reached an electrode"),
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn bad_joint_input_is_an_input_error_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cal");
    let two = [
        "--param",
        "solution.conductivity",
        "--param",
        "material.adsorption",
    ];
    let with = |extra: &[&'static str]| -> Vec<&'static str> { [&two[..], extra].concat() };
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec![
                "--param",
                "solution.conductivity",
                "--observe",
                "tip_y@20=3",
            ],
            "no design",
        ),
        (
            vec![
                "--param",
                "solution.nope",
                "--param",
                "material.adsorption",
                "--observe",
                "designs/tip-swing.toml:tip_y@20=3",
            ],
            "designs/tip-swing.toml: solution.nope: no such number",
        ),
        (
            with(&["--observe", "designs/tip-swing.toml:tip_q@20=3"]),
            "no observable `tip_q`",
        ),
        (
            with(&["--observe", "designs/nope.toml:tip_y@20=3"]),
            "cannot read design",
        ),
        (
            with(&["--observe", "designs/tip-swing.toml:tip_y@20=3±-1"]),
            "the tolerance `-1` must be a number > 0",
        ),
        (
            with(&["--observe", "designs/tip-swing.toml:tip_z@20=0"]),
            "an observed 0 has no relative residual",
        ),
        (
            with(&[
                "--tie",
                "material.density/material.youngs_modulus",
                "--observe",
                "designs/tip-swing.toml:tip_y@20=3",
            ]),
            "neither is a --param",
        ),
        (
            with(&[
                "--set",
                "solution.conductivity=-1",
                "--observe",
                "designs/tip-swing.toml:tip_y@20=3",
            ]),
            "solution.conductivity",
        ),
        (
            with(&["--observe", "designs/tip-swing.toml:tip_y@20"]),
            "missing `=`",
        ),
    ];
    for (mut args, expected) in cases {
        args.push("--quiet");
        let (code, err) = joint_cli(&args, &out, "2");
        assert_eq!(code, Some(2), "{args:?}: {err}");
        assert!(err.contains(expected), "{args:?}: {err}");
        assert!(!err.contains("error: error:"), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?}");
    }
}
