//! Builds the molds of every design in designs/ and prints a summary (a development aid).
fn main() {
    let mut paths: Vec<_> = std::fs::read_dir("designs")
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    paths.sort();
    for p in paths {
        let loaded = gelcad::pipeline::load_file(&p, &[]).unwrap();
        let t = std::time::Instant::now();
        match gelcad::mold::build(&loaded, &Default::default()) {
            Ok(set) => {
                let (_, report) = gelcad::mold::artifacts(&set, false);
                eprint!("{:.3}s {}", t.elapsed().as_secs_f64(), report.summary());
            }
            Err(e) => eprintln!("{}: ERROR {e}", p.display()),
        }
    }
}
