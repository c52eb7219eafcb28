//! 3-D charge simulation for plate electrodes (matrices, finite strips) and upright cylinder
//! electrodes (the sea anemone's carbon rod).
//!
//! A 5 mm rod is thick, so it takes the book's own method (docs/physics.md §4.2): point charges set back
//! inside the surface from contour points on its side and end caps; see [`discretise_cylinder`].
//!
//! The book's point charges set back behind the surface do not fit a 0.2 mm plate: the ripple
//! of the potential between contour points decays like exp(−2π·setback/spacing), and the
//! set-back cannot exceed the thickness, so spacings of ~0.15 mm (thousands of unknowns per
//! 10 mm square) would be needed (VALIDATION.md). Instead the plate's surface is divided into
//! patches carrying surface charge, collocated at the patch centres: both faces and the rims
//! (the 0.2 mm side faces; without them the field near a 2 mm gap moves by 4–7 %). A uniformly
//! charged rectangle has a closed-form potential and field, so nothing is singular on the
//! plate; further away a point charge with the patch's quadrupole, and beyond `far_ratio`
//! diagonals a single point charge at its centre (the 1/r kernel). The patches touching a plate
//! edge carry the edge-wrap basis ([`PlateBasis::EdgeWrap`]): their across-edge shape is taken
//! from a 2-D cross-section of the plate solved once with the book's 2-D solver, plate-corner
//! patches get a corner factor on a full sub-strip grid (VALIDATION.md, "3-D edge wrap"), and
//! rims of more than one layer follow the analytic edge profiles. A shaped patch's charge is
//! integrated exactly per sub-strip and evaluated by summation by parts over the sub-strip
//! grid, with the point + quadrupole forms anchored at the charge centroid.

use nalgebra::{Point3, Vector3};

use super::FieldError;
use super::csm::{ChargeSystem, Discretised, Kernel, graded_cuts};
use super::images::{ImagePlanes, Mirror, ZMap};
use super::layout::{Cylinder, Discretisation, Layout, MAX_CYLINDER_UNKNOWNS, PlateBasis, Shape};

/// Below this many patch diagonals the closed form is used.
const MIDDLE_RATIO: f64 = 1.5;

/// A rectangle `center ± a·e1 ± b·e2` with unit total charge, spread uniformly or, along an
/// axis whose `sing` is ±1, following the thin-plate edge profile toward the edge at ±a (±b).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Patch {
    pub center: Point3<f64>,
    pub e1: Vector3<f64>,
    pub e2: Vector3<f64>,
    /// Half sides along e1 and e2, mm.
    pub a: f64,
    pub b: f64,
    /// Per axis (e1, e2): 0 = uniform; ±1 = density ∝ (d + delta)^(-1/2), d the distance from
    /// the patch's side at ±a (±b), the plate edge; 2 = ∝ (half − |x| + delta)^(-1/3) toward both
    /// sides (a rim across the plate's thickness, between two 90° box edges).
    pub sing: [i8; 2],
    /// Per axis, the profile's regularisation δ, mm.
    pub delta: [f64; 2],
    /// Per axis whose `sing` is ±3 (face, toward the edge at ±) or 4 (rim, across the
    /// thickness): the charge fraction of each sub-strip, measured on a 2-D cross-section of
    /// the plate (the edge-wrap basis).
    pub weights: [[f64; SUB]; 2],
    /// When set, the sub-strip charges are `grid[k][l]` (a plate-corner patch: the product of
    /// the two edge profiles times the corner factor) instead of the product of `weights`.
    pub grid: Option<[[f64; SUB]; SUB]>,
}

/// A patch's sub-strip grid for summation by parts ([`Patch::jumps`]): vertex positions along
/// e1 and their count, the same along e2, and the density's second difference per vertex.
type Jumps = (
    [f64; SUB + 1],
    usize,
    [f64; SUB + 1],
    usize,
    [[f64; SUB + 1]; SUB + 1],
);

/// Sub-strips per profiled axis; the profile is integrated exactly over each.
pub const SUB: usize = 6;

/// Regularisation of the face (and along-rim) edge profile (d + δ)^(-1/2), as a fraction of
/// the cell's width along that axis (1 mm = 5 t for the default 5 mm cells). Chosen by the
/// boundary error of the 4 × 4 matrix (VALIDATION.md): 0.05 t to 50 t were tried at 5 mm
/// cells; a sharper profile overloads the middle of each side, a gentler one underloads the
/// plate corners. A fixed δ instead of a cell-relative one let the corner error grow under
/// refinement (11.9 % at 3.34 mm cells, 14.2 % with one edge level, against 8.3 % and 8.6 %).
const EDGE_DELTA: f64 = 0.2;

/// Regularisation of the rim's profile across the thickness, (h − |x| + δ)^(-1/3) toward both
/// 90° box edges, in plate thicknesses.
const RIM_DELTA: f64 = 0.005;

/// One axis of a patch as sub-strips: (centre, half width, charge fraction) and their count.
/// A profiled axis is cut at d_k = 2·half·(k/SUB)² from the edge (equal charge per strip for
/// δ = 0); each strip carries the exact integral of (d + δ)^(-1/2) over it, spread uniformly.
#[inline]
fn strips(half: f64, sing: i8, delta: f64, weights: &[f64; SUB]) -> ([[f64; 3]; SUB], usize) {
    let mut out = [[0.0; 3]; SUB];
    if sing == 0 {
        out[0] = [0.0, half, 1.0];
        return (out, 1);
    }
    if sing == 4 || sing.abs() == 3 {
        // Measured weights on the same cuts as the analytic profiles.
        let sg = f64::from(sing.signum());
        for (k, o) in out.iter_mut().enumerate() {
            let (x0, x1) = if sing == 4 {
                (chebyshev_cut(half, k), chebyshev_cut(half, k + 1))
            } else {
                let d = |k: usize| 2.0 * half * (k as f64 / SUB as f64).powi(2);
                let (c0, c1) = (sg * (half - d(k)), sg * (half - d(k + 1)));
                (c0.min(c1), c0.max(c1))
            };
            *o = [0.5 * (x0 + x1), 0.5 * (x1 - x0), weights[k]];
        }
        return (out, SUB);
    }
    if sing == 2 {
        // Symmetric, toward both sides: ∝ (half − |x| + δ)^(-1/3), the 90° box edges'
        // singularity, on Chebyshev cuts.
        let p = 1.0 / 3.0;
        let g = |x: f64| -> f64 {
            let f = |y: f64| (half + delta).powf(1.0 - p) - (half - y + delta).powf(1.0 - p);
            if x >= 0.0 { f(x) } else { -f(-x) }
        };
        let x = |k: usize| -half * (std::f64::consts::PI * k as f64 / SUB as f64).cos();
        let mut total = 0.0;
        for (k, o) in out.iter_mut().enumerate() {
            let (x0, x1) = (x(k), x(k + 1));
            let w = g(x1) - g(x0);
            total += w;
            *o = [0.5 * (x0 + x1), 0.5 * (x1 - x0), w];
        }
        for o in out.iter_mut() {
            o[2] /= total;
        }
        return (out, SUB);
    }
    let sg = f64::from(sing.signum());
    let d = |k: usize| 2.0 * half * (k as f64 / SUB as f64).powi(2);
    let mut total = 0.0;
    for (k, o) in out.iter_mut().enumerate() {
        let (d0, d1) = (d(k), d(k + 1));
        let w = (d1 + delta).sqrt() - (d0 + delta).sqrt();
        total += w;
        *o = [sg * (half - 0.5 * (d0 + d1)), 0.5 * (d1 - d0), w];
    }
    for o in out.iter_mut() {
        o[2] /= total;
    }
    (out, SUB)
}

/// The k-th of the SUB + 1 Chebyshev cuts of [−half, half], ascending.
#[inline]
fn chebyshev_cut(half: f64, k: usize) -> f64 {
    -half * (std::f64::consts::PI * k as f64 / SUB as f64).cos()
}

/// The face cuts' distances from the edge, d_k = 2·half·(k/SUB)², as fractions of the cell
/// width, and the rim's Chebyshev cuts as fractions of the thickness from its lower side.
pub(crate) fn face_cut_fraction(k: usize) -> f64 {
    (k as f64 / SUB as f64).powi(2)
}
pub(crate) fn rim_cut_fraction(k: usize) -> f64 {
    0.5 + chebyshev_cut(0.5, k)
}

