//! The rapier world of a lattice scene: the tank floor, the design's obstacles and the electrode
//! plates as fixed rigid bodies with colliders, and the contact detection between them and the
//! gel's particles. rapier keeps the world, the contacts and the rigid objects; the gel's
//! elasticity is carried by `elastic` (why: docs/PERFORMANCE.md).
//!
//! Contact set per step. rapier and parry are built in f32, while the gel's Newton solve tests
//! energy decrease at ~1e-13 relative: a distance with f32 round-off (~1e-7 of the coordinates)
//! evaluated at every line-search trial would be noise at that level, and the solve could not
//! tell a descent from round-off. So rapier is asked once per step, at the step's start: for
//! each surface particle, which colliders lie within a margin (one cell plus twice its last
//! motion over a step; the broad phase's BVH), and on each the closest point and outward
//! normal (the collider's own point projection, in its local frame). It is asked again at the
//! step's end (`penetrations`, `plane`), and the step solved again, when a particle ended
//! inside a collider it held no plane with or a pressed plane moved (`elastic::Body::step`).
//! Each answer becomes an f64
//! **contact plane** (point, normal) held fixed for the step; inside the Newton solve the
//! penalty and friction energies of the particle are those of the plane — exact, smooth and the
//! same at every trial. This is the standard linearisation of contact per step (the contact set
//! and its normals lagged one step, as for the friction in `elastic`). For the convex colliders
//! here the tangent plane at the closest point is a supporting plane: the whole collider lies
//! behind it, so a particle kept in front of its plane is also outside the collider, and the
//! plane differs from the true surface only by s²/2R for a particle that slides a distance s
//! over a surface of radius R within one step (0 for the floor and the flat faces of boxes).
//! rapier's f32 round-off then only moves a plane by ~1e-7 of the collider's size (the floor
//! gives the exact plane z = 0), a fixed offset within a step rather than noise.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use rapier3d::math::{Pose, Rotation, Vector};
use rapier3d::parry::bounding_volume::Aabb;
use rapier3d::prelude::{
    ColliderBuilder, ColliderHandle, PhysicsWorld, QueryFilter, QueryPipeline, RigidBodyBuilder,
    SharedShape,
};

use crate::design::{Design, Obstacle as DesignObstacle};
use crate::geometry::{Frame, GelShape};

/// A contact held fixed over one step: the particle, the collider and the collider's tangent
/// plane (f64) where the particle was closest to it at the step's start.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactPlane {
    pub node: usize,
    pub collider: ColliderHandle,
    /// A point of the plane (the closest point of the collider), mm.
    pub point: Vector3<f64>,
    /// Outward unit normal of the collider there.
    pub normal: Vector3<f64>,
    /// The collider's Coulomb friction coefficient (rapier's, set from the design).
    pub friction: f64,
}

impl ContactPlane {
    /// Signed distance of `x` from the plane (negative behind it, i.e. inside the collider).
    pub fn distance(&self, x: &Vector3<f64>) -> f64 {
        self.normal.dot(&(x - self.point))
    }
}

/// A particle found inside a collider (at a step's end).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Penetration {
    /// How deep, mm (distance to the collider's surface).
    pub depth: f64,
    /// The collider's tangent plane at the closest point (for a contact the step missed).
    pub plane: ContactPlane,
}

/// The rigid surroundings of a gel body in a rapier world.
pub struct World {
    physics: PhysicsWorld,
    /// Whether the tank floor (z = 0) is part of the world.
    pub floor: bool,
    /// Penalty stiffness of contacts, mg/s² per mm of penetration.
    pub contact_stiffness: f64,
    /// The design's obstacles (not the floor, not the electrode plates), in design order: what
    /// the `obstacle_contacts` and `wrap_angle` observables look at.
    pub obstacles: Vec<ObstacleCollider>,
}

/// A design obstacle's collider, and for a cylinder its axis (the wrap angle is measured
/// about it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObstacleCollider {
    pub handle: ColliderHandle,
    /// Centre and unit axis of a cylinder; `None` for boxes and balls.
    pub axis: Option<(Vector3<f64>, Vector3<f64>)>,
}

impl std::fmt::Debug for World {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("World")
            .field("colliders", &self.physics.colliders.len())
            .field("floor", &self.floor)
            .field("contact_stiffness", &self.contact_stiffness)
            .field("obstacles", &self.obstacles.len())
            .finish()
    }
}

/// Below this distance from a collider the outward normal is not taken from the particle's
/// offset (whose f32 round-off, ~1e-7 mm, would tilt it) but from a point this far out, mm.
const NORMAL_PROBE: f64 = 1e-2;

