//! Volumetric particle lattice of a gel body: the mesh the 3-D mass-spring model runs on.
//!
//! The body's region is covered by a square-ish grid of spacing close to `resolution` (the
//! bounding box is divided into a whole number of cells, so straight edges of rectangles, beams
//! and crosses fall on grid lines). A grid cell belongs to the body when its centre lies in the
//! region; nodes on the cells' outer boundary are then snapped onto the outline (when that moves
//! them less than half a cell and leaves every cell well shaped), so slanted edges such as star
//! rays are followed rather than staircased. Through the thickness `layers` particle layers are
//! spaced evenly between the real bottom and top faces at each node, so wave faces on either
//! side are carried by the particles themselves (docs/physics.md §5.1).
//!
//! Each in-plane cell and pair of neighbouring layers forms one hexahedron. Its 12 edges and 12
//! face diagonals are springs (a cube whose faces are all triangulated is rigid, so no body
//! diagonals are needed); each spring records the volume of the cells that share it, from which
//! the body derives its stiffness (`k ∝ E · volume / l²`, see `body::lattice::elastic`).
//! The outer faces of the hexahedra are the surface elements: each carries its own adsorption
//! state in the active model, with its outward normal, tagged top, bottom or side.
//!
//! Everything here is in the gel frame (mm) and deterministic: nodes, cells, springs and faces
//! come out in the same order for the same input.

use std::collections::BTreeMap;

use nalgebra::{Point3, Vector3};

use super::GelShape;

/// Why a lattice cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeshError {
    #[error("simulate.resolution must be a positive number of mm, got {}", crate::num::num(*.0))]
    Resolution(f64),
    #[error(
        "simulate.layers must be at least 2 (a body needs two particle layers to bend), got {0}"
    )]
    Layers(u32),
    #[error(
        "the lattice would have {} cells (more than {limit}); increase simulate.resolution \
         (now {} mm) or reduce simulate.layers (now {layers})",
        crate::num::num(*.cells),
        crate::num::num(*.resolution)
    )]
    TooLarge {
        /// Counted in f64: 1e-300 mm would overflow any integer.
        cells: f64,
        limit: usize,
        resolution: f64,
        layers: usize,
    },
    #[error(
        "no grid cell of {dx:.3} x {dy:.3} mm has its centre inside the body; reduce \
         simulate.resolution below the body's narrowest part"
    )]
    Empty { dx: f64, dy: f64 },
    #[error(
        "the body is thinner than zero at ({x:.3}, {y:.3}) mm (top below bottom); check the \
         thickness"
    )]
    Inverted { x: f64, y: f64 },
}

/// Which face of the body a surface element lies on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum FaceTag {
    Top,
    Bottom,
    Side,
}

impl FaceTag {
    /// Number written to VTK files (0 top, 1 bottom, 2 side).
    pub fn code(self) -> u8 {
        match self {
            FaceTag::Top => 0,
            FaceTag::Bottom => 1,
            FaceTag::Side => 2,
        }
    }
}

/// The geometric role of a spring in its hexahedra; the body gives each kind its own weight.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum SpringKind {
    /// A cell edge in the plane of a layer (along x or y).
    EdgeInPlane,
    /// A cell edge through the thickness (between layers).
    EdgeThrough,
    /// A diagonal of a cell face lying in a layer.
    DiagonalInPlane,
    /// A diagonal of a cell's side face (crossing between layers).
    DiagonalThrough,
}

/// A spring between two nodes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshSpring {
    pub a: usize,
    pub b: usize,
    pub kind: SpringKind,
    /// Rest length in the as-built body, mm.
    pub rest: f64,
    /// Sum of the volumes of the cells this spring belongs to, mm³.
    pub volume: f64,
}

/// An outer face of a hexahedron: four nodes counter-clockwise seen from outside.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceFace {
    pub nodes: [usize; 4],
    pub tag: FaceTag,
}

/// The particle lattice of one body, in the gel frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    /// Node positions, mm. Node `column * layers + k` is layer `k` (0 = bottom) of column `column`.
    pub nodes: Vec<Point3<f64>>,
    /// Particle layers through the thickness.
    pub layers: usize,
    /// In-plane positions of the node columns, mm.
    pub columns: Vec<[f64; 2]>,
    /// Grid spacing actually used, mm (the bounding box divided into whole cells).
    pub spacing: [f64; 2],
    /// Hexahedra in VTK order: bottom quad counter-clockwise seen from +z, then the top quad.
    pub cells: Vec<[usize; 8]>,
    /// Volume of each cell, mm³.
    pub cell_volumes: Vec<f64>,
    /// Volume lumped to each node (one eighth of each cell it belongs to), mm³.
    pub node_volumes: Vec<f64>,
    pub springs: Vec<MeshSpring>,
    pub faces: Vec<SurfaceFace>,
}

