//! `gelcad compare`: the table of the observables that matter (printed aligned, and as CSV and
//! Markdown) with the design that deformed most marked, the overlaid series, the bodies at
//! common times and the comparison page, which a headless browser renders with every image.

mod support;

fn compare(dir: &std::path::Path, extra: &[&str]) -> std::process::Output {
    let (a, b) = (
        support::design("free-a-minus.toml"),
        support::design("free-a-plus.toml"),
    );
    let mut args = vec![
        "compare",
        &a,
        &b,
        "--set",
        "program.step[0].duration=4",
        "--out",
        "c",
    ];
    args.extend(extra);
    support::gelcad(&args, dir)
}

#[test]
fn compare_prints_and_writes_the_table_figures_and_page() {
    let dir = tempfile::tempdir().unwrap();
    let o = compare(dir.path(), &[]);
    assert_eq!(o.status.code(), Some(0), "{}", support::stderr(&o));
    let table = String::from_utf8_lossy(&o.stdout);
    let lines: Vec<&str> = table.lines().collect();
    assert!(
        lines[0].starts_with("observable") && lines[0].contains("free-a-minus"),
        "{table}"
    );
    // free-a-minus (central cathode) arches its centre up; free-a-plus lifts its ends.
    let greatest = lines
        .iter()
        .find(|l| l.starts_with("center_height greatest"))
        .expect("a centre height row");
    let cells: Vec<&str> = greatest.split_whitespace().collect();
    assert_eq!(cells[2], "mm");
    assert!(
        cells[4] == "★" && cells.len() == 6,
        "free-a-minus's centre rises most: {greatest}"
    );
    // The charge the anodes delivered: the two patterns are each other's reverse, so the same.
    let charge = lines
        .iter()
        .find(|l| l.starts_with("charge_drawn over the run"))
        .expect("a charge row");
    let q: Vec<&str> = charge.split_whitespace().collect();
    assert_eq!(q[4], "mC", "{charge}");
    assert!(
        q[5].parse::<f64>().unwrap() > 0.0 && q[5] == q[6],
        "a tie, unmarked: {charge}"
    );
    // Every line as wide as its columns: the values line up.
    let at = |l: &str, s: &str| l.find(s).map(|k| l[..k].chars().count());
    let column = at(lines[0], "free-a-plus").unwrap();
    assert!(
        lines[1..lines.len() - 1]
            .iter()
            .all(|l| l.chars().count() >= column)
    );

    let read = |n: &str| std::fs::read(dir.path().join("c").join(n)).unwrap();
    let csv = String::from_utf8(read("comparison.csv")).unwrap();
    assert!(csv.starts_with("observable,reading,unit,free-a-minus,free-a-plus,deformed_most\n"));
    assert!(csv.contains("\ncenter_height,greatest,mm,"), "{csv}");
    let row = csv
        .lines()
        .find(|l| l.starts_with("center_height,greatest"))
        .unwrap();
    assert!(row.ends_with(",free-a-minus"), "{row}");
    let md = String::from_utf8(read("comparison.md")).unwrap();
    assert!(
        md.starts_with("| observable | unit | free-a-minus | free-a-plus |\n|---|---|---:|---:|\n")
    );
    assert!(md.contains("| center_height greatest | mm | **"), "{md}");
    for png in ["overlay.png", "filmstrips-iso.png", "filmstrips-side.png"] {
        assert_eq!(&read(png)[..8], b"\x89PNG\r\n\x1a\n", "{png}");
    }
    assert!(!read("compare.csv").is_empty() && !read("free-a-plus/result.json").is_empty());

    // The page, in a real browser.
    let page = dir.path().join("c/index.html");
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(html.contains("<h1>Comparison: free-a-minus, free-a-plus</h1>"));
    let images = html.matches("<img ").count();
    assert_eq!(images, 3);
    let (dom, _) = support::browse(&page);
    assert!(
        dom.contains("data-images-loaded=\"3/3\""),
        "not every image decoded"
    );
}

#[test]
fn compare_with_seeds_shows_the_spread() {
    let dir = tempfile::tempdir().unwrap();
    let o = compare(
        dir.path(),
        &[
            "--set",
            "simulate.scatter={ thickness = 0.05, modulus = 0.05, seed = 1 }",
            "--seeds",
            "3",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", support::stderr(&o));
    let table = String::from_utf8_lossy(&o.stdout);
    let row = table
        .lines()
        .find(|l| l.starts_with("center_height at the end"))
        .unwrap();
    assert_eq!(row.matches(" ± ").count(), 2, "{row}");
    let csv = std::fs::read_to_string(dir.path().join("c/comparison.csv")).unwrap();
    assert!(csv.starts_with(
        "observable,reading,unit,free-a-minus,free-a-minus spread,free-a-plus,free-a-plus spread,deformed_most\n"
    ));
}
