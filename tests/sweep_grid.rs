//! `gelcad sweep --grid`: phase diagrams over one or two design numbers — the cells match
//! single runs, a rerun resumes, the files do not depend on the thread count, and bad grids or
//! scores are bad input. Scenes: the kinematic beam-uniform (milliseconds a cell) and a short
//! lattice beam-turnover.

mod support;

use support::{design, gelcad, stderr};

/// The beam-uniform grid: adsorption × step duration, scored by the highest tip y.
fn grid_args<'a>(d: &'a str, out: &'a str) -> Vec<&'a str> {
    vec![
        "sweep",
        d,
        "--grid",
        "material.adsorption=0.01:0.03:0.01",
        "--grid",
        "program.step[0].duration=20,40,60",
        "--score",
        "tip_y_max",
        "--boundary",
        "8",
        "--out",
        out,
    ]
}

fn column<'a>(table: &'a str, name: &str) -> Vec<&'a str> {
    let mut lines = table.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = header.iter().position(|h| *h == name).unwrap();
    lines.map(|l| l.split(',').nth(k).unwrap()).collect()
}

#[test]
fn a_grid_runs_every_cell_as_a_single_run_would() {
    let dir = tempfile::tempdir().unwrap();
    let d = design("beam-uniform.toml");
    let o = gelcad(&grid_args(&d, "g"), dir.path());
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // The terminal shows the score matrix, the first axis down.
    let shown = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(shown.starts_with("score: tip_y_max\n"), "{shown}");
    assert!(shown.contains("rows: material.adsorption, columns: program.step[0].duration"));
    let table = std::fs::read_to_string(dir.path().join("g/sweep.csv")).unwrap();
    assert_eq!(table.lines().count(), 10, "{table}");
    assert_eq!(
        column(&table, "material.adsorption"),
        [
            "0.01", "0.01", "0.01", "0.02", "0.02", "0.02", "0.03", "0.03", "0.03"
        ]
    );
    // The tip rises faster with a larger a and further with a longer step (docs/physics.md
    // §2.4: the tip's motion grows with a·i·t while it bends toward the anode).
    let score: Vec<f64> = column(&table, "score")
        .iter()
        .map(|s| s.parse().unwrap())
        .collect();
    for i in 0..3 {
        assert!(score[3 * i] < score[3 * i + 1] && score[3 * i + 1] < score[3 * i + 2]);
    }
    for j in 0..3 {
        assert!(score[j] < score[3 + j] && score[3 + j] < score[6 + j]);
    }
    let pass = column(&table, "pass");
    for (s, p) in score.iter().zip(&pass) {
        assert_eq!(*p == "true", *s >= 8.0, "{table}");
    }
    assert!(pass.contains(&"true") && pass.contains(&"false"));
    // Cell 5 (a = 0.02, 60 s) is the shipped design itself: its tip y matches `simulate`.
    let o = gelcad(&["simulate", &d, "--out", "one", "-q"], dir.path());
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let r: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("one/result.json")).unwrap())
            .unwrap();
    let tip_y = r["final"]["tip_y"].as_f64().unwrap();
    let cell: f64 = column(&table, "tip_y")[5].parse().unwrap();
    assert_eq!(cell, tip_y);
    let png = std::fs::read(dir.path().join("g/heatmap.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
}

#[test]
fn a_rerun_runs_only_missing_or_broken_cells_and_writes_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let d = design("beam-uniform.toml");
    let o = gelcad(&grid_args(&d, "g"), dir.path());
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).contains("9 of 9 cells run"), "{}", stderr(&o));
    let read = |p: &str| std::fs::read(dir.path().join(p)).unwrap();
    let (csv, png) = (read("g/sweep.csv"), read("g/heatmap.png"));
    // One cell lost, one cut off mid-write (a killed run): both run again, nothing else.
    std::fs::remove_file(dir.path().join("g/cells/000004.json")).unwrap();
    let cut = read("g/cells/000007.json");
    std::fs::write(
        dir.path().join("g/cells/000007.json"),
        &cut[..cut.len() / 2],
    )
    .unwrap();
    let mut args = grid_args(&d, "g");
    args.extend(["--jobs", "1"]);
    let o = gelcad(&args, dir.path());
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("2 of 9 cells run, 7 kept"),
        "{}",
        stderr(&o)
    );
    assert_eq!(read("g/sweep.csv"), csv);
    assert_eq!(read("g/heatmap.png"), png);
    // A fresh run on one thread gives the same bytes as the parallel one.
    let mut fresh = grid_args(&d, "h");
    fresh.extend(["--jobs", "1"]);
    let o = gelcad(&fresh, dir.path());
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(read("h/sweep.csv"), csv);
    // Another score re-scores the kept cells without running any.
    let mut rescored = grid_args(&d, "g");
    rescored[7] = "at(\"tip_y\", 15)";
    rescored.drain(8..10);
    let o = gelcad(&rescored, dir.path());
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).contains("0 of 9 cells run"), "{}", stderr(&o));
    let table = String::from_utf8(read("g/sweep.csv")).unwrap();
    assert!(
        column(&table, "pass").iter().all(|p| p.is_empty()),
        "{table}"
    );
}

