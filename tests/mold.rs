//! Molds: cavity volumes against independent integrals, radii measured on the produced mesh,
//! mesh validity (ours and admesh's), determinism, manufacturability checks, bad input, and the
//! committed `molds/` folder being up to date.

use std::path::{Path, PathBuf};
use std::process::Command;

use gelcad::design::{LoadedDesign, MoldKind, Override};
use gelcad::geometry::GelShape;
use gelcad::mold::{self, MoldBuildOptions, MoldError, MoldSet, Status};

fn load(path: &str, set: &[&str]) -> LoadedDesign {
    let ov: Vec<Override> = set.iter().map(|s| Override::parse(s).unwrap()).collect();
    gelcad::pipeline::load_file(Path::new(path), &ov).unwrap()
}

fn inline(toml: &str) -> LoadedDesign {
    gelcad::pipeline::load_bytes("<test>", toml.as_bytes(), &[]).unwrap()
}

/// The design error of a design the mold stage cannot make: refused as it loads, at the key.
fn load_error(path: &str, set: &[&str]) -> String {
    let ov: Vec<Override> = set.iter().map(|s| Override::parse(s).unwrap()).collect();
    gelcad::pipeline::load_file(Path::new(path), &ov)
        .unwrap_err()
        .to_string()
}

fn build(l: &LoadedDesign, kind: Option<MoldKind>) -> MoldSet {
    mold::build(
        l,
        &MoldBuildOptions {
            kind,
            ..Default::default()
        },
    )
    .unwrap()
}

/// A plate with the given outline, thickness and material lines.
fn plate(outline: &str, thickness: &str, material: &str) -> String {
    format!(
        r#"
name = "test-plate"
[material]
preset = "pamps"
{material}
[gel]
outline = {outline}
thickness = {thickness}
placement = {{ on = "floor", center = [0.0, 0.0] }}
[electrodes]
kind = "uniform"
axis = "y"
gap = 30.0
[[program.step]]
current_density = 0.1
duration = 1.0
"#
    )
}

fn check(set: &MoldSet, name: &str) -> gelcad::mold::Check {
    set.checks
        .iter()
        .find(|c| c.name == name)
        .unwrap_or_else(|| panic!("no check {name}"))
        .clone()
}

#[test]
fn box_cavity_volume_and_size_are_analytic_for_every_kind() {
    // 10 x 6 x 1.2 mm box, swelling per axis [1.4, 1.2, 1.6]: the cavity is
    // (10/1.4) x (6/1.2) x (1.2/1.6) mm, volume 72 / (1.4 * 1.2 * 1.6) mm³ (analytic).
    let l = inline(&plate(
        r#"{ kind = "rectangle", length = 10.0, width = 6.0 }"#,
        r#"{ kind = "uniform", value = 1.2 }"#,
        "swelling = [1.4, 1.2, 1.6]",
    ));
    let expected = 72.0 / (1.4 * 1.2 * 1.6);
    for kind in [MoldKind::Spacer, MoldKind::Open, MoldKind::TwoPart] {
        let set = build(&l, Some(kind));
        let v = set.cavity.check.volume;
        assert!(
            (v - expected).abs() < 1e-4 * expected,
            "{kind:?}: {v} vs {expected}"
        );
        let b = set.cavity.mesh.bounds();
        let size = [0, 1, 2].map(|k| b.max[k] - b.min[k]);
        for (got, want) in size.iter().zip([10.0 / 1.4, 6.0 / 1.2, 1.2 / 1.6]) {
            assert!((got - want).abs() < 1e-5, "{kind:?}: size {size:?}");
        }
        assert_eq!(check(&set, "volume.cavity").status, Status::Passed);
        // The block is the cavity's plan grown by the wall (3 mm) on every side.
        assert!((set.block_max[0] - set.block_min[0] - (10.0 / 1.4 + 6.0)).abs() < 1e-9);
    }
}

#[test]
fn wave_plate_cavities_hold_the_gel_volume_over_the_swelling() {
    // Reference: the gel volume by a fine midpoint rule on the geometry (0.005 mm cells;
    // the square outline is grid-aligned, so only the thickness is sampled), divided by 1.4³.
    for name in ["wave-plate-b", "wave-plate-c", "wave-plate-d"] {
        let l = load(&format!("designs/{name}.toml"), &[]);
        let shape = GelShape::from_gel(&l.design.gel).unwrap();
        let expected = shape.volume(0.005) / 1.4f64.powi(3);
        let set = build(&l, None);
        let v = set.cavity.check.volume;
        let rel = (v - expected) / expected;
        assert!(
            rel.abs() < 0.005,
            "{name}: cavity {v} vs {expected} ({rel:+e})"
        );
        // The library's own expected value (a 1-D Gauss–Legendre integral) agrees too.
        assert!(((set.expected_cavity_volume - expected) / expected).abs() < 1e-4);
    }
}

