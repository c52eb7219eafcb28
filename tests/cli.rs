//! The command line as a user meets it: exit codes, messages on stderr, files in the output
//! folder, and nothing half-written when something fails.

use std::path::Path;
use std::process::{Command, Output};

fn gelcad(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gelcad"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("gelcad runs")
}

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// `o` was bad input: exit 2 with `needle` in stderr, and `unwritten` (its --out) not created.
fn assert_bad_input(o: &Output, needle: &str, unwritten: &Path) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains(needle), "expected `{needle}` in: {err}");
    assert!(!unwritten.exists(), "{} was written", unwritten.display());
}

#[test]
fn every_shipped_design_passes_check() {
    let mut designs: Vec<String> = std::fs::read_dir(repo().join("designs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .map(|p| p.display().to_string())
        .collect();
    designs.sort();
    let mut args = vec!["check"];
    args.extend(designs.iter().map(String::as_str));
    let out = gelcad(&args, repo());
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert_eq!(stderr(&out).matches("ok: ").count(), designs.len());
}

#[test]
fn the_book_scenes_are_all_there() {
    // docs/physics.md §8, by exactly these names.
    let names = [
        "beam-uniform",
        "absorption-swing",
        "free-a-minus",
        "free-a-plus",
        "free-b-minus",
        "free-b-plus",
        "free-c-minus",
        "free-c-plus",
        "free-d-minus",
        "free-d-plus",
        "wave-beam-b1a",
        "wave-beam-b1c",
        "wave-plate-a",
        "wave-plate-b",
        "wave-plate-c",
        "wave-plate-d",
        "width-4",
        "width-6",
        "width-8",
        "width-10",
        "square-plate",
        "cross-plate",
        "beam-turnover",
        "starfish-turnover",
        "starfish-checkerboard",
        "starfish-raise",
        "curl-m2",
        "curl-m3",
        "sea-anemone",
        "sea-anemone-10v",
        "sea-butterfly",
    ];
    for n in names {
        let path = repo().join("designs").join(format!("{n}.toml"));
        let text = std::fs::read_to_string(&path).unwrap_or_else(|_| panic!("missing {n}"));
        assert!(
            text.starts_with(&format!("# {n}:")),
            "{n}: no source comment block"
        );
        assert!(
            text.contains("Source:") && text.contains("Chosen here"),
            "{n}: comment block"
        );
        assert!(
            text.contains(&format!("name = \"{n}\"")),
            "{n}: name differs from file"
        );
    }
}

#[test]
fn bad_input_exits_2_with_the_location_on_stderr() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "name = \"x\"\n[gel]\noutline = 3\n").unwrap();
    let out = gelcad(&["check", bad.to_str().unwrap()], dir.path());
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert!(err.contains("bad.toml:3:11"), "{err}");
    assert!(out.stdout.is_empty());
}

#[test]
fn a_missing_file_is_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let out = gelcad(&["simulate", "nope.toml", "--out", "o"], dir.path());
    assert_bad_input(&out, "nope.toml: cannot read design", &dir.path().join("o"));
}

#[test]
fn bad_set_is_bad_input_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let design = repo().join("designs/beam-uniform.toml");
    let out = gelcad(
        &[
            "run",
            design.to_str().unwrap(),
            "--out",
            "o",
            "--set",
            "simulate.dt=-1",
        ],
        dir.path(),
    );
    assert_bad_input(&out, "--set simulate.dt=-1", &dir.path().join("o"));
}

