//! 3-D charge simulation for plate electrodes (matrices, finite strips).
//!
//! The book's point charges set back behind the surface do not fit a 0.2 mm plate: the ripple
//! of the potential between contour points decays like exp(−2π·setback/spacing), and the
//! set-back cannot exceed the thickness, so spacings of ~0.15 mm (thousands of unknowns per
//! 10 mm square) would be needed. Instead the plate's surface is divided into patches carrying
//! uniform surface charge, collocated at the patch centres: both faces and the rims (the
//! 0.2 mm side faces, two layers). A uniformly charged rectangle has a closed-form potential and
//! field, so nothing is singular on the plate; further away a point charge with the patch's quadrupole,
//! and beyond `far_ratio` diagonals a single point charge at its centre (the 1/r kernel).
//! `Discretisation::edge_profile` gives the patches touching a plate edge a density that follows
//! the edge singularity (integrated exactly per sub-strip, evaluated by summation by parts over
//! the sub-strip grid), with the point + quadrupole forms anchored at the charge centroid.
//! `Discretisation::point_charges` switches to the set-back point charges, kept so the
//! comparison can be re-run (VALIDATION.md: same unknowns, boundary error, condition number).
//! Modelling the plate as its mid-surface alone is cheaper but misses the charge on the rims,
//! which moves the field near a 2 mm gap by 4–7 % (VALIDATION.md); `box_faces = false` keeps
//! that option.

use nalgebra::{Point3, Vector3};

use super::FieldError;
use super::csm::{ChargeSystem, Discretised, Kernel, graded_cuts};
use super::images::{ImagePlanes, Mirror, ZMap};
use super::layout::{Discretisation, Layout};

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
}

