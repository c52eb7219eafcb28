//! Indexed triangle meshes: a welding builder that lifts planar triangulations to faces and
//! extrudes their boundaries to walls, and the final single-precision mesh that is checked and
//! written.
//!
//! Vertices weld by exact coordinates. Faces that meet share vertices because they are computed
//! from the same planar point and the same height function, so no tolerance is involved; the
//! final mesh is welded again after rounding to `f32` (the precision of STL), and the checks run
//! on exactly what is written.

use std::collections::HashMap;

use serde::Serialize;

use super::planar::Planar;

/// A part's surface as written: `f32` vertices (STL precision), counter-clockwise triangles
/// seen from outside.
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    pub vertices: Vec<[f32; 3]>,
    pub triangles: Vec<[u32; 3]>,
}

/// Axis-aligned bounds, mm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Bounds {
    pub min: [f64; 3],
    pub max: [f64; 3],
}

impl Mesh {
    pub fn point(&self, i: u32) -> [f64; 3] {
        self.vertices[i as usize].map(f64::from)
    }

    /// The unnormalised normal (twice the area times the unit normal) of triangle `t`.
    pub fn area_vector(&self, t: usize) -> [f64; 3] {
        let [a, b, c] = self.triangles[t].map(|i| self.point(i));
        cross(sub(b, a), sub(c, a))
    }

    /// Signed volume by the divergence theorem (positive for outward-oriented closed meshes).
    /// Summed about the bounding-box centre to keep rounding small.
    pub fn volume(&self) -> f64 {
        let o = self.centre();
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| sub(self.point(i), o));
                dot(a, cross(b, c)) / 6.0
            })
            .sum()
    }

    pub fn bounds(&self) -> Bounds {
        let mut min = [f64::INFINITY; 3];
        let mut max = [f64::NEG_INFINITY; 3];
        for v in &self.vertices {
            for k in 0..3 {
                min[k] = min[k].min(f64::from(v[k]));
                max[k] = max[k].max(f64::from(v[k]));
            }
        }
        Bounds { min, max }
    }

    fn centre(&self) -> [f64; 3] {
        let b = self.bounds();
        [0, 1, 2].map(|k| 0.5 * (b.min[k] + b.max[k]))
    }
}

/// Builds a mesh from faces and walls, welding vertices by exact position.
#[derive(Debug, Default)]
pub struct MeshBuilder {
    vertices: Vec<[f64; 3]>,
    index: HashMap<[u64; 3], u32>,
    triangles: Vec<[u32; 3]>,
}

impl MeshBuilder {
    pub fn new() -> MeshBuilder {
        MeshBuilder::default()
    }

    fn vertex(&mut self, p: [f64; 3]) -> u32 {
        let p = p.map(|c| c + 0.0);
        let k = p.map(f64::to_bits);
        if let Some(&i) = self.index.get(&k) {
            return i;
        }
        let i = self.vertices.len() as u32;
        self.vertices.push(p);
        self.index.insert(k, i);
        i
    }

    pub fn triangle(&mut self, a: [f64; 3], b: [f64; 3], c: [f64; 3]) {
        let t = [self.vertex(a), self.vertex(b), self.vertex(c)];
        self.triangles.push(t);
    }

    /// The selected triangles of `planar` lifted to `z(x, y)`; `up` keeps their
    /// counter-clockwise order (normal toward +z), otherwise they are reversed (toward −z).
    pub fn face(
        &mut self,
        planar: &Planar,
        select: impl Fn(u8) -> bool,
        z: impl Fn(f64, f64) -> f64,
        up: bool,
    ) {
        for (t, &g) in planar.triangles.iter().zip(&planar.groups) {
            if !select(g) {
                continue;
            }
            let [a, b, c] = t.map(|i| {
                let p = planar.point(i);
                [p[0], p[1], z(p[0], p[1])]
            });
            if up {
                self.triangle(a, b, c);
            } else {
                self.triangle(a, c, b);
            }
        }
    }

    /// Walls between `lo(x, y)` and `hi(x, y)` along directed planar edges (a → b, the
    /// selection on the left). `outward` puts the normal on the right of a → b, away from the
    /// selection: the selection's prism is solid. Otherwise the normal faces the selection.
    pub fn walls(
        &mut self,
        planar: &Planar,
        edges: &[[u32; 2]],
        lo: impl Fn(f64, f64) -> f64,
        hi: impl Fn(f64, f64) -> f64,
        outward: bool,
    ) {
        for e in edges {
            let (a, b) = (planar.point(e[0]), planar.point(e[1]));
            self.wall(a, b, &lo, &hi, outward);
        }
    }

    /// Walls along a closed loop of points (counter-clockwise: its inside on the left).
    pub fn loop_walls(
        &mut self,
        pts: &[[f64; 2]],
        lo: impl Fn(f64, f64) -> f64,
        hi: impl Fn(f64, f64) -> f64,
        outward: bool,
    ) {
        for k in 0..pts.len() {
            let (a, b) = (pts[k], pts[(k + 1) % pts.len()]);
            self.wall(a, b, &lo, &hi, outward);
        }
    }

    fn wall(
        &mut self,
        a: [f64; 2],
        b: [f64; 2],
        lo: &impl Fn(f64, f64) -> f64,
        hi: &impl Fn(f64, f64) -> f64,
        outward: bool,
    ) {
        let al = [a[0], a[1], lo(a[0], a[1])];
        let bl = [b[0], b[1], lo(b[0], b[1])];
        let bh = [b[0], b[1], hi(b[0], b[1])];
        let ah = [a[0], a[1], hi(a[0], a[1])];
        if outward {
            self.triangle(al, bl, bh);
            self.triangle(al, bh, ah);
        } else {
            self.triangle(al, bh, bl);
            self.triangle(al, ah, bh);
        }
    }

    /// The mesh as written: vertices rounded to `f32` and welded again.
    pub fn finish(self) -> Mesh {
        let mut vertices: Vec<[f32; 3]> = Vec::with_capacity(self.vertices.len());
        let mut index: HashMap<[u32; 3], u32> = HashMap::new();
        let remap: Vec<u32> = self
            .vertices
            .iter()
            .map(|v| {
                let p = v.map(|c| c as f32 + 0.0);
                *index.entry(p.map(f32::to_bits)).or_insert_with(|| {
                    vertices.push(p);
                    (vertices.len() - 1) as u32
                })
            })
            .collect();
        let triangles = self
            .triangles
            .iter()
            .map(|t| t.map(|i| remap[i as usize]))
            .collect();
        Mesh {
            vertices,
            triangles,
        }
    }
}

pub fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

pub fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

pub fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}