/// Mean and second central moment of one axis' charge.
fn axis_moments(half: f64, sing: i8, delta: f64, weights: &[f64; SUB]) -> (f64, f64) {
    let (st, n) = strips(half, sing, delta, weights);
    let mean: f64 = st[..n].iter().map(|s| s[2] * s[0]).sum();
    let m2: f64 = st[..n]
        .iter()
        .map(|s| s[2] * (s[0] * s[0] + s[1] * s[1] / 3.0))
        .sum();
    (mean, m2 - mean * mean)
}

/// One axis' sub-strip grid for summation by parts: vertex positions in ascending order and
/// the density jump across each (ρ_left − ρ_right, ρ = charge / width, zero outside).
#[inline]
fn vertices(half: f64, sing: i8, delta: f64, weights: &[f64; SUB]) -> ([[f64; 2]; SUB + 1], usize) {
    let (mut st, n) = strips(half, sing, delta, weights);
    st[..n].sort_by(|a, b| a[0].total_cmp(&b[0]));
    let mut out = [[0.0; 2]; SUB + 1];
    let mut left = 0.0;
    for k in 0..n {
        let rho = st[k][2] / (2.0 * st[k][1]);
        out[k] = [st[k][0] - st[k][1], left - rho];
        left = rho;
    }
    out[n] = [st[n - 1][0] + st[n - 1][1], left];
    (out, n + 1)
}

impl Patch {
    /// A uniformly charged patch.
    pub fn uniform(
        center: Point3<f64>,
        e1: Vector3<f64>,
        e2: Vector3<f64>,
        a: f64,
        b: f64,
    ) -> Self {
        Patch {
            center,
            e1,
            e2,
            a,
            b,
            sing: [0, 0],
            delta: [0.0; 2],
            weights: [[0.0; SUB]; 2],
            grid: None,
        }
    }

    /// Charge centroid offsets along e1, e2, the central second moments along them and the
    /// mixed one (zero unless the charges are a `grid`).
    #[inline]
    fn moments(&self) -> (f64, f64, f64, f64, f64) {
        if self.sing == [0, 0] {
            return (0.0, 0.0, self.a * self.a / 3.0, self.b * self.b / 3.0, 0.0);
        }
        let Some(g) = &self.grid else {
            let (mu, muu) = axis_moments(self.a, self.sing[0], self.delta[0], &self.weights[0]);
            let (mv, mvv) = axis_moments(self.b, self.sing[1], self.delta[1], &self.weights[1]);
            return (mu, mv, muu, mvv, 0.0);
        };
        let (su, nu) = strips(self.a, self.sing[0], self.delta[0], &self.weights[0]);
        let (sv, nv) = strips(self.b, self.sing[1], self.delta[1], &self.weights[1]);
        let (mut mu, mut mv, mut muu, mut mvv, mut muv) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for k in 0..nu {
            for l in 0..nv {
                let w = g[k][l];
                let (u, v) = (su[k][0], sv[l][0]);
                mu += w * u;
                mv += w * v;
                muu += w * (u * u + su[k][1] * su[k][1] / 3.0);
                mvv += w * (v * v + sv[l][1] * sv[l][1] / 3.0);
                muv += w * u * v;
            }
        }
        (mu, mv, muu - mu * mu, mvv - mv * mv, muv - mu * mv)
    }

    /// The sub-strip grid for summation by parts: vertex positions along e1 and e2 (ascending)
    /// and the density's second difference at each vertex.
    #[inline]
    fn jumps(&self) -> Jumps {
        let mut xs = [0.0; SUB + 1];
        let mut ys = [0.0; SUB + 1];
        let mut j = [[0.0; SUB + 1]; SUB + 1];
        let Some(g) = &self.grid else {
            let (vu, nu) = vertices(self.a, self.sing[0], self.delta[0], &self.weights[0]);
            let (vv, nv) = vertices(self.b, self.sing[1], self.delta[1], &self.weights[1]);
            for i in 0..nu {
                xs[i] = vu[i][0];
                for k in 0..nv {
                    j[i][k] = vu[i][1] * vv[k][1];
                }
            }
            for k in 0..nv {
                ys[k] = vv[k][0];
            }
            return (xs, nu, ys, nv, j);
        };
        let axis = |half: f64, sing: i8, delta: f64, w: &[f64; SUB]| {
            let (st, n) = strips(half, sing, delta, w);
            let mut order: [usize; SUB] = std::array::from_fn(|k| k);
            order[..n].sort_by(|&p, &q| st[p][0].total_cmp(&st[q][0]));
            let mut pos = [0.0; SUB + 1];
            for (i, &k) in order[..n].iter().enumerate() {
                pos[i] = st[k][0] - st[k][1];
            }
            pos[n] = st[order[n - 1]][0] + st[order[n - 1]][1];
            (st, n, order, pos)
        };
        let (su, nu, ou, pu) = axis(self.a, self.sing[0], self.delta[0], &self.weights[0]);
        let (sv, nv, ov, pv) = axis(self.b, self.sing[1], self.delta[1], &self.weights[1]);
        // Density on sorted cells, zero outside.
        let rho = |i: isize, k: isize| -> f64 {
            if i < 0 || k < 0 || i as usize >= nu || k as usize >= nv {
                return 0.0;
            }
            let (a, b) = (ou[i as usize], ov[k as usize]);
            g[a][b] / (4.0 * su[a][1] * sv[b][1])
        };
        for (i, row) in j.iter_mut().enumerate().take(nu + 1) {
            for (k, x) in row.iter_mut().enumerate().take(nv + 1) {
                let (ii, kk) = (i as isize, k as isize);
                *x = rho(ii - 1, kk - 1) - rho(ii, kk - 1) - rho(ii - 1, kk) + rho(ii, kk);
            }
        }
        (pu, nu + 1, pv, nv + 1, j)
    }

    /// The sub-strips along e1 and along e2 as (centre, half width, charge fraction) in the
    /// patch frame, in the index order of `grid`: one strip on a uniform axis.
    pub fn sub_strips(&self) -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
        let (su, nu) = strips(self.a, self.sing[0], self.delta[0], &self.weights[0]);
        let (sv, nv) = strips(self.b, self.sing[1], self.delta[1], &self.weights[1]);
        (su[..nu].to_vec(), sv[..nv].to_vec())
    }

    /// The charge centroid: where the point and point + quadrupole forms are anchored.
    #[inline]
    pub fn centroid(&self) -> Point3<f64> {
        if self.sing == [0, 0] {
            return self.center;
        }
        let (mu, mv, _, _, _) = self.moments();
        self.center + self.e1 * mu + self.e2 * mv
    }

    /// Traceless quadrupole about the centroid in the patch frame (11, 22, 33; off-diagonal
    /// terms vanish: the density is a product of one profile per axis).
    #[inline]
    fn local_quadrupole(&self) -> (f64, f64, f64, f64) {
        let (_, _, muu, mvv, muv) = self.moments();
        (2.0 * muu - mvv, 2.0 * mvv - muu, -(muu + mvv), 3.0 * muv)
    }
}

impl Mirror for Patch {
    fn map_z(&self, m: &ZMap) -> Self {
        let flip = |v: Vector3<f64>| {
            if m.flip {
                Vector3::new(v.x, v.y, -v.z)
            } else {
                v
            }
        };
        Patch {
            center: Point3::new(self.center.x, self.center.y, m.apply(self.center.z)),
            e1: flip(self.e1),
            e2: flip(self.e2),
            a: self.a,
            b: self.b,
            sing: self.sing,
            delta: self.delta,
            weights: self.weights,
            grid: self.grid,
        }
    }
}

/// Uniform rectangular patches, exact near and point charges far (φ = q/r, 1/4πε absorbed).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PatchKernel {
    pub far_ratio: f64,
}

/// Antiderivative G(u, v, z) with ∂²G/∂u∂v = 1/√(u²+v²+z²), `eps2` regularising the edge
/// lines where the asinh arguments blow up (their differences stay finite).
#[inline]
fn corner_g(u: f64, v: f64, z: f64, eps2: f64) -> f64 {
    let r = (u * u + v * v + z * z).sqrt();
    let az = z.abs();
    let mut g = u * (v / (u * u + z * z + eps2).sqrt()).asinh()
        + v * (u / (v * v + z * z + eps2).sqrt()).asinh();
    if az > 0.0 {
        g -= az * (u * v).atan2(az * r);
    }
    g
}