impl World {
    /// An empty world (no floor, no obstacles) with the given contact stiffness.
    pub fn new(contact_stiffness: f64) -> World {
        World {
            physics: PhysicsWorld::new(),
            floor: false,
            contact_stiffness,
            obstacles: Vec::new(),
        }
    }

    /// The world of a design's scene: the floor when `floor`, the design's obstacles, and its
    /// electrode plates within the body's reach (further than the body's largest extent they
    /// cannot be touched and are left out). Friction of every collider: the design's
    /// `environment.friction`.
    pub fn of_design(
        design: &Design,
        frame: &Frame,
        shape: &GelShape,
        floor: bool,
        contact_stiffness: f64,
    ) -> World {
        let mut world = World::new(contact_stiffness);
        let mu = design.environment.friction;
        if floor {
            world.add_floor(mu);
        }
        for o in &design.environment.obstacles {
            match o {
                DesignObstacle::Cylinder(c) => {
                    // A two-component centre lies on the floor: its height is the radius.
                    let center = match c.center.as_slice() {
                        [x, y] => Vector3::new(*x, *y, c.radius),
                        [x, y, z, ..] => Vector3::new(*x, *y, *z),
                        _ => Vector3::new(0.0, 0.0, c.radius),
                    };
                    let axis = Vector3::from(c.axis.unit());
                    let handle = world.add_cylinder(center, axis, c.radius, 0.5 * c.length, mu);
                    world.obstacles.push(ObstacleCollider {
                        handle,
                        axis: Some((center, axis)),
                    });
                }
                DesignObstacle::Box(b) => {
                    let handle =
                        world.add_box(Vector3::from(b.center), Vector3::from(b.size) * 0.5, mu);
                    world
                        .obstacles
                        .push(ObstacleCollider { handle, axis: None });
                }
                DesignObstacle::Sphere(sp) => {
                    let center = match sp.center.as_slice() {
                        [x, y] => Vector3::new(*x, *y, sp.radius),
                        [x, y, z, ..] => Vector3::new(*x, *y, *z),
                        _ => Vector3::new(0.0, 0.0, sp.radius),
                    };
                    let handle = world.add_sphere(center, sp.radius, mu);
                    world
                        .obstacles
                        .push(ObstacleCollider { handle, axis: None });
                }
            }
        }
        // The electrodes are solid plates in the solution: a gel that rises to them presses on
        // them instead of passing through (free-c-* reaches the array 5 mm up within ~10 s).
        // An upright cylinder electrode (the anemone's rod through its base) is a solid rod:
        // a rapier cylinder about its axis, so the gel cannot pass through it either.
        let (lo, hi) = frame.world_bounds(shape);
        let reach = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
        for p in design.electrodes.plates() {
            let (a, b) = (p.min(), p.max());
            let near = (0..3).all(|k| a[k] < hi[k] + reach && b[k] > lo[k] - reach);
            if !near {
                continue;
            }
            match p.cylinder_radius {
                Some(r) => {
                    world.add_cylinder(Vector3::from(p.center), Vector3::z(), r, p.half[2], mu);
                }
                None => {
                    world.add_box(Vector3::from(p.center), Vector3::from(p.half), mu);
                }
            }
        }
        world.update();
        world
    }

    fn insert(&mut self, pose: Pose, shape: SharedShape, friction: f64) -> ColliderHandle {
        let (_, handle) = self.physics.insert(
            RigidBodyBuilder::fixed().pose(pose),
            ColliderBuilder::new(shape).friction(friction as f32),
        );
        handle
    }

    /// Adds the tank floor, the half-space z ≤ 0.
    pub fn add_floor(&mut self, friction: f64) -> ColliderHandle {
        self.floor = true;
        self.insert(
            Pose::identity(),
            SharedShape::halfspace(Vector::Z),
            friction,
        )
    }

    /// Adds a cylinder of `radius` and `half_length` about the unit `axis` through `center`.
    pub fn add_cylinder(
        &mut self,
        center: Vector3<f64>,
        axis: Vector3<f64>,
        radius: f64,
        half_length: f64,
        friction: f64,
    ) -> ColliderHandle {
        // rapier's cylinder lies along its local y axis.
        let rotation = Rotation::from_rotation_arc(Vector::Y, f32v(&axis).normalize());
        self.insert(
            Pose::from_parts(f32v(&center), rotation),
            SharedShape::cylinder(half_length as f32, radius as f32),
            friction,
        )
    }