/// More cells than this is certainly a mistake in `resolution` for gels of the book's size.
const MAX_CELLS: usize = 200_000;

/// Particle layers of a design's lattice: `simulate.layers` when the design sets it, else as
/// many as keep the cells about as tall as they are wide at the body's thinnest part
/// (1 + h_min / resolution, rounded, at least 2), so that refining `simulate.resolution`
/// refines the thickness with it. The thinnest part sets it because that is where a body bends
/// (docs/physics.md §5.1: thin parts are the actuators); thicker parts get taller cells, and
/// a count per column is a known gap (docs/VALIDATION.md "Stable ranges"). Cells much
/// taller than wide are shear-soft; [`finest_resolution`] bounds an explicit count.
pub fn layers_for(shape: &GelShape, resolution: f64, layers: Option<u32>) -> u32 {
    layers.unwrap_or_else(|| {
        let h = shape.min_thickness(resolution.max(1e-3));
        if !(h.is_finite() && resolution > 0.0) {
            return 2;
        }
        (1.0 + (h / resolution).round()).clamp(2.0, 1.0e6) as u32
    })
}

/// The finest in-plane resolution `layers` particle layers support on a body whose thinnest
/// part is `h` mm thick, mm: cells at most [`MAX_CELL_ASPECT`] times taller than wide there.
/// Finer, refining the plane alone makes a free gel bend less, not converge
/// (docs/VALIDATION.md "Stable ranges").
pub fn finest_resolution(h: f64, layers: u32) -> f64 {
    h / (MAX_CELL_ASPECT * (layers.max(2) - 1) as f64)
}

/// Cell height over width an explicit `simulate.layers` may reach. Measured on free-a-minus
/// (1 mm thick, two layers): at aspect 2 (0.5 mm) its centre rises 7.5 % less than at aspect
/// 1, at 4 (0.25 mm) 15 % less, the wrong way; the book's cantilever table at 1 mm and two
/// layers (aspects 1.2–1.4) sags within 10 % of the measured values.
pub const MAX_CELL_ASPECT: f64 = 1.5;

impl Mesh {
    /// The same lattice with each column's thickness scaled by `factor[column]` from its
    /// bottom node (seeded imperfections, `simulate.scatter`: a gel cast on a flat face keeps
    /// that face flat, the scatter is in its top): node heights, cell and node volumes, and the
    /// springs' rest lengths and volumes follow.
    pub fn with_thickness_factors(mut self, factor: &[f64]) -> Mesh {
        let layers = self.layers;
        for (c, &f) in factor.iter().enumerate().take(self.columns.len()) {
            let col = &mut self.nodes[c * layers..(c + 1) * layers];
            let bottom = col[0].z;
            for p in col.iter_mut() {
                p.z = bottom + (p.z - bottom) * f;
            }
        }
        self.cell_volumes = self
            .cells
            .iter()
            .map(|c| hex_volume(&self.nodes, c))
            .collect();
        self.node_volumes = vec![0.0; self.nodes.len()];
        let index: std::collections::HashMap<(usize, usize), usize> = self
            .springs
            .iter()
            .enumerate()
            .map(|(i, s)| ((s.a, s.b), i))
            .collect();
        for s in &mut self.springs {
            s.volume = 0.0;
        }
        for (c, &v) in self.cells.iter().zip(&self.cell_volumes) {
            for &n in c {
                self.node_volumes[n] += v / 8.0;
            }
            for (a, b, _) in cell_springs(c) {
                if let Some(&i) = index.get(&(a.min(b), a.max(b))) {
                    self.springs[i].volume += v;
                }
            }
        }
        for s in &mut self.springs {
            s.rest = (self.nodes[s.a] - self.nodes[s.b]).norm();
        }
        self
    }

    /// The lattice of a design's gel: `simulate.resolution` with [`layers_for`]'s layers.
    pub fn for_design(
        shape: &GelShape,
        simulate: &crate::design::Simulate,
    ) -> Result<Mesh, MeshError> {
        Mesh::build(
            shape,
            simulate.resolution,
            layers_for(shape, simulate.resolution, simulate.layers),
        )
    }

