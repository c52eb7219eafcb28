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

fn tip_swing(extra: &[Override]) -> Result<LoadedDesign, DesignError> {
    gelcad::pipeline::load_file(&repo().join("designs/tip-swing.toml"), extra)
}

fn gelcad(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gelcad"))
        .args(args)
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