impl PatchKernel {
    #[inline]
    fn local(s: &Patch, p: &Point3<f64>) -> (f64, f64, f64) {
        let d = p - s.center;
        let n = s.e1.cross(&s.e2);
        (d.dot(&s.e1), d.dot(&s.e2), d.dot(&n))
    }

    /// Squared distance beyond which the patch is a plain point charge. Every flat patch has a
    /// quadrupole (a square sheet's Q_nn = −2a²/3), so the monopole's field is off by about
    /// (size/distance)²: ~0.8 % at `far_ratio` = 4 diagonals. Up to there the point + quadrupole
    /// form, good to (size/distance)⁴ since the octupole vanishes by symmetry.
    #[inline]
    fn far2(&self, s: &Patch) -> f64 {
        let diag2 = 4.0 * (s.a * s.a + s.b * s.b);
        self.far_ratio * self.far_ratio * diag2
    }

    /// 0 = near (closed form), 1 = middle (point + quadrupole), 2 = far (one point).
    #[inline]
    fn zone(&self, s: &Patch, d2: f64) -> u8 {
        let diag2 = 4.0 * (s.a * s.a + s.b * s.b);
        if d2 > self.far2(s) {
            2
        } else if d2 > MIDDLE_RATIO * MIDDLE_RATIO * diag2 {
            1
        } else {
            0
        }
    }

    /// Point charge plus the rectangle's quadrupole: the octupole vanishes by symmetry, so the
    /// error falls like (size/distance)⁴ — ~1 % of the field at 1.5 diagonals along a long thin
    /// rim patch, far less for square ones — at a fraction of the closed form's cost.
    #[inline]
    fn quadrupole(s: &Patch, d: &Vector3<f64>, with_field: bool) -> (f64, Vector3<f64>) {
        // Traceless second moments of the patch's unit charge about its centroid
        // (a uniform rectangle: (2a² − b²)/3, (2b² − a²)/3, −(a² + b²)/3).
        Self::quadrupole_with(s, s.local_quadrupole(), d, with_field)
    }

    /// [`PatchKernel::quadrupole`] with the patch-frame moments given.
    #[inline]
    fn quadrupole_with(
        s: &Patch,
        (q11, q22, q33, q12): (f64, f64, f64, f64),
        d: &Vector3<f64>,
        with_field: bool,
    ) -> (f64, Vector3<f64>) {
        let n = s.e1.cross(&s.e2);
        let (u, v, w) = (d.dot(&s.e1), d.dot(&s.e2), d.dot(&n));
        let r2 = d.norm_squared();
        let inv = 1.0 / r2.sqrt();
        let inv2 = inv * inv;
        let inv5 = inv2 * inv2 * inv;
        let quad = q11 * u * u + q22 * v * v + q33 * w * w + 2.0 * q12 * u * v;
        let phi = inv + 0.5 * quad * inv5;
        if !with_field {
            return (phi, Vector3::zeros());
        }
        let grad_quad = s.e1 * (q11 * u + q12 * v) + s.e2 * (q22 * v + q12 * u) + n * (q33 * w);
        let e = d * (inv2 * inv + 2.5 * quad * inv5 * inv2) - grad_quad * inv5;
        (phi, e)
    }

    /// Closed form of the whole patch: one rectangle, or the sum over its sub-strips.
    fn near_potential(s: &Patch, x: f64, y: f64, z: f64) -> f64 {
        if s.sing == [0, 0] {
            return Self::rect_potential(s.a, s.b, x, y, z);
        }
        // Summation by parts over the sub-strip grid: each grid vertex's antiderivative once,
        // weighted by the jump of the density there (49 instead of 144 for 6 × 6 sub-strips).
        Self::grid_potential(s, &s.jumps(), x, y, z)
    }

    /// The summation by parts of [`PatchKernel::near_potential`] with the grid given.
    #[inline]
    fn grid_potential(s: &Patch, jumps: &Jumps, x: f64, y: f64, z: f64) -> f64 {
        let (xs, nu, ys, nv, j) = jumps;
        let eps2 = 1e-18 * (s.a * s.a + s.b * s.b);
        let mut sum = 0.0;
        for i in 0..*nu {
            for k in 0..*nv {
                sum += j[i][k] * corner_g(xs[i] - x, ys[k] - y, z, eps2);
            }
        }
        sum
    }

    fn near_field(s: &Patch, x: f64, y: f64, z: f64) -> Vector3<f64> {
        let n = s.e1.cross(&s.e2);
        let (ex, ey, ez) = if s.sing == [0, 0] {
            Self::rect_field(s.a, s.b, x, y, z)
        } else {
            let (xs, nu, ys, nv, j) = s.jumps();
            let eps2 = 1e-18 * (s.a * s.a + s.b * s.b);
            let az = z.abs();
            let (mut ex, mut ey, mut ez) = (0.0, 0.0, 0.0);
            for (i, &xu) in xs[..nu].iter().enumerate() {
                let u = xu - x;
                for (k, &yv) in ys[..nv].iter().enumerate() {
                    let v = yv - y;
                    let c = j[i][k];
                    ex += c * (v / (u * u + z * z + eps2).sqrt()).asinh();
                    ey += c * (u / (v * v + z * z + eps2).sqrt()).asinh();
                    if az > 0.0 {
                        let r = (u * u + v * v + z * z).sqrt();
                        ez += c * (u * v).atan2(az * r);
                    }
                }
            }
            (ex, ey, ez * z.signum() * if az > 0.0 { 1.0 } else { 0.0 })
        };
        s.e1 * ex + s.e2 * ey + n * ez
    }

    /// Potential of a uniform unit-charge rectangle ±a × ±b at local (x, y, z).
    pub(crate) fn rect_potential(a: f64, b: f64, x: f64, y: f64, z: f64) -> f64 {
        let s = Patch::uniform(Point3::origin(), Vector3::x(), Vector3::y(), a, b);
        let eps2 = 1e-18 * (s.a * s.a + s.b * s.b);
        let us = [-s.a - x, s.a - x];
        let vs = [-s.b - y, s.b - y];
        let mut sum = 0.0;
        for (i, &u) in us.iter().enumerate() {
            for (j, &v) in vs.iter().enumerate() {
                let sign = if i == j { 1.0 } else { -1.0 };
                sum += sign * corner_g(u, v, z, eps2);
            }
        }
        sum / (4.0 * s.a * s.b)
    }

    /// E of a uniform unit-charge rectangle ±a × ±b at local (x, y, z), local components.
    pub(crate) fn rect_field(a: f64, b: f64, x: f64, y: f64, z: f64) -> (f64, f64, f64) {
        let s = Patch::uniform(Point3::origin(), Vector3::x(), Vector3::y(), a, b);
        let eps2 = 1e-18 * (s.a * s.a + s.b * s.b);
        let us = [-s.a - x, s.a - x];
        let vs = [-s.b - y, s.b - y];
        let (mut ex, mut ey, mut ez) = (0.0, 0.0, 0.0);
        let az = z.abs();
        for (i, &u) in us.iter().enumerate() {
            for (j, &v) in vs.iter().enumerate() {
                let sign = if i == j { 1.0 } else { -1.0 };
                ex += sign * (v / (u * u + z * z + eps2).sqrt()).asinh();
                ey += sign * (u / (v * v + z * z + eps2).sqrt()).asinh();
                if az > 0.0 {
                    let r = (u * u + v * v + z * z).sqrt();
                    ez += sign * (u * v).atan2(az * r);
                }
            }
        }
        // On the sheet itself E_z jumps by 4πσ; z = 0 returns the mean of both sides, 0.
        let ez = ez * z.signum() * if az > 0.0 { 1.0 } else { 0.0 };
        let k = 1.0 / (4.0 * s.a * s.b);
        // The local u axis runs from the point to the patch, so ∂/∂x = −∂/∂u: E_x = +∂G/∂u.
        (ex * k, ey * k, ez * k)
    }
}

impl Kernel for PatchKernel {
    type Source = Patch;

    fn anchor(&self, s: &Patch) -> Point3<f64> {
        s.centroid()
    }

    fn far_radius2(&self, s: &Patch) -> f64 {
        self.far2(s)
    }