    /// Builds the lattice of `shape` with in-plane spacing close to `resolution` (mm) and
    /// `layers` particle layers through the thickness.
    pub fn build(shape: &GelShape, resolution: f64, layers: u32) -> Result<Mesh, MeshError> {
        if !(resolution.is_finite() && resolution > 0.0) {
            return Err(MeshError::Resolution(resolution));
        }
        if layers < 2 {
            return Err(MeshError::Layers(layers));
        }
        let layers = layers as usize;
        let (lo, hi) = shape.bounds();
        let span = [hi[0] - lo[0], hi[1] - lo[1]];
        let count = |s: f64| (s / resolution).round().max(1.0);
        let estimate = count(span[0]) * count(span[1]) * (layers - 1) as f64;
        if estimate > MAX_CELLS as f64 {
            return Err(MeshError::TooLarge {
                cells: estimate,
                limit: MAX_CELLS,
                resolution,
                layers,
            });
        }
        let (nx, ny) = (count(span[0]) as usize, count(span[1]) as usize);
        let (dx, dy) = (span[0] / nx as f64, span[1] / ny as f64);
        let grid = |i: usize, j: usize| [lo[0] + i as f64 * dx, lo[1] + j as f64 * dy];

        // Cells whose centre is inside, in (i, j) order.
        let mut kept = Vec::new();
        for i in 0..nx {
            for j in 0..ny {
                let c = grid(i, j);
                if shape.contains(c[0] + 0.5 * dx, c[1] + 0.5 * dy) {
                    kept.push((i, j));
                }
            }
        }
        if kept.is_empty() {
            return Err(MeshError::Empty { dx, dy });
        }
        // Node columns: corners of kept cells, numbered in (i, j) order.
        let mut column_of: BTreeMap<(usize, usize), usize> = BTreeMap::new();
        for &(i, j) in &kept {
            for (di, dj) in [(0, 0), (1, 0), (1, 1), (0, 1)] {
                column_of.insert((i + di, j + dj), 0);
            }
        }
        let mut columns = Vec::with_capacity(column_of.len());
        for (n, ((i, j), idx)) in column_of.iter_mut().enumerate() {
            *idx = n;
            columns.push(grid(*i, *j));
        }
        let quads: Vec<[usize; 4]> = kept
            .iter()
            .map(|&(i, j)| {
                [
                    column_of[&(i, j)],
                    column_of[&(i + 1, j)],
                    column_of[&(i + 1, j + 1)],
                    column_of[&(i, j + 1)],
                ]
            })
            .collect();

        // Boundary edges of the kept-cell set: in-plane edges used by exactly one quad.
        let mut edge_use: BTreeMap<(usize, usize), (usize, [usize; 2])> = BTreeMap::new();
        for quad in &quads {
            for e in 0..4 {
                let (a, b) = (quad[e], quad[(e + 1) % 4]);
                edge_use
                    .entry((a.min(b), a.max(b)))
                    .or_insert((0, [a, b]))
                    .0 += 1;
            }
        }
        let boundary: Vec<[usize; 2]> = edge_use
            .values()
            .filter(|(n, _)| *n == 1)
            .map(|(_, e)| *e)
            .collect();
        snap_to_outline(shape, &mut columns, &quads, &boundary, dx.min(dy));

        // Nodes: each column from the bottom face to the top face.
        let mut nodes = Vec::with_capacity(columns.len() * layers);
        for c in &columns {
            let (zb, zt) = (shape.z_bottom(c[0], c[1]), shape.z_top(c[0], c[1]));
            if zt.is_nan() || zb.is_nan() || zt <= zb {
                return Err(MeshError::Inverted { x: c[0], y: c[1] });
            }
            for k in 0..layers {
                let f = k as f64 / (layers - 1) as f64;
                nodes.push(Point3::new(c[0], c[1], zb + f * (zt - zb)));
            }
        }
        let node = |column: usize, k: usize| column * layers + k;

        let mut cells = Vec::with_capacity(quads.len() * (layers - 1));
        for q in &quads {
            for k in 0..layers - 1 {
                cells.push([
                    node(q[0], k),
                    node(q[1], k),
                    node(q[2], k),
                    node(q[3], k),
                    node(q[0], k + 1),
                    node(q[1], k + 1),
                    node(q[2], k + 1),
                    node(q[3], k + 1),
                ]);
            }
        }
        let cell_volumes: Vec<f64> = cells.iter().map(|c| hex_volume(&nodes, c)).collect();
        let mut node_volumes = vec![0.0; nodes.len()];
        for (c, v) in cells.iter().zip(&cell_volumes) {
            for &n in c {
                node_volumes[n] += v / 8.0;
            }
        }

        // Springs: edges and face diagonals of every cell, merged across shared cells.
        let mut springs: BTreeMap<(usize, usize), (SpringKind, f64)> = BTreeMap::new();
        let mut add = |a: usize, b: usize, kind: SpringKind, v: f64| {
            springs.entry((a.min(b), a.max(b))).or_insert((kind, 0.0)).1 += v;
        };
        for (c, &v) in cells.iter().zip(&cell_volumes) {
            for (a, b, kind) in cell_springs(c) {
                add(a, b, kind, v);
            }
        }
        let springs = springs
            .into_iter()
            .map(|((a, b), (kind, volume))| MeshSpring {
                a,
                b,
                kind,
                rest: (nodes[a] - nodes[b]).norm(),
                volume,
            })
            .collect();

        // Surface faces: bottom and top of each column of cells, and the sides along the
        // boundary edges (oriented a → b counter-clockwise around the kept cells, so the
        // outward normal is (b − a) × z).
        let mut faces = Vec::new();
        for q in &quads {
            faces.push(SurfaceFace {
                nodes: [node(q[0], 0), node(q[3], 0), node(q[2], 0), node(q[1], 0)],
                tag: FaceTag::Bottom,
            });
            let t = layers - 1;
            faces.push(SurfaceFace {
                nodes: [node(q[0], t), node(q[1], t), node(q[2], t), node(q[3], t)],
                tag: FaceTag::Top,
            });
        }
        for [a, b] in &boundary {
            for k in 0..layers - 1 {
                faces.push(SurfaceFace {
                    nodes: [node(*a, k), node(*b, k), node(*b, k + 1), node(*a, k + 1)],
                    tag: FaceTag::Side,
                });
            }
        }
        Ok(Mesh {
            nodes,
            layers,
            columns,
            spacing: [dx, dy],
            cells,
            cell_volumes,
            node_volumes,
            springs,
            faces,
        })
    }