/// Least-squares circle through points (Kåsa fit): the radius.
fn circle_radius(pts: &[(f64, f64)]) -> f64 {
    // Solve for x² + z² + D x + E z + F = 0 by normal equations.
    let mut m = [[0.0f64; 3]; 3];
    let mut r = [0.0f64; 3];
    for &(x, z) in pts {
        let row = [x, z, 1.0];
        let rhs = -(x * x + z * z);
        for i in 0..3 {
            for j in 0..3 {
                m[i][j] += row[i] * row[j];
            }
            r[i] += row[i] * rhs;
        }
    }
    // Cramer's rule.
    let det = |a: [[f64; 3]; 3]| {
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
            - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    };
    let d = det(m);
    let solve = |k: usize| {
        let mut a = m;
        for i in 0..3 {
            a[i][k] = r[i];
        }
        det(a) / d
    };
    let (dd, ee, ff) = (solve(0), solve(1), solve(2));
    (0.25 * (dd * dd + ee * ee) - ff).sqrt()
}

#[test]
fn wave_plate_c_cavity_has_the_ditch_and_ridge_radii_at_mold_scale() {
    // docs/physics.md §5.1 (b)/(c): ditch radius 0.8 mm, ridge radius 2.1 mm, swollen; at mold scale
    // (swelling 1.4, isotropic) 0.5714 and 1.5 mm. Measured by fitting circles to the cavity
    // mesh's vertices along one sampling line, within each arc.
    let l = load("designs/wave-plate-c.toml", &[]);
    let set = build(&l, None);
    let shape = GelShape::from_gel(&l.design.gel).unwrap();
    let gelcad::geometry::Faces::Wave {
        top: Some(top),
        bottom: Some(bottom),
        ..
    } = &shape.faces
    else {
        panic!("plate c has two wave faces")
    };
    let mesh = &set.cavity.mesh;
    let s = 1.4;
    // Top face varies along x: take the vertices with z > 0 on the y line with most of them.
    for (face, profile, along, across, upper) in [
        ("top", top, 0usize, 1usize, true),
        ("bottom", bottom, 1, 0, false),
    ] {
        let mut lines: std::collections::BTreeMap<u32, Vec<(f64, f64)>> = Default::default();
        for v in &mesh.vertices {
            if (v[2] > 0.0) == upper {
                lines
                    .entry(v[across].to_bits())
                    .or_default()
                    .push((f64::from(v[along]), f64::from(v[2])));
            }
        }
        let mut line = lines.into_values().max_by_key(|l| l.len()).unwrap();
        line.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (wr, wd) = profile.arc_half_widths();
        let sign = if upper { 1.0 } else { -1.0 };
        let fit = |centre: f64, half: f64| {
            let pts: Vec<(f64, f64)> = line
                .iter()
                .copied()
                .filter(|(x, _)| (x - centre).abs() < 0.9 * half)
                .map(|(x, z)| (x, sign * z))
                .collect();
            // The ditch arc spans only ~0.3 mm at mold scale: 3 samples at 0.1 mm, which the
            // circle through them recovers exactly (they lie on the true arc).
            assert!(
                pts.len() >= 3,
                "{face}: only {} points on the arc",
                pts.len()
            );
            circle_radius(&pts)
        };
        for k in 0..4 {
            let ditch = (profile.start + (k as f64 + 0.5) * profile.period) / s;
            let r = fit(ditch, wd / s);
            assert!(
                (r - 0.8 / s).abs() < 0.01 * 0.8 / s,
                "{face} ditch {k}: radius {r}"
            );
        }
        for k in 1..4 {
            let ridge = (profile.start + k as f64 * profile.period) / s;
            let r = fit(ridge, wr / s);
            assert!(
                (r - 2.1 / s).abs() < 0.01 * 2.1 / s,
                "{face} ridge {k}: radius {r}"
            );
        }
    }
    // The tool check reports the mold's concave radius (the gel's ridge) and passes at 0.5 mm.
    for face in ["top", "bottom"] {
        let c = check(&set, &format!("tool_radius.{face}_face"));
        assert_eq!(c.status, Status::Passed);
        assert!((c.largest_tool.unwrap() - 1.5).abs() < 1e-9, "{c:?}");
    }
}