    fn quadrupole_zone(&self, s: &Patch) -> Option<(f64, [f64; 6])> {
        let (a2, b2) = (s.a * s.a, s.b * s.b);
        let (q1, q2, q3, q12) = s.local_quadrupole();
        let n = s.e1.cross(&s.e2);
        let m = |i: usize, j: usize| {
            q1 * s.e1[i] * s.e1[j]
                + q2 * s.e2[i] * s.e2[j]
                + q3 * n[i] * n[j]
                + q12 * (s.e1[i] * s.e2[j] + s.e2[i] * s.e1[j])
        };
        Some((
            MIDDLE_RATIO * MIDDLE_RATIO * 4.0 * (a2 + b2),
            [m(0, 0), m(0, 1), m(0, 2), m(1, 1), m(1, 2), m(2, 2)],
        ))
    }

    #[inline]
    fn far(&self, d: &Vector3<f64>) -> (f64, Vector3<f64>) {
        let inv = 1.0 / d.norm_squared().sqrt();
        (inv, d * (inv * inv * inv))
    }

    /// Same shape and profile, centre moved by `t`: the potential is translation invariant.
    fn is_translate(&self, a: &Patch, b: &Patch, t: &Vector3<f64>) -> bool {
        let moved = Patch {
            center: b.center - t,
            ..*b
        };
        (moved.center - a.center).norm() <= 1e-9 * (1.0 + a.center.coords.norm())
            && Patch {
                center: a.center,
                ..moved
            } == *a
    }

    /// One column of the collocation matrix: the centroid, quadrupole and sub-strip grid are
    /// worked out once for the source instead of once per row (they took ~25 % of the set-up).
    /// Same zones and formulas as [`Kernel::potential`], so every entry has its bytes.
    fn add_potentials(&self, s: &Patch, pts: &[Point3<f64>], out: &mut [f64]) {
        let c = s.centroid();
        let far2 = self.far2(s);
        let mid2 = MIDDLE_RATIO * MIDDLE_RATIO * 4.0 * (s.a * s.a + s.b * s.b);
        let q = s.local_quadrupole();
        let mut jumps: Option<Jumps> = None;
        for (p, o) in pts.iter().zip(out.iter_mut()) {
            let d = p - c;
            let d2 = d.norm_squared();
            *o += if d2 > far2 {
                1.0 / d2.sqrt()
            } else if d2 > mid2 {
                Self::quadrupole_with(s, q, &d, false).0
            } else {
                let (x, y, z) = Self::local(s, p);
                if s.sing == [0, 0] {
                    Self::rect_potential(s.a, s.b, x, y, z)
                } else {
                    Self::grid_potential(s, jumps.get_or_insert_with(|| s.jumps()), x, y, z)
                }
            };
        }
    }

    #[inline]
    fn potential(&self, s: &Patch, p: &Point3<f64>) -> f64 {
        let d = p - s.centroid();
        let d2 = d.norm_squared();
        match self.zone(s, d2) {
            2 => 1.0 / d2.sqrt(),
            1 => Self::quadrupole(s, &d, false).0,
            _ => {
                let (x, y, z) = Self::local(s, p);
                Self::near_potential(s, x, y, z)
            }
        }
    }

    #[inline]
    fn potential_and_field(&self, s: &Patch, p: &Point3<f64>) -> (f64, Vector3<f64>) {
        let d = p - s.centroid();
        let d2 = d.norm_squared();
        let point = |d: Vector3<f64>| {
            let inv = 1.0 / d.norm();
            (inv, d * (inv * inv * inv))
        };
        match self.zone(s, d2) {
            2 => point(d),
            1 => Self::quadrupole(s, &d, true),
            _ => {
                let (x, y, z) = Self::local(s, p);
                (
                    Self::near_potential(s, x, y, z),
                    Self::near_field(s, x, y, z),
                )
            }
        }
    }
}

/// A factorised 3-D layout; [`ChargeSystem::with_pattern`] gives the field of a pattern.
pub type Csm3d = ChargeSystem<PatchKernel>;

impl ChargeSystem<PatchKernel> {
    /// Factorises a layout of plates and cylinders in 3-D on the edge-wrap patches; refuses
    /// `basis = PlateBasis::Macro`, which is [`super::Macro3d::macro_plates`].
    pub fn plates(
        layout: Layout,
        disc: &Discretisation,
        planes: ImagePlanes,
    ) -> Result<Csm3d, FieldError> {
        layout.validate()?;
        disc.validate()?;
        if disc.basis != PlateBasis::EdgeWrap {
            return Err(FieldError::BadDiscretisation(
                "the patches take the edge-wrap basis; the macro basis is Macro3d::macro_plates"
                    .into(),
            ));
        }
        planes.validate(&layout)?;
        let d = discretise(&layout, disc, &planes)?;
        ChargeSystem::new(
            PatchKernel {
                far_ratio: disc.far_ratio,
            },
            layout,
            planes,
            d,
        )
    }
}

/// The charge density around one plate edge, measured on a 2-D cross-section: an isolated
/// strip of the plate's width and thickness (the book's 2-D solver, corners graded five
/// times; 0.12 % boundary error at its corners), held at 1 V against a small far counter
/// electrode. Pieces of constant density as (start, end, charge): on the face by distance
/// from the edge (both faces and both edges averaged), on the rim by height above its lower
/// side.
#[derive(Debug, Clone)]
pub(crate) struct EdgeWrap {
    face: Vec<[f64; 3]>,
    rim: Vec<[f64; 3]>,
    thickness: f64,
}

impl EdgeWrap {
    pub(crate) fn measure(width: f64, thickness: f64) -> Result<EdgeWrap, FieldError> {
        use super::csm2d::Csm2d;
        use super::layout::{Electrode, Plate, Potential};
        let strip = |cx: f64, w: f64| Plate {
            center: Point3::new(cx, 0.0, 0.0),
            half_u: Vector3::new(w / 2.0, 0.0, 0.0),
            half_v: Vector3::new(0.0, 1.0, 0.0),
            thickness,
        };
        let layout = Layout::new(vec![
            Electrode::plate("wrap", strip(0.0, width)),
            Electrode::plate("counter", strip(1000.0 * width, 2.0 * thickness)),
        ]);
        let disc = Discretisation {
            spacing: (0.4 * thickness).min(0.1),
            ..Discretisation::default()
        };
        let sys = Csm2d::strips(layout, Vector3::y(), &disc, ImagePlanes::none())?;
        let f = sys.with_pattern(&[Potential::Fixed(1.0), Potential::Fixed(0.0)])?;
        let d = sys.discretised();
        let (hw, ht) = (width / 2.0, thickness / 2.0);
        let eps = 1e-9 * width;
        let (mut face, mut rim) = (Vec::new(), Vec::new());
        for (j, q) in f.charges().iter().enumerate() {
            if d.owner[j] != 0 {
                continue;
            }
            let c = d.collocation[j];
            let len = (d.sources[j] - c).norm() / disc.setback_ratio;
            if (c.z.abs() - ht).abs() < eps {
                let dist = hw - c.x.abs();
                face.push([dist - len / 2.0, dist + len / 2.0, *q]);
            } else {
                rim.push([c.z + ht - len / 2.0, c.z + ht + len / 2.0, *q]);
            }
        }
        Ok(EdgeWrap {
            face,
            rim,
            thickness,
        })
    }

    /// Charge of the pieces between `x0` and `x1`, each spread uniformly over its length.
    fn integral(pieces: &[[f64; 3]], x0: f64, x1: f64) -> f64 {
        pieces
            .iter()
            .map(|p| {
                let o = (p[1].min(x1) - p[0].max(x0)).max(0.0);
                p[2] * o / (p[1] - p[0])
            })
            .sum()
    }

    fn normalised(mut w: [f64; SUB]) -> [f64; SUB] {
        let total: f64 = w.iter().sum();
        for x in w.iter_mut() {
            *x /= total;
        }
        w
    }

    /// Sub-strip weights of a face cell `cell` wide whose side lies on the edge.
    fn face_weights(&self, cell: f64) -> [f64; SUB] {
        let mut w = [0.0; SUB];
        for (k, x) in w.iter_mut().enumerate() {
            *x = Self::integral(
                &self.face,
                cell * face_cut_fraction(k),
                cell * face_cut_fraction(k + 1),
            );
        }
        Self::normalised(w)
    }

    /// Sub-strip weights across the rim (the 2-D rim, bottom to top).
    fn rim_weights(&self) -> [f64; SUB] {
        let mut w = [0.0; SUB];
        let t = self.thickness;
        for (k, x) in w.iter_mut().enumerate() {
            *x = Self::integral(
                &self.rim,
                t * rim_cut_fraction(k),
                t * rim_cut_fraction(k + 1),
            );
        }
        Self::normalised(w)
    }
}

