//! Bad design input: every case must be rejected with the file, line, column, the offending
//! key and what was expected (issue [foundation] item 3).

use gelcad::design::{self, Override};
use gelcad::pipeline;

/// A valid fixed-ended strip; each test breaks one thing in it.
const BASE: &str = r#"name = "strip"

[material]
preset = "pamps"

[gel]
outline = { kind = "rectangle", length = 21.0, width = 5.0 }
thickness = { kind = "uniform", value = 1.0 }
fixture = { kind = "clamp", end = "-x", length = 5.0 }
placement = { on = "held", origin = [5.5, 0.0, 0.0], x_axis = "+x", normal = "+y" }

[electrodes]
kind = "uniform"
axis = "y"
gap = 30.0

[[program.step]]
current_density = 0.1
duration = 60.0
"#;

const FLOOR: &str = r#"name = "floor"

[gel]
outline = { kind = "rectangle", length = 16.0, width = 4.0 }
thickness = { kind = "uniform", value = 1.0 }
placement = { on = "floor", center = [0.0, 0.0] }

[electrodes]
kind = "array"
count = 16
strip = [4.0, 20.0]
gap = 2.0
height = 10.0

[[program.step]]
voltages = { 8 = -10.0 }
duration = 70.0
"#;

fn replaced(base: &str, from: &str, to: &str) -> String {
    assert!(base.contains(from), "test setup: `{from}` not in base");
    base.replacen(from, to, 1)
}

/// The rendered error for `text` with `--set` arguments.
fn error_with(text: &str, sets: &[&str]) -> String {
    let ov: Vec<Override> = sets.iter().map(|s| Override::parse(s).unwrap()).collect();
    match pipeline::load_bytes("bad.toml", text.as_bytes(), &ov) {
        Ok(_) => panic!("accepted a bad design:\n{text}"),
        Err(e) => e.to_string(),
    }
}

fn error(text: &str) -> String {
    error_with(text, &[])
}

fn assert_has(msg: &str, parts: &[&str]) {
    for p in parts {
        assert!(msg.contains(p), "expected `{p}` in:\n{msg}");
    }
}

#[test]
fn the_base_designs_are_valid() {
    pipeline::load_bytes("base.toml", BASE.as_bytes(), &[]).unwrap();
    pipeline::load_bytes("floor.toml", FLOOR.as_bytes(), &[]).unwrap();
}

#[test]
fn unknown_key_names_line_column_and_suggests() {
    let msg = error(&replaced(BASE, "length = 21.0", "lenght = 21.0"));
    assert_has(
        &msg,
        &[
            "bad.toml:7:33",
            "`gel.outline.lenght`",
            "unknown key `lenght`",
            "did you mean `length`?",
            "expected one of `length`, `width`",
        ],
    );
}

#[test]
fn unknown_section_suggests_the_nearest() {
    let msg = error(&format!("{BASE}\n[simulat]\ndt = 1.0\n"));
    assert_has(
        &msg,
        &[
            "bad.toml:21:2",
            "unknown key `simulat`",
            "did you mean `simulate`?",
        ],
    );
}

#[test]
fn wrong_type_says_what_was_expected() {
    let msg = error(&replaced(BASE, "value = 1.0", "value = \"thick\""));
    assert_has(
        &msg,
        &[
            "bad.toml:8:",
            "`gel.thickness.value`",
            "invalid type: string \"thick\"",
            "expected f64",
        ],
    );
}

#[test]
fn unknown_kind_suggests_the_nearest() {
    let msg = error(&replaced(BASE, "\"rectangle\"", "\"rectangel\""));
    assert_has(
        &msg,
        &[
            "bad.toml:7:",
            "`gel.outline.kind`",
            "unknown value `rectangel`",
            "did you mean `rectangle`?",
        ],
    );
}

#[test]
fn non_positive_thickness() {
    let msg = error(&replaced(BASE, "value = 1.0", "value = 0.0"));
    assert_has(
        &msg,
        &[
            "bad.toml:8:41",
            "`gel.thickness.value`",
            "must be > 0 mm, got 0",
        ],
    );
}

#[test]
fn cut_removing_the_whole_body() {
    let text = replaced(
        BASE,
        "thickness =",
        "cuts = [ { kind = \"rectangle\", length = 30.0, width = 10.0 } ]\nthickness =",
    );
    assert_has(
        &error(&text),
        &[
            "bad.toml:8:",
            "`gel.cuts`",
            "the cuts remove the whole body",
        ],
    );
}

#[test]
fn cut_splitting_the_body_unless_allowed() {
    let cut =
        "cuts = [ { kind = \"rectangle\", length = 1.0, width = 10.0, center = [8.0, 0.0] } ]\n";
    let text = replaced(BASE, "thickness =", &format!("{cut}thickness ="));
    assert_has(
        &error(&text),
        &[
            "`gel.cuts`",
            "split the body into 2 pieces",
            "gel.allow_pieces = true",
        ],
    );
    let allowed = replaced(
        BASE,
        "thickness =",
        &format!("{cut}allow_pieces = true\nthickness ="),
    );
    pipeline::load_bytes("ok.toml", allowed.as_bytes(), &[]).unwrap();
}

