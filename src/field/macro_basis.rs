//! Macro basis functions for plate electrodes (characteristic basis functions): the charge on
//! every plate is a combination of one isolated plate's responses to smooth excitations.
//!
//! Why: a few shaped patches per plate cannot follow the singular density at a thin plate's
//! edges and corners (VALIDATION.md: 3.2 % of |V| at the default, 9.5 % between its collocation
//! points), and resolving them directly takes ~28,000 panels for the 4 × 4 matrix. But a plate
//! in a layout only sees its neighbours' potential, which is smooth on it (the neighbours are a
//! gap away). So one isolated plate of each shape is solved once, finely graded (the converged
//! reference's mesh, `reference.rs`), for the excitations φ = (x/a)^i (y/b)^j (z/c)^k on its
//! surface (i + j ≤ [`MacroMesh::degree`]; k = 1 only with [`Z_DEGREE`] when the layout is not
//! mirror-symmetric about the plates' plane). Its mirror symmetries split that solve into
//! parity classes that share one set of image interactions. In the layout, the unknowns are
//! the responses' amplitudes on every plate, fitted in least squares at Gauss points on each
//! plate: there a response's own potential is its excitation (the isolated solve imposed it),
//! and the neighbours' is evaluated. What is left on the boundary is the isolated mesh's
//! error plus the part of the neighbours' potential no polynomial of the degree follows.
//!
//! Evaluation: per voltage pattern the responses on a plate merge into one source
//! ([`Kernel::merge`]). Off the plate, its charge is replaced by equivalent point charges at
//! n × n Chebyshev nodes (the charge integrated against the nodes' Lagrange polynomials), n
//! chosen per point from the Bernstein ellipse of the kernel's nearest complex singularity so
//! the interpolation error stays below [`TOL`]. Closer to the plate (n > [`MAX_NODES`]) its
//! quarters take over, each with its own nodes, down a quadtree whose leaves are at most
//! [`LEAF_HALF`] across; only the nearest leaves' fine panels are summed, with their closed
//! forms.

use std::collections::HashMap;
use std::sync::{Arc, OnceLock};

use faer::Mat;
use faer::linalg::solvers::Solve;
use nalgebra::{Point3, Vector3};

use super::FieldError;
use super::csm::{ChargeSystem, Discretised, Kernel};
use super::images::{ImagePlanes, Mirror, ZMap};
use super::layout::{Layout, Plate};
use super::reference::{BoxElectrode, Grading, Panel, box_panels};

/// The isolated plate's mesh and the excitations' degree.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MacroMesh {
    /// Graded cells per half side of the isolated plate.
    pub cells: usize,
    /// Graded cells per half thickness on its rims.
    pub rim_cells: usize,
    /// Total degree of the in-plane excitations x^i y^j.
    pub degree: u32,
}

/// The default: the coarsest isolated mesh that meets 1 % of |V| on the 4 × 4 matrix, and the
/// degree that does best on it (VALIDATION.md, "3-D macro basis": 12 cells reach 0.83 % at
/// the plate corners, 10 cells 1.06 %; at 12 cells degree 4 gives 0.89 %, degree 6 0.88 %).
impl Default for MacroMesh {
    fn default() -> Self {
        MacroMesh {
            cells: 12,
            rim_cells: 3,
            degree: 5,
        }
    }
}

/// The grading power of the isolated mesh (the reference's measured best).
pub const GRADING: f64 = 4.0;
/// Total degree of the in-plane factor of the z-odd excitations z·x^i y^j.
pub const Z_DEGREE: u32 = 2;
/// Gauss points per in-plane axis where each plate's potential is fitted.
pub const SAMPLES: usize = 8;
/// Within this many panel diagonals the isolated solve takes a panel's closed form; beyond,
/// its point charge and quadrupole (the reference's 4 took about 3× as long for the image
/// interactions and moved the boundary error by 0.01 %: VALIDATION.md).
pub const NEAR_DIAGONALS: f64 = 2.0;
/// Most Chebyshev nodes per axis before the fine panels are summed instead.
pub const MAX_NODES: usize = 8;
/// Target relative error of the Chebyshev far form.
pub const TOL: f64 = 1e-5;

/// One plate shape's responses to the excitations, in the plate's own frame (centre at the
/// origin, half extents `half` along x, y, z).
#[derive(Debug)]
pub struct PlateResponse {
    pub half: [f64; 3],
    /// The whole isolated mesh.
    panels: Vec<Panel>,
    /// Exponents (i, j, k) of each excitation.
    pub exps: Vec<[u32; 3]>,
    /// charges[m][p]: charge of panel p in response m.
    charges: Vec<Vec<f64>>,
    /// Net charge of each response (zero for the odd ones, to rounding).
    total: Vec<f64>,
    /// The plate cut into a quadtree of rectangles, the root (the whole plate) first.
    cells: Vec<Cell>,
    /// levels[m][cell][n − 1]: response m's equivalent charges in the cell at its n × n × nz
    /// Chebyshev nodes.
    levels: Vec<Vec<Vec<Vec<f64>>>>,
}

