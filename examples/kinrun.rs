//! Scratch: run a design with the kinematic model and print the tip track.
fn main() {
    let path = std::env::args().nth(1).expect("design");
    let every: usize = std::env::args()
        .nth(2)
        .map(|s| s.parse().unwrap())
        .unwrap_or(10);
    let sets: Vec<_> = std::env::args()
        .skip(3)
        .map(|s| gelcad::design::Override::parse(&s).unwrap())
        .collect();
    let d = gelcad::design::load_file(std::path::Path::new(&path), &sets).unwrap();
    let r = gelcad::sim::simulate(&d, &gelcad::sim::Silent).unwrap();
    for (k, t) in r.times.iter().enumerate() {
        if k % every == 0 || k + 1 == r.times.len() {
            println!(
                "t={t:7.1} x={:7.3} y={:7.3} z={:7.3} ang={:7.3} i={:6.3}",
                r.series["tip_x"][k],
                r.series["tip_y"][k],
                r.series["tip_z"][k],
                r.series["tip_angle"][k],
                r.series["current_density"][k]
            );
        }
    }
    println!("{:?}", r.warnings);
}