#[test]
fn fixture_longer_than_the_gel() {
    let msg = error(&replaced(BASE, "length = 5.0 }", "length = 25.0 }"));
    assert_has(
        &msg,
        &[
            "bad.toml:9:",
            "`gel.fixture.length`",
            "longer than the gel (21.000 mm",
        ],
    );
}

#[test]
fn electrodes_overlapping_each_other() {
    let text = replaced(
        FLOOR,
        "kind = \"array\"\ncount = 16\nstrip = [4.0, 20.0]\ngap = 2.0\nheight = 10.0\n",
        "kind = \"custom\"\n[[electrodes.plate]]\ncenter = [0.0, 0.0, 10.0]\nsize = [10.0, 10.0]\n\
         [[electrodes.plate]]\ncenter = [5.0, 0.0, 10.0]\nsize = [10.0, 10.0]\n",
    );
    let text = replaced(
        &text,
        "voltages = { 8 = -10.0 }",
        "voltages = { 1 = -10.0 }",
    );
    assert_has(
        &error(&text),
        &[
            "bad.toml:13:1",
            "`electrodes.plate[1]`",
            "electrode 2 overlaps electrode 1",
        ],
    );
}

#[test]
fn electrode_overlapping_the_gel() {
    let msg = error(&replaced(FLOOR, "height = 10.0", "height = 0.5"));
    assert_has(&msg, &["bad.toml:", "`electrodes`", "overlaps the gel"]);
}

#[test]
fn step_without_duration() {
    let msg = error(&replaced(BASE, "duration = 60.0\n", ""));
    assert_has(
        &msg,
        &[
            "bad.toml:17:1",
            "`program.step[0]`",
            "missing required key `duration`",
        ],
    );
}

#[test]
fn invalid_toml_syntax() {
    let msg = error(&replaced(BASE, "gap = 30.0", "gap = = 30.0"));
    assert_has(&msg, &["bad.toml:15:", "invalid TOML"]);
}

#[test]
fn invalid_utf8_names_the_position() {
    let mut bytes = BASE.as_bytes().to_vec();
    bytes.splice(2..2, [0xff, 0xfe]);
    let msg = pipeline::load_bytes("bad.toml", &bytes, &[])
        .unwrap_err()
        .to_string();
    assert_has(&msg, &["bad.toml:1:3", "not valid UTF-8"]);
}

#[test]
fn non_positive_swelling() {
    let msg = error(&replaced(
        BASE,
        "preset = \"pamps\"",
        "preset = \"pamps\"\nswelling = 0.0",
    ));
    assert_has(
        &msg,
        &[
            "bad.toml:5:12",
            "`material.swelling`",
            "swelling factor must be > 0",
        ],
    );
    // One number for three axes is one mistake, reported once (it was printed three times).
    assert_eq!(msg.matches("error:").count(), 1, "{msg}");
    let msg = error_with(BASE, &["material.swelling=[1.0, 0.0, -1.0]"]);
    assert_has(&msg, &["`material.swelling[1]`", "`material.swelling[2]`"]);
    assert_eq!(msg.matches("error:").count(), 2, "{msg}");
}

#[test]
fn voltage_on_a_missing_electrode() {
    let msg = error(&replaced(FLOOR, "{ 8 = -10.0 }", "{ 17 = -10.0 }"));
    assert_has(
        &msg,
        &[
            "bad.toml:16:",
            "`program.step[0].voltages.17`",
            "electrode 17 does not exist",
            "1..16",
        ],
    );
}

#[test]
fn kinematic_model_on_a_free_gel() {
    let msg = error(&format!("{FLOOR}\n[simulate]\nmodel = \"kinematic\"\n"));
    assert_has(
        &msg,
        &[
            "`simulate.model`",
            "needs a clamped gel",
            "model = \"lattice\"",
        ],
    );
}

#[test]
fn override_errors_name_the_argument() {
    let msg = error_with(BASE, &["simulate.dt=-1"]);
    assert_has(
        &msg,
        &[
            "bad.toml: --set simulate.dt=-1",
            "`simulate.dt`",
            "must be > 0 s",
        ],
    );
    let msg = error_with(BASE, &["simulate.dtt=1"]);
    assert_has(&msg, &["--set simulate.dtt=1", "did you mean `dt`?"]);
}

#[test]
fn override_syntax_errors() {
    let err = Override::parse("simulate.dt").unwrap_err();
    assert!(err.contains("expected dotted.path=value"), "{err}");
    let err = Override::parse("name=[1,").unwrap_err();
    assert!(err.contains("not valid TOML"), "{err}");
    // Mistyped paths were read as some other path and accepted (exit 0): `simulate..dt=1`
    // set simulate.dt, `program.step[0.duration=3` set step 0's duration, `simulate.=1`
    // replaced the whole [simulate] table.
    for (arg, expected) in [
        ("simulate..dt=1", "an empty segment"),
        ("simulate.=1", "an empty segment"),
        (".dt=1", "an empty segment"),
        ("program.step[0.duration=3", "`step[0` has an unclosed `[`"),
        (
            "program.step[].duration=3",
            "`[]` in `step[]` is not an array index",
        ),
        (
            "program.step[-1].duration=3",
            "`[-1]` in `step[-1]` is not an array index",
        ),
        ("program.step[0]x=3", "goes on after its `]`"),
        ("program.step0].duration=3", "a `]` without its `[`"),
        ("[0].duration=3", "no key before its `[`"),
    ] {
        let err = Override::parse(arg).unwrap_err();
        assert!(err.contains(&format!("--set {arg}: ")), "{err}");
        assert!(err.contains(expected), "{arg}: {err}");
    }
    for ok in [
        "program.step[1].duration=3",
        "program.step.1.duration=3",
        "a[0][1]=2",
    ] {
        Override::parse(ok).unwrap_or_else(|e| panic!("{ok}: {e}"));
    }
}