    /// Total volume, mm³.
    pub fn volume(&self) -> f64 {
        self.cell_volumes.iter().sum()
    }

    /// Outward unit normal and area of a surface face for node positions `x`.
    pub fn face_normal(x: &[Point3<f64>], face: &SurfaceFace) -> (Vector3<f64>, f64) {
        let [a, b, c, d] = face.nodes.map(|n| x[n]);
        // Vector area of a planar or skew quad: half the cross product of its diagonals.
        let area = 0.5 * (c - a).cross(&(d - b));
        let norm = area.norm();
        if norm > 0.0 {
            (area / norm, norm)
        } else {
            (Vector3::zeros(), 0.0)
        }
    }
}

/// The 24 springs of one hexahedron (VTK order): 12 edges and both diagonals of its 6 faces.
/// The elastic model walks cells with this to give each cell's share of stiffness.
pub fn cell_springs(c: &[usize; 8]) -> [(usize, usize, SpringKind); 24] {
    let mut out = [(0, 0, SpringKind::EdgeInPlane); 24];
    let mut n = 0;
    let mut push = |a: usize, b: usize, kind: SpringKind| {
        out[n] = (a.min(b), a.max(b), kind);
        n += 1;
    };
    for a in 0..4 {
        let b = (a + 1) % 4;
        push(c[a], c[b], SpringKind::EdgeInPlane);
        push(c[a + 4], c[b + 4], SpringKind::EdgeInPlane);
        push(c[a], c[a + 4], SpringKind::EdgeThrough);
        // Side face (a, b, b+4, a+4): both diagonals.
        push(c[a], c[b + 4], SpringKind::DiagonalThrough);
        push(c[b], c[a + 4], SpringKind::DiagonalThrough);
    }
    for base in [0, 4] {
        push(c[base], c[base + 2], SpringKind::DiagonalInPlane);
        push(c[base + 1], c[base + 3], SpringKind::DiagonalInPlane);
    }
    out
}