#[test]
fn anisotropic_swelling_radius_matches_the_measured_curvature() {
    // Thickness swelling 2.0, plan 1.4: the mold's concave radius is the smallest radius of
    // curvature of the shrunk ridge arc, measured here by finite differences of the profile.
    let l = load(
        "designs/wave-plate-b.toml",
        &["material.swelling=[1.4, 1.4, 2.0]"],
    );
    let set = build(&l, None);
    let shape = GelShape::from_gel(&l.design.gel).unwrap();
    let gelcad::geometry::Faces::Wave { top: Some(p), .. } = &shape.faces else {
        panic!("plate b has a wave top face")
    };
    let (wr, _) = p.arc_half_widths();
    let (sa, sz) = (1.4, 2.0);
    let z = |u: f64| p.offset(u * sa) / sz;
    let h = 1e-4;
    let mut min_r = f64::INFINITY;
    let n = 400;
    for i in 1..n {
        let u = (i as f64 / n as f64) * 0.999 * wr / sa;
        let (d1, d2) = (
            (z(u + h) - z(u - h)) / (2.0 * h),
            (z(u + h) - 2.0 * z(u) + z(u - h)) / (h * h),
        );
        let r = (1.0 + d1 * d1).powf(1.5) / d2.abs();
        min_r = min_r.min(r);
    }
    let c = check(&set, "tool_radius.top_face");
    let got = c.largest_tool.unwrap();
    assert!(
        (got - min_r).abs() < 0.002 * min_r,
        "reported {got}, measured {min_r}"
    );
}

#[test]
fn a_tool_larger_than_the_ridge_radius_fails_the_check_and_names_where() {
    let l = load("designs/wave-plate-c.toml", &["mold.tool_radius=1.6"]);
    let set = build(&l, None);
    let c = check(&set, "tool_radius.top_face");
    assert_eq!(c.status, Status::Failed);
    assert!((c.largest_tool.unwrap() - 1.5).abs() < 1e-9);
    assert!(
        c.locations[0].contains("ridge tops of the gel's top face at x = -6.500"),
        "{:?}",
        c.locations
    );
    // Not strict: everything is written, mold.json says what failed.
    let dir = tempfile::tempdir().unwrap();
    let report = mold::write(&set, dir.path(), false).unwrap();
    assert!(!report.passed);
    assert!(report.failed.contains(&"tool_radius.top_face".to_string()));
    assert!(dir.path().join("lower.stl").exists());
    // Strict: only mold.json.
    let dir = tempfile::tempdir().unwrap();
    let err = mold::write(&set, dir.path(), true).unwrap_err();
    assert!(matches!(err, MoldError::Strict { .. }), "{err}");
    assert!(err.to_string().contains("tool_radius.top_face"), "{err}");
    assert_eq!(names(dir.path()), vec!["mold.json"]);
}

#[test]
fn thin_walls_and_coarse_printers_are_reported() {
    // A 1.5 mm wall leaves 0.45 mm beside the pin holes (< 1 mm).
    let l = load("designs/wave-plate-c.toml", &["mold.wall=1.5"]);
    let c = check(&build(&l, None), "wall.min_thickness");
    assert_eq!(c.status, Status::Failed);
    assert!(
        c.locations
            .iter()
            .any(|l| l.starts_with("pin hole to block side")),
        "{:?}",
        c.locations
    );
    let l = load("designs/wave-plate-c.toml", &[]);
    assert_eq!(
        check(&build(&l, None), "wall.min_thickness").status,
        Status::Passed
    );
    // Ditch depth 0.2 / 1.4 = 0.143 mm is below a 0.25 mm printer.
    let l = load(
        "designs/wave-plate-c.toml",
        &["mold.printer_resolution=0.25"],
    );
    let c = check(&build(&l, None), "printer.resolution");
    assert_eq!(c.status, Status::Failed);
    assert!(
        c.locations
            .iter()
            .any(|l| l.starts_with("top ditch depth: 0.143")),
        "{:?}",
        c.locations
    );
    let l = load(
        "designs/wave-plate-c.toml",
        &["mold.printer_resolution=0.05"],
    );
    assert_eq!(
        check(&build(&l, None), "printer.resolution").status,
        Status::Passed
    );
}