#[test]
fn both_current_density_and_voltage() {
    let msg = error(&replaced(
        BASE,
        "current_density = 0.1",
        "current_density = 0.1\nvoltage = 5.0",
    ));
    assert_has(
        &msg,
        &["bad.toml:19:", "`program.step[0].voltage`", "not both"],
    );
}

#[test]
fn ditches_cutting_through_the_plate() {
    let wave = "thickness = { kind = \"wave\", mean = 0.3, top = { axis = \"x\", ditches = 4, \
                ditch_depth = 0.2, ridge_height = 0.2, ditch_radius = 0.8, ridge_radius = 2.1 }, \
                bottom = { axis = \"x\", ditches = 4, ditch_depth = 0.2, ridge_height = 0.2, \
                ditch_radius = 0.8, ridge_radius = 2.1 } }";
    let msg = error(&replaced(
        BASE,
        "thickness = { kind = \"uniform\", value = 1.0 }",
        wave,
    ));
    assert_has(&msg, &["`gel.thickness`", "cut through the 0.3 mm plate"]);
}

#[test]
fn wave_radii_too_large_for_the_period() {
    let wave = "thickness = { kind = \"wave\", mean = 0.8, top = { axis = \"x\", ditches = 12, \
                ditch_depth = 0.2, ridge_height = 0.2, ditch_radius = 0.8, ridge_radius = 2.1 } }";
    let msg = error(&replaced(
        BASE,
        "thickness = { kind = \"uniform\", value = 1.0 }",
        wave,
    ));
    assert_has(
        &msg,
        &[
            "`gel.thickness`",
            "too large for ditches",
            "the arcs overlap",
        ],
    );
}

#[test]
fn star_with_outer_radius_inside_inner() {
    let star = "outline = { kind = \"star\", rays = 5, outer_radius = 4.0, inner_radius = 5.0, root_width = 3.0 }";
    let msg = error(&replaced(
        FLOOR,
        "outline = { kind = \"rectangle\", length = 16.0, width = 4.0 }",
        star,
    ));
    assert_has(
        &msg,
        &[
            "`gel.outline.outer_radius`",
            "must be larger than inner_radius = 5 mm",
        ],
    );
}

/// Poisson's ratio below the lattice's own 1/4 cannot be reached by adding a volume term.
#[test]
fn poisson_ratio_out_of_range() {
    let msg = error(&replaced(
        BASE,
        "preset = \"pamps\"",
        "preset = \"pamps\"\npoisson_ratio = 0.2",
    ));
    assert_has(
        &msg,
        &[
            "bad.toml:5:17",
            "`material.poisson_ratio`",
            "must be between 0.25 and 0.495",
        ],
    );
}

#[test]
fn until_on_an_unknown_observable() {
    let msg = error(&replaced(
        BASE,
        "duration = 60.0",
        "duration = 60.0\nuntil = { observable = \"tip_w\", above = 6.0 }",
    ));
    assert_has(
        &msg,
        &[
            "`program.step[0].until.observable`",
            "unknown observable `tip_w`",
            "tip_y",
        ],
    );
    // `above = nan` was accepted and never fired: the step ran to its end (exit 0).
    let msg = error(&replaced(
        BASE,
        "duration = 60.0",
        "duration = 60.0\nuntil = { observable = \"tip_y\", above = nan }",
    ));
    assert_has(
        &msg,
        &[
            "bad.toml:20:",
            "`program.step[0].until.above`",
            "must be a finite number, got NaN",
        ],
    );
    let msg = error_with(
        BASE,
        &["program.step[0].until={ observable = \"tip_y\", below = -inf }"],
    );
    assert_has(
        &msg,
        &["`program.step[0].until.below`", "must be a finite number"],
    );
}

#[test]
fn self_intersecting_polygon() {
    let bowtie = "outline = { kind = \"polygon\", points = [[0.0, 0.0], [10.0, 5.0], [10.0, 0.0], [0.0, 5.0]] }";
    let msg = error(&replaced(
        FLOOR,
        "outline = { kind = \"rectangle\", length = 16.0, width = 4.0 }",
        bowtie,
    ));
    assert_has(
        &msg,
        &[
            "bad.toml:4:",
            "`gel.outline.points`",
            "edges cross each other",
        ],
    );
}

#[test]
fn several_problems_are_reported_together() {
    let text = replaced(BASE, "value = 1.0", "value = -1.0");
    let text = replaced(&text, "gap = 30.0", "gap = -3.0");
    let msg = error(&text);
    assert_has(&msg, &["`gel.thickness.value`", "`electrodes.gap`"]);
}

#[test]
fn overrides_are_recorded() {
    let ov = vec![Override::parse("material.adsorption=2.4e-2").unwrap()];
    let loaded = pipeline::load_bytes("ok.toml", BASE.as_bytes(), &ov).unwrap();
    assert_eq!(loaded.material.adsorption, 2.4e-2);
    assert_eq!(
        loaded.overrides,
        vec!["material.adsorption=2.4e-2".to_string()]
    );
}

