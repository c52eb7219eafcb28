//! `gelcad field`: probe CSV on stdout, figure and grid CSV in --out, exit codes for bad input.

use std::process::{Command, Output};

fn gelcad(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gelcad"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("gelcad runs")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The probe row (x, y, z, φ, ix, iy, iz) 3 mm under E11 of starfish-checkerboard's 4 × 4
/// matrix, with `--set` overrides.
fn checkerboard_probe(sets: &[&str]) -> Vec<f64> {
    probe_row("designs/starfish-checkerboard.toml", "-22.5,22.5,12", sets)
}

/// `gelcad field designs/starfish-checkerboard.toml ARGS…`, which must be bad input: exit 2
/// and nothing on stdout. Returns stderr.
fn checkerboard_bad_input(args: &[&str]) -> String {
    let mut all = vec!["field", "designs/starfish-checkerboard.toml"];
    all.extend_from_slice(args);
    let o = gelcad(&all);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    assert!(stdout(&o).is_empty(), "{args:?}: {}", stdout(&o));
    stderr(&o)
}

/// `gelcad field DESIGN --probe POINT` with `--set` overrides: the one probe row (x, y, z, φ,
/// ix, iy, iz); the run must succeed.
fn probe_row(design: &str, point: &str, sets: &[&str]) -> Vec<f64> {
    let mut args = vec!["field", design, "--probe", point];
    for s in sets {
        args.push("--set");
        args.push(s);
    }
    let o = gelcad(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    stdout(&o)
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|c| c.parse().unwrap())
        .collect()
}

/// Reference: the galvanostat sets i directly: 0.1 mA/mm² with the +y plate the anode flows
/// toward −y (docs/physics.md §2.1, design beam-uniform), exact to rounding.
#[test]
fn probe_uniform_field() {
    let o = gelcad(&[
        "field",
        "designs/beam-uniform.toml",
        "--probe",
        "0,0,0; 1,2,3",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines[0], "x,y,z,phi,ix,iy,iz");
    assert_eq!(lines.len(), 3);
    let row: Vec<f64> = lines[2].split(',').map(|c| c.parse().unwrap()).collect();
    assert_eq!(&row[..3], &[1.0, 2.0, 3.0]);
    assert!(
        (row[5] + 0.1).abs() < 1e-12 && row[4] == 0.0 && row[6] == 0.0,
        "{row:?}"
    );
}

/// Reference: under an anode of the checkerboard the potential is positive and the current
/// leaves the electrode downward (docs/physics.md §2.1: current flows from anode to cathode).
#[test]
fn probe_matrix_under_anode_and_bad_points() {
    // E11 (+10 V) is centred at (−22.5, 22.5, 15).
    let o = gelcad(&[
        "field",
        "designs/starfish-checkerboard.toml",
        "--probe",
        "-22.5,22.5,12",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    let row: Vec<f64> = out
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|c| c.parse().unwrap())
        .collect();
    assert!(row[3] > 1.0 && row[6] < 0.0, "{row:?}");

    let inside = checkerboard_bad_input(&["--probe", "-22.5,22.5,15"]);
    assert!(inside.contains("is inside electrode E11"), "{inside}");

    // A point beyond any tank is bad input, not a "singular system" failed run (exit 1) with a
    // 300-digit coordinate in the message.
    let far = checkerboard_bad_input(&["--probe", "0,0,1;1e300,0,0"]);
    assert!(
        far.contains("--probe: point 2 `1e300,0,0`") && far.contains("within ±10000 mm"),
        "{far}"
    );

    let syntax = checkerboard_bad_input(&["--probe", "1,2"]);
    assert!(syntax.contains("--probe: point 1 `1,2`"), "{syntax}");

    let step = checkerboard_bad_input(&["--step", "9", "--probe", "0,0,0"]);
    assert!(
        step.contains("--step 9: the program has 1 step(s)"),
        "{step}"
    );

    // Neither --out nor --probe.
    checkerboard_bad_input(&[]);
}

/// The figure and grid are written to --out, and the same design gives the same bytes.
#[test]
fn out_writes_deterministic_figure_and_grid() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    for d in [&a, &b] {
        let o = gelcad(&[
            "field",
            "designs/starfish-checkerboard.toml",
            "--out",
            d.to_str().unwrap(),
            "-q",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    for name in ["field-step1.png", "field-step1.csv"] {
        let (x, y) = (
            std::fs::read(a.join(name)).unwrap(),
            std::fs::read(b.join(name)).unwrap(),
        );
        assert!(!x.is_empty());
        assert_eq!(x, y, "{name} differs between runs");
    }
    let csv = std::fs::read_to_string(a.join("field-step1.csv")).unwrap();
    assert!(csv.starts_with("u,v,x,y,z,phi,ix,iy,iz\n"));
    assert!(!csv.to_lowercase().contains("nan"));
}

/// `[field] patch_size` reaches the 3-D solver: halving the patches moves the current density
/// 3 mm under E11 (reference: the default 5 mm run; the two discretisations differ by a few
/// per cent there, VALIDATION.md, so a change above 1e-3 relative shows the key took effect,
/// and below 20 % that both are the same field). `spacing` stays the 2-D contour spacing and
/// leaves the 3-D field unchanged to the last byte. A patch larger than the plates is bad
/// input: exit 2 naming the key.
#[test]
fn patch_size_sets_the_3d_discretisation() {
    let probe = checkerboard_probe;
    // A matrix takes the macro basis unless a patch option is set; the patches' own default
    // is the edge wrap.
    let base = probe(&["field.basis=edge-wrap"]);
    let fine = probe(&["field.patch_size=2.5"]);
    let rel = (fine[6] - base[6]).abs() / base[6].abs();
    assert!(rel > 1e-3 && rel < 0.2, "iz {} vs {}", fine[6], base[6]);
    assert_eq!(
        probe(&["field.basis=edge-wrap", "field.spacing=0.05"]),
        base
    );

    let bad = checkerboard_bad_input(&["--set", "field.patch_size=12.0", "--probe", "0,0,0"]);
    assert!(
        bad.contains("`field.patch_size`: a 12 mm patch is larger than every electrode plate"),
        "{bad}"
    );
}

/// `field.basis` reaches the 3-D solver: a matrix takes the macro basis by default, the same
/// bytes as `basis = "macro"` spelled out; the edge-wrap patches move the probe 3 mm below an
/// electrode by more than 1e-4 relative (two discretisations of one field, VALIDATION.md "3-D
/// macro basis") and by less than 5 %.
#[test]
fn basis_key_selects_the_3d_basis() {
    let probe = checkerboard_probe;
    let base = probe(&["field.basis=edge-wrap"]);
    let macro_basis = probe(&[]);
    assert_eq!(probe(&["field.basis=macro"]), macro_basis);
    let rel = (macro_basis[6] - base[6]).abs() / base[6].abs();
    assert!(
        rel > 1e-4 && rel < 0.05,
        "iz {} vs {}",
        macro_basis[6],
        base[6]
    );
}

/// The `[field]` keys and bases that were removed with their modes (least-squares
/// collocation, the plate-corner cut-off and rim reach, p-refinement; the edge-profile,
/// uniform and point-charge bases): a design file that still has one is bad input, exit 2
/// with the file, line and column of the key (or value), nothing on stdout.
#[test]
fn removed_field_keys_are_unknown() {
    let base = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("designs/starfish-checkerboard.toml"),
    )
    .unwrap();
    assert!(!base.contains("[field]"), "the design has a [field] table");
    let dir = tempfile::tempdir().unwrap();
    let line = base.lines().count() + 3;
    for (entry, expected) in [
        ("collocation = \"square\"", "unknown key `collocation`"),
        ("corner_cutoff = 0.0", "unknown key `corner_cutoff`"),
        ("rim_corner_reach = 0.09", "unknown key `rim_corner_reach`"),
        ("patch_order = 0", "unknown key `patch_order`"),
        ("basis = \"edge-profile\"", "unknown value `edge-profile`"),
        ("basis = \"uniform\"", "unknown value `uniform`"),
        ("basis = \"points\"", "unknown value `points`"),
    ] {
        let path = dir.path().join("old.toml");
        std::fs::write(&path, format!("{base}\n[field]\n{entry}\n")).unwrap();
        let o = gelcad(&["field", path.to_str().unwrap(), "--probe", "0,0,0"]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{entry}: {err}");
        assert!(stdout(&o).is_empty(), "{entry}: {}", stdout(&o));
        let at = format!("old.toml:{line}:");
        assert!(
            err.contains(&at) && err.contains(expected),
            "{entry}: {err}"
        );
    }
}

/// `field.cylinder_points` reaches the cylinder's discretisation: 1 mm from the anemone's rod
/// (4 V) the probe moves by more than 1e-4 relative between 24 and 48 points round (two
/// meshes of the same rod, VALIDATION.md "3-D cylinder electrodes": both within ~1 % on the
/// side) and by less than 5 %; the default written out gives the same bytes.
#[test]
fn cylinder_points_sets_the_rod_discretisation() {
    let probe = |sets: &[&str]| probe_row("designs/sea-anemone.toml", "3.5,0,5", sets);
    let base = probe(&[]);
    assert_eq!(probe(&["field.cylinder_points=24"]), base);
    let fine = probe(&["field.cylinder_points=48"]);
    let rel = (fine[3] - base[3]).abs() / base[3].abs();
    assert!(rel > 1e-4 && rel < 0.05, "φ {} vs {}", fine[3], base[3]);
}