/// Sub-strips per profiled axis; the profile is integrated exactly over each.
const SUB: usize = 6;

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
fn strips(half: f64, sing: i8, delta: f64) -> ([[f64; 3]; SUB], usize) {
    let mut out = [[0.0; 3]; SUB];
    if sing == 0 {
        out[0] = [0.0, half, 1.0];
        return (out, 1);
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

/// Mean and second central moment of one axis' charge.
fn axis_moments(half: f64, sing: i8, delta: f64) -> (f64, f64) {
    let (st, n) = strips(half, sing, delta);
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
fn vertices(half: f64, sing: i8, delta: f64) -> ([[f64; 2]; SUB + 1], usize) {
    let (mut st, n) = strips(half, sing, delta);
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
        }
    }

    /// Charge centroid offsets along e1, e2 and the central second moments along them.
    #[inline]
    fn moments(&self) -> (f64, f64, f64, f64) {
        if self.sing == [0, 0] {
            return (0.0, 0.0, self.a * self.a / 3.0, self.b * self.b / 3.0);
        }
        let (mu, muu) = axis_moments(self.a, self.sing[0], self.delta[0]);
        let (mv, mvv) = axis_moments(self.b, self.sing[1], self.delta[1]);
        (mu, mv, muu, mvv)
    }

    /// The charge centroid: where the point and point + quadrupole forms are anchored.
    #[inline]
    pub fn centroid(&self) -> Point3<f64> {
        if self.sing == [0, 0] {
            return self.center;
        }
        let (mu, mv, _, _) = self.moments();
        self.center + self.e1 * mu + self.e2 * mv
    }

    /// Traceless quadrupole about the centroid in the patch frame (11, 22, 33; off-diagonal
    /// terms vanish: the density is a product of one profile per axis).
    #[inline]
    fn local_quadrupole(&self) -> (f64, f64, f64) {
        let (_, _, muu, mvv) = self.moments();
        (2.0 * muu - mvv, 2.0 * mvv - muu, -(muu + mvv))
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
        let n = s.e1.cross(&s.e2);
        let (u, v, w) = (d.dot(&s.e1), d.dot(&s.e2), d.dot(&n));
        // Traceless second moments of the patch's unit charge about its centroid
        // (a uniform rectangle: (2a² − b²)/3, (2b² − a²)/3, −(a² + b²)/3).
        let (q11, q22, q33) = s.local_quadrupole();
        let r2 = d.norm_squared();
        let inv = 1.0 / r2.sqrt();
        let inv2 = inv * inv;
        let inv5 = inv2 * inv2 * inv;
        let quad = q11 * u * u + q22 * v * v + q33 * w * w;
        let phi = inv + 0.5 * quad * inv5;
        if !with_field {
            return (phi, Vector3::zeros());
        }
        let grad_quad = s.e1 * (q11 * u) + s.e2 * (q22 * v) + n * (q33 * w);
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
        let (vu, nu) = vertices(s.a, s.sing[0], s.delta[0]);
        let (vv, nv) = vertices(s.b, s.sing[1], s.delta[1]);
        let eps2 = 1e-18 * (s.a * s.a + s.b * s.b);
        let mut sum = 0.0;
        for pu in &vu[..nu] {
            for pv in &vv[..nv] {
                sum += pu[1] * pv[1] * corner_g(pu[0] - x, pv[0] - y, z, eps2);
            }
        }
        sum
    }

    fn near_field(s: &Patch, x: f64, y: f64, z: f64) -> Vector3<f64> {
        let n = s.e1.cross(&s.e2);
        let (ex, ey, ez) = if s.sing == [0, 0] {
            Self::rect_field(s.a, s.b, x, y, z)
        } else {
            let (vu, nu) = vertices(s.a, s.sing[0], s.delta[0]);
            let (vv, nv) = vertices(s.b, s.sing[1], s.delta[1]);
            let eps2 = 1e-18 * (s.a * s.a + s.b * s.b);
            let az = z.abs();
            let (mut ex, mut ey, mut ez) = (0.0, 0.0, 0.0);
            for pu in &vu[..nu] {
                let u = pu[0] - x;
                for pv in &vv[..nv] {
                    let v = pv[0] - y;
                    let c = pu[1] * pv[1];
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
    fn rect_potential(a: f64, b: f64, x: f64, y: f64, z: f64) -> f64 {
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
    fn rect_field(a: f64, b: f64, x: f64, y: f64, z: f64) -> (f64, f64, f64) {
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
        let (q1, q2, q3) = s.local_quadrupole();
        let n = s.e1.cross(&s.e2);
        let m =
            |i: usize, j: usize| q1 * s.e1[i] * s.e1[j] + q2 * s.e2[i] * s.e2[j] + q3 * n[i] * n[j];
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
    /// Factorises a layout of plates in 3-D.
    pub fn plates(
        layout: Layout,
        disc: &Discretisation,
        planes: ImagePlanes,
    ) -> Result<Csm3d, FieldError> {
        layout.validate()?;
        disc.validate()?;
        planes.validate(&layout)?;
        let d = discretise(&layout, disc);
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

/// Patches per plate side of length `len`: graded toward both ends, at least two.
fn side_cuts(len: f64, disc: &Discretisation) -> Vec<f64> {
    let half = len / 2.0;
    graded_cuts(len, disc.patch_size.min(half), disc.edge_levels)
}

/// The unknowns of one `size_u × size_v` plate: both faces plus the rim layers.
pub fn plate_unknowns(size_u: f64, size_v: f64, disc: &Discretisation) -> usize {
    let nu = side_cuts(size_u, disc).len() - 1;
    let nv = side_cuts(size_v, disc).len() - 1;
    let sheets = if disc.box_faces { 2 } else { 1 };
    sheets * nu * nv + 2 * disc.rim_layers as usize * (nu + nv)
}

fn discretise(layout: &Layout, disc: &Discretisation) -> Discretised<Patch> {
    let mut out = Discretised::default();
    for (e, el) in layout.electrodes.iter().enumerate() {
        let p = el.as_plate();
        let (lu, lv) = (p.half_u.norm(), p.half_v.norm());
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
        // The point charges sit `setback_ratio` × the patch's shorter side behind its
        // centre, but inside the metal: at most 0.45 t, so the two faces' charges stay apart.
        let setback =
            |a: f64, b: f64| (disc.setback_ratio * 2.0 * a.min(b)).min(0.45 * p.thickness);
        let point = |center: Point3<f64>| Patch::uniform(center, e1, e2, 0.0, 0.0);
        // Edge profile toward a cell's side that lies on the plate edge (cuts run over [−1, 1]);
        // a cell spanning the whole side stays uniform.
        let edge_sing = |w: &[f64]| -> i8 {
            if !disc.edge_profile {
                return 0;
            }
            match (w[0] <= -1.0 + 1e-12, w[1] >= 1.0 - 1e-12) {
                (true, false) => -1,
                (false, true) => 1,
                _ => 0,
            }
        };
        let sheets: &[f64] = if disc.box_faces { &[-1.0, 1.0] } else { &[0.0] };
        for &sheet in sheets {
            for wu in eu.windows(2) {
                for wv in ev.windows(2) {
                    let (cu, cv) = (0.5 * (wu[0] + wu[1]) * lu, 0.5 * (wv[0] + wv[1]) * lv);
                    let center = p.center + e1 * cu + e2 * cv + n * (sheet * half_t);
                    let (a, b) = (0.5 * (wu[1] - wu[0]) * lu, 0.5 * (wv[1] - wv[0]) * lv);
                    if disc.point_charges {
                        // Mid-surface model: the charge on the mid-plane, collocated on the face.
                        let (src, col) = if sheet == 0.0 {
                            (center, center + n * half_t)
                        } else {
                            (center - n * (sheet * setback(a, b)), center)
                        };
                        out.sources.push(point(src));
                        out.collocation.push(col);
                    } else {
                        out.sources.push(Patch {
                            sing: [edge_sing(wu), edge_sing(wv)],
                            delta: [EDGE_DELTA * 2.0 * a, EDGE_DELTA * 2.0 * b],
                            ..Patch::uniform(center, e1, e2, a, b)
                        });
                        out.collocation.push(center);
                    }
                    out.owner.push(e);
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
                            out.sources.push(if disc.point_charges {
                                point(center - across * (side * setback(a, rim_b)))
                            } else {
                                Patch {
                                    sing: [edge_sing(w), if disc.edge_profile { 2 } else { 0 }],
                                    delta: [EDGE_DELTA * 2.0 * a, RIM_DELTA * p.thickness],
                                    ..Patch::uniform(center, along, n, a, rim_b)
                                }
                            });
                            out.collocation.push(center);
                            out.owner.push(e);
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
    out
}

#[cfg(test)]
mod tests {
    use super::*;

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
            let (mid2, q) = k.quadrupole_zone(&s).unwrap();
            for dir in [
                Vector3::new(0.0, 0.0, -1.0),
                Vector3::new(1.0, 0.3, -0.4),
                Vector3::new(-0.2, 1.0, 0.5),
            ] {
                let d = dir.normalize() * (mid2.sqrt() * 1.0001);
                let (phi, e) = super::super::csm::point_quadrupole(&q, &d, d.norm_squared());
                let (x, y, z) = PatchKernel::local(&s, &(s.center + d));
                let exact_phi = PatchKernel::near_potential(&s, x, y, z);
                let exact_e = PatchKernel::near_field(&s, x, y, z);
                assert!(
                    (phi - exact_phi).abs() < 5e-3 * exact_phi,
                    "{phi} vs {exact_phi}"
                );
                assert!(
                    (e - exact_e).norm() < 1.5e-2 * exact_e.norm(),
                    "{dir:?}: {e:?} vs {exact_e:?}"
                );
            }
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
            let (st, n) = strips(2.5, sing, 1.0);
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
            let (su, nu) = strips(s.a, s.sing[0], s.delta[0]);
            let (sv, nv) = strips(s.b, s.sing[1], s.delta[1]);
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
            let (mid2, q) = k.quadrupole_zone(&s).unwrap();
            for dir in [
                Vector3::new(0.0, 0.0, -1.0),
                Vector3::new(1.0, 0.3, -0.4),
                Vector3::new(-0.2, 1.0, 0.5),
                Vector3::new(-1.0, -0.2, -0.5),
            ] {
                let d = dir.normalize() * (mid2.sqrt() * 1.0001);
                let (phi, e) = super::super::csm::point_quadrupole(&q, &d, d.norm_squared());
                let (x, y, z) = PatchKernel::local(&s, &(c + d));
                let exact_phi = PatchKernel::near_potential(&s, x, y, z);
                let exact_e = PatchKernel::near_field(&s, x, y, z);
                assert!(
                    (phi - exact_phi).abs() < 5e-3 * exact_phi,
                    "{dir:?}: {phi} vs {exact_phi}"
                );
                assert!(
                    (e - exact_e).norm() < 1.5e-2 * exact_e.norm(),
                    "{dir:?}: {e:?} vs {exact_e:?}"
                );
            }
        }
    }
}