#[test]
fn sizes_beyond_any_tank_are_rejected_not_computed() {
    let msg = error(&replaced(BASE, "length = 21.0", "length = 1e9"));
    assert_has(&msg, &["`gel.outline.length`", "larger than any tank"]);
    // A 1e300 mm thick gel passed check and ran (the lattice then blamed simulate.dt).
    let msg = error(&replaced(BASE, "value = 1.0", "value = 1e300"));
    assert_has(
        &msg,
        &[
            "bad.toml:8:",
            "`gel.thickness.value`",
            "larger than any tank",
        ],
    );
    let msg = error_with(
        BASE,
        &["gel.thickness={ kind = \"taper\", axis = \"x\", from = 1.0, to = 2e4 }"],
    );
    assert_has(&msg, &["`gel.thickness.to`", "larger than any tank"]);
    let star = "outline = { kind = \"star\", rays = 4000000000, outer_radius = 4.0, inner_radius = 1.0, root_width = 1.0 }";
    let msg = error(&replaced(
        FLOOR,
        "outline = { kind = \"rectangle\", length = 16.0, width = 4.0 }",
        star,
    ));
    assert_has(
        &msg,
        &["`gel.outline.rays`", "rays must be between 3 and 64"],
    );
}

#[test]
fn sphere_obstacle_needs_a_positive_radius_and_a_2_or_3_component_centre() {
    let base = format!("{FLOOR}\n[environment]\n");
    let msg = error(&format!(
        "{base}obstacles = [ {{ kind = \"sphere\", center = [3.0, 0.0], radius = -1.0 }} ]\n"
    ));
    assert_has(
        &msg,
        &[
            "bad.toml:20:64",
            "`environment.obstacles[0].radius`",
            "must be > 0 mm, got -1",
        ],
    );
    let msg = error(&format!(
        "{base}obstacles = [ {{ kind = \"sphere\", center = [3.0], radius = 1.0 }} ]\n"
    ));
    assert_has(
        &msg,
        &[
            "bad.toml:20:",
            "`environment.obstacles[0].center`",
            "expected [x, y] (resting on the floor) or [x, y, z]",
        ],
    );
    let msg = error(&format!(
        "{base}obstacles = [ {{ kind = \"spehre\", center = [3.0, 0.0], radius = 1.0 }} ]\n"
    ));
    assert_has(&msg, &["bad.toml:20:", "did you mean `sphere`?"]);
}

/// The 4 × 4 matrix with a `[field]` section whose 3-D discretisation each test breaks.
const MATRIX: &str = r#"name = "matrix"

[gel]
outline = { kind = "rectangle", length = 16.0, width = 4.0 }
thickness = { kind = "uniform", value = 1.0 }
placement = { on = "floor", center = [0.0, 0.0] }

[electrodes]
kind = "matrix"
rows = 4
cols = 4
size = 10.0
gap = 5.0
height = 15.0

[field]
patch_size = 2.5
edge_levels = 1
rim_layers = 1
basis = "edge-wrap"

[[program.step]]
voltages = { E11 = 10.0 }
duration = 10.0
"#;

#[test]
fn field_3d_keys_are_accepted() {
    let d = pipeline::load_bytes("matrix.toml", MATRIX.as_bytes(), &[]).unwrap();
    assert_eq!(d.design.field.patch_size, Some(2.5));
    assert_eq!(d.design.field.edge_levels, Some(1));
    assert_eq!(d.design.field.rim_layers, Some(1));
}

/// MATRIX with `lines` added to its `[field]` table, on the line after `basis` (line 21).
fn matrix_field_with(lines: &str) -> String {
    replaced(
        MATRIX,
        "basis = \"edge-wrap\"",
        &format!("basis = \"edge-wrap\"\n{lines}"),
    )
}

/// The keys removed with their modes (least-squares collocation, the plate-corner cut-off and
/// its rim reach, p-refinement) are unknown keys, and the removed bases unknown values: each
/// names its line, column and key, as any unknown key does.
#[test]
fn removed_field_keys_are_unknown() {
    for key in [
        "collocation",
        "corner_cutoff",
        "rim_corner_reach",
        "patch_order",
    ] {
        let msg = error(&matrix_field_with(&format!("{key} = 1")));
        assert_has(
            &msg,
            &[
                "bad.toml:21:1",
                &format!("`field.{key}`"),
                &format!("unknown key `{key}`"),
            ],
        );
    }
    for basis in ["edge-profile", "uniform", "points"] {
        let msg = error(&replaced(MATRIX, "\"edge-wrap\"", &format!("\"{basis}\"")));
        assert_has(
            &msg,
            &[
                "bad.toml:20:9",
                "`field.basis`",
                &format!("unknown value `{basis}`"),
            ],
        );
    }
}

