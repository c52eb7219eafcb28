//! Helpers the integration tests share (each test file includes this module with `mod
//! support;`, so some go unused in some files).
#![allow(dead_code)]

use gelcad::design::{LoadedDesign, ModelChoice};

/// `loaded` run by the 3-D lattice whatever its scene would choose (tests of the lattice on
/// clamped strips that the auto choice gives the kinematic model).
pub fn lattice(loaded: &LoadedDesign) -> LoadedDesign {
    let mut l = loaded.clone();
    l.design.simulate.model = ModelChoice::Lattice;
    l
}

/// The gelcad binary run with `args` in `cwd`.
pub fn gelcad(args: &[&str], cwd: &std::path::Path) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_gelcad"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("gelcad runs")
}

/// The path of `designs/NAME` in this checkout, as text.
pub fn design(name: &str) -> String {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("designs")
        .join(name)
        .display()
        .to_string()
}

/// A finished command's stderr.
pub fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// `page` loaded by headless Chromium (`GELCAD_BROWSER`, which `./.ci/test` installs and
/// sets): the DOM after the load event and the browser's log.
pub fn browse(page: &std::path::Path) -> (String, String) {
    let browser = std::env::var("GELCAD_BROWSER").unwrap_or_else(|_| {
        panic!(
            "set GELCAD_BROWSER to a Chromium binary: ./.ci/test installs one \
             (Debian: apt-get install chromium)"
        )
    });
    let run = std::process::Command::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--virtual-time-budget=10000",
            "--enable-logging=stderr",
            "--dump-dom",
        ])
        .arg(format!("file://{}", page.display()))
        .output()
        .expect("GELCAD_BROWSER runs");
    let log = String::from_utf8_lossy(&run.stderr).into_owned();
    assert!(run.status.success(), "{log}");
    (String::from_utf8_lossy(&run.stdout).into_owned(), log)
}
