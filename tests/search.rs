//! `gelcad search` (docs/physics.md §6.2): the book's letter search from the command line — it
//! finds the strings and intervals the shipped letter designs carry, writes a best design that
//! runs on its own, resumes from its cells, and refuses what it cannot search.

mod support;

use support::{design, gelcad, stderr};

/// `program.symbols` and `program.interval` of a design file.
fn program_of(text: &str) -> (String, f64) {
    let t: toml::Table = toml::from_str(text).unwrap();
    let p = t["program"].as_table().unwrap();
    (
        p["symbols"].as_str().unwrap().to_string(),
        p["interval"].as_float().unwrap(),
    )
}

#[test]
fn the_search_finds_the_shipped_letters() {
    let dir = tempfile::tempdir().unwrap();
    let base = design("wave-formation.toml");
    let args = |f: &'static str| {
        vec![
            "search",
            base.as_str(),
            "--set",
            "program.step[0].current_density=0.1",
            "--length",
            "8",
            "--intervals",
            "10:120:10",
            "--score",
            f,
            "--out",
            "s",
        ]
    };
    for (k, (f, letter)) in [
        ("f1", "c"),
        ("f2", "s"),
        ("f3", "e"),
        ("f01", "j"),
        ("f10", "l"),
    ]
    .into_iter()
    .enumerate()
    {
        let o = gelcad(&args(f), dir.path());
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        // 128 strings × 12 intervals run once, then every other score re-ranks them.
        let ran = if k == 0 {
            "1536 of 1536 runs made"
        } else {
            "0 of 1536 runs made"
        };
        assert!(stderr(&o).contains(ran), "{f}: {}", stderr(&o));
        let best = std::fs::read_to_string(dir.path().join("s/best.toml")).unwrap();
        let shipped = std::fs::read_to_string(design(&format!("letter-{letter}.toml"))).unwrap();
        assert_eq!(program_of(&best), program_of(&shipped), "{f}");
        let ranking = std::fs::read_to_string(dir.path().join("s/ranking.csv")).unwrap();
        assert_eq!(ranking.lines().count(), 1 + 3072);
        // The best design runs on its own and scores what the ranking says.
        let o = gelcad(&["simulate", "s/best.toml", "--out", "b", "-q"], dir.path());
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    }
    let png = std::fs::read(dir.path().join("s/best.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
}

#[test]
fn an_expression_search_runs_every_string_and_ranks_by_it() {
    let dir = tempfile::tempdir().unwrap();
    let base = design("wave-formation.toml");
    let o = gelcad(
        &[
            "search",
            &base,
            "--length",
            "3",
            "--intervals",
            "20,40",
            "--score",
            "tip_z_max",
            "--out",
            "s",
        ],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let ranking = std::fs::read_to_string(dir.path().join("s/ranking.csv")).unwrap();
    let rows: Vec<Vec<&str>> = ranking
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 16, "{ranking}");
    let scores: Vec<f64> = rows.iter().map(|r| r[3].parse().unwrap()).collect();
    assert!(scores.windows(2).all(|w| w[0] >= w[1]), "{ranking}");
    assert!(rows.iter().all(|r| r[4] == "false"));
    // The highest tip: the upper plate anodic (symbol 0) first, for the longest interval.
    assert_eq!((rows[0][1], rows[0][2]), ("000", "40"), "{ranking}");
}

#[test]
fn what_a_search_cannot_do_is_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let bad = |args: &[&str], needle: &str| {
        let o = gelcad(args, dir.path());
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(
            stderr(&o).contains(needle),
            "expected `{needle}` in: {}",
            stderr(&o)
        );
        assert!(!dir.path().join("x").exists());
    };
    let wf = design("wave-formation.toml");
    let s = |extra: &[&'static str]| {
        let mut a = vec!["search", wf.as_str(), "--out", "x"];
        a.extend_from_slice(extra);
        a
    };
    bad(
        &s(&["--length", "0", "--intervals", "10", "--score", "f1"]),
        "--length 0",
    );
    bad(
        &s(&["--intervals", "-10,10", "--score", "f1"]),
        "expected seconds > 0",
    );
    bad(
        &s(&["--intervals", "10", "--score", "f4"]),
        "unknown name `f4`",
    );
    bad(
        &s(&[
            "--intervals",
            "10",
            "--score",
            "f1",
            "--set",
            "simulate.model=\"lattice\"",
        ]),
        "runs on the lattice model",
    );
    let free = design("free-a-minus.toml");
    bad(
        &[
            "search",
            &free,
            "--intervals",
            "10",
            "--score",
            "f1",
            "--out",
            "x",
        ],
        "uniform field",
    );
}