/// Every `[field]` bound the design checks is the solver's own (`Discretisation`'s
/// [`Bound`](gelcad::field::layout::Bound)s): at and just beyond the ends of each range, the
/// design is accepted exactly when the bound accepts the value, and refused at the key.
#[test]
fn field_bounds_are_the_solvers() {
    use gelcad::field::Discretisation as D;
    use gelcad::field::layout::Range;
    for bound in [
        D::SETBACK,
        D::PATCH_SIZE,
        D::EDGE_LEVELS,
        D::RIM_LAYERS,
        D::CYLINDER_POINTS,
        D::CYLINDER_SETBACK,
        D::CYLINDER_LEVELS,
    ] {
        let values: Vec<f64> = match bound.range {
            Range::Positive => vec![-1.0, 0.0, 2.5],
            Range::AtLeast(lo) => vec![lo - 0.01, lo],
            Range::Within(lo, hi) => vec![lo - 0.01, lo, hi, hi + 0.01],
            Range::Count(min, max) => {
                let (min, max) = (f64::from(min), f64::from(max));
                [min - 1.0, min, max, max + 1.0]
                    .into_iter()
                    .filter(|v| *v >= 0.0)
                    .collect()
            }
        };
        for v in values {
            let set = format!("field.{}={v}", bound.key);
            let ov = [Override::parse(&set).unwrap()];
            let loaded = pipeline::load_bytes("matrix.toml", MATRIX.as_bytes(), &ov);
            match (bound.violation(v), loaded) {
                (None, Ok(_)) => {}
                (Some(_), Err(e)) => {
                    assert_has(&e.to_string(), &[&format!("`field.{}`", bound.key)])
                }
                (why, Ok(_)) => panic!("{set}: accepted, the solver says {why:?}"),
                (None, Err(e)) => panic!("{set}: refused, the solver accepts it: {e}"),
            }
        }
    }
}

/// `field.cylinder_points`, `field.cylinder_setback`, `field.cylinder_levels`: parsed, and a
/// value outside the solver's bounds names its line, column and key.
#[test]
fn field_cylinder_discretisation_is_checked() {
    let with = matrix_field_with;
    let d = pipeline::load_bytes(
        "matrix.toml",
        with("cylinder_points = 48\ncylinder_setback = 0.5\ncylinder_levels = 3").as_bytes(),
        &[],
    )
    .unwrap();
    assert_eq!(d.design.field.cylinder_points, Some(48));
    assert_eq!(d.design.field.cylinder_setback, Some(0.5));
    assert_eq!(d.design.field.cylinder_levels, Some(3));
    assert_has(
        &error(&with("cylinder_points = 4")),
        &[
            "bad.toml:21:",
            "`field.cylinder_points`",
            "between 8 and 512, got 4",
        ],
    );
    assert_has(
        &error(&with("cylinder_setback = 0.0")),
        &["bad.toml:21:", "`field.cylinder_setback`", "got 0"],
    );
    assert_has(
        &error(&with("cylinder_levels = 9")),
        &[
            "bad.toml:21:",
            "`field.cylinder_levels`",
            "between 0 and 5, got 9",
        ],
    );
    assert_has(
        &error(&with("cylinder_points = 2.5")),
        &["bad.toml:21:", "`field.cylinder_points`"],
    );
}

/// A patch larger than the 10 mm plates, levels beyond the bound, a basis that does not exist
/// and a discretisation too fine for the dense solver: each names its line, column and key.
#[test]
fn field_3d_discretisation_is_bounded() {
    let msg = error(&replaced(MATRIX, "patch_size = 2.5", "patch_size = 12.0"));
    assert_has(
        &msg,
        &[
            "bad.toml:17:14",
            "`field.patch_size`",
            "larger than every electrode plate (largest side 10 mm)",
        ],
    );
    let msg = error(&replaced(MATRIX, "patch_size = 2.5", "patch_size = -1.0"));
    assert_has(&msg, &["bad.toml:17:14", "must be > 0 mm, got -1"]);
    let msg = error(&replaced(MATRIX, "edge_levels = 1", "edge_levels = 9"));
    assert_has(
        &msg,
        &[
            "bad.toml:18:15",
            "`field.edge_levels`",
            "edge_levels must be between 0 and 4, got 9",
        ],
    );
    let msg = error(&replaced(MATRIX, "rim_layers = 1", "rim_layers = 5"));
    assert_has(
        &msg,
        &[
            "bad.toml:19:14",
            "rim_layers must be between 0 and 4, got 5",
        ],
    );
    let msg = error(&replaced(MATRIX, "\"edge-wrap\"", "\"wrap\""));
    assert_has(
        &msg,
        &[
            "bad.toml:20:9",
            "`field.basis`",
            "unknown value `wrap`",
            "`macro`, `edge-wrap`",
        ],
    );
    // 0.5 mm patches with one edge level: 22 × 22 per face plus the rims, 1,056 per plate.
    let msg = error(&replaced(MATRIX, "patch_size = 2.5", "patch_size = 0.5"));
    assert_has(
        &msg,
        &[
            "bad.toml:17:14",
            "give 16896 unknowns",
            "more than the 3-D solver accepts (6000)",
        ],
    );
    // 1e-9 mm: counting the patches ran `gelcad check` out of memory (killed, exit 137).
    let msg = error(&replaced(MATRIX, "patch_size = 2.5", "patch_size = 1e-9"));
    assert_has(
        &msg,
        &[
            "bad.toml:17:14",
            "`field.patch_size`",
            "give at least 1.6e21 unknowns",
            "use larger patches",
        ],
    );
}