/// The thin quarter-plane's corner exponent: the density of a plate corner goes like
/// r^(ν − 1) with ν ≈ 0.2966, i.e. r^ν times the product of the two edges' d^(-1/2).
const CORNER_NU: f64 = 0.2966;

/// The corner factor's reach on the faces and along the rims, in plate sides: the factor is
/// (r / (r + r_c))^ν, r^ν near the corner and 1 far from it. Chosen by the boundary error of
/// the 4 × 4 matrix at 5 mm cells (VALIDATION.md, "3-D edge wrap").
const CORNER_REACH_FACE: f64 = 0.15;
const CORNER_REACH_RIM: f64 = 0.09;

/// The corner factor at distance `r` from the plate corner.
#[inline]
fn corner_factor(r: f64, reach: f64) -> f64 {
    (r / (r + reach)).powf(CORNER_NU)
}

/// A plate-corner face patch's sub-strip charges: the two measured edge profiles times the
/// corner factor, r the distance of each sub-strip cell's centre from the plate corner.
fn corner_grid(p: &Patch, side: f64) -> [[f64; SUB]; SUB] {
    let (su, _) = strips(p.a, p.sing[0], p.delta[0], &p.weights[0]);
    let (sv, _) = strips(p.b, p.sing[1], p.delta[1], &p.weights[1]);
    let (cu, cv) = (
        f64::from(p.sing[0].signum()) * p.a,
        f64::from(p.sing[1].signum()) * p.b,
    );
    let mut g = [[0.0; SUB]; SUB];
    let mut total = 0.0;
    for k in 0..SUB {
        for l in 0..SUB {
            let r = (su[k][0] - cu).hypot(sv[l][0] - cv);
            g[k][l] = su[k][2] * sv[l][2] * corner_factor(r, CORNER_REACH_FACE * side);
            total += g[k][l];
        }
    }
    for row in g.iter_mut() {
        for x in row.iter_mut() {
            *x /= total;
        }
    }
    g
}

/// A rim patch at a plate corner: its along-edge profile times the corner factor.
fn corner_factor_along(p: &mut Patch, reach: f64) {
    let (su, _) = strips(p.a, p.sing[0], p.delta[0], &p.weights[0]);
    let c = f64::from(p.sing[0].signum()) * p.a;
    let mut total = 0.0;
    for (k, w) in p.weights[0].iter_mut().enumerate() {
        *w *= corner_factor((su[k][0] - c).abs(), reach);
        total += *w;
    }
    for w in p.weights[0].iter_mut() {
        *w /= total;
    }
}

/// Widest 2-D cross-section solved for the edge wrap, mm (~400 line charges).
const WRAP_MAX_WIDTH: f64 = 20.0;

/// Patches per plate side of length `len`: graded toward both ends, at least two.
fn side_cuts(len: f64, disc: &Discretisation) -> Vec<f64> {
    let half = len / 2.0;
    graded_cuts(len, disc.patch_size.min(half), disc.edge_levels)
}

/// The unknowns of one `size_u × size_v` plate: both faces plus the rim layers.
pub fn plate_unknowns(size_u: f64, size_v: f64, disc: &Discretisation) -> usize {
    let nu = side_cuts(size_u, disc).len() - 1;
    let nv = side_cuts(size_v, disc).len() - 1;
    2 * nu * nv + 2 * disc.rim_layers as usize * (nu + nv)
}

/// Pushes one patch of electrode `e`, collocated at its centre.
fn push_patch(out: &mut Discretised<Patch>, e: usize, patch: Patch) {
    out.collocation.push(patch.center);
    out.sources.push(patch);
    out.owner.push(e);
}

fn discretise(
    layout: &Layout,
    disc: &Discretisation,
    planes: &ImagePlanes,
) -> Result<Discretised<Patch>, FieldError> {
    let mut out = Discretised::default();
    // One 2-D cross-section per distinct (side, thickness): the 16 plates of a matrix share one.
    let mut wraps: Vec<(f64, f64, EdgeWrap)> = Vec::new();
    let mut wrap_of = |side: f64, t: f64| -> Result<EdgeWrap, FieldError> {
        if let Some(w) = wraps
            .iter()
            .find(|w| (w.0 - side).abs() < 1e-12 * side && (w.1 - t).abs() < 1e-12 * t)
        {
            return Ok(w.2.clone());
        }
        let w = EdgeWrap::measure(side, t)?;
        wraps.push((side, t, w.clone()));
        Ok(w)
    };
    for (e, el) in layout.electrodes.iter().enumerate() {
        let p = match &el.shape {
            Shape::Plate(p) => p,
            Shape::Cylinder(c) => {
                discretise_cylinder(e, c, disc, planes.floor, &mut out);
                continue;
            }
        };
        let (lu, lv) = (p.half_u.norm(), p.half_v.norm());
        // A wide plate's cross-section is cut to WRAP_MAX_WIDTH (or two patches): the profile
        // is only read within one patch of the edge, and the 2-D unknowns grow with the width
        // (~20 per mm).
        let width = |side: f64| side.min(WRAP_MAX_WIDTH.max(2.0 * disc.patch_size));
        let wrap = [
            wrap_of(width(2.0 * lu), p.thickness)?,
            wrap_of(width(2.0 * lv), p.thickness)?,
        ];
        let (e1, e2) = (p.half_u / lu, p.half_v / lv);
        // Cuts on [−1, 1] along each side.
        // At least two patches per side, so a narrow strip still resolves its two edges.
        let cuts = |half: f64| -> Vec<f64> {
            side_cuts(2.0 * half, disc)
                .iter()
                .map(|c| c / half - 1.0)
                .collect()
        };
        let (eu, ev) = (cuts(lu), cuts(lv));
        let half_t = p.thickness / 2.0;
        let n = p.normal();
        // Toward a cell's side that lies on the plate edge (cuts run over [−1, 1]): the
        // analytic edge profile (±1) or the measured one (±3); a cell spanning the whole side
        // stays uniform.
        let toward_edge = |w: &[f64]| -> i8 {
            match (w[0] <= -1.0 + 1e-12, w[1] >= 1.0 - 1e-12) {
                (true, false) => -1,
                (false, true) => 1,
                _ => 0,
            }
        };
        let wrap_sing = |w: &[f64]| 3 * toward_edge(w);
        for sheet in [-1.0, 1.0] {
            for wu in eu.windows(2) {
                for wv in ev.windows(2) {
                    let (cu, cv) = (0.5 * (wu[0] + wu[1]) * lu, 0.5 * (wv[0] + wv[1]) * lv);
                    let center = p.center + e1 * cu + e2 * cv + n * (sheet * half_t);
                    let (a, b) = (0.5 * (wu[1] - wu[0]) * lu, 0.5 * (wv[1] - wv[0]) * lv);
                    let mut patch = Patch {
                        sing: [wrap_sing(wu), wrap_sing(wv)],
                        delta: [EDGE_DELTA * 2.0 * a, EDGE_DELTA * 2.0 * b],
                        weights: [wrap[0].face_weights(2.0 * a), wrap[1].face_weights(2.0 * b)],
                        ..Patch::uniform(center, e1, e2, a, b)
                    };
                    if patch.sing[0] != 0 && patch.sing[1] != 0 {
                        patch.grid = Some(corner_grid(&patch, 2.0 * lu.min(lv)));
                    }
                    push_patch(&mut out, e, patch);
                }
            }
        }
        if disc.rim_layers > 0 {
            // The plate's side faces, one patch per sheet cell along each edge: the 0.2 mm
            // rims facing a 2 mm gap carry enough charge to move the field 4–6 % (VALIDATION.md).
            let nl = disc.rim_layers as usize;
            let layers: Vec<f64> = (0..nl)
                .map(|k| -1.0 + (2 * k + 1) as f64 / nl as f64)
                .collect();
            let rim_b = half_t / nl as f64;
            for (along, cuts_along, len_along, across, len_across) in
                [(e2, &ev, lv, e1, lu), (e1, &eu, lu, e2, lv)]
            {
                for side in [-1.0, 1.0] {
                    for w in cuts_along.windows(2) {
                        for &layer in &layers {
                            let center = p.center
                                + across * (side * len_across)
                                + along * (0.5 * (w[0] + w[1]) * len_along)
                                + n * (layer * half_t);
                            let a = 0.5 * (w[1] - w[0]) * len_along;
                            let patch = if nl == 1 {
                                // Along the edge the face profile of the other side (toward
                                // the plate corner), across the thickness the 2-D rim.
                                let k = if along == e2 { 1 } else { 0 };
                                let mut patch = Patch {
                                    sing: [wrap_sing(w), 4],
                                    weights: [
                                        wrap[k].face_weights(2.0 * a),
                                        wrap[1 - k].rim_weights(),
                                    ],
                                    ..Patch::uniform(center, along, n, a, rim_b)
                                };
                                if patch.sing[0] != 0 {
                                    corner_factor_along(
                                        &mut patch,
                                        CORNER_REACH_RIM * 2.0 * lu.min(lv),
                                    );
                                }
                                patch
                            } else {
                                // Thicker rims are not measured: the analytic profiles.
                                Patch {
                                    sing: [toward_edge(w), 2],
                                    delta: [EDGE_DELTA * 2.0 * a, RIM_DELTA * p.thickness],
                                    ..Patch::uniform(center, along, n, a, rim_b)
                                }
                            };
                            push_patch(&mut out, e, patch);
                        }
                    }
                }
            }
        }
        // Boundary check on the upper face, at patch corners and mid-edges: the points furthest
        // from the collocation points.
        let face = p.normal() * (p.thickness / 2.0);
        let refine = |ed: &[f64]| -> Vec<f64> {
            let mut r: Vec<f64> = Vec::new();
            for w in ed.windows(2) {
                r.push(w[0]);
                r.push(0.5 * (w[0] + w[1]));
            }
            r.push(*ed.last().unwrap_or(&1.0));
            r
        };
        let (ru, rv) = (refine(&eu), refine(&ev));
        for (i, &tu) in ru.iter().enumerate() {
            for (j, &tv) in rv.iter().enumerate() {
                if i % 2 == 1 && j % 2 == 1 {
                    continue; // patch centres are collocation points
                }
                out.test_points
                    .push((e, p.center + e1 * (tu * lu) + e2 * (tv * lv) + face));
            }
        }
    }
    Ok(out)
}

