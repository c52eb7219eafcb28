//! The page of `gelcad run` in a real browser: headless Chromium loads `index.html` from disk,
//! runs it and reports (through the page's own `data-images-loaded` mark) that every embedded
//! image decoded; the page names no external resource, and the console shows no error.
//!
//! The browser comes from `GELCAD_BROWSER` (`./.ci/test` installs Debian's chromium and sets
//! it); without it the test fails and says so.

mod support;

#[test]
fn the_run_page_renders_offline_with_every_image() {
    let dir = tempfile::tempdir().unwrap();
    let o = support::gelcad(&["run", "--out", "r", "-q"], dir.path());
    assert_eq!(o.status.code(), Some(0), "{}", support::stderr(&o));
    let page = dir.path().join("r/index.html");
    let html = std::fs::read_to_string(&page).unwrap();
    for needle in [
        "<h1>cross-plate</h1>",
        "<h2>Model</h2>",
        "the gel is free",
        "<h2>Key numbers</h2>",
        "center_height",
        "<h2>Figures</h2>",
        "data:image/gif;base64,",
        "<h2>Mold</h2>",
    ] {
        assert!(html.contains(needle), "index.html lacks {needle}");
    }
    // Nothing to fetch: every source is embedded.
    assert!(!html.contains("src=\"http") && !html.contains("href=\"http"));
    let (dom, log) = support::browse(&page);
    let images = html.matches("<img ").count();
    assert!(images >= 4, "{images} images");
    assert!(
        dom.contains(&format!("data-images-loaded=\"{images}/{images}\"")),
        "not every image decoded: {}",
        dom.split("<body")
            .nth(1)
            .unwrap_or("")
            .chars()
            .take(200)
            .collect::<String>()
    );
    assert!(
        !log.contains("CONSOLE") && !log.contains("Uncaught"),
        "console errors: {log}"
    );
}
