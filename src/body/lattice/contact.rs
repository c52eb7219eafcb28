//! Self-contact of the gel's surface: a folding body must not pass through itself (docs/physics.md §3.2: the
//! book's 2-D model let the tips pass through each other; gelcad's 3-D body does not).
//!
//! Every surface node is kept off every surface triangle (each surface quad split along one
//! diagonal) that does not belong to its own neighbourhood, by an IPC-style barrier (Li et al.
//! 2020) added to the step's incremental potential (`elastic`), so Newton sees contact forces
//! and their stiffness exactly like the springs':
//!
//! ```text
//! E = κ Σ b(d),   b(d) = −(d − d̂)² ln(d / d̂) for d < d̂, 0 beyond,
//! ```
//!
//! d the distance from the node to the triangle. b grows without bound as d → 0, and the line
//! search never lets a pair cross (a conservative continuous-collision bound, [`SelfContact::
//! max_step`]), so no surface node can reach the far side of a face however hard the body is
//! driven — what a penalty with a margin cannot promise. Edge–edge crossings are not checked:
//! with the lattice's quads (1 mm) against the margin (0.1 mm) a face pressed onto another is
//! held by its nodes first.
//!
//! Exclusions: a node never sees a triangle of a quad one of whose corners is the node itself or
//! one of its spring neighbours (the corners of its own cells): those pairs are held apart by the
//! cells themselves (an inverted cell stops the run, `elastic::StepError::Inverted`).
//!
//! Broad phase: parry3d's BVH over the triangles' boxes, each grown by d̂ plus half a *reach*
//! r, queried with each node's box grown by r/2, around reference positions. While no node has
//! moved more than r/2 from its reference, a pair outside the candidate list is farther apart
//! than d̂ and contributes nothing; the Newton solver keeps every trial inside that ball
//! (`max_step`) and the list is rebuilt once a node has used half of it. On a flat body the
//! only boxes that overlap are those of neighbours, so nothing is left (checked by
//! `tests/lattice_contact.rs`). Candidates are sorted, so results do not depend on the BVH's
//! internal order.
//!
//! Friction between two parts of the body is not modelled (the floor's and obstacles' is).

use nalgebra::Vector3;
use parry3d::bounding_volume::Aabb;
use parry3d::partitioning::{Bvh, BvhBuildStrategy};

use crate::geometry::mesh::Mesh;

/// The margin d̂ in units of the lattice's shortest edge: contacts act within a tenth of a cell,
/// well below what the observables resolve, and far enough from zero that the barrier's
/// stiffness at the settled gap stays within a few decades of the springs'.
pub const MARGIN_PER_EDGE: f64 = 0.1;

/// The broad phase's reach r in units of the shortest edge: a node may move r/2 between
/// rebuilds of the candidate list. Half a cell keeps the boxes of a flat body's non-neighbours
/// apart (they are at least one cell away) while typical steps (≤ 0.1 mm) need no rebuild.
pub const REACH_PER_EDGE: f64 = 0.5;

/// How far a pair may close in one line-search trial, as a fraction of its present distance
/// (conservative advancement: the barrier then stops it long before it could touch).
const CCD_FRACTION: f64 = 0.8;

/// One node–triangle pair within the margin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Touch {
    /// The node, then the triangle's corners.
    pub nodes: [usize; 4],
    /// ∂d/∂x of each of the four nodes is `coefficients[i] · normal`.
    pub coefficients: [f64; 4],
    /// Unit vector from the triangle's closest point to the node.
    pub normal: Vector3<f64>,
    /// κ b'(d) and κ b''(d).
    pub slope: f64,
    pub curvature: f64,
}

/// The body's self-contact: surface triangles, exclusions, barrier and broad phase.
#[derive(Debug, Clone)]
pub struct SelfContact {
    /// Surface triangles (node indices) and, for each, the four corners of its quad.
    triangles: Vec<[usize; 3]>,
    quads: Vec<[usize; 4]>,
    /// Surface nodes, ascending.
    nodes: Vec<usize>,
    /// Spring neighbours of each node, ascending (the node itself excluded).
    neighbours: Vec<Vec<usize>>,
    /// The margin d̂, mm.
    pub margin: f64,
    /// The barrier's stiffness κ, mg/s².
    pub stiffness: f64,
    /// The broad phase's reach r, mm.
    pub reach: f64,
    /// Positions the candidate list was built around.
    reference: Vec<Vector3<f64>>,
    /// (node, triangle) pairs whose boxes overlapped, sorted.
    candidates: Vec<(usize, usize)>,
    /// How many times the candidate list was rebuilt (solver effort).
    pub rebuilds: u64,
}

