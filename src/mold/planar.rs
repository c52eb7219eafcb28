//! Constrained triangulation of the planar faces of a mold: the cavity's plan region, parting
//! faces with holes, pin caps, marks.
//!
//! Every face of a mold part is either a planar region lifted to a height function or a wall
//! between two such faces. Building all faces from one vertex list per region, and walls from
//! the boundary edges of that same triangulation, is what makes the parts closed: two faces share
//! an edge exactly when they were built from the same two planar points.
//!
//! Input is "edge soup" with a group bit per edge; a flood fill across the triangulation XORs the
//! group bits of the constraint edges it crosses, so each triangle learns which loops enclose it
//! (even-odd per group). That supports holes, pieces and nested features without orientation
//! bookkeeping.

use std::collections::HashMap;

use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};

use super::MoldError;

/// A triangulated planar region; triangles counter-clockwise, each with its group bits.
#[derive(Debug, Clone)]
pub struct Planar {
    pub points: Vec<[f64; 2]>,
    pub triangles: Vec<[u32; 3]>,
    pub groups: Vec<u8>,
}

/// Collects points and constraint edges, then triangulates.
#[derive(Debug, Default)]
pub struct PlanarBuilder {
    points: Vec<[f64; 2]>,
    index: HashMap<[u64; 2], u32>,
    edges: Vec<[u32; 2]>,
    edge_groups: HashMap<[u32; 2], u8>,
}

fn key(a: u32, b: u32) -> [u32; 2] {
    if a < b { [a, b] } else { [b, a] }
}

impl PlanarBuilder {
    pub fn new() -> PlanarBuilder {
        PlanarBuilder::default()
    }

    /// The index of point `p`, added if new (exact coordinates; `-0.0` is `0.0`).
    pub fn point(&mut self, p: [f64; 2]) -> u32 {
        let p = [p[0] + 0.0, p[1] + 0.0];
        let k = [p[0].to_bits(), p[1].to_bits()];
        if let Some(&i) = self.index.get(&k) {
            return i;
        }
        let i = self.points.len() as u32;
        self.points.push(p);
        self.index.insert(k, i);
        i
    }

    pub fn edge(&mut self, a: [f64; 2], b: [f64; 2], group: u8) {
        let (ia, ib) = (self.point(a), self.point(b));
        if ia == ib {
            return;
        }
        let k = key(ia, ib);
        match self.edge_groups.get_mut(&k) {
            Some(g) => *g ^= group,
            None => {
                self.edge_groups.insert(k, group);
                self.edges.push(k);
            }
        }
    }

    /// A closed loop through `pts` (the last point joins the first).
    pub fn closed_loop(&mut self, pts: &[[f64; 2]], group: u8) {
        for k in 0..pts.len() {
            self.edge(pts[k], pts[(k + 1) % pts.len()], group);
        }
    }