/// Moves boundary columns onto the outline where that is a small move and keeps cells sound.
fn snap_to_outline(
    shape: &GelShape,
    columns: &mut [[f64; 2]],
    quads: &[[usize; 4]],
    boundary: &[[usize; 2]],
    spacing: f64,
) {
    let segments: Vec<[[f64; 2]; 2]> = shape
        .region
        .0
        .iter()
        .flat_map(|p| std::iter::once(p.exterior()).chain(p.interiors()))
        .flat_map(|ring| {
            ring.lines()
                .map(|l| [[l.start.x, l.start.y], [l.end.x, l.end.y]])
        })
        .collect();
    let mut on_boundary: Vec<usize> = boundary.iter().flatten().copied().collect();
    on_boundary.sort_unstable();
    on_boundary.dedup();
    let original = columns.to_vec();
    for &n in &on_boundary {
        let p = columns[n];
        let mut best = (f64::INFINITY, p);
        for s in &segments {
            let q = closest_on_segment(p, s);
            let d = (q[0] - p[0]).hypot(q[1] - p[1]);
            if d < best.0 {
                best = (d, q);
            }
        }
        if best.0 < 0.5 * spacing {
            columns[n] = best.1;
        }
    }
    // Undo snaps that squash a cell; a few passes settle neighbouring undos.
    let min_area = 0.25 * spacing * spacing;
    for _ in 0..4 {
        let mut changed = false;
        for q in quads {
            if quad_area(columns, q) < min_area {
                for &n in q {
                    if columns[n] != original[n] {
                        columns[n] = original[n];
                        changed = true;
                    }
                }
            }
        }
        if !changed {
            break;
        }
    }
}

fn closest_on_segment(p: [f64; 2], s: &[[f64; 2]; 2]) -> [f64; 2] {
    let (a, b) = (s[0], s[1]);
    let ab = [b[0] - a[0], b[1] - a[1]];
    let len2 = ab[0] * ab[0] + ab[1] * ab[1];
    let t = if len2 > 0.0 {
        (((p[0] - a[0]) * ab[0] + (p[1] - a[1]) * ab[1]) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    [a[0] + t * ab[0], a[1] + t * ab[1]]
}

/// Signed area of a quad (positive counter-clockwise); also negative when it folds over.
fn quad_area(columns: &[[f64; 2]], q: &[usize; 4]) -> f64 {
    // The smaller of the two triangle splits catches a fold at either diagonal.
    let tri = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| {
        0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]))
    };
    let [a, b, c, d] = q.map(|n| columns[n]);
    let s1 = tri(a, b, c).min(tri(a, c, d)) * 2.0;
    let s2 = tri(a, b, d).min(tri(b, c, d)) * 2.0;
    s1.min(s2)
}