impl SelfContact {
    /// The self-contact of a body with mesh `mesh`, springs between `springs` (node pairs),
    /// world positions `x` at rest, Young's modulus `e` (mg/(mm·s²)).
    pub fn new(
        mesh: &Mesh,
        springs: impl IntoIterator<Item = (usize, usize)>,
        x: &[Vector3<f64>],
        e: f64,
    ) -> SelfContact {
        let n = x.len();
        let mut neighbours = vec![Vec::new(); n];
        let mut shortest = f64::INFINITY;
        for (a, b) in springs {
            neighbours[a].push(b);
            neighbours[b].push(a);
            shortest = shortest.min((x[a] - x[b]).norm());
        }
        neighbours.iter_mut().for_each(|v| {
            v.sort_unstable();
            v.dedup()
        });
        let mut triangles = Vec::with_capacity(2 * mesh.faces.len());
        let mut quads = Vec::with_capacity(2 * mesh.faces.len());
        let mut nodes = Vec::new();
        for f in &mesh.faces {
            let [a, b, c, d] = f.nodes;
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
            quads.push(f.nodes);
            quads.push(f.nodes);
            nodes.extend_from_slice(&f.nodes);
        }
        nodes.sort_unstable();
        nodes.dedup();
        if !shortest.is_finite() {
            shortest = 1.0;
        }
        // Stiffness: at half the margin the barrier pushes with ≈ 1.19 κ d̂; κ = E·l makes that
        // the force of a lattice spring (k ~ E·l) compressed by about the margin, the same
        // scale as the floor's penalty (`Scene::new`). The barrier's growth does the rest.
        let mut contact = SelfContact {
            triangles,
            quads,
            nodes,
            neighbours,
            margin: MARGIN_PER_EDGE * shortest,
            stiffness: e * shortest,
            reach: REACH_PER_EDGE * shortest,
            reference: x.to_vec(),
            candidates: Vec::new(),
            rebuilds: 0,
        };
        // A body whose non-neighbouring surfaces are closer than 2 d̂ at rest (a narrow cut, a
        // thin tip) gets a smaller margin, so that nothing touches before anything moves.
        contact.rebuild(x);
        let closest = contact
            .candidates
            .iter()
            .map(|&(p, t)| contact.distance(x, p, t).0)
            .fold(f64::INFINITY, f64::min);
        if closest < 2.0 * contact.margin {
            contact.margin = 0.5 * closest;
        }
        contact.rebuilds = 0;
        contact
    }

    /// Whether triangle `t` is out of node `p`'s own neighbourhood.
    fn sees(&self, p: usize, t: usize) -> bool {
        let near = &self.neighbours[p];
        !self.quads[t]
            .iter()
            .any(|&q| q == p || near.binary_search(&q).is_ok())
    }

    /// Rebuilds the candidate list around `x`.
    pub fn rebuild(&mut self, x: &[Vector3<f64>]) {
        self.rebuilds += 1;
        self.reference.clear();
        self.reference.extend_from_slice(x);
        let half = 0.5 * self.reach;
        let grow = (half + self.margin) as f32;
        let boxes = self.triangles.iter().map(|t| {
            let mut lo = x[t[0]];
            let mut hi = x[t[0]];
            for &v in &t[1..] {
                lo = lo.inf(&x[v]);
                hi = hi.sup(&x[v]);
            }
            aabb(&lo, &hi, grow)
        });
        let bvh = Bvh::from_iter(BvhBuildStrategy::Binned, boxes.enumerate());
        self.candidates.clear();
        for &p in &self.nodes {
            let query = aabb(&x[p], &x[p], half as f32);
            for t in bvh.intersect_aabb(&query) {
                let t = t as usize;
                if self.sees(p, t) {
                    self.candidates.push((p, t));
                }
            }
        }
        self.candidates.sort_unstable();
    }

    /// Number of candidate pairs (the broad phase's output).
    pub fn candidates(&self) -> usize {
        self.candidates.len()
    }

