//! parry3d (f32) cylinder projection against the lattice's analytic f64 obstacle distance: time per
//! query and the largest difference, over 200,000 points around the M2 spacer of curl-m2.
//! Run: `cargo run --release --example obstacle_queries` (numbers in docs/PERFORMANCE.md).
use gelcad::body::lattice::elastic::Obstacle;
use nalgebra::Vector3;
use parry3d::math::Vector;
use parry3d::query::PointQuery;
use parry3d::shape::Cylinder;
use std::time::Instant;

fn main() {
    let center = Vector3::new(10.0, 0.0, 1.75);
    let ob = Obstacle::Cylinder {
        center,
        axis: Vector3::y(),
        radius: 1.75,
        half_length: 2.5,
    };
    let cyl = Cylinder::new(2.5, 1.75); // parry: axis along local y
    // points on a grid around the spacer, 0.2 mm in and out of its surface
    let mut pts = Vec::new();
    for i in 0..200 {
        for j in 0..50 {
            for k in 0..20 {
                let p = Vector3::new(
                    7.0 + 6.0 * i as f64 / 199.0,
                    -3.0 + 6.0 * j as f64 / 49.0,
                    0.0 + 4.0 * k as f64 / 19.0,
                );
                pts.push(p);
            }
        }
    }
    let n = pts.len();
    let t = Instant::now();
    let mut s1 = 0.0;
    for _ in 0..10 {
        for p in &pts {
            s1 += ob.distance(p).0;
        }
    }
    let ta = t.elapsed().as_secs_f64() / (10 * n) as f64;
    let t = Instant::now();
    let mut s2 = 0.0f64;
    let mut worst = 0.0f64;
    for rep in 0..10 {
        for p in &pts {
            let l = p - center;
            let q = Vector::new(l.x as f32, l.y as f32, l.z as f32);
            let proj = cyl.project_local_point(q, false);
            let d = (proj.point - q).length() as f64;
            let sd = if proj.is_inside { -d } else { d };
            s2 += sd;
            if rep == 0 {
                worst = worst.max((sd - ob.distance(p).0).abs());
            }
        }
    }
    let tp = t.elapsed().as_secs_f64() / (10 * n) as f64;
    println!(
        "points {n}: analytic {:.1} ns/query, parry f32 {:.1} ns/query, max |difference| {:.3e} mm (sums {s1:.3} {s2:.3})",
        ta * 1e9,
        tp * 1e9,
        worst
    );
}