#[test]
fn outline_corners_warn_with_the_radius_left_behind() {
    // A ball end mill cannot cut the square's convex corners: four warnings, radius 0.
    let l = load("designs/wave-plate-c.toml", &[]);
    let c = check(&build(&l, None), "tool_radius.outline_corners");
    assert_eq!(c.status, Status::Warning);
    assert_eq!(c.value, Some(0.0));
    assert!(c.message.starts_with("4 convex corners"), "{}", c.message);
}

#[test]
fn every_design_gives_valid_solids_with_the_right_volume() {
    for path in designs() {
        let l = load(path.to_str().unwrap(), &[]);
        let set = build(&l, None);
        for p in set.parts.iter().chain([&set.cavity]) {
            assert!(
                p.check.ok(),
                "{}: {}: {:?}",
                path.display(),
                p.name,
                p.check.problems
            );
            assert_eq!(p.check.shells, 1, "{}: {}", path.display(), p.name);
        }
        assert_eq!(
            check(&set, "volume.cavity").status,
            Status::Passed,
            "{}",
            path.display()
        );
    }
}

#[test]
fn the_checker_catches_a_broken_part() {
    let l = load("designs/wave-plate-c.toml", &[]);
    let set = build(&l, None);
    let good = &set.parts[0].mesh;
    assert!(mold::check(good).ok());
    let mut flipped = good.clone();
    flipped.triangles[100].swap(1, 2);
    assert!(!mold::check(&flipped).ok());
    let mut holed = good.clone();
    holed.triangles.remove(7);
    assert!(
        mold::check(&holed)
            .problems
            .iter()
            .any(|p| p.contains("not closed"))
    );
}

#[test]
fn same_design_same_bytes() {
    let l = load("designs/wave-plate-c.toml", &[]);
    let (a, _) = mold::artifacts(&build(&l, None), false);
    let (b, _) = mold::artifacts(&build(&l, None), false);
    let names: Vec<&str> = a.names().collect();
    assert_eq!(names, b.names().collect::<Vec<_>>());
    for n in names {
        assert!(a.get(n) == b.get(n), "{n} differs between two builds");
    }
}

#[test]
fn two_part_mold_of_wave_plate_c_passes_admesh() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x");
    let status = Command::new(env!("CARGO_BIN_EXE_gelcad"))
        .args(["mold", "designs/wave-plate-c.toml", "--out"])
        .arg(&out)
        .arg("--quiet")
        .status()
        .unwrap();
    assert!(status.success());
    assert_eq!(
        names(&out),
        vec!["cavity.stl", "lower.stl", "mold.json", "upper.stl"]
    );
    for f in ["lower.stl", "upper.stl", "cavity.stl"] {
        admesh_clean(&out.join(f));
    }
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("mold.json")).unwrap()).unwrap();
    assert_eq!(json["kind"], "two-part");
    assert!(json["cavity"]["relative_error"].as_f64().unwrap().abs() < 0.005);
}

#[test]
fn every_design_passes_admesh() {
    for path in designs() {
        let l = load(path.to_str().unwrap(), &[]);
        let set = build(&l, None);
        let dir = tempfile::tempdir().unwrap();
        mold::write(&set, dir.path(), false).unwrap();
        for p in set.parts.iter().chain([&set.cavity]) {
            admesh_clean(&dir.path().join(&p.file));
        }
    }
}

/// Runs admesh on `stl` and asserts it found nothing to repair. admesh prints its statistics
/// as "Label : value" lines; every count of a defect or repair must be 0 and the part count 1.
fn admesh_clean(stl: &Path) {
    let out = match Command::new("admesh").arg(stl).output() {
        Ok(o) => o,
        Err(e) => panic!(
            "admesh is required for this test ({e}); install it: apt-get install -y admesh \
             (.ci/run installs it)"
        ),
    };
    let text = String::from_utf8_lossy(&out.stdout);
    let value = |label: &str| -> i64 {
        let line = text
            .lines()
            .find(|l| l.trim_start().starts_with(label))
            .unwrap_or_else(|| {
                panic!("admesh printed no '{label}' for {}:\n{text}", stl.display())
            });
        // "Number of parts       :     1        Volume   :  770.4" → first number after ':'.
        let after = line.split(':').nth(1).unwrap();
        after.split_whitespace().next().unwrap().parse().unwrap()
    };
    for label in [
        "Degenerate facets",
        "Edges fixed",
        "Facets removed",
        "Facets added",
        "Facets reversed",
        "Backwards edges",
        "Normals fixed",
        "Facets with 1 disconnected edge",
        "Facets with 2 disconnected edges",
        "Facets with 3 disconnected edges",
        "Total disconnected facets",
    ] {
        assert_eq!(
            value(label),
            0,
            "admesh {label} for {}:\n{text}",
            stl.display()
        );
    }
    assert_eq!(value("Number of parts"), 1, "{}:\n{text}", stl.display());
}