    pub fn build(self) -> Result<Planar, MoldError> {
        let internal = |m: String| MoldError::Internal(format!("planar triangulation: {m}"));
        let vertices: Vec<Point2<f64>> = self
            .points
            .iter()
            .map(|p| Point2::new(p[0], p[1]))
            .collect();
        let edges: Vec<[usize; 2]> = self
            .edges
            .iter()
            .map(|e| [e[0] as usize, e[1] as usize])
            .collect();
        let mut conflicts = 0usize;
        let cdt = ConstrainedDelaunayTriangulation::<Point2<f64>>::try_bulk_load_cdt(
            vertices,
            edges,
            |_| conflicts += 1,
        )
        .map_err(|e| internal(format!("{e:?}")))?;
        if conflicts > 0 {
            return Err(internal(format!(
                "{conflicts} boundary edges cross each other"
            )));
        }
        if cdt.num_vertices() != self.points.len() {
            return Err(internal("duplicate points".into()));
        }
        // Group bits of each constraint edge the triangulation kept (it splits a constraint
        // only where a point lies exactly on it, which the callers avoid).
        let group_of = |a: usize, b: usize| -> Result<u8, MoldError> {
            self.edge_groups
                .get(&key(a as u32, b as u32))
                .copied()
                .ok_or_else(|| internal("a boundary edge was split".into()))
        };
        let nfaces = cdt.num_all_faces();
        let mut label: Vec<Option<u8>> = vec![None; nfaces];
        let mut stack = Vec::new();
        for e in cdt.convex_hull() {
            let inner = e.rev().face();
            let Some(f) = inner.as_inner() else { continue };
            let bits = if e.is_constraint_edge() {
                group_of(e.from().fix().index(), e.to().fix().index())?
            } else {
                0
            };
            let i = f.fix().index();
            if label[i].is_none() {
                label[i] = Some(bits);
                stack.push(f.fix());
            }
        }
        while let Some(fh) = stack.pop() {
            let f = cdt.face(fh);
            let bits = label[fh.index()].unwrap_or(0);
            for e in f.adjacent_edges() {
                let Some(n) = e.rev().face().as_inner() else {
                    continue;
                };
                let j = n.fix().index();
                if label[j].is_some() {
                    continue;
                }
                let crossing = if e.is_constraint_edge() {
                    group_of(e.from().fix().index(), e.to().fix().index())?
                } else {
                    0
                };
                label[j] = Some(bits ^ crossing);
                stack.push(n.fix());
            }
        }
        let mut triangles = Vec::with_capacity(cdt.num_inner_faces());
        let mut groups = Vec::with_capacity(cdt.num_inner_faces());
        for f in cdt.inner_faces() {
            let v = f.vertices();
            triangles.push([
                v[0].fix().index() as u32,
                v[1].fix().index() as u32,
                v[2].fix().index() as u32,
            ]);
            groups.push(label[f.fix().index()].unwrap_or(0));
        }
        Ok(Planar {
            points: self.points,
            triangles,
            groups,
        })
    }
}

impl Planar {
    /// Directed boundary edges of the selected triangles, the selection on their left, in a
    /// deterministic order.
    pub fn boundary(&self, select: impl Fn(u8) -> bool) -> Vec<[u32; 2]> {
        let mut inside: HashMap<[u32; 2], ()> = HashMap::new();
        for (t, &g) in self.triangles.iter().zip(&self.groups) {
            if select(g) {
                for k in 0..3 {
                    inside.insert([t[k], t[(k + 1) % 3]], ());
                }
            }
        }
        let mut out = Vec::new();
        for (t, &g) in self.triangles.iter().zip(&self.groups) {
            if select(g) {
                for k in 0..3 {
                    let (a, b) = (t[k], t[(k + 1) % 3]);
                    if !inside.contains_key(&[b, a]) {
                        out.push([a, b]);
                    }
                }
            }
        }
        out
    }

    pub fn point(&self, i: u32) -> [f64; 2] {
        self.points[i as usize]
    }
}

/// A regular polygon approximating a circle, counter-clockwise.
pub fn circle(center: [f64; 2], radius: f64, segments: usize) -> Vec<[f64; 2]> {
    (0..segments)
        .map(|k| {
            let t = std::f64::consts::TAU * k as f64 / segments as f64;
            [center[0] + radius * t.cos(), center[1] + radius * t.sin()]
        })
        .collect()
}

/// The axis-aligned rectangle `[x0, x1] × [y0, y1]`, counter-clockwise.
pub fn rectangle(min: [f64; 2], max: [f64; 2]) -> Vec<[f64; 2]> {
    vec![min, [max[0], min[1]], max, [min[0], max[1]]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_with_hole_keeps_the_annulus() {
        let mut b = PlanarBuilder::new();
        b.closed_loop(&rectangle([0.0, 0.0], [4.0, 4.0]), 1);
        b.closed_loop(&rectangle([1.0, 1.0], [2.0, 2.0]), 2);
        let p = b.build().unwrap();
        let area = |sel: u8| -> f64 {
            p.triangles
                .iter()
                .zip(&p.groups)
                .filter(|(_, g)| **g == sel)
                .map(|(t, _)| {
                    let [a, b, c] = t.map(|i| p.point(i));
                    0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))
                })
                .sum()
        };
        // Counter-clockwise triangles: positive areas; 16 − 1 in the annulus, 1 in the hole.
        assert!((area(1) - 15.0).abs() < 1e-12);
        assert!((area(3) - 1.0).abs() < 1e-12);
        assert_eq!(p.boundary(|g| g == 1).len(), 8);
    }
}