    /// Adds an axis-aligned box of half extents `half` about `center`.
    pub fn add_box(
        &mut self,
        center: Vector3<f64>,
        half: Vector3<f64>,
        friction: f64,
    ) -> ColliderHandle {
        self.insert(
            Pose::from_translation(f32v(&center)),
            SharedShape::cuboid(half.x as f32, half.y as f32, half.z as f32),
            friction,
        )
    }

    /// Adds a ball of `radius` about `center`.
    pub fn add_sphere(
        &mut self,
        center: Vector3<f64>,
        radius: f64,
        friction: f64,
    ) -> ColliderHandle {
        self.insert(
            Pose::from_translation(f32v(&center)),
            SharedShape::ball(radius as f32),
            friction,
        )
    }

    /// Brings rapier's broad phase (the BVH the queries use) up to date with the colliders;
    /// call after adding them.
    pub fn update(&mut self) {
        self.physics.detect_collisions(&(), &());
    }

    /// Number of colliders.
    pub fn colliders(&self) -> usize {
        self.physics.colliders.len()
    }

    /// The tangent plane of collider `handle` nearest to `x` (f64; see the module comment).
    pub fn plane(&self, handle: ColliderHandle, node: usize, x: &Vector3<f64>) -> ContactPlane {
        let co = &self.physics.colliders[handle];
        let pose = co.position();
        let t = f64v(pose.translation);
        let [qx, qy, qz, qw] = pose.rotation.to_array().map(f64::from);
        let rot = UnitQuaternion::new_normalize(Quaternion::new(qw, qx, qy, qz));
        let shape = co.shape();
        // The particle in the collider's frame, in f64 before the one rounding to f32: local
        // coordinates are of the collider's size, so the rounding is ~1e-7 of that.
        let local = f32v(&rot.inverse_transform_vector(&(x - t)));
        let proj = shape.project_local_point(local, false);
        let closest = f64v(proj.point);
        // The offset of the rounded point from its projection (both f32 values, so the
        // difference is the projection's own).
        let offset = f64v(local) - closest;
        let d = offset.norm();
        let sign = if proj.is_inside { -1.0 } else { 1.0 };
        let normal = if let Some(h) = shape.as_halfspace() {
            f64v(h.normal)
        } else if d > NORMAL_PROBE {
            sign * offset / d
        } else {
            // Near the surface the normal comes from a point NORMAL_PROBE out along the best
            // guess, projected again; twice, so a guess tilted along a curved surface (radius
            // R) is corrected by (NORMAL_PROBE / R)² — the answer's round-off is then
            // ~1e-7 mm / NORMAL_PROBE.
            let mut n = if d > 0.0 {
                sign * offset / d
            } else {
                closest.try_normalize(1e-12).unwrap_or(Vector3::z())
            };
            for _ in 0..2 {
                let probe = closest + NORMAL_PROBE * n;
                let p2 = shape.project_local_point(f32v(&probe), false);
                let v = probe - f64v(p2.point);
                if let Some(u) = v.try_normalize(1e-9) {
                    n = if p2.is_inside { -u } else { u };
                }
            }
            n
        };
        ContactPlane {
            node,
            collider: handle,
            point: rot * closest + t,
            normal: rot * normal,
            friction: f64::from(co.friction()),
        }
    }

    /// The contact planes of a step: for each of `nodes` at `x`, every collider within
    /// `margin(node)` of it, sorted by (particle, collider handle).
    pub fn contact_planes(
        &self,
        x: &[Vector3<f64>],
        nodes: &[usize],
        margin: impl Fn(usize) -> f64,
    ) -> Vec<ContactPlane> {
        let mut out = Vec::new();
        let Some(query) = self.query() else {
            return out;
        };
        let mut found = Vec::new();
        for &i in nodes {
            let m = margin(i);
            let reach = Vector::splat(m as f32 * 1.001 + 1e-6);
            let p = f32v(&x[i]);
            found.clear();
            found.extend(
                query
                    .intersect_aabb_conservative(Aabb::new(p - reach, p + reach))
                    .map(|(h, _)| h),
            );
            found.sort_unstable_by_key(|h| h.into_raw_parts());
            for &h in &found {
                let plane = self.plane(h, i, &x[i]);
                if plane.distance(&x[i]) < m {
                    out.push(plane);
                }
            }
        }
        out.sort_by_key(|c| (c.node, c.collider.into_raw_parts()));
        out
    }