    /// Rebuilds the candidates if `x` has used half the reach, and returns whether it did.
    pub fn refresh(&mut self, x: &[Vector3<f64>]) -> bool {
        let used = self.moved(x);
        if used > 0.25 * self.reach {
            self.rebuild(x);
            true
        } else {
            false
        }
    }

    /// Largest distance of a node from its reference position.
    fn moved(&self, x: &[Vector3<f64>]) -> f64 {
        x.iter()
            .zip(&self.reference)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).norm()))
    }

    /// The largest fraction of the move `dx` (per node, zero for pinned ones) that keeps every
    /// node within r/2 of its reference and lets no candidate pair close by more than
    /// `CCD_FRACTION` of its distance (the closest point of a triangle moves no more than its
    /// fastest corner, so the distance falls by at most |Δp| + max|Δv|).
    pub fn max_step(&self, x: &[Vector3<f64>], dx: &[Vector3<f64>]) -> f64 {
        let half = 0.5 * self.reach;
        let mut alpha: f64 = 1.0;
        for ((p, d), r) in x.iter().zip(dx).zip(&self.reference) {
            let step = d.norm();
            if step > 0.0 {
                let room = (half - (p - r).norm()).max(0.0);
                alpha = alpha.min(room / step);
            }
        }
        for &(p, t) in &self.candidates {
            let closing = dx[p].norm()
                + self.triangles[t]
                    .iter()
                    .map(|&v| dx[v].norm())
                    .fold(0.0, f64::max);
            if closing > 0.0 {
                let (d, _, _) = self.distance(x, p, t);
                alpha = alpha.min(CCD_FRACTION * d / closing);
            }
        }
        alpha
    }

    /// Distance from node `p` to triangle `t` and the closest point's barycentric weights.
    fn distance(&self, x: &[Vector3<f64>], p: usize, t: usize) -> (f64, [f64; 3], Vector3<f64>) {
        let [a, b, c] = self.triangles[t].map(|v| x[v]);
        let w = closest_on_triangle(&x[p], &a, &b, &c);
        let q = a * w[0] + b * w[1] + c * w[2];
        let v = x[p] - q;
        (v.norm(), w, v)
    }

    /// Barrier energy at `x` (infinite if a pair touches).
    pub fn energy(&self, x: &[Vector3<f64>]) -> f64 {
        let mut e = 0.0;
        for &(p, t) in &self.candidates {
            let (d, _, _) = self.distance(x, p, t);
            if d < self.margin {
                e += self.stiffness * barrier(d, self.margin);
            }
        }
        e
    }

    /// Calls `f` for every pair within the margin at `x`, in candidate order.
    pub fn for_each_touch(&self, x: &[Vector3<f64>], mut f: impl FnMut(&Touch)) {
        for &(p, t) in &self.candidates {
            let (d, w, v) = self.distance(x, p, t);
            if d >= self.margin || d <= 0.0 {
                continue;
            }
            let [a, b, c] = self.triangles[t];
            f(&Touch {
                nodes: [p, a, b, c],
                coefficients: [1.0, -w[0], -w[1], -w[2]],
                normal: v / d,
                slope: self.stiffness * barrier_slope(d, self.margin),
                curvature: self.stiffness * barrier_curvature(d, self.margin),
            });
        }
    }

    /// Surface nodes within the margin of a triangle they can see (the `self_contacts`
    /// observable).
    pub fn touching_nodes(&self, x: &[Vector3<f64>]) -> usize {
        let mut last = usize::MAX;
        let mut count = 0;
        for &(p, t) in &self.candidates {
            if p != last && self.distance(x, p, t).0 < self.margin {
                count += 1;
                last = p;
            }
        }
        count
    }

    /// Pairs of nodes the contact Hessian may couple (node, triangle corner), for the solver's
    /// matrix structure.
    pub fn couplings(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        self.candidates
            .iter()
            .flat_map(|&(p, t)| self.triangles[t].iter().map(move |&v| (p, v)))
    }
}

fn aabb(lo: &Vector3<f64>, hi: &Vector3<f64>, grow: f32) -> Aabb {
    // f32 boxes, widened by one f32 ulp-scale slack so rounding cannot drop a pair.
    let slack = 1e-5 * (1.0 + lo.abs().max().max(hi.abs().max())) as f32;
    let g = grow + slack;
    Aabb::new(
        parry3d::math::Vector::new(lo.x as f32 - g, lo.y as f32 - g, lo.z as f32 - g),
        parry3d::math::Vector::new(hi.x as f32 + g, hi.y as f32 + g, hi.z as f32 + g),
    )
}