#[test]
fn usage_errors_exit_2_and_help_exits_0() {
    let dir = tempfile::tempdir().unwrap();
    assert_eq!(gelcad(&["frobnicate"], dir.path()).status.code(), Some(2));
    for verb in [
        "run",
        "check",
        "simulate",
        "mold",
        "field",
        "mesh",
        "compare",
        "sweep",
        "fit",
        "calibrate",
    ] {
        let out = gelcad(&[verb, "--help"], dir.path());
        assert_eq!(out.status.code(), Some(0), "{verb} --help");
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(text.contains("Usage: gelcad"), "{verb}: {text}");
        // Every argument and option says what it is (mold/field/sweep/fit --out, fit
        // --design and the DESIGN arguments had no text).
        let args = text
            .lines()
            .skip_while(|l| !l.starts_with("Arguments:") && !l.starts_with("Options:"))
            .map(str::trim)
            .filter(|l| l.starts_with('<') || l.starts_with('-'));
        for line in args {
            assert!(
                line.contains("  "),
                "{verb} --help: `{line}` has no description"
            );
        }
    }
}

#[test]
fn every_verb_that_reads_a_design_takes_set() {
    // `fit --design` had no --set: the one design value a fit depends on most (d, held fixed
    // by --one-point) could not be changed from the command line.
    let dir = tempfile::tempdir().unwrap();
    for verb in [
        "run",
        "check",
        "simulate",
        "mold",
        "field",
        "mesh",
        "compare",
        "sweep",
        "calibrate",
        "fit",
    ] {
        let out = gelcad(&[verb, "--help"], dir.path());
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(text.contains("--set <PATH=VALUE>"), "{verb}: {text}");
    }
    let design = repo().join("designs/beam-identify.toml");
    let fit = |set: &str, out: &str| {
        gelcad(
            &[
                "fit",
                "unused.csv",
                "--design",
                design.to_str().unwrap(),
                "--one-point",
                "x@30=12",
                "--set",
                set,
                "--out",
                out,
                "-q",
            ],
            dir.path(),
        )
    };
    let o = fit("material.dissociation=1e-3", "f");
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let snippet = std::fs::read_to_string(dir.path().join("f/material.toml")).unwrap();
    assert!(snippet.contains("dissociation = 1.0000e-3"), "{snippet}");
    let o = fit("material.dissociation=-1", "g");
    assert_bad_input(&o, "--set material.dissociation=-1", &dir.path().join("g"));
}

#[test]
fn sweep_loads_every_value_before_it_runs() {
    // A bad last value is bad input before the first value runs and before the output folder
    // is looked at: here the folder is blocked by a file too, and the value is what is named.
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("blocked"), b"").unwrap();
    let design = repo().join("designs/beam-uniform.toml");
    let d = design.to_str().unwrap();
    let args = ["sweep", d, "--param", "material.adsorption", "--values"];
    let o = gelcad(
        &[&args[..], &["0.02,-1", "--out", "blocked/sw", "-q"]].concat(),
        dir.path(),
    );
    assert_bad_input(
        &o,
        "--set material.adsorption=-1",
        &dir.path().join("blocked/sw"),
    );
}