    /// rapier's queries over every collider, or `None` when the world has no collider.
    fn query(&self) -> Option<QueryPipeline<'_>> {
        (!self.physics.colliders.is_empty()).then(|| {
            self.physics
                .query_pipeline_with_filter(QueryFilter::default())
        })
    }

    /// How the particles at `x` touch the design's obstacles: how many lie within `distance`
    /// of one (or inside it), and the angle the touching ones span about the axis of the first
    /// cylinder obstacle (rad, 0 with fewer than two) — the arc a strip curled around a spacer
    /// lies on (docs/physics.md §6.3). The span is 2π less the largest empty gap between the touching
    /// particles' polar angles, so an arc across the angle's branch cut is measured whole.
    pub fn obstacle_touch(&self, x: &[Vector3<f64>], distance: f64) -> ObstacleTouch {
        let mut touching = 0usize;
        let mut angles = Vec::new();
        let cylinder = self.obstacles.iter().position(|o| o.axis.is_some());
        // Polar angles about the cylinder's axis, in a fixed frame (u, v) perpendicular to it.
        let frame = cylinder
            .and_then(|k| self.obstacles[k].axis)
            .map(|(centre, axis)| {
                let u = axis
                    .cross(&Vector3::z())
                    .try_normalize(1e-9)
                    .unwrap_or_else(|| axis.cross(&Vector3::x()).normalize());
                (centre, u, axis.cross(&u))
            });
        for p in x {
            let mut counted = false;
            for (k, o) in self.obstacles.iter().enumerate() {
                if self.plane(o.handle, 0, p).distance(p) >= distance {
                    continue;
                }
                if !counted {
                    touching += 1;
                    counted = true;
                }
                if Some(k) == cylinder
                    && let Some((centre, u, v)) = frame
                {
                    let d = p - centre;
                    angles.push(d.dot(&v).atan2(d.dot(&u)));
                }
            }
        }
        ObstacleTouch {
            touching,
            wrap_angle: angular_span(&mut angles),
        }
    }

    /// The particles of `nodes` at `x` that are inside a collider (rapier's point test), with
    /// how deep and the collider's plane there, sorted by (particle, collider handle).
    pub fn penetrations(&self, x: &[Vector3<f64>], nodes: &[usize]) -> Vec<Penetration> {
        let mut out = Vec::new();
        let Some(query) = self.query() else {
            return out;
        };
        for &i in nodes {
            let mut inside: Vec<ColliderHandle> =
                query.intersect_point(f32v(&x[i])).map(|(h, _)| h).collect();
            inside.sort_unstable_by_key(|h| h.into_raw_parts());
            for h in inside {
                let plane = self.plane(h, i, &x[i]);
                let depth = -plane.distance(&x[i]);
                if depth > 0.0 {
                    out.push(Penetration { depth, plane });
                }
            }
        }
        out
    }
}

/// Contacts with the design's obstacles at one instant (`World::obstacle_touch`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ObstacleTouch {
    /// Particles within the touch distance of an obstacle.
    pub touching: usize,
    /// Angle spanned by the touching particles about the first cylinder's axis, rad.
    pub wrap_angle: f64,
}

/// The smallest arc of the circle holding every angle (rad): 2π less the largest gap between
/// neighbours in angular order; 0 for fewer than two angles.
fn angular_span(angles: &mut [f64]) -> f64 {
    if angles.len() < 2 {
        return 0.0;
    }
    angles.sort_by(f64::total_cmp);
    let tau = std::f64::consts::TAU;
    let wrap_gap = angles[0] + tau - angles[angles.len() - 1];
    let largest = angles
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(wrap_gap, f64::max);
    tau - largest
}

fn f32v(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x as f32, v.y as f32, v.z as f32)
}