/// The sea anemone's cylinder electrode (designs/sea-anemone.toml) with one field changed.
fn anemone(from: &str, to: &str) -> String {
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("designs/sea-anemone.toml"),
    )
    .unwrap();
    replaced(&text, from, to)
}

#[test]
fn cylinder_electrode_of_zero_radius_or_height() {
    let msg = error(&anemone("radius = 2.5", "radius = 0.0"));
    assert_has(
        &msg,
        &[
            "bad.toml:",
            "`electrodes.cylinder[0].radius`",
            "must be > 0",
        ],
    );
    let msg = error(&anemone("height = 10.0", "height = 0.0"));
    assert_has(
        &msg,
        &[
            "bad.toml:",
            "`electrodes.cylinder[0].height`",
            "must be > 0",
        ],
    );
}

#[test]
fn cylinder_electrode_overlapping_a_plate_or_below_the_floor() {
    // Plate 1 stands at x = −32 mm (0.2 mm thick): a rod of radius 2.5 at x = −30 cuts it.
    let msg = error(&anemone(
        "base = [0.0, 0.0, 0.0]",
        "base = [-30.0, 0.0, 0.0]",
    ));
    assert_has(
        &msg,
        &[
            "bad.toml:",
            "`electrodes.cylinder[0]`",
            "electrode 3 overlaps electrode 1",
        ],
    );
    let msg = error(&anemone(
        "base = [0.0, 0.0, 0.0]",
        "base = [0.0, 0.0, -1.0]",
    ));
    assert_has(
        &msg,
        &["`electrodes.cylinder[0].base[2]`", "at or above the floor"],
    );
}

#[test]
fn cylinder_beside_a_plate_corner_is_not_an_overlap() {
    // The rod's bounding box reaches into plate 1's (x −32 ± 0.1, y ±20, z 0–25) but the rod,
    // 2.5 mm about (−29.9, 22.2), stays 2.98 mm from the plate's corner edge (x −31.9, y 20).
    let text = anemone("base = [0.0, 0.0, 0.0]", "base = [-29.9, 22.2, 0.0]");
    pipeline::load_bytes("ok.toml", text.as_bytes(), &[]).unwrap();
}

#[test]
fn zero_or_negative_duration_is_one_plain_error() {
    for bad in ["0.0", "-1.0"] {
        let msg = error(&replaced(
            BASE,
            "duration = 60.0",
            &format!("duration = {bad}"),
        ));
        assert_has(
            &msg,
            &[
                "bad.toml:19:12",
                "`program.step[0].duration`",
                "must be > 0 s",
            ],
        );
        assert_eq!(
            msg.matches("error:").count(),
            1,
            "one error, not two:\n{msg}"
        );
        assert!(
            !msg.contains("0.0000000"),
            "no f64::MIN_POSITIVE spelled out:\n{msg}"
        );
    }
    let msg = error_with(BASE, &["simulate.duration=0"]);
    assert_has(&msg, &["`simulate.duration`", "must be > 0 s"]);
    assert!(!msg.contains("0.0000000"), "{msg}");
}

#[test]
fn steps_snapshots_and_links_that_would_never_end_are_rejected() {
    // Without simulate.duration the program's 60 s count: 6e301 steps would run forever.
    let msg = error_with(BASE, &["simulate.dt=1e-300"]);
    assert_has(
        &msg,
        &["`simulate.dt`", "more than 1e8", "increase simulate.dt"],
    );
    let msg = error_with(BASE, &["simulate.dt=1e-7"]);
    assert_has(&msg, &["`simulate.dt`", "6e8 steps"]);
    // A step longer than any run took no step at all and wrote a one-sample result.
    let msg = error_with(BASE, &["simulate.dt=1e300"]);
    assert_has(&msg, &["`simulate.dt`", "longer than the 2600000 s"]);
    let msg = error_with(BASE, &["simulate.snapshot_interval=1e-300"]);
    assert_has(
        &msg,
        &[
            "`simulate.snapshot_interval`",
            "more than 1e8",
            "increase simulate.snapshot_interval",
        ],
    );
    // 1e-300 mm links overflowed the link vector (a panic).
    let msg = error_with(BASE, &["simulate.link_length=1e-300"]);
    assert_has(
        &msg,
        &[
            "`simulate.link_length`",
            "16.000 mm free length",
            "increase simulate.link_length",
        ],
    );
    for ok in [
        "simulate.dt=0.01",
        "simulate.snapshot_interval=0.5",
        "simulate.link_length=0.01",
    ] {
        let ov = [Override::parse(ok).unwrap()];
        pipeline::load_bytes("ok.toml", BASE.as_bytes(), &ov)
            .unwrap_or_else(|e| panic!("{ok}: {e}"));
    }
}

#[test]
fn field_2d_spacing_is_bounded() {
    // 1e-9 mm: the 2-D solver aborted allocating its contour points (exit 134).
    let msg = error_with(FLOOR, &["field.spacing=1e-9"]);
    assert_has(
        &msg,
        &[
            "`field.spacing`",
            "more than the 2-D solver accepts (20000)",
            "use a larger spacing",
        ],
    );
    let ov = [Override::parse("field.spacing=0.05").unwrap()];
    pipeline::load_bytes("ok.toml", FLOOR.as_bytes(), &ov).unwrap();
}

