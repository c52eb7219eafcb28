//! The rapier world's contact queries (`body::lattice::world`): their cost per step for shipped
//! scenes, and the accuracy of rapier's f32 contact planes against the analytic f64 distance
//! of an M2 spacer like curl-m2's (a cylinder of radius 1.75 mm, length 5 mm about y at x = 10,
//! z = 1.75).
//! Run: `cargo run --release --example obstacle_queries` (numbers in docs/PERFORMANCE.md).
use gelcad::body::lattice::Scene;
use gelcad::body::lattice::world::World;
use nalgebra::Vector3;
use std::time::Instant;

/// Signed distance from the spacer (negative inside): the reference.
fn spacer_distance(p: &Vector3<f64>) -> f64 {
    let d = p - Vector3::new(10.0, 0.0, 1.75);
    let dr = d.x.hypot(d.z) - 1.75;
    let da = d.y.abs() - 2.5;
    if dr > 0.0 && da > 0.0 {
        dr.hypot(da)
    } else {
        dr.max(da)
    }
}

fn main() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("designs");
    for name in [
        "free-a-minus",
        "starfish-turnover",
        "curl-m2",
        "curl-m3",
        "free-c-minus",
    ] {
        let Ok(loaded) = gelcad::pipeline::load_file(&root.join(format!("{name}.toml")), &[])
        else {
            continue;
        };
        let scene = Scene::new(&loaded).expect("scene");
        let (x, body, world) = (&scene.body.x, &scene.body, &scene.world);
        let free: Vec<usize> = (0..x.len()).filter(|&i| !body.pinned[i]).collect();
        let reps = 200;
        let t = Instant::now();
        let mut planes = 0;
        for _ in 0..reps {
            planes = world
                .contact_planes(x, &body.surface, |_| body.contact_margin)
                .len();
        }
        let tc = t.elapsed().as_secs_f64() / reps as f64;
        let t = Instant::now();
        let mut inside = 0;
        for _ in 0..reps {
            inside = world.penetrations(x, &free).len();
        }
        let tp = t.elapsed().as_secs_f64() / reps as f64;
        println!(
            "{name}: {} colliders, {} surface / {} free particles: contact_planes {:.3} ms \
             ({planes} planes), penetrations {:.3} ms ({inside} inside) per step",
            world.colliders(),
            body.surface.len(),
            free.len(),
            tc * 1e3,
            tp * 1e3
        );
    }

    // Accuracy: points on a grid around the spacer, up to 0.2 mm in and out of its surface
    // and on it; the plane's distance at the point itself against the analytic one.
    let mut world = World::new(1.0);
    let spacer = world.add_cylinder(Vector3::new(10.0, 0.0, 1.75), Vector3::y(), 1.75, 2.5, 0.5);
    world.update();
    let mut worst: f64 = 0.0;
    let mut worst_normal: f64 = 0.0;
    let mut n = 0;
    for i in 0..360 {
        for j in 0..25 {
            for k in 0..9 {
                let a = (i as f64).to_radians();
                let r = 1.75 + 0.05 * (k as f64 - 4.0);
                let p = Vector3::new(
                    10.0 + r * a.cos(),
                    -2.4 + 0.2 * j as f64,
                    1.75 + r * a.sin(),
                );
                let plane = world.plane(spacer, 0, &p);
                worst = worst.max((plane.distance(&p) - spacer_distance(&p)).abs());
                // Where the side is the nearest surface (not the end caps) the normal is radial.
                if p.y.abs() < 2.0 {
                    let radial = Vector3::new(a.cos(), 0.0, a.sin());
                    worst_normal = worst_normal.max((plane.normal - radial).norm());
                }
                n += 1;
            }
        }
    }
    println!(
        "spacer side, {n} points within 0.2 mm of the surface: max |plane distance - analytic| \
         {worst:.3e} mm, max |normal - radial| {worst_normal:.3e} (side)"
    );
}
