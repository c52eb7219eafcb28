//! The book's operators and polarity strings as program steps (docs/physics.md §6.2–6.3): each
//! operator gives the voltage pattern the book describes on the 16-strip array and the 4 × 4
//! matrix, the shipped designs written with operators run exactly as their listed voltages did,
//! an operator placed at the gel follows it, every step end is listed with its cause, and bad
//! operators or symbols are reported at their key.

use gelcad::design::{self, Design, Override};
use gelcad::pipeline;

const ARRAY: &str = r#"name = "array"
[gel]
outline = { kind = "rectangle", length = 16.0, width = 4.0 }
thickness = { kind = "uniform", value = 1.0 }
placement = { on = "floor", center = [0.0, 0.0] }
[electrodes]
kind = "array"
count = 16
strip = [4.0, 20.0]
gap = 2.0
height = 15.0
center = [3.0, 0.0]
[[program.step]]
operator = OP
duration = 10.0
"#;

const MATRIX: &str = r#"name = "matrix"
[gel]
outline = { kind = "rectangle", length = 10.0, width = 10.0 }
thickness = { kind = "uniform", value = 1.0 }
placement = { on = "floor", center = [0.0, 0.0] }
[electrodes]
kind = "matrix"
rows = 4
cols = 4
size = 10.0
gap = 5.0
height = 15.0
[[program.step]]
operator = OP
duration = 10.0
"#;

fn load(base: &str, op: &str) -> Result<Design, String> {
    pipeline::load_bytes("op.toml", base.replace("OP", op).as_bytes(), &[])
        .map(|l| l.design)
        .map_err(|e| e.to_string())
}

/// The step's potentials as signs: `-` cathode (−E), `+` anode (+E).
fn signs(d: &Design) -> String {
    let v = d.program.step[0]
        .potentials(&d.electrodes, d.gel_plan_center())
        .unwrap();
    v.iter()
        .map(|v| match v {
            Some(x) if *x < 0.0 => '-',
            Some(x) if *x > 0.0 => '+',
            _ => '0',
        })
        .collect()
}

/// A matrix pattern as four rows, north first.
fn rows(d: &Design) -> Vec<String> {
    let s = signs(d);
    (0..4).map(|r| s[4 * r..4 * r + 4].to_string()).collect()
}

