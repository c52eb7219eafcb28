fn main() {
    let d = gelcad::design::load_file(std::path::Path::new("designs/wave-formation.toml"), &[])
        .unwrap();
    let r = gelcad::sim::simulate(&d, &gelcad::sim::Silent).unwrap();
    for s in &r.snapshots {
        let k = &s.values["curvature"];
        let ext: Vec<usize> = (1..k.len() - 1)
            .filter(|&j| (k[j] - k[j - 1]) * (k[j + 1] - k[j]) < 0.0)
            .collect();
        let line: String = k.iter().map(|v| format!("{:6.2}", v)).collect();
        println!("t={:5.0} ext={:?}\n   {}", s.time, ext, line);
    }
}