/// A rectangle of the plate: its panels, their bounding box, and its Chebyshev nodes. Near a
/// big plate the whole plate's nodes do not converge, but a small cell's still do: a point
/// takes the largest cells that are far enough, and the fine panels of the nearest leaves.
#[derive(Debug)]
struct Cell {
    /// Bounding box of the cell's panels (local frame): centre and half extents.
    center: [f64; 3],
    half: [f64; 3],
    panels: Vec<usize>,
    children: Vec<usize>,
    /// Per level (n = 1..=MAX_NODES) the nodes along x, y (n each) and z (one at the
    /// mid-plane, or two with the z-odd responses), in the plate's frame.
    nodes: Vec<[Vec<f64>; 3]>,
}

/// Leaves of the quadtree are at most this half side (mm): near a leaf the fine sum visits its
/// panels only.
const LEAF_HALF: f64 = 2.5;

/// How one cell contributes at a point: through its nodes at n per axis, or its panels.
#[derive(Debug, Clone, Copy)]
enum Term {
    Nodes(usize, usize),
    Panels(usize),
}

/// The excitation (x/a)^i (y/b)^j (z/c)^k at local point `x`.
fn excitation(e: &[u32; 3], half: &[f64; 3], x: &[f64; 3]) -> f64 {
    (0..3).map(|k| (x[k] / half[k]).powi(e[k] as i32)).product()
}

/// Chebyshev nodes of the first kind on [−h, h].
fn chebyshev(n: usize, h: f64) -> Vec<f64> {
    (0..n)
        .map(|i| h * ((2 * i + 1) as f64 * std::f64::consts::PI / (2 * n) as f64).cos())
        .collect()
}