/// Volume of a hexahedron (VTK order) as six tetrahedra around the 0–6 diagonal.
pub fn hex_volume(x: &[Point3<f64>], c: &[usize; 8]) -> f64 {
    const TETS: [[usize; 4]; 6] = [
        [0, 1, 2, 6],
        [0, 2, 3, 6],
        [0, 3, 7, 6],
        [0, 7, 4, 6],
        [0, 4, 5, 6],
        [0, 5, 1, 6],
    ];
    TETS.iter()
        .map(|t| {
            let [a, b, cc, d] = t.map(|k| x[c[k]]);
            (b - a).cross(&(cc - a)).dot(&(d - a)) / 6.0
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::load_bytes;

    fn shape(gel: &str) -> GelShape {
        let text = format!(
            "name = \"t\"\n[gel]\n{gel}\n[electrodes]\nkind = \"uniform\"\n\
             [[program.step]]\ncurrent_density = 0.1\nduration = 1.0\n"
        );
        let loaded = load_bytes("t.toml", text.as_bytes(), &[]).expect("valid design");
        GelShape::from_gel(&loaded.design.gel).expect("valid shape")
    }

    const STRIP: &str = "outline = { kind = \"rectangle\", length = 16.0, width = 4.0 }\n\
        thickness = { kind = \"uniform\", value = 1.0 }\nplacement = { on = \"floor\" }";

    #[test]
    fn strip_lattice_counts_and_volume() {
        let m = Mesh::build(&shape(STRIP), 1.0, 2).unwrap();
        // 17 x 5 columns, 2 layers; 16 x 4 cells.
        assert_eq!(m.nodes.len(), 17 * 5 * 2);
        assert_eq!(m.cells.len(), 64);
        assert!((m.volume() - 64.0).abs() < 1e-9, "{}", m.volume());
        let total: f64 = m.node_volumes.iter().sum();
        assert!((total - 64.0).abs() < 1e-9);
        // Surface: 64 top + 64 bottom + perimeter 40 edges x 1 layer of sides.
        assert_eq!(m.faces.len(), 64 + 64 + 40);
        // Edges 2 layers x (16*5 + 17*4) + through 85; diagonals 2 x 64 x 2 + side-face
        // diagonals: one per vertical face, (16*5 + 17*4) x 2.
        let count = |k| m.springs.iter().filter(|s| s.kind == k).count();
        assert_eq!(count(SpringKind::EdgeInPlane), 2 * (16 * 5 + 17 * 4));
        assert_eq!(count(SpringKind::EdgeThrough), 85);
        assert_eq!(count(SpringKind::DiagonalInPlane), 2 * 64 * 2);
        assert_eq!(count(SpringKind::DiagonalThrough), 2 * (16 * 5 + 17 * 4));
    }

    #[test]
    fn surface_is_closed_with_outward_normals() {
        // Divergence theorem: the surface integral of x·n equals 3 × volume for a closed,
        // outward-oriented surface; each face also sums to zero vector area overall.
        for (gel, res, layers) in [
            (STRIP, 1.0, 2),
            (
                "outline = { kind = \"star\", rays = 5, outer_radius = 12.5, inner_radius = 3.0, \
                 root_width = 5.0 }\nthickness = { kind = \"uniform\", value = 1.0 }\n\
                 placement = { on = \"floor\" }",
                1.0,
                3,
            ),
        ] {
            let m = Mesh::build(&shape(gel), res, layers).unwrap();
            let mut flux = 0.0;
            let mut total = Vector3::zeros();
            for f in &m.faces {
                let (n, a) = Mesh::face_normal(&m.nodes, f);
                let centre = f
                    .nodes
                    .iter()
                    .map(|&k| m.nodes[k].coords)
                    .sum::<Vector3<f64>>()
                    / 4.0;
                flux += centre.dot(&n) * a;
                total += n * a;
            }
            assert!(total.norm() < 1e-9, "open surface: {total}");
            assert!(
                (flux - 3.0 * m.volume()).abs() < 1e-6 * m.volume(),
                "flux {flux} vs 3V {}",
                3.0 * m.volume()
            );
            assert!(m.cell_volumes.iter().all(|&v| v > 0.0));
        }
    }

    #[test]
    fn star_outline_is_followed_by_snapping() {
        // Area of a 5-ray star from the geometry module against the lattice's: the staircase of
        // cell centres alone misses by several %, snapping brings it within 3 %.
        let s = shape(
            "outline = { kind = \"star\", rays = 5, outer_radius = 12.5, inner_radius = 3.0, \
             root_width = 5.0 }\nthickness = { kind = \"uniform\", value = 1.0 }\n\
             placement = { on = \"floor\" }",
        );
        let m = Mesh::build(&s, 1.0, 2).unwrap();
        let rel = (m.volume() - s.area()).abs() / s.area();
        assert!(
            rel < 0.03,
            "lattice area {} vs outline {}",
            m.volume(),
            s.area()
        );
    }

    #[test]
    fn layers_follow_wave_faces() {
        let s = shape(
            "outline = { kind = \"square\", side = 13.0 }\n\
             thickness = { kind = \"wave\", mean = 0.8, top = { axis = \"x\", ditches = 4, \
             ditch_depth = 0.2, ridge_height = 0.2, ditch_radius = 0.8, ridge_radius = 2.1 } }\n\
             placement = { on = \"floor\" }",
        );
        let m = Mesh::build(&s, 0.5, 2).unwrap();
        for (c, col) in m.columns.iter().enumerate() {
            let top = m.nodes[c * m.layers + 1].z;
            let bottom = m.nodes[c * m.layers].z;
            assert!((top - s.z_top(col[0], col[1])).abs() < 1e-12);
            assert!((bottom - s.z_bottom(col[0], col[1])).abs() < 1e-12);
        }
        let tops: Vec<f64> = (0..m.columns.len()).map(|c| m.nodes[c * 2 + 1].z).collect();
        let spread = tops.iter().cloned().fold(f64::MIN, f64::max)
            - tops.iter().cloned().fold(f64::MAX, f64::min);
        assert!(
            spread > 0.3,
            "top face should carry the 0.4 mm wave, spread {spread}"
        );
    }

    #[test]
    fn bad_settings_are_errors() {
        let s = shape(STRIP);
        assert!(matches!(
            Mesh::build(&s, 0.0, 2),
            Err(MeshError::Resolution(_))
        ));
        assert!(matches!(Mesh::build(&s, 1.0, 1), Err(MeshError::Layers(1))));
        assert!(matches!(
            Mesh::build(&s, 1e-3, 2),
            Err(MeshError::TooLarge { .. })
        ));
    }
}