/// Cell widths from 0 to `len` at spacing `h`, halved `levels` times toward the far end
/// (h/4, h/4, h/2 before the end for two levels, as [`graded_cuts`] does at both ends),
/// uniform elsewhere; when `both`, toward both ends.
fn cylinder_cuts(len: f64, h: f64, levels: u32, both: bool) -> Vec<f64> {
    if both {
        return graded_cuts(len, h.min(len / 2.0), levels);
    }
    let fine = h / f64::from(1u32 << levels);
    let mut zone = vec![fine];
    for k in 1..=levels {
        zone.push(h / f64::from(1u32 << (levels + 1 - k)));
    }
    let graded: f64 = zone.iter().sum();
    let rest = len - graded;
    if rest < 0.5 * h {
        let m = ((len / fine).round() as usize).max(1);
        return (0..=m).map(|i| len * i as f64 / m as f64).collect();
    }
    let m = ((rest / h).round() as usize).max(1);
    let mut cuts: Vec<f64> = (0..=m).map(|i| rest * i as f64 / m as f64).collect();
    let mut x = rest;
    for w in zone.iter().rev() {
        x += w;
        cuts.push(x);
    }
    if let Some(last) = cuts.last_mut() {
        *last = len;
    }
    cuts
}

/// A cylinder's contour at nominal spacing `h`: rows up the side and rings on each charged
/// end cap, each as (position, width, points round), graded toward the rims.
struct CylinderMesh {
    /// Side rows: (z of the row's centre, its height, points round).
    rows: Vec<(f64, f64, usize)>,
    /// z of the row boundaries, bottom to top.
    z_cuts: Vec<f64>,
    /// Cap rings: (radius of the ring, its radial width, points round), rim first.
    rings: Vec<(f64, f64, usize)>,
    /// Radii of the ring boundaries, rim first.
    r_cuts: Vec<f64>,
    caps: usize,
}

impl CylinderMesh {
    fn new(c: &Cylinder, h: f64, levels: u32, on_floor: bool) -> CylinderMesh {
        let r = c.radius;
        let tau = std::f64::consts::TAU;
        let round = |w: f64, rho: f64, min: usize| ((tau * rho / w).round() as usize).max(min);
        // Along the side the grading runs to the top rim, and to the base unless it stands on
        // an insulating floor (no rim there: the image continues the side).
        let z_cuts: Vec<f64> = cylinder_cuts(c.height, h, levels, !on_floor)
            .iter()
            .map(|z| c.base.z + z)
            .collect();
        let rows = z_cuts
            .windows(2)
            .map(|w| (0.5 * (w[0] + w[1]), w[1] - w[0], round(w[1] - w[0], r, 8)))
            .collect();
        // On a cap, graded toward the rim only (the centre is smooth).
        let r_cuts: Vec<f64> = cylinder_cuts(r, h, levels, false)
            .into_iter()
            .rev()
            .collect();
        let rings = r_cuts
            .windows(2)
            .map(|w| {
                let (rho, width) = (0.5 * (w[0] + w[1]), w[0] - w[1]);
                (rho, width, round(width, rho, 3))
            })
            .collect();
        CylinderMesh {
            rows,
            z_cuts,
            rings,
            r_cuts,
            caps: if on_floor { 1 } else { 2 },
        }
    }

    fn unknowns(&self) -> usize {
        self.rows.iter().map(|r| r.2).sum::<usize>()
            + self.caps * self.rings.iter().map(|r| r.2).sum::<usize>()
    }
}

/// The number of point charges a cylinder gets (`on_floor`: its base is insulated).
pub fn cylinder_unknowns(c: &Cylinder, disc: &Discretisation, on_floor: bool) -> usize {
    cylinder_mesh(c, disc, on_floor).unknowns()
}

fn cylinder_mesh(c: &Cylinder, disc: &Discretisation, on_floor: bool) -> CylinderMesh {
    let mut h = std::f64::consts::TAU * c.radius / f64::from(disc.cylinder_points);
    // A long or wide cylinder would need tens of thousands of charges at the default
    // spacing; coarsen until it fits (the boundary error then grows with h / r).
    let mut mesh = CylinderMesh::new(c, h, disc.cylinder_levels, on_floor);
    while mesh.unknowns() > MAX_CYLINDER_UNKNOWNS {
        h *= 1.05;
        mesh = CylinderMesh::new(c, h, disc.cylinder_levels, on_floor);
    }
    mesh
}

