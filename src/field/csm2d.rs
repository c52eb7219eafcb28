//! The book's 2-D charge simulation method (docs/physics.md §4.2, [5.2]–[5.11]): long strip electrodes,
//! infinite line charges set back from contour points around each strip's rectangular
//! cross-section. 3-D points are evaluated by projecting them onto the cross-section plane.

use nalgebra::{Point3, Vector3};

use super::FieldError;
use super::csm::{ChargeSystem, Discretised, Kernel, graded_cuts};
use super::images::{ImagePlanes, Mirror, ZMap};
use super::layout::{Discretisation, Layout};

impl Mirror for Point3<f64> {
    fn map_z(&self, m: &ZMap) -> Self {
        Point3::new(self.x, self.y, m.apply(self.z))
    }
}

/// Infinite line charges parallel to `axis`: φ = −ln r² [5.2], E = 2 r/r² [5.3], with the
/// book's 1/4πε absorbed into the charge.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineKernel {
    /// Unit vector along the strips.
    pub axis: Vector3<f64>,
}

impl LineKernel {
    #[inline]
    fn perp(&self, s: &Point3<f64>, p: &Point3<f64>) -> Vector3<f64> {
        let d = p - s;
        d - self.axis * d.dot(&self.axis)
    }
}

impl Kernel for LineKernel {
    type Source = Point3<f64>;

    #[inline]
    fn potential(&self, s: &Point3<f64>, p: &Point3<f64>) -> f64 {
        -self.perp(s, p).norm_squared().ln()
    }

    #[inline]
    fn potential_and_field(&self, s: &Point3<f64>, p: &Point3<f64>) -> (f64, Vector3<f64>) {
        let d = self.perp(s, p);
        let r2 = d.norm_squared();
        (-r2.ln(), d * (2.0 / r2))
    }

    fn invariant_axis(&self) -> Option<Vector3<f64>> {
        Some(self.axis)
    }

    fn anchor(&self, s: &Point3<f64>) -> Point3<f64> {
        *s
    }

    /// The line kernel is exact everywhere: always the inlined path.
    fn far_radius2(&self, _s: &Point3<f64>) -> f64 {
        -1.0
    }

    #[inline]
    fn far(&self, d: &Vector3<f64>) -> (f64, Vector3<f64>) {
        let d = d - self.axis * d.dot(&self.axis);
        let r2 = d.norm_squared();
        (-r2.ln(), d * (2.0 / r2))
    }
}

/// A factorised 2-D layout; [`ChargeSystem::with_pattern`] gives the field of a pattern.
pub type Csm2d = ChargeSystem<LineKernel>;

impl ChargeSystem<LineKernel> {
    /// Factorises a layout of strips running along `axis` (any non-zero vector; normalised).
    /// Each plate must have one in-plane extent parallel to `axis`; its length is ignored.
    pub fn strips(
        layout: Layout,
        axis: Vector3<f64>,
        disc: &Discretisation,
        planes: ImagePlanes,
    ) -> Result<Csm2d, FieldError> {
        layout.validate()?;
        disc.validate()?;
        planes.validate(&layout)?;
        let n = axis.norm();
        if !(n.is_finite() && n > 0.0) {
            return Err(FieldError::BadDiscretisation(
                "2-D long axis must be a non-zero vector".into(),
            ));
        }
        let axis = axis / n;
        if !planes.is_free_space() && axis.z.abs() > 1e-9 {
            return Err(FieldError::BadImagePlanes(
                "horizontal insulating planes need horizontal strips in the 2-D model".into(),
            ));
        }
        let d = discretise(&layout, &axis, disc)?;
        ChargeSystem::new(LineKernel { axis }, layout, planes, d)
    }
}

fn discretise(
    layout: &Layout,
    axis: &Vector3<f64>,
    disc: &Discretisation,
) -> Result<Discretised<Point3<f64>>, FieldError> {
    let setback = disc.setback_ratio * disc.spacing;
    let mut out = Discretised::default();
    for (e, el) in layout.electrodes.iter().enumerate() {
        let Some(p) = el.as_plate() else {
            return Err(FieldError::BadElectrode {
                label: el.label.clone(),
                reason: "a cylinder is not a strip: the 2-D model takes plates only; use the \
                         3-D solver (field.solver = \"csm3d\" or \"auto\")"
                    .into(),
            });
        };
        let parallel = |v: &Vector3<f64>| v.cross(axis).norm() < 1e-9 * v.norm();
        let w = if parallel(&p.half_u) {
            p.half_v
        } else if parallel(&p.half_v) {
            p.half_u
        } else {
            return Err(FieldError::BadElectrode {
                label: el.label.clone(),
                reason: format!(
                    "not a strip along the 2-D axis ({:.3}, {:.3}, {:.3})",
                    axis.x, axis.y, axis.z
                ),
            });
        };
        let h = p.normal() * (p.thickness / 2.0);
        if setback >= 2.0 * h.norm() || setback >= 2.0 * w.norm() {
            return Err(FieldError::BadDiscretisation(format!(
                "charge set-back {setback} mm would put charges outside electrode {} \
                 ({} mm thick, {} mm wide)",
                el.label,
                p.thickness,
                2.0 * w.norm()
            )));
        }
        let c = p.center - axis * p.center.coords.dot(axis);
        let corners = [c - w - h, c + w - h, c + w + h, c - w + h];
        let outward = [-h.normalize(), w.normalize(), h.normalize(), -w.normalize()];
        // Arc-length positions of the contour points around the closed perimeter.
        let mut arcs = Vec::new();
        let mut edge_start = Vec::new();
        let mut total = 0.0;
        for k in 0..4 {
            let (a, b) = (corners[k], corners[(k + 1) % 4]);
            let len = (b - a).norm();
            let dir = (b - a) / len;
            let cuts = graded_cuts(len, disc.spacing, disc.corner_levels);
            for w in cuts.windows(2) {
                let t = 0.5 * (w[0] + w[1]);
                let cp = a + dir * t;
                out.collocation.push(cp);
                out.sources
                    .push(cp - outward[k] * (disc.setback_ratio * (w[1] - w[0])));
                out.owner.push(e);
                arcs.push(total + t);
            }
            edge_start.push(total);
            total += len;
        }
        let at_arc = |s: f64| {
            let s = s.rem_euclid(total);
            let k = (0..4).rev().find(|&k| edge_start[k] <= s).unwrap_or(0);
            let (a, b) = (corners[k], corners[(k + 1) % 4]);
            a + (b - a).normalize() * (s - edge_start[k])
        };
        for i in 0..arcs.len() {
            let next = if i + 1 < arcs.len() {
                arcs[i + 1]
            } else {
                arcs[0] + total
            };
            let mid = at_arc(0.5 * (arcs[i] + next));
            out.test_points
                .push((e, mid + axis * p.center.coords.dot(axis)));
        }
    }
    Ok(out)
}