fn names(dir: &Path) -> Vec<String> {
    let mut n: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    n.sort();
    n
}

fn designs() -> Vec<PathBuf> {
    let mut d: Vec<PathBuf> = std::fs::read_dir("designs")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    d.sort();
    d
}

#[test]
fn swelling_at_or_below_zero_is_rejected_when_the_design_loads() {
    for s in ["0.0", "-1.4", "[1.4, 0.0, 1.4]"] {
        let text = plate(
            r#"{ kind = "square", side = 13.0 }"#,
            r#"{ kind = "uniform", value = 0.8 }"#,
            &format!("swelling = {s}"),
        );
        let err = gelcad::pipeline::load_bytes("<test>", text.as_bytes(), &[]).unwrap_err();
        assert!(
            err.to_string().contains("swelling factor must be > 0"),
            "{s}: {err}"
        );
    }
}

#[test]
fn a_tool_larger_than_every_feature_is_an_error() {
    // The 4 mm beam is 2.86 mm wide at mold scale: a 1.5 mm cutter fits nowhere. The design
    // is refused as it loads (`gelcad run` simulated first and failed at the mold stage).
    let err = load_error("designs/width-4.toml", &["mold.tool_radius=1.5"]);
    assert!(err.contains("`mold.tool_radius`: "), "{err}");
    assert!(err.contains("larger than every feature"), "{err}");
    assert!(err.contains("radius only 1.429 mm"), "{err}");
}

#[test]
fn a_surface_resolution_too_fine_to_build_is_an_error_not_an_abort() {
    // 1e-9 mm asked for 74 GB of sampling lines and aborted the process (exit 134).
    let msg = load_error(
        "designs/wave-plate-c.toml",
        &["mold.surface_resolution=1e-9"],
    );
    assert!(msg.contains("mold.surface_resolution = 1e-9 mm"), "{msg}");
    assert!(msg.contains("increase mold.surface_resolution"), "{msg}");
    // The radial table of the anemone refines both axes; a 10 m plate at the default too.
    let big = plate(
        "{ kind = \"square\", side = 9000.0 }",
        "{ kind = \"table\", axis = \"radial\", points = [[0.0, 1.0], [4000.0, 2.0]] }",
        "",
    );
    let err = gelcad::pipeline::load_bytes("<test>", big.as_bytes(), &[])
        .unwrap_err()
        .to_string();
    assert!(err.contains("cells (at most 1e6)"), "{err}");
}

#[test]
fn kinds_that_cannot_cast_the_gel_are_errors() {
    let l = load("designs/wave-plate-c.toml", &[]);
    let opts = |k| MoldBuildOptions {
        kind: Some(k),
        ..Default::default()
    };
    let e = mold::build(&l, &opts(MoldKind::Spacer)).unwrap_err();
    assert!(
        e.to_string().contains("spacer frame casts flat plates"),
        "{e}"
    );
    let e = mold::build(&l, &opts(MoldKind::Open)).unwrap_err();
    assert!(
        e.to_string().contains("open mold needs one flat face"),
        "{e}"
    );
}