#[test]
fn unitless_bounds_have_no_stray_space() {
    // "must be ≥ 0 , got -1" for the unitless keys.
    let msg = error_with(BASE, &["environment.gravity_scale=-1"]);
    assert_has(&msg, &["`environment.gravity_scale`: must be ≥ 0, got -1"]);
    let msg = error_with(BASE, &["field.setback=0"]);
    assert_has(&msg, &["`field.setback`: must be > 0, got 0"]);
    let msg = error_with(BASE, &["simulate.dt=0"]);
    assert_has(&msg, &["must be > 0 s, got 0"]);
}

/// `field.basis = "macro"`: accepted on plates; with a patch option (it has no patches) or a
/// cylinder electrode (it is built from isolated plates) refused, naming the line, column and
/// key.
#[test]
fn field_macro_basis_is_checked() {
    let plain = replaced(MATRIX, "patch_size = 2.5\n", "");
    let plain = replaced(&plain, "edge_levels = 1\n", "");
    let plain = replaced(&plain, "rim_layers = 1\n", "");
    let macro_basis = replaced(&plain, "basis = \"edge-wrap\"", "basis = \"macro\"");
    let d = pipeline::load_bytes("matrix.toml", macro_basis.as_bytes(), &[]).unwrap();
    assert_eq!(d.design.field.basis, Some(design::FieldBasis::Macro));
    let with_patch = replaced(MATRIX, "basis = \"edge-wrap\"", "basis = \"macro\"");
    assert_has(
        &error(&with_patch),
        &[
            "bad.toml:17:",
            "`field.patch_size`",
            "basis = \"macro\"` has none",
        ],
    );
    let anemone = std::fs::read_to_string("designs/sea-anemone.toml").unwrap();
    let msg = error_with(&anemone, &["field.basis=macro"]);
    assert_has(&msg, &["`field.basis`", "takes plates only", "cylinder"]);
}

#[test]
fn extreme_numbers_are_printed_readably() {
    // `{}` spelled 1e300 out in 301 digits ("got 1000…000"); every message now prints numbers
    // beyond 1e6 or below 1e-4 in exponent form, through one helper (gelcad::num::num).
    let cases: &[(&str, &[&str])] = &[
        (
            "gel.thickness.value=1e300",
            &["1e300 mm is larger than any tank"],
        ),
        ("gel.thickness.value=-1e300", &["got -1e300"]),
        ("gel.outline.width=1e-300", &[]),
        (
            "gel.placement.origin=[1e300, 0.0, 0.0]",
            &["1e300 mm is outside any tank"],
        ),
        ("material.adsorption=1e300", &["got 1e300"]),
        ("material.dissociation=1e300", &["got 1e300"]),
        ("material.curvature_normalisation=-1e300", &["got -1e300"]),
        ("material.swelling=-1e300", &["got -1e300"]),
        ("material.swelling=1e300", &["got 1e300"]),
        ("simulate.dt=1e-300", &["at dt = 1e-300 s"]),
        ("simulate.link_length=1e300", &[]),
        ("electrodes.gap=1e300", &[]),
        ("program.step[0].duration=-1e300", &["got -1e300"]),
        ("program.repeat=1e300", &["floating point `1e300`"]),
        ("mold.wall=-1e300", &["got -1e300"]),
    ];
    // The lattice's resolution (BASE is kinematic; the mold's is in tests/mold.rs).
    let lattice: &[(&str, &[&str])] = &[("simulate.resolution=1e-300", &["now 1e-300 mm"])];
    let all = cases
        .iter()
        .map(|c| (BASE, c))
        .chain(lattice.iter().map(|c| (FLOOR, c)));
    for (base, (set, parts)) in all {
        let msg = error_with(base, &[set]);
        let longest = msg
            .split(|c: char| !c.is_ascii_digit())
            .map(str::len)
            .max()
            .unwrap_or(0);
        assert!(longest < 20, "{set}: a {longest}-digit number in:\n{msg}");
        assert_has(&msg, parts);
    }
}

#[test]
fn implausible_currents_voltages_gravity_and_viscosity_are_rejected() {
    // No upper bound: 1e6 mA/mm², 1e5 V, 1e9 mm/s² and 1e9 Pa·s loaded and ran.
    let msg = error(&replaced(
        BASE,
        "current_density = 0.1",
        "current_density = 100.0",
    ));
    assert_has(
        &msg,
        &[
            "bad.toml:18:19",
            "`program.step[0].current_density`: must be within ±10 mA/mm²",
            "got 100",
        ],
    );
    let msg = error(&replaced(FLOOR, "8 = -10.0", "8 = -5000.0"));
    assert_has(
        &msg,
        &[
            "bad.toml:16:18",
            "`program.step[0].voltages.8`: must be within ±1000 V",
            "electrolyses",
        ],
    );
    let uniform_voltage = replaced(BASE, "current_density = 0.1", "voltage = 2000.0");
    assert_has(
        &error(&uniform_voltage),
        &["`program.step[0].voltage`: must be within ±1000 V"],
    );
    for (set, expected) in [
        (
            "environment.gravity=1e9",
            "`environment.gravity`: must be at most 1e6 mm/s² (about 100 g",
        ),
        (
            "environment.gravity_scale=1000",
            "`environment.gravity_scale`: must be at most 100 (times Earth's gravity",
        ),
        (
            "solution.viscosity=1e9",
            "`solution.viscosity`: must be at most 1000 Pa·s (a million times water's",
        ),
        (
            "program.step[0].default=-2000",
            "`program.step[0].default`: must be within ±1000 V",
        ),
    ] {
        let base = if set.contains("default") { FLOOR } else { BASE };
        assert_has(&error_with(base, &[set]), &[expected]);
    }
    // The bounds leave every value the book uses, and 32× it (a calibration's widest map).
    pipeline::load_bytes(
        "ok.toml",
        BASE.as_bytes(),
        &[
            Override::parse("environment.gravity=313920").unwrap(),
            Override::parse("solution.viscosity=0.03").unwrap(),
            Override::parse("program.step[0].current_density=4.8").unwrap(),
        ],
    )
    .unwrap();
}