#[test]
fn sweep_takes_array_values() {
    // --values '[1,1,1],[2,2,2]' was split at every comma: `--set material.swelling=[1`, exit 2.
    let dir = tempfile::tempdir().unwrap();
    let design = repo().join("designs/beam-uniform.toml");
    let o = gelcad(
        &[
            "sweep",
            design.to_str().unwrap(),
            "--param",
            "material.swelling",
            "--values",
            "[1.4, 1.4, 1.4],[1.2,1.2,1]",
            "--out",
            "sw",
            "-q",
        ],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let table = std::fs::read_to_string(dir.path().join("sw/sweep.csv")).unwrap();
    let labels: Vec<&str> = table
        .lines()
        .skip(1)
        .map(|l| &l[..l.find(",k").unwrap()])
        .collect();
    assert_eq!(
        labels,
        ["\"[1.4, 1.4, 1.4]\"", "\"[1.2,1.2,1]\""],
        "{table}"
    );
    for folder in [
        "material.swelling=_1.4__1.4__1.4_",
        "material.swelling=_1.2_1.2_1_",
    ] {
        assert!(
            dir.path()
                .join("sw")
                .join(folder)
                .join("result.json")
                .exists(),
            "{folder}"
        );
    }
}

#[test]
fn lattice_vtk_snapshots_follow_outputs_csv_as_documented() {
    // docs/design-format.md promised `vtk` (default false) chose the ParaView files; they come
    // with `csv` and `vtk` is not read. The docs now say so; this pins it.
    let dir = tempfile::tempdir().unwrap();
    let design = repo().join("designs/free-a-minus.toml");
    let run = |out: &str, sets: &[&str]| {
        let mut args = vec!["simulate", design.to_str().unwrap(), "--out", out, "-q"];
        args.extend(["--set", "simulate.duration=1"]);
        for s in sets {
            args.extend(["--set", s]);
        }
        let o = gelcad(&args, dir.path());
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        dir.path().join(out).join("snapshots/body.pvd").exists()
    };
    assert!(run("a", &[]));
    assert!(run("b", &["outputs.vtk=false"]));
    assert!(!run("c", &["outputs.csv=false", "outputs.vtk=true"]));
}

#[test]
fn compare_refuses_two_designs_of_one_name() {
    // The second design's results replaced the first's in OUT/<name>/ and compare.csv had two
    // rows labelled alike (exit 0).
    let dir = tempfile::tempdir().unwrap();
    let design = repo().join("designs/beam-uniform.toml");
    let d = design.to_str().unwrap();
    let o = gelcad(&["compare", d, d, "--out", "c", "-q"], dir.path());
    assert_bad_input(&o, "are both named `beam-uniform`", &dir.path().join("c"));
}

#[test]
fn unwritable_output_folder_fails_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    // A file where the output folder should be.
    std::fs::write(dir.path().join("blocked"), b"").unwrap();
    let out = gelcad(&["run", "--out", "blocked/sub", "-q"], dir.path());
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("cannot create output folder"),
        "{}",
        stderr(&out)
    );
    // Every verb that runs something checks the folder before it runs: calibrate used to run
    // its 19 simulations and fail at the end. Without -q a verb that ran would print its
    // summary or `wrote` lines, so the error must be all of stderr.
    let design = repo().join("designs/beam-uniform.toml");
    let d = design.to_str().unwrap();
    let other = repo().join("designs/beam-identify.toml");
    let verbs: [&[&str]; 6] = [
        &["simulate", d],
        &["mold", d],
        &["compare", d, other.to_str().unwrap()],
        &[
            "sweep",
            d,
            "--param",
            "material.adsorption",
            "--values",
            "0.02",
        ],
        &[
            "calibrate",
            d,
            "--param",
            "material.adsorption",
            "--observe",
            "tip_y@60=5",
        ],
        &["run", d],
    ];
    for verb in verbs {
        let args: Vec<&str> = verb
            .iter()
            .copied()
            .chain(["--out", "blocked/sub"])
            .collect();
        let out = gelcad(&args, dir.path());
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(1), "{verb:?}: {err}");
        assert!(
            err.starts_with("error: cannot create output folder") && err.lines().count() == 1,
            "{verb:?}: {err}"
        );
    }
}

#[test]
fn run_without_design_uses_the_embedded_default() {
    let dir = tempfile::tempdir().unwrap();
    let out = gelcad(&["run", "-q"], dir.path());
    let run = dir.path().join("gelcad-out/cross-plate/run.json");
    let record = std::fs::read_to_string(&run).unwrap_or_else(|_| panic!("{}", stderr(&out)));
    assert!(record.contains("<embedded cross-plate.toml>"), "{record}");
    // No temporary files are left behind.
    for e in std::fs::read_dir(run.parent().unwrap()).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.starts_with('.'), "left {name}");
    }
}