#[test]
fn bad_grids_and_scores_are_bad_input_before_anything_runs() {
    let dir = tempfile::tempdir().unwrap();
    let d = design("beam-uniform.toml");
    let bad = |args: &[&str], needle: &str| {
        let o = gelcad(args, dir.path());
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "expected `{needle}` in: {err}");
        assert!(!dir.path().join("x").exists(), "{args:?} wrote its --out");
    };
    let s = |extra: &[&'static str]| {
        let mut a = vec!["sweep", d.as_str(), "--out", "x"];
        a.extend_from_slice(extra);
        a
    };
    bad(&s(&["--grid", "simulate.dt=1:0:1"]), "below lo");
    bad(&s(&["--grid", "simulate.dt"]), "path=lo:hi:step");
    bad(
        &s(&["--grid", "a.b=1", "--grid", "c.d=1", "--grid", "e.f=1"]),
        "one or two",
    );
    bad(&s(&["--grid", "simulate.dt=0.5,-1"]), "simulate.dt=-1");
    bad(
        &s(&["--grid", "simulate.dt=0.5,1", "--score", "tip_yy > 1"]),
        "did you mean `tip_y`",
    );
    bad(
        &s(&[
            "--grid",
            "simulate.dt=0.5,1",
            "--score",
            "turned_over > 0.5",
        ]),
        "not computed by the kinematic model",
    );
    bad(
        &s(&["--grid", "simulate.dt=1", "--param", "simulate.dt"]),
        "cannot be used with",
    );
    bad(
        &s(&[
            "--grid",
            "simulate.dt=0.5,1",
            "--score",
            "tip_y",
            "--boundary",
            "inf",
        ]),
        "expected a finite number",
    );
    // A folder of another sweep's cells is refused, not mixed in.
    let o = gelcad(&grid_args(&d, "g"), dir.path());
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let o = gelcad(
        &["sweep", &d, "--grid", "simulate.dt=0.5,1", "--out", "g"],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("another sweep"), "{}", stderr(&o));
}

#[test]
fn a_score_that_fails_is_reported_per_cell_with_exit_1() {
    let dir = tempfile::tempdir().unwrap();
    let d = design("beam-uniform.toml");
    let o = gelcad(
        &[
            "sweep",
            &d,
            "--grid",
            "program.step[0].duration=20,40",
            "--score",
            "at(\"tip_y\", 30)",
            "--out",
            "g",
        ],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("1 of 2 cells failed"), "{}", stderr(&o));
    assert!(stderr(&o).contains("ended before 30"), "{}", stderr(&o));
    let table = std::fs::read_to_string(dir.path().join("g/sweep.csv")).unwrap();
    assert_eq!(column(&table, "score")[0], "", "{table}");
    assert!(!column(&table, "score")[1].is_empty(), "{table}");
}

#[test]
fn beam_turnover_phase_diagram_turns_over_only_after_long_preparations() {
    // The book's beam (docs/physics.md §6.3): switched at 70 s it turns over, at 40 s it does
    // not. A 2 × 2 corner of the 0–100 s diagram, with a 30 s transition.
    let dir = tempfile::tempdir().unwrap();
    let d = design("beam-turnover.toml");
    let o = gelcad(
        &[
            "sweep",
            &d,
            "--grid",
            "program.step[0].duration=40,70",
            "--grid",
            "program.step[1].duration=30",
            "--score",
            "turned_over > 0.5",
            "--out",
            "g",
        ],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let table = std::fs::read_to_string(dir.path().join("g/sweep.csv")).unwrap();
    assert_eq!(column(&table, "score"), ["false", "true"], "{table}");
}