fn f64v(v: Vector) -> Vector3<f64> {
    Vector3::new(f64::from(v.x), f64::from(v.y), f64::from(v.z))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The wrap angle's span, across the branch cut, and the touch test on a cylinder along y:
    /// particles on its surface at known polar angles (reference: the construction).
    #[test]
    fn obstacle_touch_measures_the_arc() {
        let mut a = [3.0, -3.0, 2.9];
        assert!((angular_span(&mut a) - (std::f64::consts::TAU - 6.0 + 0.1)).abs() < 1e-12);
        assert_eq!(angular_span(&mut [1.0]), 0.0);
        let mut w = World::new(1.0);
        w.add_floor(0.5);
        let (centre, axis) = (Vector3::new(10.0, 0.0, 2.0), Vector3::y());
        let handle = w.add_cylinder(centre, axis, 2.0, 2.5, 0.5);
        w.obstacles.push(ObstacleCollider {
            handle,
            axis: Some((centre, axis)),
        });
        w.update();
        // On the surface from 30° to 150° of the x–z plane (over the top), one particle 0.5 mm
        // off it and one on the floor only: 5 touching, spanning 120°.
        let mut x: Vec<Vector3<f64>> = [30.0f64, 60.0, 90.0, 120.0, 150.0]
            .iter()
            .map(|d| centre + 2.0 * Vector3::new(d.to_radians().cos(), 0.3, d.to_radians().sin()))
            .collect();
        x.push(centre + Vector3::new(2.5, 0.0, 0.0));
        x.push(Vector3::new(0.0, 0.0, 0.0));
        let t = w.obstacle_touch(&x, 0.02);
        assert_eq!(t.touching, 5);
        assert!(
            (t.wrap_angle - 120f64.to_radians()).abs() < 1e-5,
            "{}",
            t.wrap_angle
        );
    }

    /// rapier's planes against the analytic distances of the same shapes (references: a
    /// cylinder's radial distance and a box face's offset), to rapier's f32 round-off.
    #[test]
    fn planes_match_the_analytic_shapes() {
        let mut w = World::new(1.0);
        let floor = w.add_floor(0.3);
        let cyl = w.add_cylinder(Vector3::new(0.0, 0.0, 2.0), Vector3::y(), 2.0, 2.5, 0.5);
        let bx = w.add_box(
            Vector3::new(10.0, 0.0, 3.0),
            Vector3::new(1.0, 2.0, 3.0),
            0.5,
        );
        w.update();
        // Floor: the exact plane z = 0 with normal +z, also for a particle exactly on it.
        for z in [0.0, -1e-5, 0.3] {
            let p = w.plane(floor, 0, &Vector3::new(1.234, -5.6, z));
            assert_eq!(p.normal, Vector3::z(), "z = {z}");
            assert_eq!(p.point.z, 0.0);
            assert_eq!(p.distance(&Vector3::new(1.234, -5.6, z)), z);
            assert!((p.friction - 0.3).abs() < 1e-7);
        }
        // Cylinder side, outside, just inside (the penalty's sag) and on the surface.
        for (x, d) in [(3.0, 1.0), (2.0 - 2e-5, -2e-5), (2.0, 0.0)] {
            let q = Vector3::new(x * 0.6, 0.7, 2.0 + x * 0.8);
            let p = w.plane(cyl, 0, &q);
            let radial = Vector3::new(0.6, 0.0, 0.8);
            assert!((p.normal - radial).norm() < 1e-5, "{x}: {:?}", p.normal);
            assert!((p.distance(&q) - d).abs() < 1e-6, "{x}: {}", p.distance(&q));
        }
        // Box face from inside: the nearest face's plane.
        let q = Vector3::new(10.0, 1.5, 3.0);
        let p = w.plane(bx, 0, &q);
        assert!((p.normal - Vector3::y()).norm() < 1e-6);
        assert!((p.distance(&q) + 0.5).abs() < 1e-6);
        // Ball (a shape the analytic obstacles did not have): radial normal, distance r − R.
        let ball = w.add_sphere(Vector3::new(-10.0, 5.0, 2.0), 2.0, 0.5);
        w.update();
        for (r, d) in [(2.5, 0.5), (2.0 - 3e-5, -3e-5), (2.0, 0.0)] {
            let dir = Vector3::new(0.48, 0.6, 0.64);
            let q = Vector3::new(-10.0, 5.0, 2.0) + r * dir;
            let p = w.plane(ball, 0, &q);
            assert!((p.normal - dir).norm() < 1e-5, "{r}: {:?}", p.normal);
            assert!((p.distance(&q) - d).abs() < 1e-6, "{r}: {}", p.distance(&q));
        }
        // Planes within a margin, sorted; the penetration test finds the inside ones.
        let x = vec![
            Vector3::new(0.0, 0.0, 4.0 + 0.05),
            Vector3::new(10.0, 1.5, 3.0),
            Vector3::new(5.0, 0.0, 2.0),
        ];
        let planes = w.contact_planes(&x, &[0, 1, 2], |_| 0.1);
        let pairs: Vec<(usize, ColliderHandle)> =
            planes.iter().map(|c| (c.node, c.collider)).collect();
        assert_eq!(pairs, vec![(0, cyl), (1, bx)]);
        let pen = w.penetrations(&x, &[0, 1, 2]);
        assert_eq!(pen.len(), 1);
        assert_eq!((pen[0].plane.node, pen[0].plane.collider), (1, bx));
        assert!((pen[0].depth - 0.5).abs() < 1e-6);
    }
}