/// IPC's barrier b(d) for d < d̂ (zero beyond, infinite at and below zero).
pub fn barrier(d: f64, dhat: f64) -> f64 {
    if d <= 0.0 {
        f64::INFINITY
    } else if d >= dhat {
        0.0
    } else {
        -(d - dhat) * (d - dhat) * (d / dhat).ln()
    }
}

/// b'(d) (negative: the barrier pushes apart).
pub fn barrier_slope(d: f64, dhat: f64) -> f64 {
    if d >= dhat {
        return 0.0;
    }
    let s = d - dhat;
    -2.0 * s * (d / dhat).ln() - s * s / d
}

/// b''(d) (positive).
pub fn barrier_curvature(d: f64, dhat: f64) -> f64 {
    if d >= dhat {
        return 0.0;
    }
    let s = d - dhat;
    -2.0 * (d / dhat).ln() - 4.0 * s / d + s * s / (d * d)
}

/// Barycentric weights of the point of triangle (a, b, c) closest to p (Ericson, Real-Time
/// Collision Detection, 5.1.5).
pub fn closest_on_triangle(
    p: &Vector3<f64>,
    a: &Vector3<f64>,
    b: &Vector3<f64>,
    c: &Vector3<f64>,
) -> [f64; 3] {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(&ap);
    let d2 = ac.dot(&ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return [1.0, 0.0, 0.0];
    }
    let bp = p - b;
    let d3 = ab.dot(&bp);
    let d4 = ac.dot(&bp);
    if d3 >= 0.0 && d4 <= d3 {
        return [0.0, 1.0, 0.0];
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return [1.0 - v, v, 0.0];
    }
    let cp = p - c;
    let d5 = ab.dot(&cp);
    let d6 = ac.dot(&cp);
    if d6 >= 0.0 && d5 <= d6 {
        return [0.0, 0.0, 1.0];
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return [1.0 - w, 0.0, w];
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return [0.0, 1.0 - w, w];
    }
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    [1.0 - v - w, v, w]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn barrier_derivatives_match_finite_differences() {
        // Reference: central differences of b, relative error ≤ 1e-6.
        let dhat = 0.1;
        for &d in &[0.01, 0.03, 0.05, 0.09] {
            let h = 1e-7;
            let fd = (barrier(d + h, dhat) - barrier(d - h, dhat)) / (2.0 * h);
            let s = barrier_slope(d, dhat);
            assert!((fd - s).abs() <= 1e-6 * s.abs(), "b' at {d}: {s} vs {fd}");
            let fd2 = (barrier_slope(d + h, dhat) - barrier_slope(d - h, dhat)) / (2.0 * h);
            let c = barrier_curvature(d, dhat);
            assert!(
                (fd2 - c).abs() <= 1e-5 * c.abs(),
                "b'' at {d}: {c} vs {fd2}"
            );
        }
        assert_eq!(barrier(0.2, dhat), 0.0);
        assert!(barrier(0.0, dhat).is_infinite());
    }

    #[test]
    fn closest_points_on_a_triangle() {
        // Reference: the unit right triangle in z = 0, points over each Voronoi region.
        let (a, b, c) = (Vector3::zeros(), Vector3::x(), Vector3::y());
        let check = |p: Vector3<f64>, q: Vector3<f64>| {
            let w = closest_on_triangle(&p, &a, &b, &c);
            let got = a * w[0] + b * w[1] + c * w[2];
            assert!((got - q).norm() < 1e-12, "{p:?}: {got:?} vs {q:?}");
        };
        check(Vector3::new(0.2, 0.2, 1.0), Vector3::new(0.2, 0.2, 0.0));
        check(Vector3::new(-1.0, -1.0, 0.5), a);
        check(Vector3::new(2.0, -0.5, 0.0), b);
        check(Vector3::new(0.5, -1.0, 0.0), Vector3::new(0.5, 0.0, 0.0));
        check(Vector3::new(1.0, 1.0, 0.0), Vector3::new(0.5, 0.5, 0.0));
        check(Vector3::new(-0.5, 0.5, 3.0), Vector3::new(0.0, 0.5, 0.0));
    }
}