/// A cylinder's point charges, docs/physics.md §4.2's method on a thick body: contour points on rows up
/// the side and on rings over each end cap, n = `cylinder_points` round at the nominal
/// spacing h = 2πr/n; rows and rings narrow `cylinder_levels` times toward the rims (the 90°
/// edges, where the density is singular), each with as many points round as keep its
/// spacing equal to its width. Each charge sits `cylinder_setback` × its cell's width behind
/// its contour point along the inward normal (at most 0.7 r on the side, 0.45 of the height
/// on a cap). A base standing on an insulating floor carries no charge: it touches only the
/// insulator, and the floor's image continues the side below it, so the rod and its image act
/// as one cylinder twice as tall. Test points lie between the contour points: mid-angles on
/// every row and ring, the row and ring boundaries (the rims among them), the cap centre.
fn discretise_cylinder(
    e: usize,
    c: &Cylinder,
    disc: &Discretisation,
    floor: Option<f64>,
    out: &mut Discretised<Patch>,
) {
    let on_floor = floor.is_some_and(|f| (c.base.z - f).abs() <= 1e-9 * c.height);
    let m = cylinder_mesh(c, disc, on_floor);
    let r = c.radius;
    let tau = std::f64::consts::TAU;
    let at = |rho: f64, th: f64, z: f64| {
        Point3::new(c.base.x + rho * th.cos(), c.base.y + rho * th.sin(), z)
    };
    let point = |p: Point3<f64>| Patch::uniform(p, Vector3::x(), Vector3::y(), 0.0, 0.0);
    let ratio = disc.cylinder_setback;
    for &(z, w, n) in &m.rows {
        let back = (ratio * w).min(0.7 * r);
        let dth = tau / n as f64;
        for l in 0..n {
            let th = l as f64 * dth;
            out.sources.push(point(at(r - back, th, z)));
            out.collocation.push(at(r, th, z));
            out.owner.push(e);
            out.test_points.push((e, at(r, (l as f64 + 0.5) * dth, z)));
        }
    }
    // Row boundaries, at half the finer neighbour's spacing.
    for (k, &z) in m.z_cuts.iter().enumerate() {
        let below = k
            .checked_sub(1)
            .and_then(|i| m.rows.get(i))
            .map_or(0, |r| r.2);
        let above = m.rows.get(k).map_or(0, |r| r.2);
        let n = 2 * below.max(above);
        for l in 0..n {
            out.test_points
                .push((e, at(r, l as f64 * tau / n as f64, z)));
        }
    }
    let caps: &[f64] = if on_floor { &[1.0] } else { &[1.0, -1.0] };
    for &sign in caps {
        // sign +1: the top cap (charges below it); −1: the base (charges above it).
        let zc = if sign > 0.0 { c.top() } else { c.base.z };
        for &(rho, w, n) in &m.rings {
            let back = (ratio * w).min(0.45 * c.height);
            let dth = tau / n as f64;
            for l in 0..n {
                let th = l as f64 * dth;
                out.sources.push(point(at(rho, th, zc - sign * back)));
                out.collocation.push(at(rho, th, zc));
                out.owner.push(e);
                out.test_points
                    .push((e, at(rho, (l as f64 + 0.5) * dth, zc)));
            }
        }
        // Ring boundaries inside the rim (the rim itself is a row boundary), and the centre.
        for (k, &rho) in m.r_cuts.iter().enumerate().skip(1) {
            if rho <= 0.0 {
                continue;
            }
            let outer = m.rings.get(k - 1).map_or(0, |r| r.2);
            let inner = m.rings.get(k).map_or(0, |r| r.2);
            let n = 2 * outer.max(inner);
            for l in 0..n {
                out.test_points
                    .push((e, at(rho, l as f64 * tau / n as f64, zc)));
            }
        }
        out.test_points.push((e, at(0.0, 0.0, zc)));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The block reuse of `assembly.rs` against the plain sum over copies, entry by entry: six
    /// plates, one of them 2 mm higher (so not every pair is a translate, and with a floor its
    /// pairs are not reused), in free space and over an insulating floor. Every entry within
    /// 1e-10 of the largest.
    #[test]
    fn assembly_reuse_matches_direct_sum() {
        use super::super::assembly::assemble;
        use super::super::layout::{Electrode, Plate};
        for floor in [None, Some(0.0)] {
            let els = (0..6)
                .map(|k| {
                    let (x, y) = (15.0 * (k % 3) as f64, 15.0 * (k / 3) as f64);
                    let z = if k == 4 { 17.0 } else { 15.0 };
                    Electrode::plate(
                        format!("E{k}"),
                        Plate::axis_aligned(Point3::new(x, y, z), [10.0, 10.0], 2),
                    )
                })
                .collect();
            let layout = Layout::new(els);
            let disc = Discretisation::default();
            let planes = ImagePlanes {
                floor,
                ..ImagePlanes::default()
            };
            let d = discretise(&layout, &disc, &planes).unwrap();
            let kernel = PatchKernel {
                far_ratio: disc.far_ratio,
            };
            let copies: Vec<(usize, Patch)> = planes
                .maps()
                .iter()
                .flat_map(|m| d.sources.iter().enumerate().map(|(j, s)| (j, s.map_z(m))))
                .collect();
            let (rows, owner) = d.rows();
            // 16 unknowns per plate.
            let n = 96;
            assert_eq!(d.sources.len(), n);
            assert_eq!(rows.len(), n);
            let p = assemble(
                &kernel,
                &d,
                &copies,
                &rows,
                &owner,
                6,
                planes.is_free_space(),
            );
            let direct = |i: usize, j: usize| -> f64 {
                copies
                    .iter()
                    .filter(|c| c.0 == j)
                    .map(|c| kernel.potential(&c.1, &rows[i]))
                    .sum()
            };
            let mut big = 0.0f64;
            let mut worst = 0.0f64;
            for i in 0..rows.len() {
                for j in 0..d.sources.len() {
                    let v = direct(i, j);
                    big = big.max(v.abs());
                    worst = worst.max((p[(i, j)] - v).abs());
                }
            }
            assert!(
                worst <= 1e-10 * big,
                "floor {floor:?}: {worst:e} of {big:e}"
            );
        }
    }

    /// The point + quadrupole form just inside its zone (at `quadrupole_zone`'s inner radius)
    /// against the patch's exact near field, along each of `dirs` from `anchor`: 0.5 % in φ and
    /// 1.5 % in E, the bound `far_ratio` is chosen for. Returns each offset with the form's φ, E.
    fn check_quadrupole_zone(
        k: &PatchKernel,
        s: &Patch,
        anchor: Point3<f64>,
        dirs: &[Vector3<f64>],
    ) -> Vec<(Vector3<f64>, f64, Vector3<f64>)> {
        let (mid2, q) = k.quadrupole_zone(s).unwrap();
        dirs.iter()
            .map(|dir| {
                let d = dir.normalize() * (mid2.sqrt() * 1.0001);
                let (phi, e) = super::super::csm::point_quadrupole(&q, &d, d.norm_squared());
                let (x, y, z) = PatchKernel::local(s, &(anchor + d));
                let exact_phi = PatchKernel::near_potential(s, x, y, z);
                let exact_e = PatchKernel::near_field(s, x, y, z);
                assert!(
                    (phi - exact_phi).abs() < 5e-3 * exact_phi,
                    "{dir:?}: {phi} vs {exact_phi}"
                );
                assert!(
                    (e - exact_e).norm() < 1.5e-2 * exact_e.norm(),
                    "{dir:?}: {e:?} vs {exact_e:?}"
                );
                (d, phi, e)
            })
            .collect()
    }

    /// Reference: direct midpoint quadrature (400 × 400) of a uniformly charged 2 × 1 patch;
    /// the closed form agrees to 1e-3 (the quadrature's own error) near and on the patch plane.
    #[test]
    fn closed_form_matches_quadrature() {
        let s = Patch::uniform(Point3::origin(), Vector3::x(), Vector3::y(), 1.0, 0.5);
        for p in [
            Point3::new(0.3, 0.2, 0.4),
            Point3::new(1.5, 0.2, 0.0),
            Point3::new(2.0, 1.0, -1.0),
        ] {
            let n = 400;
            let (mut q, mut ef) = (0.0, Vector3::zeros());
            for i in 0..n {
                for j in 0..n {
                    let x = -1.0 + 2.0 * (i as f64 + 0.5) / n as f64;
                    let y = -0.5 + (j as f64 + 0.5) / n as f64;
                    let d = p - Point3::new(x, y, 0.0);
                    let r = d.norm();
                    q += 1.0 / r / (n * n) as f64;
                    ef += d / (r * r * r) / (n * n) as f64;
                }
            }
            let (x, y, z) = PatchKernel::local(&s, &p);
            let ph = PatchKernel::near_potential(&s, x, y, z);
            let e = PatchKernel::near_field(&s, x, y, z);
            assert!((ph - q).abs() < 1e-3 * q, "{p:?}: {ph} vs {q}");
            assert!((e - ef).norm() < 1e-3 * ef.norm(), "{p:?}: {e:?} vs {ef:?}");
        }
    }

    /// The quadrupole zone agrees with the closed form to 1.5 % of the field at 1.5 diagonals
    /// for a long thin rim patch (the worst case, along its length: (a/d)⁴ ≈ 1 %).
    #[test]
    fn quadrupole_zone_is_accurate() {
        let s = Patch::uniform(Point3::origin(), Vector3::x(), Vector3::z(), 2.5, 0.05);
        let diag = 2.0 * (s.a * s.a + s.b * s.b).sqrt();
        for dir in [
            Vector3::new(1.0, 0.2, 0.1),
            Vector3::new(0.3, 1.0, -0.5),
            Vector3::new(0.0, 0.0, 1.0),
        ] {
            let d = dir.normalize() * (1.5 * diag);
            let p = Point3::from(d);
            let (x, y, z) = PatchKernel::local(&s, &p);
            let exact = PatchKernel::near_field(&s, x, y, z);
            let (_, approx) = PatchKernel::quadrupole(&s, &d, true);
            assert!(
                (approx - exact).norm() < 1.5e-2 * exact.norm(),
                "{dir:?}: {approx:?} vs {exact:?}"
            );
        }
    }

    /// The evaluation loop's global-frame moments (`quadrupole_zone` + `point_quadrupole`)
    /// against the closed form at 1.5 diagonals, the zone's inner edge: within 1.5 % of the
    /// field and 0.5 % of the potential, for a face patch and a rim patch standing on its side.
    #[test]
    fn global_frame_quadrupole_matches_closed_form() {
        let k = PatchKernel { far_ratio: 4.0 };
        let patches = [
            Patch::uniform(
                Point3::new(1.0, -2.0, 15.0),
                Vector3::x(),
                Vector3::y(),
                2.5,
                2.5,
            ),
            Patch::uniform(
                Point3::new(5.0, 0.0, 15.0),
                Vector3::y(),
                Vector3::z(),
                2.5,
                0.1,
            ),
        ];
        for s in patches {
            check_quadrupole_zone(
                &k,
                &s,
                s.center,
                &[
                    Vector3::new(0.0, 0.0, -1.0),
                    Vector3::new(1.0, 0.3, -0.4),
                    Vector3::new(-0.2, 1.0, 0.5),
                ],
            );
        }
    }

    /// The edge-profiled patch: sub-strip charges sum to 1, its centroid sits toward the
    /// edge, and at the zones' inner edge (1.5 diagonals from the centroid) the point +
    /// quadrupole form about the centroid agrees with the sub-strip closed form within 1.5 % of
    /// the field and 0.5 % of the potential, the bounds used for uniform patches (the
    /// one-sided density has an octupole, but it stays below those bounds here).
    #[test]
    fn profiled_patch_moments_match_closed_form() {
        for sing in [-1i8, 1, 2] {
            let (st, n) = strips(2.5, sing, 1.0, &[0.0; SUB]);
            let total: f64 = st[..n].iter().map(|s| s[2]).sum();
            assert!((total - 1.0).abs() < 1e-12, "{sing}: {total}");
            let width: f64 = st[..n].iter().map(|s| 2.0 * s[1]).sum();
            assert!((width - 5.0).abs() < 1e-12, "{sing}: {width}");
        }
        let k = PatchKernel { far_ratio: 4.0 };
        let patches = [
            Patch {
                sing: [1, -1],
                delta: [1.0, 1.0],
                ..Patch::uniform(
                    Point3::new(2.5, -2.5, 15.1),
                    Vector3::x(),
                    Vector3::y(),
                    2.5,
                    2.5,
                )
            },
            Patch {
                sing: [1, 2],
                delta: [1.0, 0.001],
                ..Patch::uniform(
                    Point3::new(5.0, 2.5, 15.0),
                    Vector3::y(),
                    Vector3::z(),
                    2.5,
                    0.1,
                )
            },
        ];
        for s in patches {
            // The summation by parts equals the plain sum over the sub-strip rectangles.
            let (su, nu) = strips(s.a, s.sing[0], s.delta[0], &s.weights[0]);
            let (sv, nv) = strips(s.b, s.sing[1], s.delta[1], &s.weights[1]);
            for (x, y, z) in [(0.3, -0.2, 0.1), (2.4, 0.0, 0.0), (-4.0, 1.0, 0.5)] {
                let mut sum = 0.0;
                for pu in &su[..nu] {
                    for pv in &sv[..nv] {
                        sum += pu[2]
                            * pv[2]
                            * PatchKernel::rect_potential(pu[1], pv[1], x - pu[0], y - pv[0], z);
                    }
                }
                let vf = PatchKernel::near_potential(&s, x, y, z);
                assert!((vf - sum).abs() < 1e-12 * sum, "{vf} vs {sum}");
            }
            let c = s.centroid();
            assert!((c - s.center).dot(&s.e1) > 0.0, "centroid toward the edge");
            check_quadrupole_zone(
                &k,
                &s,
                c,
                &[
                    Vector3::new(0.0, 0.0, -1.0),
                    Vector3::new(1.0, 0.3, -0.4),
                    Vector3::new(-0.2, 1.0, 0.5),
                    Vector3::new(-1.0, -0.2, -0.5),
                ],
            );
        }
    }

    /// The edge-wrap basis' corner patch: the measured 2-D weights and the corner grid each sum
    /// to 1, the grid's summation by parts equals the plain sum over its sub-rectangles
    /// (1e-12), the charge leans toward the plate corner, and at 1.5 diagonals the point +
    /// quadrupole form (now with the mixed moment) agrees with the closed form within the
    /// bounds used for the other patches (0.5 % of φ, 1.5 % of E).
    /// The (+a, −b) plate-corner face patch of a 10 mm plate's 5 mm mesh, edge-wrap basis.
    fn wrap_corner_patch(wrap: &EdgeWrap) -> Patch {
        let mut s = Patch {
            sing: [3, -3],
            weights: [wrap.face_weights(5.0), wrap.face_weights(5.0)],
            ..Patch::uniform(
                Point3::new(2.5, -2.5, 15.1),
                Vector3::x(),
                Vector3::y(),
                2.5,
                2.5,
            )
        };
        s.grid = Some(corner_grid(&s, 10.0));
        s
    }

    #[test]
    fn edge_wrap_corner_patch_matches_closed_form() {
        let wrap = EdgeWrap::measure(10.0, 0.2).unwrap();
        for w in [wrap.face_weights(5.0), wrap.rim_weights()] {
            let total: f64 = w.iter().sum();
            assert!((total - 1.0).abs() < 1e-12, "{total}");
            assert!(w.iter().all(|x| *x > 0.0), "{w:?}");
        }
        let s = wrap_corner_patch(&wrap);
        let g = s.grid.unwrap();
        let total: f64 = g.iter().flatten().sum();
        assert!((total - 1.0).abs() < 1e-12, "{total}");
        let (su, nu) = strips(s.a, s.sing[0], s.delta[0], &s.weights[0]);
        let (sv, nv) = strips(s.b, s.sing[1], s.delta[1], &s.weights[1]);
        for (x, y, z) in [(0.3, -0.2, 0.1), (2.4, -2.4, 0.0), (-4.0, 1.0, 0.5)] {
            let mut sum = 0.0;
            for k in 0..nu {
                for l in 0..nv {
                    sum += g[k][l]
                        * PatchKernel::rect_potential(
                            su[k][1],
                            sv[l][1],
                            x - su[k][0],
                            y - sv[l][0],
                            z,
                        );
                }
            }
            let vf = PatchKernel::near_potential(&s, x, y, z);
            assert!((vf - sum).abs() < 1e-12 * sum, "{vf} vs {sum}");
        }
        let c = s.centroid() - s.center;
        assert!(
            c.x > 0.0 && c.y < 0.0,
            "centroid {c:?} toward the corner (+a, −b)"
        );
        let k = PatchKernel { far_ratio: 4.0 };
        let dirs = [
            Vector3::new(1.0, 1.0, 0.2),
            Vector3::new(1.0, -1.0, -0.3),
            Vector3::new(-0.2, 1.0, 0.5),
            Vector3::new(0.0, 0.0, 1.0),
        ];
        for (d, phi, e) in check_quadrupole_zone(&k, &s, s.centroid(), &dirs) {
            let (phi2, e2) = PatchKernel::quadrupole(&s, &d, true);
            assert!((phi2 - phi).abs() < 1e-12 * phi && (e2 - e).norm() < 1e-12 * e.norm());
        }
    }

    /// The anemone's rod gets 1,273 charges in free space and fewer standing on an insulating
    /// floor (one cap, no base rim grading); a 0.5 × 400 mm wire, which would need ~600,000 at
    /// the default spacing, is held to `MAX_CYLINDER_UNKNOWNS`, and its mesh still covers it.
    #[test]
    fn cylinder_unknowns_are_bounded() {
        let d = Discretisation::default();
        let rod = Cylinder {
            base: Point3::origin(),
            radius: 2.5,
            height: 10.0,
        };
        assert_eq!(cylinder_unknowns(&rod, &d, false), 1273);
        assert!(cylinder_unknowns(&rod, &d, true) < 1273);
        let wire = Cylinder {
            base: Point3::origin(),
            radius: 0.5,
            height: 400.0,
        };
        let n = cylinder_unknowns(&wire, &d, false);
        assert!((1000..=MAX_CYLINDER_UNKNOWNS).contains(&n), "{n}");
        let m = cylinder_mesh(&wire, &d, false);
        assert!((m.z_cuts[0] - 0.0).abs() < 1e-12);
        assert!((m.z_cuts[m.z_cuts.len() - 1] - 400.0).abs() < 1e-9);
        assert!(m.z_cuts.windows(2).all(|w| w[1] > w[0]));
    }
}
