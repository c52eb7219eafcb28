//! The controller step of docs/physics.md §6.1 (tip position control): it reports a goal it
//! cannot reach with how close it came, its reversals are switches that `gelcad export-program`
//! turns into an open-loop schedule replaying the run, and bad settings are reported at their
//! key. (The shipped `tip-goal` scene is in tests/kinematic.rs.)

mod support;

use gelcad::control::{Drive, schedule};
use gelcad::design::Override;
use gelcad::pipeline;
use gelcad::sim::{Silent, simulate};

fn tip_goal(sets: &[&str]) -> gelcad::design::LoadedDesign {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("designs/tip-goal.toml");
    let sets: Vec<Override> = sets.iter().map(|s| Override::parse(s).unwrap()).collect();
    pipeline::load_file(&path, &sets).unwrap()
}

#[test]
fn an_unreachable_goal_is_approached_and_reported() {
    // (10.5, 6.0) mm lies beyond the 12 mm strip's path through y = 6 mm (it crosses at
    // x = 9.73 mm): the controller plans the one crossing, then reverses on the observed tip
    // for the whole step, and the result says how close it came.
    let loaded = tip_goal(&[
        "program.step[0].controller.goal=[10.5, 6.0]",
        "program.step[0].duration=120",
    ]);
    let r = simulate(&loaded, None, &Silent).unwrap();
    assert_eq!(*r.times.last().unwrap(), 120.0);
    let plan = &r.switches[0].cause;
    assert!(
        plan.starts_with("plan: no candidate comes within 0.3 mm"),
        "{plan}"
    );
    let reversals: Vec<_> = r.switches.iter().filter(|s| s.to == Some(s.from)).collect();
    assert!(reversals.len() > 10, "{} reversals", reversals.len());
    for w in reversals.windows(2) {
        assert_eq!(w[0].polarity, w[1].polarity.map(|p| -p), "{w:?}");
    }
    let warning = r
        .warnings
        .iter()
        .find(|w| w.contains("controller"))
        .unwrap();
    assert!(
        warning.contains("did not reach its goal within 0.3 mm in 120 s")
            && warning.contains("no closer than 0.59"),
        "{warning}"
    );
    // Every reversal is a sign change of the applied current density one step later.
    let i = &r.series["current_density"];
    let changes = i.windows(2).filter(|w| w[0] != w[1]).count();
    assert_eq!(changes, reversals.len() - 1);
}

#[test]
fn the_controllers_schedule_replays_the_run() {
    let loaded = tip_goal(&[
        "program.step[0].controller.goal=[10.5, 6.0]",
        "program.step[0].duration=60",
    ]);
    let run = simulate(&loaded, None, &Silent).unwrap();
    let end = *run.times.last().unwrap();
    let rows = schedule(&loaded.design, &run.switches, end).unwrap();
    assert!(rows.len() > 5, "{rows:?}");
    let mut open = loaded.clone();
    open.design.program.step = rows
        .iter()
        .map(|r| {
            let Drive::CurrentDensity(i) = r.drive else {
                panic!("a uniform field: {r:?}")
            };
            let mut step = loaded.design.program.step[0].clone();
            step.controller = None;
            step.voltage = None;
            step.current_density = Some(i);
            step.duration = r.end - r.start;
            step
        })
        .collect();
    let replay = simulate(&open, None, &Silent).unwrap();
    assert_eq!(run.times.len(), replay.times.len());
    for name in ["tip_x", "tip_y", "tip_angle"] {
        assert_eq!(
            run.series[name], replay.series[name],
            "{name}: closed-loop and replayed runs differ"
        );
    }
}

#[test]
fn export_program_lists_the_controllers_reversals() {
    let dir = tempfile::tempdir().unwrap();
    let design = support::design("tip-goal.toml");
    let o = support::gelcad(
        &[
            "export-program",
            &design,
            "--set",
            "program.step[0].controller.goal=[10.5, 6.0]",
            "--set",
            "program.step[0].duration=30",
            "--out",
            "p.csv",
            "-q",
        ],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(0), "{}", support::stderr(&o));
    let csv = std::fs::read_to_string(dir.path().join("p.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    // Each row's cause is the switch that ended it: the first reversal, at 15 s.
    assert!(
        lines[1].starts_with("0,15,0,tip position control,\"reverse to −"),
        "{csv}"
    );
    assert!(lines[2].starts_with("15,"), "{csv}");
    // +5 V on plates 30 mm apart at 0.881 S/m: 0.881e-3 · 5 / 30 · 1e3 = 0.146833 mA/mm²,
    // then reversed.
    let i = |line: &str| line.rsplit(',').next().unwrap().parse::<f64>().unwrap();
    assert!((i(lines[1]) - 0.881 * 5.0 / 30.0).abs() < 1e-12, "{csv}");
    assert_eq!(i(lines[2]), -i(lines[1]), "{csv}");
    assert_eq!(lines.last().unwrap().split(',').nth(1), Some("30"), "{csv}");
}

#[test]
fn bad_controllers_are_reported_at_their_key() {
    let bad = |sets: &[&str], needle: &str| {
        let path = support::design("tip-goal.toml");
        let sets: Vec<Override> = sets.iter().map(|s| Override::parse(s).unwrap()).collect();
        let e = pipeline::load_file(std::path::Path::new(&path), &sets)
            .expect_err(needle)
            .to_string();
        assert!(e.contains(needle), "expected `{needle}` in: {e}");
    };
    bad(
        &["program.step[0].controller.tolerance=0"],
        "program.step[0].controller.tolerance",
    );
    bad(
        &["program.step[0].controller.crossings=0"],
        "program.step[0].controller.crossings",
    );
    bad(
        &["program.step[0].until={ observable = \"tip_y\", above = 6.0 }"],
        "a controller step ends when its goal is reached",
    );
    bad(
        &["program.step[0].controller.lookahead=0"],
        "program.step[0].controller.lookahead",
    );
    bad(
        &["program.step[0].waveform={ shape = \"square\", frequency = 0.5, duty = 0.5 }"],
        "a controller switches the step's polarity itself",
    );
    bad(&["program.step[0].controller.kind=\"tip\""], "tip_position");
    bad(
        &["simulate.model=\"lattice\""],
        "a controller predicts on copies of the running model",
    );
}