#[test]
fn an_unwritable_output_folder_is_an_error_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("a-file");
    std::fs::write(&file, b"x").unwrap();
    let l = load("designs/wave-plate-b.toml", &[]);
    let set = build(&l, None);
    let err = mold::write(&set, &file.join("out"), false).unwrap_err();
    assert!(
        err.to_string().contains("cannot create output folder"),
        "{err}"
    );
    assert_eq!(names(dir.path()), vec!["a-file"]);
    // The CLI says so and exits 1.
    let out = Command::new(env!("CARGO_BIN_EXE_gelcad"))
        .args(["mold", "designs/wave-plate-b.toml", "--out"])
        .arg(file.join("out"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot create output folder"));
}

#[test]
fn cli_exit_codes() {
    let dir = tempfile::tempdir().unwrap();
    let run = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_gelcad"))
            .args(args)
            .output()
            .unwrap()
    };
    let out = dir.path().join("m").to_string_lossy().into_owned();
    // Bad input: exit 2, nothing written.
    let o = run(&[
        "mold",
        "designs/width-4.toml",
        "--out",
        &out,
        "--set",
        "mold.tool_radius=1.5",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("larger than every feature"));
    assert!(!Path::new(&out).exists());
    // Strict with a failed check: exit 1, only mold.json.
    let o = run(&[
        "mold",
        "designs/wave-plate-c.toml",
        "--out",
        &out,
        "--strict",
        "--set",
        "mold.tool_radius=1.6",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--strict"));
    assert_eq!(names(Path::new(&out)), vec!["mold.json"]);
    // Kind override.
    let out2 = dir.path().join("k").to_string_lossy().into_owned();
    let o = run(&[
        "mold",
        "designs/wave-plate-a.toml",
        "--out",
        &out2,
        "--kind",
        "two-part",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        names(Path::new(&out2)),
        vec!["cavity.stl", "lower.stl", "mold.json", "upper.stl"]
    );
}

#[test]
fn committed_molds_are_up_to_date() {
    // molds/<design>/ holds exactly what `gelcad mold designs/<design>.toml --out
    // molds/<design>` writes (molds/regenerate.sh); regenerate when this fails.
    let mut stale = Vec::new();
    for path in designs() {
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let dir = Path::new("molds").join(&name);
        let l = load(&format!("designs/{name}.toml"), &[]);
        let (files, _) = mold::artifacts(&build(&l, None), false);
        let mut want: Vec<String> = files.names().map(String::from).collect();
        want.sort();
        if !dir.is_dir() || names(&dir) != want {
            stale.push(format!("{name}: files differ"));
            continue;
        }
        for f in &want {
            if std::fs::read(dir.join(f)).unwrap().as_slice() != files.get(f).unwrap() {
                stale.push(format!("{name}/{f}"));
            }
        }
    }
    assert!(
        stale.is_empty(),
        "molds/ is out of date (run molds/regenerate.sh): {stale:?}"
    );
}

#[test]
fn gelcad_run_writes_the_molds_into_mold() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let o = Command::new(env!("CARGO_BIN_EXE_gelcad"))
        .args(["run", "-q", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // The default design (cross-plate) is a flat cross: a spacer frame.
    assert_eq!(
        names(&out.join("mold")),
        vec!["cavity.stl", "mold.json", "spacer.stl"]
    );
    let run: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("run.json")).unwrap()).unwrap();
    let stage = run["stages"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["name"] == "mold")
        .unwrap();
    assert_eq!(stage["status"], "done", "{stage}");
}

#[test]
fn open_mold_turns_a_gel_with_a_flat_bottom_over() {
    // Plate (b): wave top, flat bottom. The open mold keeps the flat face up as the pour
    // surface, so the gel lies turned over: the block's top is the cavity's flat top at
    // +0.4/1.4 mm, the floor carries the gel's top face down to -(0.4 + 0.2)/1.4 mm.
    let l = load("designs/wave-plate-b.toml", &[]);
    let set = build(&l, None);
    assert_eq!(set.kind, MoldKind::Open);
    let cav = set.cavity.mesh.bounds();
    let block = set.parts[0].mesh.bounds();
    assert!((cav.max[2] - 0.4 / 1.4).abs() < 1e-6, "{cav:?}");
    assert!((cav.min[2] + 0.6 / 1.4).abs() < 1e-6, "{cav:?}");
    assert_eq!(block.max[2], cav.max[2]);
    // The flat face covers the whole outline: (13 / 1.4)² mm² of triangles at the top height.
    let m = &set.cavity.mesh;
    let flat: f64 = (0..m.triangles.len())
        .filter(|&t| m.triangles[t].iter().all(|&i| m.point(i)[2] == cav.max[2]))
        .map(|t| {
            let a = m.area_vector(t);
            0.5 * (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
        })
        .sum();
    assert!((flat - (13.0f64 / 1.4).powi(2)).abs() < 1e-4, "{flat}");
    let c = check(&set, "tool_radius.top_face");
    assert_eq!(c.status, Status::Passed);
    assert!((c.largest_tool.unwrap() - 1.5).abs() < 1e-9);
    assert!(
        set.orientation_mark.contains("turned over"),
        "{}",
        set.orientation_mark
    );
}