/// Mean over [x0, x1] of the Lagrange polynomial of `nodes[i]`, for every i (5-point Gauss,
/// exact to degree 9 ≥ MAX_NODES − 1).
fn lagrange_means(nodes: &[f64], x0: f64, x1: f64) -> Vec<f64> {
    const G: [(f64, f64); 5] = [
        (0.0, 0.568_888_888_888_888_9),
        (-0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
        (0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
        (-0.906_179_845_938_664, 0.236_926_885_056_189_1),
        (0.906_179_845_938_664, 0.236_926_885_056_189_1),
    ];
    let (mid, half) = (0.5 * (x0 + x1), 0.5 * (x1 - x0));
    (0..nodes.len())
        .map(|i| {
            let l = |x: f64| {
                nodes
                    .iter()
                    .enumerate()
                    .filter(|&(k, _)| k != i)
                    .map(|(_, &xk)| (x - xk) / (nodes[i] - xk))
                    .product::<f64>()
            };
            if half == 0.0 {
                l(mid)
            } else {
                G.iter().map(|&(t, w)| 0.5 * w * l(mid + half * t)).sum()
            }
        })
        .collect()
}

impl PlateResponse {
    /// Solves the isolated plate of half extents `half` for every excitation, z-odd ones
    /// included when `z_odd`.
    pub fn solve(
        half: [f64; 3],
        z_odd: bool,
        mesh: &MacroMesh,
    ) -> Result<PlateResponse, FieldError> {
        let b = BoxElectrode {
            center: Point3::origin(),
            half,
        };
        let g = Grading {
            cells: [mesh.cells, mesh.cells, mesh.rim_cells],
            power: GRADING,
        };
        let all = box_panels(&b, &g, 0);
        let fund: Vec<Panel> = all
            .iter()
            .filter(|p| p.center.iter().all(|&c| c > 0.0))
            .copied()
            .collect();
        if fund.len() * 8 != all.len() {
            return Err(FieldError::BadDiscretisation(
                "isolated plate mesh is not symmetric".into(),
            ));
        }
        let n = fund.len();
        let image = |c: &Point3<f64>, mask: usize| {
            Point3::from(Vector3::from_fn(|k, _| {
                if mask & (1 << k) != 0 { -c[k] } else { c[k] }
            }))
        };
        let mut exps: Vec<[u32; 3]> = Vec::new();
        for k in 0..=u32::from(z_odd) {
            let deg = if k == 0 { mesh.degree } else { Z_DEGREE };
            for d in 0..=deg {
                for i in 0..=d {
                    exps.push([i, d - i, k]);
                }
            }
        }
        // A response's parity class: bit k set when it is odd under the mirror normal to k.
        let class_of = |e: &[u32; 3]| {
            (0..3)
                .filter(|&k| e[k] % 2 == 1)
                .map(|k| 1 << k)
                .sum::<usize>()
        };
        let classes: Vec<usize> = (0..8)
            .filter(|&c| exps.iter().any(|e| class_of(e) == c))
            .collect();
        // Column j of class c's matrix sums panel j's eight images with their signs: a Walsh–
        // Hadamard transform of the eight image potentials, which every class shares.
        let mut mats: Vec<Mat<f64>> = classes.iter().map(|_| Mat::<f64>::zeros(n, n)).collect();
        let mut w = [0.0f64; 8];
        for (j, s) in fund.iter().enumerate() {
            let imgs: [Point3<f64>; 8] = std::array::from_fn(|mask| image(&s.center, mask));
            for (i, t) in fund.iter().enumerate() {
                for (mask, c) in imgs.iter().enumerate() {
                    w[mask] = s.unit_potential_within(NEAR_DIAGONALS, c, &t.center);
                }
                for (m, &class) in mats.iter_mut().zip(&classes) {
                    let sum: f64 = (0..8)
                        .map(|mask| {
                            if (mask & class).count_ones() % 2 == 1 {
                                -w[mask]
                            } else {
                                w[mask]
                            }
                        })
                        .sum();
                    m[(i, j)] = sum;
                }
            }
        }
        let sign = |mask: usize, e: &[u32; 3]| {
            if (mask & class_of(e)).count_ones() % 2 == 1 {
                -1.0
            } else {
                1.0
            }
        };
        let mut charges = vec![Vec::new(); exps.len()];
        for (a, &class) in mats.into_iter().zip(&classes) {
            let members: Vec<usize> = (0..exps.len())
                .filter(|&m| class_of(&exps[m]) == class)
                .collect();
            let rhs = Mat::<f64>::from_fn(n, members.len(), |i, k| {
                let c = fund[i].center;
                excitation(&exps[members[k]], &half, &[c.x, c.y, c.z])
            });
            let q = a.partial_piv_lu().solve(&rhs);
            for (k, &m) in members.iter().enumerate() {
                let mut full = Vec::with_capacity(8 * n);
                for i in 0..n {
                    for mask in 0..8 {
                        full.push(sign(mask, &exps[m]) * q[(i, k)]);
                    }
                }
                if full.iter().any(|x| !x.is_finite()) {
                    return Err(FieldError::Singular(
                        "isolated plate system is singular".into(),
                    ));
                }
                charges[m] = full;
            }
        }
        let panels: Vec<Panel> = fund
            .iter()
            .flat_map(|s| {
                (0..8).map(move |mask| Panel {
                    center: image(&s.center, mask),
                    ..*s
                })
            })
            .collect();
        let span = |s: &Panel, k: usize| {
            let (u, v) = s.axes();
            let h = if k == u {
                s.half[0]
            } else if k == v {
                s.half[1]
            } else {
                0.0
            };
            (s.center[k] - h, s.center[k] + h)
        };
        let depth = (half[0].max(half[1]) / LEAF_HALF)
            .log2()
            .ceil()
            .clamp(0.0, 4.0) as usize;
        let mut cells = Vec::new();
        let all: Vec<usize> = (0..panels.len()).collect();
        build_cell(
            &mut cells,
            &panels,
            all,
            [-half[0], half[0], -half[1], half[1]],
            depth,
            &|s, k| span(s, k),
            z_odd,
        );
        // Equivalent charges per cell: W = L·C, L[(node, panel)] the panel's mean of the
        // node's Lagrange polynomial (a product over the axes), C[(panel, response)] the
        // charges. The panels' spans along an axis repeat (a tensor mesh), so their means
        // are cached.
        let nz = if z_odd { 2 } else { 1 };
        let rows: usize = (1..=MAX_NODES).map(|l| l * l * nz).sum();
        let mut levels = vec![Vec::with_capacity(cells.len()); exps.len()];
        for cell in &cells {
            let mut lmat = Mat::<f64>::zeros(rows, cell.panels.len());
            let mut cache: HashMap<(usize, usize, u64, u64), Vec<f64>> = HashMap::new();
            for (col, &p) in cell.panels.iter().enumerate() {
                let mut row = 0;
                for (level, ns) in cell.nodes.iter().enumerate() {
                    let lm: Vec<Vec<f64>> = (0..3)
                        .map(|k| {
                            let (x0, x1) = span(&panels[p], k);
                            cache
                                .entry((level, k, x0.to_bits(), x1.to_bits()))
                                .or_insert_with(|| lagrange_means(&ns[k], x0, x1))
                                .clone()
                        })
                        .collect();
                    for lx in &lm[0] {
                        for ly in &lm[1] {
                            for lz in &lm[2] {
                                lmat[(row, col)] = lx * ly * lz;
                                row += 1;
                            }
                        }
                    }
                }
            }
            let cmat = Mat::<f64>::from_fn(cell.panels.len(), exps.len(), |i, m| {
                charges[m][cell.panels[i]]
            });
            let wmat = &lmat * &cmat;
            for (m, lv) in levels.iter_mut().enumerate() {
                let mut row = 0;
                lv.push(
                    (1..=MAX_NODES)
                        .map(|l| {
                            let len = l * l * nz;
                            let v = (row..row + len).map(|r| wmat[(r, m)]).collect();
                            row += len;
                            v
                        })
                        .collect(),
                );
            }
        }
        let total = charges.iter().map(|c| c.iter().sum()).collect();
        Ok(PlateResponse {
            half,
            panels,
            total,
            exps,
            charges,
            cells,
            levels,
        })
    }

    /// Whether local point `x` is on the plate (its closed box, to rounding).
    fn on_plate(&self, x: &[f64; 3]) -> bool {
        let tol = 1e-9 * (self.half[0] + self.half[1]);
        (0..3).all(|k| x[k].abs() <= self.half[k] + tol)
    }

    /// Chebyshev nodes per axis for local point `x`, or `None` for the fine panels.
    ///
    /// The kernel's singularity nearest the plate along x sits at an imaginary distance of
    /// the point's offset outside the plate in y and z, and likewise along y; the Bernstein
    /// ellipse through it (semi-major axis s) bounds the error, measured to fall like ρ^(−2n)
    /// (tests), faster than the interpolation's ρ^(−n), as for a quadrature of the smooth
    /// kernel against the charge. n is the least with s ≥ `S_MIN[n − 1]`.
    #[inline]
    fn nodes_for(&self, cell: usize, x: &[f64; 3]) -> Option<usize> {
        let cl = &self.cells[cell];
        let [a, b, c] = cl.half;
        let (ax, ay) = ((x[0] - cl.center[0]).abs(), (x[1] - cl.center[1]).abs());
        let x = [0.0, 0.0, x[2] - cl.center[2]];
        let out = |v: f64, h: f64| (v - h).max(0.0);
        let (ox, oy, oz) = (out(ax, a), out(ay, b), out(x[2].abs(), c));
        let semi = |re: f64, im2: f64, h: f64| {
            let (re, im2) = (re / h, im2 / (h * h));
            0.5 * (((re - 1.0) * (re - 1.0) + im2).sqrt() + ((re + 1.0) * (re + 1.0) + im2).sqrt())
        };
        let s = semi(ax, oy * oy + oz * oz, a).min(semi(ay, ox * ox + oz * oz, b));
        S_MIN.iter().position(|&m| s >= m).map(|i| i + 1)
    }

    /// The cells that make up the plate's charge at local point `x`, into `out`: a cell far
    /// enough for its nodes, else its children, else (a leaf) its panels.
    fn terms(&self, cell: usize, x: &[f64; 3], out: &mut Vec<Term>) {
        match self.nodes_for(cell, x) {
            Some(n) => out.push(Term::Nodes(cell, n)),
            None if self.cells[cell].children.is_empty() => out.push(Term::Panels(cell)),
            None => {
                for &c in &self.cells[cell].children {
                    self.terms(c, x, out);
                }
            }
        }
    }
}

/// Adds the cell of `idx` (panels inside the nominal rectangle `r` = [x0, x1, y0, y1]) and,
/// `depth` times over, its four quarters; returns its index.
fn build_cell(
    cells: &mut Vec<Cell>,
    panels: &[Panel],
    idx: Vec<usize>,
    r: [f64; 4],
    depth: usize,
    span: &dyn Fn(&Panel, usize) -> (f64, f64),
    z_odd: bool,
) -> usize {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for &p in &idx {
        for k in 0..3 {
            let (a, b) = span(&panels[p], k);
            lo[k] = lo[k].min(a);
            hi[k] = hi[k].max(b);
        }
    }
    let center: [f64; 3] = std::array::from_fn(|k| 0.5 * (lo[k] + hi[k]));
    let half: [f64; 3] = std::array::from_fn(|k| 0.5 * (hi[k] - lo[k]));
    let nodes = (1..=MAX_NODES)
        .map(|l| {
            let z = if z_odd {
                chebyshev(2, half[2])
            } else {
                vec![0.0]
            };
            let shift = |v: Vec<f64>, c: f64| v.into_iter().map(|x| x + c).collect();
            [
                shift(chebyshev(l, half[0]), center[0]),
                shift(chebyshev(l, half[1]), center[1]),
                shift(z, center[2]),
            ]
        })
        .collect();
    let me = cells.len();
    cells.push(Cell {
        center,
        half,
        panels: idx.clone(),
        children: Vec::new(),
        nodes,
    });
    if depth > 0 {
        let (mx, my) = (0.5 * (r[0] + r[1]), 0.5 * (r[2] + r[3]));
        let mut kids = Vec::new();
        for (qx, x0, x1) in [(false, r[0], mx), (true, mx, r[1])] {
            for (qy, y0, y1) in [(false, r[2], my), (true, my, r[3])] {
                let sub: Vec<usize> = idx
                    .iter()
                    .copied()
                    .filter(|&p| {
                        (panels[p].center.x >= mx) == qx && (panels[p].center.y >= my) == qy
                    })
                    .collect();
                if !sub.is_empty() {
                    kids.push(build_cell(
                        cells,
                        panels,
                        sub,
                        [x0, x1, y0, y1],
                        depth - 1,
                        span,
                        z_odd,
                    ));
                }
            }
        }
        cells[me].children = kids;
    }
    me
}

/// S_MIN[n − 1]: the least Bernstein semi-major axis (ρ + 1/ρ)/2 at which n nodes per axis
/// reach [`TOL`], ρ = TOL^(−1/2n).
static S_MIN: std::sync::LazyLock<[f64; MAX_NODES]> = std::sync::LazyLock::new(|| {
    std::array::from_fn(|i| {
        let rho = TOL.powf(-1.0 / (2.0 * (i + 1) as f64));
        0.5 * (rho + 1.0 / rho)
    })
});

/// How the charge on a source's plate is weighted: one response, or a pattern's combination.
#[derive(Debug, Clone)]
enum Weights {
    Response(usize),
    Combined(Arc<Combined>),
}

/// Σ q_m · response m on one plate, for one pattern.
#[derive(Debug)]
struct Combined {
    parts: Vec<(usize, f64)>,
    /// Per cell, its levels' equivalent charges, combined when first needed.
    levels: Vec<OnceLock<Vec<Vec<f64>>>>,
    fine: OnceLock<Vec<f64>>,
}

/// One response (or a pattern's combination) on one plate of the layout, or its image.
#[derive(Debug, Clone)]
pub struct MacroSource {
    plate: Arc<PlateResponse>,
    center: Point3<f64>,
    /// The plate's unit axes (u, v, normal) in the world.
    axes: [Vector3<f64>; 3],
    /// The insulating planes' map that made this copy, if it is an image.
    image: Option<ZMap>,
    weights: Weights,
}

impl Mirror for MacroSource {
    fn map_z(&self, m: &ZMap) -> Self {
        let image = match self.image {
            None => *m,
            Some(old) => ZMap {
                flip: old.flip != m.flip,
                offset: m.apply(old.offset),
            },
        };
        MacroSource {
            image: (image
                != ZMap {
                    flip: false,
                    offset: 0.0,
                })
            .then_some(image),
            ..self.clone()
        }
    }
}

impl MacroSource {
    /// World point `p` in the source plate's frame (undoing the image's map first).
    fn local(&self, p: &Point3<f64>) -> [f64; 3] {
        let mut q = *p;
        if let Some(m) = self.image {
            q.z = if m.flip {
                m.offset - p.z
            } else {
                p.z - m.offset
            };
        }
        let d = q - self.center;
        [
            d.dot(&self.axes[0]),
            d.dot(&self.axes[1]),
            d.dot(&self.axes[2]),
        ]
    }

    /// A local field vector in the world, through the image's map.
    fn world(&self, e: [f64; 3]) -> Vector3<f64> {
        let mut w = self.axes[0] * e[0] + self.axes[1] * e[1] + self.axes[2] * e[2];
        if self.image.is_some_and(|m| m.flip) {
            w.z = -w.z;
        }
        w
    }

    fn same_plate(&self, o: &MacroSource) -> bool {
        Arc::ptr_eq(&self.plate, &o.plate) && self.axes == o.axes && self.image == o.image
    }

    fn level(&self, cell: usize, n: usize) -> &[f64] {
        match &self.weights {
            Weights::Response(m) => &self.plate.levels[*m][cell][n - 1],
            Weights::Combined(c) => &c.levels[cell].get_or_init(|| {
                let r = &self.plate;
                (0..MAX_NODES)
                    .map(|l| {
                        let mut w = vec![0.0; r.levels[0][cell][l].len()];
                        for &(m, q) in &c.parts {
                            for (x, y) in w.iter_mut().zip(&r.levels[m][cell][l]) {
                                *x += q * y;
                            }
                        }
                        w
                    })
                    .collect()
            })[n - 1],
        }
    }

    fn fine(&self) -> &[f64] {
        match &self.weights {
            Weights::Response(m) => &self.plate.charges[*m],
            Weights::Combined(c) => c.fine.get_or_init(|| {
                let mut f = vec![0.0; self.plate.panels.len()];
                for &(m, q) in &c.parts {
                    for (x, y) in f.iter_mut().zip(&self.plate.charges[m]) {
                        *x += q * y;
                    }
                }
                f
            }),
        }
    }

    /// φ and the local E at local point `x`.
    fn evaluate(&self, x: &[f64; 3]) -> (f64, [f64; 3]) {
        let (mut phi, mut e) = (0.0, [0.0; 3]);
        self.evaluate_cell(0, x, &mut phi, &mut e);
        (phi, e)
    }

    fn evaluate_cell(&self, cell: usize, x: &[f64; 3], phi: &mut f64, e: &mut [f64; 3]) {
        let r = &self.plate;
        let Some(n) = r.nodes_for(cell, x) else {
            let cl = &r.cells[cell];
            if !cl.children.is_empty() {
                for &c in &cl.children {
                    self.evaluate_cell(c, x, phi, e);
                }
                return;
            }
            let xp = Point3::new(x[0], x[1], x[2]);
            let fine = self.fine();
            for &p in &cl.panels {
                let (s, q) = (&r.panels[p], fine[p]);
                *phi += q * s.unit_potential(&s.center, &xp);
                let f = s.unit_field(&s.center, &xp) * q;
                e[0] += f.x;
                e[1] += f.y;
                e[2] += f.z;
            }
            return;
        };
        let [nx, ny, nz] = &r.cells[cell].nodes[n - 1];
        let w = self.level(cell, n);
        let mut k = 0;
        for &ax in nx {
            for &ay in ny {
                for &az in nz {
                    let d = [x[0] - ax, x[1] - ay, x[2] - az];
                    let inv = 1.0 / (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                    let wi = w[k] * inv;
                    let wi3 = wi * inv * inv;
                    *phi += wi;
                    e[0] += wi3 * d[0];
                    e[1] += wi3 * d[1];
                    e[2] += wi3 * d[2];
                    k += 1;
                }
            }
        }
    }
}

/// The kernel of macro sources (1/r, 1/4πε absorbed, like the patches).
#[derive(Debug, Clone, Copy, Default)]
pub struct MacroKernel;

impl Kernel for MacroKernel {
    type Source = MacroSource;

    fn potential(&self, s: &MacroSource, p: &Point3<f64>) -> f64 {
        s.evaluate(&s.local(p)).0
    }

    fn add_potentials(&self, s: &MacroSource, pts: &[Point3<f64>], out: &mut [f64]) {
        self.add_potentials_shared(&[s], pts, out);
    }

    /// On its own plate a response's potential is its excitation: that is what the isolated
    /// solve imposed, to the isolated mesh's error, which the boundary checks measure through
    /// [`Kernel::potential`] (the fine sum). Elsewhere the responses of one plate share the
    /// node (or panel) distances.
    fn add_potentials_shared(&self, group: &[&MacroSource], pts: &[Point3<f64>], out: &mut [f64]) {
        let Some(first) = group.first() else {
            return;
        };
        let r = &first.plate;
        let np = pts.len();
        let mut kern: Vec<f64> = Vec::new();
        let mut terms: Vec<Term> = Vec::new();
        for (i, p) in pts.iter().enumerate() {
            let x = first.local(p);
            if first.image.is_none() && r.on_plate(&x) {
                for (k, s) in group.iter().enumerate() {
                    if let Weights::Response(m) = s.weights {
                        out[k * np + i] += excitation(&r.exps[m], &r.half, &x);
                    } else {
                        out[k * np + i] += s.evaluate(&x).0;
                    }
                }
                continue;
            }
            terms.clear();
            r.terms(0, &x, &mut terms);
            for &t in &terms {
                kern.clear();
                match t {
                    Term::Nodes(cell, n) => {
                        let [nx, ny, nz] = &r.cells[cell].nodes[n - 1];
                        for &ax in nx {
                            for &ay in ny {
                                for &az in nz {
                                    let d = [x[0] - ax, x[1] - ay, x[2] - az];
                                    kern.push(
                                        1.0 / (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt(),
                                    );
                                }
                            }
                        }
                    }
                    Term::Panels(cell) => {
                        let xp = Point3::new(x[0], x[1], x[2]);
                        kern.extend(r.cells[cell].panels.iter().map(|&p| {
                            let s = &r.panels[p];
                            s.unit_potential(&s.center, &xp)
                        }));
                    }
                }
                for (k, s) in group.iter().enumerate() {
                    let v: f64 = match t {
                        Term::Nodes(cell, n) => {
                            s.level(cell, n).iter().zip(&kern).map(|(a, b)| a * b).sum()
                        }
                        Term::Panels(cell) => {
                            let fine = s.fine();
                            r.cells[cell]
                                .panels
                                .iter()
                                .zip(&kern)
                                .map(|(&p, b)| fine[p] * b)
                                .sum()
                        }
                    };
                    out[k * np + i] += v;
                }
            }
        }
    }

    fn is_translate(&self, a: &MacroSource, b: &MacroSource, t: &Vector3<f64>) -> bool {
        let same_weights = match (&a.weights, &b.weights) {
            (Weights::Response(x), Weights::Response(y)) => x == y,
            _ => false,
        };
        a.same_plate(b) && same_weights && (b.center - a.center - t).norm() <= 1e-9
    }

    fn potential_and_field(&self, s: &MacroSource, p: &Point3<f64>) -> (f64, Vector3<f64>) {
        let (phi, e) = s.evaluate(&s.local(p));
        (phi, s.world(e))
    }

    fn net_charge(&self, s: &MacroSource) -> f64 {
        match &s.weights {
            Weights::Response(m) => s.plate.total[*m],
            Weights::Combined(c) => c.parts.iter().map(|&(m, q)| q * s.plate.total[m]).sum(),
        }
    }

    fn anchor(&self, s: &MacroSource) -> Point3<f64> {
        let mut c = s.center;
        if let Some(m) = s.image {
            c.z = m.apply(c.z);
        }
        c
    }

    /// Never: the Chebyshev form is the far form, chosen per point in `evaluate`.
    fn far_radius2(&self, _s: &MacroSource) -> f64 {
        f64::INFINITY
    }

    fn far(&self, d: &Vector3<f64>) -> (f64, Vector3<f64>) {
        let inv = 1.0 / d.norm();
        (inv, d * (inv * inv * inv))
    }

    fn same_support(&self, a: &MacroSource, b: &MacroSource) -> bool {
        a.same_plate(b) && a.center == b.center
    }

    fn merge(&self, parts: &[(&MacroSource, f64)]) -> Option<(MacroSource, f64)> {
        let (first, _) = parts.first()?;
        let mut combined: Vec<(usize, f64)> = Vec::with_capacity(parts.len());
        for (s, q) in parts {
            match s.weights {
                Weights::Response(m) => combined.push((m, *q)),
                Weights::Combined(_) => return None,
            }
        }
        let levels = (0..first.plate.cells.len())
            .map(|_| OnceLock::new())
            .collect();
        Some((
            MacroSource {
                weights: Weights::Combined(Arc::new(Combined {
                    parts: combined,
                    levels,
                    fine: OnceLock::new(),
                })),
                ..(*first).clone()
            },
            1.0,
        ))
    }
}

/// A factorised layout of plates on macro basis functions.
pub type Macro3d = ChargeSystem<MacroKernel>;

/// Whether every plate lies in one plane with parallel normals: then, in free space, the
/// field is even about that plane and the z-odd responses are not needed.
fn coplanar(plates: &[&Plate]) -> bool {
    let Some(p0) = plates.first() else {
        return true;
    };
    let n0 = p0.normal();
    let size = p0.half_u.norm() + p0.half_v.norm();
    plates.iter().all(|p| {
        p.normal().cross(&n0).norm() < 1e-9 && (p.center - p0.center).dot(&n0).abs() < 1e-9 * size
    })
}

impl ChargeSystem<MacroKernel> {
    /// Factorises a layout of plates at the default [`MacroMesh`] (cylinders are refused:
    /// they keep the patch basis).
    pub fn macro_plates(layout: Layout, planes: ImagePlanes) -> Result<Macro3d, FieldError> {
        Self::macro_plates_with(layout, planes, &MacroMesh::default())
    }

    /// [`ChargeSystem::macro_plates`] on `mesh`.
    pub fn macro_plates_with(
        layout: Layout,
        planes: ImagePlanes,
        mesh: &MacroMesh,
    ) -> Result<Macro3d, FieldError> {
        if mesh.cells == 0 || mesh.rim_cells == 0 || mesh.cells > 64 || mesh.rim_cells > 16 {
            return Err(FieldError::BadDiscretisation(format!(
                "macro mesh of {} cells per half side and {} per half thickness; give 1–64 and 1–16",
                mesh.cells, mesh.rim_cells
            )));
        }
        layout.validate()?;
        planes.validate(&layout)?;
        let plates: Vec<&Plate> = layout
            .electrodes
            .iter()
            .map(|e| {
                e.as_plate().ok_or_else(|| {
                    FieldError::BadDiscretisation(format!(
                        "electrode {}: the macro basis takes plates only, not cylinders",
                        e.label
                    ))
                })
            })
            .collect::<Result<_, _>>()?;
        let z_odd = !planes.is_free_space() || !coplanar(&plates);
        let mut responses: Vec<Arc<PlateResponse>> = Vec::new();
        let mut d = Discretised::default();
        let gx = gauss_nodes(SAMPLES);
        for (e, p) in plates.iter().enumerate() {
            let half = [p.half_u.norm(), p.half_v.norm(), 0.5 * p.thickness];
            let r = match responses.iter().find(|r| {
                (0..3).all(|k| (r.half[k] - half[k]).abs() <= 1e-12 * (half[0] + half[1]))
            }) {
                Some(r) => r.clone(),
                None => {
                    let r = Arc::new(PlateResponse::solve(half, z_odd, mesh)?);
                    responses.push(r.clone());
                    r
                }
            };
            let axes = [p.half_u.normalize(), p.half_v.normalize(), p.normal()];
            let at = |x: f64, y: f64, z: f64| p.center + axes[0] * x + axes[1] * y + axes[2] * z;
            let faces: &[f64] = if z_odd { &[1.0, -1.0] } else { &[1.0] };
            let mut rows = Vec::new();
            for &side in faces {
                for &sx in &gx {
                    for &sy in &gx {
                        rows.push(at(sx * half[0], sy * half[1], side * half[2]));
                    }
                }
            }
            for m in 0..r.exps.len() {
                d.sources.push(MacroSource {
                    plate: r.clone(),
                    center: p.center,
                    axes,
                    image: None,
                    weights: Weights::Response(m),
                });
                d.owner.push(e);
            }
            let mut rows = rows.into_iter();
            d.collocation.extend(rows.by_ref().take(r.exps.len()));
            d.fit.extend(rows.map(|x| (e, x)));
            // The boundary is checked between the fit points: at the plate's corners, the
            // middles of its edges and sides, and a 4 × 4 grid of the face.
            for f in [-1.0, -0.5, 0.0, 0.5, 1.0] {
                for g in [-1.0, -0.5, 0.0, 0.5, 1.0] {
                    d.test_points
                        .push((e, at(f * half[0], g * half[1], half[2])));
                }
                for s in [-1.0, 1.0] {
                    d.test_points.push((e, at(s * half[0], f * half[1], 0.0)));
                    d.test_points.push((e, at(f * half[0], s * half[1], 0.0)));
                }
            }
        }
        if d.collocation.len() != d.sources.len() {
            return Err(FieldError::BadDiscretisation(format!(
                "{} fit points for {} responses per plate",
                SAMPLES * SAMPLES,
                responses.first().map_or(0, |r| r.exps.len())
            )));
        }
        ChargeSystem::new(MacroKernel, layout, planes, d)
    }
}

/// The n Gauss–Legendre nodes on [−1, 1], ascending (Newton on the Legendre recurrence): the
/// fit points of every plate, [`SAMPLES`] per axis.
pub(crate) fn gauss_nodes(n: usize) -> Vec<f64> {
    let legendre = |x: f64| -> (f64, f64) {
        // P_n(x) and P_n'(x).
        let (mut p0, mut p1) = (1.0, x);
        if n == 0 {
            return (1.0, 0.0);
        }
        for k in 2..=n {
            let kf = k as f64;
            (p0, p1) = (p1, ((2.0 * kf - 1.0) * x * p1 - (kf - 1.0) * p0) / kf);
        }
        let dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
        (p1, dp)
    };
    let mut nodes: Vec<f64> = (0..n)
        .map(|i| {
            let mut x = -(std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            for _ in 0..100 {
                let (p, dp) = legendre(x);
                let dx = p / dp;
                x -= dx;
                if dx.abs() < 1e-15 {
                    break;
                }
            }
            x
        })
        .collect();
    if n % 2 == 1 {
        nodes[n / 2] = 0.0;
    }
    nodes
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Gauss–Legendre nodes against their closed forms (2 and 3 points).
    #[test]
    fn gauss_nodes_are_legendre_roots() {
        let g2 = gauss_nodes(2);
        assert!((g2[1] - 1.0 / 3f64.sqrt()).abs() < 1e-14 && (g2[0] + g2[1]).abs() < 1e-14);
        let g3 = gauss_nodes(3);
        assert!((g3[2] - 0.6f64.sqrt()).abs() < 1e-14 && g3[1] == 0.0);
    }

    /// The Chebyshev far form against the fine panels: within TOL-ish at points the level
    /// chooser sends to it, for one response with and one without net charge.
    /// The Chebyshev far form against the fine panels, for a response with net charge (1),
    /// one odd in x (x/a) and one even of degree 4 ((x/a)²(y/b)²), at points 2–14 mm off the
    /// plate. The error, relative to Σ|q|/d (Σ|q|/d² for E), is the interpolation's (≤ TOL,
    /// measured to fall like ρ^(−2n)) plus the mid-plane nodes' floor, the charge's second
    /// z-moment ~c²/d² (measured 1e-4 at 5 mm above the centre, 3e-5 at 14 mm). E loses about
    /// one order to φ at the same n.
    #[test]
    fn chebyshev_far_form_matches_the_fine_panels() {
        let r =
            Arc::new(PlateResponse::solve([5.0, 5.0, 0.1], false, &MacroMesh::default()).unwrap());
        let src = |m: usize| MacroSource {
            plate: r.clone(),
            center: Point3::origin(),
            axes: [Vector3::x(), Vector3::y(), Vector3::z()],
            image: None,
            weights: Weights::Response(m),
        };
        let index = |e: [u32; 3]| r.exps.iter().position(|&x| x == e).unwrap();
        for m in [index([0, 0, 0]), index([1, 0, 0]), index([2, 2, 0])] {
            let s = src(m);
            let scale = r.charges[m].iter().map(|q| q.abs()).sum::<f64>();
            for p in [
                [0.0, 0.0, 5.0],
                [12.0, 3.0, 0.0],
                [7.0, 7.0, 2.0],
                [1.0, -2.0, 14.0],
            ] {
                let Some(n) = r.nodes_for(0, &p) else {
                    panic!("{p:?} is too close for the nodes");
                };
                let (phi, e) = s.evaluate(&p);
                let xp = Point3::new(p[0], p[1], p[2]);
                let (mut fphi, mut fe) = (0.0, Vector3::zeros());
                for (panel, q) in r.panels.iter().zip(&r.charges[m]) {
                    fphi += q * panel.unit_potential(&panel.center, &xp);
                    fe += panel.unit_field(&panel.center, &xp) * *q;
                }
                let dist = Vector3::from(p).norm();
                let err = (phi - fphi).abs() / (scale / dist);
                let ferr = (Vector3::from(e) - fe).norm() / (scale / (dist * dist));
                let floor = (r.half[2] / dist).powi(2);
                assert!(
                    err < 10.0 * TOL + floor,
                    "m {m} at {p:?} (n {n}): φ error {err:e}"
                );
                assert!(
                    ferr < 100.0 * TOL + 3.0 * floor,
                    "m {m} at {p:?} (n {n}): E error {ferr:e}"
                );
            }
        }
    }
}