#[test]
fn a_resolution_finer_than_explicit_layers_support_is_refused_at_the_key() {
    // geometry::mesh::finest_resolution: cells at most 1.5 times taller than wide; on the
    // 1 mm floor strip two layers support 0.667 mm, and 0.5 mm was measured to move the
    // centre height the wrong way (docs/VALIDATION.md "Lattice stable range").
    let msg = error_with(FLOOR, &["simulate.resolution=0.5", "simulate.layers=2"]);
    for want in [
        "bad.toml",
        "`simulate.resolution`",
        "finer than simulate.layers = 2",
        "0.667 mm",
        "set it to at least 3",
    ] {
        assert!(msg.contains(want), "missing {want:?} in:\n{msg}");
    }
    // Without an explicit layer count the layers follow the resolution and the design loads.
    let ov = [Override::parse("simulate.resolution=0.5").unwrap()];
    let loaded = pipeline::load_bytes("ok.toml", FLOOR.as_bytes(), &ov).expect("loads");
    let scene = gelcad::body::lattice::Scene::new(&loaded).expect("scene");
    assert_eq!(scene.mesh.layers, 3);
}

#[test]
fn scatter_sizes_and_models_are_checked() {
    // simulate.scatter: relative standard deviations 0–0.3, and the lattice model only.
    let msg = error_with(
        FLOOR,
        &["simulate.scatter={ thickness = 0.5, modulus = 0.0, seed = 1 }"],
    );
    assert!(msg.contains("`simulate.scatter.thickness`"), "{msg}");
    assert!(msg.contains("between 0 and 0.3"), "{msg}");
    let msg = error_with(BASE, &["simulate.scatter={ thickness = 0.05, seed = 1 }"]);
    assert!(msg.contains("`simulate.scatter`"), "{msg}");
    assert!(msg.contains("kinematic model"), "{msg}");
}

#[test]
fn saturation_reference_modulus_and_active_term_are_checked() {
    // material.saturation (α_max), material.absorption_capacity (q_cap) and
    // material.reference_modulus must be positive (and finite); material.active names one of
    // the two active terms.
    for (set, key, want) in [
        ("material.saturation=-0.5", "`material.saturation`", "> 0"),
        (
            "material.absorption_capacity=0.0",
            "`material.absorption_capacity`",
            "> 0 mC/mm²",
        ),
        (
            "material.absorption_capacity=-3.0",
            "`material.absorption_capacity`",
            "> 0 mC/mm²",
        ),
        (
            "material.absorption_capacity=inf",
            "`material.absorption_capacity`",
            "finite",
        ),
        (
            "material.reference_modulus=0.0",
            "`material.reference_modulus`",
            "> 0",
        ),
        ("material.active=\"torque\"", "material.active", "stress"),
    ] {
        let msg = error_with(BASE, &[set]);
        assert!(msg.contains(key), "{set}: {msg}");
        assert!(msg.contains(want), "{set}: {msg}");
    }
}

#[test]
fn unknown_linear_solver_names_the_key_and_the_choices() {
    let msg = error(&format!(
        "{FLOOR}\n[simulate]\nlinear_solver = \"sparce\"\n"
    ));
    assert_has(
        &msg,
        &[
            "`simulate.linear_solver`",
            "unknown value `sparce`",
            "did you mean `sparse`?",
            "expected one of `auto`, `envelope`, `sparse`",
        ],
    );
}

#[test]
fn krylov_iterations_out_of_range_names_the_key_and_the_bound() {
    // Above the bound: refused with the key, its line and the bound.
    let msg = error(&format!("{FLOOR}\n[simulate]\nkrylov_iterations = 65\n"));
    assert_has(
        &msg,
        &[
            "`simulate.krylov_iterations`",
            "must be at most 64",
            "got 65",
            "a fresh factorisation is cheaper",
        ],
    );
    // Negative: not an unsigned count, refused by the parser at the value.
    let msg = error(&format!("{FLOOR}\n[simulate]\nkrylov_iterations = -1\n"));
    assert_has(
        &msg,
        &[
            "`simulate.krylov_iterations`",
            "invalid value: integer `-1`",
        ],
    );
}

#[test]
fn desorption_ratio_out_of_range_names_the_key_and_the_bounds() {
    for bad in ["1.5", "-0.1"] {
        let msg = error(&format!("{FLOOR}\n[material]\ndesorption_ratio = {bad}\n"));
        assert_has(
            &msg,
            &[
                "`material.desorption_ratio`",
                "must be between 0 and 1",
                &format!("got {bad}"),
            ],
        );
    }
}