/// `result.json` with the one wall-clock field removed.
fn without_wall_seconds(text: &str) -> String {
    text.lines()
        .filter(|l| !l.trim_start().starts_with("\"wall_seconds\""))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn same_input_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    for out in ["a", "b"] {
        let o = gelcad(
            &["run", "-q", "--out", out, "--set", "simulate.duration=30"],
            dir.path(),
        );
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    }
    // Every file, including those in subfolders (the molds go into mold/).
    fn files(root: &std::path::Path, rel: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
        for e in std::fs::read_dir(root.join(rel)).unwrap() {
            let e = e.unwrap();
            let r = rel.join(e.file_name());
            if e.file_type().unwrap().is_dir() {
                files(root, &r, out);
            } else {
                out.push(r);
            }
        }
    }
    let mut names = Vec::new();
    files(&dir.path().join("a"), std::path::Path::new(""), &mut names);
    names.sort();
    assert!(names.len() >= 5, "{names:?}");
    for n in names {
        let a = std::fs::read(dir.path().join("a").join(&n)).unwrap();
        let b = std::fs::read(dir.path().join("b").join(&n)).unwrap();
        if n.as_os_str() == "result.json" {
            let (a, b) = (String::from_utf8(a).unwrap(), String::from_utf8(b).unwrap());
            assert_eq!(without_wall_seconds(&a), without_wall_seconds(&b));
        } else {
            assert!(a == b, "{n:?} differs between identical runs");
        }
    }
}

