//! 3-D charge simulation for plate electrodes (matrices, finite strips).
//!
//! The book's point charges set back behind the surface do not fit a 0.2 mm plate: the ripple
//! of the potential between contour points decays like exp(−2π·setback/spacing), and the
//! set-back cannot exceed the thickness, so spacings of ~0.15 mm (thousands of unknowns per
//! 10 mm square) would be needed. Instead each plate is its mid-surface, divided into patches
//! carrying uniform surface charge, collocated at the patch centres; a uniformly charged
//! rectangle has a closed-form potential and field, so nothing is singular on the plate. Beyond
//! `far_ratio` patch diagonals a patch acts as a point charge at its centre (1/r kernel): a
//! rectangle's monopole term, with a relative error below (size/distance)²/24.

use nalgebra::{Point3, Vector3};

use super::FieldError;
use super::csm::{ChargeSystem, Discretised, Kernel};
use super::images::{ImagePlanes, Mirror, ZMap};
use super::layout::{Discretisation, Layout};

/// A rectangle `center ± a·e1 ± b·e2` with unit total charge spread uniformly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Patch {
    pub center: Point3<f64>,
    pub e1: Vector3<f64>,
    pub e2: Vector3<f64>,
    /// Half sides along e1 and e2, mm.
    pub a: f64,
    pub b: f64,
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

    #[inline]
    fn is_far(&self, s: &Patch, d2: f64) -> bool {
        let diag2 = 4.0 * (s.a * s.a + s.b * s.b);
        d2 > self.far_ratio * self.far_ratio * diag2
    }

    fn near_potential(s: &Patch, x: f64, y: f64, z: f64) -> f64 {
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

    fn near_field(s: &Patch, x: f64, y: f64, z: f64) -> Vector3<f64> {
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
        let n = s.e1.cross(&s.e2);
        // The local u axis runs from the point to the patch, so ∂/∂x = −∂/∂u: E_x = +∂G/∂u.
        (s.e1 * ex + s.e2 * ey + n * ez) * k
    }
}

impl Kernel for PatchKernel {
    type Source = Patch;

    #[inline]
    fn potential(&self, s: &Patch, p: &Point3<f64>) -> f64 {
        let d = p - s.center;
        let d2 = d.norm_squared();
        if self.is_far(s, d2) {
            return 1.0 / d2.sqrt();
        }
        let (x, y, z) = Self::local(s, p);
        Self::near_potential(s, x, y, z)
    }

    #[inline]
    fn potential_and_field(&self, s: &Patch, p: &Point3<f64>) -> (f64, Vector3<f64>) {
        let d = p - s.center;
        let d2 = d.norm_squared();
        if self.is_far(s, d2) {
            let r = d2.sqrt();
            let inv = 1.0 / r;
            return (inv, d * (inv * inv * inv));
        }
        let (x, y, z) = Self::local(s, p);
        (
            Self::near_potential(s, x, y, z),
            Self::near_field(s, x, y, z),
        )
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

/// Patch edges on [−1, 1], blending uniform and Chebyshev spacing: the surface charge of a plate
/// grows like d^(−1/2) toward its edges, so patches shrink there.
fn edges(m: usize, grading: f64) -> Vec<f64> {
    (0..=m)
        .map(|k| {
            let t = k as f64 / m as f64;
            let uniform = -1.0 + 2.0 * t;
            let cheb = -(std::f64::consts::PI * t).cos();
            (1.0 - grading) * uniform + grading * cheb
        })
        .collect()
}

fn discretise(layout: &Layout, disc: &Discretisation) -> Discretised<Patch> {
    let mut out = Discretised {
        sources: Vec::new(),
        collocation: Vec::new(),
        owner: Vec::new(),
        test_points: Vec::new(),
    };
    for (e, el) in layout.electrodes.iter().enumerate() {
        let p = el.as_plate();
        let (lu, lv) = (p.half_u.norm(), p.half_v.norm());
        let (e1, e2) = (p.half_u / lu, p.half_v / lv);
        let count = |len: f64| (((2.0 * len) / disc.patch_size).ceil() as usize).max(2);
        let eu = edges(count(lu), disc.grading);
        let ev = edges(count(lv), disc.grading);
        for wu in eu.windows(2) {
            for wv in ev.windows(2) {
                let (cu, cv) = (0.5 * (wu[0] + wu[1]) * lu, 0.5 * (wv[0] + wv[1]) * lv);
                let center = p.center + e1 * cu + e2 * cv;
                out.sources.push(Patch {
                    center,
                    e1,
                    e2,
                    a: 0.5 * (wu[1] - wu[0]) * lu,
                    b: 0.5 * (wv[1] - wv[0]) * lv,
                });
                out.collocation.push(center);
                out.owner.push(e);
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
