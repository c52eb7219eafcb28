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
        let mut d = discretise(&layout, &axis, disc)?;
        d.mirror = mirror_of(&d, &axis);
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

/// How close (mm, relative to the layout's size) a mirrored point must land on another.
const MIRROR_TOLERANCE: f64 = 1e-9;

/// The mirror symmetry of a discretised strip array, if it has one: reflection in the vertical
/// plane along the strips through the mean of the collocation points, mapping every collocation
/// point and its line charge onto another's and each electrode's onto one electrode's. The line
/// kernel depends only on distances across the strips, so the reflection is a symmetry of P, and
/// horizontal image planes commute with it. None for vertical strips or an asymmetric layout.
fn mirror_of(d: &Discretised<Point3<f64>>, axis: &Vector3<f64>) -> Option<Vec<usize>> {
    let normal = axis.cross(&Vector3::z());
    if normal.norm() < 1e-6 {
        return None;
    }
    let normal = normal.normalize();
    let n = d.collocation.len();
    let along = |p: &Point3<f64>| p.coords.dot(&normal);
    let centre = d.collocation.iter().map(along).sum::<f64>() / n as f64;
    let reflect = |p: &Point3<f64>| p - normal * (2.0 * (along(p) - centre));
    let scale = d
        .collocation
        .iter()
        .map(|p| p.coords.norm())
        .fold(1.0f64, f64::max);
    let tol = MIRROR_TOLERANCE * scale;
    // Collocation points sorted across the strips; each reflection is looked up by bisection.
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| along(&d.collocation[a]).total_cmp(&along(&d.collocation[b])));
    let keys: Vec<f64> = order.iter().map(|&i| along(&d.collocation[i])).collect();
    let mut mirror = vec![usize::MAX; n];
    let mut electrode = vec![usize::MAX; d.owner.iter().max().map_or(0, |e| e + 1)];
    for (i, image) in mirror.iter_mut().enumerate() {
        let (c, s) = (reflect(&d.collocation[i]), reflect(&d.sources[i]));
        let key = along(&c);
        let first = keys.partition_point(|k| *k < key - tol);
        let j = order[first..]
            .iter()
            .take_while(|&&j| along(&d.collocation[j]) <= key + tol)
            .copied()
            .find(|&j| (d.collocation[j] - c).norm() <= tol && (d.sources[j] - s).norm() <= tol)?;
        let (e, f) = (d.owner[i], d.owner[j]);
        if electrode[e] == usize::MAX {
            electrode[e] = f;
        } else if electrode[e] != f {
            return None;
        }
        *image = j;
    }
    let involution = (0..n).all(|i| mirror[mirror[i]] == i);
    let paired = electrode
        .iter()
        .enumerate()
        .all(|(e, &f)| f == usize::MAX || electrode[f] == e);
    (involution && paired).then_some(mirror)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::FieldSolver;
    use crate::field::layout::{Electrode, Plate, Potential};

    fn strip(label: &str, x: f64, w: f64) -> Electrode {
        Electrode::plate(
            label,
            Plate::axis_aligned(Point3::new(x, 0.0, 10.0), [w, 40.0], 2),
        )
    }

    /// Six strips placed symmetrically about x = 1, with (`odd`) a seventh on the plane.
    fn array(odd: bool) -> Layout {
        let mut e: Vec<Electrode> = [-15.0, -9.0, -4.0]
            .iter()
            .flat_map(|&x| {
                [
                    strip(&format!("l{x}"), 1.0 + x, 3.0),
                    strip(&format!("r{x}"), 1.0 - x, 3.0),
                ]
            })
            .collect();
        if odd {
            e.push(strip("c", 1.0, 2.0));
        }
        Layout::new(e)
    }

    /// The same layout factorised with its mirror (two half systems) and without (one LU):
    /// largest difference of φ and of i over points around the strips, relative to the
    /// largest |φ| and |i| there.
    fn mirrored_against_full(layout: Layout, planes: ImagePlanes) -> (f64, f64) {
        let axis = Vector3::y();
        let disc = Discretisation::default();
        let d = discretise(&layout, &axis, &disc).unwrap();
        let mirror = mirror_of(&d, &axis).expect("a symmetric layout has a mirror");
        let full =
            ChargeSystem::new(LineKernel { axis }, layout.clone(), planes, d.clone()).unwrap();
        let halves = ChargeSystem::new(
            LineKernel { axis },
            layout.clone(),
            planes,
            Discretised {
                mirror: Some(mirror),
                ..d
            },
        )
        .unwrap();
        let v: Vec<Potential> = (0..layout.electrodes.len())
            .map(|k| Potential::Fixed([10.0, -10.0, 3.0, 0.0, -7.0, 10.0, 5.0][k]))
            .collect();
        let (a, b) = (
            full.with_pattern(&v).unwrap(),
            halves.with_pattern(&v).unwrap(),
        );
        let (mut dphi, mut di, mut phi, mut i) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for x in [-16.0, -9.5, -2.0, 0.5, 1.0, 4.0, 13.0] {
            for z in [0.5, 3.0, 8.0, 12.5] {
                let p = Point3::new(x, 2.0, z);
                let (s, t) = (a.try_sample(&p).unwrap(), b.try_sample(&p).unwrap());
                dphi = dphi.max((s.phi - t.phi).abs());
                di = di.max((s.current_density - t.current_density).norm());
                phi = phi.max(s.phi.abs());
                i = i.max(s.current_density.norm());
            }
        }
        (dphi / phi, di / i)
    }

    #[test]
    fn a_mirrored_array_solves_as_two_halves_to_rounding() {
        // Reference: the full LU of the same system. Even and odd parts are an exact
        // decomposition, so the two agree to rounding (1e-10 of the largest |φ| and |i|), with
        // and without a strip on the mirror plane and with an insulating floor.
        for (odd, planes) in [
            (false, ImagePlanes::none()),
            (true, ImagePlanes::none()),
            (
                true,
                ImagePlanes {
                    floor: Some(0.0),
                    ..ImagePlanes::none()
                },
            ),
        ] {
            let (phi, i) = mirrored_against_full(array(odd), planes);
            assert!(
                phi < 1e-10 && i < 1e-10,
                "odd {odd}: φ {phi:.1e}, i {i:.1e}"
            );
        }
    }

    #[test]
    fn an_asymmetric_array_has_no_mirror() {
        let axis = Vector3::y();
        let disc = Discretisation::default();
        let symmetric = discretise(&array(true), &axis, &disc).unwrap();
        assert!(mirror_of(&symmetric, &axis).is_some());
        // Unequal gaps, or unequal widths: no reflection maps the points.
        for moved in [
            Layout::new(vec![
                strip("a", -6.0, 4.0),
                strip("b", 0.0, 4.0),
                strip("c", 5.0, 4.0),
            ]),
            Layout::new(vec![strip("a", -5.0, 4.0), strip("b", 5.0, 3.0)]),
        ] {
            let d = discretise(&moved, &axis, &disc).unwrap();
            assert!(mirror_of(&d, &axis).is_none());
        }
        // Strips along z have no horizontal mirror across them.
        assert!(mirror_of(&symmetric, &Vector3::z()).is_none());
    }
}