#[test]
fn simulate_records_the_model_its_reason_and_the_overrides() {
    let dir = tempfile::tempdir().unwrap();
    let design = repo().join("designs/beam-uniform.toml");
    let o = gelcad(
        &[
            "simulate",
            design.to_str().unwrap(),
            "--out",
            "o",
            "-q",
            "--set",
            "material.adsorption=2.4e-2",
        ],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = std::fs::read_to_string(dir.path().join("o/result.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["model"], "kinematic");
    assert!(v["model_reason"].as_str().unwrap().contains("clamped"));
    assert_eq!(v["overrides"][0], "material.adsorption=2.4e-2");
    let times = v["times"].as_array().unwrap();
    for key in [
        "tip_x",
        "tip_y",
        "tip_z",
        "tip_angle",
        "center_height",
        "end_to_end",
    ] {
        assert_eq!(
            v["series"][key].as_array().unwrap().len(),
            times.len(),
            "{key}"
        );
        assert!(v["final"][key].is_number(), "{key}");
    }
    assert!(v["wall_seconds"].is_number());
}

#[test]
fn mesh_writes_the_lattice_of_a_design() {
    // free-a-minus: 16 × 4 mm at the default 1 mm resolution, 2 layers → 17 × 5 columns × 2 =
    // 170 particles and 16 × 4 = 64 hexahedra (the counts the lattice builder documents).
    let dir = tempfile::tempdir().unwrap();
    let design = repo().join("designs/free-a-minus.toml");
    let out = gelcad(
        &["mesh", design.to_str().unwrap(), "--out", "m", "-q"],
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let volume = std::fs::read_to_string(dir.path().join("m/lattice.vtk")).unwrap();
    assert!(volume.contains("POINTS 170 double"), "{}", &volume[..200]);
    assert!(volume.contains("CELLS 64 576"));
    let surface = std::fs::read_to_string(dir.path().join("m/surface.vtk")).unwrap();
    assert!(surface.contains("POLYGONS 168 840"));
    // Placed in the world on the floor: the lowest particle is at z = 0.
    let lowest = volume
        .lines()
        .skip_while(|l| !l.starts_with("POINTS"))
        .skip(1)
        .take(170)
        .map(|l| l.split_whitespace().nth(2).unwrap().parse::<f64>().unwrap())
        .fold(f64::INFINITY, f64::min);
    assert!(lowest.abs() < 1e-9, "lowest particle at z = {lowest}");
}

#[test]
fn mesh_errors_exit_2_for_bad_input_and_1_for_an_unwritable_folder() {
    let dir = tempfile::tempdir().unwrap();
    let design = repo().join("designs/free-a-minus.toml");
    let d = design.to_str().unwrap();
    // Loads, but at 1 µm the lattice would be far too large: the mesher's error, exit 2.
    let bad = gelcad(
        &[
            "mesh",
            d,
            "--out",
            "m",
            "--set",
            "simulate.resolution=0.001",
        ],
        dir.path(),
    );
    assert_bad_input(&bad, "increase simulate.resolution", &dir.path().join("m"));
    // Too many layers: the message named only simulate.resolution, the one key not at fault.
    let layers = gelcad(
        &["mesh", d, "--out", "m", "--set", "simulate.layers=100000"],
        dir.path(),
    );
    assert_bad_input(
        &layers,
        "reduce simulate.layers (now 100000)",
        &dir.path().join("m"),
    );
    std::fs::write(dir.path().join("blocked"), b"").unwrap();
    let out = gelcad(&["mesh", d, "--out", "blocked/sub", "-q"], dir.path());
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(stderr(&out).contains("blocked"), "{}", stderr(&out));
}

/// `designs/beam-uniform.toml` with `extra` appended, written to `dir/bad.toml`; returns its
/// path and the line `extra` starts on.
fn beam_with(dir: &Path, extra: &str) -> (String, usize) {
    let base = std::fs::read_to_string(repo().join("designs/beam-uniform.toml")).unwrap();
    let line = base.lines().count() + 1;
    let path = dir.join("bad.toml");
    std::fs::write(&path, format!("{base}{extra}")).unwrap();
    (path.display().to_string(), line)
}

#[test]
fn a_mold_that_cannot_be_made_is_refused_before_the_simulation() {
    // `run` simulated, then failed at the mold stage with exit 1 and the simulation's files on
    // disk; `mold` said nothing of the file's line. Both now refuse the design as it loads.
    let dir = tempfile::tempdir().unwrap();
    let (d, line) = beam_with(dir.path(), "[mold]\ntool_radius = 100.0\n");
    for verb in ["run", "mold", "check"] {
        let mut args = vec![verb, d.as_str()];
        if verb != "check" {
            args.extend(["--out", "o"]);
        }
        let o = gelcad(&args, dir.path());
        assert_bad_input(
            &o,
            &format!("bad.toml:{}:15: `mold.tool_radius`", line + 1),
            &dir.path().join("o"),
        );
        assert!(
            stderr(&o).contains("use a tool of radius below"),
            "{}",
            stderr(&o)
        );
    }
    // Every other refusal of the mold stage, from --set: each names its key.
    let wave = repo().join("designs/wave-plate-c.toml");
    for (set, key) in [
        ("mold.surface_resolution=1e-6", "`mold.surface_resolution`"),
        ("mold.kind=\"spacer\"", "`mold.kind`: a spacer frame"),
        ("mold.kind=\"open\"", "`mold.kind`: an open mold"),
    ] {
        let o = gelcad(
            &["run", wave.to_str().unwrap(), "--out", "o", "--set", set],
            dir.path(),
        );
        assert_bad_input(&o, key, &dir.path().join("o"));
    }
}

#[test]
fn design_errors_of_the_chosen_model_are_found_when_the_design_loads() {
    // Each ran (or started running) and failed with exit 1: an `until` on a lattice-only
    // observable in a kinematic scene, a lattice of 1.7e8 cells, an unstable explicit step.
    let dir = tempfile::tempdir().unwrap();
    let (d, line) = beam_with(
        dir.path(),
        "[[program.step]]\nduration = 5.0\ncurrent_density = 0.0\n\
         until = { observable = \"floor_contacts\", above = 1.0 }\n",
    );
    let o = gelcad(&["run", &d, "--out", "o"], dir.path());
    assert_bad_input(
        &o,
        &format!(
            "bad.toml:{}:24: `program.step[1].until.observable`",
            line + 3
        ),
        &dir.path().join("o"),
    );
    assert!(
        stderr(&o).contains("set simulate.model = \"lattice\""),
        "{}",
        stderr(&o)
    );
    let free = repo().join("designs/free-a-minus.toml");
    let o = gelcad(
        &[
            "simulate",
            free.to_str().unwrap(),
            "--out",
            "o",
            "--set",
            "simulate.resolution=1e-3",
        ],
        dir.path(),
    );
    assert_bad_input(
        &o,
        "--set simulate.resolution=1e-3: `simulate.resolution`: the lattice would have",
        &dir.path().join("o"),
    );
    let beam = repo().join("designs/beam-uniform.toml");
    let o = gelcad(
        &[
            "simulate",
            beam.to_str().unwrap(),
            "--out",
            "o",
            "--set",
            "simulate.integrator=\"explicit\"",
            "--set",
            "material.dissociation=0.5",
            "--set",
            "simulate.dt=5",
        ],
        dir.path(),
    );
    assert_bad_input(
        &o,
        "`simulate.dt`: the explicit adsorption map is unstable",
        &dir.path().join("o"),
    );
}

#[test]
fn a_write_failing_mid_run_leaves_the_output_folder_as_it_was() {
    // A folder where series.csv goes: result.json was written before series.csv failed, and
    // stayed. Now the run's files are staged beside --out and moved in only when all are
    // written: --out holds what it held, and no temporary is left next to it.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    std::fs::create_dir_all(out.join("series.csv")).unwrap();
    std::fs::write(out.join("result.json"), b"old").unwrap();
    let design = repo().join("designs/beam-uniform.toml");
    for verb in ["simulate", "run"] {
        let o = gelcad(
            &[verb, design.to_str().unwrap(), "--out", "o", "-q"],
            dir.path(),
        );
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{verb}: {err}");
        assert!(
            err.contains("cannot write") && err.contains("series.csv"),
            "{verb}: {err}"
        );
        let mut names: Vec<String> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        assert_eq!(names, ["o"], "{verb}: a temporary was left");
        let mut inside: Vec<String> = std::fs::read_dir(&out)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        inside.sort();
        assert_eq!(inside, ["result.json", "series.csv"], "{verb}");
        assert_eq!(std::fs::read(out.join("result.json")).unwrap(), b"old");
    }
}

#[test]
fn a_fit_the_observations_do_not_determine_fails_and_says_why() {
    // With the field off nothing depends on a or d: the fit reported a = 1e-4 ± 0, exit 0, and
    // wrote a material.toml. Now it fails (exit 1), names the parameters and writes nothing.
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("obs.csv"),
        "t,tip_angle\n10,0.1\n20,0.2\n30,0.3\n",
    )
    .unwrap();
    let design = repo().join("designs/beam-identify.toml");
    let o = gelcad(
        &[
            "fit",
            "obs.csv",
            "--design",
            design.to_str().unwrap(),
            "--set",
            "program.step[0].current_density=0",
            "--out",
            "f",
        ],
        dir.path(),
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("the fit did not succeed: neither a nor d is determined")
            && err.contains("does not depend on them"),
        "{err}"
    );
    assert!(!dir.path().join("f").exists());
}

/// A clamped strip that bends into an electrode stops the run (exit 1) at the step it got
/// there, naming the time and the electrode, and writes nothing. Reference: array-fixed with
/// the array lowered from 15 to 4 mm above the 16 mm strip, which curls into it within 10 s.
#[test]
fn a_strip_reaching_an_electrode_fails_the_run_at_that_time() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = gelcad(
        &[
            "simulate",
            "designs/array-fixed.toml",
            "--set",
            "electrodes.height=4",
            "--out",
            out.to_str().unwrap(),
        ],
        repo(),
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("designs/array-fixed.toml: at t = ")
            && err.contains("the body reached an electrode: point (")
            && err.contains("is inside electrode"),
        "{err}"
    );
    assert!(!out.exists(), "nothing written on failure");
}

#[test]
fn simulate_seeds_writes_the_spread_and_needs_scatter() {
    // `gelcad simulate --seeds N`: N casts of simulate.scatter in parallel, seeds.json with
    // each observable's spread and seeds.csv with one row per seed; without scatter every
    // seed would be the same gel, so it is refused (exit 2, nothing written).
    let dir = tempfile::tempdir().unwrap();
    let design = repo().join("designs/free-a-minus.toml");
    let d = design.to_str().unwrap();
    let out = dir.path().join("s");
    let ok = gelcad(
        &[
            "simulate",
            d,
            "--out",
            out.to_str().unwrap(),
            "--seeds",
            "3",
            "--set",
            "simulate.scatter={ thickness = 0.05, modulus = 0.05, seed = 1 }",
            "--set",
            "simulate.duration=3",
        ],
        dir.path(),
    );
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    let csv = std::fs::read_to_string(out.join("seeds.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows.len(), 4, "{csv}");
    assert!(
        rows[1].starts_with("1,") && rows[3].starts_with("3,"),
        "{csv}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("seeds.json")).unwrap()).unwrap();
    let s = &json["spread"]["center_height"];
    assert!(s["min"].as_f64().unwrap() <= s["max"].as_f64().unwrap());
    assert!(s["std"].as_f64().unwrap() > 0.0, "{s}");

    let none = dir.path().join("n");
    let bad = gelcad(
        &[
            "simulate",
            d,
            "--out",
            none.to_str().unwrap(),
            "--seeds",
            "3",
        ],
        dir.path(),
    );
    assert_bad_input(&bad, "simulate.scatter", &none);
}

#[test]
fn compare_seeds_tabulates_each_designs_spread() {
    // `gelcad compare --seeds N`: each design's spread over N casts in compare-seeds.csv, and
    // its seeds.json / seeds.csv in its own folder; --set gives every design its scatter.
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (
        repo().join("designs/free-a-minus.toml"),
        repo().join("designs/free-a-plus.toml"),
    );
    let out = dir.path().join("c");
    let o = gelcad(
        &[
            "compare",
            a.to_str().unwrap(),
            b.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--seeds",
            "2",
            "--set",
            "simulate.scatter={ thickness = 0.05, modulus = 0.05, seed = 3 }",
            "--set",
            "simulate.duration=2",
            "-q",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(out.join("compare-seeds.csv")).unwrap();
    assert!(
        csv.starts_with("design,observable,mean,std,min,max\n"),
        "{csv}"
    );
    for design in ["free-a-minus", "free-a-plus"] {
        assert!(
            csv.contains(&format!("\n{design},center_height,")),
            "{design} missing:\n{csv}"
        );
        assert!(out.join(design).join("seeds.csv").is_file());
    }
}

/// Every file under `dir`, relative path → bytes, with result.json's `wall_seconds` line (the
/// only thing a run's timing changes) taken out.
fn tree(dir: &Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    let mut files = std::collections::BTreeMap::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                todo.push(p);
                continue;
            }
            let mut bytes = std::fs::read(&p).unwrap();
            if p.file_name().is_some_and(|n| n == "result.json") {
                let text = String::from_utf8(bytes).unwrap();
                bytes = text
                    .lines()
                    .filter(|l| !l.contains("\"wall_seconds\""))
                    .collect::<Vec<_>>()
                    .join("\n")
                    .into_bytes();
            }
            let rel = p.strip_prefix(dir).unwrap().to_string_lossy().into_owned();
            files.insert(rel, bytes);
        }
    }
    files
}

/// Two output trees hold the same files with the same bytes.
fn assert_same_tree(a: &Path, b: &Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    let (ta, tb) = (tree(a), tree(b));
    assert_eq!(ta.keys().collect::<Vec<_>>(), tb.keys().collect::<Vec<_>>());
    for (name, bytes) in &ta {
        assert!(bytes == &tb[name], "{name} differs");
    }
    ta
}

#[test]
fn sweep_and_compare_run_in_parallel_with_the_same_bytes_whatever_the_threads() {
    // The runs of a study go over the cores and share the field of their electrodes; their
    // files are the same bytes on one thread and on four, and a variant's series is the one
    // `gelcad simulate` writes for it alone.
    let dir = tempfile::tempdir().unwrap();
    let design = repo().join("designs/free-a-minus.toml");
    let d = design.to_str().unwrap();
    let run = |threads: &str, args: &[&str]| {
        let o = Command::new(env!("CARGO_BIN_EXE_gelcad"))
            .args(args)
            .env("RAYON_NUM_THREADS", threads)
            .current_dir(dir.path())
            .output()
            .expect("gelcad runs");
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    };
    let sweep = ["sweep", d, "--param", "program.step[0].duration"];
    for (threads, out) in [("1", "one"), ("4", "four")] {
        run(
            threads,
            &[&sweep[..], &["--values", "2,4,6", "--out", out, "-q"]].concat(),
        );
    }
    let one = assert_same_tree(&dir.path().join("one"), &dir.path().join("four"));
    assert!(one.len() > 10, "{:?}", one.keys());
    run(
        "1",
        &[
            "simulate",
            d,
            "--set",
            "program.step[0].duration=4",
            "--out",
            "alone",
            "-q",
        ],
    );
    let alone = std::fs::read(dir.path().join("alone/series.csv")).unwrap();
    assert_eq!(one["program.step_0_.duration=4/series.csv"], alone);

    let plus = repo().join("designs/free-a-plus.toml");
    let compare = ["compare", d, plus.to_str().unwrap(), "--set"];
    for (threads, out) in [("1", "c1"), ("4", "c4")] {
        run(
            threads,
            &[
                &compare[..],
                &["program.step[0].duration=3", "--out", out, "-q"],
            ]
            .concat(),
        );
    }
    let c1 = assert_same_tree(&dir.path().join("c1"), &dir.path().join("c4"));
    assert!(c1.contains_key("compare.csv") && c1.contains_key("free-a-plus/series.csv"));
}

#[test]
fn outputs_views_and_colour_choose_the_body_pictures() {
    let dir = tempfile::tempdir().unwrap();
    let design = repo().join("designs/free-a-minus.toml");
    let run = |out: &str, sets: &[&str]| {
        let mut args = vec!["simulate", design.to_str().unwrap(), "--out", out, "-q"];
        args.extend(["--set", "simulate.duration=2"]);
        for s in sets {
            args.extend(["--set", s]);
        }
        gelcad(&args, dir.path())
    };
    let png_height = |p: &std::path::Path| {
        let b = std::fs::read(p).unwrap();
        u32::from_be_bytes([b[20], b[21], b[22], b[23]])
    };
    let o = run("all", &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(dir.path().join("all/snapshots-alpha.png").exists());
    let o = run(
        "side",
        &["outputs.views=[\"side\"]", "outputs.colour=\"strain\""],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(!dir.path().join("side/snapshots-alpha.png").exists());
    // One row of panels instead of three.
    let (one, three) = (
        png_height(&dir.path().join("side/snapshots.png")),
        png_height(&dir.path().join("all/snapshots.png")),
    );
    assert!(2 * one < three, "{one} px against {three} px");
    for (set, needle) in [
        (
            "outputs.views=[\"front\"]",
            "expected one of `iso`, `side`, `top`",
        ),
        ("outputs.views=[\"side\", \"side\"]", "each view once"),
        ("outputs.views=[]", "give at least one of"),
        (
            "outputs.colour=\"speed\"",
            "expected one of `height`, `alpha`, `strain`",
        ),
    ] {
        let o = run("bad", &[set]);
        assert_eq!(o.status.code(), Some(2), "{set}");
        assert!(stderr(&o).contains(needle), "{set}: {}", stderr(&o));
    }
    assert!(!dir.path().join("bad").exists());
}