#[test]
fn array_operators_are_the_books_patterns() {
    let p = |op: &str| signs(&load(ARRAY, op).unwrap());
    // up: three central strips cathodic (the book's beam and widths), the rest anodic.
    assert_eq!(
        p(r#"{ kind = "up", at = 8, width = 3, magnitude = 10.0 }"#),
        "++++++---+++++++"
    );
    assert_eq!(
        p(r#"{ kind = "down", at = 8, magnitude = 10.0 }"#),
        "------+++-------"
    );
    // left: cathodes left of the boundary, anodes right (the curling of §6.3).
    assert_eq!(
        p(r#"{ kind = "left", at = 8, magnitude = 10.0 }"#),
        "--------++++++++"
    );
    assert_eq!(
        p(r#"{ kind = "right", at = 9, magnitude = 10.0 }"#),
        "++++++++--------"
    );
    // The same operator shifted one strip right.
    assert_eq!(
        p(r#"{ kind = "up", at = 8, offset = [1, 0], magnitude = 10.0 }"#),
        "+++++++---++++++"
    );
    let d = load(ARRAY, r#"{ kind = "up", at = 8, magnitude = 7.5 }"#).unwrap();
    let v = d.program.step[0]
        .potentials(&d.electrodes, [0.0, 0.0])
        .unwrap();
    assert_eq!((v[7], v[0]), (Some(-7.5), Some(7.5)));
}

#[test]
fn matrix_operators_are_the_books_patterns() {
    let p = |op: &str| rows(&load(MATRIX, op).unwrap());
    // north: −E on the northern electrodes, +E on the southern (the current points north).
    assert_eq!(
        p(r#"{ kind = "north", at = "E23", magnitude = 10.0 }"#),
        ["----", "----", "++++", "++++"]
    );
    assert_eq!(
        p(r#"{ kind = "south", at = "E23", magnitude = 10.0 }"#),
        ["++++", "----", "----", "----"]
    );
    assert_eq!(
        p(r#"{ kind = "east", at = "E23", magnitude = 10.0 }"#),
        ["++--", "++--", "++--", "++--"]
    );
    assert_eq!(
        p(r#"{ kind = "west", at = "E23", magnitude = 10.0 }"#),
        ["---+", "---+", "---+", "---+"]
    );
    // Diagonal boundaries through E23.
    assert_eq!(
        p(r#"{ kind = "northeast", at = "E23", magnitude = 10.0 }"#),
        ["+---", "++--", "+++-", "++++"]
    );
    assert_eq!(
        p(r#"{ kind = "southwest", at = "E23", magnitude = 10.0 }"#),
        ["--++", "---+", "----", "----"]
    );
    assert_eq!(
        p(r#"{ kind = "northwest", at = "E23", magnitude = 10.0 }"#),
        ["----", "---+", "--++", "-+++"]
    );
    assert_eq!(
        p(r#"{ kind = "southeast", at = "E23", magnitude = 10.0 }"#),
        ["+++-", "++--", "+---", "----"]
    );
    // Isotropic up: a square of the other polarity; its side sets the strength.
    assert_eq!(
        p(r#"{ kind = "up", at = "E33", magnitude = 10.0 }"#),
        ["++++", "++++", "++-+", "++++"]
    );
    assert_eq!(
        p(r#"{ kind = "down", at = "E22", width = 2, magnitude = 10.0 }"#),
        ["----", "-++-", "-++-", "----"]
    );
    // Anisotropic up: the starfish's band along the south-east diagonal through E32, then
    // shifted one step north-east (E12, E23, E34), as designs/starfish-turnover.toml.
    let band = r#"{ kind = "up", at = "E32", along = "northwest-southeast", magnitude = 10.0 }"#;
    assert_eq!(p(band), ["++++", "-+++", "+-++", "++-+"]);
    let shifted = r#"{ kind = "up", at = "E32", offset = [1, 1], along = "northwest-southeast", magnitude = 10.0 }"#;
    assert_eq!(p(shifted), ["+-++", "++-+", "+++-", "++++"]);
    assert_eq!(
        p(r#"{ kind = "up", at = "E32", along = "north-south", magnitude = 10.0 }"#),
        ["+-++", "+-++", "+-++", "+-++"]
    );
    assert_eq!(
        p(r#"{ kind = "up", at = "E32", along = "northeast-southwest", magnitude = 10.0 }"#),
        ["+++-", "++-+", "+-++", "-+++"]
    );
}

#[test]
fn an_operator_following_the_gel_is_cut_at_the_layouts_edge() {
    // A 3 × 3 `up` square placed at the gel: under E11 (the north-west corner, at
    // (−22.5, 22.5) mm) it keeps the part inside the matrix, E11, E12, E21 and E22, rather
    // than sliding inward; in the middle of the array's edge strip the same holds for strips.
    let d = load(
        MATRIX,
        r#"{ kind = "up", at = "gel", width = 3, magnitude = 10.0 }"#,
    )
    .unwrap();
    let v = d.program.step[0]
        .potentials(&d.electrodes, [-22.5, 22.5])
        .unwrap();
    let signs: String = v
        .iter()
        .map(|v| if v.unwrap() < 0.0 { '-' } else { '+' })
        .collect();
    assert_eq!(signs, "--++--++++++++++");
    let d = load(
        ARRAY,
        r#"{ kind = "up", at = "gel", width = 3, magnitude = 10.0 }"#,
    )
    .unwrap();
    let first = d.electrodes.plates()[0].center;
    let v = d.program.step[0]
        .potentials(&d.electrodes, [first[0], first[1]])
        .unwrap();
    let signs: String = v
        .iter()
        .map(|v| if v.unwrap() < 0.0 { '-' } else { '+' })
        .collect();
    assert_eq!(signs, "--++++++++++++++");
}

#[test]
fn bad_operators_are_reported_at_their_key() {
    let bad = |base: &str, op: &str, needle: &str| {
        let e = load(base, op).expect_err(op);
        assert!(e.contains(needle), "expected `{needle}` in: {e}");
        assert!(e.contains("op.toml:"), "{e}");
    };
    bad(
        ARRAY,
        r#"{ kind = "north", at = 8, magnitude = 10.0 }"#,
        "`north` is a matrix operator",
    );
    bad(
        MATRIX,
        r#"{ kind = "left", at = "E22", magnitude = 10.0 }"#,
        "`left` is an array operator",
    );
    bad(
        ARRAY,
        r#"{ kind = "up", at = 1, width = 3, magnitude = 10.0 }"#,
        "past the layout's strips 1..16",
    );
    bad(
        ARRAY,
        r#"{ kind = "up", at = 17, magnitude = 10.0 }"#,
        "electrodes are numbered 1..16",
    );
    bad(
        ARRAY,
        r#"{ kind = "up", at = 8, magnitude = -10.0 }"#,
        "expected E > 0 V",
    );
    bad(
        ARRAY,
        r#"{ kind = "left", at = 16, magnitude = 10.0 }"#,
        "every electrode at the same potential",
    );
    bad(
        ARRAY,
        r#"{ kind = "up", at = 8, offset = [9, 0], magnitude = 10.0 }"#,
        "leaves the array",
    );
    bad(
        ARRAY,
        r#"{ kind = "upp", at = 8, magnitude = 10.0 }"#,
        "did you mean `up`",
    );
    bad(
        MATRIX,
        r#"{ kind = "up", at = "E22", along = "north-south", width = 2, magnitude = 10.0 }"#,
        "not both",
    );
    bad(
        MATRIX,
        r#"{ kind = "north", at = "E22", width = 2, magnitude = 10.0 }"#,
        "`width` applies to up and down",
    );
    bad(
        ARRAY,
        r#"{ kind = "up", at = 8, along = "north-south", magnitude = 10.0 }"#,
        "`along` is for matrix operators",
    );
    bad(
        ARRAY,
        r#"{ kind = "up", at = 8, offset = [0, 1], magnitude = 10.0 }"#,
        "its offset is [east, 0]",
    );
    bad(
        MATRIX,
        r#"{ kind = "north", at = "E22", along = "north-south", magnitude = 10.0 }"#,
        "`along` applies to up and down",
    );
    let uniform = ARRAY
        .replace(
            "kind = \"array\"\ncount = 16\nstrip = [4.0, 20.0]\ngap = 2.0\nheight = 15.0\ncenter = [3.0, 0.0]",
            "kind = \"uniform\"\naxis = \"z\"\ngap = 30.0",
        )
        .replace("OP", r#"{ kind = "up", at = 8, magnitude = 10.0 }"#);
    let e = pipeline::load_bytes("op.toml", uniform.as_bytes(), &[])
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("a uniform field takes"), "{e}");
    let both = ARRAY.replace(
        "operator = OP",
        "operator = { kind = \"up\", at = 8, magnitude = 10.0 }\nvoltages = { 8 = -10.0 }",
    );
    let e = pipeline::load_bytes("op.toml", both.as_bytes(), &[])
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("not both"), "{e}");
}

/// `designs/NAME.toml` and its potentials step by step.
fn shipped_patterns(name: &str) -> Vec<Vec<Option<f64>>> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("designs")
        .join(format!("{name}.toml"));
    let d = pipeline::load_file(&path, &[]).unwrap().design;
    d.program
        .step
        .iter()
        .map(|s| s.potentials(&d.electrodes, d.gel_plan_center()).unwrap())
        .collect()
}

/// Potentials from a list of (electrode keys at −10 V) with +10 V on the rest, as the designs
/// listed them before they named operators.
fn listed(design: &Design, cathodes: &[&str]) -> Vec<Option<f64>> {
    let n = design.electrodes.plates().len();
    let mut v = vec![Some(10.0); n];
    for c in cathodes {
        v[design.electrodes.index_of(c).unwrap()] = Some(-10.0);
    }
    v
}

#[test]
fn shipped_operator_steps_are_the_voltages_they_replaced() {
    let base = |name: &str| {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("designs")
            .join(format!("{name}.toml"));
        design::load_file(&path, &[]).unwrap().design
    };
    let beam = base("beam-turnover");
    assert_eq!(
        shipped_patterns("beam-turnover"),
        [
            listed(&beam, &["7", "8", "9"]),
            listed(&beam, &["8", "9", "10"])
        ]
    );
    let star = base("starfish-turnover");
    assert_eq!(
        shipped_patterns("starfish-turnover"),
        [
            listed(&star, &["E21", "E32", "E43"]),
            listed(&star, &["E12", "E23", "E34"])
        ]
    );
    let curl = base("curl-m2");
    let left: Vec<String> = (1..=9).map(|k| k.to_string()).collect();
    let left: Vec<&str> = left.iter().map(String::as_str).collect();
    let p = shipped_patterns("curl-m2");
    assert_eq!(p[0], listed(&curl, &left[..8]));
    assert_eq!(p[1], listed(&curl, &left[..9]));
    let raise = base("starfish-raise");
    let all: Vec<String> = raise
        .electrodes
        .plates()
        .iter()
        .map(|p| p.label.clone())
        .collect();
    let except =
        |e: &str| -> Vec<&str> { all.iter().map(String::as_str).filter(|l| *l != e).collect() };
    let p = shipped_patterns("starfish-raise");
    assert_eq!(p[0], listed(&raise, &except("E23")));
    assert_eq!(p[1], listed(&raise, &except("E43")));
    assert_eq!(p[2], listed(&raise, &["E33"]));
    assert_eq!(p[3], listed(&raise, &except("E33")));
    for w in ["width-4", "width-6", "width-8", "width-10"] {
        assert_eq!(
            shipped_patterns(w),
            [listed(&base(w), &["7", "8", "9"])],
            "{w}"
        );
    }
}

#[test]
fn symbols_are_one_uniform_step_each() {
    let text = |program: &str| {
        format!(
            "name = \"s\"\n[gel]\noutline = {{ kind = \"rectangle\", length = 21.0, width = 4.0 }}\n\
             thickness = {{ kind = \"uniform\", value = 1.0 }}\n\
             fixture = {{ kind = \"clamp\", end = \"-x\", length = 5.0 }}\n\
             placement = {{ on = \"held\", origin = [5.5, 0.0, 0.0], x_axis = \"+x\", normal = \"+z\" }}\n\
             [electrodes]\nkind = \"uniform\"\naxis = \"z\"\ngap = 40.0\n{program}"
        )
    };
    let ok = text("[program]\nsymbols = \"0110\"\ninterval = 20.0\ncurrent_density = 0.1\n");
    let d = pipeline::load_bytes("s.toml", ok.as_bytes(), &[])
        .unwrap()
        .design;
    let steps: Vec<(f64, f64)> = d
        .program
        .step
        .iter()
        .map(|s| (s.current_density.unwrap(), s.duration))
        .collect();
    assert_eq!(
        steps,
        [(0.1, 20.0), (-0.1, 20.0), (-0.1, 20.0), (0.1, 20.0)]
    );
    // A --set on the string re-expands it.
    let ov = [Override::parse("program.symbols=\"10\"").unwrap()];
    let d = pipeline::load_bytes("s.toml", ok.as_bytes(), &ov)
        .unwrap()
        .design;
    assert_eq!(d.program.step.len(), 2);
    assert_eq!(d.program.step[0].current_density, Some(-0.1));
    let bad = |program: &str, needle: &str| {
        let e = pipeline::load_bytes("s.toml", text(program).as_bytes(), &[])
            .err()
            .unwrap_or_else(|| panic!("accepted {program}"))
            .to_string();
        assert!(e.contains(needle), "expected `{needle}` in: {e}");
        assert!(e.contains("s.toml:"), "{e}");
    };
    bad(
        "[program]\nsymbols = \"01x0\"\ninterval = 20.0\ncurrent_density = 0.1\n",
        "symbol 3 is `x`",
    );
    bad(
        "[program]\nsymbols = \"0101\"\ncurrent_density = 0.1\n",
        "needs program.interval",
    );
    bad(
        "[program]\nsymbols = \"0101\"\ninterval = 20.0\n",
        "needs its magnitude",
    );
    bad(
        "[program]\nsymbols = \"01\"\ninterval = 20.0\ncurrent_density = 0.1\n\
         [[program.step]]\ncurrent_density = 0.1\nduration = 1.0\n",
        "not both",
    );
    bad(
        "[program]\ninterval = 20.0\n[[program.step]]\ncurrent_density = 0.1\nduration = 1.0\n",
        "goes with program.symbols",
    );
    // A polarity string drives a uniform field only.
    let array = ARRAY.replace(
        "[[program.step]]\noperator = OP\nduration = 10.0\n",
        "[program]\nsymbols = \"01\"\ninterval = 10.0\ncurrent_density = 0.1\n",
    );
    let e = pipeline::load_bytes("s.toml", array.as_bytes(), &[])
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("drives a uniform field"), "{e}");
}

#[test]
fn an_operator_at_the_gel_follows_it_and_every_switch_is_listed() {
    // beam-turnover with both operators placed at the gel, the second shifted one strip
    // right: the beam lies under strip 8, so it is placed as the design's fixed 8 and 9, and
    // the run is the same to the bit.
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("designs/beam-turnover.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let gel = text
        .replace(
            r#"operator = { kind = "up", at = 8, width = 3, magnitude = 10.0 }"#,
            r#"operator = { kind = "up", at = "gel", width = 3, magnitude = 10.0 }"#,
        )
        .replace(
            r#"operator = { kind = "up", at = 9, width = 3, magnitude = 10.0 }"#,
            r#"operator = { kind = "up", at = "gel", offset = [1, 0], width = 3, magnitude = 10.0 }"#,
        );
    assert_ne!(gel, text, "test setup: the operators were not replaced");
    // 80 s: the switch at 70 s and ten seconds on the shifted operator.
    let ov = [Override::parse("simulate.duration=80").unwrap()];
    let run = |t: &str| {
        let l = pipeline::load_bytes("beam.toml", t.as_bytes(), &ov).unwrap();
        gelcad::sim::simulate(&l, None, &gelcad::sim::Silent).unwrap()
    };
    let (fixed, follows) = (run(&text), run(&gel));
    assert_eq!(fixed.series, follows.series);
    assert_eq!(follows.switches.len(), 1, "{:?}", follows.switches);
    let s = &follows.switches[0];
    assert!((s.time - 70.0).abs() < 1e-9, "{s:?}");
    assert_eq!((s.from, s.to), (0, Some(1)));
    assert_eq!(s.cause, "duration");
    assert_eq!(s.placed_at.as_deref(), Some("9"));
    assert_eq!(fixed.switches[0].placed_at, None);
    // An operator at the gel needs a gel on the floor.
    let held = ARRAY
        .replace(
            "placement = { on = \"floor\", center = [0.0, 0.0] }",
            "fixture = { kind = \"clamp\", end = \"-x\", length = 5.0 }\nplacement = { on = \"held\", origin = [0.0, 0.0, 5.0] }",
        )
        .replace("OP", r#"{ kind = "up", at = "gel", magnitude = 10.0 }"#);
    let e = pipeline::load_bytes("op.toml", held.as_bytes(), &[])
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("needs gel.placement on = \"floor\""), "{e}");
}

#[test]
fn the_exported_schedule_replays_the_closed_loop_run() {
    // curl-m2 switches on events (tip angle, wrap angle): its schedule, played open-loop as
    // timed steps with the listed voltages, gives the same run.
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("designs/curl-m2.toml");
    let loaded = pipeline::load_file(&path, &[]).unwrap();
    let run = gelcad::sim::simulate(&loaded, None, &gelcad::sim::Silent).unwrap();
    let end = *run.times.last().unwrap();
    let rows = gelcad::control::schedule(&loaded.design, &run.switches, end).unwrap();
    assert_eq!(rows.len(), run.switches.len() + 1, "{rows:?}");
    assert_eq!(rows[0].start, 0.0);
    assert_eq!(rows.last().unwrap().end, end);
    for w in rows.windows(2) {
        assert_eq!(w[0].end, w[1].start);
    }
    assert!(
        rows[0].cause.starts_with("tip_angle ≥ 1.57"),
        "{}",
        rows[0].cause
    );
    let labels: Vec<String> = loaded
        .design
        .electrodes
        .plates()
        .iter()
        .map(|p| p.label.clone())
        .collect();
    let mut open = loaded.clone();
    open.design.program.repeat = 1;
    open.design.program.step = rows
        .iter()
        .map(|r| {
            let gelcad::control::Drive::Potentials(v) = &r.drive else {
                panic!("curl-m2 drives potentials: {r:?}")
            };
            let mut step = loaded.design.program.step[0].clone();
            step.operator = None;
            step.until = None;
            step.duration = r.end - r.start;
            step.default = design::Level::Volts(0.0);
            step.voltages = labels
                .iter()
                .zip(v)
                .map(|(l, x)| (l.clone(), x.unwrap()))
                .collect();
            step
        })
        .collect();
    let replay = gelcad::sim::simulate(&open, None, &gelcad::sim::Silent).unwrap();
    for name in ["tip_angle", "wrap_angle", "tip_x"] {
        let (a, b) = (
            run.final_values[name].as_f64().unwrap(),
            replay.final_values[name].as_f64().unwrap(),
        );
        assert!(
            (a - b).abs() < 1e-6 * a.abs().max(1.0),
            "{name}: {a} closed-loop, {b} replayed"
        );
    }
}

#[test]
fn export_program_writes_the_schedule_as_csv() {
    let dir = tempfile::tempdir().unwrap();
    let design = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("designs/letter-c.toml");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_gelcad"))
        .args([
            "export-program",
            design.to_str().unwrap(),
            "--out",
            "p/c.csv",
            "-q",
        ])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let csv = std::fs::read_to_string(dir.path().join("p/c.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(
        lines[0],
        "start_s,end_s,step,label,cause,waveform,current_density"
    );
    // letter-c is the string 11000011 at 80 s, 0.10 mA/mm²; 1 = the −axis plate anodic.
    assert_eq!(lines[1], "0,80,0,symbol 1 = 1,duration,,-0.1");
    assert_eq!(lines[3], "160,240,2,symbol 3 = 0,duration,,0.1");
    assert_eq!(lines.len(), 9);
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_gelcad"))
        .args([
            "export-program",
            design.to_str().unwrap(),
            "--out",
            "p",
            "-q",
        ])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("is a folder"));
}

#[test]
fn starfish_raise_raises_the_ray_each_operator_names() {
    // docs/physics.md §6.3: +10 V on V23 with the rest at −10 V (a `down` operator at E23)
    // raises the ray under it (north), +10 V on V43 the opposite (south) one. Criterion: the
    // north tip ends the first 30 s more than 3 mm above the south one, and over the next 30 s
    // the south tip rises by more than 2 mm while the north one sinks (measured 7.6 / 0.5 mm at
    // 30 s, 6.3 / 4.4 mm at 60 s).
    use gelcad::scorecard::measure::extreme_height_at;
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("designs/starfish-raise.toml");
    let ov = [Override::parse("simulate.duration=60").unwrap()];
    let l = pipeline::load_file(&path, &ov).unwrap();
    let r = gelcad::sim::simulate(&l, None, &gelcad::sim::Silent).unwrap();
    let tip = |dir: [f64; 2], t: f64| extreme_height_at(&r, dir, t).unwrap();
    let (north, south) = ([0.0, 1.0], [0.0, -1.0]);
    let (n30, s30, n60, s60) = (
        tip(north, 30.0),
        tip(south, 30.0),
        tip(north, 60.0),
        tip(south, 60.0),
    );
    assert!(n30 - s30 > 3.0, "30 s: north {n30:.2}, south {s30:.2} mm");
    assert!(s60 - s30 > 2.0, "south tip {s30:.2} → {s60:.2} mm");
    assert!(n60 < n30, "north tip {n30:.2} → {n60:.2} mm");
}
