//! `gelcad scorecard` (issue [fidelity] item 1): every check runs or says why not, the quick
//! card holds the chapter-3 and chapter-7 kinematic results and the free-gel sign rules, the
//! table in docs/VALIDATION.md lists exactly the card's observations, and the table does not
//! depend on the thread count.

use std::path::Path;
use std::process::Command;

use gelcad::scorecard::{self, Row, Status};

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn quiet(_: &str, _: f64, _: usize, _: usize) {}

/// The quick card, run once for the tests that read it.
fn quick() -> &'static [Row] {
    static CARD: std::sync::OnceLock<Vec<Row>> = std::sync::OnceLock::new();
    CARD.get_or_init(|| scorecard::run(&scorecard::checks(), true, &[], &quiet).rows)
}

#[test]
fn the_quick_card_runs_every_quick_check_and_holds_the_kinematic_results() {
    let rows = quick();
    let quick_ids: Vec<&str> = scorecard::checks()
        .iter()
        .filter(|c| c.quick)
        .map(|c| c.id)
        .collect();
    assert_eq!(rows.iter().map(|r| r.id).collect::<Vec<_>>(), quick_ids);
    for r in rows {
        assert_ne!(r.status, Status::Error, "{}: {}", r.id, r.gelcad);
    }
    // Issue [fidelity] item 7: every chapter-3 and chapter-7 kinematic result unchanged, the
    // absorption slow-down of the long swing (docs/physics.md §2.2) held, and the free-gel sign
    // rules (docs/physics.md §4.3) kept. Each row's own criterion is in its
    // check (src/scorecard/book.rs), taken from the book. free-a-plus's ends rise 0.06 mm, under
    // its 0.65 mm, since the lattice bends with the springs' ν = 1/4 (docs/VALIDATION.md "Stable
    // ranges"); its sign is held by `free_a_plus_central_anode_is_concave`.
    for id in [
        "absorption-slowdown",
        "sensitivity-a-x",
        "sensitivity-a-y",
        "half-life",
        "speed-only-small-a",
        "beam-uniform",
        "beam-alternating",
        "tip-swing-stable",
        // Tested, not fitted: the chapter-7 solution is calibrated on the swing's first 15 s.
        "macro-change",
        "tip-goal",
        "wave-formation",
        "letters",
        "array-fixed",
        "cantilever-table",
        "free-a-minus",
    ] {
        let r = rows.iter().find(|r| r.id == id).expect(id);
        assert_eq!(
            r.status,
            Status::Pass,
            "{id}: {} ({})",
            r.gelcad,
            r.criterion
        );
    }
}

#[test]
fn the_docs_table_lists_every_observation_in_order() {
    let doc = std::fs::read_to_string(repo().join("docs/VALIDATION.md")).unwrap();
    let ids: Vec<String> = scorecard::checks()
        .iter()
        .map(|c| c.id.to_string())
        .collect();
    assert_eq!(
        scorecard::ids_in_doc(&doc),
        ids,
        "docs/VALIDATION.md's scorecard is stale: `gelcad scorecard --out DIR --doc docs/VALIDATION.md`"
    );
}

#[test]
fn the_table_does_not_depend_on_the_thread_count() {
    let pick = |ids: &[&str]| -> Vec<scorecard::Check> {
        scorecard::checks()
            .into_iter()
            .filter(|c| ids.contains(&c.id))
            .collect()
    };
    let ids = ["sensitivity-a-x", "letters", "free-a-plus", "tip-goal"];
    let on = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let mut card = pool.install(|| scorecard::run(&pick(&ids), false, &[], &quiet));
        for r in &mut card.rows {
            r.wall_seconds = 0.0;
        }
        (card.markdown(), card.csv())
    };
    let one = on(1);
    assert!(one.0.contains("| letters |"), "{}", one.0);
    assert_eq!(one, on(2));
}

#[test]
fn the_doc_markers_are_found_and_replaced() {
    let doc = format!(
        "intro\n{}\nold table\n{}\nafter\n",
        scorecard::DOC_BEGIN,
        scorecard::DOC_END
    );
    let new = scorecard::replace_in_doc(&doc, "| id |\n|---|\n| x |\n").unwrap();
    assert!(new.contains("| x |") && !new.contains("old table"), "{new}");
    assert!(new.ends_with(&format!("{}\nafter\n", scorecard::DOC_END)));
    assert_eq!(scorecard::ids_in_doc(&new), ["x"]);
    assert!(scorecard::replace_in_doc("no markers", "t").is_err());
}

fn gelcad(args: &[&str], dir: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_gelcad"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("gelcad runs")
}

#[test]
fn the_command_writes_the_table_and_refuses_bad_arguments() {
    let dir = tempfile::tempdir().unwrap();
    let out = gelcad(
        &["scorecard", "--only", "letters", "--out", "card"],
        dir.path(),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in ["scorecard.json", "scorecard.csv", "scorecard.md"] {
        assert!(dir.path().join("card").join(f).is_file(), "{f}");
    }
    let csv = std::fs::read_to_string(dir.path().join("card/scorecard.csv")).unwrap();
    assert!(csv.lines().nth(1).unwrap().starts_with("letters,"), "{csv}");

    let unknown = gelcad(&["scorecard", "--only", "nope", "--out", "x"], dir.path());
    assert_eq!(unknown.status.code(), Some(2));
    let msg = String::from_utf8_lossy(&unknown.stderr);
    assert!(msg.contains("nope") && msg.contains("letters"), "{msg}");
    assert!(!dir.path().join("x").exists(), "wrote output for bad input");

    std::fs::write(dir.path().join("doc.md"), "no markers\n").unwrap();
    let doc = gelcad(
        &["scorecard", "--quick", "--doc", "doc.md", "--out", "y"],
        dir.path(),
    );
    assert_eq!(doc.status.code(), Some(2));
    let set = gelcad(
        &[
            "scorecard",
            "--set",
            "material.saturation=0.5",
            "--doc",
            "doc.md",
            "--out",
            "y",
        ],
        dir.path(),
    );
    assert_eq!(set.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&set.stderr).contains("drop --quick, --only and --set"));
    let nomark = gelcad(&["scorecard", "--doc", "doc.md", "--out", "y"], dir.path());
    assert_eq!(nomark.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&nomark.stderr).contains("scorecard: begin"));
    assert!(!dir.path().join("y").exists());
}

#[test]
fn every_design_in_the_folder_is_embedded_as_shipped() {
    let mut on_disk: Vec<(String, String)> = std::fs::read_dir(repo().join("designs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .map(|p| {
            let name = p.file_stem().unwrap().to_string_lossy().into_owned();
            (name, std::fs::read_to_string(&p).unwrap())
        })
        .collect();
    on_disk.sort();
    let mut embedded: Vec<(String, String)> = gelcad::design::SHIPPED
        .iter()
        .map(|(n, t)| (n.to_string(), t.to_string()))
        .collect();
    embedded.sort();
    assert_eq!(
        embedded, on_disk,
        "src/design/shipped.rs is out of step with designs/"
    );
}
